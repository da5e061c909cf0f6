#include "src/detect/frame_points.h"

#include <cmath>

namespace aos::detect {

namespace {
constexpr float kStraightSine = 0.087f;  // sin 5 deg
}

void compute_frame_points(const sim::Observation& o, FramePoints& out) {
  const int w = o.width, h = o.height;
  const size_t n = static_cast<size_t>(w) * static_cast<size_t>(h);
  if (out.width != w || out.height != h || out.p_W.size() != n) {
    out.width = w, out.height = h;
    out.p_W.assign(n, Eigen::Vector3f::Zero());
    out.n_W.assign(n, Eigen::Vector3f::Zero());
    out.valid.assign(n, 0);
  }
  const float f = static_cast<float>(o.intrinsics.focal_px());
  const float cx = 0.5f * static_cast<float>(w), cy = 0.5f * static_cast<float>(h);
  const Eigen::Matrix3f R = o.X_WC.linear().cast<float>();
  const Eigen::Vector3f t = o.X_WC.translation().cast<float>();
  out.camera_W = t;
  out.focal_px = f;
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) {
      const size_t i = static_cast<size_t>(v) * w + u;
      const float z = o.depth[i];
      if (!(z > 0.0f) || !std::isfinite(z)) {
        out.p_W[i].setZero();
        continue;
      }
      const Eigen::Vector3f p_C((static_cast<float>(u) + 0.5f - cx) * z / f, (static_cast<float>(v) + 0.5f - cy) * z / f,
                                z);
      out.p_W[i] = R * p_C + t;
    }
  }
  // Normals: of the two horizontal (and two vertical) neighbours, the one on whose side
  // the surface continues straight for two pixels (the smaller second difference), so
  // that a pixel next to a crease, a step or a silhouette takes its own face's tangent.
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) {
      const size_t i = static_cast<size_t>(v) * w + u;
      out.valid[i] = 0;
      out.n_W[i].setZero();
      const float z = o.depth[i];
      if (!(z > 0.0f)) continue;
      auto side = [&](int du, int dv, Eigen::Vector3f& tangent) {
        float best = INFINITY;
        for (const int s : {1, -1}) {
          const int u1 = u + s * du, v1 = v + s * dv;
          if (u1 < 0 || v1 < 0 || u1 >= w || v1 >= h) continue;
          const size_t j = static_cast<size_t>(v1) * w + u1;
          if (!(o.depth[j] > 0.0f)) continue;
          const Eigen::Vector3f e1 = out.p_W[j] - out.p_W[i];
          if (e1.norm() > 0.1f * z + 0.05f) continue;
          float err = 1.0f;  // one neighbour only: usable, but any straight side is better
          const int u2 = u1 + s * du, v2 = v1 + s * dv;
          if (u2 >= 0 && v2 >= 0 && u2 < w && v2 < h && o.depth[static_cast<size_t>(v2) * w + u2] > 0.0f) {
            const Eigen::Vector3f e2 = out.p_W[static_cast<size_t>(v2) * w + u2] - out.p_W[j];
            // Sine of the turn between the two steps: 0 on a plane (a pixel row samples
            // a straight line of it), large across a crease or a step.
            err = std::min(1.0f, e1.cross(e2).norm() / (e1.norm() * e2.norm() + 1e-12f));
          }
          if (err < best) {
            best = err;
            tangent = static_cast<float>(s) * e1;
          }
        }
        return best;
      };
      Eigen::Vector3f tu = Eigen::Vector3f::Zero(), tv = Eigen::Vector3f::Zero();
      const float err_u = side(1, 0, tu), err_v = side(0, 1, tv);
      if (err_u > 1.0f || err_v > 1.0f) continue;
      Eigen::Vector3f nrm = tu.cross(tv);
      const float len = nrm.norm();
      if (!(len > 1e-12f)) continue;
      nrm /= len;
      if (nrm.dot(t - out.p_W[i]) < 0.0f) nrm = -nrm;
      out.n_W[i] = nrm;
      out.valid[i] = err_u < kStraightSine && err_v < kStraightSine ? 2 : 1;
    }
  }
}

}  // namespace aos::detect
