// Imitation pretraining of the planner (docs/planner.md, "Pretraining"): behaviour cloning
// of the A* oracle walking to the Ipopt viewpoints, then DAgger. The expert reads ground
// truth (it is the teacher); the student sees only its observation features.
//
// Under mpirun (docs/scaling.md) the expert trajectories and DAgger roll-outs are dealt out
// to the ranks and gathered by all; each batch's chunks are shared in contiguous blocks
// and their gradients summed in chunk order (dist::ordered_sum), so every rank takes the
// step one process would. Rank 0 validates and writes.

#include <chrono>
#include <cmath>
#include <cstdio>
#include <functional>

#include "src/benchmark/oracle_teacher.h"
#include "src/common/byte_buffer.h"
#include "src/common/distributed.h"
#include "src/common/error.h"
#include "train/optimizer.h"
#include "src/common/fnv1a.h"
#include "src/common/item_journal.h"
#include "src/common/stop_signal.h"
#include "src/common/stopwatch.h"
#include "train/journaled_items.h"
#include "train/parallel.h"
#include "src/plan/image_observation.h"
#include "src/plan/planner_policy.h"
#include "train/planner_training.h"
#include "train/search_environment.h"

namespace aos::train {

namespace {

using Clock = std::chrono::steady_clock;

/// One labelled trajectory: the features the student saw and the expert's action at each
/// step (-1: no label, e.g. at a goal).
struct Sequence {
  int target = 0;
  std::vector<float> features;        // steps x the encoder's feature count (fixed features)
  std::vector<std::uint8_t> pixels;   // the same, a byte a value, for the CNN's images (exact)
  std::vector<int> labels;
  int length() const { return static_cast<int>(labels.size()); }

  /// Step s's observation (F values) into out.
  void observation(int s, int F, float* out) const {
    const size_t at = static_cast<size_t>(s) * static_cast<size_t>(F);
    if (pixels.empty()) {
      std::copy_n(features.data() + at, F, out);
    } else {
      for (int i = 0; i < F; ++i) out[i] = plan::image_byte_value(pixels[at + static_cast<size_t>(i)]);
    }
  }
};

// An image (an image encoder's observation) is kept a byte a value: 12 KB a step instead
// of 48, for the ~100k steps of a full pretraining.
void append_step(Sequence& q, const Eigen::Map<const Eigen::VectorXf>& x, int label, bool image) {
  if (image) {
    for (Eigen::Index i = 0; i < x.size(); ++i) q.pixels.push_back(plan::image_value_byte(x[i]));
  } else {
    q.features.insert(q.features.end(), x.data(), x.data() + x.size());
  }
  q.labels.push_back(label);
}

/// The expert's own trajectory from the sample's start (its stored oracle actions).
Sequence expert_sequence(SearchEnvironment& env, const benchmark::Sample& s) {
  env.reset(EpisodeStart{s.scene_spec(), s.start});
  Sequence q;
  q.target = env.target_input();
  const bool image = plan::is_image_encoder(env.encoder_version());
  for (const sim::Action a : s.oracle_actions) {
    append_step(q, env.features(), static_cast<int>(a), image);
    env.step(static_cast<int>(a));
  }
  return q;
}

std::string sequence_bytes(const Sequence& q, bool success = false) {
  ByteWriter w;
  w.put(q.target), w.put(success);
  w.put_vector(q.features), w.put_vector(q.pixels), w.put_vector(q.labels);
  return w.take();
}

Sequence sequence_from_bytes(const std::string& bytes, bool* success = nullptr) {
  ByteReader r(bytes);
  Sequence q;
  q.target = r.get<int>();
  const bool ok = r.get<bool>();
  if (success) *success = ok;
  q.features = r.get_vector<float>(), q.pixels = r.get_vector<std::uint8_t>(), q.labels = r.get_vector<int>();
  return q;
}

/// Fits the policy head (and everything under it) to the labels by cross-entropy, through
/// the LSTM over whole sequences.
class SequenceFitter {
 public:
  SequenceFitter(const plan::NetworkShape& shape, int batch, int chunks) : shape_(shape), batch_(batch), chunks_(chunks) {
    AOS_DEMAND(batch % chunks == 0);
  }

