#include "train/baselines/dqn_training.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <sstream>

#include <yaml-cpp/yaml.h>

#include "src/common/byte_buffer.h"
#include "src/common/distributed.h"
#include "src/common/error.h"
#include "src/common/random.h"
#include "src/common/stop_signal.h"
#include "src/common/text_file.h"
#include "src/plan/planner_model.h"
#include "train/checkpoint_clock.h"
#include "train/config_reader.h"
#include "train/parallel.h"
#include "train/search_environment.h"

namespace aos::train {

std::string DqnConfig::canonical() const {
  std::ostringstream s;
  s.precision(17);
  s << "dqn seed=" << seed << " stack=" << stack << " hidden=" << hidden << " envs=" << envs
    << " steps_per_iteration=" << steps_per_iteration << " env_steps=" << env_steps << " replay=" << replay
    << " warmup=" << warmup << " updates_per_iteration=" << updates_per_iteration << " batch=" << batch
    << " gamma=" << gamma << " epsilon=" << epsilon_start << "," << epsilon_end << "," << epsilon_decay
    << " target_every=" << target_every << " success_reward=" << success_reward << " timeout_reward=" << timeout_reward
    << " timeout_at=" << timeout_at << " test_epsilon=" << test_epsilon << " optimizer " << optimizer.method << " "
    << optimizer.learning_rate << " " << optimizer.beta1 << " " << optimizer.beta2 << " " << optimizer.epsilon << " "
    << optimizer.max_gradient_norm << "\n";
  return s.str();
}

DqnConfig load_dqn_config(const std::filesystem::path& path) { return parse_dqn_config(read_text_file(path), path.string()); }

DqnConfig parse_dqn_config(const std::string& text, const std::string& source) {
  const YAML::Node root = ConfigReader::parse(text, source);
  DqnConfig c;
  const ConfigReader r(source);
  if (root.IsNull()) return c;
  auto integer = [&](int& out, int lo, int hi) { return r.into(out, lo, hi); };
  auto real = [&](double& out, double lo, double hi) { return r.into(out, lo, hi); };
  auto big = [&](std::int64_t& out, long long lo, long long hi) {
    return ConfigReader::Handler([&, lo, hi](const YAML::Node& n, const std::string& k) {
      const long long v = r.get<long long>(n, k);
      if (v < lo || v > hi) r.fail(k, "must be in " + std::to_string(lo) + ".." + std::to_string(hi) + ", got " + std::to_string(v));
      out = v;
    });
  };
  r.map(root, "", {
      {"method", [&](const YAML::Node& n, const std::string& k) {
         const std::string m = r.get<std::string>(n, k);
         if (m != "dqn") r.fail(k, "expected dqn, got '" + m + "'");
       }},
      {"seed", [&](const YAML::Node& n, const std::string& k) { c.seed = r.get<std::uint64_t>(n, k); }},
      {"network", [&](const YAML::Node& n, const std::string& k) {
         r.map(n, k, {{"stack", integer(c.stack, 1, 64)}, {"hidden", integer(c.hidden, 1, 4096)}});
       }},
      {"reward", [&](const YAML::Node& n, const std::string& k) {
         r.map(n, k, {{"success", real(c.success_reward, -100.0, 100.0)},
                      {"timeout", real(c.timeout_reward, -100.0, 100.0)},
                      {"timeout_at", integer(c.timeout_at, 1, 10000)}});
       }},
      {"dqn", [&](const YAML::Node& n, const std::string& k) {
         r.map(n, k, {{"envs", integer(c.envs, 1, 4096)},
                      {"steps_per_iteration", integer(c.steps_per_iteration, 1, 10000)},
                      {"env_steps", big(c.env_steps, 1, 100'000'000'000LL)},
                      {"replay", integer(c.replay, 1, 100'000'000)},
                      {"warmup", integer(c.warmup, 0, 100'000'000)},
                      {"updates_per_iteration", integer(c.updates_per_iteration, 0, 100000)},
                      {"batch", integer(c.batch, 1, 4096)},
                      {"gamma", real(c.gamma, 0.0, 1.0)},
                      {"epsilon_start", real(c.epsilon_start, 0.0, 1.0)},
                      {"epsilon_end", real(c.epsilon_end, 0.0, 1.0)},
                      {"epsilon_decay", real(c.epsilon_decay, 0.0, 1.0)},
                      {"target_every", integer(c.target_every, 1, 100'000'000)},
                      {"test_epsilon", real(c.test_epsilon, 0.0, 1.0)},
                      {"checkpoint_every", big(c.checkpoint_every, 1, 100'000'000'000LL)},
                      {"optimizer", r.optimizer(c.optimizer)}});
       }},
  });
  if (c.warmup > c.replay) r.fail("dqn.warmup", "must be at most dqn.replay (" + std::to_string(c.replay) + ")");
  return c;
}

float dqn_reward(const DqnConfig& config, double iou_before, double iou_after, bool success, bool timed_out) {
  float r = iou_after > iou_before ? 1.0f : iou_after < iou_before ? -1.0f : 0.0f;
  if (success) r += static_cast<float>(config.success_reward);
  if (timed_out) r += static_cast<float>(config.timeout_reward);
  return r;
}

namespace {

struct Transition {
  Eigen::VectorXf state, next;
  int action = 0;
  float reward = 0.0f;
  bool terminal = false, success = false;
};

struct Slot {
  std::unique_ptr<SearchEnvironment> env;
  plan::FrameStack frames{3};
  Random episode_rng{0}, action_rng{0};
  int target_index = 0;
  bool fresh = true;  // the next step begins an episode
  EpisodeStart start;
  std::vector<int> actions;  // this episode's so far (replayed on resume)
};

constexpr char kCheckpointMagic[] = "AOSDQCK1";
// 2: the replay buffer, the environments' episodes and streams (an exact resume); 1 (no
// field) held only the networks and counters, and is refused.
constexpr int kCheckpointFormat = 2;

// What a checkpoint holds of environment i: its episode so far and its streams.
void put_slot(ByteWriter& w, const Slot& s) {
  w.put(s.episode_rng.state()), w.put(s.action_rng.state());
  w.put(s.fresh);
  w.put(s.start.scene.room), w.put(s.start.scene.seed), w.put(s.start.scene.target);
  w.put(sim::with_zero_padding(s.start.start));
  w.put_vector(s.actions);
}

void get_slot(ByteReader& r, Slot& s, const sim::WorldOptions& world) {
  s.episode_rng = Random(r.get<std::uint64_t>()), s.action_rng = Random(r.get<std::uint64_t>());
  s.fresh = r.get<bool>();
  s.start.scene.room = r.get<int>(), s.start.scene.seed = r.get<std::uint64_t>();
  s.start.scene.target = r.get<sim::Category>(), s.start.scene.world = world;
  s.start.start = r.get<sim::AgentPose>();
  s.actions = r.get_vector<int>();
}

// The frame of features the network sees after each step.
plan::EncodedObservation dqn_frame(const SearchEnvironment& env) {
  plan::EncodedObservation f = plan::EncodedObservation::Zero();
  f.head(plan::kDqnFrameFeatures) = env.features();
  return f;
}

// Every rank's fresh transitions (environments [first, last) are this rank's) on every rank.
void share_transitions(std::vector<std::vector<Transition>>& fresh, int first, int last) {
  if (dist::ranks() == 1) return;
  ByteWriter w;
  for (int i = first; i < last; ++i) {
    const auto& list = fresh[static_cast<size_t>(i)];
    w.put<std::uint64_t>(list.size());
    for (const Transition& t : list) {
      w.put_vector(std::vector<float>(t.state.data(), t.state.data() + t.state.size()));
      w.put_vector(std::vector<float>(t.next.data(), t.next.data() + t.next.size()));
      w.put(t.action), w.put(t.reward), w.put(t.terminal), w.put(t.success);
    }
  }
  const std::vector<std::string> all = dist::all_gather(w.take());
  for (int r = 0; r < dist::ranks(); ++r) {
    if (r == dist::rank()) continue;
    ByteReader reader(all[static_cast<size_t>(r)]);
    const auto [f, l] = dist::block(static_cast<int>(fresh.size()), r, dist::ranks());
    for (int i = f; i < l; ++i) {
      auto& list = fresh[static_cast<size_t>(i)];
      list.resize(reader.get<std::uint64_t>());
      for (Transition& t : list) {
        const auto state = reader.get_vector<float>(), next = reader.get_vector<float>();
        t.state = Eigen::Map<const Eigen::VectorXf>(state.data(), static_cast<Eigen::Index>(state.size()));
        t.next = Eigen::Map<const Eigen::VectorXf>(next.data(), static_cast<Eigen::Index>(next.size()));
        t.action = reader.get<int>(), t.reward = reader.get<float>();
        t.terminal = reader.get<bool>(), t.success = reader.get<bool>();
      }
    }
  }
}

}  // namespace

plan::DqnModel train_dqn(const DqnConfig& config, std::shared_ptr<const detect::DetectorModel> detector,
                         const std::vector<benchmark::Sample>& train, const DqnTrainingOptions& options) {
  const plan::NbvShape shape = plan::dqn_shape(config.stack, config.hidden);
  const EpisodeSampler sampler(train);
  plan::NbvNetwork<float> learner(shape, config.batch), target_net(shape, config.batch);
  const int n_params = learner.parameter_count();
  std::vector<float> params(static_cast<size_t>(n_params), 0.0f), target(static_cast<size_t>(n_params)),
      grad(static_cast<size_t>(n_params));
  Optimizer optimizer(config.optimizer, n_params);
  Random init(mix_seed(config.seed, 0x1417));
  const int in = shape.inputs(), h = shape.hidden, A = shape.actions;
  for (int i = 0; i < h * in; ++i) params[static_cast<size_t>(i)] = static_cast<float>(init.uniform(-1, 1) * std::sqrt(6.0 / (in + h)));
  for (int i = 0; i < A * h; ++i) {
    params[static_cast<size_t>(h * in + h + i)] = static_cast<float>(init.uniform(-1, 1) * std::sqrt(6.0 / (h + A)));
  }
  std::int64_t env_steps = 0, updates = 0;
  Random sample_rng(mix_seed(config.seed, 0x5A3));
  // Under mpirun (docs/scaling.md) each rank steps a contiguous block of the environments;
  // every rank gathers every environment's transitions, so all hold the same replay and
  // take the same (redundant, cheap) learning steps. Rank 0 alone logs and checkpoints.
  if (config.envs < dist::ranks()) {
    throw InputError("dqn: envs: " + std::to_string(config.envs) + " environments cannot be shared by " +
                     std::to_string(dist::ranks()) + " ranks");
  }
  // Plain ints, not a structured binding: the lambdas below capture them (clang 14 cannot).
  const std::pair<int, int> env_block = dist::my_block(config.envs);
  const int first_env = env_block.first, last_env = env_block.second;
  std::vector<Slot> slots(static_cast<size_t>(config.envs));
  for (int i = 0; i < config.envs; ++i) {
    Slot& s = slots[static_cast<size_t>(i)];
    if (i >= first_env && i < last_env) {
      RewardConfig reward;
      reward.timeout_at = config.timeout_at;
      s.env = std::make_unique<SearchEnvironment>(detector, reward, false, 1);
    }
    s.frames = plan::FrameStack(config.stack);
    const std::uint64_t base = mix_seed(config.seed, static_cast<std::uint64_t>(i) + 0xD00);
    s.episode_rng = Random(mix_seed(base, 1)), s.action_rng = Random(mix_seed(base, 2));
  }
  std::vector<Transition> replay;
  replay.reserve(static_cast<size_t>(config.replay));
  size_t replay_next = 0;
  std::vector<double> recent_returns, episode_return(static_cast<size_t>(config.envs), 0.0);
  int recent_success = 0, recent_count = 0;
  const int in_size = shape.inputs();
  if (options.resume) {
    const plan::FloatArrayFile f = plan::read_float_array_file(options.checkpoint, kCheckpointMagic);
    const std::string source = options.checkpoint.string();
    const plan::HeaderFields h(f.header, source);
    if (!f.header.contains("checkpoint_format")) {
      throw InputError(source + ": an older DQN checkpoint (no replay buffer), which cannot resume this run exactly; "
                                "start afresh without --resume");
    }
    h.integer("checkpoint_format", kCheckpointFormat, kCheckpointFormat);
    if (h.text("config_hash") != options.config_hash) {
      h.fail("config_hash", h.text("config_hash") + ", but the config hashes to " + options.config_hash);
    }
    if (h.text("detector_model_hash") != options.detector_model_hash) {
      h.fail("detector_model_hash", "another detector than the one given");
    }
    params = plan::checked_parameters(f, source, n_params);
    target = f.array("target", source);
    optimizer.first_moment() = f.array("optimizer_m", source);
    optimizer.second_moment() = f.array("optimizer_v", source);
    if (target.size() != params.size() || optimizer.first_moment().size() != params.size() ||
        optimizer.second_moment().size() != params.size()) {
      throw InputError(source + ": the target network or the optimiser does not match the network's " +
                       std::to_string(n_params) + " parameters");
    }
    optimizer.set_steps(h.integer("optimizer_steps", 0, std::numeric_limits<long long>::max()));
    env_steps = h.integer("env_steps", 0, config.env_steps);
    updates = h.integer("updates", 0, std::numeric_limits<long long>::max());
    sample_rng = Random(f.header.at("sample_rng").get<std::uint64_t>());
    // The replay buffer, in its slot order, and the slot the next transition overwrites.
    const std::vector<float>& states = f.array("replay_states", source);
    const std::vector<float>& nexts = f.array("replay_next_states", source);
    const std::vector<float>& rest = f.array("replay_action_reward_flags", source);
    const size_t n = rest.size() / 3;
    if (rest.size() % 3 != 0 || n > static_cast<size_t>(config.replay) || states.size() != n * in_size ||
        nexts.size() != n * in_size) {
      throw InputError(source + ": the replay arrays disagree with each other or with the config's replay size");
    }
    replay_next = static_cast<size_t>(h.integer("replay_next", 0, std::max<long long>(0, static_cast<long long>(n) - 1)));
    replay.resize(n);
    for (size_t k = 0; k < n; ++k) {
      Transition& t = replay[k];
      t.state = Eigen::Map<const Eigen::VectorXf>(states.data() + k * in_size, in_size);
      t.next = Eigen::Map<const Eigen::VectorXf>(nexts.data() + k * in_size, in_size);
      const float action = rest[3 * k], flags = rest[3 * k + 2];
      if (!(action >= 0.0f && action < static_cast<float>(shape.actions)) || action != std::floor(action) ||
          !(flags >= 0.0f && flags <= 3.0f) || flags != std::floor(flags)) {
        throw InputError(source + ": replay transition " + std::to_string(k) + ": not an action and flags");
      }
      t.action = static_cast<int>(action);
      t.reward = rest[3 * k + 1];
      t.terminal = (static_cast<int>(flags) & 1) != 0, t.success = (static_cast<int>(flags) & 2) != 0;
    }
    const std::vector<std::uint8_t> blob =
        plan::unpack_bytes(f.array("environments", source),
                           static_cast<size_t>(h.integer("environment_bytes", 0, std::numeric_limits<long long>::max())),
                           source, "environments");
    try {
      const std::string bytes(blob.begin(), blob.end());
      ByteReader r(bytes);
      if (r.get<int>() != config.envs) throw InputError(source + ": holds another number of environments than the config");
      for (int i = 0; i < config.envs; ++i) {
        get_slot(r, slots[static_cast<size_t>(i)], sampler.world());
        episode_return[static_cast<size_t>(i)] = r.get<double>();
      }
    } catch (const std::runtime_error& e) {
      if (dynamic_cast<const InputError*>(&e)) throw;
      throw InputError(source + ": array 'environments' is truncated");
    }
    // Rebuild this rank's environments and frame stacks by replaying their episodes.
    parallel_for(last_env - first_env, options.threads, [&](int k, int) {
      Slot& s = slots[static_cast<size_t>(first_env + k)];
      if (s.fresh) return;
      s.env->reset(s.start);
      s.frames.clear();
      s.frames.push(dqn_frame(*s.env));
      s.target_index = detect::class_index(s.env->target());
      for (const int a : s.actions) {
        s.env->step(a);
        s.frames.push(dqn_frame(*s.env));
      }
    });
    if (options.log && dist::is_root()) {
      options.log("dqn: resumed from " + source + " at " + std::to_string(env_steps) + " env steps (" +
                  std::to_string(replay.size()) + " transitions in the replay buffer)");
    }
  } else {
    target = params;
  }
  const int chunks = std::min(last_env - first_env, std::max(1, options.threads));
  std::vector<plan::NbvNetwork<float>> actors;
  for (int c = 0; c < chunks; ++c) actors.emplace_back(shape, 1);
  std::vector<std::vector<Transition>> fresh(static_cast<size_t>(config.envs));
  Eigen::MatrixXf x(in, config.batch), xn(in, config.batch), dq(A, config.batch), next_q(A, config.batch);
  std::vector<int> batch_action(static_cast<size_t>(config.batch));
  std::vector<float> batch_reward(static_cast<size_t>(config.batch)), batch_continues(static_cast<size_t>(config.batch));
  const auto t0 = std::chrono::steady_clock::now();
  const std::int64_t start_steps = env_steps;
  std::int64_t next_checkpoint = (env_steps / config.checkpoint_every + 1) * config.checkpoint_every;
  CheckpointClock clock(options.checkpoint_seconds);
  // The whole state: the networks, the optimiser, the replay buffer and every environment's
  // episode and streams (gathered from the other ranks), so that a resumed run is the
  // uninterrupted run's bytes.
  auto save_checkpoint = [&] {
    if (options.checkpoint.empty()) return;
    ByteWriter mine;
    for (int i = first_env; i < last_env; ++i) put_slot(mine, slots[static_cast<size_t>(i)]);
    const std::vector<std::string> all =
        dist::ranks() == 1 ? std::vector<std::string>{mine.take()} : dist::gather_to_root(mine.take());
    if (!dist::is_root()) return;
    const auto t_save = std::chrono::steady_clock::now();
    ByteWriter w;
    w.put(config.envs);
    for (int r = 0; r < static_cast<int>(all.size()); ++r) {
      ByteReader reader(all[static_cast<size_t>(r)]);
      const auto [f, l] = dist::block(config.envs, r, dist::ranks());
      for (int i = f; i < l; ++i) {
        Slot s;
        get_slot(reader, s, sampler.world());
        put_slot(w, s);
        w.put(episode_return[static_cast<size_t>(i)]);
      }
    }
    const std::string blob = w.take();
    std::vector<float> rest(replay.size() * 3);
    for (size_t k = 0; k < replay.size(); ++k) {
      const Transition& t = replay[k];
      rest[3 * k] = static_cast<float>(t.action), rest[3 * k + 1] = t.reward;
      rest[3 * k + 2] = static_cast<float>((t.terminal ? 1 : 0) | (t.success ? 2 : 0));
    }
    // The replay buffer's states are streamed transition by transition: a full buffer is
    // about 90 MB, which a copy would add to the run's peak memory at every checkpoint.
    auto replay_column = [&](std::string name, Eigen::VectorXf Transition::*column) {
      return plan::FloatArraySource{std::move(name), replay.size() * static_cast<size_t>(in_size),
                                    [&replay, column](const plan::FloatArraySource::Put& put) {
                                      for (const Transition& t : replay) {
                                        const Eigen::VectorXf& v = t.*column;
                                        put({v.data(), static_cast<size_t>(v.size())});
                                      }
                                    }};
    };
    const nlohmann::json header = {
        {"kind", "dqn"}, {"checkpoint_format", kCheckpointFormat}, {"config_hash", options.config_hash},
        {"detector_model_hash", options.detector_model_hash}, {"env_steps", env_steps}, {"updates", updates},
        {"optimizer_steps", optimizer.steps()}, {"sample_rng", sample_rng.state()},
        {"replay_next", replay_next}, {"environment_bytes", blob.size()}};
    const std::vector<float> environments = plan::pack_bytes(blob);
    plan::write_float_array_file(options.checkpoint, kCheckpointMagic, header,
                                 {plan::float_array_view("parameters", params), plan::float_array_view("target", target),
                                  plan::float_array_view("optimizer_m", optimizer.first_moment()),
                                  plan::float_array_view("optimizer_v", optimizer.second_moment()),
                                  replay_column("replay_states", &Transition::state),
                                  replay_column("replay_next_states", &Transition::next),
                                  plan::float_array_view("replay_action_reward_flags", rest),
                                  plan::float_array_view("environments", environments)});
    clock.wrote(std::chrono::duration<double>(std::chrono::steady_clock::now() - t_save).count());
  };
  while (env_steps < config.env_steps) {
    const double progress = static_cast<double>(env_steps) / static_cast<double>(config.env_steps);
    const double epsilon =
        config.epsilon_decay <= 0.0 ? config.epsilon_end
                                    : config.epsilon_start + (config.epsilon_end - config.epsilon_start) *
                                                                 std::min(1.0, progress / config.epsilon_decay);
    // Act: each chunk steps its environments with the current parameters (read only).
    parallel_for(chunks, chunks, [&](int c, int) {
      Eigen::MatrixXf in_col(in, 1);
      for (int i = first_env + c; i < last_env; i += chunks) {
        Slot& s = slots[static_cast<size_t>(i)];
        auto& out = fresh[static_cast<size_t>(i)];
        out.clear();
        for (int k = 0; k < config.steps_per_iteration; ++k) {
          if (s.fresh) {
            s.start = begin_training_episode(*s.env, sampler, s.episode_rng);
            s.actions.clear();
            s.frames.clear();
            s.frames.push(dqn_frame(*s.env));
            s.target_index = detect::class_index(s.env->target());
            s.fresh = false;
          }
          Transition tr;
          s.frames.input(s.target_index, in_col, 0);
          tr.state = in_col.col(0);
          const auto& q = actors[static_cast<size_t>(c)].forward(params.data(), in_col);
          int best = 0;
          for (int a = 1; a < A; ++a) {
            if (q(a, 0) > q(best, 0)) best = a;
          }
          const double u = s.action_rng.uniform();
          const int random = s.action_rng.index(A);
          tr.action = u < epsilon ? random : best;
          const double before = s.env->current_iou();
          const SearchStep st = s.env->step(tr.action);
          s.actions.push_back(tr.action);
          const bool timed_out = st.done && !st.success;
          tr.reward = dqn_reward(config, before, s.env->current_iou(), st.success, timed_out);
          tr.terminal = st.done;
          tr.success = st.success;
          s.frames.push(dqn_frame(*s.env));
          s.frames.input(s.target_index, in_col, 0);
          tr.next = in_col.col(0);
          out.push_back(std::move(tr));
          if (st.done) s.fresh = true;
        }
      }
    });
    share_transitions(fresh, first_env, last_env);
    // Store in environment order (the bytes do not depend on the chunks or the ranks).
    for (int i = 0; i < config.envs; ++i) {
      for (Transition& tr : fresh[static_cast<size_t>(i)]) {
        episode_return[static_cast<size_t>(i)] += tr.reward;
        if (tr.terminal) {
          recent_returns.push_back(episode_return[static_cast<size_t>(i)]);
          recent_success += tr.success;
          ++recent_count;
          episode_return[static_cast<size_t>(i)] = 0.0;
        }
        if (replay.size() < static_cast<size_t>(config.replay)) {
          replay.push_back(std::move(tr));
        } else {
          replay[replay_next] = std::move(tr);
          replay_next = (replay_next + 1) % replay.size();
        }
        ++env_steps;
      }
    }
    // Learn.
    if (replay.size() >= static_cast<size_t>(std::max(config.warmup, config.batch))) {
      for (int u = 0; u < config.updates_per_iteration; ++u) {
        for (int j = 0; j < config.batch; ++j) {
          const Transition& tr = replay[static_cast<size_t>(sample_rng.index(static_cast<int>(replay.size())))];
          x.col(j) = tr.state;
          xn.col(j) = tr.next;
          batch_action[static_cast<size_t>(j)] = tr.action;
          batch_reward[static_cast<size_t>(j)] = tr.reward;
          batch_continues[static_cast<size_t>(j)] = tr.terminal ? 0.0f : 1.0f;
        }
        next_q = target_net.forward(target.data(), xn).leftCols(config.batch);
        const auto& q = learner.forward(params.data(), x);
        dq.setZero();
        for (int j = 0; j < config.batch; ++j) {
          const size_t b = static_cast<size_t>(j);
          const int a = batch_action[b];
          const float y = batch_reward[b] + static_cast<float>(config.gamma) * batch_continues[b] * next_q.col(j).maxCoeff();
          const float e = q(a, j) - y;
          dq(a, j) = std::clamp(e, -1.0f, 1.0f) / static_cast<float>(config.batch);  // Huber's gradient
        }
        std::fill(grad.begin(), grad.end(), 0.0f);
        learner.backward(params.data(), grad.data(), dq);
        optimizer.step(params.data(), grad.data());
        if (++updates % config.target_every == 0) target = params;
      }
    }
    // A checkpoint at each progress point and whenever the clock says (SIGTERM included).
    const bool finished = env_steps >= config.env_steps, progress_point = env_steps >= next_checkpoint || finished;
    const bool due = clock.due();
    if (progress_point || due) save_checkpoint();
    if (due && clock.stopping() && !finished) {
      throw StopRequested(stopped_message(options.checkpoint.string(), "at " + std::to_string(env_steps) + " env steps"));
    }
    if (progress_point) {
      next_checkpoint += config.checkpoint_every;
      if (options.log && dist::is_root()) {
        double mean = 0.0;
        for (const double r : recent_returns) mean += r;
        const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        const double rate = static_cast<double>(env_steps - start_steps) / std::max(seconds, 1e-9);
        std::ostringstream line;
        line.precision(3);
        line << "dqn: " << env_steps << "/" << config.env_steps << " env steps, " << updates << " updates, epsilon "
             << epsilon << ", last " << recent_count << " episodes: return " << (recent_count ? mean / recent_count : 0.0)
             << ", success " << (recent_count ? 100.0 * recent_success / recent_count : 0.0) << " %; "
             << static_cast<int>(rate) << " env steps/s, ETA "
             << static_cast<int>(static_cast<double>(config.env_steps - env_steps) / std::max(rate, 1e-9) / 60) << " min";
        options.log(line.str());
      }
      recent_returns.clear(), recent_success = 0, recent_count = 0;
    }
  }
  if (options.log && dist::is_root()) options.log("dqn: " + clock.summary());
  plan::DqnModel model;
  model.stack = config.stack;
  model.shape = shape;
  model.test_epsilon = config.test_epsilon;
  model.config_hash = options.config_hash;
  model.detector_model_hash = options.detector_model_hash;
  model.env_steps = env_steps;
  model.parameters = params;
  return model;
}

}  // namespace aos::train
