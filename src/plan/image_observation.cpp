#include "src/plan/image_observation.h"

#include <algorithm>
#include <array>
#include <cmath>

#include "src/common/error.h"
#include "src/plan/conv_encoder.h"

namespace aos::plan {

namespace {

constexpr int N = kCnnImageSize;
constexpr float kDepthRangeM = 5.0f;

// The source pixels [begin[i], begin[i + 1]) that output pixel i averages.
std::array<int, N + 1> blocks(int size) {
  std::array<int, N + 1> b{};
  for (int i = 0; i <= N; ++i) b[static_cast<size_t>(i)] = static_cast<int>(static_cast<long long>(i) * size / N);
  return b;
}

float quantised(float v) { return static_cast<float>(std::lround(std::clamp(v, 0.0f, 1.0f) * 255.0f)) * (1.0f / 255.0f); }

}  // namespace

int image_encoder_channels(int version) {
  if (version == kRgbImageEncoderVersion) return 3;
  if (version == kRgbdImageEncoderVersion) return 4;
  return 0;
}

void encode_image(const sim::Observation& o, int channels, float* out) {
  AOS_DEMAND(channels == 3 || channels == 4);
  const int W = o.width, H = o.height;
  AOS_DEMAND(W >= N && H >= N && o.rgb.size() == static_cast<size_t>(W) * H * 3 &&
             o.depth.size() == static_cast<size_t>(W) * H);
  const std::array<int, N + 1> bx = blocks(W), by = blocks(H);
  for (int y = 0; y < N; ++y) {
    for (int x = 0; x < N; ++x) {
      std::uint32_t r = 0, g = 0, b = 0;
      double depth = 0.0;
      const int x0 = bx[static_cast<size_t>(x)], x1 = bx[static_cast<size_t>(x) + 1];
      const int y0 = by[static_cast<size_t>(y)], y1 = by[static_cast<size_t>(y) + 1];
      for (int v = y0; v < y1; ++v) {
        const std::uint8_t* px = o.rgb.data() + (static_cast<size_t>(v) * W + x0) * 3;
        const float* d = o.depth.data() + static_cast<size_t>(v) * W + x0;
        for (int u = 0; u < x1 - x0; ++u) {
          r += px[3 * u], g += px[3 * u + 1], b += px[3 * u + 2];
          if (channels == 4) {
            const float z = d[u];
            depth += (z > 0.0f && z < kDepthRangeM) ? z : kDepthRangeM;
          }
        }
      }
      const float inverse = 1.0f / static_cast<float>((x1 - x0) * (y1 - y0));
      float* p = out + static_cast<size_t>(channels) * (x + static_cast<size_t>(N) * y);
      p[0] = quantised(static_cast<float>(r) * inverse * (1.0f / 255.0f));
      p[1] = quantised(static_cast<float>(g) * inverse * (1.0f / 255.0f));
      p[2] = quantised(static_cast<float>(b) * inverse * (1.0f / 255.0f));
      if (channels == 4) p[3] = quantised(static_cast<float>(depth) * inverse / kDepthRangeM);
    }
  }
}

}  // namespace aos::plan
