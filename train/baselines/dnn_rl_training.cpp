#include "train/baselines/dnn_rl_training.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <mutex>
#include <numeric>
#include <sstream>
#include <thread>

#include <yaml-cpp/yaml.h>

#include "src/common/byte_buffer.h"
#include "src/common/distributed.h"
#include "src/common/error.h"
#include "src/common/random.h"
#include "src/common/stop_signal.h"
#include "src/common/text_file.h"
#include "src/plan/planner_model.h"
#include "src/sim/renderer.h"
#include "train/checkpoint_clock.h"
#include "train/config_reader.h"
#include "train/journaled_items.h"
#include "train/search_environment.h"

namespace aos::train {

std::string DnnRlConfig::canonical() const {
  std::ostringstream s;
  s.precision(17);
  s << "dnn-rl seed=" << seed << " hidden=" << hidden << " episodes=" << episodes << " steps=" << steps
    << " greedy_fraction=" << greedy_fraction << " refused_gain=" << refused_gain;
  // Fields added after the first shipped model are written only where they differ from
  // its behaviour, so that the first config keeps its hash.
  if (stop_confidence != 0.25) s << " stop_confidence=" << stop_confidence;
  if (gamma != 0.0 || iterations != 1) s << " gamma=" << gamma << " iterations=" << iterations;
  if (test_epsilon != 0.0) s << " test_epsilon=" << test_epsilon;
  s << " epochs=" << epochs << " batch=" << batch << " optimizer " << optimizer.method << " " << optimizer.learning_rate << " "
    << optimizer.beta1 << " " << optimizer.beta2 << " " << optimizer.epsilon << " " << optimizer.max_gradient_norm
    << "\n";
  return s.str();
}

std::string DnnRlConfig::labels_canonical() const {
  std::ostringstream s;
  s.precision(17);
  s << "dnn-rl labels seed=" << seed << " episodes=" << episodes << " steps=" << steps
    << " greedy_fraction=" << greedy_fraction << " refused_gain=" << refused_gain
    << " stop_confidence=" << stop_confidence << "\n";
  return s.str();
}

DnnRlConfig load_dnn_rl_config(const std::filesystem::path& path) {
  return parse_dnn_rl_config(read_text_file(path), path.string());
}

DnnRlConfig parse_dnn_rl_config(const std::string& text, const std::string& source) {
  const YAML::Node root = ConfigReader::parse(text, source);
  DnnRlConfig c;
  const ConfigReader r(source);
  if (root.IsNull()) return c;
  auto integer = [&](int& out, int lo, int hi) { return r.into(out, lo, hi); };
  auto real = [&](double& out, double lo, double hi) { return r.into(out, lo, hi); };
  r.map(root, "", {
      {"method", [&](const YAML::Node& n, const std::string& k) {
         const std::string m = r.get<std::string>(n, k);
         if (m != "dnn-rl") r.fail(k, "expected dnn-rl, got '" + m + "'");
       }},
      {"seed", [&](const YAML::Node& n, const std::string& k) { c.seed = r.get<std::uint64_t>(n, k); }},
      {"network", [&](const YAML::Node& n, const std::string& k) { r.map(n, k, {{"hidden", integer(c.hidden, 1, 4096)}}); }},
      {"labels", [&](const YAML::Node& n, const std::string& k) {
         r.map(n, k, {{"episodes", integer(c.episodes, 1, 10000000)},
                      {"steps", integer(c.steps, 1, 1000)},
                      {"greedy_fraction", real(c.greedy_fraction, 0.0, 1.0)},
                      {"refused_gain", real(c.refused_gain, -10.0, 10.0)},
                      {"stop_confidence", real(c.stop_confidence, 0.0, 1.0)}});
       }},
      {"test_epsilon", real(c.test_epsilon, 0.0, 1.0)},
      {"fit", [&](const YAML::Node& n, const std::string& k) {
         r.map(n, k, {{"gamma", real(c.gamma, 0.0, 0.999)},
                      {"iterations", integer(c.iterations, 1, 10000)},
                      {"epochs", integer(c.epochs, 0, 100000)},
                      {"batch", integer(c.batch, 1, 4096)},
                      {"optimizer", r.optimizer(c.optimizer)}});
       }},
  });
  return c;
}

NbvLookAhead::NbvLookAhead(std::shared_ptr<const detect::DetectorModel> model) : detector_(std::move(model)) {}
NbvLookAhead::~NbvLookAhead() = default;

const NbvOutcome& NbvLookAhead::look(const sim::Env& env, const plan::AgentMemory& memory, sim::Action action,
                                     sim::Category target) {
  // The renderer keeps a reference to the mesh: hold the scene it belongs to, so that a
  // new scene at the freed one's address is not mistaken for it.
  if (scene_ != sim::EnvGroundTruth::shared_scene(env)) {
    renderer_.reset();
    scene_ = sim::EnvGroundTruth::shared_scene(env);
    renderer_ = std::make_unique<sim::Renderer>(scene_->mesh, env.options().camera);
  }
  const sim::ActionOutcome out =
      sim::apply_action(env.pose(), action, sim::EnvGroundTruth::free_space(env), env.options().agent);
  // A refused action leaves the agent where it was: the frame there, with the refusal.
  const sim::AgentPose pose = out.success ? out.pose : env.pose();
  sim::Observation o;
  o.X_WC = sim::camera_pose_of(pose, env.options().agent);
  renderer_->render(o.X_WC, frame_);
  o.width = frame_.width, o.height = frame_.height;
  o.rgb = frame_.rgb, o.depth = frame_.depth;
  o.intrinsics = env.options().camera;
  o.pose = pose;
  detector_.analyse(o);
  const auto d = detector_.detect_in_analysed(target);
  memory_ = memory;
  memory_.last_action = static_cast<int>(action);
  memory_.last_refused = !out.success;
  outcome_.refused = !out.success;
  outcome_.confidence = d ? d->confidence : 0.0f;
  plan::encode_observation(o, detector_, d, target, memory_, 1, outcome_.features);
  return outcome_;
}

namespace {

std::vector<NbvSample> label_walk(const DnnRlConfig& config, SearchEnvironment& env, NbvLookAhead& ahead,
                                  const EpisodeSampler& sampler, int walk) {
  Random rng(mix_seed(config.seed, static_cast<std::uint64_t>(walk) + 0xD44));
  begin_training_episode(env, sampler, rng);
  const plan::NbvShape shape{72, 6, config.hidden, 8};
  std::vector<NbvSample> out;
  Eigen::MatrixXf column(shape.inputs(), 1);
  for (int t = 0; t < config.steps; ++t) {
    const float here = env.detection_confidence();
    NbvSample s;
    plan::EncodedObservation features = plan::EncodedObservation::Zero();
    features.head(shape.features) = env.features();
    plan::nbv_input(features, shape.features, detect::class_index(env.target()), column, 0);
    s.input = column.col(0);
    s.next.resize(shape.inputs(), sim::kActionCount);
    for (int a = 0; a < sim::kActionCount; ++a) {
      const NbvOutcome& o = ahead.look(env.env(), env.memory(), static_cast<sim::Action>(a), env.target());
      s.gains[a] = o.refused ? static_cast<float>(config.refused_gain) : o.confidence - here;
      s.goes_on[a] = o.confidence > config.stop_confidence ? 0.0f : 1.0f;
      plan::nbv_input(o.features, shape.features, detect::class_index(env.target()), s.next, a);
    }
    int action = 0;
    if (rng.uniform() < config.greedy_fraction) {
      for (int a = 1; a < sim::kActionCount; ++a) {
        if (s.gains[a] > s.gains[action]) action = a;
      }
    } else {
      action = rng.index(sim::kActionCount);
    }
    out.push_back(std::move(s));
    if (env.step(action).done) break;
  }
  return out;
}

}  // namespace

namespace {

std::string walk_bytes(const std::vector<NbvSample>& walk) {
  ByteWriter out;
  out.put<std::uint64_t>(walk.size());
  for (const NbvSample& s : walk) {
    out.put_vector(std::vector<float>(s.input.data(), s.input.data() + s.input.size()));
    out.put_plain(s.gains);
    out.put_vector(std::vector<float>(s.next.data(), s.next.data() + s.next.size()));
    out.put_plain(s.goes_on);
  }
  return out.take();
}

void append_walk(const std::string& bytes, std::vector<NbvSample>& all) {
  ByteReader in(bytes);
  const auto n = in.get<std::uint64_t>();
  for (std::uint64_t k = 0; k < n; ++k) {
    NbvSample s;
    const auto input = in.get_vector<float>();
    s.input = Eigen::Map<const Eigen::VectorXf>(input.data(), static_cast<Eigen::Index>(input.size()));
    in.get_plain(s.gains);
    const auto next = in.get_vector<float>();
    s.next = Eigen::Map<const Eigen::MatrixXf>(next.data(), s.input.size(), sim::kActionCount);
    in.get_plain(s.goes_on);
    all.push_back(std::move(s));
  }
}

}  // namespace

std::string nbv_journal_key(const DnnRlConfig& config, const std::string& detector_hash) {
  return "dnn-rl walks: labels " + benchmark::hash_hex(config.labels_canonical()) + ", detector " + detector_hash;
}

std::vector<NbvSample> label_next_best_views(const DnnRlConfig& config,
                                             std::shared_ptr<const detect::DetectorModel> detector,
                                             const std::vector<benchmark::Sample>& train, int threads,
                                             const std::function<void(const std::string&)>& log,
                                             ItemJournal* journal) {
  const EpisodeSampler sampler(train);
  // Each walk is a pure function of its index (its seed), so the walks a journal holds
  // are not walked again. Under mpirun (docs/scaling.md) the walks are dealt out to the
  // ranks in turn and every rank gathers all of them (aos_train_baseline fits on rank 0).
  struct Worker {
    // The search's default reward: a walk ends where the detector's box is found.
    Worker(const std::shared_ptr<const detect::DetectorModel>& d) : env(d, RewardConfig{}, false, 1), ahead(d) {}
    SearchEnvironment env;
    NbvLookAhead ahead;
  };
  std::vector<std::unique_ptr<Worker>> workers(static_cast<size_t>(std::max(1, threads)));
  std::atomic<long long> states{0};
  const auto t0 = std::chrono::steady_clock::now();
  int last_logged = -1;
  const int every = std::max(1, config.episodes / 50);
  const std::vector<std::string> walks = journaled_items(
      config.episodes, threads, journal, 0,
      [&](int w, int wi) {
        auto& worker = workers[static_cast<size_t>(wi)];
        if (!worker) worker = std::make_unique<Worker>(detector);
        std::vector<NbvSample> walk = label_walk(config, worker->env, worker->ahead, sampler, w);
        states += static_cast<long long>(walk.size());
        return walk_bytes(walk);
      },
      [&](int done, int total) {
        if (!log || (done / every == last_logged / every && done != total) || done == last_logged) return;
        last_logged = done;
        const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        const int fresh = done - (journal ? static_cast<int>(journal->resumed()) : 0);
        std::ostringstream line;
        line.precision(3);
        line << "dnn-rl labels: " << done << "/" << total << " walks";
        if (journal && journal->resumed() > 0) line << " (" << journal->resumed() << " from " << journal->path().string() << ")";
        line << ", " << states.load() / std::max(1e-9, s) << " states/s, ETA "
             << static_cast<long long>(fresh > 0 ? s / fresh * (total - done) : 0.0) << " s";
        log(line.str());
      });
  std::vector<NbvSample> all;
  for (const std::string& w : walks) append_walk(w, all);
  return all;
}

void save_nbv_labels(const std::filesystem::path& path, const std::vector<NbvSample>& samples,
                     const std::string& labels_hash, const std::string& detector_hash) {
  if (samples.empty()) throw InputError(path.string() + ": no labelled states to write");
  const Eigen::Index inputs = samples.front().input.size();
  plan::FloatArrayFile f;
  f.header = {{"format_version", 1}, {"kind", "dnn-rl labels"}, {"states", samples.size()}, {"inputs", inputs},
              {"labels_hash", labels_hash}, {"detector_model_hash", detector_hash}};
  std::vector<float> input, gains, next, goes_on;
  input.reserve(samples.size() * static_cast<size_t>(inputs));
  next.reserve(samples.size() * static_cast<size_t>(inputs) * 8);
  for (const NbvSample& s : samples) {
    input.insert(input.end(), s.input.data(), s.input.data() + s.input.size());
    gains.insert(gains.end(), s.gains.data(), s.gains.data() + 8);
    next.insert(next.end(), s.next.data(), s.next.data() + s.next.size());
    goes_on.insert(goes_on.end(), s.goes_on.data(), s.goes_on.data() + 8);
  }
  f.arrays.emplace_back("inputs", std::move(input));
  f.arrays.emplace_back("gains", std::move(gains));
  f.arrays.emplace_back("next", std::move(next));
  f.arrays.emplace_back("goes_on", std::move(goes_on));
  plan::write_float_array_file(path, std::string(kNbvLabelMagic), f);
}

std::vector<NbvSample> load_nbv_labels(const std::filesystem::path& path, const std::string& labels_hash,
                                       const std::string& detector_hash) {
  const std::string source = path.string();
  const plan::FloatArrayFile f = plan::read_float_array_file(path, std::string(kNbvLabelMagic));
  const plan::HeaderFields h(f.header, source);
  if (h.integer("format_version", 1, 1) != 1) h.fail("format_version", "unknown");
  if (h.text("labels_hash") != labels_hash) {
    h.fail("labels_hash", "made with other labels settings (" + h.text("labels_hash") + ", this config's " + labels_hash +
                              "): delete the file or name another with --labels");
  }
  if (h.text("detector_model_hash") != detector_hash) {
    h.fail("detector_model_hash", "made with another detector (" + h.text("detector_model_hash") + ", this one " +
                                      detector_hash + ")");
  }
  const auto n = static_cast<size_t>(h.integer("states", 1, 1LL << 32));
  const auto inputs = static_cast<Eigen::Index>(h.integer("inputs", 1, 4096));
  const auto& input = f.array("inputs", source);
  const auto& gains = f.array("gains", source);
  const auto& next = f.array("next", source);
  const auto& goes_on = f.array("goes_on", source);
  const auto in = static_cast<size_t>(inputs);
  if (input.size() != n * in || gains.size() != n * 8 || next.size() != n * in * 8 || goes_on.size() != n * 8) {
    h.fail("states", "the arrays do not hold " + std::to_string(n) + " states of " + std::to_string(in) + " inputs");
  }
  std::vector<NbvSample> out(n);
  for (size_t i = 0; i < n; ++i) {
    NbvSample& s = out[i];
    s.input = Eigen::Map<const Eigen::VectorXf>(input.data() + i * in, inputs);
    s.gains = Eigen::Map<const Eigen::Matrix<float, 8, 1>>(gains.data() + i * 8);
    s.next = Eigen::Map<const Eigen::MatrixXf>(next.data() + i * in * 8, inputs, 8);
    s.goes_on = Eigen::Map<const Eigen::Matrix<float, 8, 1>>(goes_on.data() + i * 8);
  }
  return out;
}

plan::NbvModel fit_next_best_view(const DnnRlConfig& config, const std::vector<NbvSample>& samples,
                                  const std::function<void(const std::string&)>& log) {
  if (samples.empty()) throw InputError("dnn-rl: no labelled states to fit");
  if (config.gamma > 0.0) {
    for (const NbvSample& s : samples) {
      if (s.next.rows() != s.input.size() || s.next.cols() != sim::kActionCount) {
        throw InputError("dnn-rl: gamma > 0 needs every state's next states (labels without them: fit with gamma 0)");
      }
    }
  }
  plan::NbvModel model;
  model.shape = plan::NbvShape{72, 6, config.hidden, 8};
  model.states = static_cast<std::int64_t>(samples.size());
  model.gamma = config.gamma;
  model.test_epsilon = config.test_epsilon;
  plan::NbvNetwork<float> net(model.shape, config.batch);
  const int n_params = net.parameter_count();
  model.parameters.assign(static_cast<size_t>(n_params), 0.0f);
  // Glorot-uniform weights, zero biases.
  Random rng(mix_seed(config.seed, 0x1417));
  const int in = model.shape.inputs(), h = model.shape.hidden, a = model.shape.actions;
  const double s1 = std::sqrt(6.0 / (in + h)), s2 = std::sqrt(6.0 / (h + a));
  for (int i = 0; i < h * in; ++i) model.parameters[static_cast<size_t>(i)] = static_cast<float>(rng.uniform(-s1, s1));
  const int w2 = h * in + h;
  for (int i = 0; i < a * h; ++i) model.parameters[static_cast<size_t>(w2 + i)] = static_cast<float>(rng.uniform(-s2, s2));
  Optimizer optimizer(config.optimizer, n_params);
  std::vector<float> grad(static_cast<size_t>(n_params));
  std::vector<int> order(samples.size());
  std::iota(order.begin(), order.end(), 0);
  // Each iteration's regression targets, 8 a state.
  Eigen::MatrixXf targets(a, static_cast<Eigen::Index>(samples.size()));
  for (size_t i = 0; i < samples.size(); ++i) targets.col(static_cast<Eigen::Index>(i)) = samples[i].gains;
  plan::NbvNetwork<float> frozen(model.shape, sim::kActionCount);
  Eigen::MatrixXf x(in, config.batch), target(a, config.batch), dscores(a, config.batch);
  for (int iteration = 1; iteration <= config.iterations; ++iteration) {
    if (config.gamma > 0.0 && iteration > 1) {
      // y = gain + gamma * goes_on * max_b Q(s', b), Q the scorer as it stands.
      const std::vector<float> p = model.parameters;
      double mean_bootstrap = 0.0;
      for (size_t i = 0; i < samples.size(); ++i) {
        const auto& scores = frozen.forward(p.data(), samples[i].next);
        for (int b = 0; b < a; ++b) {
          const float best = scores.col(b).maxCoeff();
          const float boot = static_cast<float>(config.gamma) * samples[i].goes_on[b] * best;
          targets(b, static_cast<Eigen::Index>(i)) = samples[i].gains[b] + boot;
          mean_bootstrap += boot;
        }
      }
      if (log) {
        std::ostringstream line;
        line << "dnn-rl fit: iteration " << iteration << "/" << config.iterations << ", mean bootstrapped return "
             << mean_bootstrap / static_cast<double>(samples.size() * static_cast<size_t>(a));
        log(line.str());
      }
    }
    for (int epoch = 1; epoch <= config.epochs; ++epoch) {
      for (size_t i = order.size(); i > 1; --i) std::swap(order[i - 1], order[static_cast<size_t>(rng.index(static_cast<int>(i)))]);
      double loss = 0.0;
      for (size_t start = 0; start < order.size(); start += static_cast<size_t>(config.batch)) {
        const int n = static_cast<int>(std::min(order.size() - start, static_cast<size_t>(config.batch)));
        for (int j = 0; j < n; ++j) {
          const auto k = static_cast<size_t>(order[start + static_cast<size_t>(j)]);
          x.col(j) = samples[k].input;
          target.col(j) = targets.col(static_cast<Eigen::Index>(k));
        }
        const auto& scores = net.forward(model.parameters.data(), x.leftCols(n));
        // loss = mean over the batch of sum over actions of (score - target)^2 / 2
        dscores.leftCols(n) = (scores.leftCols(n) - target.leftCols(n)) / static_cast<float>(n);
        loss += 0.5 * (scores.leftCols(n) - target.leftCols(n)).squaredNorm();
        std::fill(grad.begin(), grad.end(), 0.0f);
        net.backward(model.parameters.data(), grad.data(), dscores.leftCols(n));
        optimizer.step(model.parameters.data(), grad.data());
      }
      if (log) {
        std::ostringstream line;
        line << "dnn-rl fit: ";
        if (config.iterations > 1) line << "iteration " << iteration << "/" << config.iterations << ", ";
        line << "epoch " << epoch << "/" << config.epochs << ", mean squared error per state "
             << 2.0 * loss / static_cast<double>(samples.size()) / a << " per action";
        log(line.str());
      }
      // The fit takes seconds to a minute: a stop ends it, and --resume fits again from the
      // labels (the walks' journal).
      if (stop_requested()) throw StopRequested(stopped_message("the walks' journal", "during the fit"));
    }
  }
  return model;
}

}  // namespace aos::train
