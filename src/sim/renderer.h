#pragma once
// A z-buffer rasterizer for RenderMesh: RGB (flat-lit, patterned), depth along the
// optical axis and instance ids in one pass (docs/simulator.md, "Renderer").
// No allocation per frame: buffers are sized once per camera.

#include <cstdint>
#include <span>
#include <vector>

#include "geometry/camera.h"
#include "src/sim/render_mesh.h"

namespace aos::sim {

/// One frame. Pixel (u, v) is at index v * width + u, u to the right, v down; its centre
/// is (u + 0.5, v + 0.5) in the pinhole model of geometry::PinholeCamera.
/// The images are views: of the frame's own buffers, or, after bind(), of memory the caller
/// owns (aos.VectorEnv's batch slots), which the renderer then writes without a copy.
struct Frame {
  int width = 0, height = 0;
  std::span<std::uint8_t> rgb;        ///< 3 bytes a pixel, R G B.
  std::span<float> depth;             ///< Metres along +z of the camera; 0 = nothing.
  std::span<std::uint16_t> instance;  ///< Instance id; 0 = nothing.

  Frame() = default;
  Frame(const Frame&) = delete;  // the views may point into the frame itself
  Frame& operator=(const Frame&) = delete;

  /// Sizes the images for width x height, zeroed when their size changes. A bound frame
  /// keeps its memory and must already have that size.
  void resize(int width, int height);
  /// Points the images at the caller's memory (width * height pixels each; `instance` may be
  /// empty to keep the frame's own), copying what they held. The memory must outlive the
  /// frame or the next bind.
  void bind(int width, int height, std::span<std::uint8_t> rgb, std::span<float> depth,
            std::span<std::uint16_t> instance = {});

 private:
  std::vector<std::uint8_t> own_rgb_;
  std::vector<float> own_depth_;
  std::vector<std::uint16_t> own_instance_;
  bool bound_ = false;
};

struct RendererOptions {
  float near_m = 0.02f;  ///< Near clipping plane.
};

class Renderer {
 public:
  /// Keeps a reference to `mesh`, which must outlive the renderer.
  Renderer(const RenderMesh& mesh, const geometry::PinholeCamera& camera, RendererOptions options = {});

  /// Renders the view from X_WC (camera frame: x right, y down, z forward) into `frame`,
  /// resizing its buffers only if the camera size changed. The same as prepare(X_WC, frame)
  /// then draw_part(frame, 0, 1).
  void render(const Eigen::Isometry3d& X_WC, Frame& frame);

  /// A frame in parts, so that several threads can draw one frame (aos.VectorEnv): prepare
  /// culls, sorts and transforms the mesh and bins the triangles that face the camera by
  /// the blocks of kRowsPerBlock rows they may cover (one thread); draw_part(frame, k, n)
  /// then fills part k of n of `frame` (all three images): the blocks whose index is k
  /// modulo n, each with its own triangles only, so a part costs little more than its share
  /// of the rows. The parts of one prepared frame may be drawn concurrently, in any order,
  /// and give the bytes of render(): every pixel sees the same triangles in the same order
  /// with the same arithmetic.
  static constexpr int kRowsPerBlock = 32;
  void prepare(const Eigen::Isometry3d& X_WC, Frame& frame);
  void draw_part(Frame& frame, int part, int parts) const;
  /// The number of blocks of a frame: draw_part(frame, k, blocks()) draws block k alone.
  int blocks() const { return (camera_.height + kRowsPerBlock - 1) / kRowsPerBlock; }

  const geometry::PinholeCamera& camera() const { return camera_; }

 private:
  struct ClipVertex {
    float x, y, z, u, v;
    float r = 1.0f, g = 1.0f, b = 1.0f;  // world 2's baked light (RenderMesh::vertex_light)
  };
  // Draws the rows [row_begin, row_end) of triangle t.
  template <bool kLit>
  void draw_triangle(const RenderTriangle& t, const ClipVertex (&in)[3], int row_begin, int row_end,
                     Frame& frame) const;
  // kLit: world 2, the pixel's colour is the albedo times the light interpolated from the
  // vertices (affinely in the image); otherwise the triangle's flat-lit colour.
  template <bool kLit>
  void raster(const RenderTriangle& t, const ClipVertex& a, const ClipVertex& b, const ClipVertex& c, int row_begin,
              int row_end, Frame& frame) const;
  // Appends to candidates_ the front-facing triangles of the visible objects, in drawing
  // order, with the blocks they may cover; then fills the bins.
  void bin_triangles();

  const RenderMesh& mesh_;
  geometry::PinholeCamera camera_;
  RendererOptions options_;
  float fx_, cx_, cy_;
  std::vector<Eigen::Vector3f> camera_points_;  // per vertex, reused
  // The z-buffer (1/z), reused; mutable: draw_part writes only its own rows of it.
  mutable std::vector<float> inverse_depth_;
  std::vector<int> visible_objects_;            // reused
  // The triangles to draw, in order, with the first and last block each may cover.
  struct Candidate {
    int triangle, first_block, last_block;
  };
  std::vector<Candidate> candidates_;  // reused
  // Block b's triangles, in drawing order: bin_triangles_[bin_begin_[b], bin_begin_[b + 1]).
  std::vector<int> bin_begin_, bin_triangles_, cursor_;  // reused
};

}  // namespace aos::sim
