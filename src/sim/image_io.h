#pragma once
// PNG encodings of frames and the top-down map (docs/formats.md, "aos_sim output").
// Every function returns the encoded bytes; callers write them atomically.

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "src/sim/agent.h"
#include "src/sim/scene.h"

namespace aos::sim {

/// 8-bit RGB PNG.
std::vector<std::uint8_t> encode_rgb_png(std::span<const std::uint8_t> rgb, int width, int height);
/// 16-bit PNG of depth in millimetres (rounded, saturated at 65535; 0 = no depth), as
/// TUM / SUN RGB-D store depth.
std::vector<std::uint8_t> encode_depth_png(std::span<const float> depth_m, int width, int height);
/// 16-bit PNG of instance ids.
std::vector<std::uint8_t> encode_instance_png(std::span<const std::uint16_t> ids, int width, int height);

/// The floor plan from above as 8-bit B G R pixels (row-major), with the mapping from the
/// world to its pixels for drawing on it: pixel (u, v) = ((x - x0) * ppm, (z - z0) * ppm).
struct TopdownMap {
  int width = 0, height = 0;
  std::vector<std::uint8_t> bgr;
  double x0 = 0.0, z0 = 0.0;
  int pixels_per_metre = 60;
};

/// Floor plan from above (image x = world x, image y = world z): floor, furniture
/// footprints, small objects, the target highlighted in red, the agent's path and the
/// view cone of its last pose.
TopdownMap draw_topdown(const Scene& scene, const std::vector<AgentPose>& path, double hfov_deg,
                        int pixels_per_metre = 60);
/// draw_topdown as a PNG.
std::vector<std::uint8_t> encode_topdown_png(const Scene& scene, const std::vector<AgentPose>& path,
                                             double hfov_deg, int pixels_per_metre = 60);

/// scene.json: {"room", "seed", "target", "target_instance", "objects": [{"instance_id",
/// "category", "center", "size", "yaw"}, ...]} for every object, structure included.
std::string scene_json(const Scene& scene);

/// One poses.jsonl line (no newline): step, action, x, y, z, yaw_deg, horizon_deg,
/// collided (a refused move), failed (a refused look).
std::string pose_json_line(int step, const std::string& action, const AgentPose& pose, double camera_height_m,
                           bool collided, bool failed);

}  // namespace aos::sim