  struct Result {
    double loss = 0.0, accuracy = 0.0;
    std::int64_t steps = 0;
  };

  Result fit(std::vector<float>& params, Optimizer& optimizer, const std::vector<Sequence>& data, int epochs,
             std::uint64_t seed, int threads, const std::function<void(const std::string&, bool)>& log) {
    int longest = 1;
    for (const Sequence& q : data) longest = std::max(longest, q.length());
    longest = std::min(longest, shape_.max_steps);
    const int per_chunk = batch_ / chunks_;
    if (nets_.empty() || nets_.front()->max_steps() < longest) {
      nets_.clear();
      for (int c = 0; c < chunks_; ++c) nets_.push_back(std::make_unique<plan::PlannerNetwork<float>>(shape_, per_chunk, longest));
    }
    if (chunks_ < dist::ranks()) {
      throw InputError("pretraining: a batch of " + std::to_string(chunks_) + " chunks cannot be shared by " +
                       std::to_string(dist::ranks()) + " ranks (raise a2c.chunks)");
    }
    // Plain ints, not a structured binding: the lambda below captures them (clang 14 cannot).
    const std::pair<int, int> chunk_block = dist::my_block(chunks_);
    const int first = chunk_block.first, last = chunk_block.second;
    grads_.assign(static_cast<size_t>(chunks_), std::vector<float>(params.size(), 0.0f));
    sum_.assign(params.size(), 0.0f);
    dlogits_.assign(static_cast<size_t>(chunks_), std::vector<Eigen::MatrixXf>(longest, Eigen::MatrixXf(shape_.actions, per_chunk)));
    dvalues_.assign(static_cast<size_t>(chunks_), std::vector<Eigen::MatrixXf>(longest, Eigen::MatrixXf::Zero(1, per_chunk)));
    std::vector<double> loss(static_cast<size_t>(chunks_)), correct(static_cast<size_t>(chunks_));
    std::vector<int> order(data.size());
    Random rng(seed);
    Result result;
    const Clock::time_point start = Clock::now();
    Clock::time_point last_log = start;
    const int batches = static_cast<int>((data.size() + static_cast<size_t>(batch_) - 1) / static_cast<size_t>(batch_));
    for (int epoch = 0; epoch < epochs; ++epoch) {
      for (size_t i = 0; i < order.size(); ++i) order[i] = static_cast<int>(i);
      for (size_t i = order.size(); i > 1; --i) std::swap(order[i - 1], order[static_cast<size_t>(rng.index(static_cast<int>(i)))]);
      double epoch_loss = 0.0, epoch_correct = 0.0, epoch_labels = 0.0;
      for (int b = 0; b < batches; ++b) {
        double labels = 0.0;
        for (int k = 0; k < batch_; ++k) {
          const size_t i = static_cast<size_t>(b) * batch_ + k;
          if (i >= order.size()) break;
          for (const int l : data[static_cast<size_t>(order[i])].labels) labels += l >= 0 ? 1.0 : 0.0;
        }
        if (labels == 0.0) continue;
        // A stop ends the fit (the caller's checkpoint and journal hold the round's data).
        if (stop_requested()) {
          throw StopRequested("stopped by a signal during a fit; the run's checkpoint and journal (beside the model) "
                              "hold what was done: continue with --resume");
        }
        parallel_for(last - first, threads, [&](int k, int) {
          const int c = first + k;
          loss[c] = correct[c] = 0.0;
          run_chunk(params, data, order, b * batch_ + c * per_chunk, c, 1.0f / static_cast<float>(labels), loss[c],
                    correct[c]);
        });
        std::vector<const float*> parts;
        for (int c = first; c < last; ++c) parts.push_back(grads_[static_cast<size_t>(c)].data());
        dist::ordered_sum(parts, chunks_, sum_);  // 0 + g_0 + g_1 + ... in chunk order
        share_chunk_stats(loss, correct, first, last);
        optimizer.step(params.data(), sum_.data());
        ++result.steps;
        for (int c = 0; c < chunks_; ++c) epoch_loss += loss[c], epoch_correct += correct[c];
        epoch_labels += labels;
        if (log && seconds_since(last_log) >= 2.0) {
          last_log = Clock::now();
          char line[200];
          std::snprintf(line, sizeof line, "  epoch %d/%d  batch %d/%d  loss %.4f  accuracy %.1f%%", epoch + 1, epochs,
                        b + 1, batches, epoch_loss / epoch_labels, 100.0 * epoch_correct / epoch_labels);
          log(line, true);
        }
      }
      result.loss = epoch_loss / std::max(1.0, epoch_labels);
      result.accuracy = 100.0 * epoch_correct / std::max(1.0, epoch_labels);
      if (log) {
        char line[200];
        std::snprintf(line, sizeof line, "  epoch %d/%d: loss %.4f, accuracy %.1f%% (%.0f s)", epoch + 1, epochs,
                      result.loss, result.accuracy, seconds_since(start));
        log(line, false);
      }
    }
    return result;
  }

