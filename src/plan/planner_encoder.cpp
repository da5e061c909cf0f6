#include "src/plan/planner_encoder.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "src/common/error.h"

namespace aos::plan {

namespace {

constexpr int kGrid = 4;              // evidence grid
constexpr int kDepthRows = 3, kDepthCols = 4;
constexpr float kDepthScale = 5.0f;   // metres
constexpr double kPi = 3.14159265358979323846;

float clampf(float v, float lo, float hi) { return std::min(hi, std::max(lo, v)); }

// Spatial memory (version 2).
constexpr int kSampleStride = 6;         // depth pixels sampled every 6th row and column
constexpr float kFloorBelowM = 0.03f;    // a point lower than this is floor
constexpr float kObstacleBelowM = 2.0f;  // ... lower than this (and not floor) an obstacle
constexpr double kRayStepM = 0.2;        // view rays mark cells every 20 cm
constexpr int kSectors = 8;
constexpr int kReachCells = 16;          // 4 m around the agent

// The world point of depth pixel (u, v): `depth` along the camera's +z (the renderer's
// depth), through the pixel's centre.
double pixel_tangent(int i, int size, double f) { return (i + 0.5 - 0.5 * size) / f; }
Eigen::Vector3d back_project(const Eigen::Matrix3d& R, const Eigen::Vector3d& t, double a, double b, float depth) {
  return t + static_cast<double>(depth) * (a * R.col(0) + b * R.col(1) + R.col(2));
}

// Sector of the direction (right, ahead) in the agent's frame: 0 straight ahead, clockwise.
int sector_of(double right, double ahead) {
  const double a = std::atan2(right, ahead) / (kPi / 4.0);
  return (static_cast<int>(std::floor(a + 0.5)) + kSectors) % kSectors;
}

void encode_map(const sim::Observation& o, const AgentMemory& m, EncodedObservation& out) {
  constexpr int N = AgentMemory::kMapCells;
  const double yaw = o.pose.yaw_deg * kPi / 180.0;
  const double sy = std::sin(yaw), cy = std::cos(yaw);
  const int here = m.cell_of(o.pose.x, o.pose.z);
  const int hx = here >= 0 ? here % N : -1000, hz = here >= 0 ? here / N : -1000;
  std::array<int, 3 * kSectors> total{}, seen{}, free{};  // [ring 0 | ring 1 | ring 0 free]
  for (int dz = -kReachCells; dz <= kReachCells; ++dz) {
    for (int dx = -kReachCells; dx <= kReachCells; ++dx) {
      const int ix = hx + dx, iz = hz + dz;
      // Cell centre relative to the agent.
      const double ox = m.start.x + (ix - N / 2) * AgentMemory::kCellM - o.pose.x;
      const double oz = m.start.z + (iz - N / 2) * AgentMemory::kCellM - o.pose.z;
      const double r = std::hypot(ox, oz);
      if (r < 0.5 || r >= 4.0) continue;
      const int s = sector_of(-cy * ox + sy * oz, sy * ox + cy * oz);
      const int ring = r < 2.0 ? 0 : 1;
      const bool inside = here >= 0 && ix >= 0 && ix < N && iz >= 0 && iz < N;
      const std::uint8_t c = inside ? m.map[static_cast<size_t>(iz * N + ix)] : 0;
      ++total[ring * kSectors + s];
      if (c != 0) ++seen[ring * kSectors + s];
      if (ring == 0 && (c & AgentMemory::kFloor) && !(c & AgentMemory::kObstacle)) ++free[s];
    }
  }
  for (int s = 0; s < kSectors; ++s) {
    out[72 + s] = static_cast<float>(seen[s]) / static_cast<float>(std::max(1, total[s]));
    out[80 + s] = static_cast<float>(seen[kSectors + s]) / static_cast<float>(std::max(1, total[kSectors + s]));
    out[88 + s] = static_cast<float>(free[s]) / static_cast<float>(std::max(1, total[s]));
  }
  out[96] = here >= 0 ? std::min(1.0f, static_cast<float>(m.visits[static_cast<size_t>(here)]) / 8.0f) : 0.0f;
  out[97] = std::min(1.0f, static_cast<float>(m.cells_visited) / 64.0f);
  if (m.target_seen) {
    const double ox = m.target_x - o.pose.x, oz = m.target_z - o.pose.z;
    const double right = -cy * ox + sy * oz, ahead = sy * ox + cy * oz, r = std::hypot(ox, oz);
    out[98] = 1.0f;
    out[99] = m.target_probability;
    out[100] = m.target_confidence;
    out[101] = r > 1e-9 ? static_cast<float>(right / r) : 0.0f;
    out[102] = r > 1e-9 ? static_cast<float>(ahead / r) : 1.0f;
    out[103] = clampf(static_cast<float>(r / kDepthScale), 0.0f, 2.0f);
  }
}

// Raised surfaces (version 4): where the small targets stand (tables, shelves, cabinet tops).
constexpr int kSurfaceStride = 5;         // depth pixels sampled every 5th row and column
constexpr float kSurfaceLowM = 0.2f;      // a surface below this is the floor's clutter
constexpr float kSurfaceSplitM = 1.0f;    // table, seat and cabinet tops below; shelves above
constexpr float kSurfaceHighM = 2.0f;
constexpr double kLevelSlope = 0.2;       // |dy| / horizontal step of a level surface
constexpr double kSameSurfaceM = 0.3;     // a larger horizontal step is a depth edge

// For each of the 4 image column bands: the share of its sampled pixels on a level surface
// 0.2-1 m high, then 1-2 m high (8 floats from `at`), then the horizontal range of the
// nearest such pixel / 5 m (1 if none; 4 floats). A pixel is on a level surface when the
// sample below it in the image is on the same surface at nearly the same height.
void encode_surfaces(const sim::Observation& o, int at, EncodedObservation& out) {
  const int W = o.width, H = o.height;
  const double f = o.intrinsics.focal_px();
  const Eigen::Matrix3d R = o.X_WC.linear();
  const Eigen::Vector3d t = o.X_WC.translation();
  std::array<int, 2 * kDepthCols> level{};
  std::array<int, kDepthCols> columns{};
  std::array<double, kDepthCols> nearest;
  nearest.fill(kDepthScale);
  const int rows = (H - kSurfaceStride / 2 + kSurfaceStride - 1) / kSurfaceStride;  // sampled per column
  for (int u = kSurfaceStride / 2; u < W; u += kSurfaceStride) {
    const int band = std::min(kDepthCols - 1, u * kDepthCols / W);
    ++columns[static_cast<size_t>(band)];
    const double a = pixel_tangent(u, W, f);
    bool above_valid = false;
    Eigen::Vector3d above = Eigen::Vector3d::Zero();
    for (int v = kSurfaceStride / 2; v < H; v += kSurfaceStride) {
      const float depth = o.depth[static_cast<size_t>(v) * static_cast<size_t>(W) + static_cast<size_t>(u)];
      const bool valid = depth > 0.0f && depth < INFINITY;
      if (!valid) {
        above_valid = false;
        continue;
      }
      const Eigen::Vector3d p = back_project(R, t, a, pixel_tangent(v, H, f), depth);
      if (above_valid && above.y() >= kSurfaceLowM && above.y() < kSurfaceHighM) {
        const double step = std::hypot(p.x() - above.x(), p.z() - above.z());
        if (step > 1e-4 && step < kSameSurfaceM && std::abs(p.y() - above.y()) <= kLevelSlope * step) {
          const int tier = above.y() < kSurfaceSplitM ? 0 : 1;
          ++level[static_cast<size_t>(tier * kDepthCols + band)];
          const double range = std::hypot(above.x() - t.x(), above.z() - t.z());
          nearest[static_cast<size_t>(band)] = std::min(nearest[static_cast<size_t>(band)], range);
        }
      }
      above = p;
      above_valid = true;
    }
  }
  for (int b = 0; b < kDepthCols; ++b) {
    const float n = static_cast<float>(std::max(1, rows * columns[static_cast<size_t>(b)]));
    out[at + b] = static_cast<float>(level[static_cast<size_t>(b)]) / n;
    out[at + kDepthCols + b] = static_cast<float>(level[static_cast<size_t>(kDepthCols + b)]) / n;
    out[at + 2 * kDepthCols + b] = static_cast<float>(nearest[static_cast<size_t>(b)] / kDepthScale);
  }
}

// The cell of the 4 x 4 evidence grid (row-major) that holds a proposal's image box centre.
int evidence_cell(const detect::RegionStats& s, int W, int H) {
  const int u = (s.u_min + s.u_max) / 2, v = (s.v_min + s.v_max) / 2;
  const int cx = std::clamp(u * kGrid / W, 0, kGrid - 1), cy = std::clamp(v * kGrid / H, 0, kGrid - 1);
  return cy * kGrid + cx;
}

// The depth grid (24 floats from `at`): row bands and column bands of the image.
void encode_depth_grid(const sim::Observation& o, int at, EncodedObservation& out) {
  const int W = o.width, H = o.height;
  for (int r = 0; r < kDepthRows; ++r) {
    const int v0 = r * H / kDepthRows, v1 = (r + 1) * H / kDepthRows;
    for (int cidx = 0; cidx < kDepthCols; ++cidx) {
      const int u0 = cidx * W / kDepthCols, u1 = (cidx + 1) * W / kDepthCols;
      float sum = 0.0f, lo = 1.0f;
      for (int v = v0; v < v1; ++v) {
        const float* row = o.depth.data() + static_cast<size_t>(v) * W;
        for (int u = u0; u < u1; ++u) {
          const float d = row[u] > 0.0f ? std::min(row[u] / kDepthScale, 1.0f) : 1.0f;
          sum += d;
          lo = std::min(lo, d);
        }
      }
      const int cell = r * kDepthCols + cidx;
      out[at + 2 * cell] = sum / static_cast<float>((v1 - v0) * (u1 - u0));
      out[at + 1 + 2 * cell] = lo;
    }
  }
}

// The agent itself (18 floats from `at`): horizon, last action, refused, pose.
void encode_agent(const sim::Observation& o, const AgentMemory& memory, int at, EncodedObservation& out) {
  const int horizon = std::clamp((o.pose.horizon_deg + 30) / 30, 0, 3);
  out[at + horizon] = 1.0f;
  out[at + 4 + (memory.last_action >= 0 && memory.last_action < sim::kActionCount ? memory.last_action : 8)] = 1.0f;
  out[at + 13] = memory.last_refused ? 1.0f : 0.0f;
  const double yaw = o.pose.yaw_deg * kPi / 180.0;
  const double dx = o.pose.x - memory.start.x, dz = o.pose.z - memory.start.z;
  // ahead = (sin yaw, cos yaw), right = (-cos yaw, sin yaw) (src/sim/agent.h).
  out[at + 14] = static_cast<float>((-std::cos(yaw) * dx + std::sin(yaw) * dz) / kDepthScale);
  out[at + 15] = static_cast<float>((std::sin(yaw) * dx + std::cos(yaw) * dz) / kDepthScale);
  const double turn = (o.pose.yaw_deg - memory.start.yaw_deg) * kPi / 180.0;
  out[at + 16] = static_cast<float>(std::sin(turn));
  out[at + 17] = static_cast<float>(std::cos(turn));
}

// Version 3: what the agent sees and knows of itself, nothing of the target.
void encode_target_free(const sim::Observation& o, const detect::ObjectDetector& detector, const AgentMemory& memory,
                        EncodedObservation& out) {
  const int W = o.width, H = o.height;
  const auto& proposals = detector.proposals().proposals();
  for (size_t k = 0; k < proposals.size(); ++k) {
    const float* p = detector.probabilities(static_cast<int>(k));
    const int cell = evidence_cell(proposals[k].stats, W, H);
    for (int c = 0; c < 6; ++c) {
      float& v = out[c * kGrid * kGrid + cell];
      v = std::max(v, p[c]);
    }
  }
  encode_depth_grid(o, 96, out);
  encode_agent(o, memory, 120, out);
}

}  // namespace

int encoder_feature_count(int version) {
  if (version == 1) return 72;
  if (version == 2) return 104;
  if (version == 3) return 138;
  if (version == 4) return 84;
  if (version == 5) return 3 * 64 * 64;
  if (version == 6) return 4 * 64 * 64;
  throw InputError("observation features: this build has encoder versions 1 to 6, got " + std::to_string(version));
}

void AgentMemory::begin(const sim::AgentPose& pose) {
  *this = AgentMemory{};
  start = pose;
}

int AgentMemory::cell_of(double x, double z) const {
  // The start position is the centre of cell (N/2, N/2); 0.25 m moves go from centre to centre.
  const double fx = std::floor((x - start.x) / kCellM + 0.5) + kMapCells / 2;
  const double fz = std::floor((z - start.z) / kCellM + 0.5) + kMapCells / 2;
  if (!(fx >= 0 && fx < kMapCells && fz >= 0 && fz < kMapCells)) return -1;
  return static_cast<int>(fz) * kMapCells + static_cast<int>(fx);
}

void AgentMemory::record(const sim::Observation& o, const std::optional<detect::Detection>& detection) {
  const int here = cell_of(o.pose.x, o.pose.z);
  if (here >= 0) {
    std::uint8_t& v = visits[static_cast<size_t>(here)];
    if (v == 0) ++cells_visited;
    if (v < 255) ++v;
  }
  const int W = o.width, H = o.height;
  AOS_DEMAND(W > 0 && H > 0 && o.depth.size() == static_cast<size_t>(W) * static_cast<size_t>(H));
  const double f = o.intrinsics.focal_px();
  const Eigen::Matrix3d R = o.X_WC.linear();
  const Eigen::Vector3d t = o.X_WC.translation();
  for (int u = kSampleStride / 2; u < W; u += kSampleStride) {
    const double a = pixel_tangent(u, W, f);
    double farthest = 0.0, far_x = 0.0, far_z = 0.0;
    for (int v = kSampleStride / 2; v < H; v += kSampleStride) {
      const float depth = o.depth[static_cast<size_t>(v) * static_cast<size_t>(W) + static_cast<size_t>(u)];
      if (!(depth > 0.0f && depth < INFINITY)) continue;
      const Eigen::Vector3d p = back_project(R, t, a, pixel_tangent(v, H, f), depth);
      const int c = cell_of(p.x(), p.z());
      if (c < 0) continue;
      std::uint8_t& cell = map[static_cast<size_t>(c)];
      cell |= kSeen;
      if (p.y() < kFloorBelowM) {
        cell |= kFloor;
      } else if (p.y() < kObstacleBelowM) {
        cell |= kObstacle;
      }
      const double d = std::hypot(p.x() - t.x(), p.z() - t.z());
      if (d > farthest) farthest = d, far_x = p.x(), far_z = p.z();
    }
    // The column's view ray crossed everything up to its farthest point (over low
    // obstacles too: "seen", not "free").
    const int steps = static_cast<int>((farthest - AgentMemory::kCellM) / kRayStepM);
    for (int k = 0; k <= steps; ++k) {
      const double s = k * kRayStepM / farthest;
      const int c = cell_of(t.x() + s * (far_x - t.x()), t.z() + s * (far_z - t.z()));
      if (c >= 0) map[static_cast<size_t>(c)] |= kSeen;
    }
  }
  if (detection && (!target_seen || detection->confidence > target_confidence)) {
    target_seen = true;
    target_probability = detection->probability;
    target_confidence = detection->confidence;
    target_x = detection->box.center.x();
    target_z = detection->box.center.z();
  }
}

void encode_observation(const sim::Observation& o, const detect::ObjectDetector& detector,
                        const std::optional<detect::Detection>& detection, sim::Category target,
                        const AgentMemory& memory, int version, EncodedObservation& out) {
  out.setZero();
  AOS_DEMAND(version >= 1 && version <= kLatestFixedEncoderVersion);
  const int W = o.width, H = o.height;
  AOS_DEMAND(W > 0 && H > 0 && o.depth.size() == static_cast<size_t>(W) * static_cast<size_t>(H));
  if (version == kTargetFreeEncoderVersion) {
    encode_target_free(o, detector, memory, out);
    return;
  }
  const int target_class = detect::class_index(target);
  AOS_DEMAND(target_class >= 0 && target_class < 6);

  // Class evidence.
  const auto& proposals = detector.proposals().proposals();
  for (size_t k = 0; k < proposals.size(); ++k) {
    const float* p = detector.probabilities(static_cast<int>(k));
    float& cell = out[evidence_cell(proposals[k].stats, W, H)];
    cell = std::max(cell, p[target_class]);
    for (int c = 0; c < 6; ++c) out[16 + c] = std::max(out[16 + c], p[c]);
  }

  // The detection.
  if (detection) {
    out[22] = 1.0f;
    out[23] = detection->probability;
    out[24] = detection->confidence;
    const Eigen::Vector3d c = o.X_WC.inverse() * detection->box.center;
    const double z = std::max(c.z(), 1e-3);
    out[25] = clampf(static_cast<float>(c.x() / z), -2.0f, 2.0f);
    out[26] = clampf(static_cast<float>(c.norm() / kDepthScale), 0.0f, 2.0f);
    out[27] = clampf(static_cast<float>(detection->box.center.y() / 2.0), -1.0f, 2.0f);
    const detect::RegionStats& s = proposals[static_cast<size_t>(detection->proposal)].stats;
    out[28] = 2.0f * static_cast<float>(s.u_min + s.u_max) / (2.0f * W) - 1.0f;
    out[29] = 2.0f * static_cast<float>(s.v_min + s.v_max) / (2.0f * H) - 1.0f;
  }

  encode_depth_grid(o, 30, out);
  encode_agent(o, memory, 54, out);
  if (version == 2) encode_map(o, memory, out);
  if (version == 4) encode_surfaces(o, 72, out);
}

void note_step(AgentMemory& memory, sim::AgentPose& last_pose, const sim::AgentPose& pose, int t) {
  if (t == 1) {
    memory.begin(pose);
  } else {
    memory.last_refused = pose.x == last_pose.x && pose.z == last_pose.z && pose.yaw_deg == last_pose.yaw_deg &&
                          pose.horizon_deg == last_pose.horizon_deg;
  }
  last_pose = pose;
}

}  // namespace aos::plan
