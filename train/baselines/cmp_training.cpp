#include "train/baselines/cmp_training.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include <yaml-cpp/yaml.h>

#include "src/benchmark/oracle_teacher.h"
#include "src/common/byte_buffer.h"
#include "src/common/distributed.h"
#include "src/common/error.h"
#include "src/common/random.h"
#include "src/common/text_file.h"
#include "src/detect/detector.h"
#include "src/plan/planner_policy.h"
#include "train/config_reader.h"
#include "src/common/stop_signal.h"
#include "train/checkpoint_clock.h"
#include "train/journaled_items.h"
#include "train/parallel.h"

namespace aos::train {

std::string CmpConfig::canonical() const {
  std::ostringstream s;
  s.precision(17);
  s << "cmp seed=" << seed << " cell_m=" << cell_m << " size=" << size << " scale=" << scale << " planes=" << planes
    << " iterations=" << iterations << " rounds=" << rounds << " episodes=" << episodes << " max_steps=" << max_steps
    << " epochs=" << epochs << " batch=" << batch << " optimizer " << optimizer.method << " " << optimizer.learning_rate
    << " " << optimizer.beta1 << " " << optimizer.beta2 << " " << optimizer.epsilon << " "
    << optimizer.max_gradient_norm << " a2c envs=" << a2c.envs << " rollout=" << a2c.rollout << " gamma=" << a2c.gamma
    << " entropy=" << a2c.entropy << " value=" << a2c.value << " env_steps=" << a2c.env_steps
    << " value_warmup_updates=" << a2c.value_warmup_updates << " checkpoint_every=" << a2c.checkpoint_every
    << " optimizer " << a2c.optimizer.method << " " << a2c.optimizer.learning_rate << " " << a2c.optimizer.beta1 << " "
    << a2c.optimizer.beta2 << " " << a2c.optimizer.epsilon << " " << a2c.optimizer.max_gradient_norm << "\n";
  return s.str();
}

CmpConfig load_cmp_config(const std::filesystem::path& path) { return parse_cmp_config(read_text_file(path), path.string()); }

CmpConfig parse_cmp_config(const std::string& text, const std::string& source) {
  const YAML::Node root = ConfigReader::parse(text, source);
  CmpConfig c;
  const ConfigReader r(source);
  if (root.IsNull()) return c;
  auto integer = [&](int& out, int lo, int hi) { return r.into(out, lo, hi); };
  r.map(root, "", {
      {"method", [&](const YAML::Node& n, const std::string& k) {
         const std::string m = r.get<std::string>(n, k);
         if (m != "cmp") r.fail(k, "expected cmp, got '" + m + "'");
       }},
      {"seed", [&](const YAML::Node& n, const std::string& k) { c.seed = r.get<std::uint64_t>(n, k); }},
      {"map", [&](const YAML::Node& n, const std::string& k) {
         r.map(n, k, {{"cell_m", r.into(c.cell_m, 0.05, 2.0)}, {"size", integer(c.size, 3, 101)},
                      {"scale", integer(c.scale, 1, 15)}});
         if (c.size % 2 == 0) r.fail(k + ".size", "must be odd (the agent is the centre cell), got " + std::to_string(c.size));
         if (c.scale % 2 == 0) {
           r.fail(k + ".scale", "must be odd (a coarse cell is centred on a fine one), got " + std::to_string(c.scale));
         }
       }},
      {"network", [&](const YAML::Node& n, const std::string& k) {
         r.map(n, k, {{"planes", integer(c.planes, 1, 64)}, {"iterations", integer(c.iterations, 0, 200)}});
       }},
      {"dagger", [&](const YAML::Node& n, const std::string& k) {
         r.map(n, k, {{"rounds", integer(c.rounds, 0, 100)},
                      {"episodes", integer(c.episodes, 1, 1000000)},
                      {"max_steps", integer(c.max_steps, 1, 1000)}});
       }},
      {"fit", [&](const YAML::Node& n, const std::string& k) {
         r.map(n, k, {{"epochs", integer(c.epochs, 0, 100000)},
                      {"batch", integer(c.batch, 1, 4096)},
                      {"optimizer", r.optimizer(c.optimizer)}});
       }},
      {"a2c", [&](const YAML::Node& n, const std::string& k) {
         r.map(n, k, {{"envs", integer(c.a2c.envs, 1, 4096)},
                      {"rollout", integer(c.a2c.rollout, 1, 1000)},
                      {"gamma", r.into(c.a2c.gamma, 0.0, 1.0)},
                      {"entropy", r.into(c.a2c.entropy, 0.0, 10.0)},
                      {"value", r.into(c.a2c.value, 0.0, 100.0)},
                      {"env_steps", [&](const YAML::Node& v, const std::string& kk) {
                         c.a2c.env_steps = r.get<std::int64_t>(v, kk);
                         if (c.a2c.env_steps < 0) r.fail(kk, "must be >= 0, got " + std::to_string(c.a2c.env_steps));
                       }},
                      {"value_warmup_updates", integer(c.a2c.value_warmup_updates, 0, 1000000)},
                      {"checkpoint_every", integer(c.a2c.checkpoint_every, 0, 1000000)},
                      {"optimizer", r.optimizer(c.a2c.optimizer)}});
       }},
  });
  return c;
}

namespace {

struct Step {
  std::vector<float> map, coarse;
  std::array<float, plan::kCmpExtras> extra{};
  int goal = 0;
  int label = 0;
};

struct Rollout {
  std::vector<Step> steps;
  bool reached = false;  ///< Stood at one of the teacher's goal views.
};

// What a worker thread keeps between roll-outs.
struct Worker {
  sim::Env env;
  detect::ObjectDetector detector;
  plan::CmpInputs inputs;
  plan::CmpNetwork<float> net;
  Worker(std::shared_ptr<const detect::DetectorModel> model, const plan::CmpModel& m)
      : detector(std::move(model)), inputs(m.map, m.shape), net(m.shape) {}
};

// Walks from the sample's start: the expert's actions (student null) or the student's,
// sampled; the teacher labels every pose with its next action until a goal view.
Rollout roll_out(const CmpConfig& config, const benchmark::OracleTeacher& teacher, const benchmark::Sample& s,
                 const plan::CmpModel* student, Worker& w, std::uint64_t seed) {
  Rollout out;
  sim::Observation o = w.env.reset(s.scene_spec(), s.start);
  w.inputs.begin();
  Random rng(seed);
  std::optional<sim::Action> last;
  for (int t = 0; t < config.max_steps; ++t) {
    w.detector.analyse(o);
    w.inputs.observe(o, w.detector, w.detector.detect_in_analysed(s.target), s.target, last);
    const std::optional<std::vector<sim::Action>> expert = teacher.shortest(o.pose);
    if (!expert) break;  // no goal within the teacher's reach
    if (expert->empty()) {
      out.reached = true;
      break;
    }
    out.steps.push_back({w.inputs.map(), w.inputs.coarse_map(), w.inputs.extra(), w.inputs.goal(),
                         static_cast<int>(expert->front())});
    sim::Action a = expert->front();
    if (student != nullptr) {
      const auto& logits = w.net.forward(student->parameters.data(), w.inputs.map().data(), w.inputs.coarse_map().data(),
                                         w.inputs.extra().data(), w.inputs.goal());
      a = static_cast<sim::Action>(plan::choose_action(logits.data(), sim::kActionCount, rng.uniform(), false));
    }
    o = w.env.step(a).observation;
    last = a;
  }
  return out;
}

std::string rollout_bytes(const Rollout& r) {
  ByteWriter out;
  out.put<std::uint8_t>(r.reached ? 1 : 0);
  out.put<std::uint64_t>(r.steps.size());
  for (const Step& s : r.steps) {
    out.put_vector(s.map);
    out.put_vector(s.coarse);
    out.put_plain(s.extra);
    out.put<std::int32_t>(s.goal);
    out.put<std::int32_t>(s.label);
  }
  return out.take();
}

Rollout rollout_of(const std::string& bytes) {
  ByteReader in(bytes);
  Rollout r;
  r.reached = in.get<std::uint8_t>() != 0;
  r.steps.resize(in.get<std::uint64_t>());
  for (Step& s : r.steps) {
    s.map = in.get_vector<float>();
    s.coarse = in.get_vector<float>();
    in.get_plain(s.extra);
    s.goal = in.get<std::int32_t>();
    s.label = in.get<std::int32_t>();
  }
  return r;
}

}  // namespace

namespace {

// The journal's phase for the fitted state after each round (its index), beside the
// roll-outs' phases (the round numbers).
constexpr std::uint32_t kRoundStatePhase = 0xFFFFu;

std::string round_state(const plan::CmpModel& model, const Optimizer& optimizer) {
  ByteWriter w;
  w.put_vector(model.parameters);
  w.put_vector(optimizer.first_moment()), w.put_vector(optimizer.second_moment());
  w.put<std::int64_t>(optimizer.steps());
  return w.take();
}

void read_round_state(const std::string& bytes, plan::CmpModel& model, Optimizer& optimizer, const std::string& source) {
  ByteReader r(bytes);
  try {
    std::vector<float> p = r.get_vector<float>(), m = r.get_vector<float>(), v = r.get_vector<float>();
    const std::int64_t steps = r.get<std::int64_t>();
    if (p.size() != model.parameters.size() || m.size() != p.size() || v.size() != p.size() || !r.done()) {
      throw InputError(source + ": a round's state does not match the network's " + std::to_string(model.parameters.size()) +
                       " parameters");
    }
    model.parameters = std::move(p);
    optimizer.first_moment() = std::move(m), optimizer.second_moment() = std::move(v);
    optimizer.set_steps(steps);
  } catch (const InputError&) {
    throw;
  } catch (const std::runtime_error&) {
    throw InputError(source + ": a round's state is truncated");
  }
}

}  // namespace

std::string cmp_journal_key(const CmpTrainingOptions& options) {
  return "cmp dagger: config " + options.config_hash + ", detector " + options.detector_model_hash;
}

plan::CmpModel train_cmp(const CmpConfig& config, const benchmark::BenchmarkConfig& benchmark,
                         std::shared_ptr<const detect::DetectorModel> detector,
                         const std::vector<benchmark::Sample>& train, const CmpTrainingOptions& options) {
  for (const auto& s : train) {
    if (s.split != "train") throw InputError("cmp: sample " + s.id + " is not from the train split");
  }
  std::vector<std::vector<int>> by_category(6);
  for (size_t i = 0; i < train.size(); ++i) by_category[static_cast<size_t>(detect::class_index(train[i].target))].push_back(static_cast<int>(i));
  for (const auto& pool : by_category) {
    if (pool.empty()) throw InputError("cmp: the train samples miss a category (the policy trains on all six)");
  }
  auto log = [&](const std::string& line) {
    if (options.log) options.log(line);
  };
  plan::CmpModel model;
  model.map.cell_m = config.cell_m, model.map.size = config.size;
  model.shape = plan::cmp_shape(config.size, config.scale, config.planes, config.iterations);
  model.config_hash = options.config_hash;
  model.detector_model_hash = options.detector_model_hash;
  const int n_params = model.shape.parameter_count();
  model.parameters.resize(static_cast<size_t>(n_params));
  // Small uniform weights: the value kernels' absolute sums stay below 1, so ten steps of
  // value iteration neither explode nor vanish at the start.
  Random init(mix_seed(config.seed, 0x1417));
  for (float& p : model.parameters) p = static_cast<float>(init.uniform(-0.1, 0.1));
  Optimizer optimizer(config.optimizer, n_params);
  plan::CmpNetwork<float> net(model.shape);
  std::vector<float> grad(static_cast<size_t>(n_params));
  std::vector<Step> data;
  const int threads = std::max(1, options.threads);
  std::vector<std::unique_ptr<Worker>> workers(static_cast<size_t>(threads));
  // A resumed run starts after the last round whose fitted state the journal holds (the
  // roll-outs of that round and those before it are the journal's too).
  int first_round = 0;
  if (options.journal != nullptr) {
    for (int round = config.rounds; round >= 0; --round) {
      if (const std::string* state = options.journal->find(kRoundStatePhase, static_cast<std::uint32_t>(round))) {
        read_round_state(*state, model, optimizer, options.journal->path().string());
        first_round = round + 1;
        break;
      }
    }
  }
  if (dist::ranks() > 1) {  // rank 0's journal decides
    ByteWriter w;
    w.put(first_round);
    w.put_string(round_state(model, optimizer));
    const std::string known = dist::broadcast(w.take());
    ByteReader r(known);
    first_round = r.get<int>();
    read_round_state(r.get_string(), model, optimizer, "rank 0's journal");
  }
  if (first_round > 0) log("cmp: resumed after round " + std::to_string(first_round - 1));
  for (int round = 0; round <= config.rounds; ++round) {
    const bool replayed = round < first_round;  // its roll-outs come from the journal, its fit is done
    // Category-balanced starts, each round its own.
    Random pick_rng(mix_seed(config.seed, 0xC0 + static_cast<std::uint64_t>(round)));
    std::vector<int> picks(static_cast<size_t>(config.episodes));
    for (size_t i = 0; i < picks.size(); ++i) {
      const std::vector<int>& pool = by_category[i % 6];
      picks[i] = pool[static_cast<size_t>(pick_rng.index(static_cast<int>(pool.size())))];
    }
    const plan::CmpModel snapshot = model;
    std::vector<Rollout> rollouts(picks.size());
    // Journaled as each is done; under mpirun dealt out to the ranks in turn (their costs vary).
    const std::vector<std::string> bytes = journaled_items(
        static_cast<int>(picks.size()), threads, options.journal, static_cast<std::uint32_t>(round), [&](int i, int wi) {
          auto& w = workers[static_cast<size_t>(wi)];
          if (!w) w = std::make_unique<Worker>(detector, model);
          const benchmark::Sample& s = train[static_cast<size_t>(picks[static_cast<size_t>(i)])];
          const benchmark::OracleTeacher teacher(benchmark, s, 60);
          return rollout_bytes(roll_out(config, teacher, s, round == 0 ? nullptr : &snapshot, *w,
                                        mix_seed(config.seed, (static_cast<std::uint64_t>(round) << 32) +
                                                                  static_cast<std::uint64_t>(i))));
        });
    for (size_t i = 0; i < picks.size(); ++i) rollouts[i] = rollout_of(bytes[i]);
    int reached = 0;
    for (Rollout& r : rollouts) {
      reached += r.reached;
      for (Step& s : r.steps) data.push_back(std::move(s));
    }
    {
      std::ostringstream line;
      line.precision(3);
      line << "cmp round " << round << "/" << config.rounds << (round == 0 ? " (the expert walks)" : " (the student walks)")
           << ": " << picks.size() << " roll-outs, " << 100.0 * reached / std::max<size_t>(1, picks.size())
           << " % reached a goal view; " << data.size() << " labelled states in all";
      log(line.str());
    }
    if (data.empty()) throw InputError("cmp: no labelled state (every start was already at a goal view)");
    if (replayed) continue;
    // Fit on everything so far: cross-entropy with the teacher's actions.
    std::vector<int> order(data.size());
    Random shuffle(mix_seed(config.seed, 0x5F + static_cast<std::uint64_t>(round)));
    for (int epoch = 1; epoch <= config.epochs; ++epoch) {
      for (size_t i = 0; i < order.size(); ++i) order[i] = static_cast<int>(i);
      for (size_t i = order.size(); i > 1; --i) std::swap(order[i - 1], order[static_cast<size_t>(shuffle.index(static_cast<int>(i)))]);
      double loss = 0.0;
      int correct = 0;
      for (size_t start = 0; start < order.size(); start += static_cast<size_t>(config.batch)) {
        const size_t end = std::min(order.size(), start + static_cast<size_t>(config.batch));
        const float scale = 1.0f / static_cast<float>(end - start);
        std::fill(grad.begin(), grad.end(), 0.0f);
        for (size_t k = start; k < end; ++k) {
          const Step& s = data[static_cast<size_t>(order[k])];
          const auto& out = net.forward(model.parameters.data(), s.map.data(), s.coarse.data(), s.extra.data(), s.goal);
          const auto z = out.head(sim::kActionCount);  // the value (the last output) is A2C's
          Eigen::Index best = 0;
          const float m = z.maxCoeff(&best);
          correct += best == s.label;
          Eigen::Matrix<float, sim::kActionCount + 1, 1> p;
          p.head(sim::kActionCount) = (z.array() - m).exp();
          p[sim::kActionCount] = 0.0f;
          const float sum = p.sum();
          p /= sum;
          loss -= std::log(std::max(p[s.label], 1e-30f));
          p *= scale;
          p[s.label] -= scale;
          net.backward(model.parameters.data(), p.data(), grad.data());
        }
        optimizer.step(model.parameters.data(), grad.data());
      }
      std::ostringstream line;
      line.precision(4);
      line << "  fit round " << round << " epoch " << epoch << "/" << config.epochs << ": cross-entropy "
           << loss / static_cast<double>(data.size()) << ", accuracy " << 100.0 * correct / static_cast<double>(data.size())
           << " %";
      log(line.str());
      if (stop_requested()) {  // the round's roll-outs are journaled; its fit starts again
        throw StopRequested(stopped_message(options.journal ? options.journal->path().string() : "(none)",
                                            "in round " + std::to_string(round) + "'s fit"));
      }
    }
    if (options.journal != nullptr && dist::is_root()) {
      options.journal->add(kRoundStatePhase, static_cast<std::uint32_t>(round), round_state(model, optimizer));
    }
  }
  model.states = static_cast<std::int64_t>(data.size());
  return model;
}

}  // namespace aos::train
