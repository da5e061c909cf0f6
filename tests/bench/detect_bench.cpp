// Detector speed on one core: proposals alone, detect + confidence per frame, and detect +
// track + track controller per frame (the tracked stop), on 300 x 300 frames from a fixed
// set of views (the oracle-like best views of six scenes and their start views; world 2 has
// its own six, with its light, clutter and sensor noise). Uses the
// shipped model when AOS_DETECTOR_MODEL names one (and AOS_TRACK_MODEL a track model),
// else models with random weights (the same work per frame).
#include <cstdlib>
#include <memory>

#include <benchmark/benchmark.h>

#include "src/common/random.h"
#include "src/detect/detector.h"
#include "src/detect/tracked_stop.h"
#include "src/sim/env.h"
#include "src/sim/target_view.h"

namespace {

namespace sim = aos::sim;
namespace detect = aos::detect;
using aos::Mlp;
using aos::Random;

struct Frames {
  std::vector<std::vector<std::uint8_t>> rgb;
  std::vector<std::vector<float>> depth;
  std::vector<sim::Observation> obs;
  std::vector<sim::Category> targets;
};

Frames make_frames(int world) {
    Frames out;
    sim::WorldOptions world_options;
    world_options.world = world;
    for (int k = 0; k < 6; ++k) {
      const sim::Category c = sim::target_categories()[k];
      sim::Env env;
      auto scene = std::make_shared<const sim::Scene>(sim::generate_scene({3 + 4 * k, 17u + k, c, world_options}));
      env.reset(scene);
      const auto best = sim::TargetViews(*scene, env.options().camera).best_view(sim::EnvGroundTruth::free_space(env));
      for (int view = 0; view < 2; ++view) {
        const sim::Observation o = view == 0 || !best ? env.reset(scene) : env.reset(scene, best->pose);
        out.rgb.emplace_back(o.rgb.begin(), o.rgb.end());
        out.depth.emplace_back(o.depth.begin(), o.depth.end());
        out.obs.push_back(o);
        out.targets.push_back(c);
      }
    }
    for (size_t i = 0; i < out.obs.size(); ++i) {
      out.obs[i].rgb = out.rgb[i];
      out.obs[i].depth = out.depth[i];
    }
    return out;
}

const Frames& frames() {
  static const Frames f = make_frames(1);
  return f;
}

// World 2's frames (light, clutter, the sensor's noise; docs/simulator.md, "World 2").
const Frames& world2_frames() {
  static const Frames f = make_frames(2);
  return f;
}

std::shared_ptr<const detect::DetectorModel> model() {
  if (const char* path = std::getenv("AOS_DETECTOR_MODEL")) {
    return std::make_shared<const detect::DetectorModel>(detect::read_detector_model(path));
  }
  Random rng(1);
  auto fill = [&](auto& m) {
    for (Eigen::Index i = 0; i < m.size(); ++i) m.data()[i] = static_cast<float>(rng.uniform(-0.5, 0.5));
  };
  detect::DetectorModel m;
  m.feature_mean = Eigen::VectorXf::Zero(detect::kRegionFeatureCount);
  m.feature_scale = Eigen::VectorXf::Ones(detect::kRegionFeatureCount);
  m.classifier = Mlp::zeros(detect::kRegionFeatureCount, 64, detect::kClassCount);
  fill(m.classifier.w1), fill(m.classifier.w2);
  m.controller_mean = Eigen::VectorXf::Zero(detect::kControllerInputCount);
  m.controller_scale = Eigen::VectorXf::Ones(detect::kControllerInputCount);
  m.controller = Mlp::zeros(detect::kControllerInputCount, 32, 1);
  m.presence_threshold = 0.0f;
  return std::make_shared<const detect::DetectorModel>(m);
}

void run_proposals(benchmark::State& state, const detect::ProposalOptions& options, const Frames& f = frames()) {
  detect::ProposalGenerator gen(options);
  // Over the frame set once: the mean proposal count, and a checksum that changes
  // whenever the segmentation or grouping does.
  double checksum = 0, proposals = 0;
  for (const auto& o : f.obs) {
    gen.run(o);
    proposals += static_cast<double>(gen.proposals().size()) / f.obs.size();
    for (const auto& p : gen.proposals()) checksum += p.stats.pixels * (1 + p.count) + p.stats.boundary_behind;
  }
  size_t i = 0;
  for (auto _ : state) gen.run(f.obs[i++ % f.obs.size()]);
  state.counters["proposals"] = proposals;
  state.counters["checksum"] = checksum;
}

void BM_Proposals300(benchmark::State& state) { run_proposals(state, {}); }
BENCHMARK(BM_Proposals300)->Unit(benchmark::kMillisecond);

// With the small-part segments alone (small_part_interior_pixels: 4), the detector before.
void BM_ProposalsSmallParts300(benchmark::State& state) {
  detect::ProposalOptions options;
  options.small_part_interior_pixels = 4;
  run_proposals(state, options);
}
BENCHMARK(BM_ProposalsSmallParts300)->Unit(benchmark::kMillisecond);

// With configs/detector.yaml's options: the small parts trimmed, the sharp creases.
void BM_ProposalsNext300(benchmark::State& state) {
  detect::ProposalOptions options;
  options.small_part_interior_pixels = 4;
  options.small_part_trim = true;
  options.sharp_crease_deg = 45.0f;
  run_proposals(state, options);
}
BENCHMARK(BM_ProposalsNext300)->Unit(benchmark::kMillisecond);

// World 2: configs/detector_world2.yaml's proposal options on world-2 frames.
void BM_ProposalsWorld2_300(benchmark::State& state) {
  detect::ProposalOptions o;
  o.floor_height_m = 0.015f, o.plane_tolerance_m = 0.003f, o.plane_tolerance_per_m = 0.004f;
  o.gap_m = 0.04f, o.gap_per_m = 0.03f, o.touch_m = 0.05f, o.touch_per_m = 0.04f;
  o.small_part_interior_pixels = 4, o.small_part_trim = true, o.sharp_crease_deg = 45.0f;
  o.depth_smoothing_px = 2, o.depth_smoothing_ratio = 0.05f;
  run_proposals(state, o, world2_frames());
}
BENCHMARK(BM_ProposalsWorld2_300)->Unit(benchmark::kMillisecond);

void BM_DetectAndConfidence300(benchmark::State& state) {
  const Frames& f = frames();
  detect::ObjectDetector detector(model());
  size_t i = 0;
  for (auto _ : state) {
    const size_t k = i++ % f.obs.size();
    auto d = detector.detect(f.obs[k], f.targets[k]);
    benchmark::DoNotOptimize(d);
  }
}
BENCHMARK(BM_DetectAndConfidence300)->Unit(benchmark::kMillisecond);

std::shared_ptr<const detect::TrackModel> track_model() {
  if (const char* path = std::getenv("AOS_TRACK_MODEL")) {
    return std::make_shared<const detect::TrackModel>(detect::read_track_model(path));
  }
  Random rng(2);
  detect::TrackModel m;
  m.controller_mean = Eigen::VectorXf::Zero(detect::kTrackFeatureCount);
  m.controller_scale = Eigen::VectorXf::Ones(detect::kTrackFeatureCount);
  m.controller = Mlp::zeros(detect::kTrackFeatureCount, 32, 1);
  for (Eigen::Index i = 0; i < m.controller.w1.size(); ++i) m.controller.w1.data()[i] = static_cast<float>(rng.uniform(-0.5, 0.5));
  return std::make_shared<const detect::TrackModel>(m);
}

// What the tracked stop costs a frame: the analysis, the candidates' boxes and
// confidences, the track update and every track's controller. A search of 30 frames at a
// time (the frames cycle through the six scenes, so tracks of several objects live).
void BM_DetectTrackAndConfidence300(benchmark::State& state) {
  const Frames& f = frames();
  auto detector = std::make_shared<detect::ObjectDetector>(model());
  detect::TrackedTarget tracked(detector, track_model());
  size_t i = 0;
  int step = 0;
  double tracks = 0;
  for (auto _ : state) {
    const size_t k = i++ % f.obs.size();
    if (step % 30 == 0) tracked.begin(f.targets[0]), step = 0;
    detector->analyse(f.obs[k]);
    tracked.update(f.obs[k], ++step);
    tracks += tracked.tracker().track_count();
    benchmark::DoNotOptimize(tracked.best());
  }
  state.counters["tracks"] = benchmark::Counter(tracks, benchmark::Counter::kAvgIterations);
}
BENCHMARK(BM_DetectTrackAndConfidence300)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
