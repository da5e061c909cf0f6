// The aos_sim binary end to end: the files of a walk, their formats, and bad input.
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "tests/cli_test_support.h"

namespace {

using namespace aos::testing_support;

class AosSimCli : public CliTest {
 protected:
  AosSimCli() : CliTest(AOS_SIM_BINARY) {}
};

TEST_F(AosSimCli, RefusedLooksAreLoggedAsFailed) {
  // Looking down four times: the horizon stops at 60 deg and the refused looks say so.
  const Outcome r = run("--room 5 --seed 42 --target HousePlant --actions LookDown,LookDown,LookDown,LookDown --width 32 "
                        "--height 24 --out " + (dir / "walk").string());
  ASSERT_EQ(r.code, 0) << r.err;
  std::istringstream poses(slurp(dir / "walk" / "poses.jsonl"));
  std::string line;
  int refused = 0, lines = 0, last_horizon = 0;
  while (std::getline(poses, line)) {
    const auto j = nlohmann::json::parse(line);
    ASSERT_TRUE(j.contains("failed")) << line;
    EXPECT_EQ(j["collided"], false);
    if (j["failed"] == true) {
      ++refused;
      EXPECT_EQ(j["horizon_deg"], 60);
      EXPECT_EQ(j["horizon_deg"].get<int>(), last_horizon);
    }
    last_horizon = j["horizon_deg"].get<int>();
    ++lines;
  }
  EXPECT_EQ(lines, 5);
  EXPECT_GE(refused, 2);
}

TEST_F(AosSimCli, WalkWritesImagesSceneAndPoses) {
  const fs::path out = dir / "walk";
  const Outcome r = run("--room 2 --seed 5 --target GarbageCan --actions MoveAhead,RotateLeft,LookDown "
                        "--width 64 --height 48 --out " + out.string());
  ASSERT_EQ(r.code, 0) << r.err;
  for (int step = 0; step <= 3; ++step) {
    char name[16];
    std::snprintf(name, sizeof name, "%03d.png", step);
    const cv::Mat rgb = cv::imread((out / (std::string("rgb_") + name)).string(), cv::IMREAD_UNCHANGED);
    const cv::Mat depth = cv::imread((out / (std::string("depth_") + name)).string(), cv::IMREAD_UNCHANGED);
    const cv::Mat seg = cv::imread((out / (std::string("seg_") + name)).string(), cv::IMREAD_UNCHANGED);
    ASSERT_EQ(rgb.type(), CV_8UC3);
    ASSERT_EQ(depth.type(), CV_16UC1);
    ASSERT_EQ(seg.type(), CV_16UC1);
    EXPECT_EQ(rgb.cols, 64);
    EXPECT_EQ(rgb.rows, 48);
    double min_depth, max_depth;
    cv::minMaxLoc(depth, &min_depth, &max_depth);
    EXPECT_GT(min_depth, 0);       // a closed room: every pixel sees something
    EXPECT_LT(max_depth, 15000);   // millimetres
  }
  EXPECT_TRUE(fs::exists(out / "topdown.png"));
  const auto scene = nlohmann::json::parse(slurp(out / "scene.json"));
  EXPECT_EQ(scene["room"], 2);
  EXPECT_EQ(scene["target"], "GarbageCan");
  int targets = 0;
  for (const auto& o : scene["objects"]) {
    EXPECT_EQ(o["center"].size(), 3u);
    EXPECT_EQ(o["size"].size(), 3u);
    targets += o["category"] == "GarbageCan";
  }
  EXPECT_EQ(targets, 1);
  std::istringstream poses(slurp(out / "poses.jsonl"));
  std::string line;
  int lines = 0;
  while (std::getline(poses, line)) {
    const auto j = nlohmann::json::parse(line);
    EXPECT_EQ(j["step"], lines);
    EXPECT_DOUBLE_EQ(j["y"].get<double>(), 1.575);
    ++lines;
  }
  EXPECT_EQ(lines, 4);
}

TEST_F(AosSimCli, BadInputIsOneLineAndExitTwo) {
  const std::string out = " --out " + (dir / "x").string();
  Outcome r = run("--room 31 --target Box" + out);
  EXPECT_EQ(r.code, 2);
  EXPECT_EQ(r.err, "aos_sim: --room: must be in 1..30, got 31\n");
  r = run("--room 1 --target Sofa" + out);
  EXPECT_EQ(r.code, 2);
  EXPECT_EQ(r.err,
            "aos_sim: --target: unknown category 'Sofa' (Box, Newspaper, GarbageCan, WateringCan, HousePlant, Statue)\n");
  r = run("--room 1 --target Box --actions MoveAhead,Jump" + out);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("unknown action 'Jump'"), std::string::npos);
  r = run("--room 1 --target Box --start -3,-3,0,0" + out);
  EXPECT_EQ(r.code, 2);
  EXPECT_EQ(r.err, "aos_sim: start pose (-3, -3) is not free: the agent's disc overlaps an obstacle or leaves the floor\n");
  r = run("--room 1 --target Box --start 1,1,0,45" + out);
  EXPECT_EQ(r.code, 2);
  EXPECT_EQ(r.err, "aos_sim: start horizon_deg must be -30, 0, 30 or 60, got 45\n");
  EXPECT_FALSE(fs::exists(dir / "x" / "scene.json"));
}

