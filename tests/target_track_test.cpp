// The target track (src/detect/target_track.h) on hand-made views of known boxes: the
// fused box converges to the truth, two objects are never merged, a moving camera gives
// the static camera's box, the miss check follows the camera, memory stays within its
// bound, the same inputs give the same bits, and bad options and model files are refused.
#include <cmath>
#include <cstdio>
#include <cstring>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "geometry/box_iou.h"
#include "src/common/error.h"
#include "src/detect/target_track.h"
#include "src/detect/track_model.h"
#include "src/detect/tracked_stop.h"
#include "src/sim/target_view.h"
#include "tests/shipped_models.h"

namespace aos::detect {
namespace {

using geometry::OrientedBox;

OrientedBox yaw_box(const Eigen::Vector3d& c, const Eigen::Vector3d& s, double yaw) {
  return geometry::box_from_yaw(c, s, yaw);
}

// Points on the faces of `box` that face `camera`, on a grid of `step` metres.
std::vector<Eigen::Vector3f> visible_points(const OrientedBox& box, const Eigen::Vector3d& camera, double step = 0.02) {
  std::vector<Eigen::Vector3f> out;
  for (int axis = 0; axis < 3; ++axis) {
    for (int sign = -1; sign <= 1; sign += 2) {
      const Eigen::Vector3d n = sign * box.rotation.col(axis);
      const Eigen::Vector3d face = box.center + 0.5 * box.size(axis) * n;
      if (n.dot(camera - face) <= 0) continue;
      const int a = (axis + 1) % 3, b = (axis + 2) % 3;
      for (double u = -0.5 * box.size(a); u <= 0.5 * box.size(a); u += step) {
        for (double v = -0.5 * box.size(b); v <= 0.5 * box.size(b); v += step) {
          out.push_back((face + u * box.rotation.col(a) + v * box.rotation.col(b)).cast<float>());
        }
      }
    }
  }
  return out;
}

// A 64 x 64 camera at `camera` looking at `at`, its depth image filled with `depth`.
struct View {
  std::vector<float> depth;
  std::vector<std::uint8_t> rgb;
  sim::Observation o;
  View(const Eigen::Vector3d& camera, const Eigen::Vector3d& at, float depth_m = 20.0f)
      : depth(64 * 64, depth_m), rgb(64 * 64 * 3, 128) {
    o.width = o.height = 64;
    o.intrinsics.width = o.intrinsics.height = 64;
    o.depth = depth, o.rgb = rgb;
    const Eigen::Vector3d f = (at - camera).normalized();
    const Eigen::Vector3d right = f.cross(Eigen::Vector3d::UnitY()).normalized();
    Eigen::Matrix3d R;
    R.col(0) = right, R.col(1) = f.cross(right), R.col(2) = f;  // OpenCV: x right, y down, z forward
    o.X_WC = Eigen::Isometry3d::Identity();
    o.X_WC.linear() = R;
    o.X_WC.translation() = camera;
  }
};

Eigen::Vector3d around(const Eigen::Vector3d& center, double radius, double angle, double height = 1.2) {
  return {center.x() + radius * std::cos(angle), height, center.z() + radius * std::sin(angle)};
}

// Deterministically perturbed single-frame boxes of `truth`: centre 6 cm off, sizes 15 %
// off and the heading 3 degrees off, alternating in sign.
OrientedBox perturbed(const OrientedBox& truth, double yaw, int k) {
  const double s = k % 2 == 0 ? 1.0 : -1.0;
  const Eigen::Vector3d c = truth.center + 0.06 * Eigen::Vector3d(std::cos(1.7 * k), 0.2 * s, std::sin(1.7 * k));
  const Eigen::Vector3d size = truth.size.cwiseProduct(Eigen::Vector3d(1 + 0.15 * s, 1 - 0.1 * s, 1 - 0.15 * s));
  return yaw_box(c, size, yaw + s * 0.05);
}

TEST(TargetTrack, FusedBoxOfViewsAroundAKnownBoxConvergesToIt) {
  const double yaw = 0.3;
  const OrientedBox truth = yaw_box({1.0, 0.25, 2.0}, {0.3, 0.5, 0.2}, yaw);
  TargetTracker tracker;
  double single_sum = 0.0;
  std::vector<double> fused;
  for (int k = 0; k < 8; ++k) {
    const Eigen::Vector3d camera = around(truth.center, 2.0, k * 2 * M_PI / 8);
    View v(camera, truth.center);
    const auto points = visible_points(truth, camera);
    const TrackCandidate c{perturbed(truth, yaw, k), 0.9f, 0.5f, points};
    single_sum += geometry::box_iou_fast(c.box, truth).iou;
    tracker.update({&c, 1}, v.o, k + 1);
    ASSERT_EQ(tracker.track_count(), 1);
    fused.push_back(geometry::box_iou_fast(tracker.track(0).box, truth).iou);
  }
  const Track& t = tracker.track(0);
  EXPECT_EQ(t.view_total, 8);
  EXPECT_EQ(t.misses, 0);
  EXPECT_GT(fused.back(), 0.85);
  EXPECT_GT(fused.back(), single_sum / 8 + 0.1);  // tighter than a single frame on average
  EXPECT_GT(fused.back(), fused.front());
  EXPECT_NEAR(t.angular_spread, M_PI, 0.05);      // views all around
  EXPECT_NEAR((t.box.center - truth.center).norm(), 0.0, 0.03);
  // Eight views of log-odds log(0.9 / 0.1) each.
  const double p = 0.9f;
  EXPECT_NEAR(t.log_odds, 8 * std::log(p / (1 - p)), 1e-9);
}

TEST(TargetTrack, TwoObjectsSideBySideAreNeverMerged) {
  const OrientedBox a = yaw_box({0.0, 0.15, 0.0}, {0.3, 0.3, 0.3}, 0.0);
  const OrientedBox b = yaw_box({0.5, 0.15, 0.0}, {0.3, 0.3, 0.3}, 0.0);  // 20 cm apart
  TargetTracker tracker;
  for (int k = 0; k < 10; ++k) {
    const Eigen::Vector3d camera = around({0.25, 0, 0}, 2.0, -M_PI / 2 + 0.1 * (k - 5));
    View v(camera, {0.25, 0.15, 0.0});
    const auto pa = visible_points(a, camera), pb = visible_points(b, camera);
    // Each seen in turn, then both in one frame.
    std::vector<TrackCandidate> c;
    if (k % 3 != 1) c.push_back({perturbed(a, 0.0, k), 0.8f, 0.4f, pa});
    if (k % 3 != 0) c.push_back({perturbed(b, 0.0, k + 1), 0.7f, 0.6f, pb});
    tracker.update(c, v.o, k + 1);
  }
  ASSERT_EQ(tracker.track_count(), 2);
  for (int i = 0; i < 2; ++i) {
    const Track& t = tracker.track(i);
    const OrientedBox& truth = (t.box.center - a.center).norm() < (t.box.center - b.center).norm() ? a : b;
    EXPECT_LT((t.box.center - truth.center).norm(), 0.06) << i;
    EXPECT_GT(geometry::box_iou_fast(t.box, truth).iou, 0.6) << i;
  }
  EXPECT_NE((tracker.track(0).box.center - a.center).norm() < 0.1, (tracker.track(1).box.center - a.center).norm() < 0.1);
}

TEST(TargetTrack, NestedProposalsOfOneObjectAreOneViewOfOneTrack) {
  // A statue, the statue with a strip of its shelf and its head: one track, one view a
  // frame, the surest of the three.
  const OrientedBox whole = yaw_box({0, 0.2, 0}, {0.2, 0.4, 0.2}, 0.0);
  const OrientedBox with_shelf = yaw_box({0, 0.18, 0}, {0.3, 0.44, 0.25}, 0.0);
  const OrientedBox head = yaw_box({0, 0.35, 0}, {0.1, 0.1, 0.1}, 0.0);
  TargetTracker tracker;
  View v({0, 1.2, -2}, whole.center);
  const auto p = visible_points(whole, {0, 1.2, -2});
  const std::vector<TrackCandidate> c = {{with_shelf, 0.99f, 0.3f, p}, {whole, 0.98f, 0.7f, p}, {head, 0.99f, 0.1f, p}};
  tracker.update(c, v.o, 1);
  ASSERT_EQ(tracker.track_count(), 1);
  EXPECT_EQ(tracker.track(0).view_total, 1);
  EXPECT_FLOAT_EQ(tracker.track(0).confidence_now, 0.7f);
}

TEST(TargetTrack, AMovingCameraGivesTheStaticCamerasBox) {
  // The sensor's points are in each camera's frame; the agent's own pose takes them to
  // the world. Whatever the poses, the world-frame box is the same.
  const OrientedBox truth = yaw_box({0.4, 0.3, 1.5}, {0.4, 0.6, 0.25}, -0.4);
  TargetTracker moving, still;
  const Eigen::Vector3d fixed = around(truth.center, 2.0, 0.3);
  for (int k = 0; k < 6; ++k) {
    const Eigen::Vector3d camera = around(truth.center, 1.5 + 0.2 * k, 0.3 + 0.4 * k);
    View vm(camera, truth.center), vs(fixed, truth.center);
    // What the moving camera measured, in its own frame, back to the world by its pose.
    std::vector<Eigen::Vector3f> measured;
    for (const Eigen::Vector3f& p_W : visible_points(truth, fixed)) {
      const Eigen::Vector3d p_C = vm.o.X_WC.inverse() * p_W.cast<double>();
      measured.push_back((vm.o.X_WC * p_C).cast<float>());
    }
    const std::vector<Eigen::Vector3f> direct = visible_points(truth, fixed);
    const TrackCandidate cm{perturbed(truth, -0.4, k), 0.9f, 0.5f, measured};
    const TrackCandidate cs{perturbed(truth, -0.4, k), 0.9f, 0.5f, direct};
    moving.update({&cm, 1}, vm.o, k + 1);
    still.update({&cs, 1}, vs.o, k + 1);
  }
  ASSERT_EQ(moving.track_count(), 1);
  ASSERT_EQ(still.track_count(), 1);
  const OrientedBox &bm = moving.track(0).box, &bs = still.track(0).box;
  EXPECT_LT((bm.center - bs.center).norm(), 1e-5);
  EXPECT_LT((bm.size - bs.size).norm(), 1e-5);
  EXPECT_LT((bm.rotation - bs.rotation).norm(), 1e-9);
  EXPECT_EQ(still.track(0).angular_spread, 0.0);
  EXPECT_GT(moving.track(0).angular_spread, 1.5);
}

TEST(TargetTrack, AMissIsCountedOnlyWhenTheTrackShouldHaveBeenSeen) {
  const OrientedBox box = yaw_box({0, 0.3, 2}, {0.3, 0.3, 0.3}, 0.0);
  TargetTracker tracker;
  const Eigen::Vector3d camera(0, 1.0, 0);
  View first(camera, box.center);
  const auto p = visible_points(box, camera);
  const TrackCandidate c{box, 0.9f, 0.5f, p};
  tracker.update({&c, 1}, first.o, 1);
  const double evidence = tracker.track(0).log_odds;
  // Facing away: not a miss.
  View away(camera, camera - (box.center - camera));
  tracker.update({}, away.o, 2);
  EXPECT_EQ(tracker.track(0).misses, 0);
  // Facing it, but something 0.5 m in front of the camera hides it: not a miss.
  View hidden(camera, box.center, 0.5f);
  tracker.update({}, hidden.o, 3);
  EXPECT_EQ(tracker.track(0).misses, 0);
  // Facing it with nothing in front: a miss.
  View open(camera, box.center);
  tracker.update({}, open.o, 4);
  EXPECT_EQ(tracker.track(0).misses, 1);
  EXPECT_DOUBLE_EQ(tracker.track(0).log_odds, evidence - TrackOptions{}.miss_penalty);
  EXPECT_FALSE(tracker.track(0).seen_now);
  EXPECT_EQ(tracker.track(0).confidence_now, 0.0f);
  // Beyond miss_max_range_m: not a miss.
  View far(Eigen::Vector3d(0, 1.0, -5), box.center);
  tracker.update({}, far.o, 5);
  EXPECT_EQ(tracker.track(0).misses, 1);
}

TEST(TargetTrack, MemoryStaysWithinItsBound) {
  TrackOptions options;
  TargetTracker tracker(options);
  std::vector<std::vector<Eigen::Vector3f>> clouds(30);
  std::uint64_t state = 12345;
  auto uniform = [&] {
    state = state * 6364136223846793005ull + 1442695040888963407ull;
    return static_cast<double>(state >> 11) / 9007199254740992.0;
  };
  for (auto& cloud : clouds) {
    for (int i = 0; i < 3000; ++i) cloud.push_back(Eigen::Vector3f(uniform(), uniform(), uniform()) - Eigen::Vector3f(0.5f, 0, 0.5f));
  }
  // 30 objects far apart, each seen 40 times with a cloud over a 1 m cube.
  for (int k = 0; k < 400; ++k) {
    const int object = k % 30;
    const Eigen::Vector3d center(3.0 * object, 0.5, 0.0);
    std::vector<Eigen::Vector3f> points;
    for (const auto& q : clouds[static_cast<size_t>((k * 7) % 30)]) points.push_back(q + center.cast<float>());
    View v(center + Eigen::Vector3d(0, 0.7, -2), center);
    const TrackCandidate c{yaw_box(center, {1, 1, 1}, 0.0), 0.9f, static_cast<float>(0.1 + 0.8 * uniform()), points};
    tracker.update({&c, 1}, v.o, k + 1);
    ASSERT_LE(tracker.track_count(), options.max_tracks);
    for (int i = 0; i < tracker.track_count(); ++i) {
      const Track& t = tracker.track(i);
      ASSERT_LE(static_cast<int>(t.views.size()), options.max_views);
      ASSERT_LE(4 * t.cloud.size(), 3 * options.voxel_capacity);
      ASSERT_EQ(t.cloud.capacity(), options.voxel_capacity);
    }
  }
  EXPECT_EQ(tracker.track_count(), options.max_tracks);
  // A 1 m cube of points coarsens the 2 cm voxels: the grid never grows.
  EXPECT_GT(tracker.track(0).cloud.voxel_m(), options.voxel_m);
  // The bound the docs state: 8 tracks x 2,048 voxels, their views and the refit's scratch.
  std::printf("tracker memory bound: %zu bytes\n", tracker.memory_bound_bytes());
  EXPECT_LT(tracker.memory_bound_bytes(), std::size_t{1} << 20);
  EXPECT_GT(tracker.memory_bound_bytes(), std::size_t{8} * 2048 * 32);
}

TEST(TargetTrack, TheSameInputsGiveTheSameBits) {
  auto run = [] {
    const OrientedBox truth = yaw_box({1.0, 0.2, 2.0}, {0.25, 0.4, 0.2}, 0.7);
    const OrientedBox other = yaw_box({2.0, 0.2, 2.5}, {0.25, 0.4, 0.2}, 0.1);
    TargetTracker tracker;
    std::vector<float> bits;
    for (int k = 0; k < 12; ++k) {
      const Eigen::Vector3d camera = around({1.5, 0, 2.2}, 2.5, 0.25 * k);
      View v(camera, {1.5, 0.2, 2.2});
      const auto pa = visible_points(truth, camera), pb = visible_points(other, camera);
      std::vector<TrackCandidate> c = {{perturbed(truth, 0.7, k), 0.9f, 0.45f, pa}};
      if (k % 2 == 0) c.push_back({perturbed(other, 0.1, k), 0.3f, 0.2f, pb});
      tracker.update(c, v.o, k + 1);
      for (int i = 0; i < tracker.track_count(); ++i) {
        const TrackFeatures x = tracker.features(i, sim::Category::kStatue);
        bits.insert(bits.end(), x.data(), x.data() + x.size());
      }
    }
    return bits;
  };
  const std::vector<float> a = run(), b = run();
  ASSERT_EQ(a.size(), b.size());
  EXPECT_EQ(std::memcmp(a.data(), b.data(), a.size() * sizeof(float)), 0);
  // The features of a track: finite, the statue's one-hot set.
  for (float v : a) EXPECT_TRUE(std::isfinite(v));
  EXPECT_EQ(a[kTrackFeatureCount - 6 + 5], 1.0f);
}

TEST(TargetTrack, BadOptionsAndCandidatesAreRefused) {
  TrackOptions o;
  o.voxel_capacity = 1000;
  try {
    o.validate("configs/track.yaml");
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("configs/track.yaml: key 'track.voxel_capacity': must be a power of two"),
              std::string::npos)
        << e.what();
  }
  o = TrackOptions{};
  o.max_tracks = 0;
  EXPECT_THROW(TargetTracker{o}, InputError);
  o = TrackOptions{};
  o.gate_iou = 0.0;
  EXPECT_THROW(o.validate("x"), InputError);
  TargetTracker tracker;
  View v({0, 1, 0}, {0, 0, 2});
  TrackCandidate bad{yaw_box({0, 0, 2}, {0.2, 0.2, 0.2}, 0.0), 0.9f, 0.5f, {}};
  bad.box.center.x() = NAN;
  // A box that is not finite is the caller's bug: an internal error, not a result.
  EXPECT_DEATH(tracker.update({&bad, 1}, v.o, 1), "AOS_DEMAND");
}

TrackModel small_model() {
  TrackModel m;
  m.config_hash = "0123456789abcdef";
  m.detector_hash = "fedcba9876543210";
  m.options.gate_center_m = 0.27;
  m.options.union_refit = false;
  m.stop_threshold = 0.45;
  m.controller_mean = Eigen::VectorXf::LinSpaced(kTrackFeatureCount, -1.0f, 1.0f);
  m.controller_scale = Eigen::VectorXf::LinSpaced(kTrackFeatureCount, 0.5f, 2.0f);
  m.controller = Mlp::zeros(kTrackFeatureCount, 4, 1);
  for (int i = 0; i < m.controller.w1.size(); ++i) m.controller.w1.data()[i] = std::sin(0.37f * static_cast<float>(i));
  m.controller.b1.setConstant(0.1f);
  m.controller.w2 << 0.3f, -0.2f, 0.5f, 0.1f;
  m.controller.b2(0) = 0.05f;
  return m;
}

TEST(TrackModel, RoundTripsThroughItsFileToTheSameBits) {
  const TrackModel m = small_model();
  const std::string text = track_model_json(m);
  const TrackModel back = parse_track_model(text, "track.json");
  EXPECT_EQ(track_model_json(back), text);
  EXPECT_EQ(back.options.gate_center_m, 0.27);
  EXPECT_FALSE(back.options.union_refit);
  EXPECT_EQ(back.stop_threshold, 0.45);
  TrackFeatures x = TrackFeatures::LinSpaced(-0.3f, 2.0f);
  Eigen::VectorXf s1, h1, s2, h2;
  const float a = track_controller_output(m, x, s1, h1), b = track_controller_output(back, x, s2, h2);
  EXPECT_EQ(a, b);
  EXPECT_NE(a, m.controller.b2(0));  // the hidden layer is used
}

TEST(TrackModel, BadFilesAreRefusedNamingTheField) {
  const std::string signed_text = track_model_json(small_model());
  // The field checks edit the text without its checksum (a file written before checksums);
  // with it, any edit is refused by the checksum first.
  nlohmann::ordered_json unsigned_json = nlohmann::ordered_json::parse(signed_text);
  unsigned_json.erase("checksum");
  const std::string good = unsigned_json.dump(1) + "\n";
  auto error_of = [](const std::string& text) {
    try {
      parse_track_model(text, "m.json");
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  auto replaced = [&](const std::string& from, const std::string& to) {
    std::string t = good;
    const size_t at = t.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    return t.replace(at, from.size(), to);
  };
  EXPECT_EQ(error_of("{"), "m.json: not valid JSON (truncated or corrupt model file?)");
  std::string edited = signed_text;
  edited.replace(edited.find("\"stop_threshold\": 0.45"), 22, "\"stop_threshold\": 0.46");
  EXPECT_EQ(error_of(edited), "m.json: field 'checksum': does not match the file's body (the file was changed or corrupted)");
  EXPECT_EQ(error_of(replaced("\"aos-track\"", "\"aos-detector\"")),
            "m.json: not a track model (field 'format' is not \"aos-track\")");
  EXPECT_NE(error_of(replaced("\"feature_count\": 26", "\"feature_count\": 25")).find("field 'feature_count'"),
            std::string::npos);
  EXPECT_NE(error_of(replaced("\"max_tracks\": 8", "\"max_tracks\": 0")).find("key 'track.max_tracks'"), std::string::npos);
  EXPECT_NE(error_of(replaced("\"max_views\": 16,", "")).find("field 'track.max_views': missing"), std::string::npos);
  EXPECT_NE(error_of(replaced("\"stop_threshold\": 0.45", "\"stop_threshold\": 1.5")).find("field 'stop_threshold': must be in (0, 1)"),
            std::string::npos);
  EXPECT_NE(error_of(replaced("\"union_refit\": false", "\"union_refit\": 1")).find("field 'track.union_refit'"),
            std::string::npos);
  // Fitted beside another detector: refused, naming both.
  const TrackModel m = small_model();
  try {
    check_track_detector(m, "models/track.json", "1111111111111111", "models/detector.json");
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("models/track.json: field 'detector_hash': fitted with detector fedcba9876543210, "
                                         "but models/detector.json is 1111111111111111"),
              std::string::npos)
        << e.what();
  }
  EXPECT_NO_THROW(check_track_detector(m, "t", "fedcba9876543210", "d"));
}

// A linear controller that reads one feature (standardisation off): the best track is the
// one with the largest value of it.
std::shared_ptr<const TrackModel> reading_feature(int feature) {
  auto m = std::make_shared<TrackModel>();
  m->controller_mean = Eigen::VectorXf::Zero(kTrackFeatureCount);
  m->controller_scale = Eigen::VectorXf::Ones(kTrackFeatureCount);
  m->controller = Mlp::zeros(kTrackFeatureCount, 0, 1);
  m->controller.w2(0, feature) = 1.0f;
  return m;
}

TEST(TrackedStop, TheShippedDetectorsTrackOfASearchHoldsTheTargetAndSeesOnlyTheFrames) {
  // The target's best view, then the agent looks and turns about: the frames' detections
  // of the target join one track, whose fused box is the target's. The same frames' bytes
  // alone, after the environment is gone, give the same tracks (no ground truth is read).
  const sim::SceneSpec spec{2, 5, sim::Category::kBox};
  const std::vector<sim::Action> actions = {sim::Action::kLookUp, sim::Action::kLookDown, sim::Action::kRotateLeft,
                                            sim::Action::kRotateRight, sim::Action::kRotateRight, sim::Action::kRotateLeft};
  std::vector<std::vector<std::uint8_t>> rgb;
  std::vector<std::vector<float>> depth;
  std::vector<sim::Observation> frames;
  geometry::OrientedBox truth;
  {
    sim::Env env;
    env.reset(spec);
    const auto best = sim::TargetViews(sim::EnvGroundTruth::scene(env), env.options().camera)
                          .best_view(sim::EnvGroundTruth::free_space(env));
    ASSERT_TRUE(best.has_value());
    sim::Observation o = env.reset(spec, best->pose);
    truth = sim::EnvGroundTruth::target(env).box;
    for (size_t t = 0; t <= actions.size(); ++t) {
      rgb.emplace_back(o.rgb.begin(), o.rgb.end());
      depth.emplace_back(o.depth.begin(), o.depth.end());
      frames.push_back(o);
      if (t < actions.size()) o = env.step(actions[t]).observation;
    }
  }
  for (size_t i = 0; i < frames.size(); ++i) frames[i].rgb = rgb[i], frames[i].depth = depth[i];
  auto run = [&] {
    auto detector = std::make_shared<ObjectDetector>(testing_support::shipped_detector());
    TrackedTarget tracked(detector, reading_feature(2));  // the track's largest frame confidence
    tracked.begin(spec.target);
    std::vector<double> boxes;
    for (size_t t = 0; t < frames.size(); ++t) {
      detector->analyse(frames[t]);
      tracked.update(frames[t], static_cast<int>(t) + 1);
      EXPECT_TRUE(tracked.best().has_value()) << t;
      if (!tracked.best()) continue;
      EXPECT_EQ(tracked.best()->confidence, tracked.tracker().track(tracked.best()->track).max_confidence);
      boxes.insert(boxes.end(), tracked.best()->box.center.data(), tracked.best()->box.center.data() + 3);
      boxes.insert(boxes.end(), tracked.best()->box.size.data(), tracked.best()->box.size.data() + 3);
    }
    const Track& best = tracked.tracker().track(tracked.best()->track);
    EXPECT_GE(best.view_total, 4);
    EXPECT_GT(geometry::box_iou_exact(tracked.best()->box, truth).iou, 0.4);
    return boxes;
  };
  const std::vector<double> a = run(), b = run();
  EXPECT_EQ(a, b);
}

}  // namespace
}  // namespace aos::detect
