// The CNN encoder (docs/planner.md, "The CNN encoder"): the convolution against a direct
// six-loop convolution and central finite differences on random shapes (stride, padding,
// odd sizes), im2col and col2im as adjoints, the SimpleCNN's shapes, the whole planner
// network with the CNN against finite differences, the 64 x 64 image against block means
// computed here, and the model file's format 2 (and that format 1 still reads).
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <vector>

#include "src/common/error.h"
#include "src/common/random.h"
#include "src/common/text_file.h"
#include "src/plan/conv_encoder.h"
#include "src/plan/image_observation.h"
#include "src/plan/occlusion_map.h"
#include "src/plan/planner_model.h"
#include "src/plan/planner_network.h"
#include "tests/planner_test_support.h"
#include "train/planner_config.h"
#include "train/planner_training.h"

namespace aos::plan {
namespace {

using Md = Eigen::MatrixXd;
using testing_support::expect_input_error;
using testing_support::scratch;

Md random_matrix(int r, int c, Random& rng) {
  Md m(r, c);
  for (int i = 0; i < m.size(); ++i) m.data()[i] = rng.uniform(-1.0, 1.0);
  return m;
}

// The convolution written as its definition, in the HWC layout (conv_layer.h).
Md direct_convolution(const nn::ConvShape& s, const std::vector<double>& p, const Md& x) {
  const int Ho = s.out_height(), Wo = s.out_width(), C = s.in_channels, K = s.out_channels, k = s.kernel;
  Md y = Md::Zero(s.output_size(), x.cols());
  const double* w = p.data();
  const double* b = p.data() + static_cast<size_t>(K) * s.patch_size();
  for (Eigen::Index bi = 0; bi < x.cols(); ++bi) {
    for (int o = 0; o < K; ++o) {
      for (int oy = 0; oy < Ho; ++oy) {
        for (int ox = 0; ox < Wo; ++ox) {
          double sum = b[o];
          for (int ky = 0; ky < k; ++ky) {
            for (int kx = 0; kx < k; ++kx) {
              for (int c = 0; c < C; ++c) {
                const int iy = oy * s.stride - s.padding + ky, ix = ox * s.stride - s.padding + kx;
                if (iy < 0 || iy >= s.height || ix < 0 || ix >= s.width) continue;
                const int row = c + C * (kx + k * ky);  // W is K x patch, column-major
                sum += w[o + static_cast<size_t>(K) * row] * x(c + C * (ix + s.width * iy), bi);
              }
            }
          }
          y(o + K * (ox + Wo * oy), bi) = sum;
        }
      }
    }
  }
  return y;
}

const std::vector<nn::ConvShape>& test_shapes() {
  static const std::vector<nn::ConvShape> shapes = {
      {3, 9, 7, 4, 3, 2, 1},  // stride 2, padding 1, non-square
      {2, 8, 8, 3, 4, 2, 0},
      {1, 5, 6, 2, 1, 1, 0},  // 1 x 1 kernel
      {2, 7, 9, 3, 5, 3, 2},  // a kernel wider than the stride, padding 2
      {4, 6, 6, 2, 6, 1, 0},  // the kernel covers the whole image
  };
  return shapes;
}

TEST(ConvLayer, MatchesTheDirectConvolutionOnRandomShapes) {
  Random rng(11);
  for (const nn::ConvShape& s : test_shapes()) {
    ASSERT_TRUE(s.valid());
    nn::Conv2d<double> conv{s, 0};
    std::vector<double> p(static_cast<size_t>(conv.parameter_count()));
    for (double& v : p) v = rng.uniform(-1.0, 1.0);
    const int batch = 3;
    const Md x = random_matrix(s.input_size(), batch, rng);
    std::vector<double> cols(static_cast<size_t>(s.patch_size()) * s.out_height() * s.out_width() * batch);
    Md y(s.output_size(), batch);
    conv.forward(p.data(), x.data(), batch, cols.data(), y.data());
    EXPECT_LT((y - direct_convolution(s, p, x)).cwiseAbs().maxCoeff(), 1e-12)
        << s.in_channels << "x" << s.height << "x" << s.width << " k" << s.kernel << " s" << s.stride << " p"
        << s.padding;
  }
}

TEST(ConvLayer, Col2imIsTheAdjointOfIm2col) {
  Random rng(12);
  for (const nn::ConvShape& s : test_shapes()) {
    nn::Conv2d<double> conv{s, 0};
    const int batch = 2, n = s.out_height() * s.out_width() * batch;
    const Md x = random_matrix(s.input_size(), batch, rng), c = random_matrix(s.patch_size(), n, rng);
    Md cols(s.patch_size(), n), back(s.input_size(), batch);
    conv.im2col(x.data(), batch, cols.data());
    conv.col2im(c.data(), batch, back.data());
    // <im2col(x), c> = <x, col2im(c)>
    EXPECT_NEAR((cols.array() * c.array()).sum(), (x.array() * back.array()).sum(), 1e-10);
  }
}

TEST(ConvLayer, GradientsMatchFiniteDifferencesForEveryParameterAndInput) {
  Random rng(13);
  for (const nn::ConvShape& s : test_shapes()) {
    nn::Conv2d<double> conv{s, 2};  // a non-zero offset into the flat arrays
    const int batch = 2;
    std::vector<double> p(static_cast<size_t>(conv.parameter_count() + 2));
    for (double& v : p) v = rng.uniform(-1.0, 1.0);
    Md x = random_matrix(s.input_size(), batch, rng);
    const Md weights = random_matrix(s.output_size(), batch, rng);
    const size_t scratch_size = static_cast<size_t>(s.patch_size()) * s.out_height() * s.out_width() * batch;
    std::vector<double> cols(scratch_size), dcols(scratch_size);
    Md y(s.output_size(), batch);
    // A nonlinear loss, so that the check is not exact by linearity alone.
    auto loss = [&] {
      conv.forward(p.data(), x.data(), batch, cols.data(), y.data());
      return (weights.array() * y.array().tanh()).sum();
    };
    loss();
    const Md dy = (weights.array() * (1.0 - y.array().tanh().square())).matrix();
    std::vector<double> g(p.size(), 0.0);
    Md dx(s.input_size(), batch);
    conv.backward(p.data(), g.data(), x.data(), batch, dy.data(), cols.data(), dcols.data(), dx.data());
    EXPECT_EQ(g[0], 0.0);
    EXPECT_EQ(g[1], 0.0);
    double worst = 0.0;
    auto numeric = [&](double& v) {
      const double keep = v;
      v = keep + 1e-6;
      const double up = loss();
      v = keep - 1e-6;
      const double down = loss();
      v = keep;
      return (up - down) / 2e-6;
    };
    for (size_t i = 2; i < p.size(); ++i) {
      worst = std::max(worst, std::abs(g[i] - numeric(p[i])) / std::max(1.0, std::abs(g[i])));
    }
    for (Eigen::Index i = 0; i < x.size(); ++i) {
      worst = std::max(worst, std::abs(dx.data()[i] - numeric(x.data()[i])) / std::max(1.0, std::abs(dx.data()[i])));
    }
    EXPECT_LT(worst, 1e-7) << "shape k" << s.kernel << " s" << s.stride << " p" << s.padding;
  }
}

TEST(ConvEncoderTest, IsSimpleCnnOn64By64) {
  const auto shapes = cnn_layer_shapes(3);
  EXPECT_EQ(shapes[0].out_height(), 15);
  EXPECT_EQ(shapes[1].out_height(), 6);
  EXPECT_EQ(shapes[2].out_height(), 4);
  EXPECT_EQ(shapes[2].output_size(), kCnnOutputSize);
  // 32 x (8 8 3) + 32, 64 x (4 4 32) + 64, 32 x (3 3 64) + 32.
  EXPECT_EQ(cnn_parameter_count(3), 6176 + 32832 + 18464);
  EXPECT_EQ(cnn_parameter_count(4), 8224 + 32832 + 18464);
  EXPECT_EQ(cnn_multiply_adds(3), 32LL * 192 * 225 + 64LL * 512 * 36 + 32LL * 576 * 16);
  NetworkShape n;
  n.image_channels = 3, n.features = 3 * 64 * 64;
  PlannerNetwork<float> net(n, 2, 2);
  EXPECT_EQ(net.parameter_count(), planner_parameter_count(n));
  EXPECT_EQ(net.visual_fc.in, kCnnOutputSize);
  EXPECT_EQ(net.visual_fc.offset, cnn_parameter_count(3));
}

// The whole network with the CNN in front: the gradient of a 3-step segment's loss, on a
// sample of each layer's parameters (a full sweep is 60k parameters).
// With target images too (the image TD-RL), the same CNN also reads the target's image:
// its gradient sums both branches, and the image table gets none.
void check_whole_network_gradient(bool target_images) {
  Random rng(14);
  NetworkShape shape;
  shape.image_channels = 3, shape.features = 3 * 64 * 64;
  shape.visual = 6, shape.word = 4, shape.targets = 6, shape.hidden = 5, shape.time = 3, shape.max_steps = 8;
  shape.actions = 8;
  if (target_images) shape.target_images = true, shape.word = shape.visual;
  const int batch = 2, steps = 3;
  PlannerNetwork<double> net(shape, batch, steps);
  std::vector<double> p(static_cast<size_t>(net.parameter_count()));
  net.initialise(p.data(), 3);
  for (double& v : p) v += rng.uniform(-0.05, 0.05);  // the image table too: "images" near 0
  if (target_images) {
    for (int i = 0; i < net.word_embedding.parameter_count(); ++i) p[static_cast<size_t>(net.word_embedding.offset + i)] = rng.uniform();
  }
  std::vector<Md> images, dlogits, dvalues;
  for (int s = 0; s < steps; ++s) {
    Md x(shape.features, batch);
    for (int i = 0; i < x.size(); ++i) x.data()[i] = rng.uniform();
    images.push_back(x);
    dlogits.push_back(random_matrix(shape.actions, batch, rng));
    dvalues.push_back(random_matrix(1, batch, rng));
  }
  const std::vector<int> target = {1, 4};
  const std::vector<std::uint8_t> reset = {0, 0};
  auto loss = [&] {
    net.begin_segment_zero();
    double l = 0.0;
    for (int s = 0; s < steps; ++s) {
      const std::vector<int> time = {s, s + 1};
      net.forward_step(p.data(), s, images[static_cast<size_t>(s)], target.data(), time.data(), reset.data());
      l += (dlogits[static_cast<size_t>(s)].array() * net.logits(s).array()).sum() +
           (dvalues[static_cast<size_t>(s)].array() * net.values(s).array()).sum();
    }
    return l;
  };
  loss();
  std::vector<double> g(p.size(), 0.0);
  net.backward(p.data(), g.data(), steps, dlogits, dvalues);
  double worst = 0.0;
  int checked = 0;
  auto check = [&](int begin, int end, int count) {
    for (int k = 0; k < count; ++k) {
      const size_t i = static_cast<size_t>(begin + rng.index(end - begin));
      const double keep = p[i];
      p[i] = keep + 1e-6;
      const double up = loss();
      p[i] = keep - 1e-6;
      const double down = loss();
      p[i] = keep;
      const double numeric = (up - down) / 2e-6;
      worst = std::max(worst, std::abs(g[i] - numeric) / std::max(1e-3, std::abs(numeric)));
      ++checked;
    }
  };
  for (const auto& conv : net.cnn->conv) {
    const int weights = conv.shape.out_channels * conv.shape.patch_size();
    check(conv.offset, conv.offset + weights, 40);                                     // weights
    check(conv.offset + weights, conv.offset + conv.parameter_count(), 8);             // biases
  }
  check(net.visual_fc.offset, net.visual_fc.offset + net.visual_fc.parameter_count(), 40);
  check(net.lstm.offset, net.lstm.offset + net.lstm.parameter_count(), 20);
  EXPECT_EQ(checked, 3 * 48 + 60);
  EXPECT_LT(worst, 1e-5);
  if (target_images) {
    for (int i = 0; i < net.word_embedding.parameter_count(); ++i) {
      ASSERT_EQ(g[static_cast<size_t>(net.word_embedding.offset + i)], 0.0) << "the image table is an input";
    }
    // The target branch is live: another image changes the logits.
    loss();
    const Md first = net.logits(0);
    const std::vector<int> other = {2, 5};
    net.begin_segment_zero();
    const std::vector<int> time = {0, 1};
    net.forward_step(p.data(), 0, images[0], other.data(), time.data(), reset.data());
    EXPECT_GT((net.logits(0) - first).cwiseAbs().maxCoeff(), 1e-9);
  }
  // The gradient reaches the first convolution (a dead encoder would give zeros).
  double first = 0.0;
  for (int i = 0; i < net.cnn->conv[0].parameter_count(); ++i) first += std::abs(g[static_cast<size_t>(i)]);
  EXPECT_GT(first, 1e-6);
}

TEST(ConvEncoderTest, WholeNetworkGradientMatchesFiniteDifferences) { check_whole_network_gradient(false); }
TEST(ConvEncoderTest, SiameseTargetImageGradientMatchesFiniteDifferences) { check_whole_network_gradient(true); }

sim::Observation synthetic_frame(std::vector<std::uint8_t>& rgb, std::vector<float>& depth, int W, int H) {
  rgb.resize(static_cast<size_t>(W) * H * 3);
  depth.resize(static_cast<size_t>(W) * H);
  for (int v = 0; v < H; ++v) {
    for (int u = 0; u < W; ++u) {
      const size_t i = static_cast<size_t>(v) * W + u;
      rgb[3 * i] = static_cast<std::uint8_t>(u % 256);
      rgb[3 * i + 1] = static_cast<std::uint8_t>((7 * v) % 256);
      rgb[3 * i + 2] = static_cast<std::uint8_t>((u * v) % 251);
      depth[i] = (u + v) % 9 == 0 ? 0.0f : 0.5f + 0.01f * static_cast<float>(u % 700);  // holes
    }
  }
  sim::Observation o;
  o.width = W, o.height = H;
  o.rgb = rgb;
  o.depth = depth;
  return o;
}

TEST(ImageObservation, IsTheBlockMeanRoundedToBytes) {
  std::vector<std::uint8_t> rgb;
  std::vector<float> depth;
  const int W = 300, H = 300;
  const sim::Observation o = synthetic_frame(rgb, depth, W, H);
  std::vector<float> image(4 * 64 * 64, -1.0f), rgb_only(3 * 64 * 64, -1.0f);
  encode_image(o, 4, image.data());
  encode_image(o, 3, rgb_only.data());
  double worst = 0.0;
  for (int y = 0; y < 64; ++y) {
    for (int x = 0; x < 64; ++x) {
      // Output pixel (x, y) averages source columns [x W / 64, (x + 1) W / 64), rows alike.
      double sum[4] = {0, 0, 0, 0};
      int n = 0;
      for (int v = y * H / 64; v < (y + 1) * H / 64; ++v) {
        for (int u = x * W / 64; u < (x + 1) * W / 64; ++u, ++n) {
          const size_t i = static_cast<size_t>(v) * W + u;
          for (int c = 0; c < 3; ++c) sum[c] += rgb[3 * i + c] / 255.0;
          sum[3] += (depth[i] > 0.0f ? std::min(depth[i], 5.0f) : 5.0f) / 5.0;
        }
      }
      ASSERT_TRUE(n == 16 || n == 20 || n == 25);
      for (int c = 0; c < 4; ++c) {
        const float got = image[static_cast<size_t>(c + 4 * (x + 64 * y))];
        worst = std::max(worst, std::abs(got - sum[c] / n));
        EXPECT_EQ(image_byte_value(image_value_byte(got)), got) << "not a multiple of 1/255";
        if (c < 3) {
          EXPECT_EQ(rgb_only[static_cast<size_t>(c + 3 * (x + 64 * y))], got);
        }
      }
    }
  }
  EXPECT_LE(worst, 0.5 / 255.0 + 1e-6);  // the rounding to bytes, no more
  // Bytes round-trip exactly for every value.
  for (int b = 0; b < 256; ++b) EXPECT_EQ(image_value_byte(image_byte_value(static_cast<std::uint8_t>(b))), b);
  EXPECT_EQ(image_encoder_channels(5), 3);
  EXPECT_EQ(image_encoder_channels(6), 4);
  EXPECT_EQ(image_encoder_channels(1), 0);
}

TEST(CnnPlannerModelFile, IsFormat2AndRoundTripsAndFormat1StillReads) {
  train::PlannerConfig config;
  config.encoder = kRgbImageEncoderVersion;
  config.network.visual = 16, config.network.word = 8, config.network.hidden = 12, config.network.time = 4;
  const PlannerModel m = train::initial_planner_model(config, "00112233aabbccdd");
  EXPECT_EQ(m.shape.image_channels, 3);
  EXPECT_EQ(m.shape.features, 3 * 64 * 64);
  EXPECT_EQ(m.header()["format_version"], 2);
  EXPECT_EQ(m.header()["network"]["image_channels"], 3);
  const auto path = scratch("cnn.bin");
  save_planner_model(path, m);
  const PlannerModel back = load_planner_model(path);
  EXPECT_TRUE(back.shape == m.shape);
  EXPECT_EQ(back.parameters, m.parameters);
  // The fixed-feature planners are still written as format 1, and read.
  train::PlannerConfig fixed = config;
  fixed.encoder = 1;
  const PlannerModel f1 = train::initial_planner_model(fixed, "00112233aabbccdd");
  EXPECT_EQ(f1.header()["format_version"], 1);
  EXPECT_FALSE(f1.header()["network"].contains("image_channels"));
  // A format-1 header cannot carry the CNN; a CNN encoder without its channels is refused.
  FloatArrayFile f;
  f.header = m.header();
  f.header["format_version"] = 1;
  f.arrays.emplace_back("parameters", m.parameters);
  write_float_array_file(path, "AOSPLNR1", f);
  EXPECT_EQ(expect_input_error([&] { load_planner_model(path); }),
            path.string() + ": field 'network.image_channels': needs format version 2, the file is version 1");
  f.header = m.header();
  f.header["network"].erase("image_channels");
  write_float_array_file(path, "AOSPLNR1", f);
  EXPECT_EQ(expect_input_error([&] { load_planner_model(path); }),
            path.string() + ": field 'network.image_channels': must be 3 for encoder version 5, got 0");
  // The shipped fixed-feature planner (format 1) still loads.
  EXPECT_EQ(load_planner_model(std::filesystem::path(AOS_SOURCE_DIR) / "models" / "planner.bin").shape.image_channels, 0);
}

TEST(CnnPlannerConfig, EncoderFiveAndSixSelectTheCnnAndChangeTheHash) {
  const train::PlannerConfig base;
  train::PlannerConfig rgb = base, rgbd = base;
  rgb.encoder = 5, rgbd.encoder = 6;
  EXPECT_EQ(rgb.shape().image_channels, 3);
  EXPECT_EQ(rgbd.shape().image_channels, 4);
  EXPECT_EQ(base.shape().image_channels, 0);
  EXPECT_NE(rgb.canonical().find("image_channels=3"), std::string::npos);
  EXPECT_EQ(base.canonical().find("image_channels"), std::string::npos);
  EXPECT_NE(rgb.canonical(), rgbd.canonical());
  const train::PlannerConfig shipped =
      train::load_planner_config(std::filesystem::path(AOS_SOURCE_DIR) / "configs" / "planner_cnn.yaml");
  EXPECT_EQ(shipped.encoder, 5);
  EXPECT_EQ(expect_input_error([] { train::parse_planner_config("encoder: 7\n", "c.yaml"); }).rfind("c.yaml: key 'encoder'", 0),
            0u);
}


// Occlusion maps against the network run by hand: a patch covering the whole image drops
// p(action) by p(image) - p(mean image) everywhere; a corner pixel is covered by one patch.
TEST(OcclusionMapTest, MatchesTheNetworkRunOnTheOccludedImages) {
  train::PlannerConfig config;
  config.encoder = kRgbImageEncoderVersion;
  config.network.visual = 16, config.network.word = 8, config.network.hidden = 12, config.network.time = 4;
  const PlannerModel m = train::initial_planner_model(config, "h");
  Random rng(21);
  std::vector<float> image(static_cast<size_t>(m.shape.features));
  for (size_t i = 0; i < image.size(); ++i) image[i] = image_byte_value(static_cast<std::uint8_t>(rng.index(256)));
  const Eigen::VectorXf h = Eigen::VectorXf::Random(m.shape.hidden), c = Eigen::VectorXf::Random(m.shape.hidden);
  const int target = 2, time = 3, action = 4;
  auto p_action = [&](const std::vector<float>& x) {
    PlannerNetwork<float> net(m.shape, 1, 1);
    const std::uint8_t reset = 0;
    net.begin_segment(h, c);
    net.forward_step(m.parameters.data(), 0, Eigen::Map<const Eigen::VectorXf>(x.data(), m.shape.features), &target, &time, &reset);
    const Eigen::VectorXf z = net.logits(0).col(0);
    return std::exp(z[action] - z.maxCoeff()) / (z.array() - z.maxCoeff()).exp().sum();
  };
  auto occluded = [&](int x0, int y0, int side) {
    std::vector<float> out = image;
    float mean[3] = {0, 0, 0};
    for (int i = 0; i < 64 * 64; ++i) {
      for (int k = 0; k < 3; ++k) mean[k] += image[static_cast<size_t>(3 * i + k)] / (64.0f * 64.0f);
    }
    for (int y = y0; y < y0 + side; ++y) {
      for (int x = x0; x < x0 + side; ++x) {
        for (int k = 0; k < 3; ++k) out[static_cast<size_t>(3 * (x + 64 * y) + k)] = mean[k];
      }
    }
    return out;
  };
  const float base = p_action(image);
  const OcclusionMap whole = occlusion_map(m, image.data(), target, h, c, time, action, {64, 1});
  EXPECT_NEAR(whole.probability, base, 1e-6);
  const float drop = base - p_action(occluded(0, 0, 64));
  EXPECT_GT(std::abs(drop), 1e-6) << "the test needs an image that matters";
  EXPECT_LT((whole.drop.array() - drop).abs().maxCoeff(), 1e-5);
  const OcclusionMap fine = occlusion_map(m, image.data(), target, h, c, time, action, {12, 4});
  EXPECT_NEAR(fine.drop(0, 0), base - p_action(occluded(0, 0, 12)), 1e-5);
  EXPECT_NEAR(fine.drop(63, 63), base - p_action(occluded(52, 52, 12)), 1e-5);
  // Pixel (4, 0) is under the patches at x = 0 and x = 4 of the top row: their mean.
  EXPECT_NEAR(fine.drop(0, 4), base - 0.5f * (p_action(occluded(0, 0, 12)) + p_action(occluded(4, 0, 12))), 1e-5);
  // A planner without the CNN has no image to occlude.
  train::PlannerConfig fixed = config;
  fixed.encoder = 1;
  const PlannerModel f = train::initial_planner_model(fixed, "h");
  EXPECT_EQ(expect_input_error([&] { occlusion_map(f, image.data(), target, h, c, time, action); }),
            "occlusion maps: the planner has no CNN encoder (encoder version 1; the CNN's are 5 and 6)");
}

}  // namespace
}  // namespace aos::plan
