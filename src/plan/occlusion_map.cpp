#include "src/plan/occlusion_map.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "src/benchmark/episode_figure.h"
#include "src/benchmark/evaluation.h"
#include "src/common/error.h"
#include "src/detect/detector.h"
#include "src/plan/image_observation.h"
#include "src/plan/planner_network.h"
#include "src/sim/env.h"

namespace aos::plan {

namespace {

constexpr int N = kCnnImageSize;

void check_model(const PlannerModel& model) {
  if (model.shape.image_channels <= 0) {
    throw InputError("occlusion maps: the planner has no CNN encoder (encoder version " +
                     std::to_string(model.encoder_version) + "; the CNN's are 5 and 6)");
  }
  if (model.shape.target_images) throw InputError("occlusion maps: planners given target images are not supported");
}

float softmax_at(const Eigen::Ref<const Eigen::VectorXf>& logits, int a) {
  const float m = logits.maxCoeff();
  return std::exp(logits[a] - m) / (logits.array() - m).exp().sum();
}

// The network's step on one image from (h, c), for the replay.
struct Stepper {
  PlannerNetwork<float> net;
  Eigen::MatrixXf h, c;
  explicit Stepper(const PlannerModel& m) : net(m.shape, 1, 1), h(Eigen::MatrixXf::Zero(m.shape.hidden, 1)), c(h) {}
  void step(const PlannerModel& m, const std::vector<float>& image, int target, int time) {
    const std::uint8_t reset = 0;
    net.begin_segment(h, c);
    net.forward_step(m.parameters.data(), 0, Eigen::Map<const Eigen::VectorXf>(image.data(), m.shape.features), &target,
                     &time, &reset);
  }
};

cv::Mat image_bgr(const float* image, int channels, int scale) {
  cv::Mat small(N, N, CV_8UC3);
  for (int y = 0; y < N; ++y) {
    for (int x = 0; x < N; ++x) {
      const float* p = image + static_cast<size_t>(channels) * (x + static_cast<size_t>(N) * y);
      small.at<cv::Vec3b>(y, x) = cv::Vec3b(image_value_byte(p[2]), image_value_byte(p[1]), image_value_byte(p[0]));
    }
  }
  cv::Mat big;
  cv::resize(small, big, cv::Size(N * scale, N * scale), 0, 0, cv::INTER_NEAREST);
  return big;
}

// The image under its map: the drops >= 0 as a heat map (scaled to `peak`) over the image.
cv::Mat overlay(const cv::Mat& image, const Eigen::MatrixXf& drop, float peak, int scale) {
  cv::Mat heat(N, N, CV_8UC1);
  for (int y = 0; y < N; ++y) {
    for (int x = 0; x < N; ++x) {
      heat.at<std::uint8_t>(y, x) =
          static_cast<std::uint8_t>(std::lround(255.0f * std::clamp(drop(y, x) / std::max(peak, 1e-6f), 0.0f, 1.0f)));
    }
  }
  cv::Mat big, colour, out;
  cv::resize(heat, big, cv::Size(N * scale, N * scale), 0, 0, cv::INTER_LINEAR);
  cv::applyColorMap(big, colour, cv::COLORMAP_JET);
  cv::addWeighted(image, 0.45, colour, 0.55, 0.0, out);
  return out;
}

void put_text(cv::Mat& image, const std::string& text, cv::Point at, double scale = 0.42) {
  cv::putText(image, text, at, cv::FONT_HERSHEY_SIMPLEX, scale, cv::Scalar(30, 30, 30), 1, cv::LINE_AA);
}

}  // namespace

OcclusionMap occlusion_map(const PlannerModel& model, const float* image, int target, const Eigen::VectorXf& h,
                           const Eigen::VectorXf& c, int time, int action, const OcclusionOptions& options) {
  check_model(model);
  const int C = model.shape.image_channels, F = model.shape.features;
  AOS_DEMAND(options.patch >= 1 && options.patch <= N && options.stride >= 1);
  AOS_DEMAND(action >= 0 && action < model.shape.actions && h.size() == model.shape.hidden && c.size() == h.size());
  const int positions = (N - options.patch) / options.stride + 1;
  const int batch = 1 + positions * positions;
  // Column 0 the image, then one column per patch position, row-major.
  Eigen::MatrixXf x(F, batch);
  const Eigen::Map<const Eigen::VectorXf> whole(image, F);
  x.colwise() = whole;
  Eigen::VectorXf mean = Eigen::VectorXf::Zero(C);
  for (int i = 0; i < N * N; ++i) mean += whole.segment(static_cast<Eigen::Index>(i) * C, C);
  mean /= static_cast<float>(N * N);
  for (int py = 0; py < positions; ++py) {
    for (int px = 0; px < positions; ++px) {
      auto col = x.col(1 + px + positions * py);
      for (int y = py * options.stride; y < py * options.stride + options.patch; ++y) {
        for (int xx = px * options.stride; xx < px * options.stride + options.patch; ++xx) {
          col.segment(static_cast<Eigen::Index>(C) * (xx + N * y), C) = mean;
        }
      }
    }
  }
  PlannerNetwork<float> net(model.shape, batch, 1);
  net.begin_segment(h.replicate(1, batch), c.replicate(1, batch));
  const std::vector<int> targets(static_cast<size_t>(batch), target), times(static_cast<size_t>(batch), time);
  const std::vector<std::uint8_t> reset(static_cast<size_t>(batch), 0);
  net.forward_step(model.parameters.data(), 0, x, targets.data(), times.data(), reset.data());
  OcclusionMap out;
  out.probability = softmax_at(net.logits(0).col(0), action);
  Eigen::MatrixXf sum = Eigen::MatrixXf::Zero(N, N), count = Eigen::MatrixXf::Zero(N, N);
  for (int py = 0; py < positions; ++py) {
    for (int px = 0; px < positions; ++px) {
      const float drop = out.probability - softmax_at(net.logits(0).col(1 + px + positions * py), action);
      sum.block(py * options.stride, px * options.stride, options.patch, options.patch).array() += drop;
      count.block(py * options.stride, px * options.stride, options.patch, options.patch).array() += 1.0f;
    }
  }
  out.drop = (count.array() > 0.0f).select(sum.array() / count.array().max(1.0f), 0.0f).matrix();
  return out;
}

std::vector<std::uint8_t> occlusion_figure_png(const PlannerModel& model, const benchmark::Sample& sample,
                                               const benchmark::EpisodeRecord& record,
                                               const OcclusionFigureOptions& options) {
  check_model(model);
  if (record.sample_id != sample.id) throw InputError("episode " + record.sample_id + ": drawn with sample " + sample.id);
  if (record.steps.empty()) throw InputError("episode " + record.sample_id + ": no steps");
  const int n = std::min<int>(static_cast<int>(record.steps.size()), record.stop_step.value_or(options.budget));
  const std::vector<int> shown = benchmark::key_steps(n, options.key_frames);
  const int C = model.shape.image_channels, target = detect::class_index(sample.target);

  sim::Env env;
  const benchmark::EpisodeSpec spec = benchmark::episode_spec(sample);
  sim::Observation o = env.reset(spec.scene, spec.start);
  Stepper stepper(model);
  std::vector<float> image(static_cast<size_t>(model.shape.features));
  struct Panel {
    cv::Mat image;
    OcclusionMap map;
    int t;
    std::string action;
  };
  std::vector<Panel> panels;
  for (int t = 1; t <= n; ++t) {
    const benchmark::StepRecord& step = record.steps[static_cast<size_t>(t - 1)];
    encode_image(o, C, image.data());
    const int time = std::min(t - 1, model.shape.max_steps - 1);
    int action = -1;  // none after the last step
    if (!step.action.empty()) {
      const std::optional<sim::Action> a = sim::action_from_name(step.action);
      if (!a) {
        throw InputError("episode " + record.sample_id + ": step " + std::to_string(t) + ": unknown action '" +
                         step.action + "'");
      }
      action = static_cast<int>(*a);
    }
    if (std::find(shown.begin(), shown.end(), t) != shown.end() && action >= 0) {
      panels.push_back({image_bgr(image.data(), C, options.scale),
                        occlusion_map(model, image.data(), target, stepper.h.col(0), stepper.c.col(0), time, action,
                                      options.occlusion),
                        t, step.action});
    }
    stepper.step(model, image, target, time);
    stepper.h = stepper.net.h(0);
    stepper.c = stepper.net.c(0);
    if (t == n || action < 0) break;
    const sim::StepResult r = env.step(static_cast<sim::Action>(action));
    if (r.collided != step.collided || r.failed != step.failed) {
      throw InputError("episode " + record.sample_id + ": step " + std::to_string(t) + ": " + step.action +
                       " does not replay as recorded (a log of another benchmark or planner?)");
    }
    o = r.observation;
  }
  if (panels.empty()) throw InputError("episode " + record.sample_id + ": no step with an action to explain");

  // Each map scaled to the figure's largest drop, so that the panels compare.
  float peak = 0.0f;
  for (const Panel& p : panels) peak = std::max(peak, p.map.drop.maxCoeff());
  const int side = N * options.scale, caption = 34, gap = 6, header = 42;
  const int width = static_cast<int>(panels.size()) * (side + gap) + gap;
  cv::Mat figure(header + 2 * side + caption + 2 * gap, width, CV_8UC3, cv::Scalar(255, 255, 255));
  const benchmark::EpisodeOutcome outcome = benchmark::evaluate(record, options.budget);
  char line[256];
  std::snprintf(line, sizeof line, "%s  target %s  %s at T=%d (%d steps)", record.sample_id.c_str(),
                std::string(sim::category_name(sample.target)).c_str(), outcome.success ? "found" : "not found",
                options.budget, outcome.length);
  put_text(figure, line, cv::Point(gap, 16), 0.45);
  std::snprintf(line, sizeof line, "top: the 64 x 64 image the CNN sees; bottom: the drop of p(action taken) when a "
                "%d px patch is greyed (red = %.3f)", options.occlusion.patch, peak);
  put_text(figure, line, cv::Point(gap, 34), 0.38);
  for (size_t i = 0; i < panels.size(); ++i) {
    const int x0 = gap + static_cast<int>(i) * (side + gap);
    panels[i].image.copyTo(figure(cv::Rect(x0, header, side, side)));
    overlay(panels[i].image, panels[i].map.drop, peak, options.scale).copyTo(figure(cv::Rect(x0, header + side + gap, side, side)));
    std::snprintf(line, sizeof line, "t=%d %s", panels[i].t, panels[i].action.c_str());
    put_text(figure, line, cv::Point(x0, header + 2 * side + gap + 14));
    std::snprintf(line, sizeof line, "p=%.2f", panels[i].map.probability);
    put_text(figure, line, cv::Point(x0, header + 2 * side + gap + 29));
  }
  std::vector<std::uint8_t> png;
  cv::imencode(".png", figure, png);
  return png;
}

}  // namespace aos::plan
