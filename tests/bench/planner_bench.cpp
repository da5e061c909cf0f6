// Planner speed on one core, at the default sizes (configs/planner.yaml):
//  - one batched network step of a chunk (8 environments), as in an A2C rollout;
//  - forward + backward of a whole A2C segment of a chunk (21 forward steps with the
//    bootstrap, 20 backward), per environment step;
//  - one inference step (batch 1), as aos_eval --policy learned takes per action;
//  - a training environment step (act, render, detect, features, reward) with the
//    shipped detector (AOS_DETECTOR_MODEL, default models/detector.json from the source
//    folder), random actions; and eight such environments stepped in turn, as one A2C
//    chunk steps them;
//  - the observation features of one frame, per encoder version.
// Together these give the A2C throughput budget: env steps/s ~ threads / (env step +
// network share per env step).
#include <cstdlib>
#include <memory>

#include <benchmark/benchmark.h>

#include "src/benchmark/benchmark_config.h"
#include "src/benchmark/sample.h"
#include "src/common/random.h"
#include "train/planner_config.h"
#include "src/plan/planner_encoder.h"
#include "src/plan/planner_network.h"
#include "train/search_environment.h"

namespace {

using aos::plan::NetworkShape;
using aos::plan::PlannerNetwork;

NetworkShape shape() { return aos::train::PlannerConfig{}.shape(); }

struct Inputs {
  Eigen::MatrixXf x, h, c;
  std::vector<int> target, time;
  std::vector<std::uint8_t> reset;
  explicit Inputs(int batch)
      : x(Eigen::MatrixXf::Random(shape().features, batch)), h(Eigen::MatrixXf::Zero(shape().hidden, batch)),
        c(h), target(static_cast<size_t>(batch), 1), time(static_cast<size_t>(batch), 3),
        reset(static_cast<size_t>(batch), 0) {}
};

void BM_NetworkStepBatch8(benchmark::State& state) {
  PlannerNetwork<float> net(shape(), 8, 1);
  std::vector<float> p(static_cast<size_t>(net.parameter_count()));
  net.initialise(p.data(), 1);
  Inputs in(8);
  for (auto _ : state) {
    net.begin_segment(in.h, in.c);
    net.forward_step(p.data(), 0, in.x, in.target.data(), in.time.data(), in.reset.data());
    benchmark::DoNotOptimize(net.logits(0).data());
  }
  state.counters["per_env_us"] = benchmark::Counter(8, benchmark::Counter::kIsIterationInvariantRate |
                                                           benchmark::Counter::kInvert);
}

void BM_SegmentForwardBackwardPerEnvStep(benchmark::State& state) {
  const int batch = 8, k = 20;
  PlannerNetwork<float> net(shape(), batch, k + 1);
  std::vector<float> p(static_cast<size_t>(net.parameter_count())), g(p.size());
  net.initialise(p.data(), 1);
  Inputs in(batch);
  std::vector<Eigen::MatrixXf> dl(k, Eigen::MatrixXf::Random(shape().actions, batch)), dv(k, Eigen::MatrixXf::Random(1, batch));
  for (auto _ : state) {
    net.begin_segment(in.h, in.c);
    for (int s = 0; s <= k; ++s) net.forward_step(p.data(), s, in.x, in.target.data(), in.time.data(), in.reset.data());
    net.backward(p.data(), g.data(), k, dl, dv);
    benchmark::DoNotOptimize(g.data());
  }
  // Time per environment step of the segment (k x batch of them).
  state.counters["per_env_step_us"] =
      benchmark::Counter(k * batch, benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
}

void BM_InferenceStep(benchmark::State& state) {
  PlannerNetwork<float> net(shape(), 1, 1);
  std::vector<float> p(static_cast<size_t>(net.parameter_count()));
  net.initialise(p.data(), 1);
  Inputs in(1);
  for (auto _ : state) {
    net.begin_segment(in.h, in.c);
    net.forward_step(p.data(), 0, in.x, in.target.data(), in.time.data(), in.reset.data());
    benchmark::DoNotOptimize(net.logits(0).data());
  }
}

// A training environment with the shipped detector (AOS_DETECTOR_MODEL overrides it) and
// six train samples to draw episodes from.
// World 2 (its own benchmark config and shipped detector) when `world` is 2.
struct TrainingSetup {
  std::vector<aos::benchmark::Sample> train;  // before the sampler, which refers to it
  aos::train::EpisodeSampler sampler;
  aos::train::SearchEnvironment env;
  explicit TrainingSetup(int world = 1)
      : train(samples(world)), sampler(train), env(detector(world), aos::train::RewardConfig{}, false) {}

  static std::shared_ptr<const aos::detect::DetectorModel> detector(int world = 1) {
    const char* path = std::getenv("AOS_DETECTOR_MODEL");
    const std::string model_path = path && world == 1 ? path
                                   : std::string(AOS_SOURCE_DIR) + (world == 1 ? "/models/detector.json"
                                                                               : "/models/world2/detector.json");
    return std::make_shared<const aos::detect::DetectorModel>(aos::detect::read_detector_model(model_path));
  }
  static std::vector<aos::benchmark::Sample> samples(int world = 1) {
    const aos::benchmark::BenchmarkConfig config =
        world == 1 ? aos::benchmark::BenchmarkConfig{}
                   : aos::benchmark::read_benchmark_config(std::string(AOS_SOURCE_DIR) + "/configs/benchmark_world2.yaml");
    std::vector<aos::benchmark::Sample> out;
    for (int i = 0; i < 6; ++i) out.push_back(aos::benchmark::make_sample(config, config.splits[0], i * 20));
    return out;
  }
};

void BM_TrainingEnvironmentStep(benchmark::State& state) {
  TrainingSetup setup;
  aos::Random rng(5);
  aos::train::begin_training_episode(setup.env, setup.sampler, rng);
  for (auto _ : state) {
    const aos::train::SearchStep st = setup.env.step(rng.index(8));
    if (st.done) aos::train::begin_training_episode(setup.env, setup.sampler, rng);
  }
}

// The same on world 2: its light, clutter and sensor noise, its detector (depth smoothing,
// wider tolerances) and several times the proposals a frame.
void BM_TrainingEnvironmentStepWorld2(benchmark::State& state) {
  TrainingSetup setup(2);
  aos::Random rng(5);
  aos::train::begin_training_episode(setup.env, setup.sampler, rng);
  for (auto _ : state) {
    const aos::train::SearchStep st = setup.env.step(rng.index(8));
    if (st.done) aos::train::begin_training_episode(setup.env, setup.sampler, rng);
  }
}

// Eight environments stepped in turn, as one A2C chunk steps them: each has its own
// frame, renderer and detector buffers, so the caches hold less of each than above.
void BM_TrainingEnvironmentStepChunk8(benchmark::State& state) {
  TrainingSetup setup;
  std::vector<std::unique_ptr<aos::train::SearchEnvironment>> envs;
  aos::Random rng(5);
  for (int j = 0; j < 8; ++j) {
    envs.push_back(std::make_unique<aos::train::SearchEnvironment>(TrainingSetup::detector(), aos::train::RewardConfig{}, false));
    aos::train::begin_training_episode(*envs.back(), setup.sampler, rng);
  }
  size_t j = 0;
  for (auto _ : state) {
    const aos::train::SearchStep st = envs[j]->step(rng.index(8));
    if (st.done) aos::train::begin_training_episode(*envs[j], setup.sampler, rng);
    j = (j + 1) % envs.size();
  }
}

// A new training episode (begin_training_episode: draw a sample, generate its scene, the
// free space, a start pose, render and detect, redrawn while the detector already
// succeeds). A2C's episodes last about 20 steps, so this is paid about once per 20 steps.
void BM_TrainingEpisodeStart(benchmark::State& state) {
  TrainingSetup setup;
  aos::Random rng(5);
  for (auto _ : state) aos::train::begin_training_episode(setup.env, setup.sampler, rng);
}

// The observation features of one 300 x 300 frame, by encoder version (the argument): what
// every environment step and every aos_eval action pays after the detector's analysis.
// Version 2's time includes recording the frame into its map.
void BM_EncodeObservation(benchmark::State& state) {
  const int version = static_cast<int>(state.range(0));
  const std::vector<aos::benchmark::Sample> samples = TrainingSetup::samples();
  const aos::benchmark::Sample& s = samples[1];
  aos::sim::Env env;
  const aos::sim::Observation o = env.reset(aos::sim::SceneSpec{s.room, s.seed, s.target}, s.start);
  aos::detect::ObjectDetector detector(TrainingSetup::detector());
  detector.analyse(o);
  const auto detection = detector.detect_in_analysed(s.target);
  aos::plan::AgentMemory memory;
  memory.begin(o.pose);
  aos::plan::EncodedObservation x;
  for (auto _ : state) {
    if (version == 2) memory.record(o, detection);
    aos::plan::encode_observation(o, detector, detection, s.target, memory, version, x);
    benchmark::DoNotOptimize(x.data());
  }
}

BENCHMARK(BM_NetworkStepBatch8)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_SegmentForwardBackwardPerEnvStep)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_InferenceStep)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_TrainingEnvironmentStep)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_TrainingEnvironmentStepWorld2)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_TrainingEnvironmentStepChunk8)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_TrainingEpisodeStart)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_EncodeObservation)->Arg(1)->Arg(2)->Arg(4)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
