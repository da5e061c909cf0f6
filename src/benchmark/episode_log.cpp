#include "src/benchmark/episode_log.h"

#include <cmath>
#include <cstdio>

#include <nlohmann/json.hpp>

#include "geometry/box_iou.h"
#include "src/benchmark/jsonl.h"
#include "src/common/error.h"
#include "src/common/text_file.h"
#include "src/sim/scene.h"

namespace aos::benchmark {

namespace {

using Json = nlohmann::ordered_json;

Json box_json(const geometry::OrientedBox& b) {
  // Boxes in logs are yaw boxes: yaw recovered from the rotation's first column.
  return internal::yaw_box_json(b, std::atan2(-b.rotation(2, 0), b.rotation(0, 0)));
}

}  // namespace

std::string episode_json_line(const EpisodeRecord& r) {
  Json j;
  j["sample_id"] = r.sample_id;
  j["difficulty"] = r.difficulty;
  if (!r.target.empty()) j["target"] = r.target;
  j["oracle_length"] = r.oracle_length;
  j["target_box"] = box_json(r.target_box);
  j["stop_step"] = r.stop_step ? Json(*r.stop_step) : Json(nullptr);
  Json actions = Json::array();
  Json steps = Json::array();
  for (const StepRecord& s : r.steps) {
    if (!s.action.empty()) actions.push_back(s.action);
    Json step;
    step["t"] = s.t;
    step["box"] = s.prediction ? box_json(*s.prediction) : Json(nullptr);
    step["iou"] = s.iou;
    step["confidence"] = s.confidence;
    if (!s.action.empty()) {
      step["collided"] = s.collided;
      step["failed"] = s.failed;
    }
    steps.push_back(step);
  }
  j["actions"] = actions;
  j["steps"] = steps;
  return j.dump();
}

std::vector<EpisodeRecord> parse_episode_log(std::string_view text, const std::string& source) {
  std::vector<EpisodeRecord> records;
  internal::for_each_json_line(text, source, [&](const Json& j, const std::string& where) {
    EpisodeRecord r;
    r.sample_id = j.at("sample_id").get<std::string>();
    r.difficulty = j.at("difficulty").get<std::string>();
    if (j.contains("target")) r.target = j.at("target").get<std::string>();  // optional: older logs lack it
    r.oracle_length = internal::integer_at<int>(j, "oracle_length", where);
    r.target_box = internal::yaw_box_from_json(j.at("target_box"), where + ": target_box");
    if (!j.at("stop_step").is_null()) r.stop_step = internal::integer_at<int>(j, "stop_step", where);
    const auto& actions = j.at("actions");
    int index = 0;
    for (const auto& s : j.at("steps")) {
      StepRecord step;
      step.t = internal::integer_at<int>(s, "t", where);
      if (!s.at("box").is_null()) {
        step.prediction = internal::yaw_box_from_json(s.at("box"), where + ": step " + std::to_string(step.t) + " box");
      }
      step.iou = s.at("iou").get<double>();
      step.confidence = s.at("confidence").get<double>();
      // Action i was taken after step i + 1; the last step has none. Its outcome flags are
      // optional (logs written before they existed have none).
      if (index < static_cast<int>(actions.size())) step.action = actions[index].get<std::string>();
      if (s.contains("collided")) step.collided = s.at("collided").get<bool>();
      if (s.contains("failed")) step.failed = s.at("failed").get<bool>();
      ++index;
      r.steps.push_back(step);
    }
    if (r.stop_step && (*r.stop_step < 1 || *r.stop_step > static_cast<int>(r.steps.size()))) {
      throw InputError(where + ": stop_step " + std::to_string(*r.stop_step) + " is outside 1.." +
                       std::to_string(r.steps.size()));
    }
    records.push_back(std::move(r));
  });
  return records;
}

std::vector<EpisodeRecord> read_episode_log(const std::filesystem::path& path) {
  return parse_episode_log(read_text_file(path), path.string());
}

int rescore_exact(std::vector<EpisodeRecord>& records) {
  int changed = 0;
  for (EpisodeRecord& r : records) {
    for (StepRecord& s : r.steps) {
      const double iou = s.prediction ? geometry::box_iou_exact(*s.prediction, r.target_box).iou : 0.0;
      if (std::abs(iou - s.iou) > 1e-12) ++changed;
      s.iou = iou;
    }
  }
  return changed;
}

std::vector<int> parse_budgets(const std::string& text) {
  std::vector<int> budgets;
  for (size_t start = 0;;) {
    const size_t comma = text.find(',', start);
    const std::string item = text.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
    size_t used = 0;
    int t = 0;
    try {
      t = std::stoi(item, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used == 0 || used != item.size() || t < 1) {
      throw InputError("--T: expected positive integers like 10,20,30, got '" + text + "'");
    }
    budgets.push_back(t);
    if (comma == std::string::npos) return budgets;
    start = comma + 1;
  }
}

const std::vector<std::string>& report_subsets() {
  static const std::vector<std::string> subsets = [] {
    std::vector<std::string> s = {"all", "easy", "moderate", "hard"};
    for (const sim::Category c : sim::target_categories()) s.emplace_back(sim::category_name(c));
    return s;
  }();
  return subsets;
}

std::string metrics_table(const std::vector<EpisodeRecord>& records, const std::vector<int>& budgets,
                          bool by_category) {
  std::string out = "| T | subset | episodes | R (%) | 95% CI | MIoU (%) | MEL | SPL (%) | stop error (%) |\n"
                    "|---|---|---|---|---|---|---|---|---|\n";
  const std::vector<std::string>& subsets = report_subsets();
  const size_t rows = by_category ? subsets.size() : kSubsetsBeforeCategories;
  char row[256];
  for (const int T : budgets) {
    for (size_t i = 0; i < rows; ++i) {
      const std::string& subset = subsets[i];
      const Metrics m = compute_metrics(records, T, subset);
      if (m.episodes == 0) continue;
      std::snprintf(row, sizeof row, "| %d | %s | %d | %.2f | [%.2f, %.2f] | %.2f | %.2f | %.2f | %.2f |\n", T, subset.c_str(),
                    m.episodes, m.recall.value, m.recall.ci_low, m.recall.ci_high, m.miou.value, m.mel.value,
                    m.spl.value, m.stop_error_rate.value);
      out += row;
    }
  }
  return out;
}

}  // namespace aos::benchmark
