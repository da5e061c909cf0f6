// A2C for the planner (paper Eq. 4-7; docs/planner.md, "A2C").
//
// N environments in `chunks` groups. One update: every chunk rolls its environments k
// steps with the current weights (one batched network step per time step), bootstraps
// from the value of the state reached, computes k-step returns (or GAE) and backpropagates
// through the k steps; then the chunks' gradients are summed in chunk order and one
// optimiser step is taken. The threads share the chunks' work at the grain of one
// environment step (run_staged): a thread whose chunk waits for its last environment takes
// another chunk's, so the chunks never wait for each other within an update. The LSTM
// state is carried across updates (not across episodes) and no gradient crosses an update
// boundary.
//
// Under mpirun (docs/scaling.md) each rank owns a contiguous block of the chunks: it steps
// only their environments, the chunks' gradients are summed across ranks in chunk order
// (dist::ordered_sum: the bytes of one process), and every rank takes the same optimiser
// step. Rank 0 gathers the episode statistics every update and the environments' state
// at each checkpoint, validates, and alone writes checkpoints, curves and the model.

#include <chrono>
#include <cmath>
#include <cstdio>
#include <deque>
#include <functional>
#include <optional>
#include <tuple>

#include "src/benchmark/evaluation.h"
#include "src/common/byte_buffer.h"
#include "src/common/distributed.h"
#include "src/common/error.h"
#include "src/common/stop_signal.h"
#include "src/common/stopwatch.h"
#include "train/a2c_loss.h"
#include "train/checkpoint_clock.h"
#include "train/optimizer.h"
#include "train/parallel.h"
#include "train/staged_work.h"
#include "src/plan/planner_policy.h"
#include "train/planner_training.h"
#include "train/search_environment.h"

namespace aos::train {

namespace {

using Clock = std::chrono::steady_clock;

struct EpisodeStat {
  float ret = 0.0f;
  bool success = false;
  int length = 0;
};

struct EnvSlot {
  std::unique_ptr<SearchEnvironment> env;
  Random episode_rng{0}, action_rng{0};
  EpisodeStart start;
  std::vector<int> actions;  // this episode's so far (replayed on resume)
  double episode_return = 0.0;
  // The episode this slot's last step ended, moved to Chunk::finished (in slot order) by
  // the chunk's next network step; timings of this slot's steps (thread-seconds).
  std::optional<EpisodeStat> finished;
  double env_seconds = 0, episode_start_seconds = 0;
};

struct Chunk {
  std::unique_ptr<plan::PlannerNetwork<float>> net;
  std::vector<EnvSlot> slots;
  Eigen::MatrixXf h, c, x, probabilities;
  std::vector<int> target, time;
  std::vector<std::uint8_t> reset;
  Eigen::MatrixXf rewards, dones, values, returns;  // k x B (values k + 1)
  std::vector<int> actions;                         // k x B, row-major by step
  std::vector<Eigen::MatrixXf> dlogits, dvalues;
  std::vector<float> grad;
  std::vector<EpisodeStat> finished;
  double policy_loss = 0, value_loss = 0, entropy = 0;
  double forward_seconds = 0, backward_seconds = 0;  // the environments' are the slots'
};

class A2c {
 public:
  A2c(const PlannerConfig& config, std::shared_ptr<const detect::DetectorModel> detector,
      const std::vector<benchmark::Sample>& train, const PlannerTrainingOptions& options)
      : config_(config), a_(config.a2c), shape_(config.shape()), detector_(std::move(detector)),
        sampler_(train, config.a2c.category_weights),
        options_(options), optimizer_(config.a2c.optimizer, plan::planner_parameter_count(shape_)) {
    const int B = a_.envs / a_.chunks;
    if (a_.chunks < dist::ranks()) {
      throw InputError("a2c.chunks: " + std::to_string(a_.chunks) + " chunks cannot be shared by " +
                       std::to_string(dist::ranks()) + " ranks (each rank steps at least one chunk)");
    }
    std::tie(first_chunk_, last_chunk_) = dist::my_block(a_.chunks);
    chunks_.resize(static_cast<size_t>(a_.chunks));
    for (int ci = 0; ci < a_.chunks; ++ci) {
      Chunk& c = chunks_[static_cast<size_t>(ci)];
      const bool mine = owns(ci);
      if (mine) c.net = std::make_unique<plan::PlannerNetwork<float>>(shape_, B, a_.rollout + 1);
      c.h = Eigen::MatrixXf::Zero(shape_.hidden, B);
      c.c = Eigen::MatrixXf::Zero(shape_.hidden, B);
      c.x.resize(shape_.features, B);
      c.probabilities.resize(shape_.actions, B);
      c.target.resize(B), c.time.resize(B), c.reset.assign(B, 1);
      c.rewards.resize(a_.rollout, B), c.dones.resize(a_.rollout, B);
      c.values.resize(a_.rollout + 1, B), c.returns.resize(a_.rollout, B);
      c.actions.resize(static_cast<size_t>(a_.rollout * B));
      c.dlogits.assign(a_.rollout, Eigen::MatrixXf(shape_.actions, B));
      c.dvalues.assign(a_.rollout, Eigen::MatrixXf(1, B));
      if (mine) c.grad.assign(static_cast<size_t>(c.net->parameter_count()), 0.0f);
      c.slots.resize(static_cast<size_t>(B));
      for (int j = 0; j < B; ++j) {
        EnvSlot& s = c.slots[static_cast<size_t>(j)];
        if (mine) s.env = std::make_unique<SearchEnvironment>(detector_, config.reward, config.stop_action, config.encoder);
        const std::uint64_t env_seed = mix_seed(config.seed, static_cast<std::uint64_t>(ci * B + j) + 0xA2C0);
        s.episode_rng = Random(mix_seed(env_seed, 1));
        s.action_rng = Random(mix_seed(env_seed, 2));
      }
    }
  }

