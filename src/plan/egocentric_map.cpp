#include "src/plan/egocentric_map.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace aos::plan {

EgocentricMap::EgocentricMap(EgocentricMapOptions options) : options_(options) {
  if (!(options.cell_m > 0) || options.size < 3 || options.size % 2 == 0 || options.world_cells < options.size ||
      options.pixel_stride < 1) {
    throw std::invalid_argument("EgocentricMap: cell_m > 0, an odd size >= 3, world_cells >= size and pixel_stride >= 1 "
                                "(got size " + std::to_string(options.size) + ")");
  }
  const size_t n = static_cast<size_t>(options.world_cells) * static_cast<size_t>(options.world_cells);
  free_.assign(n, 0.0f), occupied_.assign(n, 0.0f), target_.assign(n, 0.0f), belief_.assign(n, 0.0f);
}

void EgocentricMap::reset() {
  centred_ = false;
  std::fill(free_.begin(), free_.end(), 0.0f);
  std::fill(occupied_.begin(), occupied_.end(), 0.0f);
  std::fill(target_.begin(), target_.end(), 0.0f);
  std::fill(belief_.begin(), belief_.end(), 0.0f);
}

std::optional<Eigen::Vector2i> EgocentricMap::cell_of(double x, double z) const {
  const int cx = static_cast<int>(std::floor((x - origin_.x()) / options_.cell_m));
  const int cz = static_cast<int>(std::floor((z - origin_.y()) / options_.cell_m));
  if (cx < 0 || cz < 0 || cx >= options_.world_cells || cz >= options_.world_cells) return std::nullopt;
  return Eigen::Vector2i(cx, cz);
}

// Samples the segment every half cell: each cell it passes through before the end gains a
// free ray, the end's cell a free or an occupied one.
void EgocentricMap::trace(const Eigen::Vector2d& from, const Eigen::Vector2d& to, bool ends_on_obstacle) {
  const double length = (to - from).norm();
  const int samples = std::max(1, static_cast<int>(std::ceil(length / (0.5 * options_.cell_m))));
  const std::optional<Eigen::Vector2i> end = cell_of(to.x(), to.y());
  std::optional<Eigen::Vector2i> last;
  for (int k = 0; k < samples; ++k) {
    const Eigen::Vector2d p = from + (to - from) * (static_cast<double>(k) / samples);
    const std::optional<Eigen::Vector2i> c = cell_of(p.x(), p.y());
    if (!c || (last && *c == *last) || (end && *c == *end)) continue;
    free_[index(*c)] += 1.0f;
    last = c;
  }
  if (end) (ends_on_obstacle ? occupied_ : free_)[index(*end)] += 1.0f;
}

void EgocentricMap::integrate(const sim::Observation& o) {
  const Eigen::Vector3d eye = o.X_WC.translation();
  if (!centred_) {
    // Half a cell off the corner: the start, and every pose on its move lattice, fall at a
    // cell's centre, so that the crop's nearest-cell lookups never sit on a boundary.
    const double half = (0.5 * options_.world_cells + 0.5) * options_.cell_m;
    origin_ = Eigen::Vector2d(eye.x() - half, eye.z() - half);
    centred_ = true;
  }
  const double f = o.intrinsics.focal_px(), cx = 0.5 * o.width, cy = 0.5 * o.height;
  const Eigen::Matrix3d R = o.X_WC.linear();
  const int stride = options_.pixel_stride;
  const Eigen::Vector2d from(eye.x(), eye.z());
  for (int v = stride / 2; v < o.height; v += stride) {
    for (int u = stride / 2; u < o.width; u += stride) {
      const double d = o.depth[static_cast<size_t>(v) * static_cast<size_t>(o.width) + static_cast<size_t>(u)];
      if (!(d > 0.0)) continue;
      const Eigen::Vector3d p = eye + R * Eigen::Vector3d((u + 0.5 - cx) / f * d, (v + 0.5 - cy) / f * d, d);
      if (p.y() >= options_.obstacle_top_m) continue;  // above every obstacle: says nothing of the floor
      trace(from, Eigen::Vector2d(p.x(), p.z()), p.y() >= options_.floor_m);
    }
  }
}

void EgocentricMap::add_detection(const geometry::OrientedBox& box, double confidence) {
  if (!centred_) return;
  const std::optional<Eigen::Vector2i> c = cell_of(box.center.x(), box.center.z());
  if (c) target_[index(*c)] = std::max(target_[index(*c)], static_cast<float>(confidence));
}

void EgocentricMap::add_evidence(double x, double z, float probability) {
  if (!centred_) return;
  const std::optional<Eigen::Vector2i> c = cell_of(x, z);
  if (c) belief_[index(*c)] = std::max(belief_[index(*c)], probability);
}

void EgocentricMap::crop(const sim::AgentPose& pose, float* out, int scale, int size) const {
  if (scale < 1 || scale % 2 == 0) throw std::invalid_argument("EgocentricMap::crop: the scale must be odd");
  const int S = size == 0 ? options_.size : size, half = S / 2, n = S * S;
  if (S < 1 || S % 2 == 0) throw std::invalid_argument("EgocentricMap::crop: the size must be odd");
  const double yaw = pose.yaw_deg * M_PI / 180.0;
  const Eigen::Vector2d ahead(std::sin(yaw), std::cos(yaw)), right(-std::cos(yaw), std::sin(yaw));
  const double step = scale * options_.cell_m;
  for (int r = 0; r < S; ++r) {
    for (int c = 0; c < S; ++c) {
      const Eigen::Vector2d centre =
          Eigen::Vector2d(pose.x, pose.z) + ((half - r) * step) * ahead + ((c - half) * step) * right;
      float free = 0.0f, occupied = 0.0f, target = 0.0f, belief = 0.0f;
      // An odd scale puts every sub-sample at an accumulator cell's centre (the agent
      // stands at one, the crop's cells are whole numbers of cells away).
      for (int a = 0; a < scale && centred_; ++a) {
        for (int b = 0; b < scale; ++b) {
          const Eigen::Vector2d p = centre + ((scale / 2 - a) * options_.cell_m) * ahead +
                                    ((b - scale / 2) * options_.cell_m) * right;
          const std::optional<Eigen::Vector2i> cell = cell_of(p.x(), p.y());
          if (!cell) continue;
          const size_t k = index(*cell);
          free += free_[k], occupied += occupied_[k];
          target = std::max(target, target_[k]), belief = std::max(belief, belief_[k]);
        }
      }
      const int i = r * S + c;
      const float rays = free + occupied;
      out[kFree * n + i] = rays > 0.0f ? free / rays : 0.0f;
      out[kOccupied * n + i] = rays > 0.0f ? occupied / rays : 0.0f;
      out[kUnseen * n + i] = rays > 0.0f ? 0.0f : 1.0f;
      out[kTarget * n + i] = target;
      out[kBelief * n + i] = belief;
    }
  }
}

}  // namespace aos::plan
