// World 2 (docs/simulator.md, "World 2"): the Redwood depth model against its formula, the
// RGB noise's spread, the actuation noise against habitat-sim's LoCoBot table, baked light
// and shadows on known geometry, the clutter, determinism on 1 and 2 threads, and pinned
// frames.
#include <cmath>
#include <set>
#include <thread>

#include <gtest/gtest.h>

#include "src/common/fnv1a.h"
#include "src/common/random.h"
#include "src/sim/actuation_noise.h"
#include "src/sim/env.h"
#include "src/sim/lighting.h"
#include "src/sim/mesh_builder.h"
#include "src/sim/renderer.h"
#include "src/sim/sensor_noise.h"

namespace aos::sim {
namespace {

WorldOptions world2() { return world_defaults(2); }

double normal_cdf(double x) { return 0.5 * std::erfc(-x / std::sqrt(2.0)); }

// The Redwood model on a flat frame at depth d, without jitter or shadows (the frame is
// uniform): d' = 35.130 * 8 / q with q = round(8 * (35.130 / d + N(0, 1) * sigma)). Its
// mean and standard deviation follow from the probabilities of each q.
struct Moments {
  double mean = 0, sd = 0;
};
Moments redwood_moments(double d, double sigma, double levels = 8.0) {
  const double disparity = kRedwoodDisparity / d;
  double p_sum = 0, m1 = 0, m2 = 0;
  const int centre = static_cast<int>(std::lround(levels * disparity));
  for (int q = std::max(1, centre - 40); q <= centre + 40; ++q) {
    const double lo = (q - 0.5) / levels - disparity, hi = (q + 0.5) / levels - disparity;
    const double p = normal_cdf(hi / sigma) - normal_cdf(lo / sigma);
    const double value = kRedwoodDisparity * levels / q;
    p_sum += p, m1 += p * value, m2 += p * value * value;
  }
  m1 /= p_sum, m2 /= p_sum;
  return {m1, std::sqrt(std::max(0.0, m2 - m1 * m1))};
}

// The mean and spread of 20 noisy 200 x 150 frames of a flat depth d, and the smallest value.
struct Measured {
  double mean = 0, sd = 0;
  float min = 0;
};
Measured measured_moments(SensorNoise& noise, double d, std::uint64_t seed) {
  const int w = 200, h = 150;
  double sum = 0, sum2 = 0;
  long n = 0;
  float min = INFINITY;
  std::vector<std::uint8_t> rgb(3 * w * h, 128);
  std::vector<float> depth(w * h);
  for (std::uint64_t step = 0; step < 20; ++step) {
    std::fill(depth.begin(), depth.end(), static_cast<float>(d));
    noise.apply(seed, step, w, h, rgb, depth);
    for (const float x : depth) sum += x, sum2 += static_cast<double>(x) * x, ++n, min = std::min(min, x);
  }
  const double mean = sum / n;
  return {mean, std::sqrt(sum2 / n - mean * mean), min};
}

class RedwoodDepth : public testing::TestWithParam<double> {};

TEST_P(RedwoodDepth, ErrorMeanAndSpreadFollowTheFormula) {
  const double d = GetParam();
  SensorNoise noise(world2().sensor);
  const double sigma = noise.options().depth_disparity_sigma;
  const Moments expected = redwood_moments(d, sigma);
  const Measured m = measured_moments(noise, d, 42);
  ASSERT_GT(m.min, 0.0f);  // no edge, in range: every pixel returns
  const double mean = m.mean, sd = m.sd;
  // 600,000 pixels: the mean within 10 % of the spread, the spread within 5 %.
  EXPECT_NEAR(mean, expected.mean, 0.1 * expected.sd + 1e-6) << "at " << d << " m";
  EXPECT_NEAR(sd, expected.sd, 0.05 * expected.sd) << "at " << d << " m";
  // Never more than the noise's spread plus a quantisation step (d^2 / 281 m: 3 cm at 3 m).
  const double step_m = d * d / (8.0 * kRedwoodDisparity);
  EXPECT_LT(sd, step_m * (1.0 + 8.0 * sigma) + 1e-4);
  RecordProperty("depth_sd_mm_at_" + std::to_string(static_cast<int>(d)) + "m", std::to_string(1e3 * sd));
}

INSTANTIATE_TEST_SUITE_P(Ranges, RedwoodDepth, testing::Values(1.0, 2.0, 4.0, 8.0));

// Half the multiplier: half the disparity noise and twice the quantisation levels.
TEST(SensorNoise, TheMultiplierScalesTheDisparityNoiseAndStep) {
  SensorNoiseOptions options = world2().sensor;
  options.noise_multiplier = 0.5;
  SensorNoise noise(options);
  for (const double d : {2.0, 4.0}) {
    const Moments expected = redwood_moments(d, 0.5 * options.depth_disparity_sigma, 16.0);
    const Measured m = measured_moments(noise, d, 7);
    const double mean = m.mean, sd = m.sd;
    EXPECT_NEAR(mean, expected.mean, 0.1 * expected.sd + 1e-6) << d;
    EXPECT_NEAR(sd, expected.sd, 0.05 * expected.sd) << d;
    EXPECT_LT(sd, redwood_moments(d, options.depth_disparity_sigma).sd) << d;
  }
}

TEST(SensorNoise, NoReturnPastTenMetresNorBehindAnEdgeAndNothingAtZero) {
  const int w = 40, h = 10;
  std::vector<std::uint8_t> rgb(3 * w * h, 0);
  std::vector<float> depth(w * h);
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) depth[v * w + u] = u < 10 ? 12.0f : (u < 20 ? 1.0f : 3.0f);
  }
  depth[4 * w + 30] = 0.0f;  // an even pixel: its 2 x 2 block has no return
  SensorNoiseOptions options = world2().sensor;
  options.depth_pixel_jitter_px = 0.0;  // exact columns
  SensorNoise noise(options);
  noise.apply(1, 0, w, h, rgb, depth);
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < 10; ++u) EXPECT_EQ(depth[v * w + u], 0.0f) << "past 10 m";
    EXPECT_EQ(depth[v * w + 20], 0.0f) << "the far side of the 1 m -> 3 m edge";
    EXPECT_GT(depth[v * w + 19], 0.0f) << "the near side returns";
    EXPECT_GT(depth[v * w + 25], 0.0f);
  }
  for (const int i : {4 * w + 30, 4 * w + 31, 5 * w + 30, 5 * w + 31}) EXPECT_EQ(depth[i], 0.0f);
}

