// Fitting the detector end to end on a tiny train set: the same bytes whatever the thread
// count, a model that detects on the views it was fitted on, and config/input errors.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include <nlohmann/json.hpp>

#include "src/benchmark/benchmark_config.h"
#include "src/benchmark/episode_log.h"
#include "src/benchmark/sample.h"
#include "src/common/error.h"
#include "src/detect/detector_model.h"
#include "src/sim/agent.h"
#include "train/detector_evaluation.h"
#include "train/detector_training.h"
#include "train/track_training.h"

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

// The selection rule chooses among proposals at inference only: the fit with it is the
// plain fit to the bit (the controller's rows are the most likely proposals). Box input
// version 2 refits the box heads with three more inputs, which fit the train boxes at
// least as well, and leaves the classifier as it was; so does the trimmed base.
TEST(DetectorTraining, SelectionLogInputsAndTrimmedBaseChangeWhatTheyShould) {
  const detect::DetectorModel plain = fit_detector(tiny_train(), tiny_config(), {});
  DetectorFitConfig config = tiny_config();
  config.selection_within = 0.9f;
  const detect::DetectorModel selected = fit_detector(tiny_train(), config, {});
  EXPECT_EQ(selected.selection_within, 0.9f);
  EXPECT_EQ(selected.classifier.w1, plain.classifier.w1);
  for (size_t c = 0; c < plain.box_heads.size(); ++c) EXPECT_EQ(selected.box_heads[c].weights, plain.box_heads[c].weights);
  EXPECT_EQ(selected.controller.w1, plain.controller.w1);
  EXPECT_EQ(selected.controller.b2, plain.controller.b2);
  EXPECT_NE(config.canonical(), tiny_config().canonical());

  config = tiny_config();
  config.box_input_version = 2;
  const detect::DetectorModel logs = fit_detector(tiny_train(), config, {});
  EXPECT_EQ(logs.box_input_version, 2);
  EXPECT_EQ(logs.classifier.w1, plain.classifier.w1);
  const auto meta_plain = nlohmann::json::parse(plain.metadata_json), meta_logs = nlohmann::json::parse(logs.metadata_json);
  ASSERT_EQ(meta_logs["box_head_fits"].size(), 6u);
  for (size_t c = 0; c < 6; ++c) {
    EXPECT_NE(logs.box_heads[c].log_weights, decltype(logs.box_heads[c].log_weights)::Zero()) << c;
    EXPECT_LE(meta_logs["box_head_fits"][c]["final_cost"].get<double>(), meta_plain["box_head_fits"][c]["final_cost"].get<double>() * 1.001)
        << c;
  }
  // The file round-trips with the new fields.
  const std::string text = detect::detector_model_json(logs);
  EXPECT_EQ(detect::detector_model_json(detect::parse_detector_model(text, "logs.json")), text);

  // The trimmed base changes the frames, hence the box heads, and not the classifier.
  config = tiny_config();
  config.frame_base_trim = 0.05f;
  const detect::DetectorModel trimmed = fit_detector(tiny_train(), config, {});
  EXPECT_EQ(trimmed.frame_base_trim, 0.05f);
  EXPECT_EQ(trimmed.classifier.w1, plain.classifier.w1);
  int changed = 0;
  for (size_t c = 0; c < plain.box_heads.size(); ++c) changed += trimmed.box_heads[c].weights != plain.box_heads[c].weights;
  EXPECT_GT(changed, 0);
}

