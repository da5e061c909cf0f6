#include "train/baselines/dnn_rl_training.h"

#include <algorithm>
#include <atomic>
#include <numeric>
#include <sstream>
#include <thread>

#include <yaml-cpp/yaml.h>

#include "src/common/byte_buffer.h"
#include "src/common/distributed.h"
#include "src/common/error.h"
#include "src/common/random.h"
#include "src/common/text_file.h"
#include "src/sim/renderer.h"
#include "train/config_reader.h"
#include "train/search_environment.h"

namespace aos::train {

std::string DnnRlConfig::canonical() const {
  std::ostringstream s;
  s.precision(17);
  s << "dnn-rl seed=" << seed << " hidden=" << hidden << " episodes=" << episodes << " steps=" << steps
    << " greedy_fraction=" << greedy_fraction << " refused_gain=" << refused_gain << " epochs=" << epochs
    << " batch=" << batch << " optimizer " << optimizer.method << " " << optimizer.learning_rate << " "
    << optimizer.beta1 << " " << optimizer.beta2 << " " << optimizer.epsilon << " " << optimizer.max_gradient_norm
    << "\n";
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
                      {"refused_gain", real(c.refused_gain, -10.0, 10.0)}});
       }},
      {"fit", [&](const YAML::Node& n, const std::string& k) {
         r.map(n, k, {{"epochs", integer(c.epochs, 0, 100000)},
                      {"batch", integer(c.batch, 1, 4096)},
                      {"optimizer", r.optimizer(c.optimizer)}});
       }},
  });
  return c;
}

NbvLookAhead::NbvLookAhead(std::shared_ptr<const detect::DetectorModel> model) : detector_(std::move(model)) {}
NbvLookAhead::~NbvLookAhead() = default;