TEST(SensorNoise, RgbNoiseHasHabitatsSpreadAndZeroIsClean) {
  const int w = 300, h = 300;
  std::vector<std::uint8_t> rgb(3 * w * h, 128);
  std::vector<float> depth(w * h, 2.0f);
  SensorNoise noise(world2().sensor);
  noise.apply(3, 1, w, h, rgb, depth);
  double sum = 0, sum2 = 0;
  for (const std::uint8_t c : rgb) sum += c - 128.0, sum2 += (c - 128.0) * (c - 128.0);
  const double n = static_cast<double>(rgb.size());
  // sigma 0.2 times intensity 0.1 on 0..1: 5.1 levels of 255 (rounding adds 1/12 in variance).
  EXPECT_NEAR(sum / n, 0.0, 0.05);
  EXPECT_NEAR(std::sqrt(sum2 / n), std::sqrt(5.1 * 5.1 + 1.0 / 12), 0.1);
  SensorNoiseOptions clean = world2().sensor;
  clean.noise_multiplier = 0.0;
  std::vector<std::uint8_t> rgb2(3 * w * h, 128);
  std::vector<float> depth2(w * h, 2.0f);
  SensorNoise(clean).apply(3, 1, w, h, rgb2, depth2);
  EXPECT_TRUE(std::all_of(rgb2.begin(), rgb2.end(), [](std::uint8_t c) { return c == 128; }));
  EXPECT_TRUE(std::all_of(depth2.begin(), depth2.end(), [](float d) { return d == 2.0f; }));
}

// The truncated normal's variance is the normal's times 1 - 2 * 3 * phi(3) / (2 Phi(3) - 1).
constexpr double kTruncatedShare = 0.97334;

