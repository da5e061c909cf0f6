#pragma once
// The CMP baseline (paper [18], Gupta et al. 2017, "Cognitive Mapping and Planning";
// `aos_eval --method cmp`, docs/baselines.md): an egocentric top-down map built from depth
// and egomotion (src/plan/egocentric_map.h), the learned detector's target reports and its
// evidence for the target category written into it, read at two scales, and a two-scale,
// goal-conditioned value iteration planner over it (src/plan/cmp_network.h) whose head
// picks the action. Trained by imitation of the A* expert with DAgger
// (train/baselines/cmp_training.h). Agent-side only: depth, intrinsics, the agent's own
// pose, the detector's output and the target's name.

#include <array>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "src/benchmark/runner.h"
#include "src/common/random.h"
#include "src/detect/detector.h"
#include "src/plan/cmp_network.h"
#include "src/plan/egocentric_map.h"

namespace aos::plan {

/// The head's inputs beside the map: the camera's horizon (one-hot over -30, 0, 30, 60),
/// whether the detector reports the target in this frame and its confidence, whether the
/// last action was a move that the room refused (the pose did not change), and the target
/// category (one-hot over the six: the goal, as CMP is told its goal).
inline constexpr int kCmpExtras = 7 + 6;

/// What CMP sees at a step: the egocentric crops at both scales and the extras, kept from
/// frame to frame.
class CmpInputs {
 public:
  /// `shape` sets the crops' sizes and the coarse scale.
  CmpInputs(const EgocentricMapOptions& options, const CmpNetworkShape& shape);
  /// A new episode.
  void begin();
  /// Integrates the frame's depth, the detection (if any) and the detector's evidence for
  /// the target (every proposal's p(target), at its centre; `detector` has analysed `o`),
  /// and fills the crops and extra(). `last_action` is the action taken before this frame
  /// (none at the first).
  void observe(const sim::Observation& o, const detect::ObjectDetector& detector,
               const std::optional<detect::Detection>& detection, sim::Category target,
               std::optional<sim::Action> last_action);
  const std::vector<float>& map() const { return crop_; }
  const std::vector<float>& coarse_map() const { return coarse_crop_; }
  const std::array<float, kCmpExtras>& extra() const { return extra_; }
  int goal() const { return goal_; }
  const EgocentricMap& egocentric_map() const { return map_; }

 private:
  EgocentricMap map_;
  CmpNetworkShape shape_;
  std::vector<float> crop_, coarse_crop_;
  std::array<float, kCmpExtras> extra_{};
  int goal_ = 0;
  std::optional<sim::AgentPose> last_pose_;
};

/// A trained CMP: the map's options, the planner's shape, provenance and float32
/// parameters (a FloatArrayFile with magic "AOSCMP01", format 2, docs/formats.md).
struct CmpModel {
  EgocentricMapOptions map;
  CmpNetworkShape shape;
  std::string config_hash;          ///< Of the training config's canonical text.
  std::string detector_model_hash;  ///< Of the detector whose reports it was trained on.
  std::int64_t states = 0;          ///< Labelled states it was fitted on.
  std::int64_t env_steps = 0;       ///< A2C env steps after the imitation (0: DAgger only).
  std::vector<float> parameters;
};

/// The shape CMP uses: `size` cells a side at both scales, the coarse cell `scale` fine
/// ones, `planes` planes and `iterations`.
CmpNetworkShape cmp_shape(int size, int scale, int planes, int iterations);

inline constexpr std::string_view kCmpModelMagic = "AOSCMP01";
void save_cmp_model(const std::filesystem::path& path, const CmpModel& model);
/// @throws InputError "PATH: problem" (a file of another kind is named).
CmpModel load_cmp_model(const std::filesystem::path& path);

class CmpPolicy final : public benchmark::Policy {
 public:
  /// Shares the frame analysis with the runner's learned detector. Samples its action
  /// from the head's softmax, seeded by the episode (greedy: the most likely).
  CmpPolicy(std::shared_ptr<const CmpModel> model, std::shared_ptr<detect::ObjectDetector> detector,
            bool greedy = false);

  std::string name() const override { return "cmp"; }
  void begin_episode(const std::string& sample_id, std::uint64_t seed) override;
  sim::Action act(const sim::Observation& o, sim::Category target, int t) override;

  /// The last act's logits and inputs (for tests and figures).
  const CmpNetwork<float>& network() const { return network_; }
  const CmpInputs& inputs() const { return inputs_; }

 private:
  std::shared_ptr<const CmpModel> model_;
  std::shared_ptr<detect::ObjectDetector> detector_;
  bool greedy_;
  CmpInputs inputs_;
  CmpNetwork<float> network_;
  Random rng_{0};
  std::optional<sim::Action> last_action_;
};

}  // namespace aos::plan
