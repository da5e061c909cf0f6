#pragma once
// A z-buffer rasterizer for RenderMesh: RGB (flat-lit, patterned), depth along the
// optical axis and instance ids in one pass (docs/simulator.md, "Renderer").
// No allocation per frame: buffers are sized once per camera.

#include <cstdint>
#include <vector>

#include "geometry/camera.h"
#include "src/sim/render_mesh.h"

namespace aos::sim {

/// One frame. Pixel (u, v) is at index v * width + u, u to the right, v down; its centre
/// is (u + 0.5, v + 0.5) in the pinhole model of geometry::PinholeCamera.
struct Frame {
  int width = 0, height = 0;
  std::vector<std::uint8_t> rgb;        ///< 3 bytes a pixel, R G B.
  std::vector<float> depth;             ///< Metres along +z of the camera; 0 = nothing.
  std::vector<std::uint16_t> instance;  ///< Instance id; 0 = nothing.
};

struct RendererOptions {
  float near_m = 0.02f;  ///< Near clipping plane.
};

class Renderer {
 public:
  /// Keeps a reference to `mesh`, which must outlive the renderer.
  Renderer(const RenderMesh& mesh, const geometry::PinholeCamera& camera, RendererOptions options = {});

  /// Renders the view from X_WC (camera frame: x right, y down, z forward) into `frame`,
  /// resizing its buffers only if the camera size changed.
  void render(const Eigen::Isometry3d& X_WC, Frame& frame);

  const geometry::PinholeCamera& camera() const { return camera_; }

 private:
  struct ClipVertex {
    float x, y, z, u, v;
  };
  void draw_triangle(const RenderTriangle& t, const ClipVertex (&in)[3], Frame& frame);
  void raster(const RenderTriangle& t, const ClipVertex& a, const ClipVertex& b, const ClipVertex& c,
              Frame& frame);

  const RenderMesh& mesh_;
  geometry::PinholeCamera camera_;
  RendererOptions options_;
  float fx_, cx_, cy_;
  std::vector<Eigen::Vector3f> camera_points_;  // per vertex, reused
  std::vector<float> inverse_depth_;            // the z-buffer (1/z), reused
  std::vector<int> visible_objects_;            // reused
};

}  // namespace aos::sim
