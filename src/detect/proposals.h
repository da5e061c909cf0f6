#pragma once
// Class-agnostic object proposals from one RGB-D frame (docs/detector.md, "Proposals"),
// the role Faster R-CNN's region proposals play in the paper.
//
//  1. Back-project depth (frame_points.h); drop the structure: the floor (points below
//     4 mm) and the ceiling (down-facing points above 2.3 m).
//  2. Over-segment by local convexity: 4-neighbours join when each point lies on or behind
//     the other's tangent plane (one flat or convex surface, e.g. across a box's edge);
//     depth jumps, concave creases (an object standing on a table, a part on a base) and
//     steps (a newspaper on a table top) split. Segments taller than 1.7 m (walls, shelves) or larger than 2 m are not
//     proposals and join nothing.
//  3. Group: every segment, every pair of touching segments, and each region formed by a
//     greedy agglomeration of touching regions (small, well-connected, similarly coloured
//     first; a region resting on a much larger one last) is a proposal.
// Region statistics are sums over pixels, so a union's statistics are the sums of its
// parts' and every proposal costs a few additions.

#include <array>
#include <span>
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "src/detect/frame_points.h"
#include "src/sim/env.h"

namespace aos::detect {

struct ProposalOptions {
  float floor_height_m = 0.004f;        ///< Points below this are floor.
  float ceiling_height_m = 2.3f;        ///< Down-facing points above this are ceiling.
  float plane_tolerance_m = 0.001f;     ///< Tangent-plane distance, plus...
  float plane_tolerance_per_m = 0.0005f; ///< ...this much per metre of depth.
  float gap_m = 0.03f;                  ///< Largest 3D step between joined pixels, plus...
  float gap_per_m = 0.02f;              ///< ...this much per metre of depth.
  float touch_m = 0.04f;                ///< Segments "touch" where neighbours are this close,
  float touch_per_m = 0.03f;            ///< plus this per metre.
  float max_region_height_m = 1.7f;     ///< Taller segments are structure or furniture.
  float max_region_extent_m = 2.0f;     ///< Larger regions are never proposals.
  int min_segment_pixels = 4;           ///< Smaller segments are ignored.
  /// 0: off (the models before it). Otherwise the 4-connected components of the pixels no
  /// convexity segment holds (normals unreliable, or a segment under min_segment_pixels)
  /// that have at least this many interior pixels (all 4 neighbours in the component)
  /// become segments of their own: a small object seen from afar, whose faces are too
  /// narrow for reliable normals, instead of being swept into the surface it stands on.
  /// Thin components (the creases between faces) have no interior and are swept as before.
  int small_part_interior_pixels = 0;
  /// 0: off (the models before it). Otherwise two neighbours whose normals differ by more
  /// than this many degrees join only where their step shows the crease convex by more
  /// than the plane tolerance. Without it, the pixels lying on the line where an object's
  /// face meets the table top pass the convexity test of both faces (each point is on the
  /// other's plane) and the object leaks into its support through them.
  float sharp_crease_deg = 0.0f;
  /// false: off (the models before it). With small_part_interior_pixels, a small-part
  /// segment keeps only its component's interior pixels and their 4-neighbours; the
  /// component's thin strips (no interior) stay for the sweep of unreliable pixels.
  bool small_part_trim = false;
  int min_proposal_pixels = 12;
  int max_proposals = 600;
  /// 0: off (the models before it, world 1). Otherwise the depth is smoothed before
  /// anything else by an edge-aware separable mean over 2r + 1 pixels in x, then in y:
  /// the neighbours within depth_smoothing_ratio of the pixel's depth (world 2's sensor
  /// quantises disparity: 3 cm steps at 3 m).
  int depth_smoothing_px = 0;
  float depth_smoothing_ratio = 0.05f;
};

/// Additive statistics of a set of pixels (a segment or a union of segments).
struct RegionStats {
  double pixels = 0, depth_sum = 0, area_m2 = 0;
  Eigen::Vector3d p_sum = Eigen::Vector3d::Zero();
  Eigen::Matrix3d pp_sum = Eigen::Matrix3d::Zero();
  double up = 0, down = 0, horizontal = 0, ny_sum = 0;
  double nx_sum = 0, nz_sum = 0, nxx_sum = 0, nzz_sum = 0, nxz_sum = 0, nh_len_sum = 0;
  Eigen::Vector3d rgb_sum = Eigen::Vector3d::Zero(), rgb2_sum = Eigen::Vector3d::Zero();
  std::array<double, 8> hue{};          ///< Saturation-weighted hue histogram.
  double low_saturation = 0;
  std::array<double, 3> value{};        ///< Dark, middle, bright.
  double gradient_sum = 0;
  std::array<double, 4> gradient_orientation{};
  float y_min = 1e9f, y_max = -1e9f;
  float x_min = 1e9f, x_max = -1e9f, z_min = 1e9f, z_max = -1e9f;
  int u_min = 1 << 30, u_max = -1, v_min = 1 << 30, v_max = -1;
  double boundary = 0;        ///< 4-neighbour pairs leaving the region (image edge included).
  double boundary_border = 0; ///< ... leaving the image.
  double boundary_behind = 0; ///< ... to a nearer pixel (the region is occluded there).
  double boundary_rests = 0;  ///< ... where the region rests on an up-facing surface below.
  int segments = 0;

