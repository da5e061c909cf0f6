#include "src/detect/detector_model.h"

#include <cmath>
#include <cstdio>

#include "src/common/error.h"
#include "src/common/text_file.h"
#include "src/detect/model_json.h"

namespace aos::detect {

using model_json::Json;
using model_json::floats;
using model_json::matrix;
using model_json::mlp;
using model_json::Reader;
using model_json::vector;

void check_model_world(const DetectorModel& model, const std::string& model_path, int benchmark_world,
                       const std::string& benchmark) {
  if (model.world == benchmark_world) return;
  throw InputError(model_path + ": field 'world': fitted on world " + std::to_string(model.world) + ", but " +
                   benchmark + " is world " + std::to_string(benchmark_world) +
                   " (use that world's models, e.g. models/" + (benchmark_world == 1 ? "" : "world2/") +
                   "detector.json, or fit one: aos_fit_detector --benchmark " + benchmark + ")");
}

std::string detector_model_json(const DetectorModel& model) {
  Json j;
  j["format"] = "aos-detector";
  j["format_version"] = model.format_version;
  j["feature_version"] = model.feature_version;
  j["config_hash"] = model.config_hash;
  if (model.world != 1) j["world"] = model.world;  // world 1's models keep their bytes
  j["metadata"] = Json::parse(model.metadata_json);
  const ProposalOptions& p = model.proposals;
  Json props;
  props["floor_height_m"] = floats(&p.floor_height_m, 1)[0];
  props["ceiling_height_m"] = floats(&p.ceiling_height_m, 1)[0];
  props["plane_tolerance_m"] = floats(&p.plane_tolerance_m, 1)[0];
  props["plane_tolerance_per_m"] = floats(&p.plane_tolerance_per_m, 1)[0];
  props["gap_m"] = floats(&p.gap_m, 1)[0];
  props["gap_per_m"] = floats(&p.gap_per_m, 1)[0];
  props["touch_m"] = floats(&p.touch_m, 1)[0];
  props["touch_per_m"] = floats(&p.touch_per_m, 1)[0];
  props["max_region_height_m"] = floats(&p.max_region_height_m, 1)[0];
  props["max_region_extent_m"] = floats(&p.max_region_extent_m, 1)[0];
  props["min_segment_pixels"] = p.min_segment_pixels;
  props["min_proposal_pixels"] = p.min_proposal_pixels;
  props["max_proposals"] = p.max_proposals;
  // Written only when on, so that the models before the option keep their bytes.
  if (p.small_part_interior_pixels > 0) props["small_part_interior_pixels"] = p.small_part_interior_pixels;
  if (p.sharp_crease_deg > 0.0f) props["sharp_crease_deg"] = floats(&p.sharp_crease_deg, 1)[0];
  if (p.small_part_trim) props["small_part_trim"] = true;
  if (p.depth_smoothing_px > 0) {
    props["depth_smoothing_px"] = p.depth_smoothing_px;
    props["depth_smoothing_ratio"] = floats(&p.depth_smoothing_ratio, 1)[0];
  }
  j["proposals"] = props;
  j["presence_threshold"] = floats(&model.presence_threshold, 1)[0];
  // Written only when on, so that the models before the option keep their bytes.
  if (model.selection_within > 0.0f) j["selection_within"] = floats(&model.selection_within, 1)[0];
  if (model.frame_base_trim > 0.0f) j["frame_base_trim"] = floats(&model.frame_base_trim, 1)[0];
  j["feature_mean"] = vector(model.feature_mean);
  j["feature_scale"] = vector(model.feature_scale);
  j["classifier"] = mlp(model.classifier);
  Json heads = Json::array();
  for (const BoxHead& h : model.box_heads) {
    Json jh;
    jh["mean_log_size"] = floats(h.mean_log_size.data(), 3);
    jh["weights"] = matrix(h.weights);
    if (model.box_input_version >= 2) jh["log_weights"] = matrix(h.log_weights);
    heads.push_back(jh);
  }
  // Written only from version 2, so that the models before it keep their bytes.
  if (model.box_input_version >= 2) j["box_input_version"] = model.box_input_version;
  j["box_heads"] = heads;
  j["controller_mean"] = vector(model.controller_mean);
  j["controller_scale"] = vector(model.controller_scale);
  j["controller"] = mlp(model.controller);
  return model_json::with_checksum(std::move(j));
}

DetectorModel parse_detector_model(const std::string& text, const std::string& source) {
  const Json j = model_json::parse_model_object(text, source, "aos-detector", "detector model");
  const Reader r(source);
  DetectorModel m;
  m.format_version = r.integer(j, "format_version", "");
  if (m.format_version != kModelFormatVersion) {
    r.fail("format_version", "this build reads version " + std::to_string(kModelFormatVersion) + ", got " +
                                 std::to_string(m.format_version));
  }
  m.feature_version = r.integer(j, "feature_version", "");
  if (m.feature_version != kFeatureVersion) {
    r.fail("feature_version", "this build computes features version " + std::to_string(kFeatureVersion) + ", got " +
                                  std::to_string(m.feature_version) + " (refit the model)");
  }
  const Json& hash = r.at(j, "config_hash", "");
  if (!hash.is_string()) r.fail("config_hash", "expected a string");
  m.config_hash = hash.get<std::string>();
  if (j.contains("world")) {
    m.world = r.integer(j, "world", "");
    if (m.world != 1 && m.world != 2) r.fail("world", "must be 1 or 2, got " + std::to_string(m.world));
  }
  m.metadata_json = r.at(j, "metadata", "").dump();
  const Json& props = r.at(j, "proposals", "");
  ProposalOptions& p = m.proposals;
  auto num = [&](const char* key, float& out) { out = r.number(r.at(props, key, "proposals."), std::string("proposals.") + key); };
  num("floor_height_m", p.floor_height_m);
  num("ceiling_height_m", p.ceiling_height_m);
  num("plane_tolerance_m", p.plane_tolerance_m);
  num("plane_tolerance_per_m", p.plane_tolerance_per_m);
  num("gap_m", p.gap_m);
  num("gap_per_m", p.gap_per_m);
  num("touch_m", p.touch_m);
  num("touch_per_m", p.touch_per_m);
  num("max_region_height_m", p.max_region_height_m);
  num("max_region_extent_m", p.max_region_extent_m);
  p.min_segment_pixels = r.integer(props, "min_segment_pixels", "proposals.");
  p.min_proposal_pixels = r.integer(props, "min_proposal_pixels", "proposals.");
  p.max_proposals = r.integer(props, "max_proposals", "proposals.");
  if (p.min_segment_pixels < 1) r.fail("proposals.min_segment_pixels", "must be >= 1");
  if (p.max_proposals < 1) r.fail("proposals.max_proposals", "must be >= 1");
  p.small_part_interior_pixels = props.contains("small_part_interior_pixels")
                                     ? r.integer(props, "small_part_interior_pixels", "proposals.")
                                     : 0;  // the models before the option
  if (p.small_part_interior_pixels < 0) r.fail("proposals.small_part_interior_pixels", "must be >= 0");
  if (props.contains("sharp_crease_deg")) {
    num("sharp_crease_deg", p.sharp_crease_deg);
    if (!(p.sharp_crease_deg >= 0.0f && p.sharp_crease_deg < 180.0f)) r.fail("proposals.sharp_crease_deg", "must be in [0, 180)");
  }  // else 0: the models before the option
  if (props.contains("small_part_trim")) {
    if (!props["small_part_trim"].is_boolean()) r.fail("proposals.small_part_trim", "expected true or false");
    p.small_part_trim = props["small_part_trim"].get<bool>();
  }
  if (props.contains("depth_smoothing_px")) {  // else 0: the models before the option
    p.depth_smoothing_px = r.integer(props, "depth_smoothing_px", "proposals.");
    if (p.depth_smoothing_px < 0 || p.depth_smoothing_px > 20) r.fail("proposals.depth_smoothing_px", "must be in 0..20");
    num("depth_smoothing_ratio", p.depth_smoothing_ratio);
    if (!(p.depth_smoothing_ratio > 0.0f && p.depth_smoothing_ratio <= 1.0f)) {
      r.fail("proposals.depth_smoothing_ratio", "must be in (0, 1]");
    }
  }
  m.presence_threshold = r.number(r.at(j, "presence_threshold", ""), "presence_threshold");
  if (j.contains("selection_within")) {
    m.selection_within = r.number(j["selection_within"], "selection_within");
    if (!(m.selection_within > 0.0f && m.selection_within <= 1.0f)) r.fail("selection_within", "must be in (0, 1]");
  }  // else 0: the models before the option
  if (j.contains("frame_base_trim")) {
    m.frame_base_trim = r.number(j["frame_base_trim"], "frame_base_trim");
    if (!(m.frame_base_trim > 0.0f && m.frame_base_trim < 1.0f)) r.fail("frame_base_trim", "must be in (0, 1)");
  }  // else 0: the models before the option
  m.feature_mean = r.vector(r.at(j, "feature_mean", ""), "feature_mean", kRegionFeatureCount);
  m.feature_scale = r.vector(r.at(j, "feature_scale", ""), "feature_scale", kRegionFeatureCount);
  m.classifier = r.mlp(r.at(j, "classifier", ""), "classifier.", kRegionFeatureCount, kClassCount);
  m.box_input_version = j.contains("box_input_version") ? r.integer(j, "box_input_version", "") : 1;
  if (m.box_input_version != 1 && m.box_input_version != 2) r.fail("box_input_version", "must be 1 or 2");
  const Json& heads = r.at(j, "box_heads", "");
  if (!heads.is_array() || heads.size() != 6) r.fail("box_heads", "expected an array of 6 heads");
  for (int c = 0; c < 6; ++c) {
    const std::string path = "box_heads[" + std::to_string(c) + "].";
    m.box_heads[c].mean_log_size = r.vector(r.at(heads[c], "mean_log_size", path), path + "mean_log_size", 3);
    m.box_heads[c].weights = r.matrix(r.at(heads[c], "weights", path), path + "weights", kBoxOutputCount, kBoxInputCount);
    if (m.box_input_version >= 2) {
      m.box_heads[c].log_weights =
          r.matrix(r.at(heads[c], "log_weights", path), path + "log_weights", kBoxOutputCount, kBoxLogInputCount);
    } else if (heads[c].contains("log_weights")) {
      r.fail(path + "log_weights", "only with box_input_version 2");
    }
  }
  m.controller_mean = r.vector(r.at(j, "controller_mean", ""), "controller_mean", kControllerInputCount);
  m.controller_scale = r.vector(r.at(j, "controller_scale", ""), "controller_scale", kControllerInputCount);
  m.controller = r.mlp(r.at(j, "controller", ""), "controller.", kControllerInputCount, 1);
  for (Eigen::Index i = 0; i < m.feature_scale.size(); ++i) {
    if (!(m.feature_scale(i) > 0)) r.fail("feature_scale[" + std::to_string(i) + "]", "must be > 0");
  }
  for (Eigen::Index i = 0; i < m.controller_scale.size(); ++i) {
    if (!(m.controller_scale(i) > 0)) r.fail("controller_scale[" + std::to_string(i) + "]", "must be > 0");
  }
  return m;
}

DetectorModel read_detector_model(const std::filesystem::path& path) {
  return parse_detector_model(read_text_file(path), path.string());
}

}  // namespace aos::detect
