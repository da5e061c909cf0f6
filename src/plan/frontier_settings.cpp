#include "src/plan/frontier_settings.h"

#include <functional>
#include <vector>

#include "src/common/error.h"
#include "src/common/text_file.h"
#include "src/detect/model_json.h"

namespace aos::plan {

namespace {

using detect::model_json::Json;

constexpr const char* kFormat = "aos-frontier";
constexpr int kFormatVersion = 1;

// One option: its key, how it is written and how it is read and checked.
struct Field {
  const char* key;
  std::function<Json(const FrontierOptions&)> get;
  // Sets the option from v, or returns what is wrong with v.
  std::function<std::string(const Json& v, FrontierOptions&)> set;
};

Field real(const char* key, double FrontierOptions::*member, double lo, double hi) {
  return {key, [member](const FrontierOptions& o) { return Json(o.*member); },
          [member, lo, hi](const Json& v, FrontierOptions& o) -> std::string {
            if (!v.is_number()) return "expected a number";
            const double d = v.get<double>();
            if (!(d >= lo && d <= hi)) return "must be in [" + format_short(lo) + ", " + format_short(hi) + "], got " + v.dump();
            o.*member = d;
            return "";
          }};
}

Field integer(const char* key, int FrontierOptions::*member, int lo, int hi) {
  return {key, [member](const FrontierOptions& o) { return Json(o.*member); },
          [member, lo, hi](const Json& v, FrontierOptions& o) -> std::string {
            if (!v.is_number_integer()) return "expected an integer";
            const long long i = v.get<long long>();
            if (i < lo || i > hi) return "must be in " + std::to_string(lo) + ".." + std::to_string(hi) + ", got " + v.dump();
            o.*member = static_cast<int>(i);
            return "";
          }};
}

const std::vector<Field>& fields() {
  static const std::vector<Field> all = {
      real("cell_m", &FrontierOptions::cell_m, 0.01, 1.0),
      integer("map_cells", &FrontierOptions::map_cells, 16, 4096),
      integer("pixel_stride", &FrontierOptions::pixel_stride, 1, 64),
      real("floor_m", &FrontierOptions::floor_m, 0.0, 1.0),
      real("obstacle_top_m", &FrontierOptions::obstacle_top_m, 0.0, 5.0),
      real("body_margin_m", &FrontierOptions::body_margin_m, 0.0, 1.0),
      real("frontier_view_m", &FrontierOptions::frontier_view_m, 0.1, 20.0),
      integer("max_expansions", &FrontierOptions::max_expansions, 1, 1000000),
      {"report_confidence", [](const FrontierOptions& o) { return detect::model_json::floats(&o.report_confidence, 1)[0]; },
       [](const Json& v, FrontierOptions& o) -> std::string {
         if (!v.is_number()) return "expected a number";
         const double d = v.get<double>();
         if (!(d >= 0.0 && d <= 1.0)) return "must be in [0, 1], got " + v.dump();
         o.report_confidence = static_cast<float>(d);
         return "";
       }},
      real("view_min_m", &FrontierOptions::view_min_m, 0.0, 10.0),
      real("view_max_m", &FrontierOptions::view_max_m, 0.0, 10.0),
      integer("patience_steps", &FrontierOptions::patience_steps, 1, 100),
  };
  return all;
}

}  // namespace

std::string frontier_settings_json(const FrontierSettings& settings) {
  Json j;
  j["format"] = kFormat;
  j["format_version"] = kFormatVersion;
  j["world"] = settings.world;
  j["chosen_on"] = settings.chosen_on;
  Json options = Json::object();
  for (const Field& f : fields()) options[f.key] = f.get(settings.options);
  j["options"] = options;
  return detect::model_json::with_checksum(j);
}

FrontierSettings parse_frontier_settings(const std::string& text, const std::string& source) {
  const Json j = detect::model_json::parse_model_object(text, source, kFormat, "frontier settings file");
  const detect::model_json::Reader r(source);
  const int version = r.integer(j, "format_version", "");
  if (version != kFormatVersion) {
    r.fail("format_version", "expected " + std::to_string(kFormatVersion) + ", got " + std::to_string(version));
  }
  FrontierSettings s;
  s.world = r.integer(j, "world", "");
  if (s.world < 1 || s.world > 2) r.fail("world", "must be 1 or 2, got " + std::to_string(s.world));
  const Json& chosen = r.at(j, "chosen_on", "");
  if (!chosen.is_string()) r.fail("chosen_on", "expected a string");
  s.chosen_on = chosen.get<std::string>();
  const Json& options = r.at(j, "options", "");
  if (!options.is_object()) r.fail("options", "expected an object");
  for (const auto& [key, value] : options.items()) {
    bool known = false;
    for (const Field& f : fields()) known = known || key == f.key;
    if (!known) r.fail("options." + key, "unknown option");
  }
  for (const Field& f : fields()) {
    const std::string problem = f.set(r.at(options, f.key, "options."), s.options);
    if (!problem.empty()) r.fail(std::string("options.") + f.key, problem);
  }
  if (s.options.floor_m >= s.options.obstacle_top_m) {
    r.fail("options.obstacle_top_m", "must be above floor_m (" + format_short(s.options.floor_m) + ")");
  }
  if (s.options.view_min_m > s.options.view_max_m) {
    r.fail("options.view_max_m", "must be at least view_min_m (" + format_short(s.options.view_min_m) + ")");
  }
  return s;
}

FrontierSettings read_frontier_settings(const std::filesystem::path& path) {
  return parse_frontier_settings(read_text_file(path), path.string());
}

}  // namespace aos::plan