 private:
  // Every chunk's loss and hit count on every rank (they are summed in chunk order).
  static void share_chunk_stats(std::vector<double>& loss, std::vector<double>& correct, int first, int last) {
    if (dist::ranks() == 1) return;
    ByteWriter w;
    for (int c = first; c < last; ++c) w.put(loss[static_cast<size_t>(c)]), w.put(correct[static_cast<size_t>(c)]);
    const std::vector<std::string> all = dist::all_gather(w.take());
    for (int r = 0; r < dist::ranks(); ++r) {
      ByteReader reader(all[static_cast<size_t>(r)]);
      const auto [f, l] = dist::block(static_cast<int>(loss.size()), r, dist::ranks());
      for (int c = f; c < l; ++c) loss[static_cast<size_t>(c)] = reader.get<double>(), correct[static_cast<size_t>(c)] = reader.get<double>();
    }
  }

  void run_chunk(const std::vector<float>& params, const std::vector<Sequence>& data, const std::vector<int>& order,
                 int first, int c, float scale, double& loss, double& correct) {
    plan::PlannerNetwork<float>& net = *nets_[static_cast<size_t>(c)];
    const int B = net.batch(), F = shape_.features, A = shape_.actions;
    std::vector<const Sequence*> cols(static_cast<size_t>(B), nullptr);
    int steps = 1;
    for (int j = 0; j < B; ++j) {
      const size_t i = static_cast<size_t>(first + j);
      if (i < order.size()) {
        cols[static_cast<size_t>(j)] = &data[static_cast<size_t>(order[i])];
        steps = std::max(steps, std::min(cols[static_cast<size_t>(j)]->length(), net.max_steps()));
      }
    }
    Eigen::MatrixXf x(F, B);
    std::vector<int> target(static_cast<size_t>(B), 0), time(static_cast<size_t>(B));
    std::vector<std::uint8_t> reset(static_cast<size_t>(B));
    Eigen::VectorXf p(A);
    const float* w = params.data();
    net.begin_segment_zero();
    for (int s = 0; s < steps; ++s) {
      for (int j = 0; j < B; ++j) {
        const Sequence* q = cols[static_cast<size_t>(j)];
        if (q != nullptr && s < q->length()) {
          q->observation(s, F, x.col(j).data());
        } else {
          x.col(j).setZero();
        }
        target[static_cast<size_t>(j)] = q != nullptr ? q->target : 0;
        time[static_cast<size_t>(j)] = s;
        reset[static_cast<size_t>(j)] = s == 0 ? 1 : 0;
      }
      net.forward_step(w, s, x, target.data(), time.data(), reset.data());
      Eigen::MatrixXf& d = dlogits_[static_cast<size_t>(c)][static_cast<size_t>(s)];
      d.setZero();
      for (int j = 0; j < B; ++j) {
        const Sequence* q = cols[static_cast<size_t>(j)];
        if (q == nullptr || s >= q->length() || q->labels[static_cast<size_t>(s)] < 0) continue;
        const int label = q->labels[static_cast<size_t>(s)];
        const auto z = net.logits(s).col(j);
        const float m = z.maxCoeff();
        p = (z.array() - m).exp();
        const float sum = p.sum();
        p /= sum;
        loss -= std::log(std::max(p[label], 1e-30f));
        Eigen::Index best = 0;
        z.maxCoeff(&best);
        correct += best == label ? 1.0 : 0.0;
        d.col(j) = scale * p;
        d(label, j) -= scale;
      }
    }
    std::vector<float>& g = grads_[static_cast<size_t>(c)];
    std::fill(g.begin(), g.end(), 0.0f);
    net.backward(w, g.data(), steps, dlogits_[static_cast<size_t>(c)], dvalues_[static_cast<size_t>(c)]);
  }

