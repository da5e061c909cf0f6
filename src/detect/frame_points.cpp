#include "src/detect/frame_points.h"

#include <cmath>

namespace aos::detect {

namespace {

constexpr float kStraightSine2 = 0.087f * 0.087f;  // (sin 5 deg)^2

// Squared sine of the turn between two successive steps a, b (0 on a plane: a pixel row
// samples a straight line of it), or 2 when either step is missing or too long.
inline float turn(const Eigen::Vector3f& a, const Eigen::Vector3f& b, float max_step2) {
  const float la = a.squaredNorm(), lb = b.squaredNorm();
  if (!(la <= max_step2) || !(lb <= max_step2) || la == 0.0f || lb == 0.0f) return 2.0f;
  return a.cross(b).squaredNorm() / (la * lb);
}

}  // namespace

void compute_frame_points(const sim::Observation& o, FramePoints& out, const FramePointOptions& options) {
  const int w = o.width, h = o.height;
  const size_t n = static_cast<size_t>(w) * static_cast<size_t>(h);
  if (out.width != w || out.height != h || out.p_W.size() != n) {
    out.width = w, out.height = h;
    out.p_W.assign(n, Eigen::Vector3f::Zero());
    out.n_W.assign(n, Eigen::Vector3f::Zero());
    out.valid.assign(n, 0);
    out.turn_u_.assign(n, 2.0f);
    out.turn_v_.assign(n, 2.0f);
  }
  const float f = static_cast<float>(o.intrinsics.focal_px());
  const float cx = 0.5f * static_cast<float>(w), cy = 0.5f * static_cast<float>(h);
  const Eigen::Matrix3f R = o.X_WC.linear().cast<float>();
  const Eigen::Vector3f t = o.X_WC.translation().cast<float>();
  out.camera_W = t;
  out.focal_px = f;
  // p_W = z * (a_u R.col(0) + b_v R.col(1) + R.col(2)) + t with a_u, b_v the pixel's
  // normalised image coordinates.
  for (int v = 0; v < h; ++v) {
    const Eigen::Vector3f row = (static_cast<float>(v) + 0.5f - cy) / f * R.col(1) + R.col(2);
    for (int u = 0; u < w; ++u) {
      const size_t i = static_cast<size_t>(v) * w + u;
      const float z = o.depth[i];
      if (!(z > 0.0f) || !std::isfinite(z)) {
        out.p_W[i].setConstant(NAN);
        continue;
      }
      out.p_W[i] = z * ((static_cast<float>(u) + 0.5f - cx) / f * R.col(0) + row) + t;
    }
  }
  // The turn of each pair of successive steps: turn_u_[i] is between the steps i -> i+1
  // and i+1 -> i+2, which is pixel i's right side and pixel i+2's left side.
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) {
      const size_t i = static_cast<size_t>(v) * w + u;
      const float z = o.depth[i];
      const float max_step = 0.1f * z + 0.05f, max2 = max_step * max_step;
      out.turn_u_[i] = u + 2 < w ? turn(out.p_W[i + 1] - out.p_W[i], out.p_W[i + 2] - out.p_W[i + 1], max2) : 2.0f;
      out.turn_v_[i] = v + 2 < h ? turn(out.p_W[i + w] - out.p_W[i], out.p_W[i + 2 * w] - out.p_W[i + w], max2) : 2.0f;
    }
  }
  // Normals: of the two horizontal (and two vertical) neighbours, the one on whose side
  // the surface continues straight for two pixels (the smaller turn), so that a pixel next
  // to a crease, a step or a silhouette takes its own face's tangent. With only one
  // usable neighbour on an axis, that one (the pixel is then not "reliable").
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) {
      const size_t i = static_cast<size_t>(v) * w + u;
      out.valid[i] = 0;
      out.n_W[i].setZero();
      const float z = o.depth[i];
      if (!(z > 0.0f) || out.p_W[i].y() < options.skip_below_m) continue;  // NaN p_W: no depth
      const float max_step = 0.1f * z + 0.05f, max2 = max_step * max_step;
      const Eigen::Vector3f& p = out.p_W[i];
      auto pick = [&](const std::vector<float>& turns, size_t stride, bool has_next, bool has_prev, bool has_next2,
                      bool has_prev2, Eigen::Vector3f& tangent) {
        float best = 3.0f;
        if (has_next) {
          const Eigen::Vector3f step = out.p_W[i + stride] - p;
          if (step.squaredNorm() <= max2) best = has_next2 ? turns[i] : 2.0f, tangent = step;
        }
        if (has_prev) {
          const Eigen::Vector3f step = p - out.p_W[i - stride];
          if (step.squaredNorm() <= max2) {
            const float e = has_prev2 ? turns[i - 2 * stride] : 2.0f;
            if (e < best) best = e, tangent = step;
          }
        }
        return best;
      };
      Eigen::Vector3f tu = Eigen::Vector3f::Zero(), tv = Eigen::Vector3f::Zero();
      const float eu = pick(out.turn_u_, 1, u + 1 < w, u > 0, u + 2 < w, u > 1, tu);
      const float ev = pick(out.turn_v_, static_cast<size_t>(w), v + 1 < h, v > 0, v + 2 < h, v > 1, tv);
      if (eu > 2.5f || ev > 2.5f) continue;
      Eigen::Vector3f nrm = tu.cross(tv);
      const float len2 = nrm.squaredNorm();
      if (!(len2 > 1e-24f)) continue;
      nrm /= std::sqrt(len2);
      if (nrm.dot(t - out.p_W[i]) < 0.0f) nrm = -nrm;
      out.n_W[i] = nrm;
      out.valid[i] = eu < kStraightSine2 && ev < kStraightSine2 ? 2 : 1;
    }
  }
}

}  // namespace aos::detect
