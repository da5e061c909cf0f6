#include "src/detect/track_model.h"

#include <type_traits>

#include "src/common/error.h"
#include "src/common/text_file.h"
#include "src/detect/model_json.h"

namespace aos::detect {

using model_json::Json;

float track_controller_output(const TrackModel& model, const TrackFeatures& features, Eigen::VectorXf& x_scratch,
                              Eigen::VectorXf& hidden_scratch) {
  x_scratch.resize(kTrackFeatureCount);
  x_scratch = (features - model.controller_mean).cwiseQuotient(model.controller_scale);
  Eigen::Matrix<float, 1, 1> y;
  model.controller.forward(x_scratch, y, hidden_scratch);
  return y(0);
}

std::string track_model_json(const TrackModel& model) {
  Json j;
  j["format"] = "aos-track";
  j["format_version"] = model.format_version;
  j["feature_count"] = kTrackFeatureCount;
  j["config_hash"] = model.config_hash;
  j["detector_hash"] = model.detector_hash;
  j["world"] = model.world;
  j["metadata"] = Json::parse(model.metadata_json);
  Json track;
  // Doubles as nlohmann writes them: the shortest text that parses back to the same bits.
  visit_track_options(model.options, [&](const char* key, const auto& v) { track[key] = v; });
  j["track"] = track;
  j["stop_threshold"] = model.stop_threshold;
  j["controller_mean"] = model_json::vector(model.controller_mean);
  j["controller_scale"] = model_json::vector(model.controller_scale);
  j["controller"] = model_json::mlp(model.controller);
  return model_json::with_checksum(std::move(j));
}

TrackModel parse_track_model(const std::string& text, const std::string& source) {
  const Json j = model_json::parse_model_object(text, source, "aos-track", "track model");
  model_json::Reader r(source);
  TrackModel m;
  m.format_version = r.integer(j, "format_version", "");
  if (m.format_version != kTrackModelFormatVersion) {
    r.fail("format_version", "expected " + std::to_string(kTrackModelFormatVersion) + ", got " + std::to_string(m.format_version));
  }
  const int features = r.integer(j, "feature_count", "");
  if (features != kTrackFeatureCount) {
    r.fail("feature_count", "expected " + std::to_string(kTrackFeatureCount) + ", got " + std::to_string(features) +
                                " (a model of another version of the track's features)");
  }
  auto text_field = [&](const char* key) {
    const Json& v = r.at(j, key, "");
    if (!v.is_string()) r.fail(key, "expected a string");
    return v.get<std::string>();
  };
  m.config_hash = text_field("config_hash");
  m.detector_hash = text_field("detector_hash");
  m.world = r.integer(j, "world", "");
  if (m.world != 1 && m.world != 2) r.fail("world", "must be 1 or 2, got " + std::to_string(m.world));
  m.metadata_json = r.at(j, "metadata", "").dump();
  const Json& track = r.at(j, "track", "");
  visit_track_options(m.options, [&](const char* key, auto& v) {
    using T = std::decay_t<decltype(v)>;
    const std::string field = std::string("track.") + key;
    const Json& value = r.at(track, key, "track.");
    if constexpr (std::is_same_v<T, bool>) {
      if (!value.is_boolean()) r.fail(field, "expected true or false");
      v = value.get<bool>();
    } else if constexpr (std::is_integral_v<T>) {
      v = r.integer(track, key, "track.");
    } else {
      r.number(value, field);  // a finite number
      v = static_cast<T>(value.get<double>());
    }
  });
  m.options.validate(source);
  {
    const Json& v = r.at(j, "stop_threshold", "");
    r.number(v, "stop_threshold");
    m.stop_threshold = v.get<double>();
    if (!(m.stop_threshold > 0.0 && m.stop_threshold < 1.0)) r.fail("stop_threshold", "must be in (0, 1)");
  }
  m.controller_mean = r.vector(r.at(j, "controller_mean", ""), "controller_mean", kTrackFeatureCount);
  m.controller_scale = r.vector(r.at(j, "controller_scale", ""), "controller_scale", kTrackFeatureCount);
  for (Eigen::Index i = 0; i < m.controller_scale.size(); ++i) {
    if (!(m.controller_scale(i) > 0)) r.fail("controller_scale[" + std::to_string(i) + "]", "must be > 0");
  }
  m.controller = r.mlp(r.at(j, "controller", ""), "controller.", kTrackFeatureCount, 1);
  return m;
}

TrackModel read_track_model(const std::filesystem::path& path) {
  return parse_track_model(read_text_file(path), path.string());
}

void check_track_detector(const TrackModel& model, const std::string& track_path, const std::string& detector_hash,
                          const std::string& detector_path) {
  if (model.detector_hash == detector_hash) return;
  throw InputError(track_path + ": field 'detector_hash': fitted with detector " + model.detector_hash + ", but " +
                   detector_path + " is " + detector_hash +
                   " (fit a track model on it: aos_fit_detector --track --model " + detector_path + " ...)");
}

}  // namespace aos::detect
