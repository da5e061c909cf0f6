#pragma once
// The target track (docs/detector.md, "The target track"): the target category's
// detections carried across a search in the world frame, so that the stop judges an object
// seen from several views rather than one frame alone. Agent-side only: every input is a
// detection of the agent's own detector (a box and points back-projected with its own
// camera pose, depth and intrinsics) and the observation's depth for the miss check.
//
// Per frame, each candidate (a proposal of the target category) is associated with the
// track whose fused box it overlaps (IoU >= gate_iou) or whose centre it lies near
// (horizontal distance <= gate_center_m and <= gate_radius_share x the larger footprint
// half-diagonal); a track takes at most one candidate a frame, the one its detector is
// surest of, and a candidate that matches no track starts one. A track keeps:
//  - its views (at most max_views; beyond, the least confident is dropped): each view's
//    box, p(target), the frame controller's predicted IoU and the camera position;
//  - the union of its views' points, voxel-downsampled in a fixed-capacity grid (which
//    coarsens itself when full: memory is bounded whatever the search);
//  - its class evidence: the sum of each view's log-odds of p(target), minus a penalty
//    for each frame that should have seen it (its centre in view, unoccluded, in range)
//    and did not;
//  - the fused box: the views' boxes averaged (centre, log sizes, and the heading on the
//    90-degree circle, each view weighted by its predicted IoU to the view_weight_power),
//    then, with union_refit (on by default, off in every shipped track model: val chose
//    so), widened to the union's points between their union_quantile quantiles along the
//    box's footprint axes.
// Nothing is allocated per frame after the first frames of the first search (buffers are
// reserved to their bounds at construction).

#include <array>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "geometry/oriented_box.h"
#include "src/sim/env.h"

namespace aos::detect {

struct TrackOptions {
  int max_tracks = 8;          ///< Live tracks; a new one replaces the weakest beyond.
  int max_views = 16;          ///< Views kept per track.
  int max_candidates = 4;      ///< Proposals of a frame considered (the most likely ones).
  double gate_iou = 0.05;      ///< Association by overlap with the track's fused box...
  double gate_center_m = 0.30; ///< ...or by centre distance (horizontal), at most this...
  double gate_radius_share = 1.0;  ///< ...and this share of the larger footprint half-diagonal.
  double view_weight_power = 2.0;  ///< A view's weight: max(confidence, 0.02)^power.
  bool union_refit = true;     ///< Widen the averaged box to the union's points.
  double union_quantile = 0.05;
  float voxel_m = 0.02f;       ///< The union's voxel edge (doubled whenever the grid fills).
  int voxel_capacity = 2048;   ///< Voxels a track holds (a power of two).
  double miss_penalty = 1.0;   ///< Log-odds taken per frame that should have seen the track.
  double miss_max_range_m = 4.0;
  double view_log_odds_max = 6.0;  ///< Each view's log-odds of p(target) is clipped to +-this.
  /// @throws InputError "SOURCE: key 'track.NAME': problem" for a value out of range.
  void validate(const std::string& source) const;
};

/// One candidate of a frame: a proposal of the target category as the detector sees it.
struct TrackCandidate {
  geometry::OrientedBox box;                 ///< The single-frame box (world frame).
  float probability = 0.0f;                  ///< p(target).
  float confidence = 0.0f;                   ///< The frame controller's predicted IoU.
  std::span<const Eigen::Vector3f> points_W; ///< The segment's points (world frame).
};

/// A fixed-capacity voxel grid of points (their running means per voxel).
class VoxelCloud {
 public:
  VoxelCloud(float voxel_m, int capacity);
  void clear(float voxel_m);
  void add(const Eigen::Vector3f& p);
  int size() const { return count_; }
  int capacity() const { return static_cast<int>(keys_.size()); }
  float voxel_m() const { return voxel_m_; }
  /// The voxels' mean points, appended to `out` (cleared first).
  void points(std::vector<Eigen::Vector3f>& out) const;

