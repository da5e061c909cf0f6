#include "src/benchmark/episode_figure.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <map>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "src/benchmark/evaluation.h"
#include "src/common/error.h"
#include "src/sim/env.h"
#include "src/sim/image_io.h"

namespace aos::benchmark {

namespace {

const cv::Scalar kGood(60, 200, 60);      // B G R: a prediction with IoU > 0.25
const cv::Scalar kBad(0, 140, 255);       // orange: a prediction that is not
const cv::Scalar kInk(30, 30, 30);
const cv::Scalar kPaper(255, 255, 255);
constexpr int kCaption = 46;              // pixels of text under each frame
constexpr int kTitle = 34;
constexpr int kGap = 8;

cv::Mat rgb_to_bgr(const sim::Observation& o) {
  cv::Mat image(o.height, o.width, CV_8UC3);
  for (int i = 0; i < o.width * o.height; ++i) {
    image.data[3 * i] = o.rgb[3 * i + 2];
    image.data[3 * i + 1] = o.rgb[3 * i + 1];
    image.data[3 * i + 2] = o.rgb[3 * i];
  }
  return image;
}

// The box's 12 edges projected into the frame, each clipped at a plane 5 cm in front of
// the camera (camera frame: x right, y down, z along the optical axis).
void draw_projected_box(cv::Mat& image, const sim::Observation& o, const geometry::OrientedBox& box,
                        const cv::Scalar& color) {
  const auto corners = box.corners();
  const Eigen::Isometry3d X_CW = o.X_WC.inverse();
  std::array<Eigen::Vector3d, 8> c;
  for (int i = 0; i < 8; ++i) c[i] = X_CW * corners[i];
  const double f = o.intrinsics.focal_px(), cx = 0.5 * o.width, cy = 0.5 * o.height, near = 0.05;
  auto pixel = [&](const Eigen::Vector3d& p) {
    return cv::Point2d(f * p.x() / p.z() + cx - 0.5, f * p.y() / p.z() + cy - 0.5);
  };
  // corners()' order (pytorch3d's): 0-3 the face at local z = 0, 4-7 the face at z = 1.
  static constexpr int kEdges[12][2] = {{0, 1}, {1, 2}, {2, 3}, {3, 0}, {4, 5}, {5, 6},
                                        {6, 7}, {7, 4}, {0, 4}, {1, 5}, {2, 6}, {3, 7}};
  for (const auto& e : kEdges) {
    Eigen::Vector3d a = c[e[0]], b = c[e[1]];
    if (a.z() < near && b.z() < near) continue;
    if (a.z() < near) a = a + (b - a) * ((near - a.z()) / (b.z() - a.z()));
    if (b.z() < near) b = b + (a - b) * ((near - b.z()) / (a.z() - b.z()));
    cv::Point2d pa = pixel(a), pb = pixel(b);
    // Keep the coordinates in range for drawing (cv::clipLine clips to the image).
    const cv::Rect frame(0, 0, image.cols, image.rows);
    cv::Point ia(static_cast<int>(std::clamp(pa.x, -1e5, 1e5)), static_cast<int>(std::clamp(pa.y, -1e5, 1e5)));
    cv::Point ib(static_cast<int>(std::clamp(pb.x, -1e5, 1e5)), static_cast<int>(std::clamp(pb.y, -1e5, 1e5)));
    if (cv::clipLine(frame, ia, ib)) cv::line(image, ia, ib, color, 2, cv::LINE_AA);
  }
}

void put_text(cv::Mat& image, const std::string& text, cv::Point at, double scale, const cv::Scalar& color,
              int thickness = 1) {
  cv::putText(image, text, at, cv::FONT_HERSHEY_SIMPLEX, scale, color, thickness, cv::LINE_AA);
}

std::string fixed(double v, int digits) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.*f", digits, v);
  return buffer;
}

}  // namespace

std::vector<int> key_steps(int n, int key_frames) {
  AOS_DEMAND(n >= 1 && key_frames >= 1);
  const int k = std::min(n, key_frames);
  std::vector<int> steps;
  for (int i = 0; i < k; ++i) {
    const int t = k == 1 ? n : 1 + static_cast<int>(std::lround(static_cast<double>(i) * (n - 1) / (k - 1)));
    if (steps.empty() || t > steps.back()) steps.push_back(t);
  }
  return steps;
}

