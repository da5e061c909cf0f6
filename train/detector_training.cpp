#include "train/detector_training.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <map>
#include <memory>
#include <optional>

#include <nlohmann/json.hpp>

#include "geometry/box_iou.h"
#include "src/benchmark/benchmark_config.h"
#include "src/benchmark/episode_log.h"
#include "src/common/byte_buffer.h"
#include "src/common/distributed.h"
#include "src/common/error.h"
#include "src/common/random.h"
#include "src/common/stop_signal.h"
#include "src/common/text_file.h"
#include "src/detect/detector.h"
#include "src/sim/env.h"
#include "src/sim/target_view.h"
#include "train/fit_common.h"
#include "train/journaled_items.h"
#include "train/parallel.h"

namespace aos::train {

namespace {

using detect::kClassCount;
using detect::kOtherClass;
using detect::kRegionFeatureCount;

// --- Views ---------------------------------------------------------------------------

std::vector<sim::AgentPose> oracle_path(const benchmark::Sample& s, const geometry::FreeSpace& free_space) {
  std::vector<sim::AgentPose> path = {s.start};
  for (const sim::Action a : s.oracle_actions) path.push_back(sim::apply_action(path.back(), a, free_space).pose);
  return path;
}

sim::AgentPose random_walk(sim::AgentPose pose, int steps, const geometry::FreeSpace& free_space, Random& rng) {
  for (int k = 0; k < steps; ++k) {
    pose = sim::apply_action(pose, static_cast<sim::Action>(rng.index(sim::kActionCount)), free_space).pose;
  }
  return pose;
}

// `count` uniform free poses, any yaw, horizon 0/30/60 (a pose is skipped after 200 misses).
void add_random_free(const sim::Scene& scene, const geometry::FreeSpace& free_space, int count, Random& rng,
                     std::vector<sim::AgentPose>& poses) {
  const Eigen::AlignedBox2d plan = geometry::polygon_bounds(scene.room.floor);
  for (int k = 0; k < count; ++k) {
    for (int attempt = 0; attempt < 200; ++attempt) {
      sim::AgentPose p;
      p.x = rng.uniform(plan.min().x(), plan.max().x());
      p.z = rng.uniform(plan.min().y(), plan.max().y());
      p.yaw_deg = rng.uniform(0.0, 360.0);
      const double h = rng.uniform();
      p.horizon_deg = h < 0.4 ? 0 : h < 0.8 ? 30 : 60;
      if (free_space.is_free({p.x, p.z})) {
        poses.push_back(p);
        break;
      }
    }
  }
}

std::vector<sim::AgentPose> training_views(const benchmark::Sample& s, const sim::Scene& scene,
                                           const geometry::FreeSpace& free_space, const ViewConfig& v, Random& rng) {
  std::vector<sim::AgentPose> poses;
  if (v.start) poses.push_back(s.start);
  const std::vector<sim::AgentPose> path = oracle_path(s, free_space);
  for (int k = 0; k < v.oracle_path; ++k) {
    // Evenly spread, the last one the final pose.
    const size_t i = static_cast<size_t>(std::llround((k + 1.0) / v.oracle_path * (path.size() - 1)));
    poses.push_back(path[std::min(i, path.size() - 1)]);
  }
  for (int k = 0; k < v.viewpoint; ++k) poses.push_back(random_walk(path.back(), 1 + rng.index(2), free_space, rng));
  for (int k = 0; k < v.random_walk; ++k) poses.push_back(random_walk(s.start, v.random_walk_steps, free_space, rng));
  add_random_free(scene, free_space, v.random_free, rng, poses);
  return poses;
}

// Stage 4's extra views for the controller, from a generator of their own so that the
// detector's views (and everything fitted on them) do not depend on them.
std::vector<sim::AgentPose> controller_views(const benchmark::Sample& s, int index, const sim::Scene& scene,
                                             const geometry::FreeSpace& free_space, const DetectorFitConfig& config) {
  const ControllerViewConfig& v = config.controller_views;
  Random rng(mix_seed(mix_seed(config.seed, 0xC0417), static_cast<std::uint64_t>(index)));
  std::vector<sim::AgentPose> poses;
  for (int k = 0; k < v.random_walk; ++k) {
    poses.push_back(random_walk(s.start, 1 + rng.index(v.random_walk_max_steps), free_space, rng));
  }
  add_random_free(scene, free_space, v.random_free, rng, poses);
  return poses;
}

// The poses of a planner's search, step by step: the start, then each logged action
// replayed (a refused move leaves the pose, as in the simulator).
std::vector<sim::AgentPose> replayed_poses(const benchmark::Sample& s, const std::vector<sim::Action>& actions,
                                           const geometry::FreeSpace& free_space) {
  std::vector<sim::AgentPose> poses = {s.start};
  for (const sim::Action a : actions) poses.push_back(sim::apply_action(poses.back(), a, free_space).pose);
  return poses;
}

// `count` of a search's poses, evenly spread, the last (where it stopped) included.
void add_rollout_views(const std::vector<sim::AgentPose>& search, int count, std::vector<sim::AgentPose>& poses) {
  const size_t n = search.size();
  if (n <= static_cast<size_t>(count)) {
    poses.insert(poses.end(), search.begin(), search.end());
    return;
  }
  for (int k = 0; k < count; ++k) {
    poses.push_back(search[static_cast<size_t>(std::llround((k + 1.0) / count * (n - 1)))]);
  }
}

// A train sample's scene and views, and the generator that drew them: stage 1 goes on
// drawing from it, stage 4 renders the same views again.
struct SampleViews {
  std::shared_ptr<const sim::Scene> scene;
  std::vector<sim::AgentPose> poses;
  Random rng{0};
};

SampleViews sample_views(const benchmark::Sample& s, int index, const DetectorFitConfig& config, sim::Env& env) {
  SampleViews v;
  v.scene = std::make_shared<const sim::Scene>(sim::generate_scene(s.scene_spec()));
  env.reset(v.scene, s.start);
  v.rng = Random(mix_seed(config.seed, static_cast<std::uint64_t>(index)));
  v.poses = training_views(s, *v.scene, sim::EnvGroundTruth::free_space(env), config.views, v.rng);
  return v;
}

// --- Labels --------------------------------------------------------------------------

struct ProposalLabel {
  int label = kOtherClass;  ///< -1: left out (ambiguous).
  std::uint16_t instance = 0;
};

// Dominant instance, purity and coverage of every proposal.
std::vector<ProposalLabel> proposal_labels(const detect::ProposalGenerator& gen, std::span<const std::uint16_t> instance,
                                           const sim::Scene& scene, const LabelConfig& config,
                                           std::vector<int>& pixels) {
  std::vector<int> visible;
  for (const std::uint16_t id : instance) {
    if (id >= visible.size()) visible.resize(id + 1, 0);
    ++visible[id];
  }
  std::vector<ProposalLabel> labels(gen.proposals().size());
  std::vector<int> counts(visible.size(), 0);
  for (size_t k = 0; k < labels.size(); ++k) {
    gen.proposal_pixels(static_cast<int>(k), pixels);
    std::uint16_t best = 0;
    for (const int i : pixels) {
      const std::uint16_t id = instance[i];
      if (++counts[id] > counts[best] || best == 0) best = id;
    }
    const double purity = static_cast<double>(counts[best]) / std::max<size_t>(1, pixels.size());
    const double coverage = best > 0 ? static_cast<double>(counts[best]) / visible[best] : 0.0;
    for (const int i : pixels) counts[instance[i]] = 0;
    ProposalLabel& l = labels[k];
    l.instance = best;
    if (best == 0 || purity < config.min_purity) continue;  // other
    const int cls = detect::class_index(scene.object(best).category);
    if (cls == kOtherClass) continue;
    if (coverage >= config.min_coverage) l.label = cls;
    else if (coverage >= config.ignore_coverage) l.label = -1;
  }
  return labels;
}

// --- Stage 1 data ----------------------------------------------------------------------

struct BoxSample {
  int cls = 0;
  detect::RegionFrame frame;
  detect::BoxInputs inputs;
  geometry::OrientedBox truth;
};

struct SampleData {
  std::vector<detect::RegionFeatures> features;
  std::vector<int> labels;
  std::vector<BoxSample> boxes;
  int views = 0;
  /// LabelConfig::hard_negative_pool: "other" proposals beyond the random ones, and the
  /// view (0-based) of each, for the hard-negative round.
  std::vector<detect::RegionFeatures> pool;
  std::vector<int> pool_view;
};

SampleData collect_proposals(const benchmark::Sample& s, int index, const DetectorFitConfig& config, sim::Env& env,
                             detect::ProposalGenerator& gen) {
  SampleData out;
  SampleViews views = sample_views(s, index, config, env);
  const auto& scene = views.scene;
  Random& rng = views.rng;  // goes on to choose the negatives
  // The pool of candidate hard negatives, from a generator of its own so that the random
  // negatives are those of a fit without them.
  Random pool_rng(mix_seed(mix_seed(config.seed, 0x4A4D), static_cast<std::uint64_t>(index)));
  std::vector<int> pixels;
  std::vector<Eigen::Vector3f> points;
  for (const sim::AgentPose& pose : views.poses) {
    const sim::Observation o = env.reset(scene, pose);
    ++out.views;
    gen.run(o);
    const auto labels = proposal_labels(gen, sim::EnvGroundTruth::instance_image(env), *scene, config.labels, pixels);
    std::vector<int> negatives;
    for (size_t k = 0; k < labels.size(); ++k) {
      if (labels[k].label < 0) continue;
      if (labels[k].label == kOtherClass) {
        negatives.push_back(static_cast<int>(k));
        continue;
      }
      const auto f = detect::region_features(gen.proposals()[k].stats, gen.points().camera_W, o.width, o.height);
      out.features.push_back(f);
      out.labels.push_back(labels[k].label);
      BoxSample b;
      b.cls = labels[k].label;
      b.frame = detect::proposal_frame(gen, static_cast<int>(k), pixels, points, config.frame_base_trim);
      b.inputs = detect::box_inputs(b.frame, f);
      b.truth = scene->object(labels[k].instance).box;
      out.boxes.push_back(b);
    }
    // A seeded choice of negatives (partial Fisher-Yates).
    const int keep = std::min<int>(config.labels.negatives_per_view, static_cast<int>(negatives.size()));
    for (int q = 0; q < keep; ++q) {
      const int j = q + rng.index(static_cast<int>(negatives.size()) - q);
      std::swap(negatives[q], negatives[j]);
      const int k = negatives[q];
      out.features.push_back(detect::region_features(gen.proposals()[k].stats, gen.points().camera_W, o.width, o.height));
      out.labels.push_back(kOtherClass);
    }
    if (config.labels.hard_negatives_per_view > 0) {
      const int rest = static_cast<int>(negatives.size()) - keep;
      const int pooled = std::min(config.labels.hard_negative_pool, rest);
      for (int q = 0; q < pooled; ++q) {
        const int j = keep + q + pool_rng.index(rest - q);
        std::swap(negatives[keep + q], negatives[j]);
        const int k = negatives[keep + q];
        out.pool.push_back(detect::region_features(gen.proposals()[k].stats, gen.points().camera_W, o.width, o.height));
        out.pool_view.push_back(out.views - 1);
      }
    }
  }
  return out;
}

// The hard-negative round: each view's `per_view` pooled "other" proposals with the
// largest probability of a target class under the model's classifier, standardised as the
// model's features and appended to X and labels. Returns how many were added.
size_t add_hard_negatives(const std::vector<SampleData>& data, const detect::DetectorModel& model, int per_view,
                          Eigen::MatrixXd& X, std::vector<int>& labels) {
  Eigen::VectorXf x(kRegionFeatureCount), y(kClassCount), h;  // reused for every row
  auto standardise = [&](const detect::RegionFeatures& f) {
    for (int c = 0; c < kRegionFeatureCount; ++c) x(c) = (f[c] - model.feature_mean(c)) / model.feature_scale(c);
  };
  std::vector<const detect::RegionFeatures*> chosen;
  std::vector<std::pair<float, size_t>> scored;
  for (const SampleData& d : data) {
    for (size_t begin = 0; begin < d.pool.size();) {
      size_t end = begin;
      while (end < d.pool.size() && d.pool_view[end] == d.pool_view[begin]) ++end;
      scored.clear();
      for (size_t i = begin; i < end; ++i) {
        standardise(d.pool[i]);
        model.classifier.forward(x, y, h);
        y = (y.array() - y.maxCoeff()).exp();  // unnormalised softmax
        scored.push_back({1.0f - y(kOtherClass) / y.sum(), i});
      }
      // Most target-like first; ties by pool order, so the choice is deterministic.
      std::sort(scored.begin(), scored.end(), [](const auto& a, const auto& b) {
        return a.first != b.first ? a.first > b.first : a.second < b.second;
      });
      for (size_t q = 0; q < std::min<size_t>(per_view, scored.size()); ++q) chosen.push_back(&d.pool[scored[q].second]);
      begin = end;
    }
  }
  const Eigen::Index old_rows = X.rows();
  X.conservativeResize(old_rows + static_cast<Eigen::Index>(chosen.size()), Eigen::NoChange);
  for (size_t i = 0; i < chosen.size(); ++i) {
    standardise(*chosen[i]);
    X.row(old_rows + static_cast<Eigen::Index>(i)) = x.cast<double>().transpose();
  }
  labels.insert(labels.end(), chosen.size(), kOtherClass);
  return chosen.size();
}

std::string sample_data_bytes(const SampleData& d) {
  ByteWriter w;
  w.put_vector(d.features), w.put_vector(d.labels), w.put(d.views), w.put_vector(d.pool), w.put_vector(d.pool_view);
  w.put<std::uint64_t>(d.boxes.size());
  for (const BoxSample& b : d.boxes) w.put(b.cls), w.put_plain(b.frame), w.put_plain(b.inputs), w.put_plain(b.truth);
  return w.take();
}

SampleData sample_data_from_bytes(const std::string& bytes) {
  ByteReader r(bytes);
  SampleData d;
  d.features = r.get_vector<detect::RegionFeatures>(), d.labels = r.get_vector<int>(), d.views = r.get<int>();
  d.pool = r.get_vector<detect::RegionFeatures>(), d.pool_view = r.get_vector<int>();
  d.boxes.resize(r.get<std::uint64_t>());
  for (BoxSample& b : d.boxes) b.cls = r.get<int>(), r.get_plain(b.frame), r.get_plain(b.inputs), r.get_plain(b.truth);
  return d;
}

// Under mpirun (docs/scaling.md) the train samples' views are dealt out to the ranks and
// every rank gathers all results, so each fits the same model from the same rows (the fits
// are deterministic); rank 0 alone writes it.
template <class T>
std::vector<T> collect_shared(int n, int threads, const std::function<T(int, int)>& collect,
                              const std::function<std::string(const T&)>& to_bytes,
                              const std::function<T(const std::string&)>& from_bytes,
                              const std::function<void(int, int)>& progress) {
  if (dist::ranks() == 1) {
    std::vector<T> out(static_cast<size_t>(n));
    parallel_for(n, threads, [&](int i, int w) { out[static_cast<size_t>(i)] = collect(i, w); }, progress);
    return out;
  }
  std::vector<int> mine;
  for (int i = 0; i < n; ++i) {
    if (dist::is_mine_strided(i)) mine.push_back(i);
  }
  std::vector<std::string> bytes(mine.size());
  parallel_for(
      static_cast<int>(mine.size()), threads,
      [&](int k, int w) { bytes[static_cast<size_t>(k)] = to_bytes(collect(mine[static_cast<size_t>(k)], w)); }, progress);
  std::vector<T> out;
  out.reserve(static_cast<size_t>(n));
  for (const std::string& b : dist::all_gather_strided(bytes, n)) out.push_back(from_bytes(b));
  return out;
}

// --- The journal's items (docs/reliability.md, "Checkpoints") ------------------------
// Phases: 1 stage 1's sample data, 2 the classifier fits (0 before the hard negatives,
// 1 after), 3 the box heads (by class), 4 stage 4's detections. Each fit is a pure
// function of the data before it, so a fit read back is the fit a resumed run would make.
enum JournalPhase : std::uint32_t { kViewsPhase = 1, kClassifierPhase = 2, kBoxHeadPhase = 3, kDetectionsPhase = 4 };

template <class M>
void put_matrix(ByteWriter& w, const M& m) {
  w.put<std::int64_t>(m.rows()), w.put<std::int64_t>(m.cols());
  w.put_vector(std::vector<typename M::Scalar>(m.data(), m.data() + m.size()));
}

template <class M>
M get_matrix(ByteReader& r) {
  const auto rows = r.get<std::int64_t>(), cols = r.get<std::int64_t>();
  const auto values = r.get_vector<typename M::Scalar>();
  if (rows < 0 || cols < 0 || static_cast<std::int64_t>(values.size()) != rows * cols) {
    throw std::runtime_error("a matrix of the wrong size");
  }
  return Eigen::Map<const M>(values.data(), rows, cols);
}

void put_summary(ByteWriter& w, const solvers::FitSummary& f) {
  w.put(f.iterations), w.put(f.initial_cost), w.put(f.final_cost), w.put(f.usable);
  w.put_string(f.termination), w.put_string(f.message);
}

solvers::FitSummary get_summary(ByteReader& r) {
  solvers::FitSummary f;
  f.iterations = r.get<int>(), f.initial_cost = r.get<double>(), f.final_cost = r.get<double>(), f.usable = r.get<bool>();
  f.termination = r.get_string(), f.message = r.get_string();
  return f;
}

// The journal's item, or make() journaled; `read` decodes an item (a bad one is the
// journal's fault: InputError naming it).
template <class T>
T journaled(ItemJournal* journal, std::uint32_t phase, std::uint32_t index, const std::function<T()>& make,
            const std::function<std::string(const T&)>& to_bytes, const std::function<T(const std::string&)>& read) {
  if (journal != nullptr) {
    if (const std::string* item = journal->find(phase, index)) {
      try {
        return read(*item);
      } catch (const std::runtime_error& e) {
        throw InputError(journal->path().string() + ": item " + std::to_string(phase) + "/" + std::to_string(index) +
                         " cannot be read: " + e.what());
      }
    }
  }
  T value = make();
  if (journal != nullptr && dist::is_root()) journal->add(phase, index, to_bytes(value));
  return value;
}

// Stage 1's or 4's items through the journal: made (and journaled) unless it holds them.
template <class T>
std::vector<T> journaled_collection(ItemJournal* journal, std::uint32_t phase, int n, int threads,
                                    const std::function<T(int, int)>& collect,
                                    const std::function<std::string(const T&)>& to_bytes,
                                    const std::function<T(const std::string&)>& from_bytes,
                                    const std::function<void(int, int)>& progress) {
  if (journal == nullptr && dist::ranks() == 1) return collect_shared<T>(n, threads, collect, to_bytes, from_bytes, progress);
  const std::vector<std::string> bytes =
      journaled_items(n, threads, journal, phase, [&](int i, int w) { return to_bytes(collect(i, w)); }, progress);
  std::vector<T> out;
  out.reserve(bytes.size());
  for (const std::string& b : bytes) out.push_back(from_bytes(b));
  return out;
}

// --- Stage 4 data ----------------------------------------------------------------------

struct ControllerSample {
  Eigen::Matrix<float, detect::kControllerInputCount, 1> inputs;
  double iou = 0.0;
  bool extra = false;  ///< From the controller's own views (ControllerViewConfig).
};

// `rollout`: the logged actions of a planner's search of this sample (null: none).
std::vector<ControllerSample> collect_detections(const benchmark::Sample& s, int index, const DetectorFitConfig& config,
                                                 const std::vector<sim::Action>* rollout, sim::Env& env,
                                                 detect::ObjectDetector& detector) {
  std::vector<ControllerSample> out;
  SampleViews views = sample_views(s, index, config, env);  // the same views as stage 1...
  const auto& scene = views.scene;
  const geometry::OrientedBox truth = scene->object(scene->target_instance).box;
  const size_t own = views.poses.size();
  if (config.controller_views.any()) {  // ...and the controller's own (env holds the scene)
    const geometry::FreeSpace& free_space = sim::EnvGroundTruth::free_space(env);
    const std::vector<sim::AgentPose> extra = controller_views(s, index, *scene, free_space, config);
    views.poses.insert(views.poses.end(), extra.begin(), extra.end());
    if (rollout) add_rollout_views(replayed_poses(s, *rollout, free_space), config.controller_views.rollout_views, views.poses);
  }
  for (size_t k = 0; k < views.poses.size(); ++k) {
    const sim::Observation o = env.reset(scene, views.poses[k]);
    // The most likely proposal whatever the selection rule: the controller is not fitted
    // yet, and the rule chooses among proposals by the fitted controller's output.
    detector.analyse(o);
    const auto d = detector.detect_most_likely(s.target);
    if (!d) continue;
    out.push_back({d->controller_inputs, geometry::box_iou_exact(d->box, truth).iou, k >= own});
  }
  return out;
}

// The logged searches of controller_views.rollouts, by train sample (null: not searched).
std::vector<std::optional<std::vector<sim::Action>>> read_rollouts(const ControllerViewConfig& config,
                                                                   const std::vector<benchmark::Sample>& train,
                                                                   int* episodes_used) {
  *episodes_used = 0;
  if (config.rollouts.empty()) return std::vector<std::optional<std::vector<sim::Action>>>(train.size());
  const std::string source = config.rollouts.string();
  const std::string bytes = read_text_file(config.rollouts);
  if (benchmark::hash_hex(bytes) != config.rollouts_hash) {
    throw InputError(source + ": changed since the config was read (controller_views.rollouts)");
  }
  return read_logged_searches(bytes, source, train, "controller_views.rollouts", episodes_used);
}

}  // namespace

std::vector<int> label_proposals(const detect::ProposalGenerator& gen, std::span<const std::uint16_t> instance,
                                 const sim::Scene& scene, const LabelConfig& config, std::vector<std::uint16_t>* instances) {
  std::vector<int> pixels;
  const auto labels = proposal_labels(gen, instance, scene, config, pixels);
  std::vector<int> out(labels.size());
  if (instances) instances->resize(labels.size());
  for (size_t k = 0; k < labels.size(); ++k) {
    out[k] = labels[k].label;
    if (instances) (*instances)[k] = labels[k].instance;
  }
  return out;
}

std::string detector_journal_key(const std::vector<benchmark::Sample>& train, const DetectorFitConfig& config) {
  std::string ids;
  for (const auto& s : train) ids += benchmark::sample_json_line(s) + "\n";
  return "detector fit: config " + benchmark::hash_hex(config.canonical()) + ", train samples " + benchmark::hash_hex(ids);
}

detect::DetectorModel fit_detector(const std::vector<benchmark::Sample>& train, const DetectorFitConfig& config,
                                   const DetectorFitOptions& options) {
  for (const auto& s : train) {
    if (s.split != "train") throw InputError("fit_detector: sample " + s.id + " is not from the train split");
  }
  if (train.empty()) throw InputError("fit_detector: no train samples");
  auto log = [&](const std::string& line) {
    if (options.log) options.log(line);
  };
  const int n = static_cast<int>(train.size());
  const int threads = std::max(1, options.threads);
  // Read first, so that a bad log fails before the renders.
  int rollout_episodes = 0;
  const auto rollouts = read_rollouts(config.controller_views, train, &rollout_episodes);
  if (rollout_episodes > 0) log("rollouts: " + std::to_string(rollout_episodes) + " searches of " + config.controller_views.rollouts.string());

  // Stage 1: proposals and labels.
  std::vector<SampleData> data;
  {
    std::vector<sim::Env> envs(threads);
    std::vector<detect::ProposalGenerator> gens(threads, detect::ProposalGenerator(config.proposals));
    data = journaled_collection<SampleData>(
        options.journal, kViewsPhase, n, threads,
        [&](int i, int w) { return collect_proposals(train[i], i, config, envs[w], gens[w]); },
        sample_data_bytes, sample_data_from_bytes, [&](int done, int total) {
          if (options.progress) options.progress("render + label views", done, total);
        });
  }
  size_t rows = 0, boxes = 0;
  int views = 0;
  for (const auto& d : data) rows += d.labels.size(), boxes += d.boxes.size(), views += d.views;
  Eigen::MatrixXd X(rows, kRegionFeatureCount);
  std::vector<int> labels;
  labels.reserve(rows);
  std::array<int, kClassCount> class_counts{};
  for (const auto& d : data) {
    for (size_t k = 0; k < d.labels.size(); ++k) {
      for (int f = 0; f < kRegionFeatureCount; ++f) X(static_cast<Eigen::Index>(labels.size()), f) = d.features[k][f];
      labels.push_back(d.labels[k]);
      ++class_counts[d.labels[k]];
    }
  }
  {
    std::string counts;
    for (int c = 0; c < kClassCount; ++c) {
      counts += ' ';
      counts += std::to_string(class_counts[c]);
    }
    log("views " + std::to_string(views) + ", proposals kept " + std::to_string(rows) + " (per class:" + counts + ")");
  }
  for (int c = 0; c < kClassCount; ++c) {
    if (class_counts[c] == 0) throw InputError("fit_detector: no labelled proposal of class " + std::to_string(c) +
                                               " in the train views (use more samples)");
  }

  detect::DetectorModel model;
  model.config_hash = benchmark::hash_hex(config.canonical());
  model.world = train.empty() ? 1 : train.front().world.world;
  model.proposals = config.proposals;
  model.presence_threshold = config.presence_threshold;
  model.selection_within = config.selection_within;
  model.frame_base_trim = config.frame_base_trim;
  model.box_input_version = config.box_input_version;
  standardisation(X, model.feature_mean, model.feature_scale);
  for (Eigen::Index f = 0; f < X.cols(); ++f) {
    X.col(f) = (X.col(f).array() - model.feature_mean(f)) / model.feature_scale(f);
  }

  // Stage 2: the classifier, every class with the same total weight.
  auto fit_classifier = [&](const std::string& what, std::uint32_t index) {
    using Fit = std::pair<Mlp, solvers::FitSummary>;
    const Fit fit = journaled<Fit>(
        options.journal, kClassifierPhase, index,
        [&] {
          Eigen::VectorXd weights(rows);
          for (size_t i = 0; i < rows; ++i) weights(static_cast<Eigen::Index>(i)) = static_cast<double>(rows) / (kClassCount * class_counts[labels[i]]);
          Fit f;
          f.second = solvers::fit_softmax_mlp(X, labels, weights, kClassCount, config.classifier, &f.first);
          return f;
        },
        [](const Fit& f) {
          ByteWriter w;
          put_matrix(w, f.first.w1), put_matrix(w, f.first.b1), put_matrix(w, f.first.w2), put_matrix(w, f.first.b2);
          put_summary(w, f.second);
          return w.take();
        },
        [](const std::string& bytes) {
          ByteReader r(bytes);
          Fit f;
          f.first.w1 = get_matrix<Eigen::MatrixXf>(r), f.first.b1 = get_matrix<Eigen::VectorXf>(r);
          f.first.w2 = get_matrix<Eigen::MatrixXf>(r), f.first.b2 = get_matrix<Eigen::VectorXf>(r);
          f.second = get_summary(r);
          return f;
        });
    model.classifier = fit.first;
    const solvers::FitSummary summary = fit.second;
    log(summary_line(what, summary));
    if (!summary.usable) throw std::runtime_error("classifier fit failed: " + summary.message);
    // Training accuracy (balanced).
    std::array<int, kClassCount> right{};
    Eigen::VectorXf x(kRegionFeatureCount), y(kClassCount), h;
    for (size_t i = 0; i < rows; ++i) {
      x = X.row(static_cast<Eigen::Index>(i)).transpose().cast<float>();
      model.classifier.forward(x, y, h);
      Eigen::Index arg;
      y.maxCoeff(&arg);
      right[labels[i]] += arg == labels[i];
    }
    double bal = 0;
    for (int c = 0; c < kClassCount; ++c) bal += static_cast<double>(right[c]) / class_counts[c] / kClassCount;
    char buf[96];
    std::snprintf(buf, sizeof buf, "classifier balanced train accuracy %.3f", bal);
    log(buf);
    return summary;
  };
  solvers::FitSummary cls_summary = fit_classifier("classifier (softmax cross-entropy, L-BFGS)", 0);
  size_t hard_negatives = 0;
  if (config.labels.hard_negatives_per_view > 0) {
    hard_negatives = add_hard_negatives(data, model, config.labels.hard_negatives_per_view, X, labels);
    rows = labels.size();
    class_counts[kOtherClass] += static_cast<int>(hard_negatives);
    log("hard negatives " + std::to_string(hard_negatives) + " (the pooled \"other\" proposals most taken for a target)");
    cls_summary = fit_classifier("classifier with hard negatives (softmax cross-entropy, L-BFGS)", 1);
  }

  // Stage 3: the box heads.
  nlohmann::ordered_json box_json = nlohmann::ordered_json::array();
  for (int c = 0; c < 6; ++c) {
    std::vector<const BoxSample*> mine;
    for (const auto& d : data) {
      for (const auto& b : d.boxes) {
        if (b.cls == c) mine.push_back(&b);
      }
    }
    detect::BoxHead& head = model.box_heads[c];
    double lh = 0, ly = 0;
    for (const BoxSample* b : mine) lh += 0.5 * (std::log(b->truth.size.x()) + std::log(b->truth.size.z())), ly += std::log(b->truth.size.y());
    head.mean_log_size = Eigen::Vector3f(static_cast<float>(lh / mine.size()), static_cast<float>(lh / mine.size()),
                                         static_cast<float>(ly / mine.size()));
    const int logs = config.box_input_version >= 2 ? detect::kBoxLogInputCount : 0;
    Eigen::MatrixXd BX(mine.size(), detect::kBoxInputCount + logs), BY(mine.size(), detect::kBoxOutputCount);
    for (size_t i = 0; i < mine.size(); ++i) {
      BX.row(static_cast<Eigen::Index>(i)).head(detect::kBoxInputCount) = mine[i]->inputs.cast<double>().transpose();
      if (logs > 0) BX.row(static_cast<Eigen::Index>(i)).tail(logs) = detect::box_log_inputs(mine[i]->frame).cast<double>().transpose();
      BY.row(static_cast<Eigen::Index>(i)) =
          detect::box_targets(mine[i]->frame, mine[i]->truth, head.mean_log_size).cast<double>().transpose();
    }
    using Fit = std::pair<Eigen::MatrixXd, solvers::FitSummary>;
    const Fit fit = journaled<Fit>(
        options.journal, kBoxHeadPhase, static_cast<std::uint32_t>(c),
        [&] {
          Fit f;
          f.second = solvers::fit_huber_linear(BX, BY, config.box_head, &f.first);
          return f;
        },
        [](const Fit& f) {
          ByteWriter w;
          put_matrix(w, f.first);
          put_summary(w, f.second);
          return w.take();
        },
        [](const std::string& bytes) {
          ByteReader r(bytes);
          Fit f;
          f.first = get_matrix<Eigen::MatrixXd>(r);
          f.second = get_summary(r);
          return f;
        });
    const Eigen::MatrixXd& W = fit.first;
    const solvers::FitSummary& s = fit.second;
    head.weights = W.leftCols(detect::kBoxInputCount).cast<float>();
    if (logs > 0) head.log_weights = W.rightCols(logs).cast<float>();
    log(summary_line("box head " + std::string(sim::category_name(sim::target_categories()[c])) + " (" +
                         std::to_string(mine.size()) + " boxes, smooth-L1, Levenberg-Marquardt)",
                     s));
    if (!s.usable) throw std::runtime_error("box head fit failed: " + s.message);
    nlohmann::ordered_json j = summary_json(s);
    j["boxes"] = mine.size();
    box_json.push_back(j);
  }

  // Stage 4: detections with their true IoU, with a model whose controller is still zero.
  model.controller_mean = Eigen::VectorXf::Zero(detect::kControllerInputCount);
  model.controller_scale = Eigen::VectorXf::Ones(detect::kControllerInputCount);
  model.controller = Mlp::zeros(detect::kControllerInputCount, config.controller.hidden, 1);
  std::vector<std::vector<ControllerSample>> detections;
  {
    auto shared = std::make_shared<const detect::DetectorModel>(model);
    std::vector<sim::Env> envs(threads);
    std::vector<detect::ObjectDetector> detectors(threads, detect::ObjectDetector(shared));
    using Detections = std::vector<ControllerSample>;
    detections = journaled_collection<Detections>(
        options.journal, kDetectionsPhase, n, threads,
        [&](int i, int w) {
          const auto& rollout = rollouts[static_cast<size_t>(i)];
          return collect_detections(train[i], i, config, rollout ? &*rollout : nullptr, envs[w], detectors[w]);
        },
        [](const Detections& d) {
          ByteWriter w;
          w.put<std::uint64_t>(d.size());
          for (const ControllerSample& c : d) w.put_plain(c.inputs), w.put(c.iou), w.put<std::uint8_t>(c.extra);
          return w.take();
        },
        [](const std::string& bytes) {
          ByteReader r(bytes);
          Detections d(r.get<std::uint64_t>());
          for (ControllerSample& c : d) r.get_plain(c.inputs), c.iou = r.get<double>(), c.extra = r.get<std::uint8_t>() != 0;
          return d;
        },
        [&](int done, int total) {
          if (options.progress) options.progress("detect on views", done, total);
        });
  }
  size_t m = 0, positives = 0, own = 0, own_positives = 0;
  for (const auto& d : detections) {
    m += d.size();
    for (const auto& c : d) {
      positives += c.iou > 0.25;
      own += !c.extra;
      own_positives += !c.extra && c.iou > 0.25;
    }
  }
  if (own_positives == 0 || own_positives == own) {
    throw std::runtime_error("controller: need both positive and negative detections");
  }
  Eigen::MatrixXd CX(m, detect::kControllerInputCount);
  Eigen::VectorXd CY(m), CW(m);
  {
    size_t r = 0;
    for (const auto& d : detections) {
      for (const auto& c : d) {
        CX.row(static_cast<Eigen::Index>(r)) = c.inputs.cast<double>().transpose();
        CY(static_cast<Eigen::Index>(r)) = c.iou;
        // The detector's views: positives and negatives resampled to balance (equal total
        // weight). A row of the controller's own views weighs as one of those of its kind,
        // so that the near misses of the detector's views keep their weight.
        CW(static_cast<Eigen::Index>(r)) = c.iou > 0.25 ? 0.5 * own / own_positives : 0.5 * own / (own - own_positives);
        ++r;
      }
    }
  }
  char buf[160];
  std::snprintf(buf, sizeof buf, "detections %zu (IoU > 0.25: %zu, %.1f%%)", m, positives, 100.0 * positives / m);
  log(buf);
  if (own < m) {
    std::snprintf(buf, sizeof buf, "of them from the controller's views %zu (IoU > 0.25: %zu)", m - own,
                  positives - own_positives);
    log(buf);
  }
  standardisation(CX, model.controller_mean, model.controller_scale);
  for (Eigen::Index f = 0; f < CX.cols(); ++f) {
    CX.col(f) = (CX.col(f).array() - model.controller_mean(f)) / model.controller_scale(f);
  }
  const solvers::FitSummary ctl_summary = solvers::fit_huber_mlp(CX, CY, CW, config.controller, &model.controller);
  log(summary_line("controller (smooth-L1 on IoU, L-BFGS)", ctl_summary));
  if (!ctl_summary.usable) throw std::runtime_error("controller fit failed: " + ctl_summary.message);

  nlohmann::ordered_json meta;
  meta["train_samples"] = n;
  meta["train_views"] = views;
  meta["classifier_rows"] = rows;
  if (hard_negatives > 0) meta["hard_negatives"] = hard_negatives;  // absent before the key
  meta["class_counts"] = class_counts;
  meta["box_samples"] = boxes;
  meta["controller_rows"] = m;
  meta["controller_positives"] = positives;
  if (rollout_episodes > 0) meta["controller_rollout_episodes"] = rollout_episodes;  // absent before the key
  meta["classifier_fit"] = summary_json(cls_summary);
  meta["box_head_fits"] = box_json;
  meta["controller_fit"] = summary_json(ctl_summary);
  model.metadata_json = meta.dump();
  return model;
}

std::vector<ViewResult> evaluate_at_oracle_views(const detect::DetectorModel& model,
                                                 const std::vector<benchmark::Sample>& samples, int threads,
                                                 const std::function<void(int, int)>& progress) {
  std::vector<ViewResult> results(samples.size());
  auto shared = std::make_shared<const detect::DetectorModel>(model);
  threads = std::max(1, threads);
  std::vector<sim::Env> envs(threads);
  std::vector<detect::ObjectDetector> detectors(threads, detect::ObjectDetector(shared));
  std::vector<std::vector<int>> pixel_buffers(threads);
  parallel_for(
      static_cast<int>(samples.size()), threads,
      [&](int i, int w) {
        if (stop_requested()) return;  // a SIGTERM: the rest is skipped, then StopRequested
        const benchmark::Sample& s = samples[i];
        sim::Env& env = envs[w];
        sim::Observation o = env.reset(s.scene_spec(), s.start);
        for (const sim::Action a : s.oracle_actions) o = env.step(a).observation;
        ViewResult& r = results[i];
        r.sample_id = s.id;
        r.difficulty = s.difficulty;
        r.target = s.target;
        const sim::SceneObject& target = sim::EnvGroundTruth::target(env);
        r.distance_m = std::hypot(target.box.center.x() - o.pose.x, target.box.center.z() - o.pose.z);
        const auto instance = sim::EnvGroundTruth::instance_image(env);
        for (const auto id : instance) r.visible_pixels += id == target.instance_id;
        r.visible_fraction = sim::TargetViews(sim::EnvGroundTruth::scene(env), o.intrinsics).visible_fraction(o.pose);
        const auto d = detectors[w].detect(o, s.target);
        // Proposal-level confusion of the classifier on this view.
        const auto labels = label_proposals(detectors[w].proposals(), instance, sim::EnvGroundTruth::scene(env), LabelConfig{}, nullptr);
        for (size_t k = 0; k < labels.size(); ++k) {
          if (labels[k] < 0) continue;
          const float* p = detectors[w].probabilities(static_cast<int>(k));
          const int arg = static_cast<int>(std::max_element(p, p + kClassCount) - p);
          ++r.confusion[labels[k] * kClassCount + arg];
        }
        if (!d) return;
        r.detected = true;
        r.iou = geometry::box_iou_exact(d->box, target.box).iou;
        r.confidence = d->confidence;
        r.probability = d->probability;
        // The detection's dominant instance, for the confusion matrix.
        auto& pixels = pixel_buffers[w];
        detectors[w].proposals().proposal_pixels(d->proposal, pixels);
        std::map<std::uint16_t, int> counts;
        for (const int p : pixels) ++counts[instance[p]];
        std::uint16_t best = 0;
        int best_count = -1;
        for (const auto& [id, c] : counts) {
          if (c > best_count) best = id, best_count = c;
        }
        r.true_class = best == 0 ? kOtherClass : detect::class_index(sim::EnvGroundTruth::scene(env).object(best).category);
      },
      progress);
  if (stop_requested()) {
    throw StopRequested("stopped by a signal during an evaluation; what was fitted is in the checkpoint: continue with "
                        "--resume");
  }
  return results;
}

}  // namespace aos::train
