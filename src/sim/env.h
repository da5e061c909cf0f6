#pragma once
// The simulator's API (docs/simulator.md, "Env"): reset to a scene and a start pose, step
// with one of the eight actions. Observations carry only what the agent may see: RGB,
// depth, intrinsics and its own pose. Ground truth lives behind EnvGroundTruth.

#include <cstdint>
#include <memory>
#include <optional>
#include <span>

#include "geometry/camera.h"
#include "geometry/room.h"
#include "src/sim/agent.h"
#include "src/sim/renderer.h"
#include "src/sim/scene.h"
#include "src/sim/sensor_noise.h"

namespace aos::sim {

struct EnvOptions {
  geometry::PinholeCamera camera;  ///< 300 x 300, 90 deg horizontal field of view.
  AgentOptions agent;
};

/// Views into the environment's buffers, valid until the next reset or step.
struct Observation {
  int width = 0, height = 0;
  std::span<const std::uint8_t> rgb;  ///< 3 bytes a pixel, row-major, R G B.
  std::span<const float> depth;       ///< Metres along the optical axis.
  geometry::PinholeCamera intrinsics;
  AgentPose pose;
  Eigen::Isometry3d X_WC = Eigen::Isometry3d::Identity();  ///< The agent's own camera pose.
};

struct StepResult {
  Observation observation;
  bool success = true;    ///< AI2-THOR's lastActionSuccess.
  bool collided = false;
  bool failed = false;
  AgentPose pose;
};

/// A start pose derived deterministically from the seed: a free position, yaw a multiple
/// of 45 deg, horizon 0 or 30 deg.
AgentPose default_start_pose(const Scene& scene, const geometry::FreeSpace& free_space, std::uint64_t seed,
                             const AgentOptions& options = {});

class Env {
 public:
  explicit Env(EnvOptions options = {});
  ~Env();

  /// Generates the scene of `spec` and places the agent at `start` (default_start_pose
  /// without one). @throws InputError for a bad spec, a horizon not in {-30, 0, 30, 60} or
  /// a start pose that is not free.
  Observation reset(const SceneSpec& spec, std::optional<AgentPose> start = std::nullopt);
  /// The same with a scene built beforehand (shared, not copied).
  Observation reset(std::shared_ptr<const Scene> scene, std::optional<AgentPose> start = std::nullopt);

  StepResult step(Action action);

  /// step() in three parts, so that a batch can draw one frame on several threads
  /// (aos.VectorEnv): begin_step applies the action and, when the pose changed, prepares
  /// the frame, returning whether it must be drawn; draw_part(k, n) draws part k of n
  /// (Renderer::draw_part; the parts may be drawn concurrently); finish_step returns what
  /// step() would have. step() is exactly begin_step, draw_part(0, 1) when needed,
  /// finish_step.
  bool begin_step(Action action);
  void draw_part(int part, int parts);
  /// In world 2 it also adds the sensor noise to the frame drawn since begin_step (once).
  StepResult finish_step();
  /// The number of parts that each hold one block of rows (Renderer::blocks()).
  int frame_blocks() const;

  /// From now on the frames are drawn into the caller's memory (Frame::bind: the camera's
  /// width * height pixels; `instance` may be empty), which observations then view, so a
  /// batch of environments fills its batch buffers without a copy (aos.VectorEnv).
  void bind_frame(std::span<std::uint8_t> rgb, std::span<float> depth, std::span<std::uint16_t> instance = {});

  /// The agent's own pose: with actuation noise (world 2), what it commanded (dead
  /// reckoning), not where it is (EnvGroundTruth::true_pose).
  const AgentPose& pose() const { return pose_; }
  const EnvOptions& options() const { return options_; }

 private:
  friend class EnvGroundTruth;
  Observation observe();
  Observation current_observation() const;  // views of the buffers, no rendering
  void add_sensor_noise();                  // world 2: to the frame just drawn

  EnvOptions options_;
  std::shared_ptr<const Scene> scene_;
  std::unique_ptr<geometry::FreeSpace> free_space_;
  std::unique_ptr<Renderer> renderer_;
  Frame frame_;
  AgentPose pose_;       // the agent's own (commanded) pose
  AgentPose true_pose_;  // where the camera is; pose_ unless actuation noise is on
  ActionOutcome pending_;  // the outcome of the last begin_step
  SensorNoise noise_;
  bool noisy_sensor_ = false;
  bool noise_due_ = false;   // a frame was prepared and its noise is still to be added
  std::uint64_t steps_ = 0;  // actions since the reset: the noise's step
};

/// Ground truth for labels, rewards and evaluation only; agent code must not use it.
class EnvGroundTruth {
 public:
  static const Scene& scene(const Env& env);
  /// The scene, shared: for what must outlive the environment's next reset (a renderer of
  /// its mesh).
  static std::shared_ptr<const Scene> shared_scene(const Env& env);
  static const geometry::FreeSpace& free_space(const Env& env);
  /// Instance ids of the last rendered frame (same layout as Observation::depth).
  static std::span<const std::uint16_t> instance_image(const Env& env);
  static const SceneObject& target(const Env& env);
  /// Where the agent really is (its own pose() unless world 2's actuation noise is on).
  static const AgentPose& true_pose(const Env& env);
};

}  // namespace aos::sim
