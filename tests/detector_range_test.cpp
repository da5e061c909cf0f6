// The detector at range: the report's bins and percentages on hand-made views, and the
// views themselves with the shipped model: the same results whatever the thread count,
// the oracle path's last view equal to the single-view evaluation at the oracle's final
// pose, and the failure stages nested as they must be.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "src/benchmark/sample.h"
#include "src/detect/detector_model.h"
#include "train/detector_range.h"
#include "train/detector_training.h"

namespace aos::train {
namespace {

RangeView view(sim::Category c, float distance, float visible, bool seen, float iou) {
  RangeView v;
  v.target = c;
  v.distance_m = distance;
  v.visible_fraction = visible;
  v.seen = seen;
  v.segmented = v.classified = seen;
  v.detected = iou > 0.0f;
  v.iou = iou;
  return v;
}

TEST(DetectorRange, BinsAndPercentagesOfHandMadeViews) {
  using sim::Category;
  const std::vector<RangeView> views = {
      view(Category::kStatue, 2.0f, 0.5f, true, 0.4f),    // 2-3 m (lower edge), half visible, recalled
      view(Category::kStatue, 2.99f, 1.0f, true, 0.1f),   // 2-3 m, seen, not recalled
      view(Category::kStatue, 2.5f, 0.9f, false, 0.0f),   // 2-3 m, missed
      view(Category::kStatue, 2.5f, 0.3f, true, 0.3f),    // partly visible
      view(Category::kBox, 0.5f, 0.0f, false, 0.2f),      // absent, but a (false) detection
      view(Category::kBox, 7.0f, 0.75f, true, 0.6f),      // >= 5 m
  };
  const RangeReport r = summarise_range(views, 2);
  EXPECT_EQ(r.samples, 2);
  EXPECT_EQ(r.views, 6);
  EXPECT_EQ(r.absent_views, 1);
  EXPECT_EQ(r.absent_detections, 1);
  const int statue = 5, box = 0, all = 6, half = 2, partly = 1, none = 0;
  const RangeCell& s = r.cells[statue][half][2];
  EXPECT_EQ(s.views, 3);
  EXPECT_EQ(s.seen, 2);
  EXPECT_EQ(s.recalled, 1);
  EXPECT_EQ(s.detected_overlapping, 2);
  EXPECT_NEAR(s.iou_sum, 0.5, 1e-6);
  EXPECT_EQ(r.cells[statue][partly][2].views, 1);
  EXPECT_EQ(r.cells[box][none][0].views, 1);
  EXPECT_EQ(r.cells[box][half][5].views, 1);
  EXPECT_EQ(r.cells[all][half][2].views, 3);
  EXPECT_EQ(r.cells[all][half][5].recalled, 1);
  EXPECT_EQ(visible_class(0.0f), VisibleClass::kNone);
  EXPECT_EQ(visible_class(0.49f), VisibleClass::kPartly);
  EXPECT_EQ(visible_class(0.5f), VisibleClass::kHalf);

  const auto j = nlohmann::json::parse(range_json(r, RangeViewOptions{}, "val", "m.json"));
  const auto& cell = j["categories"]["Statue"]["half"][2];
  EXPECT_EQ(cell["distance"], "2-3 m");
  EXPECT_EQ(cell["views"], 3);
  EXPECT_NEAR(cell["seen"].get<double>(), 200.0 / 3, 1e-9);
  EXPECT_NEAR(cell["recall_at_0.25"].get<double>(), 100.0 / 3, 1e-9);
  EXPECT_EQ(j["categories"]["Box"]["half"][5]["distance"], ">= 5 m");
  EXPECT_EQ(j["distance_bins_from_m"].size(), 6u);
  const std::string table = range_table(r);
  EXPECT_NE(table.find("| Statue | 3 | 66.7 | 66.7 | 66.7 | 33.3 | 0.167 |"), std::string::npos) << table;
}

std::vector<benchmark::Sample> val_samples() {
  const benchmark::BenchmarkConfig config;
  std::vector<benchmark::Sample> out;
  // Statue, watering can, box (categories change every `rooms` = 5 indices in val).
  for (const int i : {25, 16, 2}) out.push_back(benchmark::make_sample(config, config.splits[1], i));
  return out;
}

TEST(DetectorRange, ViewsAreTheSameWhateverTheThreadsAndEndAtTheOracleView) {
  const detect::DetectorModel model = detect::read_detector_model(std::string(AOS_SOURCE_DIR) + "/models/detector.json");
  const auto samples = val_samples();
  RangeViewOptions options;
  options.walks = 1;
  options.walk_steps = 5;
  options.facing = 3;
  const auto one = evaluate_range_views(model, samples, options, 1);
  const auto two = evaluate_range_views(model, samples, options, 2);
  ASSERT_EQ(one.size(), two.size());
  for (size_t k = 0; k < one.size(); ++k) {
    EXPECT_EQ(one[k].sample, two[k].sample);
    EXPECT_EQ(one[k].distance_m, two[k].distance_m);
    EXPECT_EQ(one[k].visible_fraction, two[k].visible_fraction);
    EXPECT_EQ(one[k].seen, two[k].seen);
    EXPECT_EQ(one[k].iou, two[k].iou);
  }
  const auto oracle = evaluate_at_oracle_views(model, samples, 1);
  size_t k = 0;
  for (int i = 0; i < static_cast<int>(samples.size()); ++i) {
    std::vector<RangeView> path, walk, facing;
    for (; k < one.size() && one[k].sample == i; ++k) {
      const RangeView& v = one[k];
      EXPECT_EQ(v.target, samples[i].target);
      // The stages nest: a classified target was segmented, a box overlapping it was detected.
      if (v.classified) {
        EXPECT_TRUE(v.segmented);
      }
      if (v.iou > 0.0f) {
        EXPECT_TRUE(v.detected);
      }
      EXPECT_GE(v.visible_fraction, 0.0f);
      EXPECT_LE(v.visible_fraction, 1.0f);
      (v.source == RangeViewSource::kPath ? path : v.source == RangeViewSource::kWalk ? walk : facing).push_back(v);
    }
    EXPECT_EQ(path.size(), samples[i].oracle_actions.size() + 1);
    EXPECT_EQ(walk.size(), 5u);
    EXPECT_EQ(facing.size(), 3u);
    // The oracle path's last view is the oracle's final view of the single-view evaluation.
    EXPECT_NEAR(path.back().iou, oracle[i].iou, 1e-6);
    EXPECT_NEAR(path.back().distance_m, oracle[i].distance_m, 1e-5);
    EXPECT_NEAR(path.back().visible_fraction, oracle[i].visible_fraction, 1e-6);
  }
  EXPECT_EQ(k, one.size());
}

}  // namespace
}  // namespace aos::train
