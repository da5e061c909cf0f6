#pragma once
// The renderable scene: triangles with baked flat lighting and a procedural two-colour
// pattern, grouped per object for frustum culling (docs/simulator.md, "Renderer").

#include <array>
#include <cstdint>
#include <vector>

#include <Eigen/Geometry>

namespace aos::sim {

enum class Pattern : std::uint8_t { kSolid, kStripes, kChecker, kGrid };

/// Appearance of a surface: two albedos (0..1) mixed by a pattern of the given period.
struct Surface {
  Eigen::Vector3f color_a{0.5f, 0.5f, 0.5f};
  Eigen::Vector3f color_b{0.4f, 0.4f, 0.4f};
  Pattern pattern = Pattern::kSolid;
  float period_m = 0.2f;  ///< Pattern period in metres.
};

struct RenderTriangle {
  std::array<int, 3> v;            ///< Vertex indices, counter-clockwise seen from outside.
  std::uint16_t instance = 0;      ///< Instance id written to the segmentation image.
  Pattern pattern = Pattern::kSolid;
  std::array<std::uint8_t, 3> rgb_a{}, rgb_b{};  ///< Lit colours (flat shading baked in).
};

/// A contiguous run of triangles and vertices belonging to one object.
struct RenderObject {
  int first_triangle = 0, triangle_count = 0;
  int first_vertex = 0, vertex_count = 0;
  Eigen::AlignedBox3f bounds;  ///< World-frame bounds, for culling.
  std::uint16_t instance = 0;
};

struct RenderMesh {
  std::vector<Eigen::Vector3f> positions;  ///< World frame, metres.
  std::vector<Eigen::Vector2f> pattern_uv; ///< Per vertex, in pattern periods.
  std::vector<RenderTriangle> triangles;
  std::vector<RenderObject> objects;
  /// World 2 (docs/simulator.md, "World 2"): the triangles' colours are albedos and each
  /// vertex carries the light that reaches it (RGB, shadows and exposure included), which
  /// the renderer interpolates; faces longer than bake_cell_m are cut into a grid first so
  /// that the light has that resolution. Empty and 0 in world 1 (flat light per face).
  std::vector<Eigen::Vector3f> vertex_light;
  float bake_cell_m = 0.0f;
};

/// Flat shading: ambient plus a key and a fill directional light (fixed for all scenes).
float shade(const Eigen::Vector3f& unit_normal);

}  // namespace aos::sim
