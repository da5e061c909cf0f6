#include "train/planner_training.h"

#include "train/baselines/td_rl_targets.h"

#include <algorithm>
#include <cstdio>
#include <sstream>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "src/benchmark/evaluation.h"
#include "src/common/atomic_file.h"
#include "src/common/error.h"
#include "src/common/text_file.h"
#include "src/plan/planner_policy.h"

namespace aos::train {

std::filesystem::path checkpoint_path(const std::filesystem::path& out) {
  return std::filesystem::path(out.string() + ".ckpt");
}

std::filesystem::path journal_path(const std::filesystem::path& out) {
  return std::filesystem::path(out.string() + ".journal");
}

namespace {
std::filesystem::path beside(const std::filesystem::path& out, const std::string& suffix) {
  std::filesystem::path p = out;
  p.replace_filename(out.stem().string() + suffix);
  return p;
}
}  // namespace

std::filesystem::path curves_csv_path(const std::filesystem::path& out) { return beside(out, "_curves.csv"); }
std::filesystem::path curves_png_path(const std::filesystem::path& out) { return beside(out, "_curves.png"); }

plan::PlannerModel checkpoint_model(const std::filesystem::path& checkpoint) {
  const plan::FloatArrayFile f = plan::read_float_array_file(checkpoint, "AOSPCKP1");
  const std::string source = checkpoint.string();
  if (!f.header.contains("model")) throw InputError(source + ": field 'model': missing");
  return plan::planner_model_from(f, f.header["model"], source);
}

plan::PlannerModel with_stop_action(const plan::PlannerModel& model, float stop_bias) {
  if (model.stop_action || model.shape.actions != 8) throw InputError("--init: the model already has a stop action");
  plan::PlannerModel out = model;
  out.stop_action = true;
  out.shape.actions = 9;
  const plan::PlannerNetwork<float> from(model.shape, 1, 1), to(out.shape, 1, 1);
  out.parameters.assign(static_cast<size_t>(to.parameter_count()), 0.0f);
  // Everything before the policy head has the same layout.
  std::copy_n(model.parameters.begin(), from.policy_head.offset, out.parameters.begin());
  const int in = from.policy_head.in;
  for (int c = 0; c < in; ++c) {  // W, column-major: 8 rows -> 9 rows
    for (int r = 0; r < 8; ++r) {
      out.parameters[static_cast<size_t>(to.policy_head.offset + c * 9 + r)] =
          model.parameters[static_cast<size_t>(from.policy_head.offset + c * 8 + r)];
    }
  }
  for (int r = 0; r < 8; ++r) {
    out.parameters[static_cast<size_t>(to.policy_head.offset + 9 * in + r)] =
        model.parameters[static_cast<size_t>(from.policy_head.offset + 8 * in + r)];
  }
  out.parameters[static_cast<size_t>(to.policy_head.offset + 9 * in + 8)] = stop_bias;
  std::copy_n(model.parameters.begin() + from.value_head.offset, from.value_head.parameter_count(),
              out.parameters.begin() + to.value_head.offset);
  return out;
}

plan::PlannerModel initial_planner_model(const PlannerConfig& config, const std::string& detector_model_hash) {
  plan::PlannerModel m;
  m.shape = config.shape();
  m.encoder_version = config.encoder;
  m.stop_action = config.stop_action;
  m.config_hash = benchmark::hash_hex(config.canonical());
  m.detector_model_hash = detector_model_hash;
  m.stage = "init";
  const plan::PlannerNetwork<float> net(m.shape, 1, 1);
  m.parameters.assign(static_cast<size_t>(net.parameter_count()), 0.0f);
  net.initialise(m.parameters.data(), config.seed);
  return m;
}

plan::PlannerModel initial_planner_model(const PlannerConfig& config, const std::string& detector_model_hash,
                                         const std::vector<benchmark::Sample>& train,
                                         std::shared_ptr<const detect::DetectorModel> detector) {
  plan::PlannerModel m = initial_planner_model(config, detector_model_hash);
  if (m.shape.target_images) attach_target_images(m, train, std::move(detector), config.target_images_per_category);
  return m;
}

std::vector<benchmark::Sample> validation_subset(const std::vector<benchmark::Sample>& val, int count) {
  std::vector<benchmark::Sample> out;
  if (count <= 0 || val.empty()) return out;
  const size_t n = std::min(val.size(), static_cast<size_t>(count));
  for (size_t i = 0; i < n; ++i) out.push_back(val[i * val.size() / n]);
  return out;
}

double validation_recall(const plan::PlannerModel& model, std::shared_ptr<const detect::DetectorModel> detector,
                         const std::vector<benchmark::Sample>& val, int threads) {
  return validation_recall(model, std::move(detector), val, threads, nullptr);
}

double validation_recall(const plan::PlannerModel& model, std::shared_ptr<const detect::DetectorModel> detector,
                         const std::vector<benchmark::Sample>& val, int threads, ValidationCache* cache) {
  benchmark::EvaluationOptions options;
  options.policy = "learned";
  options.detector = "learned";
  options.stop = model.stop_action ? "policy" : "learned";
  options.threads = threads;
  std::shared_ptr<plan::PlannerModel> copy;
  if (cache != nullptr && cache->model != nullptr) {
    AOS_DEMAND(cache->model->shape == model.shape && cache->model->stop_action == model.stop_action);
    *cache->model = model;  // in place: the kept policies read it (the same size, no allocation)
    copy = cache->model;
  } else {
    copy = std::make_shared<plan::PlannerModel>(model);
    if (cache != nullptr) cache->model = copy;
  }
  std::shared_ptr<const plan::PlannerModel> planner = copy;
  options.make_learned = [detector, planner] {
    auto shared = std::make_shared<detect::ObjectDetector>(detector);
    detect::LearnedAgentParts parts = detect::make_learned_detector_and_stop(detector, shared);
    return benchmark::AgentParts{std::move(parts.detector), std::move(parts.stop),
                                 std::make_unique<plan::PlannerPolicy>(planner, shared)};
  };
  options.make_policy = [planner, detector] { return std::make_unique<plan::PlannerPolicy>(planner, detector); };
  const std::vector<benchmark::EpisodeRecord> records =
      benchmark::run_samples(val, options, cache != nullptr ? &cache->workers : nullptr);
  return benchmark::compute_metrics(records, 30, "", {0, 1}).recall.value;
}

nlohmann::json curves_json(const std::vector<CurvePoint>& points) {
  nlohmann::json j = nlohmann::json::array();
  for (const CurvePoint& p : points) {
    j.push_back({p.stage, p.env_steps, p.updates, p.seconds, p.mean_return, p.success_rate, p.mean_length, p.val_recall});
  }
  return j;
}

std::vector<CurvePoint> curves_from_json(const nlohmann::json& j) {
  std::vector<CurvePoint> points;
  for (const auto& e : j) {
    points.push_back({e.at(0).get<std::string>(), e.at(1).get<std::int64_t>(), e.at(2).get<std::int64_t>(),
                      e.at(3).get<double>(), e.at(4).get<double>(), e.at(5).get<double>(), e.at(6).get<double>(),
                      e.at(7).get<double>()});
  }
  return points;
}

void write_curves(const std::filesystem::path& out, const std::vector<CurvePoint>& points) {
  std::ostringstream csv;
  csv << "stage,env_steps,updates,seconds,mean_return,success_rate,mean_length,val_recall_30\n";
  char line[256];
  for (const CurvePoint& p : points) {
    std::snprintf(line, sizeof line, "%s,%lld,%lld,%.1f,%.6f,%.3f,%.3f,%.3f\n", p.stage.c_str(),
                  static_cast<long long>(p.env_steps), static_cast<long long>(p.updates), p.seconds, p.mean_return,
                  p.success_rate, p.mean_length, p.val_recall);
    csv << line;
  }
  write_file_atomically(curves_csv_path(out), csv.str());

  // Three panels against env steps (A2C points) or imitation steps (bc / dagger points,
  // drawn at x = 0 and labelled): training return, training success %, val R@30 %.
  const int width = 900, height = 300, margin = 50;
  cv::Mat img(height, width, CV_8UC3, cv::Scalar(255, 255, 255));
  std::vector<const CurvePoint*> a2c;
  for (const CurvePoint& p : points) {
    if (p.stage == "a2c") a2c.push_back(&p);
  }
  const double x_max = a2c.empty() ? 1.0 : std::max<double>(1.0, static_cast<double>(a2c.back()->env_steps));
  struct Panel {
    const char* title;
    double lo, hi;
    double (*value)(const CurvePoint&);
  };
  const Panel panels[3] = {
      {"train return (last 200 episodes)", -1.5, 1.5, [](const CurvePoint& p) { return p.mean_return; }},
      {"train success %", 0.0, 100.0, [](const CurvePoint& p) { return p.success_rate; }},
      {"val R@30 %", 0.0, 100.0, [](const CurvePoint& p) { return p.val_recall; }},
  };
  const int panel_w = width / 3;
  for (int k = 0; k < 3; ++k) {
    const Panel& panel = panels[k];
    const int x0 = k * panel_w + margin, x1 = (k + 1) * panel_w - 10, y0 = margin - 20, y1 = height - margin;
    cv::rectangle(img, cv::Point(x0, y0), cv::Point(x1, y1), cv::Scalar(0, 0, 0), 1);
    cv::putText(img, panel.title, cv::Point(x0, y0 - 6), cv::FONT_HERSHEY_SIMPLEX, 0.42, cv::Scalar(0, 0, 0));
    auto at = [&](double x, double y) {
      const double fx = std::clamp(x / x_max, 0.0, 1.0), fy = std::clamp((y - panel.lo) / (panel.hi - panel.lo), 0.0, 1.0);
      return cv::Point(x0 + static_cast<int>(fx * (x1 - x0)), y1 - static_cast<int>(fy * (y1 - y0)));
    };
    char label[64];
    std::snprintf(label, sizeof label, "%.4g", panel.hi);
    cv::putText(img, label, cv::Point(x0 - 40, y0 + 10), cv::FONT_HERSHEY_SIMPLEX, 0.38, cv::Scalar(0, 0, 0));
    std::snprintf(label, sizeof label, "%.4g", panel.lo);
    cv::putText(img, label, cv::Point(x0 - 40, y1), cv::FONT_HERSHEY_SIMPLEX, 0.38, cv::Scalar(0, 0, 0));
    std::snprintf(label, sizeof label, "%.3g env steps", x_max);
    cv::putText(img, label, cv::Point(x1 - 110, y1 + 16), cv::FONT_HERSHEY_SIMPLEX, 0.38, cv::Scalar(0, 0, 0));
    cv::Point last(-1, -1);
    for (const CurvePoint* p : a2c) {
      const double v = panel.value(*p);
      if (k == 2 && v < 0) continue;
      const cv::Point q = at(static_cast<double>(p->env_steps), v);
      cv::circle(img, q, 2, cv::Scalar(180, 90, 30), cv::FILLED);
      if (last.x >= 0) cv::line(img, last, q, cv::Scalar(180, 90, 30), 1);
      last = q;
    }
    if (k == 2) {  // imitation points: val R@30 before A2C, at x = 0 in red
      for (const CurvePoint& p : points) {
        if (p.stage != "a2c" && p.val_recall >= 0) cv::circle(img, at(0, p.val_recall), 4, cv::Scalar(0, 0, 200), cv::FILLED);
      }
    }
  }
  cv::putText(img, "blue: A2C checkpoints; red: imitation (BC, DAgger rounds)", cv::Point(margin, height - 12),
              cv::FONT_HERSHEY_SIMPLEX, 0.42, cv::Scalar(0, 0, 160));
  std::vector<unsigned char> png;
  if (!cv::imencode(".png", img, png)) throw InputError(curves_png_path(out).string() + ": cannot encode PNG");
  write_file_atomically(curves_png_path(out), std::string(png.begin(), png.end()));
}

std::vector<CurvePoint> read_curves(const std::filesystem::path& csv) {
  const std::string text = read_text_file(csv);
  std::vector<CurvePoint> points;
  std::istringstream in(text);
  std::string line;
  int number = 0;
  while (std::getline(in, line)) {
    ++number;
    if (number == 1) {
      if (line.rfind("stage,env_steps,", 0) != 0) throw InputError(csv.string() + ":1: not a learning-curve CSV header");
      continue;
    }
    if (line.empty()) continue;
    CurvePoint p;
    char stage[32] = {0};
    long long steps = 0, updates = 0;
    if (std::sscanf(line.c_str(), "%31[^,],%lld,%lld,%lf,%lf,%lf,%lf,%lf", stage, &steps, &updates, &p.seconds,
                    &p.mean_return, &p.success_rate, &p.mean_length, &p.val_recall) != 8) {
      throw InputError(csv.string() + ":" + std::to_string(number) + ": expected 8 comma-separated fields");
    }
    p.stage = stage, p.env_steps = steps, p.updates = updates;
    points.push_back(p);
  }
  return points;
}

void write_comparison_plot(const std::filesystem::path& png,
                           const std::vector<std::pair<std::string, std::vector<CurvePoint>>>& runs) {
  const int width = 900, height = 340, margin = 50;
  cv::Mat img(height, width, CV_8UC3, cv::Scalar(255, 255, 255));
  double x_max = 1.0;
  for (const auto& [label, points] : runs) {
    for (const CurvePoint& p : points) x_max = std::max(x_max, static_cast<double>(p.env_steps));
  }
  const cv::Scalar colours[] = {{180, 90, 30}, {30, 30, 200}, {40, 150, 40}, {150, 40, 150}, {0, 140, 220}};
  const int panel_w = width / 2;
  for (int k = 0; k < 2; ++k) {
    const int x0 = k * panel_w + margin, x1 = (k + 1) * panel_w - 10, y0 = margin - 20, y1 = height - margin - 30;
    cv::rectangle(img, cv::Point(x0, y0), cv::Point(x1, y1), cv::Scalar(0, 0, 0), 1);
    cv::putText(img, k == 0 ? "val R@30 % (validation subset)" : "train success % (last 200 episodes)",
                cv::Point(x0, y0 - 6), cv::FONT_HERSHEY_SIMPLEX, 0.42, cv::Scalar(0, 0, 0));
    auto at = [&](double x, double y) {
      return cv::Point(x0 + static_cast<int>(std::clamp(x / x_max, 0.0, 1.0) * (x1 - x0)),
                       y1 - static_cast<int>(std::clamp(y / 100.0, 0.0, 1.0) * (y1 - y0)));
    };
    for (int g = 0; g <= 4; ++g) {
      cv::line(img, at(0, 25 * g), at(x_max, 25 * g), cv::Scalar(225, 225, 225), 1);
      cv::putText(img, std::to_string(25 * g), at(0, 25 * g) + cv::Point(-28, 4), cv::FONT_HERSHEY_SIMPLEX, 0.38,
                  cv::Scalar(0, 0, 0));
    }
    char label[64];
    std::snprintf(label, sizeof label, "%.3g env steps", x_max);
    cv::putText(img, label, cv::Point(x1 - 110, y1 + 16), cv::FONT_HERSHEY_SIMPLEX, 0.38, cv::Scalar(0, 0, 0));
    for (size_t r = 0; r < runs.size(); ++r) {
      const cv::Scalar colour = colours[r % 5];
      cv::Point last(-1, -1);
      for (const CurvePoint& p : runs[r].second) {
        const double v = k == 0 ? p.val_recall : p.success_rate;
        if (v < 0) continue;
        const cv::Point q = at(static_cast<double>(p.env_steps), v);
        cv::circle(img, q, p.stage == "a2c" ? 2 : 4, colour, cv::FILLED);
        if (last.x >= 0 && p.stage == "a2c") cv::line(img, last, q, colour, 1);
        last = q;
      }
    }
  }
  int x = margin;
  for (size_t r = 0; r < runs.size(); ++r) {
    cv::putText(img, runs[r].first, cv::Point(x, height - 18), cv::FONT_HERSHEY_SIMPLEX, 0.45, colours[r % 5], 1);
    x += 20 + 9 * static_cast<int>(runs[r].first.size());
  }
  std::vector<unsigned char> bytes;
  if (!cv::imencode(".png", img, bytes)) throw InputError(png.string() + ": cannot encode PNG");
  write_file_atomically(png, std::string(bytes.begin(), bytes.end()));
}

}  // namespace aos::train
