#pragma once
// The processes of one job under `mpirun` (docs/scaling.md). A build without MPI, or a
// tool started without a launcher, is one process (rank 0 of 1) and every call below is
// a local operation, so the callers have one code path.
//
// Everything here is deterministic: gathers keep rank order, and `ordered_sum` adds the
// parts in part order whatever the number of ranks, so a job's bytes never depend on how
// many processes ran it. mpi.h stays inside distributed.cpp.

#include <cstdint>
#include <span>
#include <string>
#include <utility>
#include <vector>

namespace aos::dist {

/// Initialises MPI for the job (once, in main) and finalises it on destruction. Without
/// MPI in the build, or without a launcher, it does nothing beyond one process.
class Session {
 public:
  Session(int* argc, char*** argv);
  ~Session();
  Session(const Session&) = delete;
  Session& operator=(const Session&) = delete;
};

/// True when this build has MPI (AOS_MPI at configure time).
bool built_with_mpi();
int rank();
int ranks();
inline bool is_root() { return rank() == 0; }

/// Items [first, second) of `rank` when `n` items are cut into `ranks` contiguous blocks
/// (the first n % ranks blocks one item longer).
std::pair<int, int> block(int n, int rank, int ranks);
/// This process's block.
inline std::pair<int, int> my_block(int n) { return block(n, rank(), ranks()); }

/// Whether item i of n belongs to this process when items are dealt out in turn (item i
/// to rank i % ranks): the share for work whose cost varies along the list.
inline bool is_mine_strided(int i) { return i % ranks() == rank(); }
/// Rank 0 receives every rank's strided share (each in its own order) and returns all n
/// items in their global order; empty on the other ranks.
std::vector<std::string> gather_strided_to_root(const std::vector<std::string>& mine, int n);
/// The same on every rank.
std::vector<std::string> all_gather_strided(const std::vector<std::string>& mine, int n);

/// Every rank's `mine`, in rank order, on every rank.
std::vector<std::string> all_gather(const std::string& mine);
/// Every rank's `mine`, in rank order, on rank 0; empty on the other ranks.
std::vector<std::string> gather_to_root(const std::string& mine);
/// Rank 0's `bytes` on every rank.
std::string broadcast(const std::string& bytes);
void barrier();

/// out = 0 + p_0 + p_1 + ... + p_{parts-1}, element by element in part order, on every
/// rank. Rank r holds the parts of its block (block(parts, r, ranks)) in `local`, each of
/// out.size() floats. The bytes are those of one process adding all parts in order, for
/// any number of ranks: each rank receives every part's slice of a segment, sums it in
/// part order, and the segments are gathered (docs/scaling.md, "The all-reduce").
void ordered_sum(std::span<const float* const> local, int parts, std::span<float> out);

/// The bytes this process sent in collectives since it started (docs/scaling.md).
std::int64_t bytes_sent();

/// Ends the whole job: with more than one rank, MPI_Abort with `code` (the launcher stops
/// every process); with one, nothing (the caller returns `code`).
void abort_job(int code);

/// "" with one rank, else "rank R/K: " (for messages that may come from any rank).
std::string rank_prefix();

}  // namespace aos::dist
