#include "src/sim/renderer.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>

#include "src/common/error.h"
#include "src/common/hot_loops.h"

namespace aos::sim {

namespace {

// depth = 1 / (1/z), 0 where nothing was drawn. The division runs for every pixel and the
// choice is a bitwise and (a conditional the compiler would turn back into a branch), so
// that the loop vectorises: 8 divisions at a time with AVX2, each the scalar one's bits.
AOS_HOT_LOOPS void depth_from_inverse(const float* __restrict inverse, float* __restrict depth, size_t n) {
  for (size_t i = 0; i < n; ++i) {
    const float q = 1.0f / inverse[i];
    std::uint32_t bits;
    std::memcpy(&bits, &q, sizeof bits);
    bits &= 0u - static_cast<std::uint32_t>(inverse[i] > 0.0f);  // all ones or 0 (+0.0f)
    std::memcpy(&depth[i], &bits, sizeof bits);
  }
}

}  // namespace

void Frame::resize(int w, int h) {
  if (width == w && height == h && !rgb.empty()) return;
  AOS_DEMAND(!bound_ && "a bound frame has the camera's size");
  const size_t pixels = static_cast<size_t>(w) * h;
  width = w, height = h;
  own_rgb_.assign(3 * pixels, 0), own_depth_.assign(pixels, 0.0f), own_instance_.assign(pixels, 0);
  rgb = own_rgb_, depth = own_depth_, instance = own_instance_;
}

void Frame::bind(int w, int h, std::span<std::uint8_t> to_rgb, std::span<float> to_depth,
                 std::span<std::uint16_t> to_instance) {
  const size_t pixels = static_cast<size_t>(w) * h;
  AOS_DEMAND(to_rgb.size() == 3 * pixels && to_depth.size() == pixels);
  AOS_DEMAND(to_instance.empty() || to_instance.size() == pixels);
  if (width != w || height != h) {
    bound_ = false;
    resize(w, h);
  }
  std::copy(rgb.begin(), rgb.end(), to_rgb.begin());
  std::copy(depth.begin(), depth.end(), to_depth.begin());
  rgb = to_rgb, depth = to_depth;
  if (!to_instance.empty()) {
    std::copy(instance.begin(), instance.end(), to_instance.begin());
    instance = to_instance;
  }
  bound_ = true;
}

Renderer::Renderer(const RenderMesh& mesh, const geometry::PinholeCamera& camera, RendererOptions options)
    : mesh_(mesh), camera_(camera), options_(options) {
  fx_ = static_cast<float>(camera.focal_px());
  cx_ = 0.5f * static_cast<float>(camera.width);
  cy_ = 0.5f * static_cast<float>(camera.height);
  camera_points_.resize(mesh.positions.size());
  visible_objects_.reserve(mesh.objects.size());
  // The bins' worst case (every triangle in every block), so that no frame allocates.
  candidates_.reserve(mesh.triangles.size());
  bin_begin_.reserve(blocks() + 1), cursor_.reserve(blocks());
  bin_triangles_.reserve(mesh.triangles.size() * blocks());
}

void Renderer::render(const Eigen::Isometry3d& X_WC, Frame& frame) {
  prepare(X_WC, frame);
  draw_part(frame, 0, 1);
}

void Renderer::prepare(const Eigen::Isometry3d& X_WC, Frame& frame) {
  const int w = camera_.width, h = camera_.height;
  const size_t pixels = static_cast<size_t>(w) * h;
  frame.resize(w, h);
  if (inverse_depth_.size() != pixels) inverse_depth_.assign(pixels, 0.0f);

  const Eigen::Isometry3d X_CW = X_WC.inverse();
  const Eigen::Matrix3f R = X_CW.linear().cast<float>();
  const Eigen::Vector3f t = X_CW.translation().cast<float>();
  const float tx = static_cast<float>(camera_.tan_half_hfov()) * 1.02f;
  const float ty = static_cast<float>(camera_.tan_half_vfov()) * 1.02f;
  const float near = options_.near_m;

  // Cull objects whose bounds lie outside one frustum plane; sort the rest near to far so
  // that the depth test rejects hidden pixels early.
  visible_objects_.clear();
  const Eigen::Vector3f eye = X_WC.translation().cast<float>();
  for (int i = 0; i < static_cast<int>(mesh_.objects.size()); ++i) {
    const Eigen::AlignedBox3f& b = mesh_.objects[i].bounds;
    bool out[5] = {true, true, true, true, true};
    for (int k = 0; k < 8; ++k) {
      const Eigen::Vector3f p = R * b.corner(static_cast<Eigen::AlignedBox3f::CornerType>(k)) + t;
      out[0] = out[0] && p.z() < near;
      out[1] = out[1] && p.x() > p.z() * tx;
      out[2] = out[2] && -p.x() > p.z() * tx;
      out[3] = out[3] && p.y() > p.z() * ty;
      out[4] = out[4] && -p.y() > p.z() * ty;
    }
    if (!(out[0] || out[1] || out[2] || out[3] || out[4])) visible_objects_.push_back(i);
  }
  std::sort(visible_objects_.begin(), visible_objects_.end(), [&](int a, int b) {
    return mesh_.objects[a].bounds.exteriorDistance(eye) < mesh_.objects[b].bounds.exteriorDistance(eye);
  });
  for (const int index : visible_objects_) {
    const RenderObject& o = mesh_.objects[index];
    for (int v = o.first_vertex; v < o.first_vertex + o.vertex_count; ++v) {
      camera_points_[v] = R * mesh_.positions[v] + t;
    }
  }
  bin_triangles();
}

void Renderer::bin_triangles() {
  const int w = camera_.width, h = camera_.height, blocks = this->blocks();
  const float near = options_.near_m;
  candidates_.clear();
  bin_begin_.assign(blocks + 1, 0);
  for (const int index : visible_objects_) {
    const RenderObject& o = mesh_.objects[index];
    for (int k = o.first_triangle; k < o.first_triangle + o.triangle_count; ++k) {
      const RenderTriangle& tri = mesh_.triangles[k];
      const Eigen::Vector3f& p0 = camera_points_[tri.v[0]];
      const Eigen::Vector3f& p1 = camera_points_[tri.v[1]];
      const Eigen::Vector3f& p2 = camera_points_[tri.v[2]];
      // Back faces point away from the camera centre (the origin of C).
      if ((p1 - p0).cross(p2 - p0).dot(p0) >= 0.0f) continue;
      const Eigen::Vector3f* p[3] = {&p0, &p1, &p2};
      int inside = 0;
      for (const auto* q : p) inside += q->z() >= near;
      if (inside == 0) continue;  // wholly behind the near plane: draw_triangle draws nothing
      int first = 0, last = blocks - 1;
      if (inside == 3) {
        // The rows it may cover, with two rows of slack each side (raster decides exactly); a
        // triangle clipped by the near plane may cover any row.
        float min_x = INFINITY, max_x = -INFINITY, min_y = INFINITY, max_y = -INFINITY;
        for (const auto* q : p) {
          const float iz = 1.0f / q->z();
          const float sx = fx_ * q->x() * iz + cx_, sy = fx_ * q->y() * iz + cy_;
          min_x = std::min(min_x, sx), max_x = std::max(max_x, sx);
          min_y = std::min(min_y, sy), max_y = std::max(max_y, sy);
        }
        if (max_x < -1.0f || min_x > w + 1.0f || max_y < -1.0f || min_y > h + 1.0f) continue;
        const int y0 = std::max(0, static_cast<int>(std::floor(min_y)) - 2);
        const int y1 = std::min(h - 1, static_cast<int>(std::ceil(max_y)) + 2);
        first = y0 / kRowsPerBlock, last = y1 / kRowsPerBlock;
      }
      candidates_.push_back({k, first, last});
      for (int b = first; b <= last; ++b) ++bin_begin_[b + 1];
    }
  }
  for (int b = 0; b < blocks; ++b) bin_begin_[b + 1] += bin_begin_[b];
  bin_triangles_.resize(bin_begin_[blocks]);
  // Fill each bin in candidate order (the drawing order), with a cursor per block.
  cursor_.assign(bin_begin_.begin(), bin_begin_.end() - 1);
  for (const Candidate& c : candidates_) {
    for (int b = c.first_block; b <= c.last_block; ++b) bin_triangles_[cursor_[b]++] = c.triangle;
  }
}

void Renderer::draw_part(Frame& frame, int part, int parts) const {
  AOS_DEMAND(parts >= 1 && part >= 0 && part < parts);
  const int w = camera_.width, h = camera_.height;
  for (int block = part; block < blocks(); block += parts) {
    const int row_begin = block * kRowsPerBlock, row_end = std::min(h, row_begin + kRowsPerBlock);
    const size_t first = static_cast<size_t>(row_begin) * w, count = static_cast<size_t>(row_end - row_begin) * w;
    std::fill_n(inverse_depth_.begin() + first, count, 0.0f);
    std::fill_n(frame.instance.begin() + first, count, 0);
    std::fill_n(frame.rgb.begin() + 3 * first, 3 * count, 0);
    const bool lit = !mesh_.vertex_light.empty();
    for (int j = bin_begin_[block]; j < bin_begin_[block + 1]; ++j) {
      const RenderTriangle& tri = mesh_.triangles[bin_triangles_[j]];
      ClipVertex in[3];
      for (int i = 0; i < 3; ++i) {
        const Eigen::Vector3f& p = camera_points_[tri.v[i]];
        const Eigen::Vector2f& uv = mesh_.pattern_uv[tri.v[i]];
        in[i] = {p.x(), p.y(), p.z(), uv.x(), uv.y()};
        if (lit) {
          const Eigen::Vector3f& l = mesh_.vertex_light[tri.v[i]];
          in[i].r = l.x(), in[i].g = l.y(), in[i].b = l.z();
        }
      }
      if (lit) {
        draw_triangle<true>(tri, in, row_begin, row_end, frame);
      } else {
        draw_triangle<false>(tri, in, row_begin, row_end, frame);
      }
    }
    depth_from_inverse(inverse_depth_.data() + first, frame.depth.data() + first, count);
  }
}

template <bool kLit>
void Renderer::draw_triangle(const RenderTriangle& t, const ClipVertex (&in)[3], int row_begin, int row_end,
                             Frame& frame) const {
  const float near = options_.near_m;
  const bool inside[3] = {in[0].z >= near, in[1].z >= near, in[2].z >= near};
  if (inside[0] && inside[1] && inside[2]) {
    raster<kLit>(t, in[0], in[1], in[2], row_begin, row_end, frame);
    return;
  }
  if (!inside[0] && !inside[1] && !inside[2]) return;
  // Clip against z = near: at most 4 vertices, drawn as a fan.
  ClipVertex out[4];
  int n = 0;
  for (int i = 0; i < 3; ++i) {
    const ClipVertex& a = in[i];
    const ClipVertex& b = in[(i + 1) % 3];
    if (inside[i]) out[n++] = a;
    if (inside[i] != inside[(i + 1) % 3]) {
      const float s = (near - a.z) / (b.z - a.z);
      out[n++] = {a.x + s * (b.x - a.x), a.y + s * (b.y - a.y), near, a.u + s * (b.u - a.u), a.v + s * (b.v - a.v),
                  a.r + s * (b.r - a.r), a.g + s * (b.g - a.g), a.b + s * (b.b - a.b)};
    }
  }
  for (int i = 1; i + 1 < n; ++i) raster<kLit>(t, out[0], out[i], out[i + 1], row_begin, row_end, frame);
}

template <bool kLit>
void Renderer::raster(const RenderTriangle& t, const ClipVertex& a, const ClipVertex& b, const ClipVertex& c,
                      int row_begin, int row_end, Frame& frame) const {
  const int w = camera_.width;
  // Screen positions and the perspective-correct interpolants 1/z, u/z, v/z.
  double sx[3], sy[3];
  float iz[3], uz[3], vz[3], lr[3], lg[3], lb[3];
  const ClipVertex* p[3] = {&a, &b, &c};
  for (int i = 0; i < 3; ++i) {
    iz[i] = 1.0f / p[i]->z;
    sx[i] = static_cast<double>(fx_) * p[i]->x * iz[i] + cx_;
    sy[i] = static_cast<double>(fx_) * p[i]->y * iz[i] + cy_;
    uz[i] = p[i]->u * iz[i];
    vz[i] = p[i]->v * iz[i];
    if constexpr (kLit) lr[i] = p[i]->r, lg[i] = p[i]->g, lb[i] = p[i]->b;
  }
  const double area = (sx[1] - sx[0]) * (sy[2] - sy[0]) - (sx[2] - sx[0]) * (sy[1] - sy[0]);
  if (std::abs(area) < 1e-12) return;
  const double min_x = std::min({sx[0], sx[1], sx[2]}), max_x = std::max({sx[0], sx[1], sx[2]});
  const double min_y = std::min({sy[0], sy[1], sy[2]}), max_y = std::max({sy[0], sy[1], sy[2]});
  const int y_begin = std::max(row_begin, static_cast<int>(std::ceil(min_y - 0.5)));
  const int y_end = std::min(row_end - 1, static_cast<int>(std::floor(max_y - 0.5)));
  if (y_begin > y_end || max_x < 0.5 || min_x > w - 0.5) return;
  // Barycentric coordinate i = A_i * x + B_i * y + C_i (x, y: pixel-centre coordinates).
  double A[3], B[3], C[3];
  for (int i = 0; i < 3; ++i) {
    const int j = (i + 1) % 3, k = (i + 2) % 3;
    A[i] = (sy[j] - sy[k]) / area;
    B[i] = (sx[k] - sx[j]) / area;
    C[i] = (sx[j] * sy[k] - sx[k] * sy[j]) / area;
  }
  auto plane = [&](const float (&f)[3], double& dx, double& dy, double& c0) {
    dx = A[0] * f[0] + A[1] * f[1] + A[2] * f[2];
    dy = B[0] * f[0] + B[1] * f[1] + B[2] * f[2];
    c0 = C[0] * f[0] + C[1] * f[1] + C[2] * f[2];
  };
  double iz_dx, iz_dy, iz_c, uz_dx, uz_dy, uz_c, vz_dx, vz_dy, vz_c;
  plane(iz, iz_dx, iz_dy, iz_c);
  plane(uz, uz_dx, uz_dy, uz_c);
  plane(vz, vz_dx, vz_dy, vz_c);
  // World 2's light varies slowly over small (gridded) faces: it is interpolated affinely in
  // the image (Gouraud), which needs no division per pixel.
  double lr_dx = 0, lr_dy = 0, lr_c = 0, lg_dx = 0, lg_dy = 0, lg_c = 0, lb_dx = 0, lb_dy = 0, lb_c = 0;
  if constexpr (kLit) {
    plane(lr, lr_dx, lr_dy, lr_c);
    plane(lg, lg_dx, lg_dy, lg_c);
    plane(lb, lb_dx, lb_dy, lb_c);
  }
  constexpr double kEdgeSlack = 1e-9;  // closes hairline cracks between neighbours
  std::uint8_t* rgb = frame.rgb.data();
  std::uint16_t* ids = frame.instance.data();
  float* zbuf = inverse_depth_.data();
  for (int y = y_begin; y <= y_end; ++y) {
    const double py = y + 0.5;
    double lo = 0.5, hi = w - 0.5;  // pixel-centre range
    bool empty = false;
    for (int i = 0; i < 3; ++i) {
      const double rest = B[i] * py + C[i] + kEdgeSlack;
      if (A[i] > 0) lo = std::max(lo, -rest / A[i]);
      else if (A[i] < 0) hi = std::min(hi, -rest / A[i]);
      else if (rest < 0) empty = true;
    }
    if (empty || lo > hi) continue;
    const int x_begin = std::max(0, static_cast<int>(std::ceil(lo - 0.5)));
    const int x_end = std::min(w - 1, static_cast<int>(std::floor(hi - 0.5)));
    const float row_iz = static_cast<float>(iz_c + iz_dy * py + iz_dx * 0.5);
    const float row_uz = static_cast<float>(uz_c + uz_dy * py + uz_dx * 0.5);
    const float row_vz = static_cast<float>(vz_c + vz_dy * py + vz_dx * 0.5);
    const float diz = static_cast<float>(iz_dx), duz = static_cast<float>(uz_dx), dvz = static_cast<float>(vz_dx);
    [[maybe_unused]] const float row_lr = static_cast<float>(lr_c + lr_dy * py + lr_dx * 0.5);
    [[maybe_unused]] const float row_lg = static_cast<float>(lg_c + lg_dy * py + lg_dx * 0.5);
    [[maybe_unused]] const float row_lb = static_cast<float>(lb_c + lb_dy * py + lb_dx * 0.5);
    [[maybe_unused]] const float dlr = static_cast<float>(lr_dx), dlg = static_cast<float>(lg_dx),
                                 dlb = static_cast<float>(lb_dx);
    std::size_t index = static_cast<std::size_t>(y) * w + x_begin;
    for (int x = x_begin; x <= x_end; ++x, ++index) {
      const float z_inv = row_iz + diz * x;
      if (!(z_inv > zbuf[index])) continue;
      zbuf[index] = z_inv;
      ids[index] = t.instance;
      bool second = false;
      if (t.pattern != Pattern::kSolid) {
        const float inv = 1.0f / z_inv;
        const float u = (row_uz + duz * x) * inv, v = (row_vz + dvz * x) * inv;
        const float fu = std::floor(u), fv = std::floor(v);
        switch (t.pattern) {
          case Pattern::kStripes: second = (static_cast<int>(fu) & 1) != 0; break;
          case Pattern::kChecker: second = ((static_cast<int>(fu) + static_cast<int>(fv)) & 1) != 0; break;
          case Pattern::kGrid: second = (u - fu) < 0.08f || (v - fv) < 0.08f; break;
          case Pattern::kSolid: break;
        }
      }
      const std::uint8_t* colour = second ? t.rgb_b.data() : t.rgb_a.data();
      if constexpr (kLit) {
        const float r = std::max(0.0f, row_lr + dlr * x), g = std::max(0.0f, row_lg + dlg * x),
                    b = std::max(0.0f, row_lb + dlb * x);
        rgb[3 * index] = static_cast<std::uint8_t>(std::min(255.0f, colour[0] * r + 0.5f));
        rgb[3 * index + 1] = static_cast<std::uint8_t>(std::min(255.0f, colour[1] * g + 0.5f));
        rgb[3 * index + 2] = static_cast<std::uint8_t>(std::min(255.0f, colour[2] * b + 0.5f));
      } else {
        rgb[3 * index] = colour[0];
        rgb[3 * index + 1] = colour[1];
        rgb[3 * index + 2] = colour[2];
      }
    }
  }
}

}  // namespace aos::sim
