#include "src/plan/methods.h"

#include <algorithm>
#include <memory>

#include <nlohmann/json.hpp>

#include "src/common/error.h"
#include "src/detect/detector.h"
#include "src/detect/detector_model.h"
#include "src/detect/tracked_stop.h"
#include "src/plan/cmp_policy.h"
#include "src/plan/dnn_rl_policy.h"
#include "src/plan/dqn_policy.h"
#include "src/plan/frontier_policy.h"
#include "src/plan/frontier_settings.h"
#include "src/plan/planner_model.h"
#include "src/plan/planner_policy.h"

namespace aos::plan {

namespace {

Method planner_method(std::string name, std::string row, std::string description, std::string model,
                      std::string config, std::string stop = "learned") {
  Method m;
  m.name = std::move(name), m.row = std::move(row), m.description = std::move(description);
  m.policy = "learned", m.stop = std::move(stop);
  m.planner_model = std::move(model), m.config = std::move(config);
  return m;
}

Method plain_method(std::string name, std::string row, std::string description, std::string policy) {
  Method m;
  m.name = std::move(name), m.row = std::move(row), m.description = std::move(description);
  m.policy = std::move(policy);
  return m;
}

// A competitor with a learner of its own (aos_train_baseline): its policy, model and config.
Method baseline_method(std::string name, std::string row, std::string description, std::string policy,
                       std::string model, std::string config) {
  Method m = plain_method(std::move(name), std::move(row), std::move(description), std::move(policy));
  m.planner_model = std::move(model), m.config = std::move(config);
  return m;
}

std::vector<Method> make_methods() {
  std::vector<Method> all;
  all.push_back(plain_method("nd", "ND", "no search: the learned detector and stop on the start view alone", "none"));
  all.push_back(plain_method("ra", "RA", "uniformly random actions, the learned detector and stop", "random"));
  all.push_back(plain_method("oracle", "oracle policy",
                             "the A* path to the best viewpoint (reads ground truth), the learned detector and stop: "
                             "the upper reference",
                             "oracle"));
  all.push_back(planner_method("csasr", "CSASR",
                               "the default planner: A2C on the cost-sensitive active search reward (lambda 1e-3) "
                               "from the imitation pretraining; the learned detector and stop",
                               "planner.bin", "configs/planner.yaml"));
  all.push_back(planner_method("asr", "ASR", "CSASR's training without the step cost (lambda 0)", "asr.bin",
                               "configs/planner_asr.yaml"));
  all.push_back(planner_method("nc-csasr", "NC-CSASR",
                               "no controller: the planner's own 9th action Stop ends the search (stop_action: true)",
                               "nc_csasr.bin", "configs/planner_nc_csasr.yaml", "policy"));
  all.push_back(planner_method("gt-csasr", "GT-CSASR",
                               "CSASR's planner with the ground-truth stop (reads ground truth: the stop's bound)",
                               "planner.bin", "configs/planner.yaml", "gt"));
  all.push_back(planner_method("csasr-tracked", "CSASR (tracked stop)",
                               "CSASR's planner with the tracked stop: the target tracked and fused across views, "
                               "its box reported and scored by the track controller (track.json)",
                               "planner.bin", "configs/planner.yaml", "tracked"));
  all.push_back(planner_method("csasr-cnn", "CSASR (CNN encoder)",
                               "CSASR's network and training with a learned CNN over the 64 x 64 RGB image (SimpleCNN) "
                               "instead of the fixed features, pretrained by its own imitation; the learned detector "
                               "and stop",
                               "planner_cnn.bin", "configs/planner_cnn.yaml"));
  all.push_back(planner_method("csasr-a2c-only", "CSASR (A2C only)",
                               "CSASR's network, reward and 600k A2C env steps from fresh weights, without the "
                               "imitation pretraining: the expert's share of CSASR's lead (the competitors' protocol)",
                               "planner_a2c_only.bin", "configs/planner.yaml"));
  all.push_back(planner_method("bc", "BC + DAgger",
                               "the imitation pretraining alone (the start of every A2C run), before any reward",
                               "planner_bc.bin", "configs/planner_paper.yaml"));
  for (const char* lambda : {"1e-4", "1e-2", "1e-1"}) {
    all.push_back(planner_method(std::string("lambda-") + lambda, std::string("lambda = ") + lambda,
                                 std::string("CSASR's training with the step cost weight lambda = ") + lambda,
                                 std::string("lambda/lambda_") + lambda + ".bin",
                                 std::string("configs/lambda/planner_lambda_") + lambda + ".yaml"));
  }
  // The paper's competitors (docs/baselines.md), models in models/baselines/.
  // Its model file is its settings, chosen on the world's val split (scripts/tune-frontier).
  all.push_back(baseline_method("frontier", "frontier exploration",
                                "classical frontier exploration on an occupancy map from depth and pose (no learning "
                                "in the policy), approaching what the learned detector reports; the learned stop",
                                "frontier", "frontier.json", ""));
  all.push_back(planner_method("nav", "Nav",
                               "the Nav baseline [26]: CSASR's network and training with a navigation reward "
                               "(reaching a view of the target) instead of the active search reward",
                               "baselines/nav.bin", "configs/baselines/nav.yaml"));
  all.push_back(planner_method("td-rl", "TD-RL",
                               "the TD-RL baseline [41]: the target given as a rendered image of another instance "
                               "(train rooms) through the observation's CNN encoder (siamese), the camera image as "
                               "the observation; actor-critic with CSASR's reward and budget",
                               "baselines/td_rl.bin", "configs/baselines/td_rl.yaml"));
  all.push_back(planner_method("td-rl-features", "TD-RL (features)",
                               "TD-RL's first form: the target given as the target-free features of a rendered view "
                               "(the detector's class evidence) through the observation's FC (siamese), target-free "
                               "observation features; actor-critic with CSASR's reward and budget",
                               "baselines/td_rl_features.bin", "configs/baselines/td_rl_features.yaml"));
  all.push_back(baseline_method("dnn-rl", "DNN-RL",
                                "the DNN-RL baseline [2]: next-best-view selection, a network scoring each action by "
                                "the return in detector confidence of rendered look-aheads (fitted Q iteration), "
                                "epsilon-greedy at test time (the loop breaker)",
                                "dnn-rl", "baselines/dnn_rl.bin", "configs/baselines/dnn_rl.yaml"));
  all.push_back(baseline_method("dqn", "DQN",
                                "the DQN baseline [4]: a Q-network over stacked frames' features, Q-learning with replay "
                                "and a target network on the sign of the IoU's change; epsilon 0.05 at test",
                                "dqn", "baselines/dqn.bin", "configs/baselines/dqn.yaml"));
  all.push_back(baseline_method("cmp", "CMP",
                                "the CMP baseline [18]: an egocentric top-down map from depth and egomotion with the "
                                "learned detector's reports and evidence, a two-scale value iteration planner told its "
                                "goal; DAgger on the A* expert, then A2C on CSASR's reward",
                                "cmp", "baselines/cmp.bin", "configs/baselines/cmp.yaml"));
  Method alias = all[3];
  alias.name = "lambda-1e-3", alias.row = "lambda = 1e-3", alias.same_as = "csasr";
  alias.description = "the paper's lambda: the same row as csasr";
  all.push_back(alias);
  return all;
}

}  // namespace

const std::vector<Method>& methods() {
  static const std::vector<Method> all = make_methods();
  return all;
}

const Method& find_method(std::string_view name) {
  for (const Method& m : methods()) {
    if (m.name == name) return m;
  }
  std::string known;
  for (const Method& m : methods()) known += (known.empty() ? "" : ", ") + m.name;
  throw InputError("unknown method '" + std::string(name) + "' (known: " + known + "; aos_eval --list-methods)");
}

std::string method_listing(const std::filesystem::path& models_dir) {
  auto pad = [](const std::string& text, size_t width) { return text + std::string(width - text.size(), ' '); };
  size_t name_width = 4, row_width = 3, parts_width = 11;
  auto parts_of = [](const Method& m) { return m.policy + " / " + m.stop; };
  for (const Method& m : methods()) {
    name_width = std::max(name_width, m.name.size());
    row_width = std::max(row_width, m.row.size());
    parts_width = std::max(parts_width, parts_of(m).size());
  }
  std::string out = pad("name", name_width + 2) + pad("row", row_width + 2) + pad("policy / stop", parts_width + 2) +
                    "planner model (detector: " + (models_dir / "detector.json").string() + ")\n";
  for (const Method& m : methods()) {
    std::string model = "-";
    if (!m.planner_model.empty()) {
      const std::filesystem::path p = models_dir / m.planner_model;
      model = p.string() + (std::filesystem::exists(p) ? "" : " (missing)");
    }
    if (m.stop == "tracked") {
      const std::filesystem::path t = models_dir / "track.json";
      model += ", " + t.string() + (std::filesystem::exists(t) ? "" : " (missing)");
    }
    out += pad(m.name, name_width + 2) + pad(m.row, row_width + 2) + pad(parts_of(m), parts_width + 2) + model + "\n";
    out += std::string(name_width + 2, ' ') + m.description + "\n";
  }
  return out;
}

std::string method_listing_json(const std::filesystem::path& models_dir) {
  nlohmann::ordered_json all = nlohmann::ordered_json::array();
  for (const Method& m : methods()) {
    nlohmann::ordered_json j;
    j["name"] = m.name, j["row"] = m.row, j["description"] = m.description;
    j["policy"] = m.policy, j["detector"] = m.detector, j["stop"] = m.stop;
    if (m.planner_model.empty()) {
      j["planner_model"] = nullptr;
      j["model_present"] = true;
    } else {
      const std::filesystem::path p = models_dir / m.planner_model;
      j["planner_model"] = p.string();
      j["model_present"] = std::filesystem::exists(p);
    }
    // The tracked stop also needs its track model.
    if (m.stop == "tracked") j["model_present"] = j["model_present"].get<bool>() && std::filesystem::exists(models_dir / "track.json");
    j["config"] = m.config.empty() ? nlohmann::ordered_json(nullptr) : nlohmann::ordered_json(m.config);
    j["same_as"] = m.same_as.empty() ? nlohmann::ordered_json(nullptr) : nlohmann::ordered_json(m.same_as);
    all.push_back(j);
  }
  return all.dump(1) + "\n";
}

AgentFiles method_files(const Method& method, const std::filesystem::path& models_dir) {
  AgentFiles files;
  files.detector_model = models_dir / "detector.json";
  files.track_model = models_dir / "track.json";
  files.planner_model = method.planner_model.empty() ? std::filesystem::path() : models_dir / method.planner_model;
  return files;
}

std::filesystem::path world_models_dir(int world) {
  return world == 1 ? std::filesystem::path("models") : std::filesystem::path("models") / ("world" + std::to_string(world));
}

void check_method_files(const Method& method, const AgentFiles& files, int world, const std::string& benchmark) {
  const std::string where = "method " + method.name + " on world " + std::to_string(world) + ": no model ";
  if (!std::filesystem::exists(files.detector_model)) {
    throw InputError(where + files.detector_model.string() + " (fit it: aos_fit_detector --benchmark " + benchmark +
                     " --out " + files.detector_model.string() + ")");
  }
  if (method.stop == "tracked" && !std::filesystem::exists(files.track_model)) {
    throw InputError(where + files.track_model.string() + " (fit it: aos_fit_detector --track --benchmark " + benchmark +
                     " --model " + files.detector_model.string() + " --out " + files.track_model.string() +
                     "; docs/detector.md, \"The target track\")");
  }
  if (method.policy == "frontier" && !std::filesystem::exists(files.planner_model)) {
    throw InputError(where + files.planner_model.string() + " (choose its settings on val: scripts/tune-frontier " +
                     "--benchmark " + benchmark + " --out " + files.planner_model.string() + "; docs/baselines.md)");
  }
  if (!method.planner_model.empty() && !std::filesystem::exists(files.planner_model)) {
    const bool baseline = method.policy == "dnn-rl" || method.policy == "dqn" || method.policy == "cmp";
    throw InputError(where + files.planner_model.string() + " (train it: " +
                     (baseline ? "aos_train_baseline" : "aos_train_planner") + " --benchmark " + benchmark +
                     " --config " + method.config + " --detector-model " + files.detector_model.string() + " --out " +
                     files.planner_model.string() + (baseline ? "" : ", after its imitation stage (--pretrain, then --init)") +
                     "; docs/" + (baseline ? "baselines" : "planner") + ".md)");
  }
}

void apply_method(const Method& method, benchmark::EvaluationOptions* options) {
  options->method = method.name;
  options->policy = method.policy;
  options->detector = method.detector;
  options->stop = method.stop;
}

namespace {

// A learned model is only valid with the detector whose file it recorded: one line naming
// both files and why (exit 2 in the tools).
// A mismatch is an error, or with files.allow_detector_mismatch the run's diagnostic note.
void check_detector_hash(const std::string& model_path, const std::string& recorded, const std::string& detector_path,
                         const std::string& detector_hash, const std::string& why, const AgentFiles& files,
                         benchmark::EvaluationOptions* options) {
  if (recorded == detector_hash) return;
  const std::string problem = model_path + ": field 'detector_model_hash': " + recorded + ", but " + detector_path +
                              " hashes to " + detector_hash;
  if (!files.allow_detector_mismatch) throw InputError(problem + " (" + why + ")");
  options->diagnostic = "detector mismatch allowed: " + problem;
}

// A policy that reads the learned detector's frame analysis: alone (--detector gt) it has a
// detector of its own; with the learned detector and stop, the three share one analysis per
// step. `make(detector)` builds the policy on a detector.
// The runner's detector and stop: the learned ones, or with a track model the tracked ones.
detect::LearnedAgentParts detector_and_stop(const std::shared_ptr<const detect::DetectorModel>& model,
                                            const std::shared_ptr<const detect::TrackModel>& track,
                                            std::shared_ptr<detect::ObjectDetector> shared = nullptr) {
  return track ? detect::make_tracked_detector_and_stop(model, track, std::move(shared))
               : detect::make_learned_detector_and_stop(model, std::move(shared));
}

template <typename MakePolicy>
void attach_policy_on_detector(std::shared_ptr<const detect::DetectorModel> model,
                               std::shared_ptr<const detect::TrackModel> track, MakePolicy make,
                               benchmark::EvaluationOptions* options) {
  options->make_policy = [model, make] { return make(std::make_shared<detect::ObjectDetector>(model)); };
  options->make_learned = [model, track, make] {
    auto shared = std::make_shared<detect::ObjectDetector>(model);
    detect::LearnedAgentParts parts = detector_and_stop(model, track, shared);
    return benchmark::AgentParts{std::move(parts.detector), std::move(parts.stop), make(shared)};
  };
}

}  // namespace

void attach_learned_agent(const AgentFiles& files, benchmark::EvaluationOptions* options) {
  const bool learned_policy = options->policy == "learned";
  const bool frontier = options->policy == "frontier", dnn_rl = options->policy == "dnn-rl",
             dqn = options->policy == "dqn", cmp = options->policy == "cmp";
  if (options->detector != "learned" && options->stop != "learned" && options->stop != "tracked" && !learned_policy &&
      !frontier && !dnn_rl && !dqn && !cmp) {
    return;
  }
  const std::string detector_path = files.detector_model.string();
  auto model = std::make_shared<const detect::DetectorModel>(detect::read_detector_model(detector_path));
  detect::check_model_world(*model, detector_path, files.world, files.benchmark);
  const std::string detector_hash = file_hash(files.detector_model);
  options->model_files = {{"detector", detector_path, detector_hash}};
  std::shared_ptr<const detect::TrackModel> track;
  if (options->stop == "tracked") {
    const std::string track_path = files.track_model.string();
    track = std::make_shared<const detect::TrackModel>(detect::read_track_model(files.track_model));
    detect::check_track_detector(*track, track_path, detector_hash, detector_path);
    options->model_files.push_back({"track", track_path, file_hash(files.track_model)});
    if (!options->stop_threshold_set) options->runner.stop_threshold = track->stop_threshold;
  }
  options->make_learned = [model, track] {
    detect::LearnedAgentParts parts = detector_and_stop(model, track);
    return benchmark::AgentParts{std::move(parts.detector), std::move(parts.stop), nullptr};
  };
  const std::string path = files.planner_model.string();
  if (frontier) {
    // The frontier policy approaches the learned detector's reports, with the settings
    // chosen on the world's val split.
    const FrontierSettings settings = read_frontier_settings(files.planner_model);
    if (settings.world != files.world) {
      throw InputError(path + ": frontier settings chosen on world " + std::to_string(settings.world) + ", but " +
                       files.benchmark + " is world " + std::to_string(files.world) + " (use " +
                       (world_models_dir(files.world) / "frontier.json").string() + ")");
    }
    options->model_files.push_back({"frontier", path, file_hash(files.planner_model)});
    const FrontierOptions frontier_options = settings.options;
    attach_policy_on_detector(
        model, track,
        [frontier_options](std::shared_ptr<detect::ObjectDetector> d) {
          return std::make_unique<FrontierPolicy>(std::move(d), frontier_options);
        },
        options);
    return;
  }
  if (dnn_rl) {
    auto loaded = load_nbv_model(files.planner_model);
    if (options->test_epsilon >= 0.0) loaded.test_epsilon = options->test_epsilon;
    auto scorer = std::make_shared<const NbvModel>(std::move(loaded));
    check_detector_hash(path, scorer->detector_model_hash, detector_path, detector_hash,
                        "its labels came from the detector it names", files, options);
    options->model_files.push_back({"dnn-rl", path, file_hash(files.planner_model)});
    attach_policy_on_detector(
        model, track,
        [scorer](std::shared_ptr<detect::ObjectDetector> d) { return std::make_unique<DnnRlPolicy>(scorer, std::move(d)); },
        options);
    return;
  }
  if (dqn) {
    auto loaded = load_dqn_model(files.planner_model);
    if (options->test_epsilon >= 0.0) loaded.test_epsilon = options->test_epsilon;
    auto q = std::make_shared<const DqnModel>(std::move(loaded));
    check_detector_hash(path, q->detector_model_hash, detector_path, detector_hash,
                        "its features came from the detector it names", files, options);
    options->model_files.push_back({"dqn", path, file_hash(files.planner_model)});
    attach_policy_on_detector(
        model, track, [q](std::shared_ptr<detect::ObjectDetector> d) { return std::make_unique<DqnPolicy>(q, std::move(d)); },
        options);
    return;
  }
  if (cmp) {
    auto m = std::make_shared<const CmpModel>(load_cmp_model(files.planner_model));
    check_detector_hash(path, m->detector_model_hash, detector_path, detector_hash,
                        "its maps hold the reports of the detector it names", files, options);
    options->model_files.push_back({"cmp", path, file_hash(files.planner_model)});
    const bool greedy = options->planner_actions == "greedy";
    attach_policy_on_detector(
        model, track,
        [m, greedy](std::shared_ptr<detect::ObjectDetector> d) { return std::make_unique<CmpPolicy>(m, std::move(d), greedy); },
        options);
    return;
  }
  if (!learned_policy) return;

  const std::string& planner_path = path;
  auto planner = std::make_shared<const PlannerModel>(load_planner_model(files.planner_model));
  check_detector_hash(planner_path, planner->detector_model_hash, detector_path, detector_hash,
                      "the planner's features come from the detector it was trained with", files, options);
  if (options->stop == "policy" && !planner->stop_action) {
    throw InputError("--stop policy: " + planner_path + " has no stop action (trained with stop_action: false)");
  }
  options->model_files.push_back({"planner", planner_path, file_hash(files.planner_model)});
  const ActionChoice choice{options->planner_actions == "greedy", options->planner_temperature};
  options->make_policy = [planner, model, choice] { return std::make_unique<PlannerPolicy>(planner, model, choice); };
  // Detector, controller and planner share one frame analysis per step.
  options->make_learned = [planner, model, track, choice] {
    auto shared = std::make_shared<detect::ObjectDetector>(model);
    detect::LearnedAgentParts parts = detector_and_stop(model, track, shared);
    return benchmark::AgentParts{std::move(parts.detector), std::move(parts.stop),
                                 std::make_unique<PlannerPolicy>(planner, shared, choice)};
  };
}

}  // namespace aos::plan