  plan::PlannerModel run(const plan::PlannerModel& init, const std::vector<benchmark::Sample>& val) {
    model_ = init;
    model_.stage = "a2c";
    if (model_.shape.target_images) {
      const auto images = std::make_shared<const std::vector<plan::TargetImage>>(model_.target_images);
      for (Chunk& c : chunks_) {
        for (EnvSlot& s : c.slots) {
          if (s.env) s.env->set_target_images(images);
        }
      }
    }
    model_.config_hash = benchmark::hash_hex(config_.canonical());
    if (options_.resume) {
      load_checkpoint();
    } else {
      model_.env_steps = 0;
      model_.updates = 0;
      for_my_chunks([&](Chunk& c) {
        for (EnvSlot& s : c.slots) new_episode(s);
      });
    }
    const std::vector<benchmark::Sample> val_subset = validation_subset(val, a_.val_episodes);
    const std::int64_t steps_per_update = static_cast<std::int64_t>(a_.envs) * a_.rollout;
    const std::int64_t total_updates = (a_.env_steps + steps_per_update - 1) / steps_per_update;
    const Clock::time_point start = Clock::now();
    const std::int64_t start_updates = model_.updates;
    Clock::time_point last_log = start;
    CheckpointClock clock(options_.checkpoint_seconds);
    while (model_.updates < total_updates) {
      const Clock::time_point t_update = Clock::now();
      update();
      update_seconds_ += seconds_since(t_update);
      ++model_.updates;
      model_.env_steps += steps_per_update;
      const bool last = model_.updates == total_updates;
      // A curve point (validation) every checkpoint_every updates; a checkpoint with each
      // one, and between them whenever the clock says (its bytes hold the whole state, so
      // when it is written does not change the run).
      const bool curve_point = model_.updates % a_.checkpoint_every == 0 || last;
      const bool due = clock.due();
      if (curve_point || due) {
        const Clock::time_point t_val = Clock::now();
        gather_chunk_states();
        if (dist::is_root()) {
          if (curve_point) {
            CurvePoint p = training_point(elapsed_before_ + seconds_since(start));
            p.val_recall = val_subset.empty() ? -1.0
                                              : validation_recall(model_, detector_, val_subset, options_.threads,
                                                                  &validation_cache_);
            curves_.push_back(p);
            write_curves(options_.out, curves_);
            log(summary_line(p), false);
          }
          const Clock::time_point t_save = Clock::now();
          save_checkpoint(elapsed_before_ + seconds_since(start));
          clock.wrote(seconds_since(t_save));
        }
        validation_seconds_ += seconds_since(t_val);
        if (clock.stopping() && !last) {
          throw StopRequested(stopped_message(checkpoint_path(options_.out).string(),
                                              "at update " + std::to_string(model_.updates)));
        }
      }
      if (options_.stop_after_updates >= 0 && model_.updates - start_updates >= options_.stop_after_updates) {
        log(profile_line((model_.updates - start_updates) * steps_per_update), false);
        return model_;
      }
      if (seconds_since(last_log) >= 2.0 || last) {
        last_log = Clock::now();
        const double t = seconds_since(start);
        const double updates_done = static_cast<double>(model_.updates - start_updates);
        const double rate = updates_done / std::max(t, 1e-9);
        const double eta = static_cast<double>(total_updates - model_.updates) / std::max(rate, 1e-9);
        const CurvePoint p = training_point(0.0);
        char line[320];
        std::snprintf(line, sizeof line,
                      "a2c update %lld/%lld  %lld env steps  %.0f steps/s (%.0f training alone)  %.2f updates/s  "
                      "return %.3f  success %.1f%%  ETA %dm%02ds",
                      static_cast<long long>(model_.updates), static_cast<long long>(total_updates),
                      static_cast<long long>(model_.env_steps), rate * steps_per_update,
                      updates_done * steps_per_update / std::max(update_seconds_, 1e-9), rate, p.mean_return,
                      p.success_rate, static_cast<int>(eta) / 60, static_cast<int>(eta) % 60);
        log(line, true);
      }
    }
    if (dist::is_root()) plan::save_planner_model(options_.out, model_);
    log(profile_line((model_.updates - start_updates) * steps_per_update), false);
    log(clock.summary(), false);
    return model_;
  }

