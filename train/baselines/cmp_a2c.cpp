#include "train/baselines/cmp_a2c.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <sstream>

#include "src/common/byte_buffer.h"
#include "src/common/error.h"
#include "src/common/random.h"
#include "src/common/stop_signal.h"
#include "src/plan/planner_model.h"
#include "src/plan/planner_policy.h"
#include "train/a2c_loss.h"
#include "train/checkpoint_clock.h"
#include "train/parallel.h"
#include "train/search_environment.h"

namespace aos::train {

RewardConfig cmp_a2c_reward() {
  RewardConfig r;
  r.timeout_at = 30;  // configs/planner.yaml: the timeout at the evaluation's T
  return r;
}

namespace {

constexpr std::string_view kCheckpointMagic = "AOSCMCK1";
using Clock = std::chrono::steady_clock;

// One environment and what CMP keeps of its episode.
struct Slot {
  Slot(std::shared_ptr<const detect::DetectorModel> detector, const plan::CmpModel& m)
      : env(std::move(detector), cmp_a2c_reward(), false, 1), inputs(m.map, m.shape) {}
  SearchEnvironment env;
  plan::CmpInputs inputs;
  std::optional<sim::Action> last;
  Random rng{0};
  double episode_return = 0.0;
  EpisodeStart start;
  std::vector<int> actions;  // this episode's so far (replayed on resume)
};

// One step of a slot's rollout: the inputs it acted on, the action and what it earned.
struct Stored {
  std::vector<float> map, coarse;
  std::array<float, plan::kCmpExtras> extra{};
  int goal = 0, action = 0;
  float reward = 0.0f;
  bool done = false;
};

struct Finished {
  bool success = false;
  double ret = 0.0;
  int steps = 0;
};

void observe(Slot& s) {
  s.inputs.observe(s.env.observation(), s.env.detector(), s.env.detection(), s.env.target(), s.last);
}

void begin(Slot& s, const EpisodeSampler& sampler) {
  s.start = begin_training_episode(s.env, sampler, s.rng);
  s.actions.clear();
  s.inputs.begin();
  s.last.reset();
  s.episode_return = 0.0;
  observe(s);
}

// The slot's episode rebuilt from its start and actions (all deterministic), as it was
// when the checkpoint was written.
void replay(Slot& s) {
  s.env.reset(s.start);
  s.inputs.begin();
  s.last.reset();
  observe(s);
  for (const int a : s.actions) {
    s.env.step(a);
    s.last = static_cast<sim::Action>(a);
    observe(s);
  }
}

// 2 adds the environments' episodes and streams (an exact resume); 1 (no field) is refused.
constexpr int kCheckpointFormat = 2;

std::string slots_bytes(const std::vector<std::unique_ptr<Slot>>& slots) {
  ByteWriter w;
  w.put(static_cast<int>(slots.size()));
  for (const auto& p : slots) {
    const Slot& s = *p;
    w.put(s.rng.state()), w.put(s.episode_return);
    w.put(s.start.scene.room), w.put(s.start.scene.seed), w.put(s.start.scene.target), w.put(sim::with_zero_padding(s.start.start));
    w.put_vector(s.actions);
  }
  return w.take();
}

void write_checkpoint(const std::string& path, const plan::CmpModel& model, const Optimizer& optimizer,
                      std::int64_t updates, std::int64_t env_steps, const std::vector<std::unique_ptr<Slot>>& slots,
                      const std::string& detector_model_hash) {
  const std::string blob = slots_bytes(slots);
  plan::FloatArrayFile f;
  f.header = {{"kind", "cmp a2c"},         {"checkpoint_format", kCheckpointFormat},
              {"config_hash", model.config_hash}, {"detector_model_hash", detector_model_hash},
              {"updates", updates},        {"env_steps", env_steps},
              {"optimizer_steps", optimizer.steps()}, {"environment_bytes", blob.size()}};
  f.arrays.emplace_back("parameters", model.parameters);
  f.arrays.emplace_back("optimizer_m", optimizer.first_moment());
  f.arrays.emplace_back("optimizer_v", optimizer.second_moment());
  f.arrays.emplace_back("environments", plan::pack_bytes(blob));
  plan::write_float_array_file(path, std::string(kCheckpointMagic), f);
}

}  // namespace

plan::CmpModel train_cmp_a2c(const CmpA2cConfig& config, const plan::CmpModel& init,
                             std::shared_ptr<const detect::DetectorModel> detector,
                             const std::vector<benchmark::Sample>& train, const CmpA2cOptions& options) {
  for (const auto& s : train) {
    if (s.split != "train") throw InputError("cmp a2c: sample " + s.id + " is not from the train split");
  }
  auto log = [&](const std::string& line) {
    if (options.log) options.log(line);
  };
  const EpisodeSampler sampler(train);
  plan::CmpModel model = init;
  const int n_params = model.shape.parameter_count();
  AOS_DEMAND(static_cast<int>(model.parameters.size()) == n_params);
  Optimizer optimizer(config.optimizer, n_params);
  std::int64_t updates = 0, env_steps = 0;
  const int N = config.envs, K = config.rollout, threads = std::max(1, options.threads);
  const int A = sim::kActionCount;
  std::vector<std::unique_ptr<Slot>> slots(static_cast<size_t>(N));
  std::string saved_slots;  // a checkpoint's environments, when resuming
  if (options.resume) {
    const plan::FloatArrayFile f = plan::read_float_array_file(options.checkpoint, std::string(kCheckpointMagic));
    const plan::HeaderFields h(f.header, options.checkpoint);
    if (!f.header.contains("checkpoint_format")) {
      throw InputError(options.checkpoint + ": an older CMP A2C checkpoint (no environments), which cannot resume this "
                                            "run exactly; start afresh without --resume");
    }
    h.integer("checkpoint_format", kCheckpointFormat, kCheckpointFormat);
    if (h.text("detector_model_hash") != options.detector_model_hash) {
      h.fail("detector_model_hash", "made with another detector (" + h.text("detector_model_hash") + ", not " +
                                        options.detector_model_hash + ")");
    }
    if (h.text("config_hash") != model.config_hash) {
      h.fail("config_hash", "the checkpoint was made with another config (" + h.text("config_hash") + ", this one " +
                                model.config_hash + ")");
    }
    updates = h.integer("updates", 0, 1LL << 40);
    env_steps = h.integer("env_steps", 0, 1LL << 40);
    optimizer.set_steps(h.integer("optimizer_steps", 0, 1LL << 40));
    model.parameters = plan::checked_parameters(f, options.checkpoint, n_params);
    optimizer.first_moment() = f.array("optimizer_m", options.checkpoint);
    optimizer.second_moment() = f.array("optimizer_v", options.checkpoint);
    if (static_cast<int>(optimizer.first_moment().size()) != n_params ||
        static_cast<int>(optimizer.second_moment().size()) != n_params) {
      h.fail("optimizer_m", "not " + std::to_string(n_params) + " values");
    }
    const std::vector<std::uint8_t> blob = plan::unpack_bytes(
        f.array("environments", options.checkpoint),
        static_cast<size_t>(h.integer("environment_bytes", 0, 1LL << 40)), options.checkpoint, "environments");
    saved_slots.assign(blob.begin(), blob.end());
    log("cmp a2c: resumed from " + options.checkpoint + " at update " + std::to_string(updates) + " (" +
        std::to_string(env_steps) + " env steps)");
  }
  // Each environment's episodes come from its own stream; a resumed run replays each
  // environment's episode so far and continues its stream.
  for (int i = 0; i < N; ++i) slots[static_cast<size_t>(i)] = std::make_unique<Slot>(detector, model);
  if (options.resume) {
    try {
      ByteReader r(saved_slots);
      if (r.get<int>() != N) throw InputError(options.checkpoint + ": holds another number of environments than the config");
      for (auto& p : slots) {
        Slot& s = *p;
        s.rng = Random(r.get<std::uint64_t>()), s.episode_return = r.get<double>();
        s.start.scene.room = r.get<int>(), s.start.scene.seed = r.get<std::uint64_t>();
        s.start.scene.target = r.get<sim::Category>(), s.start.scene.world = sampler.world();
        s.start.start = r.get<sim::AgentPose>();
        s.actions = r.get_vector<int>();
      }
    } catch (const InputError&) {
      throw;
    } catch (const std::runtime_error&) {
      throw InputError(options.checkpoint + ": array 'environments' is truncated");
    }
  }
  parallel_for(N, threads, [&](int i, int) {
    Slot& s = *slots[static_cast<size_t>(i)];
    if (options.resume) {
      replay(s);
    } else {
      s.rng = Random(mix_seed(options.seed, static_cast<std::uint64_t>(i)));
      begin(s, sampler);
    }
  });
  CheckpointClock clock(options.checkpoint_seconds);
  std::vector<plan::CmpNetwork<float>> nets(static_cast<size_t>(threads), plan::CmpNetwork<float>(model.shape));
  std::vector<std::vector<Stored>> stored(static_cast<size_t>(N), std::vector<Stored>(static_cast<size_t>(K)));
  std::vector<float> values(static_cast<size_t>(N) * static_cast<size_t>(K + 1));
  std::vector<std::vector<float>> grads(static_cast<size_t>(N), std::vector<float>(static_cast<size_t>(n_params)));
  std::vector<float> grad(static_cast<size_t>(n_params));
  std::vector<std::vector<Finished>> finished(static_cast<size_t>(N));
  std::vector<Finished> recent;
  // The critic's output: the fine head's last row and bias (the warm-up trains these alone).
  const int fine_offset = model.shape.coarse().parameter_count();
  const int H = model.shape.fine().head_inputs();
  const int value_row = fine_offset + nets.front().fine().head_offset() + A * H;
  const int value_bias = fine_offset + nets.front().fine().head_bias_offset() + A;
  // Per update: the weights the rollout acts with, and each environment's loss terms.
  std::vector<float> p(model.parameters.size());
  std::vector<double> pl(static_cast<size_t>(N)), vl(static_cast<size_t>(N)), en(static_cast<size_t>(N));
  const auto t0 = Clock::now();
  const std::int64_t steps_at_start = env_steps;
  double policy_loss = 0.0, value_loss = 0.0, entropy_sum = 0.0;
  while (env_steps < config.env_steps) {
    p = model.parameters;
    // The rollout: every environment k steps, independently.
    parallel_for(N, threads, [&](int i, int w) {
      Slot& s = *slots[static_cast<size_t>(i)];
      plan::CmpNetwork<float>& net = nets[static_cast<size_t>(w)];
      for (int t = 0; t <= K; ++t) {
        const auto& out = net.forward(p.data(), s.inputs.map().data(), s.inputs.coarse_map().data(),
                                      s.inputs.extra().data(), s.inputs.goal());
        values[static_cast<size_t>(i) * static_cast<size_t>(K + 1) + static_cast<size_t>(t)] = out[A];
        if (t == K) break;  // the bootstrap
        const int a = plan::choose_action(out.data(), A, s.rng.uniform(), false);
        Stored& st = stored[static_cast<size_t>(i)][static_cast<size_t>(t)];
        st.map = s.inputs.map(), st.coarse = s.inputs.coarse_map(), st.extra = s.inputs.extra();
        st.goal = s.inputs.goal(), st.action = a;
        const SearchStep step = s.env.step(a);
        s.actions.push_back(a);
        st.reward = step.reward, st.done = step.done;
        s.episode_return += step.reward;
        s.last = static_cast<sim::Action>(a);
        if (step.done) {
          finished[static_cast<size_t>(i)].push_back({step.success, s.episode_return, s.env.steps_taken()});
          begin(s, sampler);
        } else {
          observe(s);
        }
      }
    });
    // Returns, the loss and its gradient, per environment.
    const bool warmup = updates < config.value_warmup_updates;
    std::fill(pl.begin(), pl.end(), 0.0), std::fill(vl.begin(), vl.end(), 0.0), std::fill(en.begin(), en.end(), 0.0);
    parallel_for(N, threads, [&](int i, int w) {
      plan::CmpNetwork<float>& net = nets[static_cast<size_t>(w)];
      std::vector<float>& g = grads[static_cast<size_t>(i)];
      std::fill(g.begin(), g.end(), 0.0f);
      const float* v = values.data() + static_cast<size_t>(i) * static_cast<size_t>(K + 1);
      float R = v[K];
      const float scale = 1.0f / static_cast<float>(N * K);
      for (int t = K - 1; t >= 0; --t) {
        const Stored& st = stored[static_cast<size_t>(i)][static_cast<size_t>(t)];
        R = st.reward + (st.done ? 0.0f : static_cast<float>(config.gamma) * R);
        const auto& out = net.forward(p.data(), st.map.data(), st.coarse.data(), st.extra.data(), st.goal);
        std::array<float, sim::kActionCount + 1> dout{};
        std::array<float, sim::kActionCount> probabilities{};
        const float advantage = R - out[A];
        const auto l = a2c_step_loss<float>(out.data(), A, st.action, advantage, R, out[A],
                                            static_cast<float>(config.entropy), static_cast<float>(config.value), scale,
                                            probabilities.data(), dout.data(), &dout[A]);
        if (warmup) std::fill(dout.begin(), dout.begin() + A, 0.0f);
        pl[static_cast<size_t>(i)] += l.policy, vl[static_cast<size_t>(i)] += l.value, en[static_cast<size_t>(i)] += l.entropy;
        net.backward(p.data(), dout.data(), g.data());
      }
    });
    std::fill(grad.begin(), grad.end(), 0.0f);
    for (int i = 0; i < N; ++i) {
      const std::vector<float>& g = grads[static_cast<size_t>(i)];
      for (int k = 0; k < n_params; ++k) grad[static_cast<size_t>(k)] += g[static_cast<size_t>(k)];
      policy_loss += pl[static_cast<size_t>(i)], value_loss += vl[static_cast<size_t>(i)], entropy_sum += en[static_cast<size_t>(i)];
    }
    if (warmup) {
      // The policy held: only the critic's row and bias move.
      for (int k = 0; k < n_params; ++k) {
        if ((k < value_row || k >= value_row + H) && k != value_bias) grad[static_cast<size_t>(k)] = 0.0f;
      }
    }
    optimizer.step(model.parameters.data(), grad.data());
    ++updates;
    env_steps += static_cast<std::int64_t>(N) * K;
    for (auto& f : finished) {
      for (const Finished& e : f) recent.push_back(e);
      f.clear();
    }
    if (recent.size() > 400) recent.erase(recent.begin(), recent.end() - 400);
    if (updates % 25 == 0 || env_steps >= config.env_steps) {
      double success = 0.0, ret = 0.0;
      for (const Finished& e : recent) success += e.success, ret += e.ret;
      const double elapsed = std::chrono::duration<double>(Clock::now() - t0).count();
      const double rate = static_cast<double>(env_steps - steps_at_start) / std::max(1e-9, elapsed);
      std::ostringstream line;
      line.precision(4);
      line << "cmp a2c: update " << updates << ", " << env_steps << "/" << config.env_steps << " env steps, "
           << rate << " env steps/s, ETA " << static_cast<long long>((config.env_steps - env_steps) / std::max(1.0, rate))
           << " s; last " << recent.size() << " episodes: success " << (recent.empty() ? 0.0 : 100.0 * success / recent.size())
           << " %, return " << (recent.empty() ? 0.0 : ret / recent.size()) << "; loss: policy "
           << policy_loss / (25.0 * N * K) << ", value " << value_loss / (25.0 * N * K) << ", entropy "
           << entropy_sum / (25.0 * N * K) << (warmup ? " (critic warm-up)" : "");
      log(line.str());
      policy_loss = value_loss = entropy_sum = 0.0;
    }
    // A checkpoint every checkpoint_every updates and whenever the clock says (SIGTERM
    // included); it holds the whole state, so when it is written does not change the run.
    const bool finished_run = env_steps >= config.env_steps;
    const bool due = clock.due();
    if (!options.checkpoint.empty() &&
        ((config.checkpoint_every > 0 && updates % config.checkpoint_every == 0) || due)) {
      const auto t_save = Clock::now();
      write_checkpoint(options.checkpoint, model, optimizer, updates, env_steps, slots, options.detector_model_hash);
      clock.wrote(std::chrono::duration<double>(Clock::now() - t_save).count());
    }
    if (due && clock.stopping() && !finished_run && !options.checkpoint.empty()) {
      throw StopRequested(stopped_message(options.checkpoint, "at update " + std::to_string(updates)));
    }
  }
  log("cmp a2c: " + clock.summary());
  model.env_steps = env_steps;
  return model;
}

}  // namespace aos::train
