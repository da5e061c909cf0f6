#include "src/detect/pixel_loops.h"

#include <algorithm>
#include <cmath>

#include "src/common/hot_loops.h"

namespace aos::detect::pixel_loops {

namespace {

// The body of join_flags, once for each rule; inlined into each of its target clones, so
// that the AVX2 clone vectorises it. The flag stays one expression of both rules: with the
// sharp-crease test under `if constexpr`, GCC 12 left the loop without it scalar
// (measured: +30 % on world 1's proposals).
template <bool kSharp>
[[gnu::always_inline]] inline void join_flags_body(const float* __restrict X, const float* __restrict Y,
                                                   const float* __restrict Z, const float* __restrict NX,
                                                   const float* __restrict NY, const float* __restrict NZ,
                                                   const float* __restrict depth,
                                                   const std::uint8_t* __restrict candidate, size_t begin,
                                                   size_t end, size_t stride, const JoinParameters& p,
                                                   std::uint8_t* __restrict flags) {
  for (size_t b = begin; b < end; ++b) {
    const size_t a = b - stride;
    const float z = depth[a];
    const float dx = X[b] - X[a], dy = Y[b] - Y[a], dz = Z[b] - Z[a];
    const float gap = p.gap_m + p.gap_per_m * z;
    const float tol = p.tolerance_m + p.tolerance_per_m * z;
    const float along_a = NX[a] * dx + NY[a] * dy + NZ[a] * dz;
    const float along_b = NX[b] * dx + NY[b] * dy + NZ[b] * dz;
    const bool near = !(dx * dx + dy * dy + dz * dz > gap * gap);
    // A sharp crease joins only when convex by a margin: (n_a - n_b) . (p_a - p_b) > tol.
    // Points on a concave crease's line sit on both planes and give ~0 there. Without the
    // rule (kSharp false) both are dead code.
    const bool sharp = NX[a] * NX[b] + NY[a] * NY[b] + NZ[a] * NZ[b] < p.sharp_cos;
    const bool convex = along_b - along_a > tol;
    flags[b] = static_cast<std::uint8_t>(candidate[a] & candidate[b] & near & (along_a < tol) & (-along_b < tol) &
                                         (!kSharp | !sharp | convex));
  }
}

// The edge-aware sums of one window offset: for i in [lo, hi), y[i] (a neighbour of z[i])
// counts when it has depth within `ratio` of z[i]'s.
[[gnu::always_inline]] inline void add_near(const float* __restrict z, const float* __restrict y, int lo, int hi,
                                            float ratio, float* __restrict sum, float* __restrict near_count) {
  for (int i = lo; i < hi; ++i) {
    const bool near = (y[i] > 0.0f) & (std::abs(y[i] - z[i]) <= ratio * z[i]);
    sum[i] += near ? y[i] : 0.0f;
    near_count[i] += near ? 1.0f : 0.0f;
  }
}

// out[i] = the mean of the near neighbours, or z[i] itself when it has no depth.
[[gnu::always_inline]] inline void write_means(const float* __restrict z, const float* __restrict sum,
                                               const float* __restrict near_count, int len, float* __restrict out) {
  for (int i = 0; i < len; ++i) out[i] = z[i] > 0.0f ? sum[i] / near_count[i] : z[i];
}

}  // namespace

AOS_HOT_LOOPS void join_flags(const float* __restrict X, const float* __restrict Y, const float* __restrict Z,
                              const float* __restrict NX, const float* __restrict NY, const float* __restrict NZ,
                              const float* __restrict depth, const std::uint8_t* __restrict candidate, size_t begin,
                              size_t end, size_t stride, const JoinParameters& p, std::uint8_t* __restrict flags) {
  if (p.sharp_cos < -1.0f)
    join_flags_body<false>(X, Y, Z, NX, NY, NZ, depth, candidate, begin, end, stride, p, flags);
  else
    join_flags_body<true>(X, Y, Z, NX, NY, NZ, depth, candidate, begin, end, stride, p, flags);
}

AOS_HOT_LOOPS void mark_structure(const float* __restrict Y, const float* __restrict NY,
                                  const std::uint8_t* __restrict valid, size_t n, float floor_h, float ceiling_h,
                                  std::uint8_t* __restrict structure) {
  for (size_t i = 0; i < n; ++i) {
    const bool ceiling = (Y[i] > ceiling_h) & ((NY[i] < -0.9f) | (valid[i] != 2));
    structure[i] = static_cast<std::uint8_t>((valid[i] == 0) | (Y[i] < floor_h) | ceiling);
  }
}

AOS_HOT_LOOPS size_t collect_unreliable(const std::uint8_t* __restrict structure, const std::uint8_t* __restrict valid,
                                        size_t n, int* __restrict out) {
  size_t count = 0;
  for (size_t i = 0; i < n; ++i) {
    out[count] = static_cast<int>(i);
    count += static_cast<size_t>((structure[i] == 0) & (valid[i] == 1));
  }
  return count;
}

AOS_HOT_LOOPS void mark_candidates(const std::uint8_t* __restrict structure, const std::uint8_t* __restrict valid,
                                   size_t n, std::uint8_t* __restrict candidate) {
  for (size_t i = 0; i < n; ++i) candidate[i] = static_cast<std::uint8_t>((valid[i] == 2) & (structure[i] == 0));
}

AOS_HOT_LOOPS void mark_loose(const std::uint8_t* __restrict structure, const std::uint8_t* __restrict valid,
                              const int* __restrict segment, size_t n, std::uint8_t* __restrict loose) {
  for (size_t i = 0; i < n; ++i)
    loose[i] = static_cast<std::uint8_t>((structure[i] == 0) & (valid[i] != 0) & (segment[i] < 0));
}

AOS_HOT_LOOPS void run_terms(const float* __restrict X, const float* __restrict Y, const float* __restrict Z,
                             const float* __restrict NX, const float* __restrict NY, const float* __restrict NZ,
                             const float* __restrict depth, size_t first, int count, float cx, float cy, float cz,
                             float f2, float* __restrict area, double* __restrict normal_xz) {
  for (int k = 0; k < count; ++k) {
    const size_t i = first + static_cast<size_t>(k);
    const float rx = X[i] - cx, ry = Y[i] - cy, rz = Z[i] - cz;
    const float dot = NX[i] * rx + (NY[i] * ry + NZ[i] * rz);
    const float cos_incidence = std::abs(dot) / std::sqrt(rx * rx + (ry * ry + rz * rz));
    const float z = depth[i];
    area[k] = z * z / f2 / std::max(cos_incidence, 0.2f);
    const double hx = NX[i], hz = NZ[i];
    normal_xz[k] = std::sqrt(hx * hx + hz * hz);
  }
}

AOS_HOT_LOOPS void smooth_depth(const float* __restrict in, float* __restrict rows, float* __restrict out, int width,
                                int height, int r, float ratio) {
  constexpr int kChunk = 256;  // pixels summed at once, on the stack
  float sum[kChunk], near_count[kChunk];
  // Rows: the stretch is a chunk of the row itself; window offset d reads it d pixels on.
  for (int v = 0; v < height; ++v) {
    const float* line = in + static_cast<size_t>(v) * width;
    for (int a0 = 0; a0 < width; a0 += kChunk) {
      const int len = std::min(kChunk, width - a0);
      const float* z = line + a0;
      std::fill_n(sum, len, 0.0f), std::fill_n(near_count, len, 0.0f);
      for (int d = -r; d <= r; ++d)
        add_near(z, z + d, std::max(0, -d - a0), std::min(len, width - d - a0), ratio, sum, near_count);
      write_means(z, sum, near_count, len, rows + static_cast<size_t>(v) * width + a0);
    }
  }
  // Columns: pixel v of neighbouring columns is a stretch of row v; window row k reads row k.
  for (int v = 0; v < height; ++v) {
    for (int c0 = 0; c0 < width; c0 += kChunk) {
      const int len = std::min(kChunk, width - c0);
      const float* z = rows + static_cast<size_t>(v) * width + c0;
      std::fill_n(sum, len, 0.0f), std::fill_n(near_count, len, 0.0f);
      for (int k = std::max(0, v - r); k <= std::min(height - 1, v + r); ++k)
        add_near(z, rows + static_cast<size_t>(k) * width + c0, 0, len, ratio, sum, near_count);
      write_means(z, sum, near_count, len, out + static_cast<size_t>(v) * width + c0);
    }
  }
}

AOS_HOT_LOOPS void near_links(const float* __restrict X, const float* __restrict Y, const float* __restrict Z,
                              const float* __restrict depth, size_t begin, size_t end, std::ptrdiff_t offset,
                              float gap_m, float gap_per_m, std::uint8_t bit, std::uint8_t* __restrict near) {
  for (size_t i = begin; i < end; ++i) {
    const size_t j = static_cast<size_t>(static_cast<std::ptrdiff_t>(i) + offset);
    const float dx = X[j] - X[i], dy = Y[j] - Y[i], dz = Z[j] - Z[i];
    const float d2 = dx * dx + (dy * dy + dz * dz);
    const float gap = gap_m + gap_per_m * depth[i];
    near[i] |= static_cast<std::uint8_t>(!(d2 > gap * gap) ? bit : 0);
  }
}

}  // namespace aos::detect::pixel_loops