 private:
  void log(const std::string& line, bool progress) const {
    if (options_.log && dist::is_root()) options_.log(line, progress);
  }

  bool owns(int ci) const { return ci >= first_chunk_ && ci < last_chunk_; }

  // Runs work(chunk) for this rank's chunks on the options' threads.
  void for_my_chunks(const std::function<void(Chunk&)>& work) {
    parallel_for(last_chunk_ - first_chunk_, options_.threads,
                 [&](int k, int) { work(chunks_[static_cast<size_t>(first_chunk_ + k)]); });
  }

  // What a checkpoint holds of a chunk: its recurrent state and its environments' episodes.
  std::string chunk_state(const Chunk& c) const {
    ByteWriter w;
    w.put_vector(std::vector<float>(c.h.data(), c.h.data() + c.h.size()));
    w.put_vector(std::vector<float>(c.c.data(), c.c.data() + c.c.size()));
    w.put_vector(c.reset);
    for (const EnvSlot& s : c.slots) {
      w.put(s.start.scene.room), w.put(s.start.scene.seed), w.put(s.start.scene.target);
      w.put(sim::with_zero_padding(s.start.start));
      w.put_vector(s.actions);
      w.put(s.episode_return);
      w.put(s.episode_rng.state()), w.put(s.action_rng.state());
    }
    return w.take();
  }

  void read_chunk_state(Chunk& c, const std::string& bytes) {
    ByteReader r(bytes);
    const auto h = r.get_vector<float>(), cc = r.get_vector<float>();
    std::copy(h.begin(), h.end(), c.h.data());
    std::copy(cc.begin(), cc.end(), c.c.data());
    c.reset = r.get_vector<std::uint8_t>();
    for (EnvSlot& s : c.slots) {
      s.start.scene.room = r.get<int>(), s.start.scene.seed = r.get<std::uint64_t>();
      s.start.scene.target = r.get<sim::Category>();
      s.start.start = r.get<sim::AgentPose>();
      s.actions = r.get_vector<int>();
      s.episode_return = r.get<double>();
      s.episode_rng = Random(r.get<std::uint64_t>());
      s.action_rng = Random(r.get<std::uint64_t>());
    }
  }