  plan::NetworkShape shape_;
  int batch_, chunks_;
  std::vector<std::unique_ptr<plan::PlannerNetwork<float>>> nets_;
  std::vector<std::vector<float>> grads_;
  std::vector<float> sum_;
  std::vector<std::vector<Eigen::MatrixXf>> dlogits_, dvalues_;
};

struct RolloutResult {
  Sequence sequence;
  bool success = false;
};

/// DAgger: the student walks (sampling its policy) from the sample's start; the teacher
/// labels every visited pose with its next action.
RolloutResult dagger_rollout(SearchEnvironment& env, const benchmark::OracleTeacher& teacher,
                             const benchmark::Sample& s, const plan::PlannerModel& model, int max_steps, std::uint64_t seed) {
  env.reset(EpisodeStart{s.scene_spec(), s.start});
  plan::PlannerNetwork<float> net(model.shape, 1, 1);
  Eigen::MatrixXf h = Eigen::MatrixXf::Zero(model.shape.hidden, 1), c = h;
  Random rng(seed);
  RolloutResult r;
  r.sequence.target = env.target_input();
  const int target = r.sequence.target;
  for (int t = 0; t < max_steps; ++t) {
    const std::optional<std::vector<sim::Action>> expert = teacher.shortest(env.pose());
    const int label = expert && !expert->empty() ? static_cast<int>(expert->front()) : -1;
    append_step(r.sequence, env.features(), label, plan::is_image_encoder(env.encoder_version()));
    if (expert && expert->empty()) break;  // at a goal view
    const int time = std::min(t, model.shape.max_steps - 1);
    const std::uint8_t reset = 0;
    net.begin_segment(h, c);
    net.forward_step(model.parameters.data(), 0, env.features(), &target, &time, &reset);
    h = net.h(0);
    c = net.c(0);
    const int a = plan::choose_action(net.logits(0).data(), sim::kActionCount, rng.uniform(), false);
    const SearchStep st = env.step(a);
    if (st.done) {
      r.success = st.success;
      break;
    }
  }
  return r;
}

void save_pretrain_checkpoint(const std::filesystem::path& out, const plan::PlannerModel& model, const Optimizer& optimizer,
                              int completed_rounds, const std::vector<Sequence>& data,
                              const std::vector<CurvePoint>& curves) {
  plan::FloatArrayFile f;
  f.header = {{"kind", "pretrain"}, {"model", model.header()}, {"optimizer_steps", optimizer.steps()},
              {"completed_rounds", completed_rounds}};
  std::vector<float> features, labels, targets;
  std::vector<std::uint8_t> pixels;
  for (const Sequence& q : data) {
    features.insert(features.end(), q.features.begin(), q.features.end());
    pixels.insert(pixels.end(), q.pixels.begin(), q.pixels.end());
    for (const int l : q.labels) labels.push_back(static_cast<float>(l));
    targets.push_back(static_cast<float>(q.target));
    targets.push_back(static_cast<float>(q.length()));
  }
  f.header["curves"] = curves_json(curves);
  f.arrays.emplace_back("parameters", model.parameters);
  f.arrays.emplace_back("optimizer_m", optimizer.first_moment());
  f.arrays.emplace_back("optimizer_v", optimizer.second_moment());
  f.arrays.emplace_back("sequence_features", std::move(features));
  if (!pixels.empty()) {  // the CNN's images (only their files carry these)
    f.header["sequence_pixel_bytes"] = pixels.size();
    f.arrays.emplace_back("sequence_pixels", plan::pack_bytes(pixels));
  }
  f.arrays.emplace_back("sequence_labels", std::move(labels));
  f.arrays.emplace_back("sequence_target_length", std::move(targets));
  plan::write_float_array_file(checkpoint_path(out), "AOSPCKP1", f);
}

}  // namespace

plan::PlannerModel pretrain_planner(const PlannerConfig& config, const benchmark::BenchmarkConfig& benchmark,
                              std::shared_ptr<const detect::DetectorModel> detector,
                              const std::vector<benchmark::Sample>& train, const std::vector<benchmark::Sample>& val,
                              const plan::PlannerModel* init, const PlannerTrainingOptions& options) {
  if (config.stop_action) {
    throw InputError("--pretrain: the expert has no stop action; pretrain with stop_action: false");
  }
  auto log = [&](const std::string& line, bool progress) {
    if (options.log && dist::is_root()) options.log(line, progress);
  };
  const PretrainConfig& pc = config.pretrain;
  plan::PlannerModel model =
      init != nullptr ? *init : initial_planner_model(config, options.detector_model_hash, train, detector);
  const auto target_images = model.shape.target_images
                                 ? std::make_shared<const std::vector<plan::TargetImage>>(model.target_images)
                                 : nullptr;
  if (!(model.shape == config.shape())) throw InputError("--init: the model's network shape differs from the config's");
  model.config_hash = benchmark::hash_hex(config.canonical());
  model.detector_model_hash = options.detector_model_hash;
  Optimizer optimizer(pc.optimizer, static_cast<int>(model.parameters.size()));
  std::vector<Sequence> data;
  std::vector<CurvePoint> curves;
  int completed_rounds = -1;  // -1: nothing; 0: BC done; r: DAgger round r done
  const Clock::time_point start = Clock::now();
  double elapsed_before = 0.0;

  // The checkpoint after each stage holds the data and the weights; the journal holds the
  // expert's sequences and the roll-outs of the stage in progress, each as it is done.
  std::unique_ptr<ItemJournal> journal;
  if (dist::is_root()) {
    std::error_code ignored;
    const bool have_checkpoint = std::filesystem::exists(checkpoint_path(options.out), ignored);
    const bool have_journal = std::filesystem::exists(journal_path(options.out), ignored);
    if (options.resume && !have_checkpoint && !have_journal) {
      throw InputError(checkpoint_path(options.out).string() +
                       ": no checkpoint to resume from (run without --resume to start afresh)");
    }
    Fnv1a64 init_hash;
    init_hash.bytes(model.parameters.data(), model.parameters.size() * sizeof(float));
    char init_hex[17];
    std::snprintf(init_hex, sizeof init_hex, "%016llx", static_cast<unsigned long long>(init_hash.digest()));
    journal = std::make_unique<ItemJournal>(
        journal_path(options.out),
        "planner imitation: config " + model.config_hash + ", detector " + model.detector_model_hash + ", start " + init_hex,
        options.resume && have_journal);
  }
  const bool resume_checkpoint =
      options.resume && (dist::ranks() > 1 || std::filesystem::exists(checkpoint_path(options.out)));
  if (resume_checkpoint) {
    const std::filesystem::path path = checkpoint_path(options.out);
    const plan::FloatArrayFile f = plan::read_float_array_file(path, "AOSPCKP1");
    const std::string source = path.string();
    try {
      if (f.header.at("kind") != "pretrain") throw InputError(source + ": not a pretraining checkpoint");
      const plan::PlannerModel saved = plan::PlannerModel::from_header(f.header.at("model"), source);
      if (saved.config_hash != model.config_hash) {
        throw InputError(source + ": was written with config hash " + saved.config_hash + ", the config now hashes to " +
                         model.config_hash);
      }
      model.pretrain_steps = saved.pretrain_steps;
      model.stage = saved.stage;
      model.parameters = f.array("parameters", source);
      optimizer.first_moment() = f.array("optimizer_m", source);
      optimizer.second_moment() = f.array("optimizer_v", source);
      if (model.parameters.size() != optimizer.first_moment().size() ||
          optimizer.first_moment().size() != optimizer.second_moment().size()) {
        throw InputError(source + ": parameter and optimizer sizes disagree");
      }
      optimizer.set_steps(f.header.at("optimizer_steps").get<std::int64_t>());
      completed_rounds = f.header.at("completed_rounds").get<int>();
      const int feature_count = model.shape.features;
      const bool image = plan::is_image_encoder(model.encoder_version);
      const std::vector<float>& features = f.array("sequence_features", source);
      const std::vector<float>& labels = f.array("sequence_labels", source);
      const std::vector<float>& tl = f.array("sequence_target_length", source);
      std::vector<std::uint8_t> pixels;
      if (image) {
        pixels = plan::unpack_bytes(f.array("sequence_pixels", source), f.header.at("sequence_pixel_bytes").get<size_t>(),
                                    source, "sequence_pixels");
      }
      const size_t stored = image ? pixels.size() : features.size();
      size_t fo = 0, lo = 0;
      for (size_t i = 0; i + 1 < tl.size(); i += 2) {
        Sequence q;
        q.target = static_cast<int>(tl[i]);
        const size_t n = static_cast<size_t>(tl[i + 1]);
        if (lo + n > labels.size() || fo + n * static_cast<size_t>(feature_count) > stored) {
          throw InputError(source + ": sequence arrays are inconsistent");
        }
        const auto begin = static_cast<long>(fo), end = static_cast<long>(fo + n * static_cast<size_t>(feature_count));
        if (image) {
          q.pixels.assign(pixels.begin() + begin, pixels.begin() + end);
        } else {
          q.features.assign(features.begin() + begin, features.begin() + end);
        }
        for (size_t k = 0; k < n; ++k) q.labels.push_back(static_cast<int>(labels[lo + k]));
        fo += n * static_cast<size_t>(feature_count);
        lo += n;
        data.push_back(std::move(q));
      }
      curves = curves_from_json(f.header.at("curves"));
      if (!curves.empty()) elapsed_before = curves.back().seconds;
    } catch (const nlohmann::json::exception& e) {
      throw InputError(source + ": malformed checkpoint header: " + e.what());
    }
    log("resumed pretraining from " + source + " after " +
            (completed_rounds <= 0 ? std::string("behaviour cloning") : "DAgger round " + std::to_string(completed_rounds)),
        false);
  }

  const int fit_chunks = std::min(config.a2c.chunks, pc.batch);
  if (pc.batch % fit_chunks != 0) {  // before the fitter, which demands it
    throw InputError("pretrain.batch must be a multiple of a2c.chunks (" + std::to_string(config.a2c.chunks) + ")");
  }
  SequenceFitter fitter(model.shape, pc.batch, fit_chunks);
  const std::vector<benchmark::Sample> val_subset = validation_subset(val, config.a2c.val_episodes);
  auto checkpoint = [&](const std::string& stage, int rounds, double success_rate, double loss, double accuracy) {
    model.stage = stage;
    CurvePoint p;
    p.stage = stage;
    p.updates = model.pretrain_steps;
    p.seconds = elapsed_before + seconds_since(start);
    p.mean_return = loss;        // imitation points: cross-entropy here...
    p.mean_length = accuracy;    // ...and training accuracy (%) here (docs/formats.md)
    p.success_rate = success_rate;
    if (!dist::is_root()) return;  // rank 0 validates and writes
    p.val_recall = val_subset.empty() ? -1.0 : validation_recall(model, detector, val_subset, options.threads);
    curves.push_back(p);
    save_pretrain_checkpoint(options.out, model, optimizer, rounds, data, curves);
    // The model only when the last stage is done: a file under its final name is a finished
    // run's (the stages between are the checkpoint's; --export-checkpoint writes one).
    if (rounds == pc.dagger_rounds) plan::save_planner_model(options.out, model);
    write_curves(options.out, curves);
    char line[240];
    std::snprintf(line, sizeof line, "%s: %zu sequences, loss %.4f, accuracy %.1f%%, val R@30 %.2f%% (%.0f s)",
                  stage.c_str(), data.size(), loss, accuracy, p.val_recall, p.seconds);
    log(line, false);
  };

  if (completed_rounds < 0) {
    // Behaviour cloning on the expert's own trajectories.
    log("expert trajectories from " + std::to_string(train.size()) + " train starts", false);
    std::vector<std::unique_ptr<SearchEnvironment>> envs(static_cast<size_t>(std::max(1, options.threads)));
    const std::vector<std::string> expert = journaled_items(
        static_cast<int>(train.size()), options.threads, journal.get(), 0,
        [&](int i, int w) {
          auto& env = envs[static_cast<size_t>(w)];
          if (!env) {
            env = std::make_unique<SearchEnvironment>(detector, config.reward, false, config.encoder);
            env->set_target_images(target_images);
          }
          return sequence_bytes(expert_sequence(*env, train[static_cast<size_t>(i)]));
        },
        [&](int done, int total) { log("  expert " + std::to_string(done) + "/" + std::to_string(total), true); });
    for (const std::string& bytes : expert) {
      Sequence q = sequence_from_bytes(bytes);
      if (q.length() > 0) data.push_back(std::move(q));
    }
    const auto r = fitter.fit(model.parameters, optimizer, data, pc.bc_epochs, mix_seed(config.seed, 0xBC), options.threads, log);
    model.pretrain_steps += r.steps;
    completed_rounds = 0;
    checkpoint("bc", 0, -1.0, r.loss, r.accuracy);
  }

  for (int round = completed_rounds + 1; round <= pc.dagger_rounds; ++round) {
    // Roll the student out from category-balanced train starts; the teacher labels.
    std::vector<std::vector<int>> by_category(6);
    for (size_t i = 0; i < train.size(); ++i) by_category[static_cast<size_t>(detect::class_index(train[i].target))].push_back(static_cast<int>(i));
    std::vector<int> picks(static_cast<size_t>(pc.dagger_episodes));
    Random pick_rng(mix_seed(config.seed, 0xDA6 + static_cast<std::uint64_t>(round)));
    for (size_t i = 0; i < picks.size(); ++i) {
      const std::vector<int>& pool = by_category[i % 6];
      if (pool.empty()) throw InputError("training samples: a category has no sample (the planner trains on all six)");
      picks[i] = pool[static_cast<size_t>(pick_rng.index(static_cast<int>(pool.size())))];
    }
    const benchmark::BenchmarkConfig& bench = benchmark;
    std::vector<std::unique_ptr<SearchEnvironment>> envs(static_cast<size_t>(std::max(1, options.threads)));
    const plan::PlannerModel snapshot = model;
    const std::vector<std::string> rollouts = journaled_items(
        static_cast<int>(picks.size()), options.threads, journal.get(), static_cast<std::uint32_t>(round),
        [&](int i, int w) {
          auto& env = envs[static_cast<size_t>(w)];
          if (!env) {
            env = std::make_unique<SearchEnvironment>(detector, config.reward, false, config.encoder);
            env->set_target_images(target_images);
          }
          const benchmark::Sample& s = train[static_cast<size_t>(picks[static_cast<size_t>(i)])];
          const benchmark::OracleTeacher teacher(bench, s, 60);
          const RolloutResult r =
              dagger_rollout(*env, teacher, s, snapshot, pc.rollout_max_steps,
                             mix_seed(config.seed, (static_cast<std::uint64_t>(round) << 32) + static_cast<std::uint64_t>(i)));
          return sequence_bytes(r.sequence, r.success);
        },
        [&](int done, int total) {
          log("  DAgger round " + std::to_string(round) + ": roll-out " + std::to_string(done) + "/" + std::to_string(total),
              true);
        });
    double successes = 0;
    for (const std::string& bytes : rollouts) {
      bool success = false;
      Sequence q = sequence_from_bytes(bytes, &success);
      successes += success ? 1.0 : 0.0;
      if (q.length() > 0) data.push_back(std::move(q));
    }
    const double success_rate = 100.0 * successes / std::max<double>(1.0, static_cast<double>(rollouts.size()));
    log("  DAgger round " + std::to_string(round) + ": student success " + std::to_string(success_rate) + "%", false);
    const auto r = fitter.fit(model.parameters, optimizer, data, pc.dagger_epochs,
                              mix_seed(config.seed, 0xDA60 + static_cast<std::uint64_t>(round)), options.threads, log);
    model.pretrain_steps += r.steps;
    checkpoint("dagger", round, success_rate, r.loss, r.accuracy);
  }
  if (journal) {  // the run is complete: its checkpoint holds everything
    log(journal->summary(), false);
    journal.reset();
    std::filesystem::remove(journal_path(options.out));
  }
  return model;
}

}  // namespace aos::train
