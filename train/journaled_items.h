#pragma once
// A long parallel phase whose items survive a kill (docs/reliability.md, "Checkpoints"):
// each item's bytes go to an ItemJournal as soon as it is done, and a resumed run makes
// only the items the journal lacks. Each item must be a pure function of its index, so
// the result never depends on which items came from the journal, on the thread count or
// on the number of ranks.

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "src/common/item_journal.h"

namespace aos::train {

/// make(i, worker) for the items i < n (worker in [0, threads)), on `threads` threads and,
/// under mpirun, dealt out to the ranks in turn; returns every item's bytes in item order
/// on every rank.
/// - journal (rank 0's; nullptr: none): items of `phase` it holds are not made again, the
///   others are added as they are done (under mpirun: when the phase's gather is done).
/// - A stop request (SIGTERM) lets the items in progress finish and be journaled, then
///   throws StopRequested naming the journal.
/// - progress(done, n) about twice a second from the calling thread.
std::vector<std::string> journaled_items(int n, int threads, ItemJournal* journal, std::uint32_t phase,
                                         const std::function<std::string(int item, int worker)>& make,
                                         const std::function<void(int done, int total)>& progress = {});

}  // namespace aos::train