// Hard negatives refit the classifier on more "other" rows, the most target-like of each
// view's pool; the box heads (fitted on positives) stay the plain fit's to the bit.
TEST(DetectorTraining, HardNegativesRefitTheClassifierOnly) {
  const detect::DetectorModel plain = fit_detector(tiny_train(), tiny_config(), {});
  DetectorFitConfig config = tiny_config();
  config.labels.hard_negatives_per_view = 3;
  config.labels.hard_negative_pool = 10;
  std::vector<std::string> log;
  DetectorFitOptions one, two;
  one.threads = 1;
  two.threads = 2;
  one.log = [&](const std::string& line) { log.push_back(line); };
  const detect::DetectorModel hard = fit_detector(tiny_train(), config, one);
  EXPECT_EQ(detect::detector_model_json(fit_detector(tiny_train(), config, two)), detect::detector_model_json(hard));
  EXPECT_NE(hard.classifier.w1, plain.classifier.w1);
  for (size_t c = 0; c < plain.box_heads.size(); ++c) EXPECT_EQ(hard.box_heads[c].weights, plain.box_heads[c].weights);
  const auto meta_plain = nlohmann::json::parse(plain.metadata_json);
  const auto meta_hard = nlohmann::json::parse(hard.metadata_json);
  EXPECT_FALSE(meta_plain.contains("hard_negatives"));
  const int added = meta_hard["hard_negatives"].get<int>();
  const int views = 12 * (1 + 3 + 2 + 1 + 1);  // tiny_config's views of 12 samples
  EXPECT_GT(added, views);  // most views have more than 8 + 3 "other" proposals
  EXPECT_LE(added, 3 * views);
  EXPECT_EQ(meta_hard["classifier_rows"].get<int>(), meta_plain["classifier_rows"].get<int>() + added);
  EXPECT_EQ(meta_hard["class_counts"][6].get<int>(), meta_plain["class_counts"][6].get<int>() + added);
  int refits = 0;
  for (const std::string& line : log) refits += line.rfind("classifier with hard negatives", 0) == 0;
  EXPECT_EQ(refits, 1);
  EXPECT_NE(config.canonical().find("hard_negatives_per_view=3 hard_negative_pool=10"), std::string::npos);
  EXPECT_EQ(tiny_config().canonical().find("hard_negatives"), std::string::npos);
}

