// The CNN encoder's speed on one core (docs/planner.md, "The CNN encoder"), at A2C's chunk
// of 8 columns: per SimpleCNN layer (the argument, 0-2) its forward pass (im2col + GEMM),
// its backward-weights and backward-data passes (GEMMs + col2im), each with its GFLOP/s
// (2 flops a multiply-add); then the whole encoder per image, forward and forward +
// backward; and the 64 x 64 image of one 300 x 300 frame.
#include <vector>

#include <benchmark/benchmark.h>

#include "src/plan/conv_encoder.h"
#include "src/plan/image_observation.h"

namespace {

using aos::plan::nn::Conv2d;
using aos::plan::nn::ConvShape;

constexpr int kBatch = 8;

struct Layer {
  Conv2d<float> conv;
  std::vector<float> p, g, x, y, dy, dx, cols, dcols;
  explicit Layer(int index) : conv{aos::plan::cnn_layer_shapes(3)[static_cast<size_t>(index)], 0} {
    const ConvShape& s = conv.shape;
    const size_t scratch = static_cast<size_t>(s.patch_size()) * s.out_height() * s.out_width() * kBatch;
    p.assign(static_cast<size_t>(conv.parameter_count()), 0.01f), g = p;
    x.assign(static_cast<size_t>(s.input_size()) * kBatch, 0.5f), dx = x;
    y.assign(static_cast<size_t>(s.output_size()) * kBatch, 0.0f), dy = y;
    cols.assign(scratch, 0.0f), dcols = cols;
  }
  double flops() const { return 2.0 * static_cast<double>(conv.shape.multiply_adds()) * kBatch; }
};

void set_rate(benchmark::State& state, double flops_per_iteration) {
  state.counters["GFLOP/s"] = benchmark::Counter(flops_per_iteration * 1e-9, benchmark::Counter::kIsIterationInvariantRate);
}

void BM_ConvForward(benchmark::State& state) {
  Layer l(static_cast<int>(state.range(0)));
  for (auto _ : state) {
    l.conv.forward(l.p.data(), l.x.data(), kBatch, l.cols.data(), l.y.data());
    benchmark::DoNotOptimize(l.y.data());
  }
  set_rate(state, l.flops());
}

void BM_ConvBackwardWeights(benchmark::State& state) {
  Layer l(static_cast<int>(state.range(0)));
  for (auto _ : state) {
    l.conv.backward(l.p.data(), l.g.data(), l.x.data(), kBatch, l.dy.data(), l.cols.data(), l.dcols.data(), nullptr);
    benchmark::DoNotOptimize(l.g.data());
  }
  set_rate(state, l.flops());
}

// Weights and data together, as layers 2 and 3 run in training (layer 1 has no data pass).
void BM_ConvBackwardWeightsAndData(benchmark::State& state) {
  Layer l(static_cast<int>(state.range(0)));
  for (auto _ : state) {
    l.conv.backward(l.p.data(), l.g.data(), l.x.data(), kBatch, l.dy.data(), l.cols.data(), l.dcols.data(), l.dx.data());
    benchmark::DoNotOptimize(l.dx.data());
  }
  set_rate(state, 2.0 * l.flops());
}

void BM_EncoderForwardBackwardPerImage(benchmark::State& state) {
  const int channels = static_cast<int>(state.range(0));
  aos::plan::ConvEncoder<float> encoder(channels, kBatch, 1, 0);
  std::vector<float> p(static_cast<size_t>(encoder.parameter_count())), g(p.size());
  encoder.initialise(p.data(), 1);
  std::vector<float> x(static_cast<size_t>(encoder.input_size()) * kBatch, 0.5f);
  const Eigen::MatrixXf dout = Eigen::MatrixXf::Constant(aos::plan::kCnnOutputSize, kBatch, 0.01f);
  for (auto _ : state) {
    encoder.forward(p.data(), 0, x.data());
    encoder.backward(p.data(), g.data(), 0, x.data(), dout);
    benchmark::DoNotOptimize(g.data());
  }
  state.counters["per_image_us"] =
      benchmark::Counter(kBatch, benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
  // forward 1 + backward weights 1 + backward data of layers 2 and 3.
  const auto shapes = aos::plan::cnn_layer_shapes(channels);
  const double flops = 2.0 * kBatch *
                       static_cast<double>(2 * aos::plan::cnn_multiply_adds(channels) + shapes[1].multiply_adds() +
                                           shapes[2].multiply_adds());
  set_rate(state, flops);
}

void BM_EncoderForwardPerImage(benchmark::State& state) {
  const int channels = static_cast<int>(state.range(0));
  aos::plan::ConvEncoder<float> encoder(channels, kBatch, 1, 0);
  std::vector<float> p(static_cast<size_t>(encoder.parameter_count()));
  encoder.initialise(p.data(), 1);
  std::vector<float> x(static_cast<size_t>(encoder.input_size()) * kBatch, 0.5f);
  for (auto _ : state) benchmark::DoNotOptimize(encoder.forward(p.data(), 0, x.data()).data());
  state.counters["per_image_us"] =
      benchmark::Counter(kBatch, benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
  set_rate(state, 2.0 * kBatch * static_cast<double>(aos::plan::cnn_multiply_adds(channels)));
}

void BM_EncodeImage(benchmark::State& state) {
  const int channels = static_cast<int>(state.range(0));
  const int W = 300, H = 300;
  std::vector<std::uint8_t> rgb(static_cast<size_t>(W) * H * 3, 100);
  std::vector<float> depth(static_cast<size_t>(W) * H, 2.0f), out(static_cast<size_t>(64 * 64 * channels));
  aos::sim::Observation o;
  o.width = W, o.height = H, o.rgb = rgb, o.depth = depth;
  for (auto _ : state) {
    aos::plan::encode_image(o, channels, out.data());
    benchmark::DoNotOptimize(out.data());
  }
}

BENCHMARK(BM_ConvForward)->DenseRange(0, 2)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_ConvBackwardWeights)->DenseRange(0, 2)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_ConvBackwardWeightsAndData)->DenseRange(1, 2)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_EncoderForwardPerImage)->Arg(3)->Arg(4)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_EncoderForwardBackwardPerImage)->Arg(3)->Arg(4)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_EncodeImage)->Arg(3)->Arg(4)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