TEST(ActuationNoise, MovesAndTurnsHaveTheLocobotTablesMeanAndVariance) {
  for (const auto& [action, model] : {std::pair{Action::kMoveAhead, kLocobotMove}, std::pair{Action::kRotateLeft, kLocobotTurn}}) {
    for (const double multiplier : {1.0, 0.5}) {
      Random rng(99);
      const int n = 200000;
      double s[3] = {0, 0, 0}, s2[3] = {0, 0, 0};
      for (int i = 0; i < n; ++i) {
        const MotionError e = draw_motion_error(action, multiplier, 0.25, rng);
        const double v[3] = {e.along_m, e.across_m, e.yaw_rad};
        for (int k = 0; k < 3; ++k) s[k] += v[k], s2[k] += v[k] * v[k];
      }
      const double mean[3] = {model.along_mean, model.across_mean, model.yaw_mean};
      const double variance[3] = {model.along_variance, model.across_variance, model.yaw_variance};
      for (int k = 0; k < 3; ++k) {
        const double m = s[k] / n, var = s2[k] / n - m * m;
        const double expected_var = multiplier * multiplier * variance[k] * kTruncatedShare;
        EXPECT_NEAR(m, multiplier * mean[k], 4 * std::sqrt(expected_var / n)) << action_name(action) << " " << k;
        EXPECT_NEAR(var, expected_var, 0.02 * expected_var) << action_name(action) << " " << k;
      }
    }
  }
  Random rng(1);
  const MotionError look = draw_motion_error(Action::kLookUp, 1.0, 0.25, rng);
  EXPECT_EQ(look.along_m, 0.0);
  EXPECT_EQ(look.yaw_rad, 0.0);
}

TEST(ActuationNoise, TheCameraDriftsWhileTheAgentBelievesItsCommands) {
  SceneSpec spec{4, 11, Category::kBox, world2()};
  spec.world.actuation.multiplier = 1.0;
  Env env;
  const Observation start = env.reset(spec);
  const AgentPose believed_start = start.pose;
  int moves = 0;
  for (int i = 0; i < 40; ++i) {
    const Action a = i % 5 == 4 ? Action::kRotateLeft : Action::kMoveAhead;
    const StepResult r = env.step(a);
    moves += r.success;
    // The observation's pose is the commanded one: on the 0.25 m lattice and 45 deg yaws.
    EXPECT_NEAR(std::fmod(r.pose.yaw_deg, 45.0), 0.0, 1e-9);
  }
  ASSERT_GT(moves, 5);
  const AgentPose& truth = EnvGroundTruth::true_pose(env);
  const AgentPose& own = env.pose();
  EXPECT_GT(std::hypot(truth.x - own.x, truth.z - own.z) + std::abs(truth.yaw_deg - own.yaw_deg), 0.01);
  (void)believed_start;
}

TEST(Lighting, ABoxBetweenThePointAndTheLightCastsAShadow) {
  ShadowCasters casters;
  casters.add_object({geometry::OrientedBox{Eigen::Vector3d(0, 1, 0), Eigen::Vector3d(0.5, 0.1, 0.5),
                                            Eigen::Matrix3d::Identity()}});
  const Eigen::Vector3f up = Eigen::Vector3f::UnitY();
  EXPECT_TRUE(casters.blocked({0, 0, 0}, up, 2.0f));
  EXPECT_FALSE(casters.blocked({0, 0, 0}, up, 0.9f));       // the light below the box
  EXPECT_FALSE(casters.blocked({0.3f, 0, 0}, up, 2.0f));    // beside it
  EXPECT_FALSE(casters.blocked({0, 1.0f, 0}, up, 2.0f));    // starting inside: never its own shadow
  EXPECT_TRUE(casters.blocked({-1, 1, 0}, Eigen::Vector3f::UnitX(), 2.0f));
}

