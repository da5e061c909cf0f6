// run_staged (train/staged_work.h): the scheduler behind A2C's rollouts.
#include <atomic>
#include <chrono>
#include <cstdint>
#include <stdexcept>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "train/staged_work.h"

namespace aos::train {
namespace {

// A chain's state: the serial task folds the previous stage's items into `value`, then
// releases (c + s) % 4 items (0 included) that each compute from `value`.
struct ChainState {
  std::uint64_t value = 0;
  int stage = -1;  // the stage whose serial task ran last
  std::vector<std::uint64_t> items;
  bool order_broken = false;
};

std::uint64_t mix(std::uint64_t a, std::uint64_t b) { return (a ^ (b + 0x9E3779B97F4A7C15ull)) * 0xBF58476D1CE4E5B9ull; }

std::vector<std::uint64_t> run_chains(int chains, int stages, int threads) {
  std::vector<ChainState> state(static_cast<size_t>(chains));
  StagedWork work;
  work.chains = chains;
  work.stages = stages;
  work.serial = [&](int c, int s) {
    ChainState& st = state[static_cast<size_t>(c)];
    if (st.stage != s - 1) st.order_broken = true;
    for (const std::uint64_t v : st.items) st.value = mix(st.value, v);
    st.stage = s;
    const int n = (c + s) % 4;
    st.items.assign(static_cast<size_t>(n), 0);
    return n;
  };
  work.item = [&](int c, int s, int j) {
    ChainState& st = state[static_cast<size_t>(c)];
    if (st.stage != s) st.order_broken = true;
    st.items[static_cast<size_t>(j)] = mix(st.value, static_cast<std::uint64_t>(1000 * s + j));
  };
  run_staged(work, threads);
  std::vector<std::uint64_t> out;
  for (const ChainState& st : state) {
    EXPECT_FALSE(st.order_broken);
    EXPECT_EQ(st.stage, stages - 1);
    out.push_back(st.value);
  }
  return out;
}

TEST(StagedWork, EveryChainRunsItsStagesInOrderAndTheResultIsTheSameOnAnyThreadCount) {
  // The sequential reference, computed directly.
  std::vector<std::uint64_t> expected;
  for (int c = 0; c < 3; ++c) {
    std::uint64_t value = 0;
    std::vector<std::uint64_t> items;
    for (int s = 0; s < 7; ++s) {
      for (const std::uint64_t v : items) value = mix(value, v);
      items.clear();
      for (int j = 0; j < (c + s) % 4; ++j) items.push_back(mix(value, static_cast<std::uint64_t>(1000 * s + j)));
    }
    expected.push_back(value);
  }
  for (const int threads : {1, 2, 4}) EXPECT_EQ(run_chains(3, 7, threads), expected) << threads << " threads";
}

TEST(StagedWork, NoChainsOrNoStagesRunNothing) {
  StagedWork work;
  int calls = 0;
  work.serial = [&](int, int) { return ++calls, 1; };
  work.item = [&](int, int, int) { ++calls; };
  work.chains = 0, work.stages = 3;
  run_staged(work, 2);
  work.chains = 2, work.stages = 0;
  run_staged(work, 2);
  EXPECT_EQ(calls, 0);
}

TEST(StagedWork, AChainDoesNotWaitForAnother) {
  // Chain 0's only item waits for chain 1's item: with a barrier between the chains (or
  // between their stages) it would time out.
  std::atomic<bool> other_ran{false};
  bool waited_ok = false;
  StagedWork work;
  work.chains = 2, work.stages = 2;
  work.serial = [&](int c, int s) { return s == 0 && c == 0 ? 1 : s == 1 && c == 1 ? 1 : 0; };
  work.item = [&](int c, int, int) {
    if (c == 1) {
      other_ran = true;
      return;
    }
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
    while (!other_ran && std::chrono::steady_clock::now() < deadline) std::this_thread::yield();
    waited_ok = other_ran;
  };
  run_staged(work, 2);
  EXPECT_TRUE(waited_ok);
}

TEST(StagedWork, AnItemsExceptionIsRethrownAfterTheThreadsStop) {
  StagedWork work;
  work.chains = 2, work.stages = 5;
  std::atomic<int> serial_after{0};
  std::atomic<bool> thrown{false};
  work.serial = [&](int, int) {
    if (thrown) ++serial_after;
    return 3;
  };
  work.item = [&](int c, int s, int j) {
    if (c == 1 && s == 2 && j == 1) {
      thrown = true;
      throw std::runtime_error("environment failed");
    }
  };
  for (const int threads : {1, 2}) {
    thrown = false;
    try {
      run_staged(work, threads);
      ADD_FAILURE() << "no exception on " << threads << " threads";
    } catch (const std::runtime_error& e) {
      EXPECT_STREQ(e.what(), "environment failed");
    }
  }
  // At most the task already running on the other thread when the item threw: nothing new
  // is claimed after an error.
  EXPECT_LE(serial_after.load(), 1);
}

}  // namespace
}  // namespace aos::train
