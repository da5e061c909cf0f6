#include "src/detect/proposals.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstring>

#include "src/common/error.h"
#include "src/common/hot_loops.h"
#include "src/detect/pixel_loops.h"

namespace aos::detect {

namespace {

namespace pl = pixel_loops;

// Calls visit(s, v, u_begin, u_end) for each run of a row's pixels that belong to one
// segment, in raster order.
template <typename Visit>
inline void for_each_segment_run(const int* segment, int w, int h, Visit&& visit) {
  for (int v = 0; v < h; ++v) {
    const int* row = segment + static_cast<size_t>(v) * w;
    for (int u = 0; u < w;) {
      const int s = row[u];
      int end = u + 1;
      while (end < w && row[end] == s) ++end;
      if (s >= 0) visit(s, v, u, end);
      u = end;
    }
  }
}

}  // namespace

void RegionStats::add(const RegionStats& o) {
  pixels += o.pixels, depth_sum += o.depth_sum, area_m2 += o.area_m2;
  p_sum += o.p_sum, pp_sum += o.pp_sum;
  up += o.up, down += o.down, horizontal += o.horizontal, ny_sum += o.ny_sum;
  nx_sum += o.nx_sum, nz_sum += o.nz_sum, nxx_sum += o.nxx_sum, nzz_sum += o.nzz_sum, nxz_sum += o.nxz_sum;
  nh_len_sum += o.nh_len_sum;
  rgb_sum += o.rgb_sum, rgb2_sum += o.rgb2_sum;
  for (int k = 0; k < 8; ++k) hue[k] += o.hue[k];
  low_saturation += o.low_saturation;
  for (int k = 0; k < 3; ++k) value[k] += o.value[k];
  gradient_sum += o.gradient_sum;
  for (int k = 0; k < 4; ++k) gradient_orientation[k] += o.gradient_orientation[k];
  y_min = std::min(y_min, o.y_min), y_max = std::max(y_max, o.y_max);
  x_min = std::min(x_min, o.x_min), x_max = std::max(x_max, o.x_max);
  z_min = std::min(z_min, o.z_min), z_max = std::max(z_max, o.z_max);
  u_min = std::min(u_min, o.u_min), u_max = std::max(u_max, o.u_max);
  v_min = std::min(v_min, o.v_min), v_max = std::max(v_max, o.v_max);
  boundary += o.boundary, boundary_border += o.boundary_border, boundary_behind += o.boundary_behind;
  boundary_rests += o.boundary_rests;
  segments += o.segments;
}

float RegionStats::extent_m() const {
  if (pixels <= 0) return 0.0f;
  const float dx = x_max - x_min, dy = y_max - y_min, dz = z_max - z_min;
  return std::sqrt(dx * dx + dy * dy + dz * dz);
}

void ProposalGenerator::PairStats::add(const PairStats& o) {
  adjacent += o.adjacent, touch += o.touch, self_behind += o.self_behind, other_behind += o.other_behind;
  self_rests += o.self_rests, other_rests += o.other_rests;
}

ProposalGenerator::PairStats ProposalGenerator::PairStats::flipped() const {
  PairStats f = *this;
  std::swap(f.self_behind, f.other_behind);
  std::swap(f.self_rests, f.other_rests);
  return f;
}

constexpr size_t kColourCacheSize = 4096;

ProposalGenerator::ProposalGenerator(ProposalOptions options) : options_(options), colour_cache_(kColourCacheSize) {}

// The same operations, in the same order, as when they ran for every pixel: the cache
// changes how often they run, not a bit of what they give.
inline const ProposalGenerator::ColourTerms& ProposalGenerator::colour_terms(const std::uint8_t* c) {
  const std::uint32_t key = static_cast<std::uint32_t>(c[0]) << 16 | static_cast<std::uint32_t>(c[1]) << 8 | c[2];
  ColourTerms& t = colour_cache_[(key * 2654435761u) >> 20];
  static_assert(kColourCacheSize == 1u << 12);
  if (t.key == key) return t;
  t.key = key;
  const Eigen::Vector3d rgb(c[0] / 255.0, c[1] / 255.0, c[2] / 255.0);
  t.rgb = rgb;
  t.rgb2 = rgb.cwiseProduct(rgb);
  const double mx = rgb.maxCoeff(), mn = rgb.minCoeff(), chroma = mx - mn;
  const double sat = mx > 1e-6 ? chroma / mx : 0.0;
  t.hue_bin = -1;
  t.saturation = sat;
  if (!(sat < 0.15 || chroma < 1e-6)) {
    double hue;
    if (mx == rgb.x()) {
      // fmod(h + 6, 6) for h in [-1, 1], exactly (Sterbenz: the subtraction is exact).
      hue = (rgb.y() - rgb.z()) / chroma + 6.0;
      if (hue >= 6.0) hue -= 6.0;
    }
    else if (mx == rgb.y()) hue = (rgb.z() - rgb.x()) / chroma + 2.0;
    else hue = (rgb.x() - rgb.y()) / chroma + 4.0;
    t.hue_bin = static_cast<std::int8_t>(std::min(7, static_cast<int>(hue / 6.0 * 8.0)));
  }
  t.value_bin = static_cast<std::int8_t>(mx < 0.3 ? 0 : mx < 0.7 ? 1 : 2);
  return t;
}

int ProposalGenerator::find(int i) {
  while (parent_[i] != i) {
    parent_[i] = parent_[parent_[i]];
    i = parent_[i];
  }
  return i;
}


AOS_HOT_LOOPS void ProposalGenerator::run(const sim::Observation& frame) {
  const sim::Observation* source = &frame;
  sim::Observation smoothed_frame;
  if (options_.depth_smoothing_px > 0) {
    const int w = frame.width, h = frame.height, r = options_.depth_smoothing_px;
    const float ratio = options_.depth_smoothing_ratio;
    smoothing_rows_.resize(frame.depth.size());
    smoothed_.resize(frame.depth.size());
    pl::smooth_depth(frame.depth.data(), smoothing_rows_.data(), smoothed_.data(), w, h, r, ratio);
    smoothed_frame = frame;
    smoothed_frame.depth = smoothed_;
    smoothed_span_ = smoothed_;
    source = &smoothed_frame;
  }
  const sim::Observation& o = *source;
  compute_frame_points(o, points_, FramePointOptions{options_.floor_height_m});
  depth_ = options_.depth_smoothing_px > 0 ? &smoothed_span_ : &frame.depth;
  const size_t n = points_.size();
  structure_.resize(n);
  pl::mark_structure(points_.y.data(), points_.ny.data(), points_.valid.data(), n, options_.floor_height_m,
                 options_.ceiling_height_m, structure_.data());
  label_segments();
  accumulate_stats(o);
  group();
}

// The small-part segments of ProposalOptions::small_part_interior_pixels: components of the
// pixels left without a segment (4-neighbours within the 3D gap), in raster order of their
// first pixel. Returns the new segment count; segment_offset_ gets their pixel counts.
int ProposalGenerator::small_part_segments(int segments) {
  const int w = points_.width, h = points_.height;
  const size_t n = points_.size();
  // 1: a loose pixel not yet reached by a flood fill, 2: reached, 0: not loose (or in a
  // small-part segment already); set in one pass that vectorises.
  loose_.resize(n);
  pl::mark_loose(structure_.data(), points_.valid.data(), segment_of_pixel_.data(), n, loose_.data());
  // The 3D-gap test of every pixel against its four neighbours, first, in loops that
  // vectorise: bit k of near_links_[i] is set when neighbour k (right, left, down, up; none
  // beyond the image's border) is within pixel i's gap. The fills below read only the bits
  // of loose pixels, so rows without one are skipped.
  near_links_.assign(n, 0);
  const float* X = points_.x.data();
  const float* Y = points_.y.data();
  const float* Z = points_.z.data();
  const float* D = depth_->data();
  const float gap_m = options_.gap_m, gap_per_m = options_.gap_per_m;
  std::uint8_t* links = near_links_.data();
  for (int v = 0; v < h; ++v) {
    const size_t row = static_cast<size_t>(v) * w;
    if (std::memchr(loose_.data() + row, 1, static_cast<size_t>(w)) == nullptr) continue;
    pl::near_links(X, Y, Z, D, row, row + w - 1, 1, gap_m, gap_per_m, 1, links);
    pl::near_links(X, Y, Z, D, row + 1, row + w, -1, gap_m, gap_per_m, 2, links);
    if (v + 1 < h) pl::near_links(X, Y, Z, D, row, row + w, w, gap_m, gap_per_m, 4, links);
    if (v > 0) pl::near_links(X, Y, Z, D, row, row + w, -static_cast<std::ptrdiff_t>(w), gap_m, gap_per_m, 8, links);
  }
  const std::ptrdiff_t step[4] = {1, -1, w, -static_cast<std::ptrdiff_t>(w)};
  for (size_t start = 0; start < n; ++start) {
    // The next loose pixel not yet reached (memchr scans many bytes at a time).
    const void* next = std::memchr(loose_.data() + start, 1, n - start);
    if (next == nullptr) break;
    start = static_cast<size_t>(static_cast<const std::uint8_t*>(next) - loose_.data());
    // Flood fill from `start`; component_queue_ holds the component's pixels afterwards.
    component_queue_.clear();
    component_queue_.push_back(static_cast<int>(start));
    loose_[start] = 2;
    int interior = 0;
    for (size_t q = 0; q < component_queue_.size(); ++q) {
      const size_t i = static_cast<size_t>(component_queue_[q]);
      int inside = 0;
      for (int k = 0; k < 4; ++k) {
        if (!(links[i] >> k & 1)) continue;
        const size_t j = static_cast<size_t>(static_cast<std::ptrdiff_t>(i) + step[k]);
        if (loose_[j] == 0) continue;
        ++inside;
        if (loose_[j] == 1) {
          loose_[j] = 2;
          component_queue_.push_back(static_cast<int>(j));
        }
      }
      if (inside == 4) ++interior, loose_[i] = 3;  // 3: reached and interior
    }
    if (interior < options_.small_part_interior_pixels) continue;
    // With the trim, only the interior and the pixels next to it: a thin strip that the
    // component reaches (the front edge of the shelf a statue stands on) has no interior
    // and stays loose, for the sweep below.
    int kept = 0;
    if (options_.small_part_trim) {
      component_core_.assign(component_queue_.size(), 0);
      for (size_t q = 0; q < component_queue_.size(); ++q) {
        const size_t i = static_cast<size_t>(component_queue_[q]);
        bool core = loose_[i] == 3;
        for (int k = 0; k < 4 && !core; ++k) core = (links[i] >> k & 1) && loose_[static_cast<size_t>(static_cast<std::ptrdiff_t>(i) + step[k])] == 3;
        component_core_[q] = core;
      }
    }
    // A segment now: no longer loose for the components after it.
    for (size_t q = 0; q < component_queue_.size(); ++q) {
      const size_t i = static_cast<size_t>(component_queue_[q]);
      if (options_.small_part_trim && !component_core_[q]) {
        loose_[i] = 2;
        continue;
      }
      segment_of_pixel_[i] = segments, loose_[i] = 0, ++kept;
    }
    segment_offset_.push_back(kept);
    ++segments;
  }
  return segments;
}

AOS_HOT_LOOPS void ProposalGenerator::label_segments() {
  const int w = points_.width, h = points_.height;
  const size_t n = points_.size();
  // Join flags first, in a loop without branches that vectorises: join_left_[i] says pixel
  // i joins i - 1, join_up_[i] that it joins i - w. Two pixels join when both are
  // candidates (reliable normal, not structure), their 3D step is at most the gap, and
  // each lies on or behind the other's tangent plane (local convexity).
  const float* X = points_.x.data();
  const float* Y = points_.y.data();
  const float* Z = points_.z.data();
  const float* NX = points_.nx.data();
  const float* NY = points_.ny.data();
  const float* NZ = points_.nz.data();
  candidate_.resize(n);
  pl::mark_candidates(structure_.data(), points_.valid.data(), n, candidate_.data());
  join_left_.resize(n);
  join_up_.resize(n);
  const pl::JoinParameters jp{options_.gap_m, options_.gap_per_m, options_.plane_tolerance_m, options_.plane_tolerance_per_m,
                          options_.sharp_crease_deg > 0.0f
                              ? static_cast<float>(std::cos(options_.sharp_crease_deg * 3.14159265358979323846 / 180.0))
                              : -2.0f};
  for (int v = 0; v < h; ++v) {
    const size_t row = static_cast<size_t>(v) * w;
    pl::join_flags(X, Y, Z, NX, NY, NZ, depth_->data(), candidate_.data(), row + 1, row + w, 1, jp, join_left_.data());
    join_left_[row] = 0;
    if (v > 0) {
      pl::join_flags(X, Y, Z, NX, NY, NZ, depth_->data(), candidate_.data(), row, row + w, static_cast<size_t>(w), jp,
                 join_up_.data());
    } else {
      for (int u = 0; u < w; ++u) join_up_[row + u] = 0;
    }
  }
  // Labelling by runs: a row's candidates split into runs that join_left_ chains. A run
  // takes the label of the pixels above it that it joins, uniting their labels (union-find
  // on the labels, far fewer than pixels), or a new label when it joins none. Labels grow
  // with the first run of a component and a union keeps the smaller one, so a component's
  // root is the label of its first pixel in raster order.
  label_.resize(n);  // read only where candidate_ is set
  parent_.clear();
  label_pixels_.clear();
  runs_.clear();
  int* label = label_.data();
  const std::uint8_t* candidate = candidate_.data();
  const std::uint8_t* left = join_left_.data();
  const std::uint8_t* up = join_up_.data();
  for (int v = 0; v < h; ++v) {
    const size_t row = static_cast<size_t>(v) * w;
    for (int u = 0; u < w;) {
      if (!candidate[row + u]) {
        ++u;
        continue;
      }
      int end = u + 1;
      while (end < w && left[row + end]) ++end;
      int l = -1, last_above = -1;
      for (size_t i = row + u; i < row + end; ++i) {
        if (!up[i] || label[i - w] == last_above) continue;
        last_above = label[i - w];
        const int root = find(last_above);
        if (l < 0) {
          l = root;
        } else if (root != l) {
          parent_[std::max(root, l)] = std::min(root, l);
          l = std::min(root, l);
        }
      }
      if (l < 0) {
        l = static_cast<int>(parent_.size());
        parent_.push_back(l);
        label_pixels_.push_back(0);
      }
      std::fill(label + row + u, label + row + end, l);
      label_pixels_[l] += end - u;
      runs_.push_back(Run{static_cast<int>(row) + u, end - u, l});
      u = end;
    }
  }
  // Component sizes, then ids for components of at least min_segment_pixels in the order
  // of their roots, which is that of their first pixels (deterministic).
  const size_t labels = parent_.size();
  root_size_.assign(labels, 0);
  for (size_t l = 0; l < labels; ++l) root_size_[find(static_cast<int>(l))] += label_pixels_[l];
  root_segment_.assign(labels, -1);
  int segments = 0;
  for (size_t r = 0; r < labels; ++r) {
    if (parent_[r] == static_cast<int>(r) && root_size_[r] >= options_.min_segment_pixels) root_segment_[r] = segments++;
  }
  std::vector<int>& segment_of_label = label_pixels_;  // free now
  for (size_t l = 0; l < labels; ++l) segment_of_label[l] = root_segment_[find(static_cast<int>(l))];
  segment_of_pixel_.assign(n, -1);
  for (const Run& run : runs_) {
    const int s = segment_of_label[run.label];
    if (s >= 0) std::fill_n(segment_of_pixel_.begin() + run.first, run.count, s);
  }
  // Pixel counts per segment (segment_offset_[s + 1]), completed by the fill below; the
  // prefix sum then gives each segment's range of pixel_order_.
  segment_offset_.assign(segments + 1, 0);
  for (size_t r = 0; r < labels; ++r) {
    if (root_segment_[r] >= 0) segment_offset_[root_segment_[r] + 1] = root_size_[r];
  }
  if (options_.small_part_interior_pixels > 0) segments = small_part_segments(segments);
  // Pixels on faces too narrow for a reliable normal never bridge two segments: they join
  // the nearest (in 3D) labelled neighbour afterwards, sweeping forwards and backwards.
  unreliable_.resize(n);
  const size_t unreliable = pl::collect_unreliable(structure_.data(), points_.valid.data(), n, unreliable_.data());
  for (int pass = 0; pass < 4; ++pass) {
    const bool forward = pass % 2 == 0;
    for (size_t k = 0; k < unreliable; ++k) {
      const size_t i = static_cast<size_t>(unreliable_[forward ? k : unreliable - 1 - k]);
      if (segment_of_pixel_[i] >= 0) continue;
      const int u = static_cast<int>(i % w), v = static_cast<int>(i / w);
      const float z = (*depth_)[i];
      const float gap = options_.gap_m + options_.gap_per_m * z;
      float best = gap * gap;
      const int du[4] = {1, -1, 0, 0}, dv[4] = {0, 0, 1, -1};
      for (int q = 0; q < 4; ++q) {
        const int uu = u + du[q], vv = v + dv[q];
        if (uu < 0 || vv < 0 || uu >= w || vv >= h) continue;
        const size_t j = static_cast<size_t>(vv) * w + uu;
        if (segment_of_pixel_[j] < 0) continue;
        const float d = points_.distance2(i, j);
        if (d < best) best = d, segment_of_pixel_[i] = segment_of_pixel_[j];
      }
      if (segment_of_pixel_[i] >= 0) ++segment_offset_[segment_of_pixel_[i] + 1];
    }
  }
  // Pixels of each segment, contiguous (counting sort).
  for (int s = 0; s < segments; ++s) segment_offset_[s + 1] += segment_offset_[s];
  pixel_order_.resize(static_cast<size_t>(segment_offset_[segments]));
  std::vector<int>& cursor = root_size_;  // free now
  cursor.resize(std::max<size_t>(cursor.size(), static_cast<size_t>(segments)));
  for (int s = 0; s < segments; ++s) cursor[s] = segment_offset_[s];
  segment_runs_.clear();
  for_each_segment_run(segment_of_pixel_.data(), w, h, [&](int s, int v, int u_begin, int u_end) {
    segment_runs_.push_back(SegmentRun{s, v, u_begin, u_end});
    int* out = pixel_order_.data() + cursor[s];
    for (int u = u_begin; u < u_end; ++u) *out++ = v * w + u;
    cursor[s] += u_end - u_begin;
  });
  segment_stats_.assign(segments, RegionStats{});
}

std::pair<const int*, const int*> ProposalGenerator::segment_pixels(int s) const {
  return {pixel_order_.data() + segment_offset_[s], pixel_order_.data() + segment_offset_[s + 1]};
}

AOS_HOT_LOOPS void ProposalGenerator::accumulate_stats(const sim::Observation& o) {
  const int w = points_.width, h = points_.height;
  const int segments = segment_count();
  if (static_cast<int>(links_.size()) < segments) links_.resize(segments);
  for (int s = 0; s < segments; ++s) links_[s].clear();
  const Eigen::Vector3f cam = points_.camera_W;
  const float f2 = points_.focal_px * points_.focal_px;
  grey_.resize(o.rgb.size() / 3);
  for (size_t i = 0; i < grey_.size(); ++i) {
    const std::uint8_t* c = &o.rgb[3 * i];
    grey_[i] = (0.299f * c[0] + 0.587f * c[1] + 0.114f * c[2]) * (1.0f / 255.0f);
  }
  const float* grey = grey_.data();
  const float* X = points_.x.data();
  const float* Y = points_.y.data();
  const float* Z = points_.z.data();
  const float* NX = points_.nx.data();
  const float* NY = points_.ny.data();
  const float* NZ = points_.nz.data();
  const int* segment = segment_of_pixel_.data();
  // Both passes visit the pixels in raster order, one run of a segment's pixels at a time
  // (segment_runs_), so that the frame's arrays stream through the cache; a run continues
  // its segment's sums from where the last one left them, so each segment still takes its
  // pixels in the order of segment_pixels() (raster order) and its sums have the same bits.
  //
  // Bounds first: segments that can never be proposals (walls, large furniture, rugs) get
  // their bounds only, which is all eligible() looks at.
  for (int s = 0; s < segments; ++s) {
    segment_stats_[s].segments = 1;
    segment_stats_[s].pixels = static_cast<double>(segment_offset_[s + 1] - segment_offset_[s]);
  }
  for (const auto [s, v, u_begin, u_end] : segment_runs_) {
    RegionStats& st = segment_stats_[s];
    // In locals: through the reference the compiler stored every minimum back each pixel.
    float x_min = st.x_min, x_max = st.x_max, y_min = st.y_min, y_max = st.y_max, z_min = st.z_min, z_max = st.z_max;
    const size_t row = static_cast<size_t>(v) * w;
    for (size_t i = row + u_begin; i < row + u_end; ++i) {
      y_min = std::min(y_min, Y[i]), y_max = std::max(y_max, Y[i]);
      x_min = std::min(x_min, X[i]), x_max = std::max(x_max, X[i]);
      z_min = std::min(z_min, Z[i]), z_max = std::max(z_max, Z[i]);
    }
    st.x_min = x_min, st.x_max = x_max, st.y_min = y_min, st.y_max = y_max, st.z_min = z_min, st.z_max = z_max;
  }
  eligible_.resize(static_cast<size_t>(segments));
  run_area_.resize(static_cast<size_t>(w));
  run_normal_xz_.resize(static_cast<size_t>(w));
  for (int s = 0; s < segments; ++s) {
    const RegionStats& bounds = segment_stats_[s];
    eligible_[s] = eligible(bounds);
    if (!eligible_[s]) continue;
    RegionStats st;  // the sums from zero, the first pass's world bounds
    st.segments = 1;
    st.y_min = bounds.y_min, st.y_max = bounds.y_max, st.x_min = bounds.x_min, st.x_max = bounds.x_max;
    st.z_min = bounds.z_min, st.z_max = bounds.z_max;
    segment_stats_[s] = st;
  }
  for (const auto [s, v, u_begin, u_end] : segment_runs_) {
    if (!eligible_[s]) continue;
    // A local accumulator (not a reference into the vector) so that the sums can stay in
    // registers across the run.
    RegionStats st = segment_stats_[s];
    int last_link = -1;
    const size_t first = static_cast<size_t>(v) * w + u_begin;
    pl::run_terms(X, Y, Z, NX, NY, NZ, o.depth.data(), first, u_end - u_begin, cam.x(), cam.y(), cam.z(), f2,
              run_area_.data(), run_normal_xz_.data());
    for (int u = u_begin; u < u_end; ++u) {
      const size_t i = static_cast<size_t>(v) * w + u;
      const Eigen::Vector3f p = points_.p_W(i);
      const Eigen::Vector3f nn = points_.n_W(i);
      const float z = o.depth[i];
      st.pixels += 1;
      st.depth_sum += z;
      st.area_m2 += run_area_[u - u_begin];
      const Eigen::Vector3d pd = p.cast<double>();
      st.p_sum += pd;
      st.pp_sum(0, 0) += pd.x() * pd.x(), st.pp_sum(0, 1) += pd.x() * pd.y(), st.pp_sum(0, 2) += pd.x() * pd.z();
      st.pp_sum(1, 1) += pd.y() * pd.y(), st.pp_sum(1, 2) += pd.y() * pd.z(), st.pp_sum(2, 2) += pd.z() * pd.z();
      if (nn.y() > 0.9f) st.up += 1;
      else if (nn.y() < -0.9f) st.down += 1;
      else if (std::abs(nn.y()) < 0.2f) st.horizontal += 1;
      st.ny_sum += nn.y();
      const double hx = nn.x(), hz = nn.z();
      st.nx_sum += hx, st.nz_sum += hz, st.nxx_sum += hx * hx, st.nzz_sum += hz * hz, st.nxz_sum += hx * hz;
      st.nh_len_sum += run_normal_xz_[u - u_begin];
      const ColourTerms& colour = colour_terms(&o.rgb[3 * i]);
      st.rgb_sum += colour.rgb;
      st.rgb2_sum += colour.rgb2;
      if (colour.hue_bin < 0) st.low_saturation += 1;
      else st.hue[colour.hue_bin] += colour.saturation;
      st.value[colour.value_bin] += 1;
      const bool interior = u > 0 && v > 0 && u + 1 < w && v + 1 < h;
      if (interior) {
        const float gx = grey[i + 1] - grey[i - 1], gy = grey[i + w] - grey[i - w];
        const float ax = std::abs(gx), ay = std::abs(gy);
        st.gradient_sum += ax + ay;
        // Orientation bins: horizontal, vertical and the two diagonals.
        const int bin = ax > 2.414f * ay ? 0 : ay > 2.414f * ax ? 1 : (gx * gy > 0 ? 2 : 3);
        st.gradient_orientation[bin] += ax + ay;
      }
      st.u_min = std::min(st.u_min, u), st.u_max = std::max(st.u_max, u);
      st.v_min = std::min(st.v_min, v), st.v_max = std::max(st.v_max, v);
      // Boundary. Most pixels of a segment lie inside it, with all four neighbours in it.
      const bool inside = interior && segment[i + 1] == s && segment[i - 1] == s && segment[i + w] == s &&
                          segment[i - w] == s;
      if (inside) continue;
      const float gap = options_.gap_m + options_.gap_per_m * z;
      const float touch = options_.touch_m + options_.touch_per_m * z;
      const int du[4] = {1, -1, 0, 0}, dv[4] = {0, 0, 1, -1};
      for (int k = 0; k < 4; ++k) {
        const int uu = u + du[k], vv = v + dv[k];
        if (uu < 0 || vv < 0 || uu >= w || vv >= h) {
          st.boundary += 1, st.boundary_border += 1;
          continue;
        }
        const size_t j = static_cast<size_t>(vv) * w + uu;
        const int t = segment[j];
        if (t == s) continue;
        st.boundary += 1;
        const float zj = o.depth[j];
        const bool behind = zj > 0.0f && zj < z - gap;
        if (behind) st.boundary_behind += 1;
        const bool touching = zj > 0.0f && points_.distance2(i, j) < touch * touch;
        const bool rests = touching && NY[j] > 0.9f && p.y() > Y[j] + 0.002f;
        if (rests) st.boundary_rests += 1;
        if (t < 0) continue;
        if (last_link < 0 || links_[s][last_link].other != t) {
          last_link = -1;
          for (size_t q = 0; q < links_[s].size(); ++q) {
            if (links_[s][q].other == t) last_link = static_cast<int>(q);
          }
          if (last_link < 0) {
            links_[s].push_back(Link{t, PairStats{}});
            last_link = static_cast<int>(links_[s].size()) - 1;
          }
        }
        PairStats& ps = links_[s][last_link].stats;
        ps.adjacent += 1;
        ps.touch += touching;
        ps.self_behind += behind;
        ps.self_rests += rests;
      }
    }
    segment_stats_[s] = st;
  }
  for (RegionStats& st : segment_stats_) {
    st.pp_sum(1, 0) = st.pp_sum(0, 1), st.pp_sum(2, 0) = st.pp_sum(0, 2), st.pp_sum(2, 1) = st.pp_sum(1, 2);
  }
  // Fill each link's view of the other side.
  for (int s = 0; s < segments; ++s) {
    for (Link& l : links_[s]) {
      if (l.other < s) continue;
      for (Link& back : links_[l.other]) {
        if (back.other != s) continue;
        l.stats.other_behind = back.stats.self_behind;
        l.stats.other_rests = back.stats.self_rests;
        back.stats.other_behind = l.stats.self_behind;
        back.stats.other_rests = l.stats.self_rests;
        const double touch = std::max(l.stats.touch, back.stats.touch);
        l.stats.touch = back.stats.touch = touch;
      }
    }
  }
}

bool ProposalGenerator::eligible(const RegionStats& s) const {
  return s.pixels > 0 && s.y_max - s.y_min <= options_.max_region_height_m && s.extent_m() <= options_.max_region_extent_m;
}

double ProposalGenerator::similarity(int a, int b, const PairStats& p) const {
  const RegionStats& A = region_stats_[a];
  const RegionStats& B = region_stats_[b];
  const double contact = p.touch / std::max(1.0, std::min(A.boundary, B.boundary));
  // Colour histogram intersection over hue (saturation weighted), grey and value bins.
  double colour = 0.0;
  for (int k = 0; k < 8; ++k) colour += std::min(A.hue[k] / A.pixels, B.hue[k] / B.pixels);
  colour += std::min(A.low_saturation / A.pixels, B.low_saturation / B.pixels);
  for (int k = 0; k < 3; ++k) colour += 0.5 * std::min(A.value[k] / A.pixels, B.value[k] / B.pixels);
  colour /= 1.5;
  const double size = 1.0 - (A.pixels + B.pixels) / std::max(1.0, total_pixels_);
  // An object resting on a much larger surface (a table top, a shelf) merges last.
  const double a_on_b = p.touch > 0 ? p.self_rests / p.touch : 0.0;
  const double b_on_a = p.touch > 0 ? p.other_rests / p.touch : 0.0;
  const double support = (a_on_b > 0.3 && B.pixels > 2.0 * A.pixels) || (b_on_a > 0.3 && A.pixels > 2.0 * B.pixels) ? 1.0 : 0.0;
  return contact + 0.5 * colour + 0.5 * size - support;
}

void ProposalGenerator::add_proposal(const RegionStats& s, const int* seg_begin, const int* seg_end) {
  if (static_cast<int>(proposals_.size()) >= options_.max_proposals) return;
  if (s.pixels < options_.min_proposal_pixels || !eligible(s)) return;
  Proposal p;
  p.stats = s;
  p.first = static_cast<int>(members_.size());
  p.count = static_cast<int>(seg_end - seg_begin);
  members_.insert(members_.end(), seg_begin, seg_end);
  proposals_.push_back(p);
}

void ProposalGenerator::group() {
  const int segments = segment_count();
  proposals_.clear();
  members_.clear();
  region_stats_.assign(segment_stats_.begin(), segment_stats_.end());
  if (static_cast<int>(region_members_.size()) < 2 * segments) region_members_.resize(2 * segments);
  if (static_cast<int>(links_.size()) < 2 * segments) links_.resize(2 * segments);
  active_.assign(segments, 0);
  total_pixels_ = 0;
  for (int s = 0; s < segments; ++s) {
    region_members_[s].assign(1, s);
    active_[s] = eligible(region_stats_[s]);
    if (active_[s]) total_pixels_ += region_stats_[s].pixels;
  }
  // Single segments, then touching pairs.
  for (int s = 0; s < segments; ++s) {
    if (active_[s]) add_proposal(region_stats_[s], &s, &s + 1);
  }
  for (int s = 0; s < segments; ++s) {
    if (!active_[s]) continue;
    for (const Link& l : links_[s]) {
      if (l.other <= s || !active_[l.other] || l.stats.touch < 2) continue;
      RegionStats u = region_stats_[s];
      u.add(region_stats_[l.other]);
      u.boundary -= 2 * l.stats.adjacent;
      u.boundary_behind -= l.stats.self_behind + l.stats.other_behind;
      u.boundary_rests -= l.stats.self_rests + l.stats.other_rests;
      const int pair[2] = {s, l.other};
      add_proposal(u, pair, pair + 2);
    }
  }
  // Greedy agglomeration.
  int regions = segments;
  while (static_cast<int>(proposals_.size()) < options_.max_proposals) {
    int best_a = -1, best_link = -1;
    double best = -1e300;
    for (int a = 0; a < regions; ++a) {
      if (!active_[a]) continue;
      for (size_t q = 0; q < links_[a].size(); ++q) {
        Link& l = links_[a][q];
        if (l.other <= a || !active_[l.other] || l.stats.touch < 2) continue;
        if (!l.scored) l.similarity = similarity(a, l.other, l.stats), l.scored = true;
        if (l.similarity > best) best = l.similarity, best_a = a, best_link = static_cast<int>(q);
      }
    }
    if (best_a < 0) break;
    const int a = best_a, b = links_[a][best_link].other;
    const PairStats ab = links_[a][best_link].stats;
    RegionStats merged = region_stats_[a];
    merged.add(region_stats_[b]);
    merged.boundary -= 2 * ab.adjacent;
    merged.boundary_behind -= ab.self_behind + ab.other_behind;
    merged.boundary_rests -= ab.self_rests + ab.other_rests;
    if (!eligible(merged)) {  // this pair can never merge: drop the link both ways
      links_[a].erase(links_[a].begin() + best_link);
      auto& back = links_[b];
      back.erase(std::remove_if(back.begin(), back.end(), [&](const Link& l) { return l.other == a; }), back.end());
      continue;
    }
    const int m = regions++;
    if (static_cast<int>(region_stats_.size()) <= m) region_stats_.resize(m + 1);
    if (static_cast<int>(links_.size()) <= m) links_.resize(m + 1);
    if (static_cast<int>(region_members_.size()) <= m) region_members_.resize(m + 1);
    active_.push_back(1);
    region_stats_[m] = merged;
    region_members_[m] = region_members_[a];
    region_members_[m].insert(region_members_[m].end(), region_members_[b].begin(), region_members_[b].end());
    links_[m].clear();
    for (const int src : {a, b}) {
      for (const Link& l : links_[src]) {
        if (l.other == a || l.other == b) continue;
        auto it = std::find_if(links_[m].begin(), links_[m].end(), [&](const Link& x) { return x.other == l.other; });
        if (it == links_[m].end()) {
          links_[m].push_back(Link{l.other, l.stats});
        } else {
          it->stats.add(l.stats);
        }
        // The neighbour now links to m instead of src.
        auto& nb = links_[l.other];
        auto back = std::find_if(nb.begin(), nb.end(), [&](const Link& x) { return x.other == src; });
        if (back == nb.end()) continue;
        const PairStats moved = back->stats;
        nb.erase(back);
        auto to_m = std::find_if(nb.begin(), nb.end(), [&](const Link& x) { return x.other == m; });
        if (to_m == nb.end()) {
          nb.push_back(Link{m, moved});
        } else {
          to_m->stats.add(moved), to_m->scored = false;
        }
      }
    }
    active_[a] = active_[b] = 0;
    const std::vector<int>& mem = region_members_[m];
    add_proposal(merged, mem.data(), mem.data() + mem.size());
  }
}

void ProposalGenerator::proposal_pixels(int k, std::vector<int>& out) const {
  out.clear();
  const Proposal& p = proposals_[k];
  for (int q = 0; q < p.count; ++q) {
    const auto [begin, end] = segment_pixels(members_[p.first + q]);
    out.insert(out.end(), begin, end);
  }
}

}  // namespace aos::detect