TEST(Lighting, BakedLightIsLambertianWithFalloffAndShadowed) {
  RenderMesh mesh;
  mesh.bake_cell_m = 0.5f;
  MeshBuilder b(mesh, 1, Eigen::Vector3d::Zero(), 0.0);
  Surface s;
  b.box(Eigen::Vector3d(0, -0.05, 0), Eigen::Vector3d(4, 0.1, 4), s);  // a floor slab, gridded
  b.finish();
  ASSERT_GT(mesh.positions.size(), 24u);  // the top face is an 8 x 8 grid
  LightRig rig;
  rig.ceiling_position = Eigen::Vector3f(0, 2, 0);
  rig.ceiling_rgb = Eigen::Vector3f(1, 0.5f, 0.25f);
  rig.ambient_rgb = Eigen::Vector3f::Zero();
  rig.window.centre = Eigen::Vector3f(0, -5, 0);  // out of the way: no sky
  ShadowCasters none;
  bake_lighting(rig, none, mesh);
  std::vector<bool> top(mesh.positions.size(), false);  // the vertices of the up-facing face
  for (const RenderTriangle& t : mesh.triangles) {
    const Eigen::Vector3f& a = mesh.positions[t.v[0]];
    if ((mesh.positions[t.v[1]] - a).cross(mesh.positions[t.v[2]] - a).y() > 0) {
      for (const int v : t.v) top[v] = true;
    }
  }
  for (size_t v = 0; v < mesh.positions.size(); ++v) {
    const Eigen::Vector3f& p = mesh.positions[v];
    if (!top[v]) continue;
    const Eigen::Vector3f q = p + Eigen::Vector3f(0, 0.002f, 0);
    const float d = (rig.ceiling_position - q).norm(), cosine = (rig.ceiling_position.y() - q.y()) / d;
    const float r = d / rig.ceiling_falloff_m;
    EXPECT_NEAR(mesh.vertex_light[v].x(), cosine / (1 + r * r), 1e-5f);
    EXPECT_NEAR(mesh.vertex_light[v].y(), 0.5f * cosine / (1 + r * r), 1e-5f);
  }
  // A table top between the lamp and the floor's middle.
  ShadowCasters table;
  table.add_object({geometry::OrientedBox{Eigen::Vector3d(0, 0.75, 0), Eigen::Vector3d(1.2, 0.04, 1.2),
                                          Eigen::Matrix3d::Identity()}});
  bake_lighting(rig, table, mesh);
  for (size_t v = 0; v < mesh.positions.size(); ++v) {
    const Eigen::Vector3f& p = mesh.positions[v];
    if (!top[v]) continue;
    if (std::abs(p.x()) < 0.3f && std::abs(p.z()) < 0.3f) {
      EXPECT_EQ(mesh.vertex_light[v].x(), 0.0f) << "in the shadow";
    }
    if (std::abs(p.x()) > 1.9f) {
      EXPECT_GT(mesh.vertex_light[v].x(), 0.05f) << "lit";
    }
  }
}

TEST(Renderer, WorldTwoColoursAreTheAlbedoTimesTheInterpolatedLight) {
  RenderMesh mesh;
  mesh.bake_cell_m = 10.0f;  // albedos, no grid
  MeshBuilder b(mesh, 3, Eigen::Vector3d::Zero(), 0.0);
  Surface s;
  s.color_a = s.color_b = Eigen::Vector3f(0.8f, 0.4f, 0.2f);
  b.box(Eigen::Vector3d(0, 0, 3), Eigen::Vector3d(8, 8, 0.1), s);  // fills the 90 deg view
  b.finish();
  mesh.vertex_light.assign(mesh.positions.size(), Eigen::Vector3f(0.5f, 1.0f, 2.0f));
  geometry::PinholeCamera camera;
  camera.width = camera.height = 32;
  Renderer renderer(mesh, camera);
  Frame frame;
  renderer.render(geometry::camera_pose({0, 0, 0}, 0.0, 0.0), frame);
  const std::uint8_t albedo[3] = {204, 102, 51};  // 0.8, 0.4, 0.2 of 255, rounded
  for (int i = 0; i < 32 * 32; ++i) {
    ASSERT_EQ(frame.instance[i], 3);
    EXPECT_EQ(frame.rgb[3 * i], static_cast<std::uint8_t>(albedo[0] * 0.5f + 0.5f));
    EXPECT_EQ(frame.rgb[3 * i + 1], albedo[1]);
    EXPECT_EQ(frame.rgb[3 * i + 2], albedo[2] * 2);
  }
}

