#pragma once
// Shape recipes: each object is a list of primitives in its own frame O (y up, resting on
// y = 0, front facing +z), drawn from a seeded generator so that a recipe can be measured
// (bounds) before it is placed and emitted.

#include <vector>

#include "src/common/random.h"
#include "src/sim/mesh_builder.h"
#include "src/sim/scene.h"

namespace aos::sim {

struct Primitive {
  enum class Kind { kBox, kTiltedBox, kFrustum, kEllipsoid } kind = Kind::kBox;
  Eigen::Vector3d center{0, 0, 0};  ///< Box centre / frustum bottom centre / ellipsoid centre.
  Eigen::Vector3d size{1, 1, 1};    ///< Box size / ellipsoid radii.
  double angle = 0.0;               ///< Box yaw or tilted-box pitch, radians.
  double r0 = 0, r1 = 0, height = 0;
  int segments = 12, rings = 6;
  Surface surface;
};

struct Shape {
  std::vector<Primitive> parts;
  /// Support surfaces offered to small objects, in O: top rectangles (centre, half sizes)
  /// at a height with a clearance above.
  struct Support {
    Eigen::Vector3d center;  ///< Centre of the rectangle, y = its height.
    double half_x = 0, half_z = 0;
    double clearance = 10.0;  ///< Free height above, metres.
  };
  std::vector<Support> supports;
};

/// Emits the shape at the pose (position, yaw); returns the object's oriented box.
geometry::OrientedBox emit(const Shape& shape, MeshBuilder& builder);

/// Local-frame bounds of a shape (what emit's box would be at the identity pose).
Eigen::AlignedBox3d local_bounds(const Shape& shape);

/// A recipe for any furniture, target or distractor category, with appearance and
/// proportions drawn from `rng`. `scale` > 0 multiplies furniture sizes (room style).
Shape make_shape(Category category, Random& rng, double scale = 1.0);

/// Scales a recipe about its origin by k > 0 (world 2's spread of target sizes).
void scale_shape(Shape& shape, double k);

/// Random appearance helpers (albedos in 0..1).
Surface random_surface(Random& rng, const Eigen::Vector3f& base, float variation,
                       bool patterned);

}  // namespace aos::sim