  void add(const RegionStats& o);
  float extent_m() const;     ///< Diagonal of the world AABB.
};

/// One proposal: a set of segments.
struct Proposal {
  RegionStats stats;
  int first = 0, count = 0;  ///< Its segment ids: ProposalGenerator::members()[first..first+count).
};

class ProposalGenerator {
 public:
  explicit ProposalGenerator(ProposalOptions options = {});

  /// Computes the frame's points, segments and proposals (buffers reused across frames).
  void run(const sim::Observation& o);

  const ProposalOptions& options() const { return options_; }
  const FramePoints& points() const { return points_; }
  /// Segment id of each pixel, -1 for structure, no depth or an ignored segment.
  const std::vector<int>& segment_image() const { return segment_of_pixel_; }
  int segment_count() const { return static_cast<int>(segment_stats_.size()); }
  const std::vector<Proposal>& proposals() const { return proposals_; }
  const std::vector<int>& members() const { return members_; }
  /// Pixel indices of segment s (in row-major order).
  std::pair<const int*, const int*> segment_pixels(int s) const;
  /// Appends the pixel indices of proposal k to `out` (cleared first).
  void proposal_pixels(int k, std::vector<int>& out) const;

 private:
  struct PairStats {
    double adjacent = 0, touch = 0, self_behind = 0, other_behind = 0, self_rests = 0, other_rests = 0;
    void add(const PairStats& o);
    PairStats flipped() const;
  };
  struct Link {
    int other;
    PairStats stats;
    // group()'s similarity of the pair, kept once computed: it depends only on the two
    // regions' statistics and the link's, which never change while both regions live.
    double similarity = 0;
    bool scored = false;
  };
  // What accumulate_stats adds for one RGB value, memoised: a rendered frame has few
  // distinct colours (flat shading), and the divisions of the hue dominated the loop.
  struct ColourTerms {
    std::uint32_t key = 0xFFFFFFFFu;  // r << 16 | g << 8 | b; all ones: empty
    Eigen::Vector3d rgb = Eigen::Vector3d::Zero(), rgb2 = Eigen::Vector3d::Zero();
    double saturation = 0;     // added to hue[hue_bin]
    std::int8_t hue_bin = -1;  // -1: low saturation
    std::int8_t value_bin = 0;
  };
  const ColourTerms& colour_terms(const std::uint8_t* c);

  void label_segments();
  int small_part_segments(int segments);
  void accumulate_stats(const sim::Observation& o);
  void group();
  int find(int i);
  bool eligible(const RegionStats& s) const;
  double similarity(int a, int b, const PairStats& p) const;
  void add_proposal(const RegionStats& s, const int* seg_begin, const int* seg_end);

  ProposalOptions options_;
  FramePoints points_;
  const std::span<const float>* depth_ = nullptr;  // the frame being processed
  std::vector<float> smoothed_, smoothing_rows_;   // depth_smoothing_px > 0: the smoothed depth
  std::span<const float> smoothed_span_;
  std::vector<float> grey_;
  std::vector<ColourTerms> colour_cache_;  // direct-mapped, kColourCacheSize entries
  std::vector<std::uint8_t> structure_;
  struct Run {  // a run of one row's pixels with one provisional label
    int first, count, label;
  };
  std::vector<int> label_, parent_, label_pixels_, root_size_, root_segment_;  // labelling
  std::vector<Run> runs_;
  std::vector<int> unreliable_;  // the first collect_unreliable() entries are used
  std::vector<int> component_queue_;
  std::vector<std::uint8_t> component_core_;                                        // small parts
  std::vector<std::uint8_t> loose_;
  std::vector<std::uint8_t> near_links_;  // small parts: bit k, the 3D step to neighbour k is within the gap
  std::vector<std::uint8_t> candidate_, join_left_, join_up_;
  std::vector<int> segment_of_pixel_;
  std::vector<int> pixel_order_, segment_offset_;
  struct SegmentRun {  // pixels u_begin..u_end - 1 of row v, all of segment s
    int s, v, u_begin, u_end;
  };
  std::vector<SegmentRun> segment_runs_;  // in raster order
  std::vector<RegionStats> segment_stats_;
  std::vector<std::uint8_t> eligible_;  // per segment, from its bounds (accumulate_stats)
  std::vector<float> run_area_;         // accumulate_stats: one run's terms (run_terms)
  std::vector<double> run_normal_xz_;
  // Region graph during grouping (segments first, then merged regions).
  std::vector<RegionStats> region_stats_;
  std::vector<std::vector<Link>> links_;
  std::vector<std::vector<int>> region_members_;
  std::vector<std::uint8_t> active_;
  double total_pixels_ = 0;
  std::vector<Proposal> proposals_;
  std::vector<int> members_;
};

}  // namespace aos::detect
