#include "src/detect/target_track.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "geometry/box_iou.h"
#include "src/common/error.h"
#include "src/detect/detector.h"

namespace aos::detect {

namespace {

constexpr std::int64_t kEmpty = INT64_MIN;
constexpr double kQuarterTurn = M_PI / 2;

// The box's footprint x axis as an angle in the (x, z) plane.
double footprint_angle(const geometry::OrientedBox& b) { return std::atan2(b.rotation(2, 0), b.rotation(0, 0)); }

geometry::OrientedBox yaw_box(const Eigen::Vector3d& center, const Eigen::Vector3d& size, double angle) {
  // Columns: the footprint x axis at `angle`, +y, and their cross product (det +1).
  const Eigen::Vector3d ex(std::cos(angle), 0, std::sin(angle)), ey = Eigen::Vector3d::UnitY();
  geometry::OrientedBox b;
  b.center = center;
  b.size = size;
  b.rotation.col(0) = ex;
  b.rotation.col(1) = ey;
  b.rotation.col(2) = ex.cross(ey);
  return b;
}

double footprint_half_diagonal(const geometry::OrientedBox& b) { return 0.5 * std::hypot(b.size.x(), b.size.z()); }

double clip(double v, double lo, double hi) { return std::min(hi, std::max(lo, v)); }

// The q-quantile of v (0 <= q <= 1), reordering v.
double quantile(std::vector<double>& v, double q) {
  const size_t k = static_cast<size_t>(std::lround(q * static_cast<double>(v.size() - 1)));
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
  return v[k];
}

}  // namespace

void TrackOptions::validate(const std::string& source) const {
  auto fail = [&](const std::string& key, const std::string& problem) {
    throw InputError(source + ": key 'track." + key + "': " + problem);
  };
  if (max_tracks < 1 || max_tracks > 64) fail("max_tracks", "must be in 1..64, got " + std::to_string(max_tracks));
  if (max_views < 1 || max_views > 256) fail("max_views", "must be in 1..256, got " + std::to_string(max_views));
  if (max_candidates < 1 || max_candidates > 32) fail("max_candidates", "must be in 1..32, got " + std::to_string(max_candidates));
  if (!(gate_iou > 0 && gate_iou <= 1)) fail("gate_iou", "must be in (0, 1], got " + std::to_string(gate_iou));
  if (!(gate_center_m >= 0 && gate_center_m <= 5)) fail("gate_center_m", "must be in [0, 5], got " + std::to_string(gate_center_m));
  if (!(gate_radius_share >= 0 && gate_radius_share <= 5)) fail("gate_radius_share", "must be in [0, 5], got " + std::to_string(gate_radius_share));
  if (!(view_weight_power >= 0 && view_weight_power <= 8)) fail("view_weight_power", "must be in [0, 8], got " + std::to_string(view_weight_power));
  if (!(union_quantile >= 0 && union_quantile < 0.5)) fail("union_quantile", "must be in [0, 0.5), got " + std::to_string(union_quantile));
  if (!(voxel_m >= 0.001f && voxel_m <= 0.5f)) fail("voxel_m", "must be in [0.001, 0.5], got " + std::to_string(voxel_m));
  if (voxel_capacity < 64 || voxel_capacity > (1 << 16) || (voxel_capacity & (voxel_capacity - 1)) != 0) {
    fail("voxel_capacity", "must be a power of two in 64..65536, got " + std::to_string(voxel_capacity));
  }
  if (!(miss_penalty >= 0 && miss_penalty <= 10)) fail("miss_penalty", "must be in [0, 10], got " + std::to_string(miss_penalty));
  if (!(miss_max_range_m > 0 && miss_max_range_m <= 20)) fail("miss_max_range_m", "must be in (0, 20], got " + std::to_string(miss_max_range_m));
  if (!(view_log_odds_max > 0 && view_log_odds_max <= 20)) fail("view_log_odds_max", "must be in (0, 20], got " + std::to_string(view_log_odds_max));
}

// --- VoxelCloud -------------------------------------------------------------------------

VoxelCloud::VoxelCloud(float voxel_m, int capacity)
    : voxel_m_(voxel_m),
      keys_(static_cast<size_t>(capacity), kEmpty),
      sums_(static_cast<size_t>(capacity), Eigen::Vector3f::Zero()),
      counts_(static_cast<size_t>(capacity), 0),
      scratch_keys_(static_cast<size_t>(capacity)),
      scratch_sums_(static_cast<size_t>(capacity)),
      scratch_counts_(static_cast<size_t>(capacity)) {
  AOS_DEMAND(capacity >= 64 && (capacity & (capacity - 1)) == 0 && voxel_m > 0);
}

void VoxelCloud::clear(float voxel_m) {
  voxel_m_ = voxel_m;
  count_ = 0;
  std::fill(keys_.begin(), keys_.end(), kEmpty);
}

std::int64_t VoxelCloud::key_of(const Eigen::Vector3f& p) const {
  // 21 bits a coordinate (about +-10 km at 1 cm): far beyond any room.
  // Clamped first: a cast of a float beyond int64's range would be undefined.
  auto cell = [&](float v) {
    return static_cast<std::int64_t>(std::clamp(std::floor(v / voxel_m_), -1e6f, 1e6f)) & 0x1FFFFF;
  };
  return (cell(p.x()) << 42) | (cell(p.y()) << 21) | cell(p.z());
}

void VoxelCloud::insert(std::int64_t key, const Eigen::Vector3f& sum, std::uint32_t n) {
  const size_t mask = keys_.size() - 1;
  size_t slot = static_cast<size_t>((static_cast<std::uint64_t>(key) * 0x9E3779B97F4A7C15ull) >> 40) & mask;
  while (keys_[slot] != kEmpty && keys_[slot] != key) slot = (slot + 1) & mask;
  if (keys_[slot] == kEmpty) {
    keys_[slot] = key;
    sums_[slot] = sum;
    counts_[slot] = n;
    ++count_;
  } else {
    sums_[slot] += sum;
    counts_[slot] += n;
  }
}

void VoxelCloud::add(const Eigen::Vector3f& p) {
  if (!p.allFinite()) return;
  // Coarsen at 3/4 full: probing stays short and a voxel is always free.
  while (4 * (count_ + 1) > 3 * capacity()) coarsen();
  insert(key_of(p), p, 1);
}

void VoxelCloud::coarsen() {
  int n = 0;
  for (size_t s = 0; s < keys_.size(); ++s) {
    if (keys_[s] == kEmpty) continue;
    scratch_sums_[static_cast<size_t>(n)] = sums_[s];
    scratch_counts_[static_cast<size_t>(n)] = counts_[s];
    ++n;
  }
  clear(2.0f * voxel_m_);
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3f& sum = scratch_sums_[static_cast<size_t>(i)];
    const std::uint32_t c = scratch_counts_[static_cast<size_t>(i)];
    insert(key_of(sum / static_cast<float>(c)), sum, c);
  }
}