TEST(SceneWorld2, SameFurnitureMoreClutterLookalikesAndOneTarget) {
  int lookalikes = 0, occluded = 0, scenes = 0;
  double min_scale = 10, max_scale = 0;
  for (int room = 1; room <= 30; room += 3) {
    for (const Category target : target_categories()) {
      const std::uint64_t seed = 7u * static_cast<std::uint64_t>(room);
      const Scene w1 = generate_scene(SceneSpec{room, seed, target});
      const Scene w2 = generate_scene(SceneSpec{room, seed, target, world2()});
      ++scenes;
      // The structure and the furniture (everything before the target) are world 1's.
      size_t k = 0;
      for (; k < w1.objects.size() && w1.objects[k].instance_id != w1.target_instance; ++k) {
        ASSERT_EQ(w1.objects[k].category, w2.objects[k].category);
        // (The gridded faces' bounds may differ in the last bits.)
        ASSERT_LT((w1.objects[k].box.center - w2.objects[k].box.center).norm(), 1e-9);
      }
      int of_target = 0, small = 0;
      std::set<std::uint16_t> near_target;
      const SceneObject& t = w2.object(w2.target_instance);
      for (const SceneObject& o : w2.objects) {
        of_target += o.category == target;
        lookalikes += o.category >= Category::kFigurine;
        if (o.category >= Category::kBox && o.instance_id != w2.target_instance) {
          ++small;
          if (o.support == t.support && (o.box.center - t.box.center).head<2>().norm() < 0.6) near_target.insert(o.instance_id);
        }
      }
      EXPECT_EQ(of_target, 1);
      EXPECT_GE(small, 12) << "room " << room;  // 20-35 drawn, some find no place
      occluded += !near_target.empty();
      ASSERT_EQ(w2.mesh.vertex_light.size(), w2.mesh.positions.size());
      EXPECT_GT(w2.mesh.triangles.size(), w1.mesh.triangles.size());
      // The target's size relative to world 1's variant is not checked directly (the two
      // draws may pick other variants); its scale spread shows in the box volumes below.
      const double volume = t.box.size.prod();
      min_scale = std::min(min_scale, volume), max_scale = std::max(max_scale, volume);
    }
  }
  EXPECT_GT(lookalikes, scenes * 3);
  EXPECT_GT(occluded, scenes / 3);
  EXPECT_GT(max_scale / min_scale, 10.0);
}

// Hashes every byte of a world-2 walk's frames (RGB, depth, instances).
std::uint64_t walk_hash(int threads, SceneSpec spec, int steps) {
  Env env;
  const Observation o = env.reset(spec);
  Fnv1a64 hash;
  auto add = [&](const Observation& ob) {
    hash.bytes(ob.rgb.data(), ob.rgb.size());
    hash.bytes(ob.depth.data(), ob.depth.size() * sizeof(float));
    const auto ids = EnvGroundTruth::instance_image(env);
    hash.bytes(ids.data(), ids.size() * sizeof(std::uint16_t));
  };
  add(o);
  Random rng(5);
  for (int i = 0; i < steps; ++i) {
    const Action a = static_cast<Action>(rng.index(kActionCount));
    if (env.begin_step(a)) {
      if (threads == 1) {
        env.draw_part(0, 1);
      } else {
        std::vector<std::thread> pool;
        for (int k = 0; k < threads; ++k) pool.emplace_back([&env, k, threads] { env.draw_part(k, threads); });
        for (auto& t : pool) t.join();
      }
    }
    add(env.finish_step().observation);
  }
  return hash.digest();
}

TEST(EnvWorld2, SameSeedSameBytesOnOneAndTwoThreads) {
  const SceneSpec spec{9, 3, Category::kStatue, world2()};
  const std::uint64_t one = walk_hash(1, spec, 25);
  EXPECT_EQ(one, walk_hash(2, spec, 25));
  EXPECT_EQ(one, walk_hash(1, spec, 25));
  SceneSpec other = spec;
  other.seed = 4;
  EXPECT_NE(one, walk_hash(1, other, 25));
}

// World 2's frames, pinned: the scene generator, the bake, the lit rasteriser and the noise
// of 6 walks. The constant is gcc's (as world 1's pinned frames).
TEST(EnvWorld2, FramesHaveThePinnedBytes) {
  Fnv1a64 all;
  for (int room : {2, 9, 15, 21, 26, 30}) {
    const Category target = target_categories()[static_cast<size_t>(room % 6)];
    all.value(walk_hash(1, SceneSpec{room, static_cast<std::uint64_t>(room) * 13, target, world2()}, 10));
  }
  EXPECT_EQ(all.digest(), 0xb315d54e0a3c2701ull) << "hash 0x" << std::hex << all.digest();
}

}  // namespace
}  // namespace aos::sim
