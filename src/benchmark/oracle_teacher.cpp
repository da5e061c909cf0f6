#include "src/benchmark/oracle_teacher.h"

#include "src/common/error.h"

namespace aos::benchmark {

struct OracleTeacher::World {
  sim::Scene scene;
  geometry::FreeSpace free_space;
  sim::TargetViews views;
  std::vector<Eigen::Vector2d> viewpoints;
  Eigen::Vector3d target_center;

  World(const BenchmarkConfig& config, const Sample& s)
      : scene(sim::generate_scene(s.scene_spec())),
        free_space(scene.room),
        views(scene, geometry::PinholeCamera{}, target_view_options(config)),
        viewpoints(goal_viewpoints(config, scene, free_space, views)),
        target_center(scene.object(scene.target_instance).box.center) {}
};

OracleTeacher::OracleTeacher(const BenchmarkConfig& config, const Sample& sample, int max_length)
    : world_(std::make_unique<World>(config, sample)), options_(config.oracle) {
  options_.max_length = max_length;
  if (world_->viewpoints.empty()) {
    throw InputError("sample " + sample.id + ": the benchmark config finds no good view of its target "
                     "(was the benchmark made with another config?)");
  }
}

OracleTeacher::~OracleTeacher() = default;

std::optional<std::vector<sim::Action>> OracleTeacher::shortest(const sim::AgentPose& pose) const {
  const OracleResult r =
      find_shortest_view(pose, world_->free_space, world_->views, world_->target_center, world_->viewpoints, options_);
  if (r.status != OracleStatus::kFound) return std::nullopt;
  return r.actions;
}

std::optional<sim::Action> OracleTeacher::next_action(const sim::AgentPose& pose) const {
  const auto actions = shortest(pose);
  if (!actions || actions->empty()) return std::nullopt;
  return actions->front();
}

}  // namespace aos::benchmark
