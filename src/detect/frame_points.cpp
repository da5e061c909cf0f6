#include "src/detect/frame_points.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>

#include "src/common/hot_loops.h"

namespace aos::detect {

namespace {

constexpr float kStraightSine2 = 0.087f * 0.087f;  // (sin 5 deg)^2

// Squared sine of the turn between two successive steps a = p1 - p0, b = p2 - p1 (0 on a
// plane: a pixel row samples a straight line of it), or 2 when either step is missing
// (NaN) or longer than sqrt(max2). Plain floats so that the row loops vectorise.
// b where take_b is 1, else a: a bitwise select, so that loops using it have no branch.
inline float blend(std::uint32_t take_b, float a, float b) {
  std::uint32_t ia, ib;
  std::memcpy(&ia, &a, sizeof ia);
  std::memcpy(&ib, &b, sizeof ib);
  const std::uint32_t mask = 0u - take_b;
  const std::uint32_t r = (ib & mask) | (ia & ~mask);
  float out;
  std::memcpy(&out, &r, sizeof out);
  return out;
}

inline float turn(float ax, float ay, float az, float bx, float by, float bz, float max2) {
  const float la = ax * ax + ay * ay + az * az, lb = bx * bx + by * by + bz * bz;
  const float cx = ay * bz - az * by, cy = az * bx - ax * bz, cz = ax * by - ay * bx;
  // Unconditional division and bitwise ands, so that the loop has no branch and vectorises
  // (a division under a condition cannot be speculated with trapping math).
  const float q = (cx * cx + cy * cy + cz * cz) / (la * lb);
  const bool ok = (la <= max2) & (lb <= max2) & (la > 0.0f) & (lb > 0.0f);
  return ok ? q : 2.0f;
}

// One row of interior normals (pixels with two neighbours on every side); restrict
// pointers, so that the loop vectorises.
AOS_HOT_LOOPS void interior_normals_row(const float* __restrict X, const float* __restrict Y, const float* __restrict Z,
                          const float* __restrict TU, const float* __restrict TV, const float* __restrict depth,
                          float* __restrict NX, float* __restrict NY, float* __restrict NZ, float* __restrict VF,
                          size_t row, int w, float skip, float tx, float ty, float tz) {
  for (int u = 2; u + 2 < w; ++u) {
    const size_t i = row + u;
    const float z = depth[i];
    const float m = 0.1f * z + 0.05f, max2 = m * m;
    // Horizontal: the next and previous steps, usable if not too long (NaN: no depth).
    const float nxu = X[i + 1] - X[i], nyu = Y[i + 1] - Y[i], nzu = Z[i + 1] - Z[i];
    const float pxu = X[i] - X[i - 1], pyu = Y[i] - Y[i - 1], pzu = Z[i] - Z[i - 1];
    const float tn_u = TU[i], tp_u = TU[i - 2];  // loaded unconditionally
    const float en_u = blend(!(nxu * nxu + nyu * nyu + nzu * nzu <= max2), tn_u, 3.0f);
    const float ep_u = blend(!(pxu * pxu + pyu * pyu + pzu * pzu <= max2), tp_u, 3.0f);
    const std::uint32_t prev_u = ep_u < en_u;
    const float eu = blend(prev_u, en_u, ep_u);
    const float ux = blend(prev_u, nxu, pxu), uy = blend(prev_u, nyu, pyu), uz = blend(prev_u, nzu, pzu);
    // Vertical.
    const size_t up = i - w, down = i + w;
    const float nxv = X[down] - X[i], nyv = Y[down] - Y[i], nzv = Z[down] - Z[i];
    const float pxv = X[i] - X[up], pyv = Y[i] - Y[up], pzv = Z[i] - Z[up];
    const float tn_v = TV[i], tp_v = TV[i - 2 * w];
    const float en_v = blend(!(nxv * nxv + nyv * nyv + nzv * nzv <= max2), tn_v, 3.0f);
    const float ep_v = blend(!(pxv * pxv + pyv * pyv + pzv * pzv <= max2), tp_v, 3.0f);
    const std::uint32_t prev_v = ep_v < en_v;
    const float ev = blend(prev_v, en_v, ep_v);
    const float vx = blend(prev_v, nxv, pxv), vy = blend(prev_v, nyv, pyv), vz = blend(prev_v, nzv, pzv);
    // The normal, facing the camera.
    float nx = uy * vz - uz * vy, ny = uz * vx - ux * vz, nz = ux * vy - uy * vx;
    const float len2 = nx * nx + ny * ny + nz * nz;
    const float inv = 1.0f / std::sqrt(len2);
    nx *= inv, ny *= inv, nz *= inv;
    const std::uint32_t flip = nx * (tx - X[i]) + ny * (ty - Y[i]) + nz * (tz - Z[i]) < 0.0f;
    nx = blend(flip, nx, -nx), ny = blend(flip, ny, -ny), nz = blend(flip, nz, -nz);
    const std::uint32_t bad = static_cast<std::uint32_t>(!(z > 0.0f)) | static_cast<std::uint32_t>(!(Y[i] >= skip)) |
                              static_cast<std::uint32_t>(!(eu <= 2.5f)) | static_cast<std::uint32_t>(!(ev <= 2.5f)) |
                              static_cast<std::uint32_t>(!(len2 > 1e-24f));
    NX[i] = blend(bad, nx, 0.0f), NY[i] = blend(bad, ny, 0.0f), NZ[i] = blend(bad, nz, 0.0f);
    const std::uint32_t reliable = static_cast<std::uint32_t>(eu < kStraightSine2) & static_cast<std::uint32_t>(ev < kStraightSine2);
    VF[i] = blend(bad, blend(reliable, 1.0f, 2.0f), 0.0f);
  }
}

}  // namespace

AOS_HOT_LOOPS void compute_frame_points(const sim::Observation& o, FramePoints& out, const FramePointOptions& options) {
  const int w = o.width, h = o.height;
  const size_t n = static_cast<size_t>(w) * static_cast<size_t>(h);
  if (out.width != w || out.height != h || out.x.size() != n) {
    out.width = w, out.height = h;
    out.valid.assign(n, 0);
    out.x.assign(n, 0.0f), out.y.assign(n, 0.0f), out.z.assign(n, 0.0f);
    out.turn_u_.assign(n, 2.0f);
    out.turn_v_.assign(n, 2.0f);
    out.column_.assign(static_cast<size_t>(w), 0.0f);
    out.nx.assign(n, 0.0f), out.ny.assign(n, 0.0f), out.nz.assign(n, 0.0f), out.valid_f_.assign(n, 0.0f);
  }
  const float f = static_cast<float>(o.intrinsics.focal_px());
  const float cx = 0.5f * static_cast<float>(w), cy = 0.5f * static_cast<float>(h);
  const Eigen::Matrix3f R = o.X_WC.linear().cast<float>();
  const Eigen::Vector3f t = o.X_WC.translation().cast<float>();
  out.camera_W = t;
  out.focal_px = f;
  float* X = out.x.data();
  float* Y = out.y.data();
  float* Z = out.z.data();
  const float* depth = o.depth.data();
  for (int u = 0; u < w; ++u) out.column_[u] = (static_cast<float>(u) + 0.5f - cx) / f;
  // p_W = z * (a_u R.col(0) + b_v R.col(1) + R.col(2)) + t, a_u and b_v the pixel's
  // normalised image coordinates; NaN without depth.
  for (int v = 0; v < h; ++v) {
    const float b = (static_cast<float>(v) + 0.5f - cy) / f;
    const float rx = b * R(0, 1) + R(0, 2), ry = b * R(1, 1) + R(1, 2), rz = b * R(2, 1) + R(2, 2);
    const size_t row = static_cast<size_t>(v) * w;
    for (int u = 0; u < w; ++u) {
      const size_t i = row + u;
      const float z = depth[i], a = out.column_[u];
      const bool ok = (z > 0.0f) & (z < INFINITY);
      const float x = z * (a * R(0, 0) + rx) + t.x(), y = z * (a * R(1, 0) + ry) + t.y(), zz = z * (a * R(2, 0) + rz) + t.z();
      X[i] = ok ? x : NAN;
      Y[i] = ok ? y : NAN;
      Z[i] = ok ? zz : NAN;
    }
  }
  // turn_u_[i]: the turn of pixels i, i+1, i+2 (pixel i's right side, pixel i+2's left
  // side); turn_v_ the same downwards.
  float* TU = out.turn_u_.data();
  float* TV = out.turn_v_.data();
  for (int v = 0; v < h; ++v) {
    const size_t row = static_cast<size_t>(v) * w;
    for (int u = 0; u + 2 < w; ++u) {
      const size_t i = row + u;
      const float m = 0.1f * depth[i] + 0.05f;
      TU[i] = turn(X[i + 1] - X[i], Y[i + 1] - Y[i], Z[i + 1] - Z[i], X[i + 2] - X[i + 1], Y[i + 2] - Y[i + 1],
                   Z[i + 2] - Z[i + 1], m * m);
    }
    TU[row + w - 2] = TU[row + w - 1] = 2.0f;
    if (v + 2 < h) {
      for (int u = 0; u < w; ++u) {
        const size_t i = row + u, j = i + w, k = j + w;
        const float m = 0.1f * depth[i] + 0.05f;
        TV[i] = turn(X[j] - X[i], Y[j] - Y[i], Z[j] - Z[i], X[k] - X[j], Y[k] - Y[j], Z[k] - Z[j], m * m);
      }
    } else {
      for (int u = 0; u < w; ++u) TV[row + u] = 2.0f;
    }
  }
  // Normals: of the two horizontal (and two vertical) neighbours, the one on whose side
  // the surface continues straight for two pixels (the smaller turn), so that a pixel next
  // to a crease, a step or a silhouette takes its own face's tangent. With only one
  // usable neighbour on an axis, that one (the pixel is then not "reliable").
  //
  // Interior pixels (two neighbours on every side) go through a loop without branches:
  // every choice is a bitwise blend, so that it vectorises; the image's two-pixel frame
  // through the general code below. Both do the same arithmetic.
  const float skip = options.skip_below_m;
  const float tx = t.x(), ty = t.y(), tz = t.z();
  float* NX = out.nx.data();
  float* NY = out.ny.data();
  float* NZ = out.nz.data();
  float* VF = out.valid_f_.data();
  for (int v = 2; v + 2 < h; ++v) {
    interior_normals_row(X, Y, Z, TU, TV, depth, NX, NY, NZ, VF, static_cast<size_t>(v) * w, w, skip, tx, ty, tz);
  }
  // The frame: the same choices with missing neighbours.
  auto border = [&](int u, int v) {
    const size_t i = static_cast<size_t>(v) * w + u;
    NX[i] = NY[i] = NZ[i] = VF[i] = 0.0f;
    const float z = depth[i];
    if (!((z > 0.0f) & (Y[i] >= skip))) return;  // no depth (NaN) or floor
    const float m = 0.1f * z + 0.05f, max2 = m * m;
    // Picks the tangent of one axis (stride 1 or w); returns its turn (3: none).
    auto pick = [&](const float* turns, size_t stride, bool has_next, bool has_prev, bool has_next2, bool has_prev2,
                    float& px, float& py, float& pz) {
      float best = 3.0f;
      if (has_next) {
        const size_t j = i + stride;
        const float sx = X[j] - X[i], sy = Y[j] - Y[i], sz = Z[j] - Z[i];
        if (sx * sx + sy * sy + sz * sz <= max2) best = has_next2 ? turns[i] : 2.0f, px = sx, py = sy, pz = sz;
      }
      if (has_prev) {
        const size_t j = i - stride;
        const float sx = X[i] - X[j], sy = Y[i] - Y[j], sz = Z[i] - Z[j];
        if (sx * sx + sy * sy + sz * sz <= max2) {
          const float e = has_prev2 ? turns[i - 2 * stride] : 2.0f;
          if (e < best) best = e, px = sx, py = sy, pz = sz;
        }
      }
      return best;
    };
    float ux = 0, uy = 0, uz = 0, vx = 0, vy = 0, vz = 0;
    const float eu = pick(TU, 1, u + 1 < w, u > 0, u + 2 < w, u > 1, ux, uy, uz);
    const float ev = pick(TV, static_cast<size_t>(w), v + 1 < h, v > 0, v + 2 < h, v > 1, vx, vy, vz);
    if (eu > 2.5f || ev > 2.5f) return;
    float nx = uy * vz - uz * vy, ny = uz * vx - ux * vz, nz = ux * vy - uy * vx;
    const float len2 = nx * nx + ny * ny + nz * nz;
    if (!(len2 > 1e-24f)) return;
    const float inv = 1.0f / std::sqrt(len2);
    nx *= inv, ny *= inv, nz *= inv;
    if (nx * (tx - X[i]) + ny * (ty - Y[i]) + nz * (tz - Z[i]) < 0.0f) nx = -nx, ny = -ny, nz = -nz;
    NX[i] = nx, NY[i] = ny, NZ[i] = nz;
    VF[i] = eu < kStraightSine2 && ev < kStraightSine2 ? 2.0f : 1.0f;
  };
  for (int v = 0; v < h; ++v) {
    if (v < 2 || v + 2 >= h) {
      for (int u = 0; u < w; ++u) border(u, v);
    } else {
      for (int u = 0; u < std::min(2, w); ++u) border(u, v);
      for (int u = std::max(2, w - 2); u < w; ++u) border(u, v);
    }
  }
  std::uint8_t* valid = out.valid.data();
  for (size_t i = 0; i < n; ++i) valid[i] = static_cast<std::uint8_t>(static_cast<int>(VF[i]));  // via int: vectorises
}

}  // namespace aos::detect
