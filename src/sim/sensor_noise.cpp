#include "src/sim/sensor_noise.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <mutex>

#include "src/common/error.h"
#include "src/common/hot_loops.h"
#include "src/common/random.h"

namespace aos::sim {

namespace {

constexpr std::uint32_t kTableBits = 18;
constexpr std::uint32_t kTableMask = (1u << kTableBits) - 1;

std::vector<float> make_normal_table() {
  std::vector<float> table(1u << kTableBits);
  Random rng(0x5E1505);
  for (size_t i = 0; i < table.size(); i += 2) {
    const double u1 = 1.0 - rng.uniform(), u2 = rng.uniform();  // u1 in (0, 1]
    const double r = std::sqrt(-2.0 * std::log(u1)), a = 6.283185307179586 * u2;
    table[i] = static_cast<float>(r * std::cos(a));
    table[i + 1] = static_cast<float>(r * std::sin(a));
  }
  return table;
}

// rgb += noise (whole levels), clipped to 0..255, over a run that does not wrap the table.
AOS_HOT_LOOPS void add_rgb_noise_run(std::uint8_t* __restrict rgb, size_t n, const std::int8_t* __restrict noise) {
  for (size_t i = 0; i < n; ++i) {
    const int v = static_cast<int>(rgb[i]) + noise[i];
    rgb[i] = static_cast<std::uint8_t>(v < 0 ? 0 : (v > 255 ? 255 : v));
  }
}

// The same over the whole image from table offset `offset`, in runs that do not wrap.
void add_rgb_noise(std::uint8_t* rgb, size_t n, const std::int8_t* levels, std::uint32_t offset) {
  for (size_t done = 0; done < n;) {
    const size_t run = std::min<size_t>(n - done, (kTableMask + 1) - offset);
    add_rgb_noise_run(rgb + done, run, levels + offset);
    done += run, offset = 0;
  }
}

// scale * table[i], rounded to a whole number in -127..127, per table entry: made once per
// process and scale, shared by every SensorNoise (read only once made).
const std::int8_t* rounded_table(std::span<const float> table, float scale) {
  static std::mutex mutex;
  static std::map<float, std::vector<std::int8_t>> made;
  const std::lock_guard<std::mutex> lock(mutex);
  std::vector<std::int8_t>& out = made[scale];
  if (out.empty()) {
    out.resize(table.size());
    for (size_t i = 0; i < table.size(); ++i) {
      out[i] = static_cast<std::int8_t>(std::clamp(std::lround(scale * table[i]), -127L, 127L));
    }
  }
  return out.data();
}

// True where a 4-neighbour of pixel (u, v) returns and is nearer than `keep` of its depth d.
inline bool behind_edge(const float* depth, int w, int h, int u, int v, float d, float keep) {
  const size_t i = static_cast<size_t>(v) * w + u;
  const float edge = keep * d;
  const float left = depth[u > 0 ? i - 1 : i], right = depth[u + 1 < w ? i + 1 : i];
  const float up = depth[v > 0 ? i - w : i], down = depth[v + 1 < h ? i + w : i];
  return (left > 0.0f && left < edge) | (right > 0.0f && right < edge) | (up > 0.0f && up < edge) |
         (down > 0.0f && down < edge);
}

}  // namespace

std::span<const float> normal_table() {
  static const std::vector<float> table = make_normal_table();
  return table;
}

void SensorNoise::apply(std::uint64_t seed, std::uint64_t step, int width, int height, std::span<std::uint8_t> rgb,
                        std::span<float> depth) {
  const size_t pixels = static_cast<size_t>(width) * height;
  AOS_DEMAND(rgb.size() == 3 * pixels && depth.size() == pixels);
  const float m = static_cast<float>(options_.noise_multiplier);
  if (!(m > 0.0f)) return;
  const std::span<const float> table = normal_table();
  Random rng(mix_seed(seed, step));
  const auto offset = [&] { return static_cast<std::uint32_t>(rng.next() & kTableMask); };
  const std::uint32_t rgb_offset = offset(), jitter_x = offset(), jitter_y = offset(), disparity = offset();

  const float rgb_scale = static_cast<float>(options_.rgb_sigma * options_.rgb_intensity) * m * 255.0f;
  const float jitter = static_cast<float>(options_.depth_pixel_jitter_px) * m;
  if (rgb_scale != levels_scale_) levels_ = rounded_table(table, rgb_scale), levels_scale_ = rgb_scale;
  if (jitter != shifts_jitter_) shifts_ = rounded_table(table, jitter), shifts_jitter_ = jitter;
  add_rgb_noise(rgb.data(), rgb.size(), levels_, rgb_offset);

  clean_.assign(depth.begin(), depth.end());
  const float ratio = static_cast<float>(options_.discontinuity_ratio), keep = 1.0f - ratio;
  const float sigma = static_cast<float>(options_.depth_disparity_sigma) * m;
  const float max_depth = static_cast<float>(options_.depth_max_m);
  const float levels = 8.0f / m;  // quantisation levels per disparity unit
  const float* clean = clean_.data();
  const std::int8_t* shift = shifts_;
  const float* normal = table.data();
  // As Redwood's model: the noise is drawn at half resolution (the even pixels), each
  // value filling its 2 x 2 block.
  for (int v = 0; v < height; v += 2) {
    for (int u = 0; u < width; u += 2) {
      const size_t i = static_cast<size_t>(v) * width + u;
      // The pixel reads a shifted pixel of the clean image.
      const int su = std::clamp(u + shift[(jitter_x + i) & kTableMask], 0, width - 1);
      const int sv = std::clamp(v + shift[(jitter_y + i) & kTableMask], 0, height - 1);
      const size_t s = static_cast<size_t>(sv) * width + su;
      const float d = clean[s];
      const bool returns = d > 0.0f && d < max_depth && !(ratio > 0.0f && behind_edge(clean, width, height, su, sv, d, keep));
      // Disparity noise, then round(x) for x > 0 as the truncation of x + 1/2 (a
      // non-positive x has no return); branch-free: the noise makes branches unpredictable.
      // The quantisation step (1/8 disparity unit) scales with the multiplier too, so that
      // the depth tends to the clean one as it goes to 0 (at 1: Redwood's exactly).
      const float x = (kRedwoodDisparity / (returns ? d : 1.0f) + sigma * normal[(disparity + i) & kTableMask]) * levels;
      const int q = x > 0.5f ? static_cast<int>(x + 0.5f) : 0;
      const float noisy = kRedwoodDisparity * levels / static_cast<float>(q > 0 ? q : 1);
      const float out = returns && q > 0 && noisy < max_depth ? noisy : 0.0f;
      depth[i] = out;
      if (u + 1 < width) depth[i + 1] = out;
      if (v + 1 < height) {
        depth[i + width] = out;
        if (u + 1 < width) depth[i + width + 1] = out;
      }
    }
  }
}

}  // namespace aos::sim
