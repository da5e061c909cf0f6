#include "src/benchmark/benchmark_config.h"

#include <cmath>
#include <cstdio>
#include <set>
#include <sstream>

#include <yaml-cpp/yaml.h>

#include "src/common/error.h"
#include "src/common/fnv1a.h"
#include "src/common/text_file.h"

namespace aos::benchmark {

namespace {

// Visits a mapping, calling `on_key` for each key and failing on unknown ones.
template <typename F>
void for_each_key(const YAML::Node& node, const std::string& path, const std::string& source,
                  const std::set<std::string>& known, F&& on_key) {
  if (!node.IsMap()) throw InputError(source + ": key '" + path + "': expected a mapping");
  for (const auto& kv : node) {
    if (!kv.first.IsScalar()) {
      throw InputError(source + ": key '" + path + "': a key that is not a name (a list or a mapping)");
    }
    const std::string key = kv.first.as<std::string>();
    const std::string full = path.empty() ? key : path + "." + key;
    if (!known.count(key)) throw InputError(source + ": key '" + full + "': unknown key");
    on_key(key, kv.second, full);
  }
}

template <typename T>
T scalar(const YAML::Node& n, const std::string& key, const std::string& source) {
  try {
    return n.as<T>();
  } catch (const YAML::Exception&) {
    throw InputError(source + ": key '" + key + "': expected a " +
                     (std::is_same_v<T, bool> ? "boolean" : std::is_integral_v<T> ? "integer" : "number"));
  }
}

// The `world2:` section: every leaf is a number of sim::WorldOptions (sim::world2_fields).
void parse_world2(const YAML::Node& node, const std::string& path, const std::string& source, sim::WorldOptions& w) {
  const std::vector<sim::WorldField> fields = sim::world2_fields(w);
  auto read_leaf = [&](const sim::WorldField& leaf, const YAML::Node& x, const std::string& f) {
    if (leaf.integer != nullptr) *leaf.integer = scalar<int>(x, f, source);
    if (leaf.real != nullptr) {
      *leaf.real = scalar<double>(x, f, source);
      if (!std::isfinite(*leaf.real)) throw InputError(source + ": key '" + f + "': must be finite");
    }
  };
  std::set<std::string> sections;
  for (const sim::WorldField& f : fields) sections.insert(*f.section ? f.section : f.key);
  for_each_key(node, path, source, sections, [&](const std::string& key, const YAML::Node& v, const std::string& full) {
    std::set<std::string> leaves;
    for (const sim::WorldField& f : fields) {
      if (*f.section == 0 && key == f.key) return read_leaf(f, v, full);
      if (key == f.section) leaves.insert(f.key);
    }
    for_each_key(v, full, source, leaves, [&](const std::string& k, const YAML::Node& x, const std::string& f) {
      for (const sim::WorldField& leaf : fields) {
        if (key == leaf.section && k == leaf.key) read_leaf(leaf, x, f);
      }
    });
  });
}

void check_world(const sim::WorldOptions& w, const std::string& source) {
  auto fail = [&](const std::string& key, const std::string& problem) {
    throw InputError(source + ": key '" + key + "': " + problem);
  };
  const auto& l = w.light;
  if (!(l.brightness_min > 0 && l.brightness_min <= l.brightness_max)) fail("world2.light.brightness_min", "need 0 < brightness_min <= brightness_max");
  if (!(l.saturation_min >= 0 && l.saturation_min <= l.saturation_max && l.saturation_max <= 1)) fail("world2.light.saturation_min", "need 0 <= saturation_min <= saturation_max <= 1");
  if (!(l.exposure_min > 0 && l.exposure_min <= l.exposure_max)) fail("world2.light.exposure_min", "need 0 < exposure_min <= exposure_max");
  if (!(l.ceiling_intensity >= 0 && l.sun_intensity >= 0 && l.sky_intensity >= 0 && l.ambient >= 0)) fail("world2.light", "intensities must be >= 0");
  if (!(l.bake_cell_m >= 0.05)) fail("world2.light.bake_cell_m", "must be >= 0.05 m");
  const auto& n = w.sensor;
  if (!(n.noise_multiplier >= 0)) fail("world2.sensor.noise_multiplier", "must be >= 0");
  if (!(n.rgb_sigma >= 0 && n.rgb_intensity >= 0 && n.depth_pixel_jitter_px >= 0 && n.depth_disparity_sigma >= 0)) fail("world2.sensor", "noise scales must be >= 0");
  if (!(n.depth_max_m > 0)) fail("world2.sensor.depth_max_m", "must be > 0");
  if (!(n.discontinuity_ratio >= 0 && n.discontinuity_ratio < 1)) fail("world2.sensor.discontinuity_ratio", "must be in [0, 1)");
  const auto& c = w.clutter;
  if (!(c.distractors_min >= 0 && c.distractors_min <= c.distractors_max && c.distractors_max <= 200)) fail("world2.clutter.distractors_min", "need 0 <= distractors_min <= distractors_max <= 200");
  if (!(c.lookalike_share >= 0 && c.other_target_share >= 0 && c.lookalike_share + c.other_target_share <= 1)) fail("world2.clutter.lookalike_share", "need shares >= 0 that sum to at most 1");
  if (!(c.occluder_probability >= 0 && c.occluder_probability <= 1)) fail("world2.clutter.occluder_probability", "must be in [0, 1]");
  if (!(c.target_scale_min >= 0.3 && c.target_scale_min <= c.target_scale_max && c.target_scale_max <= 3)) fail("world2.clutter.target_scale_min", "need 0.3 <= target_scale_min <= target_scale_max <= 3");
  if (!(w.actuation.multiplier >= 0 && w.actuation.multiplier <= 1)) fail("world2.actuation_noise", "must be in [0, 1]");
}

}  // namespace

std::string BenchmarkConfig::canonical() const {
  std::ostringstream s;
  s.precision(17);
  s << "format_version=" << format_version << "\nseed=" << seed << "\n";
  for (const SplitConfig& sp : splits) {
    s << "split " << sp.name << " rooms=" << sp.first_room << ".." << sp.last_room << " samples=" << sp.samples
      << " fixed_start=" << sp.fixed_start << " max_oracle_length=" << sp.max_oracle_length << "\n";
  }
  s << "oracle min_visible_fraction=" << oracle.min_visible_fraction << " min_range_m=" << oracle.min_range_m
    << " max_range_m=" << oracle.max_range_m << " viewpoint_tolerance_m=" << oracle.viewpoint_tolerance_m
    << " max_expansions=" << oracle.max_expansions << " merge_m=" << oracle.merge_m << "\n";
  s << "optimizer starts=" << optimizer.starts << " max_iterations=" << optimizer.max_iterations
    << " tolerance=" << optimizer.tolerance << "\n";
  s << "difficulty easy_max_oracle_length=" << difficulty.easy_max_oracle_length
    << " easy_near_view_deg=" << difficulty.easy_near_view_deg
    << " moderate_max_oracle_length=" << difficulty.moderate_max_oracle_length << "\n";
  s << "visibility_samples=" << visibility_samples << " max_start_attempts=" << max_start_attempts
    << " max_scene_attempts=" << max_scene_attempts << "\n";
  s << world.canonical();
  return s.str();
}

std::string hash_hex(const std::string& text) {
  char out[17];
  std::snprintf(out, sizeof out, "%016llx", static_cast<unsigned long long>(fnv1a_64(text)));
  return out;
}

BenchmarkConfig parse_benchmark_config(const std::string& yaml, const std::string& source) {
  YAML::Node root;
  try {
    root = YAML::Load(yaml);
  } catch (const YAML::Exception& e) {
    throw InputError(source + ":" + std::to_string(e.mark.line + 1) + ": not valid YAML: " + e.msg);
  }
  BenchmarkConfig c;
  if (root.IsNull()) return c;
  YAML::Node world2_node;  // read once the world is known, whatever the keys' order
  bool has_world2 = false;
  for_each_key(root, "", source,
               {"format_version", "seed", "splits", "oracle", "optimizer", "difficulty", "visibility_samples",
                "max_start_attempts", "max_scene_attempts", "world", "world2"},
               [&](const std::string& key, const YAML::Node& v, const std::string& full) {
                 if (key == "format_version") c.format_version = scalar<int>(v, full, source);
                 if (key == "seed") c.seed = scalar<std::uint64_t>(v, full, source);
                 if (key == "visibility_samples") c.visibility_samples = scalar<int>(v, full, source);
                 if (key == "max_start_attempts") c.max_start_attempts = scalar<int>(v, full, source);
                 if (key == "max_scene_attempts") c.max_scene_attempts = scalar<int>(v, full, source);
                 if (key == "world") {
                   const int world = scalar<int>(v, full, source);
                   if (world != 1 && world != 2) {
                     throw InputError(source + ": key 'world': must be 1 or 2, got " + std::to_string(world));
                   }
                   c.world.world = world;
                 }
                 if (key == "world2") world2_node = v, has_world2 = true;
                 if (key == "splits") {
                   c.splits.clear();
                   for_each_key(v, full, source, {"train", "val", "test"},
                                [&](const std::string& name, const YAML::Node& sv, const std::string& sfull) {
                                  SplitConfig sp;
                                  sp.name = name;
                                  sp.fixed_start = name != "train";
                                  sp.max_oracle_length = name == "train" ? 60 : 30;
                                  for_each_key(sv, sfull, source,
                                               {"rooms", "samples", "fixed_start", "max_oracle_length"},
                                               [&](const std::string& k, const YAML::Node& x, const std::string& f) {
                                                 if (k == "rooms") {
                                                   if (!x.IsSequence() || x.size() != 2) {
                                                     throw InputError(source + ": key '" + f +
                                                                      "': expected [first, last]");
                                                   }
                                                   sp.first_room = scalar<int>(x[0], f, source);
                                                   sp.last_room = scalar<int>(x[1], f, source);
                                                 }
                                                 if (k == "samples") sp.samples = scalar<int>(x, f, source);
                                                 if (k == "fixed_start") sp.fixed_start = scalar<bool>(x, f, source);
                                                 if (k == "max_oracle_length") {
                                                   sp.max_oracle_length = scalar<int>(x, f, source);
                                                 }
                                               });
                                  c.splits.push_back(sp);
                                });
                 }
                 if (key == "oracle") {
                   for_each_key(v, full, source,
                                {"min_visible_fraction", "min_range_m", "max_range_m", "viewpoint_tolerance_m",
                                 "max_expansions"},
                                [&](const std::string& k, const YAML::Node& x, const std::string& f) {
                                  if (k == "min_visible_fraction") c.oracle.min_visible_fraction = scalar<double>(x, f, source);
                                  if (k == "min_range_m") c.oracle.min_range_m = scalar<double>(x, f, source);
                                  if (k == "max_range_m") c.oracle.max_range_m = scalar<double>(x, f, source);
                                  if (k == "viewpoint_tolerance_m") c.oracle.viewpoint_tolerance_m = scalar<double>(x, f, source);
                                  if (k == "max_expansions") c.oracle.max_expansions = scalar<int>(x, f, source);
                                });
                 }
                 if (key == "optimizer") {
                   for_each_key(v, full, source, {"starts", "max_iterations", "tolerance"},
                                [&](const std::string& k, const YAML::Node& x, const std::string& f) {
                                  if (k == "starts") c.optimizer.starts = scalar<int>(x, f, source);
                                  if (k == "max_iterations") c.optimizer.max_iterations = scalar<int>(x, f, source);
                                  if (k == "tolerance") c.optimizer.tolerance = scalar<double>(x, f, source);
                                });
                 }
                 if (key == "difficulty") {
                   for_each_key(v, full, source,
                                {"easy_max_oracle_length", "easy_near_view_deg", "moderate_max_oracle_length"},
                                [&](const std::string& k, const YAML::Node& x, const std::string& f) {
                                  if (k == "easy_max_oracle_length") c.difficulty.easy_max_oracle_length = scalar<int>(x, f, source);
                                  if (k == "easy_near_view_deg") c.difficulty.easy_near_view_deg = scalar<double>(x, f, source);
                                  if (k == "moderate_max_oracle_length") c.difficulty.moderate_max_oracle_length = scalar<int>(x, f, source);
                                });
                 }
               });
  if (has_world2) {
    if (c.world.world != 2) throw InputError(source + ": key 'world2': only with world: 2");
    parse_world2(world2_node, "world2", source, c.world);
    check_world(c.world, source);
  }
  // Consistency.
  std::set<int> used;
  for (const SplitConfig& sp : c.splits) {
    const std::string where = source + ": key 'splits." + sp.name + "'";
    if (sp.first_room < 1 || sp.last_room > 30 || sp.first_room > sp.last_room) {
      throw InputError(where + ": rooms must satisfy 1 <= first <= last <= 30, got [" + std::to_string(sp.first_room) +
                       ", " + std::to_string(sp.last_room) + "]");
    }
    for (int r = sp.first_room; r <= sp.last_room; ++r) {
      if (!used.insert(r).second) throw InputError(where + ": room " + std::to_string(r) + " is in two splits");
    }
    if (sp.samples < 0) throw InputError(where + ": samples must be >= 0, got " + std::to_string(sp.samples));
    if (sp.max_oracle_length < 1) throw InputError(where + ": max_oracle_length must be >= 1");
  }
  if (!(c.oracle.min_range_m >= 0 && c.oracle.max_range_m > c.oracle.min_range_m)) {
    throw InputError(source + ": key 'oracle': need 0 <= min_range_m < max_range_m");
  }
  if (c.visibility_samples < 8) throw InputError(source + ": key 'visibility_samples': must be >= 8");
  return c;
}

BenchmarkConfig read_benchmark_config(const std::filesystem::path& path) {
  return parse_benchmark_config(read_text_file(path), path.string());
}

}  // namespace aos::benchmark
