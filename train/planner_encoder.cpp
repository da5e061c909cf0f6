#include "train/planner_encoder.h"

#include <algorithm>
#include <cmath>

#include "src/common/error.h"

namespace aos::train {

namespace {

constexpr int kGrid = 4;              // evidence grid
constexpr int kDepthRows = 3, kDepthCols = 4;
constexpr float kDepthScale = 5.0f;   // metres
constexpr double kPi = 3.14159265358979323846;

float clampf(float v, float lo, float hi) { return std::min(hi, std::max(lo, v)); }

}  // namespace

void encode_observation(const sim::Observation& o, const detect::ObjectDetector& detector,
                        const std::optional<detect::Detection>& detection, sim::Category target,
                        const AgentMemory& memory, EncodedObservation& out) {
  out.setZero();
  const int target_class = detect::class_index(target);
  AOS_DEMAND(target_class >= 0 && target_class < 6);
  const int W = o.width, H = o.height;
  AOS_DEMAND(W > 0 && H > 0 && o.depth.size() == static_cast<size_t>(W) * static_cast<size_t>(H));

  // Class evidence.
  const auto& proposals = detector.proposals().proposals();
  for (size_t k = 0; k < proposals.size(); ++k) {
    const float* p = detector.probabilities(static_cast<int>(k));
    const detect::RegionStats& s = proposals[k].stats;
    const int u = (s.u_min + s.u_max) / 2, v = (s.v_min + s.v_max) / 2;
    const int cx = std::clamp(u * kGrid / W, 0, kGrid - 1), cy = std::clamp(v * kGrid / H, 0, kGrid - 1);
    float& cell = out[cy * kGrid + cx];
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

  // Depth grid: row bands and column bands of the image.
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
      out[30 + 2 * cell] = sum / static_cast<float>((v1 - v0) * (u1 - u0));
      out[31 + 2 * cell] = lo;
    }
  }

  // The agent itself.
  const int horizon = std::clamp((o.pose.horizon_deg + 30) / 30, 0, 3);
  out[54 + horizon] = 1.0f;
  out[58 + (memory.last_action >= 0 && memory.last_action < sim::kActionCount ? memory.last_action : 8)] = 1.0f;
  out[67] = memory.last_refused ? 1.0f : 0.0f;
  const double yaw = o.pose.yaw_deg * kPi / 180.0;
  const double dx = o.pose.x - memory.start.x, dz = o.pose.z - memory.start.z;
  // ahead = (sin yaw, cos yaw), right = (-cos yaw, sin yaw) (src/sim/agent.h).
  out[68] = static_cast<float>((-std::cos(yaw) * dx + std::sin(yaw) * dz) / kDepthScale);
  out[69] = static_cast<float>((std::sin(yaw) * dx + std::cos(yaw) * dz) / kDepthScale);
  const double turn = (o.pose.yaw_deg - memory.start.yaw_deg) * kPi / 180.0;
  out[70] = static_cast<float>(std::sin(turn));
  out[71] = static_cast<float>(std::cos(turn));
}

}  // namespace aos::train