void VoxelCloud::points(std::vector<Eigen::Vector3f>& out) const {
  out.clear();
  for (size_t s = 0; s < keys_.size(); ++s) {
    if (keys_[s] != kEmpty) out.push_back(sums_[s] / static_cast<float>(counts_[s]));
  }
}

// --- Track ------------------------------------------------------------------------------

Track::Track(const TrackOptions& options) : cloud(options.voxel_m, options.voxel_capacity) {
  views.reserve(static_cast<size_t>(options.max_views));
}

// --- TargetTracker ----------------------------------------------------------------------

TargetTracker::TargetTracker(TrackOptions options) : options_(options) {
  options_.validate("TrackOptions");
  pool_.reserve(static_cast<size_t>(options_.max_tracks));
  for (int i = 0; i < options_.max_tracks; ++i) pool_.emplace_back(options_);
  live_.reserve(static_cast<size_t>(options_.max_tracks));
  order_.reserve(64);
  updated_.reserve(static_cast<size_t>(options_.max_tracks) + 64);
  union_points_.reserve(static_cast<size_t>(options_.voxel_capacity));
  scratch_u_.reserve(static_cast<size_t>(options_.voxel_capacity));
  scratch_w_.reserve(static_cast<size_t>(options_.voxel_capacity));
}

void TargetTracker::reset() {
  live_.clear();
  next_id_ = 0;
  step_ = 0;
}

std::size_t TargetTracker::memory_bound_bytes() const {
  const size_t per_track = static_cast<size_t>(options_.voxel_capacity) *
                               (2 * (sizeof(std::int64_t) + sizeof(Eigen::Vector3f) + sizeof(std::uint32_t))) +
                           static_cast<size_t>(options_.max_views) * sizeof(TrackView) + sizeof(Track);
  const size_t scratch = static_cast<size_t>(options_.voxel_capacity) * (sizeof(Eigen::Vector3f) + 2 * sizeof(double));
  return static_cast<size_t>(options_.max_tracks) * per_track + scratch;
}

