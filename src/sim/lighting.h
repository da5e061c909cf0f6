#pragma once
// World 2's light (docs/simulator.md, "World 2"): a ceiling lamp, the sun through the
// window and the window's sky light, with shadows, baked once per scene into the mesh's
// per-vertex light. The renderer then only interpolates it.

#include <vector>

#include <Eigen/Geometry>

#include "geometry/oriented_box.h"
#include "src/sim/render_mesh.h"

namespace aos::sim {

/// The window as a light opening: its centre, the wall's normal into the room, its
/// horizontal axis and half sizes.
struct WindowOpening {
  Eigen::Vector3f centre = Eigen::Vector3f::Zero();
  Eigen::Vector3f inward = Eigen::Vector3f::UnitZ();
  Eigen::Vector3f along = Eigen::Vector3f::UnitX();
  float half_width = 0.5f, half_height = 0.5f;
};

struct LightRig {
  Eigen::Vector3f ceiling_position = Eigen::Vector3f::Zero();
  Eigen::Vector3f ceiling_rgb = Eigen::Vector3f::Zero();  ///< Intensity times colour.
  float ceiling_falloff_m = 2.5f;  ///< Irradiance 1 / (1 + (d / this)^2).
  WindowOpening window;
  Eigen::Vector3f sun_direction = Eigen::Vector3f::UnitY();  ///< Unit, towards the sun.
  Eigen::Vector3f sun_rgb = Eigen::Vector3f::Zero();
  Eigen::Vector3f sky_rgb = Eigen::Vector3f::Zero();
  Eigen::Vector3f ambient_rgb = Eigen::Vector3f::Constant(0.2f);
  float exposure = 1.0f;  ///< Multiplies everything.
};

/// The boxes that cast shadows: the parts of furniture and objects. A ray that starts
/// inside a box is not stopped by it, so that round parts inside their bounding boxes do
/// not shadow themselves.
class ShadowCasters {
 public:
  void add_object(const std::vector<geometry::OrientedBox>& parts);
  /// True if the segment from p along the unit direction d, up to length max_t, hits a box.
  bool blocked(const Eigen::Vector3f& p, const Eigen::Vector3f& d, float max_t) const;
  int boxes() const { return static_cast<int>(boxes_.size()); }

 private:
  struct Box {
    Eigen::Matrix3f R_WB_transposed;
    Eigen::Vector3f centre, half;
  };
  struct Group {
    Eigen::AlignedBox3f bounds;
    int first = 0, count = 0;
  };
  std::vector<Box> boxes_;
  std::vector<Group> groups_;
};

/// Fills mesh.vertex_light: ambient plus the three lights, each Lambertian and, but for the
/// ambient, tested for shadows from the vertex (moved 2 mm off its face) to the light.
void bake_lighting(const LightRig& rig, const ShadowCasters& casters, RenderMesh& mesh);

}  // namespace aos::sim