  // Rank 0 receives the other ranks' chunks before it writes a checkpoint.
  void gather_chunk_states() {
    if (dist::ranks() == 1) return;
    std::vector<std::string> mine;
    for (int ci = first_chunk_; ci < last_chunk_; ++ci) mine.push_back(chunk_state(chunks_[static_cast<size_t>(ci)]));
    ByteWriter w;
    for (const std::string& m : mine) w.put_string(m);
    const std::vector<std::string> all = dist::gather_to_root(w.take());
    if (!dist::is_root()) return;
    for (int r = 1; r < dist::ranks(); ++r) {
      ByteReader reader(all[static_cast<size_t>(r)]);
      const auto [first, last] = dist::block(a_.chunks, r, dist::ranks());
      for (int ci = first; ci < last; ++ci) read_chunk_state(chunks_[static_cast<size_t>(ci)], reader.get_string());
    }
  }

  // Every rank's finished episodes, in chunk order, into recent_ (rank 0 logs them).
  void gather_finished() {
    ByteWriter w;
    for (int ci = first_chunk_; ci < last_chunk_; ++ci) {
      Chunk& c = chunks_[static_cast<size_t>(ci)];
      w.put_vector(c.finished);
      c.finished.clear();
    }
    const std::vector<std::string> all = dist::ranks() == 1 ? std::vector<std::string>{w.take()} : dist::gather_to_root(w.take());
    for (size_t r = 0; r < all.size(); ++r) {
      ByteReader reader(all[r]);
      const auto [first, last] = dist::block(a_.chunks, static_cast<int>(r), dist::ranks());
      for (int ci = first; ci < last; ++ci) {
        for (const EpisodeStat& e : reader.get_vector<EpisodeStat>()) {
          recent_.push_back(e);
          if (recent_.size() > 200) recent_.pop_front();
        }
      }
    }
  }

  void new_episode(EnvSlot& s) {
    s.start = begin_training_episode(*s.env, sampler_, s.episode_rng);
    s.actions.clear();
    s.episode_return = 0.0;
  }

  void fill_inputs(Chunk& c) {
    for (size_t j = 0; j < c.slots.size(); ++j) {
      const SearchEnvironment& env = *c.slots[j].env;
      c.x.col(static_cast<Eigen::Index>(j)) = env.features();
      c.target[j] = env.target_input();
      c.time[j] = std::min(env.steps_taken(), shape_.max_steps - 1);
    }
  }

  // Stage s of a chunk's rollout, its serial part: the batched network step s (after the
  // slots' finished episodes of step s - 1 are recorded in slot order). Returns the number of
  // environment steps that follow (one per slot), or 0 after the bootstrap step k, where
  // the returns and the backward pass run.
  int network_stage(Chunk& c, int s) {
    const int k = a_.rollout, B = static_cast<int>(c.slots.size());
    if (s == 0) c.net->begin_segment(c.h, c.c);
    for (EnvSlot& slot : c.slots) {
      if (slot.finished) c.finished.push_back(*slot.finished), slot.finished.reset();
    }
    const Clock::time_point t0 = Clock::now();
    fill_inputs(c);
    c.net->forward_step(model_.parameters.data(), s, c.x, c.target.data(), c.time.data(), c.reset.data());
    c.forward_seconds += seconds_since(t0);
    c.values.row(s) = c.net->values(s);
    if (s < k) return B;
    returns_and_backward(c);
    return 0;
  }

  // Environment j's step s of a chunk's rollout: independent of the chunk's other
  // environments, so any thread may run it (it writes only its own slot and columns).
  void environment_step(Chunk& c, int s, int j) {
    const Clock::time_point t0 = Clock::now();
    const int B = static_cast<int>(c.slots.size());
    EnvSlot& slot = c.slots[static_cast<size_t>(j)];
    const int a = plan::choose_action(c.net->logits(s).col(j).data(), shape_.actions, slot.action_rng.uniform(), false);
    const SearchStep st = slot.env->step(a);
    c.actions[static_cast<size_t>(s * B + j)] = a;
    c.rewards(s, j) = st.reward;
    c.dones(s, j) = st.done ? 1.0f : 0.0f;
    slot.episode_return += st.reward;
    slot.actions.push_back(a);
    if (st.done) {
      slot.finished = EpisodeStat{static_cast<float>(slot.episode_return), st.success, slot.env->steps_taken()};
      const Clock::time_point t1 = Clock::now();
      new_episode(slot);
      slot.episode_start_seconds += seconds_since(t1);
    }
    c.reset[static_cast<size_t>(j)] = st.done ? 1 : 0;
    slot.env_seconds += seconds_since(t0);
  }