int TargetTracker::associate(const TrackCandidate& c) const {
  int best = -1;
  double best_score = 0.0;
  for (int i = 0; i < track_count(); ++i) {
    const Track& t = track(i);
    const double iou = geometry::box_iou_fast(c.box, t.box).iou;
    const Eigen::Vector2d d(c.box.center.x() - t.box.center.x(), c.box.center.z() - t.box.center.z());
    const double radius = std::max(footprint_half_diagonal(c.box), footprint_half_diagonal(t.box));
    const bool near = d.norm() <= std::min(options_.gate_center_m, options_.gate_radius_share * radius);
    if (iou < options_.gate_iou && !near) continue;
    // Overlap first; the centre distance (as a share of the gate) breaks ties among the
    // tracks it does not overlap.
    const double score = iou + (near ? 0.5 * (1.0 - d.norm() / std::max(1e-6, options_.gate_center_m)) * 1e-3 : 0.0);
    if (best < 0 || score > best_score) best = i, best_score = score;
  }
  return best;
}

int TargetTracker::weakest_track() const {
  int weakest = 0;
  for (int i = 1; i < track_count(); ++i) {
    const Track& a = track(i);
    const Track& w = track(weakest);
    if (a.max_confidence < w.max_confidence || (a.max_confidence == w.max_confidence && a.last_step < w.last_step)) {
      weakest = i;
    }
  }
  return weakest;
}

Track& TargetTracker::start_track(int step) {
  int slot = -1;
  if (track_count() < options_.max_tracks) {
    // A pool slot no live track holds.
    for (int s = 0; s < options_.max_tracks && slot < 0; ++s) {
      if (std::find(live_.begin(), live_.end(), s) == live_.end()) slot = s;
    }
    live_.push_back(slot);
  } else {
    const int i = weakest_track();
    slot = live_[static_cast<size_t>(i)];
    // The replaced track leaves; the new one is the youngest.
    live_.erase(live_.begin() + i);
    live_.push_back(slot);
  }
  Track& t = pool_[static_cast<size_t>(slot)];
  t.id = next_id_++;
  t.first_step = t.last_step = step;
  t.view_total = t.misses = 0;
  t.log_odds = 0.0;
  t.seen_now = false;
  t.confidence_now = t.max_confidence = 0.0f;
  t.views.clear();
  t.cloud.clear(options_.voxel_m);
  t.agreement = t.center_spread_m = t.angular_spread = 0.0;
  t.mean_confidence = t.mean_probability = 0.0;
  return t;
}

void TargetTracker::add_view(Track& t, const TrackCandidate& c, int step) {
  TrackView v;
  v.box = c.box;
  v.camera_W = camera_W_;
  v.probability = c.probability;
  v.confidence = c.confidence;
  v.step = step;
  if (static_cast<int>(t.views.size()) < options_.max_views) {
    t.views.push_back(v);
  } else {
    auto weakest = std::min_element(t.views.begin(), t.views.end(),
                                    [](const TrackView& a, const TrackView& b) { return a.confidence < b.confidence; });
    if (weakest->confidence < v.confidence) *weakest = v;
  }
  ++t.view_total;
  t.last_step = step;
  t.seen_now = true;
  t.confidence_now = c.confidence;
  t.max_confidence = std::max(t.max_confidence, c.confidence);
  const double p = clip(c.probability, 1e-6, 1.0 - 1e-6);
  t.log_odds += clip(std::log(p / (1.0 - p)), -options_.view_log_odds_max, options_.view_log_odds_max);
  for (const Eigen::Vector3f& q : c.points_W) t.cloud.add(q);
  refit(t);
}

