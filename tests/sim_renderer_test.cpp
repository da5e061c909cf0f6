// Renderer: analytic depth (table-driven), exact pixel coverage of a known box, instance
// masks bounded by projected boxes, determinism, and golden images.
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <algorithm>
#include <fstream>
#include <thread>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "src/common/fnv1a.h"
#include "src/sim/env.h"
#include "src/sim/image_io.h"
#include "src/sim/mesh_builder.h"
#include "src/sim/renderer.h"

namespace aos::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;

// A camera at the origin looking along +z.
const Eigen::Isometry3d kAhead = geometry::camera_pose({0, 0, 0}, 0.0, 0.0);

struct DepthCase {
  double distance;
  int width, height;
  double yaw_deg;
};

class WallDepth : public testing::TestWithParam<DepthCase> {};

TEST_P(WallDepth, EveryPixelSeesTheWallAtItsDistance) {
  const DepthCase& c = GetParam();
  // A wall perpendicular to the optical axis at distance d (camera turned by yaw).
  RenderMesh mesh;
  const double yaw = c.yaw_deg * kPi / 180.0;
  const Eigen::Vector3d ahead(std::sin(yaw), 0, std::cos(yaw));
  MeshBuilder b(mesh, 5, ahead * (c.distance + 0.5), yaw);
  b.box({0, 0, 0}, {200, 200, 1.0}, Surface{});
  b.finish();
  geometry::PinholeCamera camera;
  camera.width = c.width, camera.height = c.height;
  Renderer renderer(mesh, camera);
  Frame frame;
  renderer.render(geometry::camera_pose({0, 0, 0}, yaw, 0.0), frame);
  for (size_t i = 0; i < frame.depth.size(); ++i) {
    ASSERT_NEAR(frame.depth[i], c.distance, 2e-6 * c.distance) << "pixel " << i;
    ASSERT_EQ(frame.instance[i], 5);
  }
}

INSTANTIATE_TEST_SUITE_P(Table, WallDepth,
                         testing::Values(DepthCase{0.5, 300, 300, 0}, DepthCase{1.0, 300, 300, 45},
                                         DepthCase{2.5, 128, 128, 90}, DepthCase{5.0, 160, 120, 0},
                                         DepthCase{10.0, 64, 48, -135}, DepthCase{0.05, 32, 32, 0}));

// A floor 1 m below the camera that runs behind it: its two top triangles are cut by the
// near plane (so they go in every block's bin), and every row below the horizon sees the
// floor at depth 1 / y (y: the row's ray slope), every row above sees nothing.
TEST(Renderer, AFloorCutByTheNearPlaneHasItsAnalyticDepth) {
  for (const int size : {300, 97}) {
    RenderMesh mesh;
    MeshBuilder b(mesh, 3, {0, -1.5, 0}, 0.0);
    b.box({0, 0, 0}, {200, 1, 200}, Surface{});
    b.finish();
    geometry::PinholeCamera camera;
    camera.width = camera.height = size;
    Renderer renderer(mesh, camera);
    Frame frame;
    renderer.render(kAhead, frame);
    const double f = camera.focal_px(), c = 0.5 * size;
    int checked = 0;
    for (int v = 0; v < size; ++v) {
      const double slope = (v + 0.5 - c) / f;
      for (int u = 0; u < size; ++u) {
        const int i = v * size + u;
        if (slope < 0) {
          ASSERT_EQ(frame.depth[i], 0.0f) << size << " px, pixel " << u << "," << v;
        } else if (slope > 0.03) {  // nearer than the floor's far edge
          ASSERT_NEAR(frame.depth[i], 1.0 / slope, 1e-4 / slope) << size << " px, pixel " << u << "," << v;
          ASSERT_EQ(frame.instance[i], 3);
          ++checked;
        }
      }
    }
    EXPECT_GT(checked, size * size / 3);
  }
}

