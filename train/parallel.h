#pragma once
// A deterministic parallel loop: items are claimed from an atomic counter by `threads`
// workers, results go to per-item slots, so the outcome never depends on the thread count.

#include <algorithm>
#include <atomic>
#include <chrono>
#include <exception>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace aos::train {

/// Calls work(i, worker) for i in [0, n) on `threads` threads (worker in [0, threads));
/// progress(done, n) is called from the calling thread about twice a second and at the
/// end. The first exception thrown by a work item is rethrown after all threads stop.
inline void parallel_for(int n, int threads, const std::function<void(int, int)>& work,
                         const std::function<void(int, int)>& progress = {}) {
  threads = std::max(1, std::min(threads, std::max(1, n)));
  std::atomic<int> next{0}, done{0};
  std::exception_ptr error;
  std::mutex error_mutex;
  auto worker = [&](int w) {
    for (int i; (i = next++) < n;) {
      try {
        work(i, w);
      } catch (...) {
        std::lock_guard<std::mutex> lock(error_mutex);
        if (!error) error = std::current_exception();
        next = n;
      }
      ++done;
    }
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t) pool.emplace_back(worker, t);
  if (progress) {
    std::thread main_worker(worker, 0);
    while (done < n && !error) {
      std::this_thread::sleep_for(std::chrono::milliseconds(500));
      progress(std::min<int>(done, n), n);
    }
    main_worker.join();
  } else {
    worker(0);
  }
  for (auto& t : pool) t.join();
  if (error) std::rethrow_exception(error);
  if (progress) progress(n, n);
}

}  // namespace aos::train
