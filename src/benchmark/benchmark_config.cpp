#include "src/benchmark/benchmark_config.h"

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
  for_each_key(root, "", source,
               {"format_version", "seed", "splits", "oracle", "optimizer", "difficulty", "visibility_samples",
                "max_start_attempts", "max_scene_attempts"},
               [&](const std::string& key, const YAML::Node& v, const std::string& full) {
                 if (key == "format_version") c.format_version = scalar<int>(v, full, source);
                 if (key == "seed") c.seed = scalar<std::uint64_t>(v, full, source);
                 if (key == "visibility_samples") c.visibility_samples = scalar<int>(v, full, source);
                 if (key == "max_start_attempts") c.max_start_attempts = scalar<int>(v, full, source);
                 if (key == "max_scene_attempts") c.max_scene_attempts = scalar<int>(v, full, source);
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