TEST_F(AosSimCli, BenchPrintsStepsPerSecondLast) {
  const Outcome r = run("--bench --steps 300 --width 32 --height 32");
  ASSERT_EQ(r.code, 0) << r.err;
  const std::string last = r.out.substr(r.out.rfind("steps_per_second: "));
  EXPECT_GT(std::stod(last.substr(18)), 0.0);
}

}  // namespace

namespace {

// aos_make_benchmark and aos_eval: bad input is one line and exit code 2.
TEST(BenchmarkTools, BadInputExitsTwo) {
  const fs::path dir = fs::temp_directory_path() / ("aos_bench_cli_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  auto run = [&](const std::string& cmd) {
    const Outcome o = run_captured(cmd, dir);
    return std::pair<int, std::string>{o.code, o.err};
  };
  std::ofstream(dir / "bad.yaml") << "splits: {val: {rooms: [21, 25], samples: 3}}\noracel: {}\n";
  auto [code, err] = run(std::string(AOS_MAKE_BENCHMARK_BINARY) + " --config " + (dir / "bad.yaml").string() +
                         " --out " + (dir / "b").string());
  EXPECT_EQ(code, 2);
  EXPECT_EQ(err, "aos_make_benchmark: " + (dir / "bad.yaml").string() + ": key 'oracel': unknown key\n");
  std::tie(code, err) = run(std::string(AOS_EVAL_BINARY) + " --benchmark " + (dir / "none").string());
  EXPECT_EQ(code, 2);
  EXPECT_EQ(err, "aos_eval: " + (dir / "none" / "samples.jsonl").string() + ": cannot open for reading\n");
  fs::create_directories(dir / "broken");
  std::ofstream(dir / "broken" / "samples.jsonl") << "{\"id\": 1}\n";
  std::tie(code, err) = run(std::string(AOS_EVAL_BINARY) + " --benchmark " + (dir / "broken").string());
  EXPECT_EQ(code, 2);
  EXPECT_EQ(err.rfind("aos_eval: " + (dir / "broken" / "samples.jsonl").string() + ":1: ", 0), 0u) << err;
  // A tiny benchmark end to end: make it, evaluate the oracle policy.
  std::ofstream(dir / "tiny.yaml") << "splits: {test: {rooms: [26, 30], samples: 4}}\n";
  std::tie(code, err) = run(std::string(AOS_MAKE_BENCHMARK_BINARY) + " --config " + (dir / "tiny.yaml").string() +
                            " --out " + (dir / "tiny").string());
  ASSERT_EQ(code, 0) << err;
  std::tie(code, err) = run(std::string(AOS_EVAL_BINARY) + " --benchmark " + (dir / "tiny").string() +
                            " --split test --policy oracle --out " + (dir / "report.json").string());
  ASSERT_EQ(code, 0) << err;
  const auto report = nlohmann::json::parse(slurp(dir / "report.json"));
  EXPECT_EQ(report["episodes"], 4);
  EXPECT_EQ(report["oracle_diagnostic"], true);
  EXPECT_DOUBLE_EQ(report["metrics"]["30"]["all"]["R"].get<double>(), 100.0);
  // Per target category: the categories present add up to all episodes, each at R 100.
  int by_category = 0;
  for (const char* c : {"Box", "Newspaper", "GarbageCan", "WateringCan", "HousePlant", "Statue"}) {
    if (!report["metrics"]["30"].contains(c)) continue;
    by_category += report["metrics"]["30"][c]["episodes"].get<int>();
    EXPECT_DOUBLE_EQ(report["metrics"]["30"][c]["R"].get<double>(), 100.0) << c;
  }
  EXPECT_EQ(by_category, 4);
  fs::remove_all(dir);
}

}  // namespace
