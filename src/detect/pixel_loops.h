#pragma once
// The proposals' per-pixel loops (docs/detector.md, "How the per-pixel work is laid out"):
// branch-free passes over FramePoints' arrays and the per-pixel flags that compile for AVX2
// as well as the x86-64 baseline (AOS_HOT_LOOPS) with the same bits. Internal to
// ProposalGenerator (src/detect/proposals.cpp); pointers index pixels in row-major order.

#include <cstddef>
#include <cstdint>

namespace aos::detect::pixel_loops {

struct JoinParameters {
  float gap_m, gap_per_m, tolerance_m, tolerance_per_m;
  /// cos of ProposalOptions::sharp_crease_deg; -2 (no pair is sharp) when off.
  float sharp_cos = -2.0f;
};

// flags[b] = 1 when pixel b joins pixel a = b - stride, for b in [begin, end). The loop is
// compiled with and without the sharp-crease rule, so that the models without it pay
// nothing for it (measured: 2-8 % of the proposals' time in one loop).
void join_flags(const float* __restrict X, const float* __restrict Y, const float* __restrict Z,
                const float* __restrict NX, const float* __restrict NY, const float* __restrict NZ,
                const float* __restrict depth, const std::uint8_t* __restrict candidate, size_t begin, size_t end,
                size_t stride, const JoinParameters& p, std::uint8_t* __restrict flags);

// structure[i] = 1 for the floor, by height alone (a pixel next to a crease has no reliable
// normal, and nothing the agent looks for is thinner than a few millimetres above it), the
// ceiling by height and a downward (or unreliable) normal, and pixels without a normal.
void mark_structure(const float* __restrict Y, const float* __restrict NY, const std::uint8_t* __restrict valid,
                    size_t n, float floor_h, float ceiling_h, std::uint8_t* __restrict structure);

// Writes the indices of the pixels that are not structure and have an unreliable normal
// (valid 1) to out, in order, and returns their count: a compaction without branches.
size_t collect_unreliable(const std::uint8_t* __restrict structure, const std::uint8_t* __restrict valid, size_t n,
                          int* __restrict out);

// candidate[i] = 1 for a pixel with a reliable normal that is not structure.
void mark_candidates(const std::uint8_t* __restrict structure, const std::uint8_t* __restrict valid, size_t n,
                     std::uint8_t* __restrict candidate);

// loose[i] = 1 for a pixel with depth and a normal that is not structure and in no segment:
// the pixels small_part_segments grows components from.
void mark_loose(const std::uint8_t* __restrict structure, const std::uint8_t* __restrict valid,
                const int* __restrict segment, size_t n, std::uint8_t* __restrict loose);

// The terms of accumulate_stats that need a division or a square root, for one run of
// pixels [first, first + count), into area[k] and normal_xz[k]: a loop that vectorises,
// before the run's sums add them in order. The same operations, in the same order, as
// Eigen's dot() and squaredNorm() on the pixel's vectors (a0 + (a1 + a2)).
void run_terms(const float* __restrict X, const float* __restrict Y, const float* __restrict Z,
               const float* __restrict NX, const float* __restrict NY, const float* __restrict NZ,
               const float* __restrict depth, size_t first, int count, float cx, float cy, float cz, float f2,
               float* __restrict area, double* __restrict normal_xz);

// The edge-aware mean of ProposalOptions::depth_smoothing_px over a width x height depth
// image, along the rows into `rows` and then along the columns of `rows` into `out`: a
// pixel's mean is over the pixels at most r from it in the line whose depth is within
// `ratio` of its own (the pixel itself when it has no depth). The window's offsets are the
// outer loop and the pixels the inner, over contiguous memory, so that it vectorises; each
// pixel's terms are still added in increasing offset.
void smooth_depth(const float* __restrict in, float* __restrict rows, float* __restrict out, int width, int height,
                  int r, float ratio);

// near[i] |= bit when pixel i's world point is within the 3D gap (gap_m + gap_per_m *
// depth[i]) of pixel i + offset's, for i in [begin, end): the test of small_part_segments,
// with FramePoints::distance2's arithmetic (Eigen's squaredNorm: x^2 + (y^2 + z^2)).
void near_links(const float* __restrict X, const float* __restrict Y, const float* __restrict Z,
                const float* __restrict depth, size_t begin, size_t end, std::ptrdiff_t offset, float gap_m,
                float gap_per_m, std::uint8_t bit, std::uint8_t* __restrict near);

}  // namespace aos::detect::pixel_loops
