#include "train/journaled_items.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <exception>
#include <mutex>
#include <thread>

#include "src/common/byte_buffer.h"
#include "src/common/distributed.h"
#include "src/common/stop_signal.h"
#include "train/checkpoint_clock.h"

namespace aos::train {

std::vector<std::string> journaled_items(int n, int threads, ItemJournal* journal, std::uint32_t phase,
                                         const std::function<std::string(int, int)>& make,
                                         const std::function<void(int, int)>& progress) {
  std::vector<std::string> out(static_cast<size_t>(std::max(0, n)));
  std::vector<std::uint8_t> held(out.size(), 0);
  // What the journal holds of this phase, on every rank.
  if (dist::ranks() == 1) {
    for (int i = 0; i < n && journal != nullptr; ++i) {
      if (const std::string* item = journal->find(phase, static_cast<std::uint32_t>(i))) out[static_cast<size_t>(i)] = *item, held[static_cast<size_t>(i)] = 1;
    }
  } else {
    ByteWriter w;
    if (dist::is_root() && journal != nullptr) {
      for (int i = 0; i < n; ++i) {
        if (const std::string* item = journal->find(phase, static_cast<std::uint32_t>(i))) w.put(i), w.put_string(*item);
      }
    }
    const std::string known = dist::broadcast(w.take());
    ByteReader r(known);
    while (!r.done()) {
      const int i = r.get<int>();
      out[static_cast<size_t>(i)] = r.get_string(), held[static_cast<size_t>(i)] = 1;
    }
  }
  std::vector<int> todo;
  for (int i = 0; i < n; ++i) {
    if (!held[static_cast<size_t>(i)] && dist::is_mine_strided(i)) todo.push_back(i);
  }
  const int total = static_cast<int>(todo.size());
  const int already = n - static_cast<int>(std::count(held.begin(), held.end(), 0));
  std::atomic<int> next{0}, done{0};
  std::atomic<bool> stopped{false};
  std::exception_ptr error;
  std::mutex error_mutex;
  const bool journal_each = journal != nullptr && dist::ranks() == 1;
  auto worker = [&](int w) {
    while (true) {
      if (stop_requested()) {
        stopped = true;
        return;
      }
      const int k = next++;
      if (k >= total) return;
      const int i = todo[static_cast<size_t>(k)];
      try {
        out[static_cast<size_t>(i)] = make(i, w);
        if (journal_each) journal->add(phase, static_cast<std::uint32_t>(i), out[static_cast<size_t>(i)]);
      } catch (...) {
        std::lock_guard<std::mutex> lock(error_mutex);
        if (!error) error = std::current_exception();
        next = total;
      }
      ++done;
    }
  };
  const int t_count = std::max(1, std::min(threads, std::max(1, total)));
  std::vector<std::thread> pool;
  for (int t = 1; t < t_count; ++t) pool.emplace_back(worker, t);
  if (progress) {
    std::thread main_worker(worker, 0);
    while (done < total && !error && !stopped) {
      std::this_thread::sleep_for(std::chrono::milliseconds(500));
      progress(already + std::min<int>(done, total), n);
    }
    main_worker.join();
  } else {
    worker(0);
  }
  for (auto& t : pool) t.join();
  if (error) std::rethrow_exception(error);
  if (stopped) {
    throw StopRequested(stopped_message(journal != nullptr ? journal->path().string() : std::string("(none)"),
                                        "with " + std::to_string(already + done) + " of " + std::to_string(n) +
                                            " items done"));
  }
  if (progress) progress(n, n);
  if (dist::ranks() > 1) {
    // Every rank's new items (the held ones travel empty), then rank 0 journals them.
    std::vector<std::string> mine;
    for (int i = 0; i < n; ++i) {
      if (dist::is_mine_strided(i)) mine.push_back(held[static_cast<size_t>(i)] ? std::string() : out[static_cast<size_t>(i)]);
    }
    const std::vector<std::string> all = dist::all_gather_strided(mine, n);
    for (int i = 0; i < n; ++i) {
      if (held[static_cast<size_t>(i)]) continue;
      out[static_cast<size_t>(i)] = all[static_cast<size_t>(i)];
      if (journal != nullptr && dist::is_root()) journal->add(phase, static_cast<std::uint32_t>(i), out[static_cast<size_t>(i)]);
    }
  }
  return out;
}

}  // namespace aos::train