TEST(Renderer, BoxOfKnownSizeCoversThePredictedPixels) {
  // A 1 m box face at z = 5: focal 150 px, so it spans 30 x 30 pixel centres
  // (135.5 .. 164.5) of a 300 x 300 image.
  RenderMesh mesh;
  MeshBuilder b(mesh, 9, {0, 0, 5.5}, 0.0);
  b.box({0, 0, 0}, {1, 1, 1}, Surface{});
  b.finish();
  Renderer renderer(mesh, geometry::PinholeCamera{});
  Frame frame;
  renderer.render(kAhead, frame);
  int covered = 0;
  for (int v = 0; v < 300; ++v) {
    for (int u = 0; u < 300; ++u) {
      const bool inside = u >= 135 && u < 165 && v >= 135 && v < 165;
      const int i = v * 300 + u;
      EXPECT_EQ(frame.instance[i] == 9, inside) << u << "," << v;
      if (inside) {
        ++covered;
        EXPECT_NEAR(frame.depth[i], 5.0, 1e-5);
      } else {
        EXPECT_EQ(frame.depth[i], 0.0f);
      }
    }
  }
  EXPECT_EQ(covered, 900);
}

TEST(Renderer, InstanceMasksLieInsideProjectedBoxes) {
  const geometry::PinholeCamera camera;
  int checked = 0;
  for (int room : {1, 3, 8, 15, 22, 30}) {
    Env env;
    env.reset(SceneSpec{room, 4, Category::kStatue});
    const Scene& scene = EnvGroundTruth::scene(env);
    for (int s = 0; s < 6; ++s) {
      if (s > 0) env.step(Action::kRotateLeft);
      const Eigen::Isometry3d X_CW = camera_pose_of(env.pose()).inverse();
      const auto ids = EnvGroundTruth::instance_image(env);
      for (const SceneObject& object : scene.objects) {
        if (object.category <= Category::kWindow) continue;  // structure spans the camera
        // Projected bounds of the 8 corners, if all are in front of the camera.
        double u0 = 1e9, v0 = 1e9, u1 = -1e9, v1 = -1e9;
        bool in_front = true;
        for (const auto& c : object.box.corners()) {
          const Eigen::Vector3d p = X_CW * c;
          if (p.z() < 0.05) in_front = false;
          const double u = camera.focal_px() * p.x() / p.z() + 150, v = camera.focal_px() * p.y() / p.z() + 150;
          u0 = std::min(u0, u), u1 = std::max(u1, u), v0 = std::min(v0, v), v1 = std::max(v1, v);
        }
        if (!in_front) continue;
        for (int v = 0; v < 300; ++v) {
          for (int u = 0; u < 300; ++u) {
            if (ids[v * 300 + u] != object.instance_id) continue;
            ASSERT_GE(u + 0.5, u0 - 1.0) << category_name(object.category);
            ASSERT_LE(u + 0.5, u1 + 1.0) << category_name(object.category);
            ASSERT_GE(v + 0.5, v0 - 1.0) << category_name(object.category);
            ASSERT_LE(v + 0.5, v1 + 1.0) << category_name(object.category);
            ++checked;
          }
        }
      }
    }
  }
  EXPECT_GT(checked, 10000);
}

TEST(Renderer, SameSceneSamePoseSameBytes) {
  Env a, b;
  a.reset(SceneSpec{7, 123, Category::kHousePlant});
  b.reset(SceneSpec{7, 123, Category::kHousePlant});
  for (const Action action : {Action::kMoveAhead, Action::kRotateRight, Action::kLookDown, Action::kMoveLeft}) {
    const StepResult ra = a.step(action), rb = b.step(action);
    ASSERT_TRUE(std::equal(ra.observation.rgb.begin(), ra.observation.rgb.end(), rb.observation.rgb.begin()));
    ASSERT_TRUE(std::equal(ra.observation.depth.begin(), ra.observation.depth.end(), rb.observation.depth.begin()));
    const auto ia = EnvGroundTruth::instance_image(a), ib = EnvGroundTruth::instance_image(b);
    ASSERT_TRUE(std::equal(ia.begin(), ia.end(), ib.begin()));
  }
}

