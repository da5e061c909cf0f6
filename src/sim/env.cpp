#include "src/sim/env.h"

#include <cmath>

#include "src/common/error.h"
#include "src/common/random.h"
#include "src/sim/actuation_noise.h"

namespace aos::sim {

AgentPose default_start_pose(const Scene& scene, const geometry::FreeSpace& free_space, std::uint64_t seed,
                             const AgentOptions&) {
  Random rng(mix_seed(seed, 0x57A27));
  const Eigen::AlignedBox2d plan = geometry::polygon_bounds(scene.room.floor);
  const double x0 = plan.min().x(), z0 = plan.min().y(), x1 = plan.max().x(), z1 = plan.max().y();
  for (int attempt = 0; attempt < 100000; ++attempt) {
    AgentPose pose;
    pose.x = rng.uniform(x0, x1);
    pose.z = rng.uniform(z0, z1);
    pose.yaw_deg = 45.0 * rng.index(8);
    pose.horizon_deg = rng.chance(0.5) ? 0 : 30;
    if (free_space.is_free({pose.x, pose.z})) return pose;
  }
  AOS_DEMAND(false && "no free start pose in the room");
  return {};
}

Env::Env(EnvOptions options) : options_(options) {}
Env::~Env() = default;

Observation Env::reset(const SceneSpec& spec, std::optional<AgentPose> start) {
  return reset(std::make_shared<const Scene>(generate_scene(spec)), start);
}

Observation Env::reset(std::shared_ptr<const Scene> scene, std::optional<AgentPose> start) {
  AOS_DEMAND(scene != nullptr);
  auto free_space = std::make_unique<geometry::FreeSpace>(scene->room, options_.agent.body);
  AgentPose pose = start ? *start : default_start_pose(*scene, *free_space, scene->spec.seed, options_.agent);
  if (!std::isfinite(pose.x) || !std::isfinite(pose.z) || !std::isfinite(pose.yaw_deg)) {
    throw InputError("start pose must be finite");
  }
  if (pose.horizon_deg != -30 && pose.horizon_deg != 0 && pose.horizon_deg != 30 && pose.horizon_deg != 60) {
    throw InputError("start horizon_deg must be -30, 0, 30 or 60, got " + std::to_string(pose.horizon_deg));
  }
  if (!free_space->is_free({pose.x, pose.z})) {
    throw InputError("start pose (" + format_short(pose.x) + ", " + format_short(pose.z) +
                     ") is not free: the agent's disc overlaps an obstacle or leaves the floor");
  }
  pose.yaw_deg = std::fmod(std::fmod(pose.yaw_deg, 360.0) + 360.0, 360.0);
  // A new renderer only when the scene changes: it keeps its buffers.
  if (scene != scene_ || renderer_ == nullptr) {
    renderer_ = std::make_unique<Renderer>(scene->mesh, options_.camera);
  }
  scene_ = std::move(scene);
  free_space_ = std::move(free_space);
  pose_ = true_pose_ = pose;
  steps_ = 0;
  const WorldOptions& world = scene_->spec.world;
  noisy_sensor_ = world.world >= 2 && world.sensor.noise_multiplier > 0.0;
  noise_.set_options(world.sensor);
  return observe();
}

StepResult Env::step(Action action) {
  if (begin_step(action)) draw_part(0, 1);
  return finish_step();
}

bool Env::begin_step(Action action) {
  AOS_DEMAND(scene_ != nullptr && "step before reset");
  ++steps_;
  const WorldOptions& world = scene_->spec.world;
  if (world.world >= 2 && world.actuation.multiplier > 0.0) {
    // The camera goes where the noisy actuation takes it; the agent believes it went where
    // it was told (dead reckoning), when the move was made at all.
    Random rng(mix_seed(mix_seed(scene_->spec.seed, 0xAC7A7E), steps_));
    const MotionError error = draw_motion_error(action, world.actuation.multiplier, options_.agent.step_m, rng);
    pending_ = apply_noisy_action(true_pose_, action, error, *free_space_, options_.agent);
    true_pose_ = pending_.pose;
    const AgentPose believed = pose_;
    pose_ = pending_.success ? commanded_pose(believed, action, options_.agent) : believed;
    pending_.pose = pose_;
  } else {
    pending_ = apply_action(pose_, action, *free_space_, options_.agent);
    pose_ = true_pose_ = pending_.pose;
  }
  // A refused action leaves the pose, hence the frame (the renderer is deterministic),
  // unchanged: the buffers already hold it.
  if (pending_.success) renderer_->prepare(camera_pose_of(true_pose_, options_.agent), frame_);
  noise_due_ = pending_.success;
  return pending_.success;
}

void Env::draw_part(int part, int parts) { renderer_->draw_part(frame_, part, parts); }

int Env::frame_blocks() const {
  AOS_DEMAND(renderer_ != nullptr && "frame_blocks before reset");
  return renderer_->blocks();
}

void Env::bind_frame(std::span<std::uint8_t> rgb, std::span<float> depth, std::span<std::uint16_t> instance) {
  frame_.bind(options_.camera.width, options_.camera.height, rgb, depth, instance);
}

StepResult Env::finish_step() {
  if (noise_due_) add_sensor_noise();
  noise_due_ = false;
  StepResult result;
  result.observation = current_observation();
  result.success = pending_.success;
  result.collided = pending_.collided;
  result.failed = pending_.failed;
  result.pose = pose_;
  return result;
}

Observation Env::observe() {
  renderer_->render(camera_pose_of(true_pose_, options_.agent), frame_);
  add_sensor_noise();
  return current_observation();
}

void Env::add_sensor_noise() {
  if (!noisy_sensor_) return;
  noise_.apply(mix_seed(scene_->spec.seed, static_cast<std::uint64_t>(scene_->spec.room)), steps_, frame_.width,
               frame_.height, frame_.rgb, frame_.depth);
}

Observation Env::current_observation() const {
  const Eigen::Isometry3d X_WC = camera_pose_of(pose_, options_.agent);
  Observation o;
  o.width = frame_.width;
  o.height = frame_.height;
  o.rgb = frame_.rgb;
  o.depth = frame_.depth;
  o.intrinsics = options_.camera;
  o.pose = pose_;
  o.X_WC = X_WC;
  return o;
}

const Scene& EnvGroundTruth::scene(const Env& env) { return *env.scene_; }
std::shared_ptr<const Scene> EnvGroundTruth::shared_scene(const Env& env) { return env.scene_; }
const geometry::FreeSpace& EnvGroundTruth::free_space(const Env& env) { return *env.free_space_; }
std::span<const std::uint16_t> EnvGroundTruth::instance_image(const Env& env) { return env.frame_.instance; }
const AgentPose& EnvGroundTruth::true_pose(const Env& env) { return env.true_pose_; }
const SceneObject& EnvGroundTruth::target(const Env& env) { return env.scene_->object(env.scene_->target_instance); }

}  // namespace aos::sim