  void returns_and_backward(Chunk& c) {
    const float* p = model_.parameters.data();
    const int k = a_.rollout, B = static_cast<int>(c.slots.size()), A = shape_.actions;
    c.h = c.net->h(k - 1);
    c.c = c.net->c(k - 1);

    // Returns and advantages.
    const Clock::time_point t0 = Clock::now();
    const float gamma = static_cast<float>(a_.gamma), lambda = static_cast<float>(a_.gae_lambda);
    for (int j = 0; j < B; ++j) {
      float R = c.values(k, j), advantage = 0.0f;
      for (int s = k - 1; s >= 0; --s) {
        const float live = 1.0f - c.dones(s, j);
        if (a_.gae) {
          const float next_value = s == k - 1 ? c.values(k, j) : c.values(s + 1, j);
          const float delta = c.rewards(s, j) + gamma * live * next_value - c.values(s, j);
          advantage = delta + gamma * lambda * live * advantage;
          c.returns(s, j) = advantage + c.values(s, j);
        } else {
          R = c.rewards(s, j) + gamma * live * R;
          c.returns(s, j) = R;
        }
      }
    }
    const float inv_n = 1.0f / static_cast<float>(a_.envs * k);
    const float alpha = static_cast<float>(a_.entropy), beta = static_cast<float>(a_.value);
    for (int s = 0; s < k; ++s) {
      for (int j = 0; j < B; ++j) {
        const float advantage = c.returns(s, j) - c.values(s, j);
        const A2cStepLoss<float> l = a2c_step_loss<float>(
            c.net->logits(s).col(j).data(), A, c.actions[static_cast<size_t>(s * B + j)], advantage, c.returns(s, j),
            c.values(s, j), alpha, beta, inv_n, c.probabilities.col(j).data(), c.dlogits[s].col(j).data(),
            &c.dvalues[s](0, j));
        c.policy_loss += l.policy;
        c.value_loss += l.value;
        c.entropy += l.entropy;
      }
    }
    std::fill(c.grad.begin(), c.grad.end(), 0.0f);
    c.net->backward(p, c.grad.data(), k, c.dlogits, c.dvalues);
    c.backward_seconds += seconds_since(t0);
  }

  void update() {
    // Each chunk's rollout is a chain of k + 1 network steps with its environments'
    // steps between them; the chains share the threads without waiting for each other.
    StagedWork rollouts;
    rollouts.chains = last_chunk_ - first_chunk_;
    rollouts.stages = a_.rollout + 1;
    rollouts.serial = [&](int k, int s) { return network_stage(chunks_[static_cast<size_t>(first_chunk_ + k)], s); };
    rollouts.item = [&](int k, int s, int j) { environment_step(chunks_[static_cast<size_t>(first_chunk_ + k)], s, j); };
    run_staged(rollouts, options_.threads);
    grad_.resize(model_.parameters.size());
    std::vector<const float*> parts;
    for (int ci = first_chunk_; ci < last_chunk_; ++ci) parts.push_back(chunks_[static_cast<size_t>(ci)].grad.data());
    dist::ordered_sum(parts, a_.chunks, grad_);  // 0 + g_0 + g_1 + ... in chunk order
    gather_finished();
    if (model_.updates < a_.value_warmup_updates) {  // the critic learns first: value head only
      const plan::nn::Linear<float>& v = chunks_[static_cast<size_t>(first_chunk_)].net->value_head;
      for (size_t i = 0; i < grad_.size(); ++i) {
        if (static_cast<int>(i) < v.offset || static_cast<int>(i) >= v.offset + v.parameter_count()) grad_[i] = 0.0f;
      }
    }
    const Clock::time_point t0 = Clock::now();
    optimizer_.step(model_.parameters.data(), grad_.data());
    optimizer_seconds_ += seconds_since(t0);
  }