// A frame drawn in parts (three, or one block each), in any order and on two threads at
// once, has the bytes of step(): what aos.VectorEnv relies on to share frames between
// threads.
TEST(Renderer, FramesDrawnInPartsHaveTheBytesOfOneDraw) {
  for (const int size : {300, 97}) {
    EnvOptions options;
    options.camera.width = options.camera.height = size;
    Env whole(options), banded(options);
    const SceneSpec spec{11, 4, Category::kStatue};
    whole.reset(spec), banded.reset(spec);
    int drawn = 0;
    for (const Action action : {Action::kRotateLeft, Action::kMoveAhead, Action::kLookDown, Action::kMoveAhead,
                                Action::kRotateRight, Action::kMoveAhead, Action::kLookUp, Action::kMoveBack}) {
      const StepResult w = whole.step(action);
      const bool draw = banded.begin_step(action);
      ASSERT_EQ(draw, w.success);
      if (draw && drawn++ % 2 == 0) {
        // Three parts, the last first on this thread, one on another.
        std::thread other([&] { banded.draw_part(1, 3); });
        banded.draw_part(2, 3);
        banded.draw_part(0, 3);
        other.join();
      } else if (draw) {
        // One block a part (as aos.VectorEnv draws), the odd blocks on another thread, the
        // even ones here from the bottom up.
        const int blocks = banded.frame_blocks();
        ASSERT_EQ(blocks, (size + Renderer::kRowsPerBlock - 1) / Renderer::kRowsPerBlock);
        std::thread other([&] {
          for (int b = 1; b < blocks; b += 2) banded.draw_part(b, blocks);
        });
        for (int b = (blocks - 1) / 2 * 2; b >= 0; b -= 2) banded.draw_part(b, blocks);
        other.join();
      }
      const StepResult b = banded.finish_step();
      EXPECT_EQ(b.success, w.success);
      EXPECT_EQ(b.collided, w.collided);
      ASSERT_TRUE(std::equal(w.observation.rgb.begin(), w.observation.rgb.end(), b.observation.rgb.begin()));
      ASSERT_TRUE(std::equal(w.observation.depth.begin(), w.observation.depth.end(), b.observation.depth.begin()));
      const auto iw = EnvGroundTruth::instance_image(whole), ib = EnvGroundTruth::instance_image(banded);
      ASSERT_TRUE(std::equal(iw.begin(), iw.end(), ib.begin()));
    }
    EXPECT_GE(drawn, 6) << size << " px";
  }
}

// An Env bound to the caller's memory draws there (the bytes of an unbound Env), its
// observations view that memory, and binding copies the frame it held.
TEST(Renderer, BoundFramesAreDrawnIntoTheCallersMemory) {
  EnvOptions options;
  options.camera.width = 40, options.camera.height = 30;
  const size_t pixels = 40 * 30;
  Env own(options), bound(options);
  const SceneSpec spec{5, 9, Category::kBox};
  const Observation start = own.reset(spec);
  bound.reset(spec);
  std::vector<std::uint8_t> rgb(3 * pixels, 7);
  std::vector<float> depth(pixels, -1.0f);
  std::vector<std::uint16_t> ids(pixels, 9);
  bound.bind_frame(rgb, depth, ids);
  auto holds = [&](const Observation& o) {
    return std::ranges::equal(o.rgb, rgb) && std::ranges::equal(o.depth, depth) &&
           std::ranges::equal(EnvGroundTruth::instance_image(own), ids);
  };
  EXPECT_TRUE(holds(start));
  int moved = 0;
  for (const Action action : {Action::kRotateLeft, Action::kMoveAhead, Action::kLookDown, Action::kMoveAhead}) {
    const StepResult o = own.step(action), b = bound.step(action);
    moved += o.success;
    EXPECT_TRUE(holds(o.observation));
    EXPECT_EQ(b.observation.rgb.data(), rgb.data());
    EXPECT_EQ(b.observation.depth.data(), depth.data());
    EXPECT_EQ(EnvGroundTruth::instance_image(bound).data(), ids.data());
  }
  EXPECT_GE(moved, 3);
}

