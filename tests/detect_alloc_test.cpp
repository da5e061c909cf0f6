// The detector's proposals allocate nothing per frame once their buffers have grown: a
// counting global operator new around repeated frames (own binary, since replacing
// operator new affects the whole program).
#include <atomic>
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <new>
#include <vector>

#include <gtest/gtest.h>

#include "tests/counting_new.h"

#include "src/detect/detector.h"
#include "src/detect/target_track.h"
#include "geometry/oriented_box.h"
#include "src/sim/env.h"
#include "src/sim/target_view.h"

using aos::testing_support::g_allocations;

namespace aos::detect {
namespace {

TEST(Allocation, ProposalsAllocateNothingAfterWarmUp) {
  // Six views (best views and start views of three scenes), copied out of the envs.
  std::vector<std::vector<std::uint8_t>> rgb;
  std::vector<std::vector<float>> depth;
  std::vector<sim::Observation> frames;
  for (const auto& spec : {sim::SceneSpec{3, 4, sim::Category::kStatue}, sim::SceneSpec{8, 2, sim::Category::kBox},
                           sim::SceneSpec{15, 6, sim::Category::kHousePlant}}) {
    sim::Env env;
    auto scene = std::make_shared<const sim::Scene>(sim::generate_scene(spec));
    env.reset(scene);
    const auto best = sim::TargetViews(*scene, env.options().camera).best_view(sim::EnvGroundTruth::free_space(env));
    for (int view = 0; view < 2; ++view) {
      const sim::Observation o = view == 0 || !best ? env.reset(scene) : env.reset(scene, best->pose);
      rgb.emplace_back(o.rgb.begin(), o.rgb.end());
      depth.emplace_back(o.depth.begin(), o.depth.end());
      frames.push_back(o);
    }
  }
  for (size_t i = 0; i < frames.size(); ++i) frames[i].rgb = rgb[i], frames[i].depth = depth[i];
  ProposalGenerator gen;
  for (int warm = 0; warm < 2; ++warm) {
    for (const auto& o : frames) gen.run(o);
  }
  const long before = g_allocations.load();
  size_t proposals = 0;
  for (int round = 0; round < 3; ++round) {
    for (const auto& o : frames) {
      gen.run(o);
      proposals += gen.proposals().size();
    }
  }
  EXPECT_EQ(g_allocations.load() - before, 0);
  EXPECT_GT(proposals, 3u * frames.size());
  // The whole detector: only cv::minAreaRect (the footprint of the one chosen region)
  // allocates, its convex hull's few buffers.
  DetectorModel m;
  m.feature_mean = Eigen::VectorXf::Zero(kRegionFeatureCount);
  m.feature_scale = Eigen::VectorXf::Ones(kRegionFeatureCount);
  m.classifier = Mlp::zeros(kRegionFeatureCount, 16, kClassCount);
  m.controller_mean = Eigen::VectorXf::Zero(kControllerInputCount);
  m.controller_scale = Eigen::VectorXf::Ones(kControllerInputCount);
  m.controller = Mlp::zeros(kControllerInputCount, 8, 1);
  m.presence_threshold = 0.0f;
  ObjectDetector detector(std::make_shared<const DetectorModel>(m));
  for (const auto& o : frames) detector.detect(o, sim::Category::kBox);
  const long start = g_allocations.load();
  int detections = 0;
  for (const auto& o : frames) detections += detector.detect(o, sim::Category::kBox).has_value();
  const long per_detection = (g_allocations.load() - start) / std::max(1, detections);
  RecordProperty("allocations_per_detection", static_cast<int>(per_detection));
  std::printf("allocations per detection (cv::minAreaRect): %ld\n", per_detection);
  EXPECT_LE(per_detection, 8);
}

TEST(Allocation, TheTargetTrackAllocatesNothingAfterWarmUp) {
  // Three objects seen in turn from a camera walking around them, 2,000 points each.
  std::vector<float> depth(64 * 64, 20.0f);
  std::vector<std::uint8_t> rgb(64 * 64 * 3, 0);
  sim::Observation o;
  o.width = o.height = 64, o.intrinsics.width = o.intrinsics.height = 64;
  o.depth = depth, o.rgb = rgb;
  std::vector<std::vector<Eigen::Vector3f>> points(3);
  std::vector<geometry::OrientedBox> boxes;
  for (int i = 0; i < 3; ++i) {
    boxes.push_back(geometry::box_from_yaw({1.0 * i, 0.3, 2.0}, {0.3, 0.4, 0.2}, 0.2 * i));
    for (int k = 0; k < 2000; ++k) {
      points[static_cast<size_t>(i)].push_back(
          (boxes.back().center + Eigen::Vector3d(0.001 * (k % 150) - 0.075, 0.0002 * k - 0.2, 0.0)).cast<float>());
    }
  }
  TargetTracker tracker;
  std::vector<TrackCandidate> candidates(2);
  auto frame = [&](int step) {
    const double a = 0.2 * step;
    o.X_WC.translation() = Eigen::Vector3d(1.0 + 2.5 * std::cos(a), 1.2, 2.0 + 2.5 * std::sin(a));
    for (int c = 0; c < 2; ++c) {
      const int i = (step + c) % 3;
      candidates[static_cast<size_t>(c)] = {boxes[static_cast<size_t>(i)], 0.8f, 0.1f * static_cast<float>(step % 7),
                                            points[static_cast<size_t>(i)]};
    }
    tracker.update(candidates, o, step);
    for (int t = 0; t < tracker.track_count(); ++t) (void)tracker.features(t, sim::Category::kBox);
  };
  for (int step = 1; step <= 40; ++step) frame(step);  // the first search grows the buffers
  tracker.reset();
  const long before = g_allocations.load();
  for (int step = 1; step <= 60; ++step) frame(step);
  EXPECT_EQ(g_allocations.load() - before, 0);
  EXPECT_EQ(tracker.track_count(), 3);
}

}  // namespace
}  // namespace aos::detect