  CurvePoint training_point(double seconds) const {
    CurvePoint p;
    p.stage = "a2c";
    p.env_steps = model_.env_steps;
    p.updates = model_.updates;
    p.seconds = seconds;
    double ret = 0, success = 0, length = 0;
    for (const EpisodeStat& e : recent_) ret += e.ret, success += e.success, length += e.length;
    const double n = std::max<double>(1.0, static_cast<double>(recent_.size()));
    p.mean_return = ret / n;
    p.success_rate = 100.0 * success / n;
    p.mean_length = length / n;
    return p;
  }

  std::string summary_line(const CurvePoint& p) const {
    char line[320];
    std::snprintf(line, sizeof line,
                  "a2c checkpoint: update %lld, %lld env steps, %.0f s: return %.3f, success %.1f%%, length %.1f "
                  "(last %zu episodes), val R@30 %.2f%%",
                  static_cast<long long>(p.updates), static_cast<long long>(p.env_steps), p.seconds, p.mean_return,
                  p.success_rate, p.mean_length, recent_.size(), p.val_recall);
    return line;
  }

  // Where this run's time went. Thread-seconds: the chunks' environments (of which new
  // episodes), forward, backward and the optimiser. Wall time: the updates against
  // validation and checkpoints, and how busy the threads were during the updates (the
  // rest is the wait for the slower chunk at the end of each update).
  std::string profile_line(std::int64_t steps) const {
    double env = 0, starts = 0, forward = 0, backward = 0, render = 0, detect = 0, features = 0;
    for (const Chunk& c : chunks_) {  // this rank's chunks (the others' stay 0)
      for (const EnvSlot& s : c.slots) {
        env += s.env_seconds, starts += s.episode_start_seconds;
        if (s.env == nullptr) continue;  // another rank's chunk: no environments here
        const SearchEnvironment::Profile& p = s.env->profile();
        render += p.render_seconds, detect += p.detect_seconds, features += p.features_seconds;
      }
      forward += c.forward_seconds, backward += c.backward_seconds;
    }
    const double total = std::max(1e-9, env + forward + backward + optimizer_seconds_);
    const int threads = std::min(options_.threads, (last_chunk_ - first_chunk_) * a_.envs / a_.chunks);
    const double busy = (env + forward + backward) / std::max(1e-9, update_seconds_ * threads);
    // The environments' parts since the run (or its resume) began, validation's excluded:
    // validation episodes run in their own environments.
    const double other = std::max(0.0, env - render - detect - features);
    char line[768];
    std::snprintf(line, sizeof line,
                  "a2c profile (thread-seconds this run): environments %.0f%% (render %.0f%%, detect %.0f%%, "
                  "features %.0f%%, the rest %.0f%%; new episodes %.0f%% of the total), forward %.0f%%, "
                  "returns + backward %.0f%%, optimiser %.0f%%; wall time: updates %.0f s (%.0f env steps/s, "
                  "threads busy %.0f%%), validation and checkpoints %.0f s",
                  100 * env / total, 100 * render / total, 100 * detect / total, 100 * features / total,
                  100 * other / total, 100 * starts / total, 100 * forward / total, 100 * backward / total,
                  100 * optimizer_seconds_ / total, update_seconds_,
                  static_cast<double>(steps) / std::max(update_seconds_, 1e-9), 100 * busy, validation_seconds_);
    return line;
  }

  // --- Checkpoints ----------------------------------------------------------------------

  static nlohmann::json pose_json(const sim::AgentPose& p) {
    return {{"x", p.x}, {"z", p.z}, {"yaw_deg", p.yaw_deg}, {"horizon_deg", p.horizon_deg}};
  }