// Every byte of the RGB, depth and instance images of 60 frames (ten rooms, six actions
// each), pinned: a change of the renderer's speed must not change a pixel (the golden
// images below allow edge pixels to flip). Regenerate only after a deliberate change.
TEST(Renderer, FramesHaveThePinnedBytes) {
  Fnv1a64 hash;
  for (int room = 3; room <= 30; room += 3) {
    Env env;
    env.reset(SceneSpec{room, static_cast<std::uint64_t>(room), target_categories()[static_cast<size_t>(room % 6)]});
    for (const Action action : {Action::kRotateLeft, Action::kMoveAhead, Action::kLookDown, Action::kMoveAhead,
                                Action::kRotateRight, Action::kLookUp}) {
      const StepResult r = env.step(action);
      hash.bytes(r.observation.rgb.data(), r.observation.rgb.size());
      hash.bytes(r.observation.depth.data(), sizeof(float) * r.observation.depth.size());
      const auto ids = EnvGroundTruth::instance_image(env);
      hash.bytes(ids.data(), sizeof(ids[0]) * ids.size());
    }
  }
  EXPECT_EQ(hash.digest(), 0x6f4baacda3239083ull) << "hash 0x" << std::hex << hash.digest();
}

// Golden images: 96 x 96 renders; regenerate with AOS_UPDATE_GOLDEN=1 after a deliberate
// change to the renderer or the generator (and look at them).
TEST(Renderer, GoldenImages) {
  const std::filesystem::path dir = std::filesystem::path(AOS_SOURCE_DIR) / "tests/data/golden";
  const bool update = std::getenv("AOS_UPDATE_GOLDEN") != nullptr;
  struct Golden {
    const char* name;
    SceneSpec spec;
    AgentPose start;
  };
  const Golden goldens[] = {
      {"room1_seed0_box", {1, 0, Category::kBox}, {}},
      {"room12_seed3_plant", {12, 3, Category::kHousePlant}, {}},
      {"room27_seed9_statue", {27, 9, Category::kStatue}, {}},
  };
  for (const Golden& g : goldens) {
    EnvOptions options;
    options.camera.width = options.camera.height = 96;
    Env env(options);
    const Observation o = env.reset(g.spec);
    const auto png = encode_rgb_png(o.rgb, o.width, o.height);
    const std::filesystem::path file = dir / (std::string(g.name) + ".png");
    if (update) {
      std::filesystem::create_directories(dir);
      std::ofstream(file, std::ios::binary).write(reinterpret_cast<const char*>(png.data()), png.size());
      continue;
    }
    const cv::Mat expected = cv::imread(file.string(), cv::IMREAD_COLOR);
    ASSERT_FALSE(expected.empty()) << "missing golden " << file;
    const cv::Mat actual = cv::imdecode(png, cv::IMREAD_COLOR);
    ASSERT_EQ(actual.size(), expected.size());
    // Mean error over all channels, and the share of pixels off by more than 8 levels
    // (an edge pixel may flip between neighbours if float rounding differs).
    double sum = 0;
    int off = 0;
    for (int i = 0; i < actual.rows * actual.cols; ++i) {
      int worst = 0;
      for (int k = 0; k < 3; ++k) {
        const int e = std::abs(static_cast<int>(actual.data[3 * i + k]) - static_cast<int>(expected.data[3 * i + k]));
        worst = std::max(worst, e);
        sum += e;
      }
      off += worst > 8;
    }
    EXPECT_LE(sum / (actual.rows * actual.cols * 3), 0.5) << g.name;
    EXPECT_LE(off, actual.rows * actual.cols / 200) << g.name;
  }
}

}  // namespace
}  // namespace aos::sim