std::optional<float> NbvLookAhead::confidence_after(const sim::Env& env, sim::Action action, sim::Category target) {
  // The renderer keeps a reference to the mesh: hold the scene it belongs to, so that a
  // new scene at the freed one's address is not mistaken for it.
  if (scene_ != sim::EnvGroundTruth::shared_scene(env)) {
    renderer_.reset();
    scene_ = sim::EnvGroundTruth::shared_scene(env);
    renderer_ = std::make_unique<sim::Renderer>(scene_->mesh, env.options().camera);
  }
  const sim::ActionOutcome out =
      sim::apply_action(env.pose(), action, sim::EnvGroundTruth::free_space(env), env.options().agent);
  if (!out.success) return std::nullopt;
  sim::Observation o;
  o.X_WC = sim::camera_pose_of(out.pose, env.options().agent);
  renderer_->render(o.X_WC, frame_);
  o.width = frame_.width, o.height = frame_.height;
  o.rgb = frame_.rgb, o.depth = frame_.depth;
  o.intrinsics = env.options().camera;
  o.pose = out.pose;
  detector_.analyse(o);
  const auto d = detector_.detect_in_analysed(target);
  return d ? d->confidence : 0.0f;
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
    for (int a = 0; a < sim::kActionCount; ++a) {
      const auto c = ahead.confidence_after(env.env(), static_cast<sim::Action>(a), env.target());
      s.gains[a] = c ? *c - here : static_cast<float>(config.refused_gain);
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

std::vector<NbvSample> label_next_best_views(const DnnRlConfig& config,
                                             std::shared_ptr<const detect::DetectorModel> detector,
                                             const std::vector<benchmark::Sample>& train, int threads) {
  const EpisodeSampler sampler(train);
  std::vector<std::vector<NbvSample>> walks(static_cast<size_t>(config.episodes));
  // Under mpirun (docs/scaling.md) the walks are dealt out to the ranks in turn and every
  // rank gathers all of them (aos_train_baseline fits on rank 0).
  std::vector<int> mine;
  for (int w = 0; w < config.episodes; ++w) {
    if (dist::is_mine_strided(w)) mine.push_back(w);
  }
  std::atomic<int> next{0};
  auto worker = [&] {
    // The search's default reward: a walk ends where the detector's box is found.
    SearchEnvironment env(detector, RewardConfig{}, false, 1);
    NbvLookAhead ahead(detector);
    for (int k; (k = next++) < static_cast<int>(mine.size());) {
      const int w = mine[static_cast<size_t>(k)];
      walks[static_cast<size_t>(w)] = label_walk(config, env, ahead, sampler, w);
    }
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < std::max(1, threads); ++t) pool.emplace_back(worker);
  worker();
  for (auto& t : pool) t.join();
  if (dist::ranks() > 1) {
    std::vector<std::string> bytes;
    for (const int w : mine) {
      ByteWriter out;
      out.put<std::uint64_t>(walks[static_cast<size_t>(w)].size());
      for (const NbvSample& s : walks[static_cast<size_t>(w)]) {
        out.put_vector(std::vector<float>(s.input.data(), s.input.data() + s.input.size()));
        out.put_plain(s.gains);
      }
      bytes.push_back(out.take());
    }
    const std::vector<std::string> all = dist::all_gather_strided(bytes, config.episodes);
    for (int w = 0; w < config.episodes; ++w) {
      ByteReader in(all[static_cast<size_t>(w)]);
      auto& walk = walks[static_cast<size_t>(w)];
      walk.resize(in.get<std::uint64_t>());
      for (NbvSample& s : walk) {
        const auto input = in.get_vector<float>();
        s.input = Eigen::Map<const Eigen::VectorXf>(input.data(), static_cast<Eigen::Index>(input.size()));
        in.get_plain(s.gains);
      }
    }
  }
  std::vector<NbvSample> all;
  for (auto& w : walks) {
    for (auto& s : w) all.push_back(std::move(s));
  }
  return all;
}

plan::NbvModel fit_next_best_view(const DnnRlConfig& config, const std::vector<NbvSample>& samples,
                                  const std::function<void(const std::string&)>& log) {
  if (samples.empty()) throw InputError("dnn-rl: no labelled states to fit");
  plan::NbvModel model;
  model.shape = plan::NbvShape{72, 6, config.hidden, 8};
  model.states = static_cast<std::int64_t>(samples.size());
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
  Eigen::MatrixXf x(in, config.batch), target(a, config.batch), dscores(a, config.batch);
  for (int epoch = 1; epoch <= config.epochs; ++epoch) {
    for (size_t i = order.size(); i > 1; --i) std::swap(order[i - 1], order[static_cast<size_t>(rng.index(static_cast<int>(i)))]);
    double loss = 0.0;
    for (size_t start = 0; start < order.size(); start += static_cast<size_t>(config.batch)) {
      const int n = static_cast<int>(std::min(order.size() - start, static_cast<size_t>(config.batch)));
      for (int j = 0; j < n; ++j) {
        const NbvSample& s = samples[static_cast<size_t>(order[start + static_cast<size_t>(j)])];
        x.col(j) = s.input;
        target.col(j) = s.gains;
      }
      const auto& scores = net.forward(model.parameters.data(), x.leftCols(n));
      // loss = mean over the batch of sum over actions of (score - gain)^2 / 2
      dscores.leftCols(n) = (scores.leftCols(n) - target.leftCols(n)) / static_cast<float>(n);
      loss += 0.5 * (scores.leftCols(n) - target.leftCols(n)).squaredNorm();
      std::fill(grad.begin(), grad.end(), 0.0f);
      net.backward(model.parameters.data(), grad.data(), dscores.leftCols(n));
      optimizer.step(model.parameters.data(), grad.data());
    }
    if (log) {
      std::ostringstream line;
      line << "dnn-rl fit: epoch " << epoch << "/" << config.epochs << ", mean squared error per state "
           << 2.0 * loss / static_cast<double>(samples.size()) / a << " per action";
      log(line.str());
    }
  }
  return model;
}

}  // namespace aos::train