 private:
  void insert(std::int64_t key, const Eigen::Vector3f& sum, std::uint32_t n);
  std::int64_t key_of(const Eigen::Vector3f& p) const;
  void coarsen();

  float voxel_m_;
  int count_ = 0;
  std::vector<std::int64_t> keys_;     // kEmpty when free
  std::vector<Eigen::Vector3f> sums_;
  std::vector<std::uint32_t> counts_;
  std::vector<std::int64_t> scratch_keys_;
  std::vector<Eigen::Vector3f> scratch_sums_;
  std::vector<std::uint32_t> scratch_counts_;
};

struct TrackView {
  geometry::OrientedBox box;
  Eigen::Vector3d camera_W = Eigen::Vector3d::Zero();
  float probability = 0.0f, confidence = 0.0f;
  int step = 0;
};

struct Track {
  Track(const TrackOptions& options);
  int id = 0;
  int first_step = 0, last_step = 0;
  int view_total = 0;      ///< Every associated frame (views holds the kept ones).
  int misses = 0;          ///< Frames that should have seen it and did not.
  double log_odds = 0.0;   ///< The class evidence.
  bool seen_now = false;   ///< Associated in the last frame.
  float confidence_now = 0.0f;  ///< That view's frame confidence (0 when not seen).
  float max_confidence = 0.0f;
  std::vector<TrackView> views;
  VoxelCloud cloud;
  geometry::OrientedBox box;        ///< The fused box.
  geometry::OrientedBox mean_box;   ///< The views' weighted mean before the union refit.
  double agreement = 0.0;      ///< Weighted mean IoU of the kept views' boxes with the fused box.
  double center_spread_m = 0.0;  ///< Weighted RMS distance of the views' centres from the fused one.
  double angular_spread = 0.0;   ///< Largest angle between two views' directions (radians, about the centre).
  double mean_confidence = 0.0, mean_probability = 0.0;
};

/// The controller's inputs for a track, in this order (docs/detector.md).
inline constexpr int kTrackFeatureCount = 26;
using TrackFeatures = Eigen::Matrix<float, kTrackFeatureCount, 1>;

class TargetTracker {
 public:
  explicit TargetTracker(TrackOptions options = {});

  /// Forgets every track: call at the start of each search.
  void reset();
  /// Adds one frame's candidates (at most options().max_candidates are read, in order of
  /// decreasing confidence after sorting). `o` gives the camera and the depth for the miss
  /// check; `step` is the search's step (1-based).
  void update(std::span<const TrackCandidate> candidates, const sim::Observation& o, int step);

  int track_count() const { return static_cast<int>(live_.size()); }
  const Track& track(int i) const { return pool_[static_cast<size_t>(live_[static_cast<size_t>(i)])]; }
  /// The controller's inputs for track i after the last update (`target`: its one-hot).
  TrackFeatures features(int i, sim::Category target) const;
  const TrackOptions& options() const { return options_; }
  /// Bytes the tracker's buffers hold at their bounds (docs/detector.md states it).
  std::size_t memory_bound_bytes() const;

 private:
  Track& live(int i) { return pool_[static_cast<size_t>(live_[static_cast<size_t>(i)])]; }
  int associate(const TrackCandidate& c) const;
  void add_view(Track& track, const TrackCandidate& c, int step);
  void refit(Track& track);
  bool should_see(const Track& track, const sim::Observation& o) const;
  int weakest_track() const;
  Track& start_track(int step);

  TrackOptions options_;
  std::vector<Track> pool_;         // max_tracks tracks, built once
  std::vector<int> live_;           // the live ones' pool indices, oldest first
  std::vector<int> order_;          // candidates by decreasing confidence
  std::vector<char> updated_;       // per track: associated this frame
  std::vector<Eigen::Vector3f> union_points_;  // scratch of refit
  std::vector<double> scratch_u_, scratch_w_;
  int next_id_ = 0;
  int step_ = 0;
  Eigen::Vector3d camera_W_ = Eigen::Vector3d::Zero();
};

}  // namespace aos::detect