std::vector<std::uint8_t> episode_figure_png(const Sample& sample, const EpisodeRecord& record,
                                             const EpisodeFigureOptions& options) {
  if (record.sample_id != sample.id) {
    throw InputError("episode " + record.sample_id + ": drawn with sample " + sample.id);
  }
  if (record.steps.empty()) throw InputError("episode " + record.sample_id + ": no steps");
  const EpisodeOutcome outcome = evaluate(record, options.budget);
  const int n = std::min<int>(static_cast<int>(record.steps.size()), record.stop_step.value_or(options.budget));
  const std::vector<int> shown = key_steps(n, options.key_frames);

  // Replay: the frames of the shown steps and every pose up to step n.
  sim::Env env;
  const EpisodeSpec spec = episode_spec(sample);
  sim::Observation o = env.reset(spec.scene, spec.start);
  std::vector<sim::AgentPose> path = {o.pose};
  std::vector<cv::Mat> frames;
  std::vector<int> frame_steps;
  for (int t = 1; t <= n; ++t) {
    const StepRecord& step = record.steps[t - 1];
    if (std::find(shown.begin(), shown.end(), t) != shown.end()) {
      cv::Mat frame = rgb_to_bgr(o);
      if (step.prediction) draw_projected_box(frame, o, *step.prediction, step.iou > kSuccessIou ? kGood : kBad);
      frames.push_back(frame);
      frame_steps.push_back(t);
    }
    if (t == n || step.action.empty()) break;
    const auto action = sim::action_from_name(step.action);
    if (!action) {
      throw InputError("episode " + record.sample_id + ": step " + std::to_string(t) + ": unknown action '" +
                       step.action + "'");
    }
    const sim::StepResult r = env.step(*action);
    if (r.collided != step.collided || r.failed != step.failed) {
      throw InputError("episode " + record.sample_id + ": step " + std::to_string(t) + ": " + step.action +
                       " does not replay as recorded (a log of another benchmark?)");
    }
    o = r.observation;
    path.push_back(o.pose);
  }
  const int fw = frames.front().cols, fh = frames.front().rows;

  // The map, scaled to the frames' height (caption included), with the final prediction.
  const sim::Scene& scene = sim::EnvGroundTruth::scene(env);
  sim::TopdownMap map = sim::draw_topdown(scene, path, o.intrinsics.hfov_deg, 60);
  cv::Mat topdown(map.height, map.width, CV_8UC3, map.bgr.data());
  auto map_px = [&](double x, double z) {
    return cv::Point(static_cast<int>(std::lround((x - map.x0) * map.pixels_per_metre)),
                     static_cast<int>(std::lround((z - map.z0) * map.pixels_per_metre)));
  };
  const StepRecord& last = record.steps[n - 1];
  if (last.prediction) {
    const auto c = last.prediction->corners();
    // The footprint: the face at local y = 0 (corners 0, 1, 5, 4).
    std::vector<cv::Point> poly = {map_px(c[0].x(), c[0].z()), map_px(c[1].x(), c[1].z()), map_px(c[5].x(), c[5].z()),
                                   map_px(c[4].x(), c[4].z())};
    cv::polylines(topdown, std::vector<std::vector<cv::Point>>{poly}, true, outcome.success ? kGood : kBad, 3,
                  cv::LINE_AA);
  }
  // The frames' numbers where they were taken (one label per place: turns stay put).
  std::vector<std::pair<cv::Point, std::string>> labels;
  for (size_t i = 0; i < frame_steps.size(); ++i) {
    const sim::AgentPose& p = path[static_cast<size_t>(frame_steps[i] - 1)];
    const cv::Point at = map_px(p.x, p.z);
    if (!labels.empty() && labels.back().first == at) {
      labels.back().second.push_back(',');
      labels.back().second.append(std::to_string(i + 1));
    } else {
      labels.emplace_back(at, std::to_string(i + 1));
    }
  }
  for (const auto& [at, text] : labels) {
    // Right of the place, or left of it where the map ends.
    int baseline = 0;
    const cv::Size size = cv::getTextSize(text, cv::FONT_HERSHEY_SIMPLEX, 0.6, 2, &baseline);
    const int x = at.x + 8 + size.width < topdown.cols ? at.x + 8 : at.x - 8 - size.width;
    put_text(topdown, text, cv::Point(x, std::max(size.height + 2, at.y - 8)), 0.6, kInk, 2);
  }
  const int panel_h = fh + kCaption;
  const double scale = static_cast<double>(panel_h) / map.height;
  cv::Mat map_scaled;
  cv::resize(topdown, map_scaled, cv::Size(std::max(1, static_cast<int>(std::lround(map.width * scale))), panel_h), 0, 0,
             cv::INTER_AREA);

  // The canvas: a title, the frames with their captions, the map.
  const int k = static_cast<int>(frames.size());
  const int width = kGap + k * (fw + kGap) + map_scaled.cols + kGap;
  const int height = kTitle + panel_h + kGap;
  cv::Mat canvas(height, width, CV_8UC3, kPaper);
  std::string verdict = record.stop_step ? "stopped at step " + std::to_string(*record.stop_step)
                                         : "no stop by T = " + std::to_string(options.budget);
  verdict += outcome.success ? ", IoU " + fixed(last.iou, 2) + ": success" : ", IoU " + fixed(last.iou, 2) + ": failure";
  put_text(canvas, record.sample_id + "  target " + record.target + " (" + record.difficulty + ", oracle " +
                       std::to_string(record.oracle_length) + " actions)  " + verdict,
           cv::Point(kGap, 23), 0.6, kInk, 1);
  for (int i = 0; i < k; ++i) {
    const int x = kGap + i * (fw + kGap);
    frames[static_cast<size_t>(i)].copyTo(canvas(cv::Rect(x, kTitle, fw, fh)));
    const StepRecord& step = record.steps[static_cast<size_t>(frame_steps[static_cast<size_t>(i)] - 1)];
    const bool end = frame_steps[static_cast<size_t>(i)] == n;
    const std::string after = end ? (record.stop_step ? "Stop" : "budget ends") : step.action;
    put_text(canvas, std::to_string(i + 1) + ". t = " + std::to_string(step.t) + ", then " + after,
             cv::Point(x + 2, kTitle + fh + 18), 0.5, kInk, 1);
    const std::string scores = step.prediction
                                   ? "IoU " + fixed(step.iou, 2) + ", controller " + fixed(step.confidence, 2)
                                   : "no detection";
    put_text(canvas, scores, cv::Point(x + 2, kTitle + fh + 38), 0.5,
             step.prediction ? (step.iou > kSuccessIou ? kGood * 0.8 : kBad * 0.8) : kInk, 1);
  }
  map_scaled.copyTo(canvas(cv::Rect(kGap + k * (fw + kGap), kTitle, map_scaled.cols, map_scaled.rows)));
  std::vector<std::uint8_t> bytes;
  AOS_DEMAND(cv::imencode(".png", canvas, bytes, {cv::IMWRITE_PNG_COMPRESSION, 3}));
  return bytes;
}

std::vector<size_t> figure_episodes(const std::vector<EpisodeRecord>& records, int count, int budget, int min_steps) {
  std::map<std::string, std::vector<size_t>> wins, losses, short_wins;
  for (size_t i = 0; i < records.size(); ++i) {
    const EpisodeOutcome out = evaluate(records[i], budget);
    auto& pool = !out.success ? losses : out.length >= min_steps ? wins : short_wins;
    pool[records[i].target].push_back(i);
  }
  std::vector<size_t> chosen;
  for (auto* pool : {&wins, &losses, &short_wins}) {
    for (size_t round = 0; static_cast<int>(chosen.size()) < count; ++round) {
      bool any = false;
      for (const sim::Category c : sim::target_categories()) {
        const auto it = pool->find(std::string(sim::category_name(c)));
        if (it == pool->end() || round >= it->second.size()) continue;
        any = true;
        if (static_cast<int>(chosen.size()) < count) chosen.push_back(it->second[round]);
      }
      if (!any) break;
    }
  }
  return chosen;
}

}  // namespace aos::benchmark