// A scratch folder of this test process.
std::filesystem::path scratch_dir() {
  const auto dir = std::filesystem::temp_directory_path() / ("aos_detector_training_test_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  return dir;
}

// An episode log of `samples`, each searched by `actions` and then stopped.
std::string search_log(const std::vector<benchmark::Sample>& samples, const std::vector<std::string>& actions) {
  std::string lines;
  for (const benchmark::Sample& s : samples) {
    benchmark::EpisodeRecord r;
    r.sample_id = s.id;
    r.difficulty = s.difficulty;
    r.target = std::string(sim::category_name(s.target));
    for (size_t t = 0; t <= actions.size(); ++t) {
      benchmark::StepRecord step;
      step.t = static_cast<int>(t) + 1;
      step.action = t < actions.size() ? actions[t] : "";
      r.steps.push_back(step);
    }
    r.stop_step = static_cast<int>(actions.size()) + 1;
    lines += benchmark::episode_json_line(r) + "\n";
  }
  return lines;
}

std::filesystem::path write_log(const std::string& name, const std::string& text) {
  const auto path = scratch_dir() / name;
  std::ofstream(path) << text;
  return path;
}

// The config with a rollout log `name` (read from the scratch folder, as a relative path
// from a config file there is).
DetectorFitConfig rollout_config(const std::string& name, int views) {
  const std::string yaml = "controller_views: {rollouts: " + name + ", rollout_views: " + std::to_string(views) + "}\n";
  DetectorFitConfig c = parse_detector_fit_config(yaml, "det.yaml", scratch_dir());
  const DetectorFitConfig tiny = tiny_config();
  c.views = tiny.views, c.classifier = tiny.classifier, c.box_head = tiny.box_head, c.controller = tiny.controller;
  return c;
}

// A planner's logged searches become controller views: replayed from each sample's start,
// `rollout_views` of each, the classifier and box heads untouched.
TEST(DetectorTraining, RolloutsReplayLoggedSearchesForTheController) {
  const std::vector<std::string> walk = {"RotateLeft", "MoveAhead", "MoveAhead", "RotateRight", "LookDown", "MoveAhead"};
  std::vector<benchmark::Sample> searched(tiny_train().begin(), tiny_train().begin() + 8);
  write_log("searches.jsonl", search_log(searched, walk));
  const DetectorFitConfig config = rollout_config("searches.jsonl", 4);
  EXPECT_EQ(config.controller_views.rollouts, scratch_dir() / "searches.jsonl");
  EXPECT_NE(config.canonical().find("rollouts=" + config.controller_views.rollouts_hash + " rollout_views=4"),
            std::string::npos);
  const detect::DetectorModel plain = fit_detector(tiny_train(), tiny_config(), {});
  std::vector<std::string> log;
  DetectorFitOptions options;
  options.log = [&](const std::string& line) { log.push_back(line); };
  const detect::DetectorModel more = fit_detector(tiny_train(), config, options);
  EXPECT_EQ(more.classifier.w1, plain.classifier.w1);
  for (size_t c = 0; c < plain.box_heads.size(); ++c) EXPECT_EQ(more.box_heads[c].weights, plain.box_heads[c].weights);
  EXPECT_NE(more.controller.w1, plain.controller.w1);
  const auto meta_plain = nlohmann::json::parse(plain.metadata_json);
  const auto meta_more = nlohmann::json::parse(more.metadata_json);
  EXPECT_EQ(meta_more["controller_rollout_episodes"].get<int>(), 8);
  const int extra = meta_more["controller_rows"].get<int>() - meta_plain["controller_rows"].get<int>();
  EXPECT_GT(extra, 8);       // 8 searches x 4 views, most with a detection
  EXPECT_LE(extra, 8 * 4);
  EXPECT_NE(std::find(log.begin(), log.end(), "rollouts: 8 searches of " + config.controller_views.rollouts.string()),
            log.end());
  // A different search is a different fit, with a different config hash.
  write_log("other.jsonl", search_log(searched, {"MoveAhead", "MoveAhead", "MoveAhead"}));
  const DetectorFitConfig other = rollout_config("other.jsonl", 4);
  EXPECT_NE(other.controller_views.rollouts_hash, config.controller_views.rollouts_hash);
  EXPECT_NE(detect::detector_model_json(fit_detector(tiny_train(), other, {})), detect::detector_model_json(more));
}

std::string rollout_error(const std::string& log_text) {
  write_log("bad.jsonl", log_text);
  try {
    fit_detector(tiny_train(), rollout_config("bad.jsonl", 4), {});
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(DetectorTraining, RolloutErrorsNameTheLogAndTheSample) {
  const std::string path = (scratch_dir() / "bad.jsonl").string();
  const std::vector<benchmark::Sample> one = {tiny_train()[0]};
  benchmark::Sample val = tiny_train()[0];
  val.id = "val-00003";
  EXPECT_EQ(rollout_error(search_log({val}, {"MoveAhead"})),
            path + ": episode of sample 'val-00003': not a train sample (controller_views.rollouts replays searches "
                   "of train rooms only)");
  benchmark::Sample other_target = tiny_train()[0];
  other_target.target = tiny_train()[0].target == sim::Category::kStatue ? sim::Category::kBox : sim::Category::kStatue;
  EXPECT_EQ(rollout_error(search_log({other_target}, {"MoveAhead"})),
            path + ": episode of sample '" + one[0].id + "': target " + std::string(sim::category_name(other_target.target)) +
                ", but the sample's is " + std::string(sim::category_name(one[0].target)) + " (a log of another benchmark?)");
  EXPECT_EQ(rollout_error(search_log({one[0], one[0]}, {"MoveAhead"})),
            path + ": sample '" + one[0].id + "' has two episodes");
  EXPECT_EQ(rollout_error(search_log(one, {"Jump"})), path + ": sample '" + one[0].id + "', step 1: unknown action 'Jump'");
  benchmark::Sample unused = tiny_train()[0];
  unused.id = "train-99999";
  EXPECT_EQ(rollout_error(search_log({unused}, {"MoveAhead"})),
            path + ": no episode of the fit's train samples (controller_views.rollouts)");
  EXPECT_EQ(rollout_error("{\"sample_id\": 3}\n").rfind(path + ":1:", 0), 0u);
  // The log is hashed when the config is read; a log changed since is refused.
  write_log("changing.jsonl", search_log(one, {"MoveAhead"}));
  const DetectorFitConfig config = rollout_config("changing.jsonl", 4);
  write_log("changing.jsonl", search_log(one, {"MoveBack"}));
  try {
    fit_detector(tiny_train(), config, {});
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()),
              (scratch_dir() / "changing.jsonl").string() + ": changed since the config was read (controller_views.rollouts)");
  }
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
  EXPECT_EQ(config_error("controller_views: {rollout_views: 0}\n"),
            "det.yaml: key 'controller_views.rollout_views': must be in 1..1000, got 0");
  EXPECT_EQ(config_error("controller_views: {rollouts: ''}\n"),
            "det.yaml: key 'controller_views.rollouts': an episode log's path, got ''");
  EXPECT_EQ(config_error("controller_views: {rollouts: /no/such/log.jsonl}\n").rfind(
                "det.yaml: key 'controller_views.rollouts': ", 0),
            0u);
  EXPECT_NE(config_error("controller_views: {rollouts: /no/such/log.jsonl}\n").find("/no/such/log.jsonl"),
            std::string::npos);
  EXPECT_EQ(config_error("labels: {hard_negatives_per_view: 9, hard_negative_pool: 8}\n"),
            "det.yaml: key 'labels.hard_negatives_per_view': must be <= labels.hard_negative_pool (8), got 9");
  EXPECT_EQ(config_error("labels: {hard_negative_pool: 0}\n"),
            "det.yaml: key 'labels.hard_negative_pool': must be in 1..100000, got 0");
  EXPECT_EQ(config_error("proposals: {small_part_trim: 2}\n"),
            "det.yaml: key 'proposals.small_part_trim': expected a boolean");
  EXPECT_EQ(config_error("selection_within: 1.5\n"), "det.yaml: key 'selection_within': must be in [0, 1], got 1.5");
  EXPECT_EQ(config_error("box_input_version: 3\n"), "det.yaml: key 'box_input_version': must be in 1..2, got 3");
  EXPECT_EQ(config_error("frame_base_trim: 0.6\n"), "det.yaml: key 'frame_base_trim': must be in [0, 0.5], got 0.6");
  // The shipped config parses and equals the defaults but for the small-part segments (with
  // their trim), the sharp creases and the controller's views, which it turns on (off by
  // default, as in the models before them; off, the keys stay out of the canonical text, so
  // those models' config hashes hold).
  const DetectorFitConfig shipped = load_detector_fit_config(AOS_SOURCE_DIR "/configs/detector.yaml");
  DetectorFitConfig expected;
  EXPECT_EQ(expected.canonical().find("small_part"), std::string::npos);
  EXPECT_EQ(expected.canonical().find("sharp_crease"), std::string::npos);
  EXPECT_EQ(expected.canonical().find("controller_views"), std::string::npos);
  EXPECT_EQ(expected.canonical().find("selection_within"), std::string::npos);
  EXPECT_EQ(expected.canonical().find("box_input_version"), std::string::npos);
  EXPECT_EQ(expected.canonical().find("frame_base_trim"), std::string::npos);
  EXPECT_EQ(benchmark::hash_hex(expected.canonical()), "fd6c2abce97bf50a");
  expected.proposals.small_part_interior_pixels = 4;
  expected.proposals.small_part_trim = true;
  expected.proposals.sharp_crease_deg = 45.0f;
  expected.controller_views = {8, 30, 8};
  EXPECT_EQ(shipped.canonical(), expected.canonical());
  EXPECT_EQ(benchmark::hash_hex(shipped.canonical()), "ec6222232d46b249");
  // The next config: the shipped one with hard negatives and the logged searches, read
  // from the config's folder; its hash holds the log's bytes (models/searches/README.md).
  const DetectorFitConfig next = load_detector_fit_config(AOS_SOURCE_DIR "/configs/detector_next.yaml");
  EXPECT_EQ(next.controller_views.rollouts,
            std::filesystem::path(AOS_SOURCE_DIR "/configs") / "../models/searches/csasr_train.jsonl");
  EXPECT_EQ(next.controller_views.rollouts_hash, "d53c684b5d813130");
  expected.labels.hard_negatives_per_view = 8;
  expected.labels.hard_negative_pool = 48;
  expected.controller_views.rollouts = next.controller_views.rollouts;
  expected.controller_views.rollouts_hash = "d53c684b5d813130";
  expected.controller_views.rollout_views = 8;
  EXPECT_EQ(next.canonical(), expected.canonical());
  EXPECT_EQ(benchmark::hash_hex(next.canonical()), "811cb0d035fcf515");
}

}  // namespace
}  // namespace aos::train

