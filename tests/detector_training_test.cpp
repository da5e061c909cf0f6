// Fitting the detector end to end on a tiny train set: the same bytes whatever the thread
// count, a model that detects on the views it was fitted on, and config/input errors.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "src/benchmark/benchmark_config.h"
#include "src/benchmark/sample.h"
#include "src/common/error.h"
#include "src/detect/detector_model.h"
#include "train/detector_evaluation.h"
#include "train/detector_training.h"

namespace aos::train {
namespace {

// Two train samples of each target category (categories change every 20 indices).
const std::vector<benchmark::Sample>& tiny_train() {
  static const std::vector<benchmark::Sample> samples = [] {
    const benchmark::BenchmarkConfig config;
    std::vector<benchmark::Sample> out;
    for (int c = 0; c < 6; ++c) {
      for (int k = 0; k < 2; ++k) out.push_back(benchmark::make_sample(config, config.splits[0], 20 * c + 7 * k));
    }
    return out;
  }();
  return samples;
}

DetectorFitConfig tiny_config() {
  DetectorFitConfig c;
  c.views = {true, 3, 2, 1, 4, 1};
  c.classifier.max_iterations = 40;
  c.classifier.hidden = 16;
  c.box_head.max_iterations = 10;
  c.controller.max_iterations = 40;
  c.controller.hidden = 8;
  return c;
}

TEST(DetectorTraining, SameModelBytesWhateverTheThreadCount) {
  DetectorFitOptions one, two;
  one.threads = 1;
  two.threads = 2;
  const std::string a = detect::detector_model_json(fit_detector(tiny_train(), tiny_config(), one));
  const std::string b = detect::detector_model_json(fit_detector(tiny_train(), tiny_config(), two));
  EXPECT_EQ(a, b);
  // ...and the file it writes is a valid model.
  const detect::DetectorModel back = detect::parse_detector_model(a, "tiny.json");
  EXPECT_EQ(detect::detector_model_json(back), a);
}

TEST(DetectorTraining, DetectsOnTheViewsItWasFittedOn) {
  DetectorFitOptions options;
  std::vector<std::string> log;
  options.log = [&](const std::string& line) { log.push_back(line); };
  const detect::DetectorModel model = fit_detector(tiny_train(), tiny_config(), options);
  ASSERT_GE(log.size(), 9u);  // counts, classifier, accuracy, six box heads, detections, controller
  EXPECT_NE(log[0].find("views"), std::string::npos);
  const DetectorEvaluation e = evaluate_detector(model, tiny_train(), 2);
  const EvaluationSummary s = summarise(e.views);
  EXPECT_EQ(s.views, 12);
  EXPECT_GE(s.recall, 50.0) << evaluation_table(e);
  EXPECT_GT(s.mean_iou, 0.3);
}

// The controller's extra views feed the controller alone: the classifier and the box heads
// are the plain fit's to the bit, the controller sees more detections (most of them with the
// target out of sight) and comes out different.
TEST(DetectorTraining, ControllerViewsAddControllerRowsOnly) {
  const detect::DetectorModel plain = fit_detector(tiny_train(), tiny_config(), {});
  DetectorFitConfig config = tiny_config();
  config.controller_views = {3, 20, 3};
  const detect::DetectorModel more = fit_detector(tiny_train(), config, {});
  EXPECT_EQ(more.classifier.w1, plain.classifier.w1);
  EXPECT_EQ(more.classifier.w2, plain.classifier.w2);
  for (size_t c = 0; c < plain.box_heads.size(); ++c) EXPECT_EQ(more.box_heads[c].weights, plain.box_heads[c].weights);
  EXPECT_NE(more.controller.w1, plain.controller.w1);
  const auto meta_plain = nlohmann::json::parse(plain.metadata_json);
  const auto meta_more = nlohmann::json::parse(more.metadata_json);
  EXPECT_EQ(meta_more["classifier_rows"], meta_plain["classifier_rows"]);
  const int rows_plain = meta_plain["controller_rows"].get<int>(), rows_more = meta_more["controller_rows"].get<int>();
  // 12 samples x 6 extra views, each with a detection or not.
  EXPECT_GT(rows_more, rows_plain + 12);
  EXPECT_LE(rows_more, rows_plain + 12 * 6);
  // The extra rows are mostly negatives: the share of positives falls.
  EXPECT_LT(meta_more["controller_positives"].get<double>() / rows_more,
            meta_plain["controller_positives"].get<double>() / rows_plain);
  EXPECT_NE(config.canonical(), tiny_config().canonical());
}

TEST(DetectorTraining, RefusesSamplesOutsideTheTrainSplit) {
  std::vector<benchmark::Sample> samples = {tiny_train()[0]};
  samples[0].split = "val";
  samples[0].id = "val-00000";
  try {
    fit_detector(samples, tiny_config(), {});
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), "fit_detector: sample val-00000 is not from the train split");
  }
}

