#include "train/detector_range.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>

#include <nlohmann/json.hpp>

#include "geometry/box_iou.h"
#include "geometry/room.h"
#include "src/common/random.h"
#include "src/detect/detector.h"
#include "src/sim/env.h"
#include "src/sim/target_view.h"
#include "train/detector_training.h"
#include "train/parallel.h"

namespace aos::train {

namespace {

constexpr double kSuccess = 0.25;
constexpr int kAll = 6;
constexpr int kDistanceBins = static_cast<int>(kRangeDistanceEdges.size()) - 1;

struct PoseOf {
  sim::AgentPose pose;
  RangeViewSource source;
};

// A free pose drawn uniformly over the room's floor plan, turned to the target
// (sim::face_target). nullopt when 200 draws find no free position.
std::optional<sim::AgentPose> random_pose_facing_target(const sim::Scene& scene, const geometry::FreeSpace& free_space,
                                                        const sim::AgentOptions& agent, Random& rng) {
  const Eigen::Vector3d c = scene.object(scene.target_instance).box.center;
  const Eigen::AlignedBox2d plan = geometry::polygon_bounds(scene.room.floor);
  for (int attempt = 0; attempt < 200; ++attempt) {
    sim::AgentPose q;
    q.x = rng.uniform(plan.min().x(), plan.max().x());
    q.z = rng.uniform(plan.min().y(), plan.max().y());
    if (!free_space.is_free({q.x, q.z})) continue;
    sim::face_target(q, c, std::hypot(c.x() - q.x, c.z() - q.z), agent);
    return q;
  }
  return std::nullopt;
}

// The sample's views (see the header), drawn from its own generator.
std::vector<PoseOf> range_poses(const benchmark::Sample& s, const sim::Scene& scene,
                                const geometry::FreeSpace& free_space, const RangeViewOptions& options,
                                const sim::AgentOptions& agent, Random& rng) {
  std::vector<PoseOf> poses;
  sim::AgentPose p = s.start;
  poses.push_back({p, RangeViewSource::kPath});
  for (const sim::Action a : s.oracle_actions) {
    p = sim::apply_action(p, a, free_space, agent).pose;
    poses.push_back({p, RangeViewSource::kPath});
  }
  for (int w = 0; w < options.walks; ++w) {
    p = s.start;
    for (int k = 0; k < options.walk_steps; ++k) {
      p = sim::apply_action(p, static_cast<sim::Action>(rng.index(sim::kActionCount)), free_space, agent).pose;
      poses.push_back({p, RangeViewSource::kWalk});
    }
  }
  for (int k = 0; k < options.facing; ++k) {
    if (const auto q = random_pose_facing_target(scene, free_space, agent, rng)) poses.push_back({*q, RangeViewSource::kFacing});
  }
  return poses;
}

int distance_bin(double d) {
  for (int b = 0; b < kDistanceBins; ++b) {
    if (d < kRangeDistanceEdges[b + 1]) return b;
  }
  return kDistanceBins - 1;
}

std::string distance_label(int b) {
  char s[32];
  if (b == kDistanceBins - 1) std::snprintf(s, sizeof s, ">= %.0f m", kRangeDistanceEdges[b]);
  else std::snprintf(s, sizeof s, "%.0f-%.0f m", kRangeDistanceEdges[b], kRangeDistanceEdges[b + 1]);
  return s;
}

const char* visible_name(int v) {
  static const char* names[] = {"none", "partly", "half"};
  return names[v];
}

std::string category_label(int c) {
  return c == kAll ? "all" : std::string(sim::category_name(sim::target_categories()[static_cast<size_t>(c)]));
}

double percent(int n, int d) { return d > 0 ? 100.0 * n / d : 0.0; }

}  // namespace

VisibleClass visible_class(float fraction) {
  if (fraction <= 0.0f) return VisibleClass::kNone;
  return fraction < 0.5f ? VisibleClass::kPartly : VisibleClass::kHalf;
}

std::vector<RangeView> evaluate_range_views(const detect::DetectorModel& model,
                                            const std::vector<benchmark::Sample>& samples,
                                            const RangeViewOptions& options, int threads,
                                            const std::function<void(int, int)>& progress) {
  auto shared = std::make_shared<const detect::DetectorModel>(model);
  threads = std::max(1, threads);
  std::vector<sim::Env> envs(static_cast<size_t>(threads));
  std::vector<detect::ObjectDetector> detectors(static_cast<size_t>(threads), detect::ObjectDetector(shared));
  std::vector<std::vector<RangeView>> per_sample(samples.size());
  parallel_for(
      static_cast<int>(samples.size()), threads,
      [&](int i, int w) {
        const benchmark::Sample& s = samples[static_cast<size_t>(i)];
        sim::Env& env = envs[static_cast<size_t>(w)];
        detect::ObjectDetector& detector = detectors[static_cast<size_t>(w)];
        auto scene = std::make_shared<const sim::Scene>(sim::generate_scene(s.scene_spec()));
        env.reset(scene, s.start);
        Random rng(mix_seed(options.seed, static_cast<std::uint64_t>(i)));
        const auto poses = range_poses(s, *scene, sim::EnvGroundTruth::free_space(env), options, env.options().agent, rng);
        const sim::SceneObject& target = scene->object(scene->target_instance);
        const int target_class = detect::class_index(s.target);
        const sim::TargetViews views(*scene, env.options().camera, {}, env.options().agent);
        std::vector<std::uint16_t> instances;
        auto& out = per_sample[static_cast<size_t>(i)];
        for (const PoseOf& p : poses) {
          const sim::Observation o = env.reset(scene, p.pose);
          RangeView v;
          v.sample = i;
          v.target = s.target;
          v.source = p.source;
          v.distance_m = static_cast<float>(std::hypot(target.box.center.x() - o.pose.x, target.box.center.z() - o.pose.z));
          v.visible_fraction = static_cast<float>(views.visible_fraction(o.pose));
          detector.analyse(o);
          const int n = static_cast<int>(detector.proposals().proposals().size());
          const auto labels = label_proposals(detector.proposals(), sim::EnvGroundTruth::instance_image(env), *scene,
                                              LabelConfig{}, &instances);
          for (int k = 0; k < n; ++k) {
            if (labels[static_cast<size_t>(k)] != target_class || instances[static_cast<size_t>(k)] != scene->target_instance) continue;
            v.segmented = true;
            const float* prob = detector.probabilities(k);
            v.classified = v.classified || std::max_element(prob, prob + detect::kClassCount) - prob == target_class;
          }
          for (int k = 0; k < n && !v.seen; ++k) {
            const float* prob = detector.probabilities(k);
            if (std::max_element(prob, prob + detect::kClassCount) - prob != target_class) continue;
            const geometry::OrientedBox box = detector.box_of(k, s.target, detector.frame_of(k));
            v.seen = geometry::box_iou_fast(box, target.box).iou > 0.0;
          }
          if (const auto d = detector.detect_in_analysed(s.target)) {
            v.detected = true;
            v.iou = static_cast<float>(geometry::box_iou_exact(d->box, target.box).iou);
          }
          out.push_back(v);
        }
      },
      progress);
  std::vector<RangeView> all;
  for (auto& v : per_sample) all.insert(all.end(), v.begin(), v.end());
  return all;
}

RangeReport summarise_range(const std::vector<RangeView>& views, int samples) {
  RangeReport r;
  r.samples = samples;
  r.views = static_cast<int>(views.size());
  for (const RangeView& v : views) {
    const int vis = static_cast<int>(visible_class(v.visible_fraction));
    if (vis == static_cast<int>(VisibleClass::kNone)) {
      ++r.absent_views;
      r.absent_detections += v.detected;
    }
    const int bin = distance_bin(v.distance_m);
    for (const int c : {detect::class_index(v.target), kAll}) {
      RangeCell& cell = r.cells[static_cast<size_t>(c)][static_cast<size_t>(vis)][static_cast<size_t>(bin)];
      ++cell.views;
      cell.segmented += v.segmented;
      cell.classified += v.classified;
      cell.seen += v.seen;
      cell.detected_overlapping += v.iou > 0.0f;
      cell.recalled += v.iou > kSuccess;
      cell.iou_sum += v.iou;
    }
  }
  return r;
}

std::string range_table(const RangeReport& r) {
  std::string out;
  char line[512];
  std::snprintf(line, sizeof line, "%d views of %d samples; %d without any of the target visible (%.1f %% of them "
                "still got a detection)\n\n", r.views, r.samples, r.absent_views,
                percent(r.absent_detections, r.absent_views));
  out += line;
  auto header = [&](const std::string& first) {
    out += "| ";
    out += first;
    out += " |";
    for (int b = 0; b < kDistanceBins; ++b) {
      out += ' ';  // (appended in parts: GCC 12 -Wrestrict)
      out += distance_label(b);
      out += " |";
    }
    out += "\n|---|";
    for (int b = 0; b < kDistanceBins; ++b) out += "---|";
    out += "\n";
  };
  auto row = [&](const std::string& name, const auto& bins) {
    out += "| ";
    out += name;
    out += " |";
    for (int b = 0; b < kDistanceBins; ++b) {
      const RangeCell& c = bins[static_cast<size_t>(b)];
      if (c.views == 0) std::snprintf(line, sizeof line, " - |");
      else std::snprintf(line, sizeof line, " %.1f / %.1f (%d) |", percent(c.seen, c.views), percent(c.recalled, c.views),
                         c.views);
      out += line;
    }
    out += "\n";
  };
  out += "At least half of the target visible: seen % / recall@0.25 % (views)\n\n";
  header("category");
  for (int c = 0; c <= kAll; ++c) row(category_label(c), r.cells[static_cast<size_t>(c)][2]);
  out += "\nAll categories by visible fraction: seen % / recall@0.25 % (views)\n\n";
  header("visible");
  for (int v = 1; v <= 2; ++v) row(v == 1 ? "(0, 0.5)" : "[0.5, 1]", r.cells[kAll][static_cast<size_t>(v)]);
  out += "\nWhere views fail, 2-3 m, at least half visible (% of views): the target is one proposal "
         "(segmented), that proposal's most likely class is the target's (classified), seen, recall@0.25\n\n"
         "| category | views | segmented | classified | seen | recall@0.25 | mean IoU |\n|---|---|---|---|---|---|---|\n";
  for (int c = 0; c <= kAll; ++c) {
    const RangeCell& x = r.cells[static_cast<size_t>(c)][2][2];
    std::snprintf(line, sizeof line, "| %s | %d | %.1f | %.1f | %.1f | %.1f | %.3f |\n", category_label(c).c_str(), x.views,
                  percent(x.segmented, x.views), percent(x.classified, x.views), percent(x.seen, x.views),
                  percent(x.recalled, x.views), x.views > 0 ? x.iou_sum / x.views : 0.0);
    out += line;
  }
  return out;
}

std::string range_json(const RangeReport& r, const RangeViewOptions& options, const std::string& split,
                       const std::string& model_path) {
  nlohmann::ordered_json j;
  j["split"] = split;
  j["model"] = model_path;
  j["views_per_sample"] = {{"path", "every oracle-path pose"},
                           {"walks", options.walks},
                           {"walk_steps", options.walk_steps},
                           {"facing", options.facing},
                           {"seed", options.seed}};
  j["samples"] = r.samples;
  j["views"] = r.views;
  j["absent_views"] = r.absent_views;
  j["absent_detections"] = r.absent_detections;
  nlohmann::ordered_json edges = nlohmann::ordered_json::array();
  for (int b = 0; b < kDistanceBins; ++b) edges.push_back(kRangeDistanceEdges[static_cast<size_t>(b)]);
  j["distance_bins_from_m"] = edges;
  nlohmann::ordered_json cats = nlohmann::ordered_json::object();
  for (int c = 0; c <= kAll; ++c) {
    nlohmann::ordered_json by_visible = nlohmann::ordered_json::object();
    for (int v = 0; v < 3; ++v) {
      nlohmann::ordered_json bins = nlohmann::ordered_json::array();
      for (int b = 0; b < kDistanceBins; ++b) {
        const RangeCell& cell = r.cells[static_cast<size_t>(c)][static_cast<size_t>(v)][static_cast<size_t>(b)];
        nlohmann::ordered_json x;
        x["distance"] = distance_label(b);
        x["views"] = cell.views;
        x["segmented"] = percent(cell.segmented, cell.views);
        x["classified"] = percent(cell.classified, cell.views);
        x["seen"] = percent(cell.seen, cell.views);
        x["detection_overlaps"] = percent(cell.detected_overlapping, cell.views);
        x["recall_at_0.25"] = percent(cell.recalled, cell.views);
        x["mean_iou"] = cell.views > 0 ? cell.iou_sum / cell.views : 0.0;
        bins.push_back(x);
      }
      by_visible[visible_name(v)] = bins;
    }
    cats[category_label(c)] = by_visible;
  }
  j["categories"] = cats;
  return j.dump(1) + "\n";
}

}  // namespace aos::train
