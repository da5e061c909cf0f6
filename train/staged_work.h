#pragma once
// Chains of stages run on a few threads without a barrier between the chains.
//
// A2C's chunks each run a chain: stage s is one serial task (the batched network step),
// then a number of independent items (one environment step each); stage s + 1 starts when
// all of stage s's items are done. The chains are independent, so while one chunk waits
// for its last environment, its thread takes items of the other chunk. One task per thread
// of a parallel loop over the chunks instead waits at the end of every update for the
// slowest chunk (11 % of the wall time on 2 cores of unequal speed, docs/planner.md).
//
// The outcome does not depend on the thread count or on which thread runs a task, as long
// as each item writes only its own results and the serial task reads them: the mutex
// orders every item before the serial task that follows it.

#include <algorithm>
#include <condition_variable>
#include <exception>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace aos::train {

struct StagedWork {
  int chains = 0;  ///< independent chains
  int stages = 0;  ///< stages of each chain
  /// Runs stage s's serial task of chain c; returns how many items follow it (>= 0).
  std::function<int(int c, int s)> serial;
  /// Runs item j of stage s of chain c.
  std::function<void(int c, int s, int j)> item;
};

/// Runs every chain's stages in order on `threads` threads (the calling thread one of
/// them). The first exception of a task is rethrown after all threads stop.
inline void run_staged(const StagedWork& work, int threads) {
  struct Chain {
    int stage = 0;
    bool serial_due = true, serial_running = false;
    int items = 0, claimed = 0, done = 0;
  };
  std::vector<Chain> chains(static_cast<size_t>(std::max(0, work.chains)));
  std::mutex mutex;
  std::condition_variable changed;
  int finished = 0;
  std::exception_ptr error;
  const int n = static_cast<int>(chains.size());

  auto worker = [&] {
    std::unique_lock<std::mutex> lock(mutex);
    while (true) {
      if (error || finished == n) return;
      // A serial task first (it releases items), then an unclaimed item; of each, the chain
      // furthest behind, so that the chains finish together (the last stages of a chain
      // left alone would run on fewer threads than there are).
      int c = -1, j = -1;
      bool serial = false;
      for (int k = 0; k < n; ++k) {
        const Chain& ch = chains[static_cast<size_t>(k)];
        if (ch.serial_due && !ch.serial_running && ch.stage < work.stages &&
            (c < 0 || ch.stage < chains[static_cast<size_t>(c)].stage)) {
          c = k, serial = true;
        }
      }
      for (int k = 0; k < n && !serial; ++k) {
        const Chain& ch = chains[static_cast<size_t>(k)];
        if (!ch.serial_due && ch.claimed < ch.items && (c < 0 || ch.stage < chains[static_cast<size_t>(c)].stage)) c = k;
      }
      if (c >= 0 && !serial) j = chains[static_cast<size_t>(c)].claimed++;
      if (c < 0) {
        changed.wait(lock);
        continue;
      }
      Chain& ch = chains[static_cast<size_t>(c)];
      if (serial) ch.serial_running = true;
      const int stage = ch.stage;
      lock.unlock();
      int items = 0;
      try {
        if (serial) items = std::max(0, work.serial(c, stage));
        else work.item(c, stage, j);
      } catch (...) {
        lock.lock();
        if (!error) error = std::current_exception();
        changed.notify_all();
        return;
      }
      lock.lock();
      if (serial) {
        ch.serial_running = false, ch.serial_due = false;
        ch.items = items, ch.claimed = 0, ch.done = 0;
      } else {
        ++ch.done;
      }
      if (!ch.serial_due && ch.done == ch.items) {  // the stage is complete
        ++ch.stage;
        ch.serial_due = true;
        if (ch.stage == work.stages) ++finished;
      }
      changed.notify_all();
    }
  };
  for (Chain& ch : chains) {
    if (work.stages <= 0) ch.stage = work.stages, ++finished;
  }
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t) pool.emplace_back(worker);
  worker();
  for (auto& t : pool) t.join();
  if (error) std::rethrow_exception(error);
}

}  // namespace aos::train