namespace aos::train {
namespace {

TEST(TrackTraining, TheShippedTrackModelIsConfigsTrackYamlsOnTheShippedDetector) {
  // models/track.json was fitted from configs/track.yaml (its searches' bytes included)
  // beside models/detector.json: a changed config, log or detector shows here.
  const std::filesystem::path root = AOS_SOURCE_DIR;
  const TrackFitConfig config = load_track_fit_config(root / "configs" / "track.yaml");
  const auto model = nlohmann::json::parse(std::ifstream(root / "models" / "track.json"));
  EXPECT_EQ(model["config_hash"].get<std::string>(), benchmark::hash_hex(config.canonical()));
  EXPECT_EQ(model["detector_hash"], "fda92add4e5455d8");
  EXPECT_EQ(model["metadata"]["train_searches"], 3991);
  EXPECT_EQ(model["metadata"]["val_searches"], 966);
  EXPECT_EQ(model["stop_threshold"].get<double>(), 0.65);
  // models/next/: configs/track_next.yaml on the next detector.
  const TrackFitConfig next = load_track_fit_config(root / "configs" / "track_next.yaml");
  const auto next_model = nlohmann::json::parse(std::ifstream(root / "models" / "next" / "track.json"));
  EXPECT_EQ(next_model["config_hash"].get<std::string>(), benchmark::hash_hex(next.canonical()));
  EXPECT_EQ(next_model["detector_hash"], "6413b443fb7d5d5d");
  EXPECT_FALSE(next.track.union_refit);
  // models/world2/: configs/track_world2.yaml on the world-2 detector.
  const TrackFitConfig world2 = load_track_fit_config(root / "configs" / "track_world2.yaml");
  const auto world2_model = nlohmann::json::parse(std::ifstream(root / "models" / "world2" / "track.json"));
  EXPECT_EQ(world2_model["config_hash"].get<std::string>(), benchmark::hash_hex(world2.canonical()));
  EXPECT_EQ(world2_model["detector_hash"], "ecb3565a873c7c1a");
  EXPECT_EQ(world2_model["world"], 2);
}

TEST(TrackTraining, ConfigErrorsNameTheFileAndTheKey) {
  auto error_of = [](const std::string& text) {
    try {
      parse_track_fit_config(text, "t.yaml", AOS_SOURCE_DIR);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_EQ(error_of("track: {max_tracks: 2}\n"),
            "t.yaml: key 'searches': missing (the planner's logged searches of the train split)");
  EXPECT_EQ(error_of("searches: models/searches/csasr_train_t30.jsonl\ntrack: {gate: 1}\n"), "t.yaml: key 'track.gate': unknown key");
  EXPECT_EQ(error_of("searches: models/searches/csasr_train_t30.jsonl\nthresholds: [0.3, 1.2]\n"),
            "t.yaml: key 'thresholds[1]': must be in (0, 1), got 1.2");
  EXPECT_NE(error_of("searches: no/such.jsonl\n").find("t.yaml: key 'searches': "), std::string::npos);
  EXPECT_EQ(error_of("searches: models/searches/csasr_train_t30.jsonl\ntrack: {voxel_capacity: 100}\n"),
            "t.yaml: key 'track.voxel_capacity': must be a power of two in 64..65536, got 100");
  const TrackFitConfig c = parse_track_fit_config("searches: models/searches/csasr_train_t30.jsonl\n", "t.yaml", AOS_SOURCE_DIR);
  EXPECT_TRUE(c.val_searches.empty());
  EXPECT_EQ(c.track.max_tracks, 8);
}

}  // namespace
}  // namespace aos::train