void TargetTracker::refit(Track& t) {
  // Weighted mean of the views' boxes; the heading on the 90-degree circle (a footprint
  // rectangle is the same under quarter turns with its sizes swapped).
  // A view's weight: its predicted IoU (floored) to the view_weight_power.
  auto weight_of = [&](const TrackView& v) {
    return std::pow(std::max(0.02, static_cast<double>(v.confidence)), options_.view_weight_power);
  };
  double sum_w = 0.0, s4 = 0.0, c4 = 0.0;
  for (const TrackView& v : t.views) {
    const double w = weight_of(v);
    const double a = footprint_angle(v.box);
    s4 += w * std::sin(4 * a), c4 += w * std::cos(4 * a);
    sum_w += w;
  }
  const double angle = std::atan2(s4, c4) / 4;
  Eigen::Vector3d center = Eigen::Vector3d::Zero(), log_size = Eigen::Vector3d::Zero();
  double confidence = 0.0, probability = 0.0;
  for (const TrackView& v : t.views) {
    const double w = weight_of(v) / sum_w;
    const long turns = std::lround((footprint_angle(v.box) - angle) / kQuarterTurn);
    Eigen::Vector3d size = v.box.size;
    if (turns % 2 != 0) std::swap(size.x(), size.z());
    center += w * v.box.center;
    log_size += w * size.array().log().matrix();
    confidence += w * v.confidence;
    probability += w * v.probability;
  }
  t.mean_box = yaw_box(center, log_size.array().exp().matrix(), angle);
  t.mean_confidence = confidence;
  t.mean_probability = probability;
  t.box = t.mean_box;

  if (options_.union_refit && t.cloud.size() >= 8) {
    // Widen the footprint to the union's points between its quantiles, along the box's axes.
    t.cloud.points(union_points_);
    scratch_u_.clear(), scratch_w_.clear();
    const Eigen::Vector3d ex = t.box.rotation.col(0), ez = t.box.rotation.col(2);
    for (const Eigen::Vector3f& p : union_points_) {
      const Eigen::Vector3d d = p.cast<double>() - t.box.center;
      scratch_u_.push_back(d.dot(ex)), scratch_w_.push_back(d.dot(ez));
    }
    const double q = options_.union_quantile;
    const double u_lo = quantile(scratch_u_, q), u_hi = quantile(scratch_u_, 1 - q);
    const double w_lo = quantile(scratch_w_, q), w_hi = quantile(scratch_w_, 1 - q);
    const double lo_x = std::min(-0.5 * t.box.size.x(), u_lo), hi_x = std::max(0.5 * t.box.size.x(), u_hi);
    const double lo_z = std::min(-0.5 * t.box.size.z(), w_lo), hi_z = std::max(0.5 * t.box.size.z(), w_hi);
    t.box.center += 0.5 * (lo_x + hi_x) * ex + 0.5 * (lo_z + hi_z) * ez;
    t.box.size.x() = hi_x - lo_x;
    t.box.size.z() = hi_z - lo_z;
  }

  // Agreement, spread of the centres and of the viewing directions.
  double agreement = 0.0, spread = 0.0, widest = 0.0;
  for (size_t i = 0; i < t.views.size(); ++i) {
    const TrackView& v = t.views[i];
    const double w = weight_of(v) / sum_w;
    agreement += w * geometry::box_iou_fast(v.box, t.box).iou;
    spread += w * (v.box.center - center).squaredNorm();
    const Eigen::Vector2d a(v.camera_W.x() - t.box.center.x(), v.camera_W.z() - t.box.center.z());
    for (size_t j = 0; j < i; ++j) {
      const Eigen::Vector2d b(t.views[j].camera_W.x() - t.box.center.x(), t.views[j].camera_W.z() - t.box.center.z());
      if (a.norm() < 1e-9 || b.norm() < 1e-9) continue;
      widest = std::max(widest, std::acos(clip(a.dot(b) / (a.norm() * b.norm()), -1.0, 1.0)));
    }
  }
  t.agreement = agreement;
  t.center_spread_m = std::sqrt(spread);
  t.angular_spread = widest;
}

bool TargetTracker::should_see(const Track& t, const sim::Observation& o) const {
  // The track's centre is in the image, within range, and the depth there is not much
  // nearer than the centre (nothing in front of it).
  const Eigen::Vector3d p_C = o.X_WC.inverse() * t.box.center;
  if (p_C.z() <= 0.1 || p_C.z() > options_.miss_max_range_m) return false;
  const double f = o.intrinsics.focal_px();
  const double u = f * p_C.x() / p_C.z() + 0.5 * o.width - 0.5, v = f * p_C.y() / p_C.z() + 0.5 * o.height - 0.5;
  const double margin = 0.05 * o.width;
  if (u < margin || v < margin || u > o.width - 1 - margin || v > o.height - 1 - margin) return false;
  const float d = o.depth[static_cast<size_t>(std::lround(v)) * static_cast<size_t>(o.width) + static_cast<size_t>(std::lround(u))];
  const double half = 0.5 * std::max(t.box.size.x(), t.box.size.z());
  return std::isfinite(d) && d > 0 && d >= p_C.z() - half - 0.10;
}

