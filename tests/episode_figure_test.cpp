// Figure 7's pictures of searches: which steps and episodes are shown, and that the replay
// puts the episode's own frames into the picture (and refuses a log it cannot replay).
#include <gtest/gtest.h>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "src/benchmark/episode_figure.h"
#include "src/benchmark/evaluation.h"
#include "src/common/error.h"
#include "src/sim/env.h"

namespace aos::benchmark {
namespace {

TEST(EpisodeFigure, KeyStepsSpreadEvenlyAndIncludeBothEnds) {
  EXPECT_EQ(key_steps(1, 5), (std::vector<int>{1}));
  EXPECT_EQ(key_steps(3, 5), (std::vector<int>{1, 2, 3}));
  EXPECT_EQ(key_steps(12, 5), (std::vector<int>{1, 4, 7, 9, 12}));
  EXPECT_EQ(key_steps(30, 2), (std::vector<int>{1, 30}));
  EXPECT_EQ(key_steps(30, 1), (std::vector<int>{30}));
}

EpisodeRecord record_of(const std::string& id, const std::string& target, int steps, bool success) {
  EpisodeRecord r;
  r.sample_id = id, r.target = target, r.difficulty = "easy", r.oracle_length = 3;
  for (int t = 1; t <= steps; ++t) {
    StepRecord s;
    s.t = t;
    s.action = t < steps ? "MoveAhead" : "";
    r.steps.push_back(s);
  }
  if (success) {
    r.steps.back().prediction = r.target_box;
    r.steps.back().iou = 0.6;
    r.stop_step = steps;
  }
  return r;
}

TEST(EpisodeFigure, EpisodesAreOneSuccessPerCategoryFirstThenFailuresThenShortSearches) {
  const std::vector<EpisodeRecord> records = {
      record_of("a", "Statue", 8, true),   record_of("b", "Box", 3, true),  // too short to show a search
      record_of("c", "Box", 6, true),      record_of("d", "Box", 9, true),   record_of("e", "Statue", 30, false),
      record_of("f", "Newspaper", 30, false)};
  // Categories in the paper's order (Box before Statue), the first success of each.
  EXPECT_EQ(figure_episodes(records, 2, 30), (std::vector<size_t>{2, 0}));
  // Then the second success of each, then the failures, then the short searches.
  EXPECT_EQ(figure_episodes(records, 6, 30), (std::vector<size_t>{2, 0, 3, 5, 4, 1}));
  EXPECT_EQ(figure_episodes(records, 9, 30).size(), records.size());
  EXPECT_EQ(figure_episodes(records, 6, 30, 1), (std::vector<size_t>{1, 0, 2, 3, 5, 4}));
}

TEST(EpisodeFigure, TheReplayDrawsTheEpisodesOwnFramesAndRefusesAnotherLog) {
  const BenchmarkConfig config;
  const Sample sample = make_sample(config, config.splits[1], 3);
  EvaluationOptions options;
  options.policy = "oracle", options.detector = "gt", options.stop = "gt", options.threads = 1;
  const std::vector<EpisodeRecord> records = run_samples({sample}, options);
  ASSERT_EQ(records.size(), 1u);
  const EpisodeRecord& record = records[0];
  const auto png = episode_figure_png(sample, record);
  EXPECT_EQ(episode_figure_png(sample, record), png);  // same bytes
  const cv::Mat figure = cv::imdecode(cv::Mat(1, static_cast<int>(png.size()), CV_8UC1, const_cast<std::uint8_t*>(png.data())),
                                      cv::IMREAD_COLOR);
  ASSERT_FALSE(figure.empty());
  const int n = record.stop_step.value_or(30);
  const int frames = static_cast<int>(key_steps(n, 5).size());
  EXPECT_EQ(figure.rows, 34 + 300 + 46 + 8);
  EXPECT_GT(figure.cols, 8 + frames * (300 + 8));

  // The first frame is the start view: away from the drawn box its pixels are the render's.
  sim::Env env;
  const EpisodeSpec spec = episode_spec(sample);
  const sim::Observation start = env.reset(spec.scene, spec.start);
  int same = 0;
  for (int v = 0; v < 300; ++v) {
    for (int u = 0; u < 300; ++u) {
      const cv::Vec3b p = figure.at<cv::Vec3b>(34 + v, 8 + u);
      const std::uint8_t* q = &start.rgb[3 * (v * 300 + u)];
      same += p[2] == q[0] && p[1] == q[1] && p[0] == q[2];
    }
  }
  EXPECT_GT(same, 300 * 300 * 9 / 10);

  EpisodeRecord other = record;
  other.sample_id = "val-99999";
  EXPECT_THROW(episode_figure_png(sample, other), InputError);
  // A refused move where the replay moves freely: not this benchmark's episode.
  ASSERT_GE(record.steps.size(), 2u);
  EpisodeRecord diverged = record;
  diverged.steps[0].collided = !diverged.steps[0].collided;
  try {
    episode_figure_png(sample, diverged);
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(": step 1: " + record.steps[0].action + " does not replay as recorded"),
              std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace aos::benchmark
