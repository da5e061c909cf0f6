// The aos_iou binary end to end: outputs, exit codes, atomic output files.
#include "tests/cli_test_support.h"

namespace {

using namespace aos::testing_support;

class AosIouCli : public CliTest {
 protected:
  AosIouCli() : CliTest(AOS_IOU_BINARY) {}
};

TEST_F(AosIouCli, OnePairPrints17SignificantDigits) {
  const Outcome r = run("--a 0,0,0,1,1,1,0 --b 0.5,0,0,1,1,1,0");
  EXPECT_EQ(r.code, 0);
  EXPECT_EQ(r.out, "0.33333333333333331\n");
  EXPECT_EQ(run("--a 0,0,0,1,1,1,0 --b 0.5,0,0,1,1,1,0 --method fast").out, "0.33333333333333331\n");
}

TEST_F(AosIouCli, PairsFileToStdoutAndToAnAtomicFile) {
  write("pairs.csv",
        "ax,ay,az,asx,asy,asz,ayaw,bx,by,bz,bsx,bsy,bsz,byaw\n"
        "0,0,0,1,1,1,0,0.5,0,0,1,1,1,0\n"
        "0,0,0,1,1,1,0,3,0,0,1,1,1,0\n");
  const Outcome r = run("--pairs " + (dir / "pairs.csv").string());
  EXPECT_EQ(r.code, 0);
  EXPECT_EQ(r.out, "iou,inter_volume,union_volume\n0.33333333333333331,0.5,1.5\n0,0,2\n");
  const Outcome to_file = run("--pairs " + (dir / "pairs.csv").string() + " --out " + (dir / "out.csv").string());
  EXPECT_EQ(to_file.code, 0);
  EXPECT_EQ(to_file.out, "");
  EXPECT_EQ(slurp(dir / "out.csv"), r.out);
  const Outcome check = run("--pairs " + (dir / "pairs.csv").string() + " --check");
  EXPECT_EQ(check.code, 0);
  EXPECT_NE(check.out.find("pairs: 2\nmax_abs_difference: "), std::string::npos) << check.out;
}

TEST_F(AosIouCli, BadRowExitsTwoAndWritesNothing) {
  write("bad.csv",
        "ax,ay,az,asx,asy,asz,ayaw,bx,by,bz,bsx,bsy,bsz,byaw\n"
        "0,0,0,1,1,1,0,0.5,0,0,1,1,1,0\n"
        "0,0,0,1,1,1,0,0.5,0,0,0,1,1,0\n");
  const Outcome r = run("--pairs " + (dir / "bad.csv").string() + " --out " + (dir / "out.csv").string());
  EXPECT_EQ(r.code, 2);
  EXPECT_EQ(r.err, (dir / "bad.csv").string() + ":3: column bsx: must be > 0, got 0\n");
  int files = 0;
  for (const auto& entry : fs::directory_iterator(dir)) {
    files += entry.path().filename().string().rfind("out.csv", 0) == 0;
  }
  EXPECT_EQ(files, 0);  // neither out.csv nor a temporary
}

TEST_F(AosIouCli, EpisodesAreRescoredExactly) {
  // One episode that stops at step 2 with the true box but a logged IoU of 0.1.
  write("log.jsonl",
        "{\"sample_id\":\"a\",\"difficulty\":\"easy\",\"oracle_length\":1,"
        "\"target_box\":{\"center\":[1,0.5,2],\"size\":[0.4,0.4,0.4],\"yaw\":0.3},\"stop_step\":2,"
        "\"actions\":[\"MoveAhead\"],\"steps\":[{\"t\":1,\"box\":null,\"iou\":0,\"confidence\":0},"
        "{\"t\":2,\"box\":{\"center\":[1,0.5,2],\"size\":[0.4,0.4,0.4],\"yaw\":0.3},\"iou\":0.1,"
        "\"confidence\":0.9}]}\n");
  const Outcome r = run("--episodes " + (dir / "log.jsonl").string() + " --T 10");
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("steps_rescored_differently: 1"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("| 10 | all | 1 | 100.00 |"), std::string::npos) << r.out;
  write("bad.jsonl", "{oops\n");
  const Outcome bad = run("--episodes " + (dir / "bad.jsonl").string());
  EXPECT_EQ(bad.code, 2);
  EXPECT_EQ(bad.err, (dir / "bad.jsonl").string() + ":1: not valid JSON\n");
}

TEST_F(AosIouCli, UsageErrorsExitTwo) {
  EXPECT_EQ(run("").code, 2);
  EXPECT_EQ(run("--a 0,0,0,1,1,1,0").code, 2);  // --a needs --b
  EXPECT_EQ(run("--method slow --a 0,0,0,1,1,1,0 --b 0,0,0,1,1,1,0").code, 2);
  const Outcome missing = run("--pairs " + (dir / "none.csv").string());
  EXPECT_EQ(missing.code, 2);
  EXPECT_EQ(missing.err, (dir / "none.csv").string() + ": cannot open for reading\n");
  EXPECT_EQ(run("--help").code, 0);
}

}  // namespace