std::string config_error(const std::string& yaml) {
  try {
    parse_detector_fit_config(yaml, "det.yaml");
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(DetectorTraining, ConfigErrorsNameTheFileAndTheKey) {
  EXPECT_EQ(config_error("views: {oracle_paths: 3}\n"), "det.yaml: key 'views.oracle_paths': unknown key");
  EXPECT_EQ(config_error("classifier: {hidden: -1}\n"), "det.yaml: key 'classifier.hidden': must be in 0..4096, got -1");
  EXPECT_EQ(config_error("labels: {min_purity: 1.5}\n"), "det.yaml: key 'labels.min_purity': must be in [0, 1], got 1.5");
  EXPECT_EQ(config_error("controller: {delta: x}\n"), "det.yaml: key 'controller.delta': expected a number");
  EXPECT_EQ(config_error("format_version: 2\n"), "det.yaml: key 'format_version': this build reads version 1, got 2");
  EXPECT_EQ(config_error("labels: {min_coverage: 0.2, ignore_coverage: 0.3}\n"),
            "det.yaml: key 'labels.ignore_coverage': must be <= labels.min_coverage");
  EXPECT_EQ(config_error("views: [1\n").rfind("det.yaml:", 0), 0u);
  EXPECT_EQ(config_error("proposals: {small_part_interior_pixels: -2}\n"),
            "det.yaml: key 'proposals.small_part_interior_pixels': must be in 0..100000, got -2");
  EXPECT_EQ(config_error("proposals: {sharp_crease_deg: 180}\n"),
            "det.yaml: key 'proposals.sharp_crease_deg': must be in [0, 179], got 180");
  EXPECT_EQ(config_error("controller_views: {random_walk: -1}\n"),
            "det.yaml: key 'controller_views.random_walk': must be in 0..1000, got -1");
  EXPECT_EQ(config_error("controller_views: {random_walk_max_steps: 0}\n"),
            "det.yaml: key 'controller_views.random_walk_max_steps': must be in 1..1000, got 0");
  EXPECT_EQ(config_error("controller_views: {random_frees: 3}\n"),
            "det.yaml: key 'controller_views.random_frees': unknown key");
  EXPECT_EQ(config_error("proposals: {small_part_trim: 2}\n"),
            "det.yaml: key 'proposals.small_part_trim': expected a boolean");
  // The shipped config parses and equals the defaults but for the small-part segments (with
  // their trim), the sharp creases and the controller's views, which it turns on (off by
  // default, as in the models before them; off, the keys stay out of the canonical text, so
  // those models' config hashes hold).
  const DetectorFitConfig shipped = load_detector_fit_config(AOS_SOURCE_DIR "/configs/detector.yaml");
  DetectorFitConfig expected;
  EXPECT_EQ(expected.canonical().find("small_part"), std::string::npos);
  EXPECT_EQ(expected.canonical().find("sharp_crease"), std::string::npos);
  EXPECT_EQ(expected.canonical().find("controller_views"), std::string::npos);
  EXPECT_EQ(benchmark::hash_hex(expected.canonical()), "fd6c2abce97bf50a");
  expected.proposals.small_part_interior_pixels = 4;
  expected.proposals.small_part_trim = true;
  expected.proposals.sharp_crease_deg = 45.0f;
  expected.controller_views = {8, 30, 8};
  EXPECT_EQ(shipped.canonical(), expected.canonical());
  EXPECT_EQ(benchmark::hash_hex(shipped.canonical()), "ec6222232d46b249");
}

}  // namespace
}  // namespace aos::train