  void save_checkpoint(double elapsed_seconds) const {
    plan::FloatArrayFile f;
    f.header = {{"kind", "a2c"}, {"model", model_.header()}, {"optimizer_steps", optimizer_.steps()},
                {"elapsed_seconds", elapsed_seconds}};
    nlohmann::json envs = nlohmann::json::array();
    for (const Chunk& c : chunks_) {
      for (size_t j = 0; j < c.slots.size(); ++j) {
        const EnvSlot& s = c.slots[j];
        envs.push_back({{"room", s.start.scene.room},
                        {"seed", s.start.scene.seed},
                        {"target", std::string(sim::category_name(s.start.scene.target))},
                        {"start", pose_json(s.start.start)},
                        {"actions", s.actions},
                        {"episode_return", s.episode_return},
                        {"reset", c.reset[j] != 0},
                        {"episode_rng", s.episode_rng.state()},
                        {"action_rng", s.action_rng.state()}});
      }
    }
    f.header["envs"] = envs;
    nlohmann::json recent = nlohmann::json::array();
    for (const EpisodeStat& e : recent_) recent.push_back({e.ret, e.success, e.length});
    f.header["recent_episodes"] = recent;
    f.header["curves"] = curves_json(curves_);
    // Streamed from where they live: the write copies nothing whole (the soak's RSS).
    std::vector<plan::FloatArraySource> arrays = {plan::float_array_view("parameters", model_.parameters),
                                                  plan::float_array_view("optimizer_m", optimizer_.first_moment()),
                                                  plan::float_array_view("optimizer_v", optimizer_.second_moment())};
    for (size_t ci = 0; ci < chunks_.size(); ++ci) {
      const Chunk& c = chunks_[ci];
      arrays.push_back(plan::float_array_view("h" + std::to_string(ci), {c.h.data(), static_cast<size_t>(c.h.size())}));
      arrays.push_back(plan::float_array_view("c" + std::to_string(ci), {c.c.data(), static_cast<size_t>(c.c.size())}));
    }
    plan::write_float_array_file(checkpoint_path(options_.out), "AOSPCKP1", f.header, arrays);
  }

