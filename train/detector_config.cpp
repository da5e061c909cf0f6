#include "train/detector_config.h"

#include <functional>
#include <sstream>

#include <yaml-cpp/yaml.h>

#include "src/benchmark/benchmark_config.h"
#include "src/common/error.h"
#include "src/common/text_file.h"
#include "train/config_reader.h"

namespace aos::train {

std::string DetectorFitConfig::canonical() const {
  std::ostringstream s;
  s.precision(17);
  s << "format_version=" << format_version << "\nseed=" << seed << "\n";
  s << "views start=" << views.start << " oracle_path=" << views.oracle_path << " viewpoint=" << views.viewpoint
    << " random_walk=" << views.random_walk << " random_walk_steps=" << views.random_walk_steps
    << " random_free=" << views.random_free << "\n";
  if (controller_views.any()) {  // written only when set, as the proposals' newer keys
    s << "controller_views random_walk=" << controller_views.random_walk
      << " random_walk_max_steps=" << controller_views.random_walk_max_steps
      << " random_free=" << controller_views.random_free;
    // The log's bytes, not its path, so that a moved log keeps the hash.
    if (!controller_views.rollouts.empty()) {
      s << " rollouts=" << controller_views.rollouts_hash << " rollout_views=" << controller_views.rollout_views;
    }
    s << "\n";
  }
  s << "labels min_purity=" << labels.min_purity << " min_coverage=" << labels.min_coverage
    << " ignore_coverage=" << labels.ignore_coverage << " negatives_per_view=" << labels.negatives_per_view;
  if (labels.hard_negatives_per_view > 0) {  // written only when set
    s << " hard_negatives_per_view=" << labels.hard_negatives_per_view
      << " hard_negative_pool=" << labels.hard_negative_pool;
  }
  s << "\n";
  const detect::ProposalOptions& p = proposals;
  s << "proposals " << p.floor_height_m << " " << p.ceiling_height_m << " " << p.plane_tolerance_m << " "
    << p.plane_tolerance_per_m << " " << p.gap_m << " " << p.gap_per_m << " " << p.touch_m << " " << p.touch_per_m << " "
    << p.max_region_height_m << " " << p.max_region_extent_m << " " << p.min_segment_pixels << " "
    << p.min_proposal_pixels << " " << p.max_proposals;
  // Written only when set, so that the configs before the key keep their hashes.
  if (p.small_part_interior_pixels > 0) s << " small_part_interior_pixels=" << p.small_part_interior_pixels;
  if (p.sharp_crease_deg > 0.0f) s << " sharp_crease_deg=" << p.sharp_crease_deg;
  if (p.small_part_trim) s << " small_part_trim=true";
  if (p.depth_smoothing_px > 0) {
    s << " depth_smoothing_px=" << p.depth_smoothing_px << " depth_smoothing_ratio=" << p.depth_smoothing_ratio;
  }
  s << "\n";
  s << "classifier hidden=" << classifier.hidden << " l2=" << classifier.l2 << " max_iterations=" << classifier.max_iterations
    << " seed=" << classifier.seed << "\n";
  s << "box_head delta=" << box_head.delta << " l2=" << box_head.l2 << " max_iterations=" << box_head.max_iterations << "\n";
  s << "controller hidden=" << controller.hidden << " l2=" << controller.l2 << " delta=" << controller.delta
    << " max_iterations=" << controller.max_iterations << " seed=" << controller.seed << "\n";
  s << "presence_threshold=" << presence_threshold << "\n";
  // Written only when set, so that the configs before the keys keep their hashes.
  if (selection_within > 0.0f) s << "selection_within=" << selection_within << "\n";
  if (frame_base_trim > 0.0f) s << "frame_base_trim=" << frame_base_trim << "\n";
  if (box_input_version != 1) s << "box_input_version=" << box_input_version << "\n";
  return s.str();
}

DetectorFitConfig parse_detector_fit_config(const std::string& text, const std::string& source,
                                            const std::filesystem::path& base_dir) {
  const YAML::Node root = ConfigReader::parse(text, source);
  DetectorFitConfig c;
  const ConfigReader r(source);
  if (root.IsNull()) return c;
  using Fn = ConfigReader::Handler;
  auto positive_int = [&](int& out, int lo, int hi) { return r.into(out, lo, hi); };
  auto real = [&](double& out, double lo, double hi) { return r.into(out, lo, hi); };
  auto realf = [&](float& out, double lo, double hi) { return Fn([&, lo, hi](const YAML::Node& n, const std::string& k) { out = static_cast<float>(r.number(n, k, lo, hi)); }); };
  r.map(root, "", {
      {"format_version", [&](const YAML::Node& n, const std::string& k) {
         c.format_version = r.integer(n, k, 1, 1000);
         if (c.format_version != 1) r.fail(k, "this build reads version 1, got " + std::to_string(c.format_version));
       }},
      {"seed", [&](const YAML::Node& n, const std::string& k) { c.seed = r.get<std::uint64_t>(n, k); }},
      {"presence_threshold", realf(c.presence_threshold, 0.0, 1.0)},
      {"selection_within", [&](const YAML::Node& n, const std::string& k) {
         c.selection_within = static_cast<float>(r.number(n, k, 0.0, 1.0));  // 0: off
       }},
      {"frame_base_trim", [&](const YAML::Node& n, const std::string& k) {
         c.frame_base_trim = static_cast<float>(r.number(n, k, 0.0, 0.5));  // 0: off
       }},
      {"box_input_version", positive_int(c.box_input_version, 1, 2)},
      {"views", [&](const YAML::Node& n, const std::string& k) {
         r.map(n, k, {{"start", [&](const YAML::Node& v, const std::string& kk) { c.views.start = r.get<bool>(v, kk); }},
                      {"oracle_path", positive_int(c.views.oracle_path, 0, 100)},
                      {"viewpoint", positive_int(c.views.viewpoint, 0, 100)},
                      {"random_walk", positive_int(c.views.random_walk, 0, 100)},
                      {"random_walk_steps", positive_int(c.views.random_walk_steps, 1, 1000)},
                      {"random_free", positive_int(c.views.random_free, 0, 100)}});
       }},
      {"controller_views", [&](const YAML::Node& n, const std::string& k) {
         r.map(n, k, {{"random_walk", positive_int(c.controller_views.random_walk, 0, 1000)},
                      {"random_walk_max_steps", positive_int(c.controller_views.random_walk_max_steps, 1, 1000)},
                      {"random_free", positive_int(c.controller_views.random_free, 0, 1000)},
                      {"rollouts", [&](const YAML::Node& v, const std::string& kk) {
                         const std::filesystem::path given = r.get<std::string>(v, kk);
                         if (given.empty()) r.fail(kk, "an episode log's path, got ''");
                         c.controller_views.rollouts = given.is_absolute() ? given : base_dir / given;
                         std::string bytes;
                         try {
                           bytes = read_text_file(c.controller_views.rollouts);
                         } catch (const std::exception& e) {
                           r.fail(kk, e.what());
                         }
                         c.controller_views.rollouts_hash = benchmark::hash_hex(bytes);
                       }},
                      {"rollout_views", positive_int(c.controller_views.rollout_views, 1, 1000)}});
       }},
      {"labels", [&](const YAML::Node& n, const std::string& k) {
         r.map(n, k, {{"min_purity", real(c.labels.min_purity, 0.0, 1.0)},
                      {"min_coverage", real(c.labels.min_coverage, 0.0, 1.0)},
                      {"ignore_coverage", real(c.labels.ignore_coverage, 0.0, 1.0)},
                      {"negatives_per_view", positive_int(c.labels.negatives_per_view, 0, 10000)},
                      {"hard_negatives_per_view", positive_int(c.labels.hard_negatives_per_view, 0, 10000)},
                      {"hard_negative_pool", positive_int(c.labels.hard_negative_pool, 1, 100000)}});
       }},
      {"proposals", [&](const YAML::Node& n, const std::string& k) {
         detect::ProposalOptions& p = c.proposals;
         r.map(n, k, {{"floor_height_m", realf(p.floor_height_m, 0.0, 0.5)},
                      {"ceiling_height_m", realf(p.ceiling_height_m, 0.5, 10.0)},
                      {"plane_tolerance_m", realf(p.plane_tolerance_m, 0.0, 0.1)},
                      {"plane_tolerance_per_m", realf(p.plane_tolerance_per_m, 0.0, 0.1)},
                      {"gap_m", realf(p.gap_m, 0.0, 1.0)},
                      {"gap_per_m", realf(p.gap_per_m, 0.0, 1.0)},
                      {"touch_m", realf(p.touch_m, 0.0, 1.0)},
                      {"touch_per_m", realf(p.touch_per_m, 0.0, 1.0)},
                      {"max_region_height_m", realf(p.max_region_height_m, 0.01, 10.0)},
                      {"max_region_extent_m", realf(p.max_region_extent_m, 0.01, 20.0)},
                      {"min_segment_pixels", positive_int(p.min_segment_pixels, 1, 100000)},
                      {"min_proposal_pixels", positive_int(p.min_proposal_pixels, 1, 100000)},
                      {"max_proposals", positive_int(p.max_proposals, 1, 100000)},
                      {"small_part_interior_pixels", positive_int(p.small_part_interior_pixels, 0, 100000)},
                      {"sharp_crease_deg", realf(p.sharp_crease_deg, 0.0, 179.0)},
                      {"small_part_trim", r.into(p.small_part_trim)},
                      {"depth_smoothing_px", positive_int(p.depth_smoothing_px, 0, 20)},
                      {"depth_smoothing_ratio", realf(p.depth_smoothing_ratio, 0.001, 1.0)}});
       }},
      {"classifier", [&](const YAML::Node& n, const std::string& k) {
         r.map(n, k, {{"hidden", positive_int(c.classifier.hidden, 0, 4096)},
                      {"l2", real(c.classifier.l2, 0.0, 1e3)},
                      {"max_iterations", positive_int(c.classifier.max_iterations, 1, 1000000)},
                      {"seed", [&](const YAML::Node& v, const std::string& kk) { c.classifier.seed = r.get<std::uint64_t>(v, kk); }}});
       }},
      {"box_head", [&](const YAML::Node& n, const std::string& k) {
         r.map(n, k, {{"delta", real(c.box_head.delta, 1e-6, 1e6)},
                      {"l2", real(c.box_head.l2, 0.0, 1e6)},
                      {"max_iterations", positive_int(c.box_head.max_iterations, 1, 100000)}});
       }},
      {"controller", [&](const YAML::Node& n, const std::string& k) {
         r.map(n, k, {{"hidden", positive_int(c.controller.hidden, 1, 4096)},
                      {"l2", real(c.controller.l2, 0.0, 1e3)},
                      {"delta", real(c.controller.delta, 1e-6, 1e6)},
                      {"max_iterations", positive_int(c.controller.max_iterations, 1, 1000000)},
                      {"seed", [&](const YAML::Node& v, const std::string& kk) { c.controller.seed = r.get<std::uint64_t>(v, kk); }}});
       }},
  });
  if (c.labels.hard_negatives_per_view > c.labels.hard_negative_pool) {
    r.fail("labels.hard_negatives_per_view", "must be <= labels.hard_negative_pool (" +
                                                 std::to_string(c.labels.hard_negative_pool) + "), got " +
                                                 std::to_string(c.labels.hard_negatives_per_view));
  }
  if (c.labels.ignore_coverage > c.labels.min_coverage) {
    r.fail("labels.ignore_coverage", "must be <= labels.min_coverage");
  }
  return c;
}

DetectorFitConfig load_detector_fit_config(const std::filesystem::path& path) {
  return parse_detector_fit_config(read_text_file(path), path.string(), path.parent_path());
}

}  // namespace aos::train
