// The detector at inference: back-projection against analytic geometry, proposals on a
// rendered scene, no peeking (a prediction depends on the observation's bytes only), the
// model file's round trip and every bad-model case.
#include <cmath>
#include <cstdio>
#include <algorithm>
#include <fstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "src/common/error.h"
#include "src/common/fnv1a.h"
#include "src/common/random.h"
#include "src/detect/detector.h"
#include "src/sim/env.h"
#include "src/sim/target_view.h"

namespace aos::detect {
namespace {

// A model with seeded random weights and the right shapes (what it detects is arbitrary,
// but it is a function of the features alone).
DetectorModel random_model(std::uint64_t seed) {
  Random rng(seed);
  auto fill = [&](auto& m) {
    for (Eigen::Index i = 0; i < m.size(); ++i) m.data()[i] = static_cast<float>(rng.uniform(-0.5, 0.5));
  };
  DetectorModel m;
  m.config_hash = "0123456789abcdef";
  m.feature_mean = Eigen::VectorXf::Zero(kRegionFeatureCount);
  m.feature_scale = Eigen::VectorXf::Ones(kRegionFeatureCount);
  m.classifier = Mlp::zeros(kRegionFeatureCount, 8, kClassCount);
  fill(m.classifier.w1), fill(m.classifier.b1), fill(m.classifier.w2), fill(m.classifier.b2);
  for (BoxHead& h : m.box_heads) {
    fill(h.weights);
    h.weights *= 0.1f;
    h.mean_log_size = Eigen::Vector3f(-1.2f, -1.2f, -1.0f);
  }
  m.controller_mean = Eigen::VectorXf::Zero(kControllerInputCount);
  m.controller_scale = Eigen::VectorXf::Ones(kControllerInputCount);
  m.controller = Mlp::zeros(kControllerInputCount, 4, 1);
  fill(m.controller.w1), fill(m.controller.b1), fill(m.controller.w2), fill(m.controller.b2);
  m.presence_threshold = 0.0f;
  return m;
}

TEST(FramePoints, FloorPointsBackProjectOntoThePlaneWithUpNormals) {
  sim::Env env;
  // Room 1, looking down at the floor from the seed's start pose.
  sim::Observation o = env.reset(sim::SceneSpec{1, 0, sim::Category::kGarbageCan});
  o = env.step(sim::Action::kLookDown).observation;
  o = env.step(sim::Action::kLookDown).observation;
  FramePoints fp;
  compute_frame_points(o, fp);
  const auto instance = sim::EnvGroundTruth::instance_image(env);
  const sim::Scene& scene = sim::EnvGroundTruth::scene(env);
  int floor_pixels = 0, reliable = 0, off = 0;
  for (size_t i = 0; i < instance.size(); ++i) {
    if (instance[i] == 0 || scene.object(instance[i]).category != sim::Category::kFloor) continue;
    ++floor_pixels;
    EXPECT_NEAR(fp.p_W(i).y(), 0.0, 2e-4);
    if (fp.valid[i] != 2) continue;
    ++reliable;
    off += fp.n_W(i).y() < 0.999f;
  }
  EXPECT_GT(floor_pixels, 1000);
  // Reliable normals are exact on the plane; a pixel where two walls meet the floor can
  // see three straight pixels across the corner by coincidence (one such pixel here).
  EXPECT_GT(reliable, 0.9 * floor_pixels);
  EXPECT_LE(off, reliable / 1000);
}

TEST(Proposals, TheTargetAtItsBestViewHasAWholeProposalAndTheFloorIsNeverInOne) {
  int whole = 0, cases = 0;
  for (const sim::Category c : sim::target_categories()) {
    sim::Env env;
    const auto shared = std::make_shared<const sim::Scene>(sim::generate_scene(sim::SceneSpec{4, 11, c}));
    const sim::Scene& scene = *shared;
    env.reset(shared);
    sim::TargetViews views(scene, env.options().camera);
    const auto best = views.best_view(sim::EnvGroundTruth::free_space(env));
    ASSERT_TRUE(best.has_value());
    const sim::Observation o = env.reset(shared, best->pose);
    ProposalGenerator gen;
    gen.run(o);
    const auto instance = sim::EnvGroundTruth::instance_image(env);
    const int target = scene.target_instance;
    int target_pixels = 0;
    for (size_t i = 0; i < instance.size(); ++i) {
      target_pixels += instance[i] == target;
      if (instance[i] && scene.object(instance[i]).category == sim::Category::kFloor) {
        EXPECT_EQ(gen.segment_image()[i], -1);
      }
    }
    double best_iou = 0;
    std::vector<int> pixels;
    for (int k = 0; k < static_cast<int>(gen.proposals().size()); ++k) {
      gen.proposal_pixels(k, pixels);
      int inter = 0;
      for (const int i : pixels) inter += instance[i] == target;
      best_iou = std::max(best_iou, static_cast<double>(inter) / (pixels.size() + target_pixels - inter));
    }
    ++cases;
    whole += best_iou > 0.7;
    EXPECT_GT(best_iou, 0.4) << sim::category_name(c);
  }
  EXPECT_GE(whole, 5) << "of " << cases;
}

// Views of the target of each (room, seed) scene from free poses r_min..r_max metres away,
// turned to it (yaw snapped to 45 deg, horizon 30), at least half of it visible; `visit`
// gets each observation and its instance image; `pose_seed` draws the poses.
template <typename Visit>
int visit_target_views(sim::Category category, int rooms_from, int rooms_to, int seeds, double r_min, double r_max,
                       int per_scene, Visit visit, std::uint64_t pose_seed = 11) {
  sim::Env env;
  Random rng(pose_seed);
  int views = 0;
  for (int room = rooms_from; room <= rooms_to; ++room) {
    for (std::uint64_t seed = 0; seed < static_cast<std::uint64_t>(seeds); ++seed) {
      const auto scene = std::make_shared<const sim::Scene>(sim::generate_scene({room, seed, category}));
      const geometry::FreeSpace free_space(scene->room, env.options().agent.body);
      sim::TargetViews target_views(*scene, env.options().camera);
      const Eigen::Vector3d c = scene->object(scene->target_instance).box.center;
      for (int attempt = 0, found = 0; attempt < 400 && found < per_scene; ++attempt) {
        const double r = rng.uniform(r_min, r_max), a = rng.uniform(0.0, 6.283185307179586);
        sim::AgentPose pose;
        pose.x = c.x() + r * std::sin(a);
        pose.z = c.z() + r * std::cos(a);
        if (!free_space.is_free({pose.x, pose.z})) continue;
        pose.yaw_deg = std::fmod(std::round(std::atan2(-std::sin(a), -std::cos(a)) * 180.0 / 3.141592653589793 / 45.0) * 45.0 + 360.0, 360.0);
        pose.horizon_deg = 30;
        if (target_views.visible_fraction(pose) < 0.5) continue;
        ++found, ++views;
        const sim::Observation o = env.reset(scene, pose);
        visit(o, sim::EnvGroundTruth::instance_image(env), scene->target_instance);
      }
    }
  }
  return views;
}

// 1 when a proposal of `gen`'s frame is the target: purity >= 0.7, coverage >= 0.6.
int target_is_one_proposal(const ProposalGenerator& gen, std::span<const std::uint16_t> instance, int target) {
  int visible = 0;
  for (const auto id : instance) visible += id == target;
  std::vector<int> pixels;
  for (int k = 0; k < static_cast<int>(gen.proposals().size()); ++k) {
    gen.proposal_pixels(k, pixels);
    int in = 0;
    for (const int i : pixels) in += instance[i] == target;
    if (in >= 0.7 * pixels.size() && in >= 0.6 * visible) return 1;
  }
  return 0;
}

// The views of visit_target_views (3 per scene) where the target is one proposal, with
// `off` and with `on`; the segments of `on` partition their pixels (checked on every view).
struct WholeViews {
  int views = 0, off = 0, on = 0;
};
WholeViews whole_views(sim::Category category, int rooms_from, int rooms_to, int seeds, double r_min, double r_max,
                       const ProposalOptions& off_options, const ProposalOptions& on_options, std::uint64_t pose_seed = 11) {
  ProposalGenerator off(off_options), on(on_options);
  WholeViews w;
  w.views = visit_target_views(category, rooms_from, rooms_to, seeds, r_min, r_max, 3,
                               [&](const sim::Observation& o, std::span<const std::uint16_t> instance, int target) {
                                 off.run(o), on.run(o);
                                 w.off += target_is_one_proposal(off, instance, target);
                                 w.on += target_is_one_proposal(on, instance, target);
                                 int labelled = 0, counted = 0;
                                 for (const int s : on.segment_image()) labelled += s >= 0;
                                 for (int s = 0; s < on.segment_count(); ++s) {
                                   const auto [b, e] = on.segment_pixels(s);
                                   counted += static_cast<int>(e - b);
                                   for (const int* p = b; p != e; ++p) EXPECT_EQ(on.segment_image()[static_cast<size_t>(*p)], s);
                                 }
                                 EXPECT_EQ(counted, labelled);
                               },
                               pose_seed);
  return w;
}

// A small target seen from afar: its faces are too narrow for reliable normals, and without
// the small-part option its pixels are swept into the surface it stands on. Statues of the
// val rooms, seen from free poses 2-3.5 m away facing them: with the option, clearly more
// views have one proposal that is the statue (purity >= 0.7, coverage >= 0.6), and a pixel
// never lands in two segments.
TEST(Proposals, SmallPartsSeenFromAfarBecomeTheirOwnSegments) {
  ProposalOptions on;
  on.small_part_interior_pixels = 4;
  const WholeViews w = whole_views(sim::Category::kStatue, 21, 25, 4, 2.0, 3.5, ProposalOptions{}, on, 5);
  std::printf("%d views: the statue is one proposal in %d without small parts, %d with them\n", w.views, w.off, w.on);
  ASSERT_GE(w.views, 30);
  EXPECT_GE(w.on, w.off + w.views / 10) << "of " << w.views << " views";
}

// Without the sharp-crease rule, the pixels on the line where a watering can's face meets
// the table top lie on both faces' planes, pass the convexity test both ways, and the can
// leaks into its support (the cause of most watering cans missed at the oracle's view).
// Watering cans of the val and test rooms from 1-2.5 m: with the rule, clearly more views have one proposal that is
// the can.
TEST(Proposals, SharpCreasesJoinOnlyWhereConvexSoObjectsStayOffTheirSupport) {
  ProposalOptions off;
  off.small_part_interior_pixels = 4;
  ProposalOptions on = off;
  on.sharp_crease_deg = 45.0f;
  const WholeViews w = whole_views(sim::Category::kWateringCan, 21, 30, 6, 1.0, 2.5, off, on);
  std::printf("%d views: the watering can is one proposal in %d without the rule, %d with it\n", w.views, w.off, w.on);
  // Measured: 166 of 180 without, 179 with.
  ASSERT_GE(w.views, 150);
  EXPECT_GE(w.on, w.off + w.views / 20) << "of " << w.views << " views";
  EXPECT_GE(w.on, 0.95 * w.views);
}

// A statue on a shelf seen from afar: its small-part component reaches along the shelf's
// front edge (a face a pixel or two high, unreliable normals like the statue's). With the
// trim the segment keeps the statue's interior and its rim and the strip is swept as
// before: statues of the val and test rooms from 2-3.5 m are one proposal in more views, and every trimmed pixel is
// either in a segment or left for the sweep (the partition holds).
TEST(Proposals, TrimmedSmallPartsLeaveTheThinStripsTheyReach) {
  ProposalOptions off;
  off.small_part_interior_pixels = 4;
  off.sharp_crease_deg = 45.0f;
  ProposalOptions on = off;
  on.small_part_trim = true;
  const WholeViews w = whole_views(sim::Category::kStatue, 21, 30, 6, 2.0, 3.5, off, on);
  std::printf("%d views: the statue is one proposal in %d without the trim, %d with it\n", w.views, w.off, w.on);
  // Measured: 133 of 180 without, 138 with.
  ASSERT_GE(w.views, 150);
  EXPECT_GE(w.on, w.off + 3) << "of " << w.views << " views";
}

// The per-pixel loops (and the renderer's and the sensor noise's) run as AVX2 clones where
// the CPU has AVX2 (src/common/hot_loops.h) and must give the bits of the x86-64 baseline.
// The constants are the baseline's: these tests' hashes from a build configured with
// -DCMAKE_CXX_FLAGS=-DAOS_NO_CLONES (or the five files that use AOS_HOT_LOOPS compiled so
// and linked in), and the same from the clones, checked when each was set; the hash's
// offset basis was corrected later, which changed world 1's constant but not the bytes
// hashed. A deliberate change of the detector or of a shipped model changes them:
// regenerate them that way. (World 1's last regenerated for the small-part detector,
// 3c665a90b2764b41; world 2's set on 2026-12-25 for the shipped models/world2/detector.json,
// ecb3565a873c7c1a, whose options include every world-2 path: depth smoothing, small parts,
// sharp creases.)
std::uint64_t digest_of_every_value(const std::string& model_file, const sim::WorldOptions& world) {
  auto model = std::make_shared<const DetectorModel>(read_detector_model(std::string(AOS_SOURCE_DIR) + model_file));
  ObjectDetector detector(model);
  Fnv1a64 hash;  // over the bytes of every value the detector computes from a frame
  for (int k = 0; k < 3; ++k) {
    const sim::Category c = sim::target_categories()[2 * k];
    sim::Env env;
    const sim::SceneSpec spec{4 + 5 * k, 11u + k, c, world};
    env.reset(spec);
    const auto best = sim::TargetViews(sim::EnvGroundTruth::scene(env), env.options().camera)
                          .best_view(sim::EnvGroundTruth::free_space(env));
    EXPECT_TRUE(best.has_value());
    if (!best) return 0;
    for (const sim::Observation& o : {env.reset(spec), env.reset(spec, best->pose)}) {
      detector.analyse(o);
      const FramePoints& fp = detector.proposals().points();
      for (size_t i = 0; i < fp.size(); ++i) hash.value(fp.p_W(i)), hash.value(fp.n_W(i)), hash.value(fp.valid[i]);
      for (const int s : detector.proposals().segment_image()) hash.value(s);
      const auto& proposals = detector.proposals().proposals();
      for (size_t p = 0; p < proposals.size(); ++p) {
        hash.value(detector.features()[p]);
        hash.bytes(detector.probabilities(static_cast<int>(p)), sizeof(float) * kClassCount);
      }
      const auto d = detector.detect_in_analysed(c);
      if (d) hash.value(d->box.center), hash.value(d->box.size), hash.value(d->confidence);
    }
  }
  return hash.digest();
}

bool sanitized_build() {
#if defined(__has_feature)
#if __has_feature(address_sanitizer)
  return true;
#endif
#endif
  return false;
}

TEST(Detector, EveryValueOfAFrameHasTheBaselineBuildsBits) {
  if (sanitized_build()) GTEST_SKIP() << "the constant is the Release build's (the sanitizer build is clang -O1)";
  const std::uint64_t digest = digest_of_every_value("/models/detector.json", sim::WorldOptions{});
  EXPECT_EQ(digest, 0x3979780aeda257cull) << "hash 0x" << std::hex << digest;
}

// World 2: lit, noisy, cluttered frames and the shipped world-2 detector.
TEST(Detector, EveryValueOfAWorld2FrameHasTheBaselineBuildsBits) {
  if (sanitized_build()) GTEST_SKIP() << "the constant is the Release build's (the sanitizer build is clang -O1)";
  sim::WorldOptions world;
  world.world = 2;
  const std::uint64_t digest = digest_of_every_value("/models/world2/detector.json", world);
  EXPECT_EQ(digest, 0xe69108abef25f0fcull) << "hash 0x" << std::hex << digest;
}

TEST(Detector, PredictionDependsOnTheObservationBytesAlone) {
  auto model = std::make_shared<const DetectorModel>(random_model(3));
  std::vector<std::uint8_t> rgb;
  std::vector<float> depth;
  sim::Observation copy;
  std::optional<Detection> direct;
  {
    sim::Env env;
    env.reset(sim::SceneSpec{2, 5, sim::Category::kBox});
    const auto best = sim::TargetViews(sim::EnvGroundTruth::scene(env), env.options().camera)
                          .best_view(sim::EnvGroundTruth::free_space(env));
    ASSERT_TRUE(best.has_value());
    const sim::Observation o = env.reset(sim::SceneSpec{2, 5, sim::Category::kBox}, best->pose);
    ObjectDetector detector(model);
    direct = detector.detect(o, sim::Category::kBox);
    rgb.assign(o.rgb.begin(), o.rgb.end());
    depth.assign(o.depth.begin(), o.depth.end());
    copy = o;
  }  // the environment, its scene and its ground truth are gone
  copy.rgb = rgb;
  copy.depth = depth;
  ObjectDetector fresh(model);
  const auto again = fresh.detect(copy, sim::Category::kBox);
  ASSERT_TRUE(direct.has_value());
  ASSERT_TRUE(again.has_value());
  EXPECT_EQ(direct->box.center, again->box.center);
  EXPECT_EQ(direct->box.size, again->box.size);
  EXPECT_EQ(direct->box.rotation, again->box.rotation);
  EXPECT_EQ(direct->confidence, again->confidence);
}

TEST(Detector, TwoScenesRenderingTheSameBytesGetTheSamePrediction) {
  // Scene B is scene A with different ground truth: every object's box moved 1 m, the
  // categories rotated and another object named the target. The meshes are the same, so
  // the two render to the same bytes, and the detector must not tell them apart.
  auto a = std::make_shared<sim::Scene>(sim::generate_scene({6, 9, sim::Category::kHousePlant}));
  auto b = std::make_shared<sim::Scene>(*a);
  for (sim::SceneObject& obj : b->objects) {
    obj.box.center.x() += 1.0;
    obj.category = static_cast<sim::Category>((static_cast<int>(obj.category) + 5) % sim::kCategoryCount);
  }
  b->target_instance = b->objects[b->objects.size() / 2].instance_id;
  sim::Env env_a, env_b;
  env_a.reset(a);
  const auto best = sim::TargetViews(*a, env_a.options().camera).best_view(sim::EnvGroundTruth::free_space(env_a));
  ASSERT_TRUE(best.has_value());
  const sim::Observation oa = env_a.reset(a, best->pose);
  const sim::Observation ob = env_b.reset(b, best->pose);
  ASSERT_TRUE(std::equal(oa.rgb.begin(), oa.rgb.end(), ob.rgb.begin()));
  ASSERT_TRUE(std::equal(oa.depth.begin(), oa.depth.end(), ob.depth.begin()));
  EXPECT_NE(sim::EnvGroundTruth::target(env_a).box.center, sim::EnvGroundTruth::target(env_b).box.center);
  auto model = std::make_shared<const DetectorModel>(random_model(5));
  for (const sim::Category c : sim::target_categories()) {
    ObjectDetector da(model), db(model);
    const auto pa = da.detect(oa, c), pb = db.detect(ob, c);
    ASSERT_EQ(pa.has_value(), pb.has_value());
    if (pa) {
      EXPECT_EQ(pa->box.center, pb->box.center);
      EXPECT_EQ(pa->box.size, pb->box.size);
      EXPECT_EQ(pa->confidence, pb->confidence);
    }
  }
}

// The target's best view of `spec`'s scene (an empty observation if it has none).
sim::Observation best_view(sim::Env& env, const sim::SceneSpec& spec) {
  env.reset(spec);
  const auto best = sim::TargetViews(sim::EnvGroundTruth::scene(env), env.options().camera)
                        .best_view(sim::EnvGroundTruth::free_space(env));
  return best ? env.reset(spec, best->pose) : sim::Observation{};
}

// The selection rule against a brute force over the frame's proposals: with
// selection_within w, of the proposals with p(target) >= w times the largest, the one with
// the highest predicted IoU (the most likely one on ties); with 0, the most likely one.
TEST(Detector, SelectionTakesTheBestPredictedIouOfTheNearlyMostLikely) {
  sim::Env env;
  const sim::Observation o = best_view(env, sim::SceneSpec{9, 3, sim::Category::kStatue});
  ASSERT_FALSE(o.rgb.empty());
  int differs = 0;
  for (const float within : {0.0f, 0.5f, 0.9f, 1.0f}) {
    DetectorModel m = random_model(11);
    m.selection_within = within;
    ObjectDetector detector(std::make_shared<const DetectorModel>(m));
    detector.analyse(o);
    ASSERT_GT(detector.features().size(), 5u);
    for (const sim::Category c : sim::target_categories()) {
      const int t = class_index(c);
      const auto most_likely = detector.detect_most_likely(c);
      ASSERT_TRUE(most_likely.has_value());
      float p_max = 0.0f;
      for (size_t k = 0; k < detector.features().size(); ++k) p_max = std::max(p_max, detector.probabilities(static_cast<int>(k))[t]);
      EXPECT_EQ(most_likely->probability, p_max);
      int expected = most_likely->proposal;
      float expected_confidence = most_likely->confidence;
      for (size_t k = 0; within > 0.0f && k < detector.features().size(); ++k) {
        if (detector.probabilities(static_cast<int>(k))[t] < within * p_max) continue;
        const Detection d = detector.detection_of(static_cast<int>(k), c);
        if (d.confidence > expected_confidence) expected = d.proposal, expected_confidence = d.confidence;
      }
      const auto chosen = detector.detect_in_analysed(c);
      ASSERT_TRUE(chosen.has_value());
      EXPECT_EQ(chosen->proposal, expected) << "within " << within << ", " << sim::category_name(c);
      EXPECT_EQ(chosen->confidence, expected_confidence);
      EXPECT_GE(chosen->probability, within * p_max);
      differs += chosen->proposal != most_likely->proposal;
    }
  }
  EXPECT_GT(differs, 0) << "the rule never chose another proposal: the test checks nothing";
}

TEST(BoxHead, LogInputsAreTheLogsOfTheVisibleExtents) {
  RegionFrame f;
  f.extent_u = 0.2, f.extent_w = 0.05, f.y_min = 0.7, f.y_max = 1.0;
  const BoxLogInputs x = box_log_inputs(f);
  EXPECT_NEAR(x(0), std::log(0.2), 1e-6);
  EXPECT_NEAR(x(1), std::log(0.05), 1e-6);
  EXPECT_NEAR(x(2), std::log(0.3), 1e-6);
  f.extent_u = 0.0, f.y_max = f.y_min;  // a degenerate footprint stays finite
  EXPECT_NEAR(box_log_inputs(f)(0), std::log(0.01), 1e-6);
  EXPECT_NEAR(box_log_inputs(f)(2), std::log(0.005), 1e-6);
}

// A 14 cm square column 20 cm tall standing on a strip of table top 40 cm long: the
// footprint of every point is the strip's; with the base trimmed it is the column's, and
// y_min / y_max stay those of every point. Flat regions and regions with too few points
// above their base keep every point.
TEST(BoxHead, TheTrimmedBaseLeavesTheSupportsStripOutOfTheFootprint) {
  std::vector<Eigen::Vector3f> points;
  for (int i = 0; i <= 14; ++i) {
    for (int j = 0; j <= 20; ++j) {
      const float x = 1.0f + 0.01f * i, y = 0.75f + 0.01f * j;
      points.emplace_back(x, y, 2.0f), points.emplace_back(x, y, 2.14f);  // two faces
    }
  }
  for (int i = 0; i <= 40; ++i) points.emplace_back(0.87f + 0.01f * i, 0.75f, 1.98f);  // the strip
  const Eigen::Vector3f camera(1.07f, 1.2f, 0.0f);
  const RegionFrame all = region_frame(points, camera), trimmed = region_frame(points, camera, 0.05);
  EXPECT_NEAR(std::max(all.extent_u, all.extent_w), 0.40, 1e-3);
  EXPECT_NEAR(trimmed.extent_u, 0.14, 1e-3);
  EXPECT_NEAR(trimmed.extent_w, 0.14, 1e-3);
  EXPECT_NEAR(trimmed.center_xz.x(), 1.07, 1e-3);
  EXPECT_NEAR(trimmed.center_xz.y(), 2.07, 1e-3);
  EXPECT_EQ(trimmed.y_min, all.y_min);
  EXPECT_EQ(trimmed.y_max, all.y_max);
  // A newspaper (1.2 cm thick) is not trimmed...
  std::vector<Eigen::Vector3f> flat;
  for (int i = 0; i <= 30; ++i) flat.emplace_back(0.01f * i, 0.75f + 0.012f * (i % 2), 1.0f);
  EXPECT_EQ(region_frame(flat, camera, 0.05).extent_u, region_frame(flat, camera).extent_u);
  EXPECT_EQ(region_frame(flat, camera, 0.05).extent_w, region_frame(flat, camera).extent_w);
  // ...nor a region with fewer than three points above its base.
  std::vector<Eigen::Vector3f> strip(points.end() - 41, points.end());
  strip.emplace_back(1.0f, 0.95f, 2.0f), strip.emplace_back(1.01f, 0.95f, 2.0f);
  EXPECT_EQ(region_frame(strip, camera, 0.05).extent_u, region_frame(strip, camera).extent_u);
}

// Version 2's heads add the log inputs' terms: zero weights give version 1's boxes to
// the bit, and a weight on log(height) in the height output scales the height by
// height^(0.1 w).
TEST(BoxHead, VersionTwoAddsTheLogInputsTerms) {
  sim::Env env;
  const sim::Observation o = best_view(env, sim::SceneSpec{5, 8, sim::Category::kBox});
  ASSERT_FALSE(o.rgb.empty());
  DetectorModel v1 = random_model(13);
  DetectorModel v2 = v1;
  v2.box_input_version = 2;
  ObjectDetector d1(std::make_shared<const DetectorModel>(v1)), d2(std::make_shared<const DetectorModel>(v2));
  d1.analyse(o), d2.analyse(o);
  const RegionFrame frame = d1.frame_of(0);
  const auto b1 = d1.box_of(0, sim::Category::kBox, frame), b2 = d2.box_of(0, sim::Category::kBox, frame);
  EXPECT_EQ(b1.center, b2.center);
  EXPECT_EQ(b1.size, b2.size);
  v2.box_heads[0].log_weights(5, 2) = 1.0f;  // height output (index 5) on log(height)
  ObjectDetector d3(std::make_shared<const DetectorModel>(v2));
  d3.analyse(o);
  const auto b3 = d3.box_of(0, sim::Category::kBox, frame);
  const double height = frame.y_max - frame.y_min;
  EXPECT_NEAR(b3.size.y() / b1.size.y(), std::pow(height, kBoxOutputScale), 1e-4);
  EXPECT_EQ(b3.size.x(), b1.size.x());
}

TEST(DetectorModel, RoundTripsThroughItsFileBitForBit) {
  const DetectorModel m = random_model(7);
  const std::string text = detector_model_json(m);
  const DetectorModel back = parse_detector_model(text, "m.json");
  EXPECT_EQ(detector_model_json(back), text);
  EXPECT_EQ(back.classifier.w1, m.classifier.w1);
  EXPECT_EQ(back.controller.b2, m.controller.b2);
  EXPECT_EQ(back.box_heads[4].weights, m.box_heads[4].weights);
  EXPECT_EQ(back.proposals.plane_tolerance_m, m.proposals.plane_tolerance_m);
  // The small-part option is written only when on, so older models keep their bytes.
  EXPECT_EQ(text.find("small_part_interior_pixels"), std::string::npos);
  EXPECT_EQ(back.proposals.small_part_interior_pixels, 0);
  DetectorModel on = m;
  on.proposals.small_part_interior_pixels = 4;
  const std::string on_text = detector_model_json(on);
  EXPECT_NE(on_text.find("\"small_part_interior_pixels\": 4"), std::string::npos);
  EXPECT_EQ(parse_detector_model(on_text, "m.json").proposals.small_part_interior_pixels, 4);
  EXPECT_EQ(detector_model_json(parse_detector_model(on_text, "m.json")), on_text);
  // So are the sharp creases and the trim.
  EXPECT_EQ(text.find("sharp_crease_deg"), std::string::npos);
  EXPECT_EQ(text.find("small_part_trim"), std::string::npos);
  EXPECT_EQ(back.proposals.sharp_crease_deg, 0.0f);
  EXPECT_FALSE(back.proposals.small_part_trim);
  on.proposals.sharp_crease_deg = 45.0f;
  on.proposals.small_part_trim = true;
  const std::string all_text = detector_model_json(on);
  const DetectorModel all_back = parse_detector_model(all_text, "m.json");
  EXPECT_EQ(all_back.proposals.sharp_crease_deg, 45.0f);
  EXPECT_TRUE(all_back.proposals.small_part_trim);
  EXPECT_EQ(detector_model_json(all_back), all_text);
  // The selection rule and box input version 2 too: absent from the models before them.
  for (const char* key : {"selection_within", "box_input_version", "log_weights", "frame_base_trim"}) {
    EXPECT_EQ(text.find(key), std::string::npos) << key;
  }
  EXPECT_EQ(back.selection_within, 0.0f);
  EXPECT_EQ(back.box_input_version, 1);
  DetectorModel v2 = m;
  v2.selection_within = 0.9f;
  v2.box_input_version = 2;
  v2.frame_base_trim = 0.05f;
  for (BoxHead& h : v2.box_heads) h.log_weights.setRandom();
  const std::string v2_text = detector_model_json(v2);
  const DetectorModel v2_back = parse_detector_model(v2_text, "m.json");
  EXPECT_EQ(v2_back.selection_within, 0.9f);
  EXPECT_EQ(v2_back.box_input_version, 2);
  EXPECT_EQ(v2_back.frame_base_trim, 0.05f);
  EXPECT_EQ(v2_back.box_heads[3].log_weights, v2.box_heads[3].log_weights);
  EXPECT_EQ(detector_model_json(v2_back), v2_text);
}

// A model file's text without its checksum line (as files written before checksums are):
// the field checks below edit such text, which is read without a checksum to match.
std::string without_checksum(const std::string& text) {
  nlohmann::ordered_json j = nlohmann::ordered_json::parse(text);
  j.erase("checksum");
  return j.dump(1) + "\n";
}

std::string error_of(const std::string& text) {
  try {
    parse_detector_model(text, "m.json");
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no error)";
}

// World 2: the world and the depth smoothing are written only when set (world 1's models
// keep their bytes), read back, and a model of the other world is refused with one line.
TEST(DetectorModel, TheWorldAndTheDepthSmoothingRoundTripAndAMismatchIsRefused) {
  const DetectorModel m = random_model(3);
  const std::string text = detector_model_json(m);
  for (const char* key : {"\"world\"", "depth_smoothing_px", "depth_smoothing_ratio"}) {
    EXPECT_EQ(text.find(key), std::string::npos) << key;
  }
  DetectorModel w2 = m;
  w2.world = 2;
  w2.proposals.depth_smoothing_px = 2;
  w2.proposals.depth_smoothing_ratio = 0.05f;
  const std::string w2_text = detector_model_json(w2);
  const DetectorModel back = parse_detector_model(w2_text, "w2.json");
  EXPECT_EQ(back.world, 2);
  EXPECT_EQ(back.proposals.depth_smoothing_px, 2);
  EXPECT_EQ(back.proposals.depth_smoothing_ratio, 0.05f);
  EXPECT_EQ(detector_model_json(back), w2_text);
  EXPECT_NO_THROW(check_model_world(back, "w2.json", 2, "bench2"));
  try {
    check_model_world(back, "w2.json", 1, "bench1");
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()).rfind("w2.json: field 'world': fitted on world 2, but bench1 is world 1", 0), 0u)
        << e.what();
  }
  std::string bad = without_checksum(w2_text);
  bad.replace(bad.find("\"world\": 2"), 10, "\"world\": 7");
  EXPECT_NE(error_of(bad).find("field 'world': must be 1 or 2, got 7"), std::string::npos) << error_of(bad);
}