void TargetTracker::update(std::span<const TrackCandidate> candidates, const sim::Observation& o, int step) {
  AOS_DEMAND(o.width > 0 && o.height > 0 && o.depth.size() == static_cast<size_t>(o.width) * static_cast<size_t>(o.height));
  step_ = step;
  camera_W_ = o.X_WC.translation();
  for (int i = 0; i < track_count(); ++i) live(i).seen_now = false, live(i).confidence_now = 0.0f;

  order_.resize(candidates.size());
  std::iota(order_.begin(), order_.end(), 0);
  // std::sort with the index as the tie-break: deterministic, and unlike stable_sort it
  // needs no buffer.
  std::sort(order_.begin(), order_.end(), [&](int a, int b) {
    const float ca = candidates[static_cast<size_t>(a)].confidence, cb = candidates[static_cast<size_t>(b)].confidence;
    return ca > cb || (ca == cb && a < b);
  });
  if (static_cast<int>(order_.size()) > options_.max_candidates) order_.resize(static_cast<size_t>(options_.max_candidates));

  // The tracks that existed before this frame may miss it; the ones it starts cannot.
  const int before = track_count();
  updated_.assign(static_cast<size_t>(options_.max_tracks), 0);
  for (const int k : order_) {
    const TrackCandidate& c = candidates[static_cast<size_t>(k)];
    AOS_DEMAND(c.box.size.allFinite() && c.box.center.allFinite() && (c.box.size.array() > 0).all());
    const int i = associate(c);
    if (i >= 0) {
      const int slot = live_[static_cast<size_t>(i)];
      if (updated_[static_cast<size_t>(slot)]) continue;  // a weaker, nested proposal of an updated track
      updated_[static_cast<size_t>(slot)] = 1;
      add_view(live(i), c, step);
    } else {
      Track& t = start_track(step);
      updated_[static_cast<size_t>(&t - pool_.data())] = 1;
      add_view(t, c, step);
    }
  }
  for (int i = 0; i < std::min(before, track_count()); ++i) {
    Track& t = live(i);
    if (updated_[static_cast<size_t>(live_[static_cast<size_t>(i)])] || !should_see(t, o)) continue;
    ++t.misses;
    t.log_odds -= options_.miss_penalty;
  }
}

TrackFeatures TargetTracker::features(int i, sim::Category target) const {
  const Track& t = track(i);
  double best_other = -1e9;
  for (int j = 0; j < track_count(); ++j) {
    if (j != i) best_other = std::max(best_other, track(j).log_odds);
  }
  TrackFeatures x;
  int k = 0;
  x(k++) = t.seen_now ? 1.0f : 0.0f;
  x(k++) = t.confidence_now;
  x(k++) = t.max_confidence;
  x(k++) = static_cast<float>(t.mean_confidence);
  x(k++) = static_cast<float>(t.log_odds / 10.0);
  x(k++) = static_cast<float>(t.mean_probability);
  x(k++) = static_cast<float>(std::log1p(t.view_total));
  x(k++) = static_cast<float>(std::log1p(t.misses));
  x(k++) = static_cast<float>(t.angular_spread);
  x(k++) = static_cast<float>(step_ - t.first_step) / 30.0f;
  x(k++) = static_cast<float>(step_ - t.last_step) / 30.0f;
  x(k++) = static_cast<float>(t.agreement);
  x(k++) = static_cast<float>(t.center_spread_m);
  for (int a = 0; a < 3; ++a) x(k++) = static_cast<float>(std::log(t.box.size(a)));
  x(k++) = static_cast<float>(std::hypot(t.box.center.x() - camera_W_.x(), t.box.center.z() - camera_W_.z()));
  x(k++) = static_cast<float>(std::log1p(t.cloud.size()));
  x(k++) = static_cast<float>(best_other > -1e8 ? clip((t.log_odds - best_other) / 10.0, -3.0, 3.0) : 3.0);
  x(k++) = static_cast<float>(std::log(t.box.size.x() * t.box.size.z() / (t.mean_box.size.x() * t.mean_box.size.z())));
  const int c = class_index(target);
  for (int a = 0; a < 6; ++a) x(k++) = a == c ? 1.0f : 0.0f;
  AOS_DEMAND(k == kTrackFeatureCount);
  return x;
}

}  // namespace aos::detect
