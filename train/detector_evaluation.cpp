#include "train/detector_evaluation.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "src/common/atomic_file.h"
#include "src/common/error.h"
#include "src/detect/detector.h"

namespace aos::train {

namespace {

constexpr double kSuccess = 0.25;

struct Bin {
  std::string name;
  std::function<bool(const ViewResult&)> member;
};

std::vector<Bin> bins() {
  std::vector<Bin> b;
  b.push_back({"all", [](const ViewResult&) { return true; }});
  for (const sim::Category c : sim::target_categories()) {
    b.push_back({std::string(sim::category_name(c)), [c](const ViewResult& v) { return v.target == c; }});
  }
  const double d[] = {0.0, 1.0, 1.5, 2.0, 2.5, 100.0};
  for (int k = 0; k < 5; ++k) {
    char name[48];
    if (k < 4) std::snprintf(name, sizeof name, "distance %.1f-%.1f m", d[k], d[k + 1]);
    else std::snprintf(name, sizeof name, "distance >= %.1f m", d[k]);
    b.push_back({name, [lo = d[k], hi = d[k + 1]](const ViewResult& v) { return v.distance_m >= lo && v.distance_m < hi; }});
  }
  const double f[] = {0.0, 0.25, 0.5, 0.75, 1.01};
  for (int k = 0; k < 4; ++k) {
    char name[48];
    std::snprintf(name, sizeof name, "visible %.2f-%.2f", f[k], std::min(1.0, f[k + 1]));
    b.push_back({name, [lo = f[k], hi = f[k + 1]](const ViewResult& v) {
                   return v.visible_fraction >= lo && v.visible_fraction < hi;
                 }});
  }
  return b;
}

// The views' proposal confusion counts summed: [label * kClassCount + argmax].
std::array<long, detect::kClassCount * detect::kClassCount> total_confusion(const std::vector<ViewResult>& views) {
  std::array<long, detect::kClassCount * detect::kClassCount> m{};
  for (const auto& v : views) {
    for (size_t i = 0; i < m.size(); ++i) m[i] += v.confusion[i];
  }
  return m;
}

std::vector<ViewResult> select(const std::vector<ViewResult>& views, const Bin& bin) {
  std::vector<ViewResult> out;
  for (const auto& v : views) {
    if (bin.member(v)) out.push_back(v);
  }
  return out;
}

}  // namespace

DetectorEvaluation evaluate_detector(const detect::DetectorModel& model, const std::vector<benchmark::Sample>& samples,
                                     int threads, const std::function<void(int, int)>& progress) {
  return DetectorEvaluation{evaluate_at_oracle_views(model, samples, threads, progress)};
}

EvaluationSummary summarise(const std::vector<ViewResult>& views) {
  EvaluationSummary s;
  s.views = static_cast<int>(views.size());
  if (views.empty()) return s;
  int hits = 0, agree = 0, detections = 0;
  double iou = 0, mae = 0;
  std::vector<std::pair<double, bool>> ranked;
  for (const auto& v : views) {
    hits += v.iou > kSuccess;
    iou += v.iou;
    agree += (v.confidence > kSuccess) == (v.iou > kSuccess);
    if (v.detected) {
      ++detections;
      mae += std::abs(v.confidence - v.iou);
      ranked.push_back({v.confidence, v.iou > kSuccess});
    }
  }
  s.recall = 100.0 * hits / views.size();
  s.mean_iou = iou / views.size();
  s.stop_agreement = 100.0 * agree / views.size();
  s.confidence_mae = detections ? mae / detections : 0.0;
  // AP@0.25: one true box per view; all-point interpolated precision-recall area.
  std::stable_sort(ranked.begin(), ranked.end(), [](const auto& a, const auto& b) { return a.first > b.first; });
  std::vector<double> precision, recall;
  int tp = 0;
  for (size_t i = 0; i < ranked.size(); ++i) {
    tp += ranked[i].second;
    precision.push_back(static_cast<double>(tp) / (i + 1));
    recall.push_back(static_cast<double>(tp) / views.size());
  }
  for (int i = static_cast<int>(precision.size()) - 2; i >= 0; --i) precision[i] = std::max(precision[i], precision[i + 1]);
  double ap = 0, last_recall = 0;
  for (size_t i = 0; i < precision.size(); ++i) {
    ap += (recall[i] - last_recall) * precision[i];
    last_recall = recall[i];
  }
  s.ap = 100.0 * ap;
  return s;
}

std::string evaluation_table(const DetectorEvaluation& e) {
  std::string out = "| views | subset | recall@0.25 % | mean IoU | AP@0.25 % | stop agreement % | |conf - IoU| |\n"
                    "|---|---|---|---|---|---|---|\n";
  for (const Bin& b : bins()) {
    const auto subset = select(e.views, b);
    if (subset.empty()) continue;
    const EvaluationSummary s = summarise(subset);
    char line[256];
    std::snprintf(line, sizeof line, "| %d | %s | %.1f | %.3f | %.1f | %.1f | %.3f |\n", s.views, b.name.c_str(), s.recall,
                  s.mean_iou, s.ap, s.stop_agreement, s.confidence_mae);
    out += line;
  }
  // Confusion matrix of the classifier over labelled proposals (rows: label).
  const auto m = total_confusion(e.views);
  out += "\nClassifier confusion over labelled proposals (rows: label, columns: argmax):\n\n| label |";
  const char* names[] = {"Box", "Newspaper", "GarbageCan", "WateringCan", "HousePlant", "Statue", "other"};
  for (const char* n : names) out += std::string(" ") + n + " |";
  out += "\n|---|---|---|---|---|---|---|---|\n";
  for (int r = 0; r < detect::kClassCount; ++r) {
    out += std::string("| ") + names[r] + " |";
    for (int c = 0; c < detect::kClassCount; ++c) {
      out += ' ';
      out += std::to_string(m[r * detect::kClassCount + c]);  // (appended in parts: GCC 12 -Wrestrict)
      out += " |";
    }
    out += "\n";
  }
  return out;
}

namespace {

nlohmann::ordered_json summary_json(const EvaluationSummary& s) {
  nlohmann::ordered_json j;
  j["views"] = s.views;
  j["recall_at_0.25"] = s.recall;
  j["mean_iou"] = s.mean_iou;
  j["ap_at_0.25"] = s.ap;
  j["stop_agreement"] = s.stop_agreement;
  j["confidence_mae"] = s.confidence_mae;
  return j;
}

}  // namespace

std::string evaluation_json(const DetectorEvaluation& e, const std::string& split, const std::string& model_path) {
  nlohmann::ordered_json j;
  j["split"] = split;
  j["model"] = model_path;
  nlohmann::ordered_json subsets = nlohmann::ordered_json::object();
  for (const Bin& b : bins()) {
    const auto subset = select(e.views, b);
    if (!subset.empty()) subsets[b.name] = summary_json(summarise(subset));
  }
  j["subsets"] = subsets;
  const auto m = total_confusion(e.views);
  nlohmann::ordered_json rows = nlohmann::ordered_json::array();
  for (int r = 0; r < detect::kClassCount; ++r) {
    nlohmann::ordered_json row = nlohmann::ordered_json::array();
    for (int c = 0; c < detect::kClassCount; ++c) row.push_back(m[r * detect::kClassCount + c]);
    rows.push_back(row);
  }
  j["confusion"] = rows;
  nlohmann::ordered_json views = nlohmann::ordered_json::array();
  for (const auto& v : e.views) {
    nlohmann::ordered_json x;
    x["sample_id"] = v.sample_id;
    x["target"] = std::string(sim::category_name(v.target));
    x["detected"] = v.detected;
    x["iou"] = v.iou;
    x["confidence"] = v.confidence;
    x["probability"] = v.probability;
    x["distance_m"] = v.distance_m;
    x["visible_fraction"] = v.visible_fraction;
    views.push_back(x);
  }
  j["views"] = views;
  return j.dump(1) + "\n";
}

std::string with_val_metrics(const std::string& metadata_json, const DetectorEvaluation& e) {
  nlohmann::ordered_json j = nlohmann::ordered_json::parse(metadata_json);
  j["val_oracle_views"] = summary_json(summarise(e.views));
  return j.dump();
}

void write_calibration_plot(const DetectorEvaluation& e, const std::filesystem::path& path) {
  const int size = 480, margin = 50, span = size - 2 * margin;
  cv::Mat img(size, size, CV_8UC3, cv::Scalar(255, 255, 255));
  auto at = [&](double x, double y) {
    return cv::Point(margin + static_cast<int>(std::lround(std::clamp(x, 0.0, 1.0) * span)),
                     size - margin - static_cast<int>(std::lround(std::clamp(y, 0.0, 1.0) * span)));
  };
  cv::rectangle(img, at(0, 0), at(1, 1), cv::Scalar(0, 0, 0), 1);
  cv::line(img, at(0, 0), at(1, 1), cv::Scalar(160, 160, 160), 1);
  cv::line(img, at(kSuccess, 0), at(kSuccess, 1), cv::Scalar(200, 200, 255), 1);
  cv::line(img, at(0, kSuccess), at(1, kSuccess), cv::Scalar(200, 200, 255), 1);
  for (const auto& v : e.views) {
    if (v.detected) cv::circle(img, at(v.confidence, v.iou), 2, cv::Scalar(200, 120, 40), cv::FILLED);
  }
  // Binned means of the true IoU by predicted IoU.
  std::array<double, 10> sum{}, count{};
  for (const auto& v : e.views) {
    if (!v.detected) continue;
    const int b = std::clamp(static_cast<int>(v.confidence * 10), 0, 9);
    sum[b] += v.iou, count[b] += 1;
  }
  cv::Point last(-1, -1);
  for (int b = 0; b < 10; ++b) {
    if (count[b] < 3) continue;
    const cv::Point p = at((b + 0.5) / 10, sum[b] / count[b]);
    cv::circle(img, p, 5, cv::Scalar(0, 0, 200), cv::FILLED);
    if (last.x >= 0) cv::line(img, last, p, cv::Scalar(0, 0, 200), 2);
    last = p;
  }
  for (int t = 0; t <= 4; ++t) {
    char label[8];
    std::snprintf(label, sizeof label, "%.2f", t / 4.0);
    cv::putText(img, label, at(t / 4.0, 0) + cv::Point(-14, 18), cv::FONT_HERSHEY_SIMPLEX, 0.4, cv::Scalar(0, 0, 0));
    cv::putText(img, label, at(0, t / 4.0) + cv::Point(-44, 4), cv::FONT_HERSHEY_SIMPLEX, 0.4, cv::Scalar(0, 0, 0));
  }
  cv::putText(img, "predicted IoU (controller)", cv::Point(margin + 90, size - 12), cv::FONT_HERSHEY_SIMPLEX, 0.5,
              cv::Scalar(0, 0, 0));
  cv::putText(img, "true IoU", cv::Point(6, margin - 14), cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(0, 0, 0));
  cv::putText(img, "blue: detections, red: binned mean", cv::Point(size - margin - 250, margin - 14), cv::FONT_HERSHEY_SIMPLEX,
              0.45, cv::Scalar(0, 0, 160));
  std::vector<unsigned char> png;
  if (!cv::imencode(".png", img, png)) throw InputError(path.string() + ": cannot encode PNG");
  write_file_atomically(path, std::string_view(reinterpret_cast<const char*>(png.data()), png.size()));
}

}  // namespace aos::train