TEST(DetectorModel, AChecksumCatchesAnyEditAndAFileWithoutOneIsReadAsItIs) {
  const DetectorModel m = random_model(7);
  const std::string text = detector_model_json(m);
  ASSERT_NE(text.find("\"checksum\": \""), std::string::npos);
  EXPECT_EQ(detector_model_json(parse_detector_model(text, "m.json")), text);
  // One digit of one weight, and a key renamed: refused, naming the file and the field.
  const size_t digit = text.find_first_of("123456789", text.find("\"w1\""));
  std::string flipped = text;
  flipped[digit] = flipped[digit] == '9' ? '8' : static_cast<char>(flipped[digit] + 1);
  EXPECT_EQ(error_of(flipped), "m.json: field 'checksum': does not match the file's body (the file was changed or corrupted)");
  std::string renamed = text;
  renamed.replace(renamed.find("\"presence_threshold\""), 20, "\"presence_threshold_\"");
  EXPECT_EQ(error_of(renamed), "m.json: field 'checksum': does not match the file's body (the file was changed or corrupted)");
  // Written before checksums: read as it is, and written back with one.
  EXPECT_EQ(detector_model_json(parse_detector_model(without_checksum(text), "m.json")), text);
}

TEST(DetectorModel, BadFilesNameTheFileAndTheProblem) {
  const std::string good = without_checksum(detector_model_json(random_model(7)));
  EXPECT_EQ(error_of(good.substr(0, good.size() / 2)), "m.json: not valid JSON (truncated or corrupt model file?)");
  EXPECT_EQ(error_of("[1, 2]"), "m.json: not a detector model (expected a JSON object)");
  EXPECT_EQ(error_of("{\"format\": \"aos-planner\"}"), "m.json: not a detector model (field 'format' is not \"aos-detector\")");
  auto edit = [&](const std::string& from, const std::string& to) {
    std::string t = good;
    const size_t at = t.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    return t.replace(at, from.size(), to);
  };
  EXPECT_EQ(error_of(edit("\"format_version\": 1", "\"format_version\": 2")),
            "m.json: field 'format_version': this build reads version 1, got 2");
  EXPECT_EQ(error_of(edit("\"feature_version\": 1", "\"feature_version\": 0")),
            "m.json: field 'feature_version': this build computes features version 1, got 0 (refit the model)");
  EXPECT_EQ(error_of(edit("\"classifier\"", "\"classifie\"")), "m.json: field 'classifier': missing");
  EXPECT_EQ(error_of(edit("\"outputs\": 7", "\"outputs\": 6")), "m.json: field 'classifier.outputs': expected 7, got 6");
  EXPECT_EQ(error_of(edit("\"feature_scale\": [", "\"feature_scale\": [\"x\", ")),
            "m.json: field 'feature_scale': expected 52 values, got 53");
  EXPECT_EQ(error_of(edit("\"feature_scale\": [\n  1,", "\"feature_scale\": [\n  -1,")),
            "m.json: field 'feature_scale[0]': must be > 0");
  EXPECT_EQ(error_of(edit("\"presence_threshold\": 0", "\"presence_threshold\": \"0\"")),
            "m.json: field 'presence_threshold': expected a number");
  // The optional proposal keys, each added after max_proposals.
  const std::pair<const char*, const char*> optional_keys[] = {
      {"\"small_part_interior_pixels\": -1", "'proposals.small_part_interior_pixels': must be >= 0"},
      {"\"small_part_interior_pixels\": 2.5", "'proposals.small_part_interior_pixels': expected an integer"},
      {"\"sharp_crease_deg\": 180", "'proposals.sharp_crease_deg': must be in [0, 180)"},
      {"\"sharp_crease_deg\": \"45\"", "'proposals.sharp_crease_deg': expected a number"},
      {"\"small_part_trim\": 1", "'proposals.small_part_trim': expected true or false"},
  };
  for (const auto& [added, error] : optional_keys) {
    EXPECT_EQ(error_of(edit("\"max_proposals\": 600", std::string("\"max_proposals\": 600, ") + added)),
              std::string("m.json: field ") + error);
  }
  // The selection rule and the box input version, each added after presence_threshold.
  const std::pair<const char*, const char*> top_keys[] = {
      {"\"selection_within\": 0,", "'selection_within': must be in (0, 1]"},
      {"\"selection_within\": 1.5,", "'selection_within': must be in (0, 1]"},
      {"\"selection_within\": \"0.9\",", "'selection_within': expected a number"},
      {"\"box_input_version\": 3,", "'box_input_version': must be 1 or 2"},
      {"\"frame_base_trim\": 1,", "'frame_base_trim': must be in (0, 1)"},
      {"\"frame_base_trim\": 0,", "'frame_base_trim': must be in (0, 1)"},
      {"\"box_input_version\": 2,", "'box_heads[0].log_weights': missing"},
  };
  for (const auto& [added, error] : top_keys) {
    EXPECT_EQ(error_of(edit("\"presence_threshold\"", std::string(added) + " \"presence_threshold\"")),
              std::string("m.json: field ") + error);
  }
  EXPECT_EQ(error_of(edit("\"mean_log_size\"", "\"log_weights\": [], \"mean_log_size\"")),
            "m.json: field 'box_heads[0].log_weights': only with box_input_version 2");
  try {
    read_detector_model("/nonexistent/detector.json");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), "/nonexistent/detector.json: cannot open for reading");
  }
}

}  // namespace
}  // namespace aos::detect