  void load_checkpoint() {
    const std::filesystem::path path = checkpoint_path(options_.out);
    const std::string source = path.string();
    const plan::FloatArrayFile f = plan::read_float_array_file(path, "AOSPCKP1");
    auto fail = [&](const std::string& problem) { throw InputError(source + ": " + problem); };
    try {
      if (f.header.at("kind") != "a2c") fail("not an A2C checkpoint (kind '" + f.header.at("kind").dump() + "')");
      const plan::PlannerModel saved = plan::PlannerModel::from_header(f.header.at("model"), source);
      if (saved.config_hash != model_.config_hash) {
        fail("was written with config hash " + saved.config_hash + ", the config now hashes to " + model_.config_hash);
      }
      if (saved.detector_model_hash != options_.detector_model_hash) {
        fail("was written with detector model " + saved.detector_model_hash + ", not " + options_.detector_model_hash);
      }
      model_.env_steps = saved.env_steps;
      model_.updates = saved.updates;
      model_.pretrain_steps = saved.pretrain_steps;
      model_.parameters = f.array("parameters", source);
      if (model_.parameters.size() != grad_size()) fail("parameter count does not match the config's network");
      optimizer_.first_moment() = f.array("optimizer_m", source);
      optimizer_.second_moment() = f.array("optimizer_v", source);
      if (optimizer_.first_moment().size() != grad_size() || optimizer_.second_moment().size() != grad_size()) {
        fail("optimizer state does not match the network");
      }
      optimizer_.set_steps(f.header.at("optimizer_steps").get<std::int64_t>());
      elapsed_before_ = f.header.at("elapsed_seconds").get<double>();
      const nlohmann::json& envs = f.header.at("envs");
      if (envs.size() != static_cast<size_t>(a_.envs)) fail("holds " + std::to_string(envs.size()) + " environments, the config " + std::to_string(a_.envs));
      recent_.clear();
      for (const auto& e : f.header.at("recent_episodes")) recent_.push_back({e.at(0).get<float>(), e.at(1).get<bool>(), e.at(2).get<int>()});
      curves_ = curves_from_json(f.header.at("curves"));
      size_t index = 0;
      for (size_t ci = 0; ci < chunks_.size(); ++ci) {
        Chunk& c = chunks_[ci];
        const std::vector<float>& h = f.array("h" + std::to_string(ci), source);
        const std::vector<float>& cc = f.array("c" + std::to_string(ci), source);
        if (h.size() != static_cast<size_t>(c.h.size()) || cc.size() != static_cast<size_t>(c.c.size())) fail("recurrent state has the wrong size");
        c.h = Eigen::Map<const Eigen::MatrixXf>(h.data(), c.h.rows(), c.h.cols());
        c.c = Eigen::Map<const Eigen::MatrixXf>(cc.data(), c.c.rows(), c.c.cols());
        for (size_t j = 0; j < c.slots.size(); ++j, ++index) {
          const nlohmann::json& e = envs[index];
          EnvSlot& s = c.slots[j];
          std::optional<sim::Category> target;
          for (const sim::Category cat : sim::target_categories()) {
            if (sim::category_name(cat) == e.at("target").get<std::string>()) target = cat;
          }
          if (!target) fail("environment " + std::to_string(index) + ": unknown target");
          s.start.scene = sim::SceneSpec{e.at("room").get<int>(), e.at("seed").get<std::uint64_t>(), *target, sampler_.world()};
          const nlohmann::json& p = e.at("start");
          s.start.start = sim::AgentPose{p.at("x").get<double>(), p.at("z").get<double>(), p.at("yaw_deg").get<double>(),
                                         p.at("horizon_deg").get<int>()};
          s.actions = e.at("actions").get<std::vector<int>>();
          s.episode_return = e.at("episode_return").get<double>();
          c.reset[j] = e.at("reset").get<bool>() ? 1 : 0;
          s.episode_rng = Random(e.at("episode_rng").get<std::uint64_t>());
          s.action_rng = Random(e.at("action_rng").get<std::uint64_t>());
        }
      }
    } catch (const nlohmann::json::exception& e) {
      fail(std::string("malformed checkpoint header: ") + e.what());
    }
    // Rebuild this rank's environments by replaying their actions (all deterministic).
    for_my_chunks([&](Chunk& c) {
      for (EnvSlot& s : c.slots) {
        s.env->reset(s.start);
        for (const int a : s.actions) s.env->step(a);
      }
    });
    log("resumed from " + source + " at update " + std::to_string(model_.updates), false);
  }

  size_t grad_size() const { return static_cast<size_t>(optimizer_.first_moment().size()); }

  const PlannerConfig& config_;
  const A2cConfig& a_;
  plan::NetworkShape shape_;
  std::shared_ptr<const detect::DetectorModel> detector_;
  EpisodeSampler sampler_;
  PlannerTrainingOptions options_;
  Optimizer optimizer_;
  plan::PlannerModel model_;
  std::vector<Chunk> chunks_;  // all chunks; only [first_chunk_, last_chunk_) have environments
  int first_chunk_ = 0, last_chunk_ = 0;
  std::vector<float> grad_;
  std::deque<EpisodeStat> recent_;
  std::vector<CurvePoint> curves_;
  double elapsed_before_ = 0.0, optimizer_seconds_ = 0.0;
  double update_seconds_ = 0.0, validation_seconds_ = 0.0;  // wall time, this process
  ValidationCache validation_cache_;  // the validation's workers, kept between curve points
};

}  // namespace

plan::PlannerModel train_planner_a2c(const PlannerConfig& config, std::shared_ptr<const detect::DetectorModel> detector,
                               const std::vector<benchmark::Sample>& train, const std::vector<benchmark::Sample>& val,
                               const plan::PlannerModel* init, const PlannerTrainingOptions& options) {
  plan::PlannerModel start =
      init != nullptr ? *init : initial_planner_model(config, options.detector_model_hash, train, detector);
  if (config.stop_action && !start.stop_action && start.shape.actions == 8) start = with_stop_action(start);
  if (!(start.shape == config.shape())) {
    throw InputError("--init: the model's network shape differs from the config's (encoder, hidden, sizes or stop action)");
  }
  A2c a2c(config, std::move(detector), train, options);
  return a2c.run(start, val);
}

}  // namespace aos::train
