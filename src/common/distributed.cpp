#include "src/common/distributed.h"

#include <algorithm>
#include <atomic>
#include <csignal>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <stdexcept>

#include <unistd.h>

#include "src/common/byte_buffer.h"

#ifdef AOS_HAVE_MPI
// Every call goes to MPI's PMPI_ names. Ipopt links the sequential MUMPS, whose
// libmumps_common_seq and libdmumps_seq export stubs of MPI_Init, MPI_Comm_rank and
// MPI_Finalize (rank 0 of 1, no-ops); in a tool that links both, the dynamic linker may
// bind our MPI_ calls to those stubs (seen: every rank was rank 0). The PMPI_ entry points
// exist only in the real library. (A profiler that wraps MPI_ calls will not see ours.)
#include <mpi.h>
#endif

namespace aos::dist {

namespace {

int g_rank = 0, g_ranks = 1;
[[maybe_unused]] bool g_active = false;  // MPI initialised by our Session
std::atomic<std::int64_t> g_bytes_sent{0};

// A launcher sets one of these in every process it starts (Open MPI's mpirun, PMIx
// launchers such as srun --mpi=pmix, MPICH's Hydra). Without one, a tool is a single
// process and MPI is not touched: no singleton start-up, no daemon.
[[maybe_unused]] bool launched_by_mpi() {
  for (const char* name : {"OMPI_COMM_WORLD_SIZE", "PMIX_RANK", "PMI_RANK", "PMI_SIZE"}) {
    if (std::getenv(name) != nullptr) return true;
  }
  return false;
}

[[maybe_unused]] int checked_count(std::int64_t n, const char* what) {
  if (n < 0 || n > std::numeric_limits<int>::max()) {
    throw std::runtime_error(std::string("distributed: ") + what + " of " + std::to_string(n) +
                             " elements exceeds MPI's int counts");
  }
  return static_cast<int>(n);
}

// When one rank dies, the launcher ends the others (Open MPI: SIGTERM, then SIGKILL).
// Rank 0 says so on its way out, so the job's log ends with a line of ours. Only
// async-signal-safe calls here: write and _exit.
[[maybe_unused]] void on_launcher_stop(int) {
  static const char kMessage[] =
      "rank 0: stopped by the launcher (SIGTERM): another rank died or the job was cancelled; what was written is "
      "complete (every output is atomic), and a training resumes from its last checkpoint with --resume\n";
  [[maybe_unused]] const ssize_t n = ::write(2, kMessage, sizeof kMessage - 1);
  ::_exit(128 + SIGTERM);
}

#ifdef AOS_HAVE_MPI
// The offsets of ranks' byte blocks laid end to end; returns the total.
std::int64_t lay_out(const std::vector<int>& sizes, std::vector<int>& offsets) {
  std::int64_t total = 0;
  for (size_t r = 0; r < sizes.size(); ++r) {
    offsets[r] = checked_count(total, "a gather");
    total += sizes[r];
  }
  checked_count(total, "a gather");
  return total;
}

std::vector<std::string> split_up(const std::string& all, const std::vector<int>& sizes,
                                  const std::vector<int>& offsets) {
  std::vector<std::string> out(sizes.size());
  for (size_t r = 0; r < sizes.size(); ++r) {
    out[r] = all.substr(static_cast<size_t>(offsets[r]), static_cast<size_t>(sizes[r]));
  }
  return out;
}
#endif

}  // namespace

Session::Session(int* argc, char*** argv) {
#ifdef AOS_HAVE_MPI
  if (!launched_by_mpi()) return;
  int initialised = 0;
  PMPI_Initialized(&initialised);
  if (initialised) return;
  int provided = 0;
  // Only the main thread talks to MPI; worker threads compute between collectives.
  PMPI_Init_thread(argc, argv, MPI_THREAD_FUNNELED, &provided);
  PMPI_Comm_rank(MPI_COMM_WORLD, &g_rank);
  PMPI_Comm_size(MPI_COMM_WORLD, &g_ranks);
  g_active = true;
  if (g_rank == 0 && g_ranks > 1) std::signal(SIGTERM, on_launcher_stop);
#else
  (void)argc, (void)argv;
#endif
}

Session::~Session() {
#ifdef AOS_HAVE_MPI
  if (g_active) PMPI_Finalize();
  g_active = false;
#endif
}

bool built_with_mpi() {
#ifdef AOS_HAVE_MPI
  return true;
#else
  return false;
#endif
}

int rank() { return g_rank; }
int ranks() { return g_ranks; }

std::pair<int, int> block(int n, int r, int k) {
  if (k < 1 || r < 0 || r >= k || n < 0) throw std::invalid_argument("dist::block: bad rank or count");
  const int base = n / k, extra = n % k;
  const int first = r * base + std::min(r, extra);
  return {first, first + base + (r < extra ? 1 : 0)};
}

std::vector<std::string> all_gather(const std::string& mine) {
  if (g_ranks == 1) return {mine};
#ifdef AOS_HAVE_MPI
  const int size = checked_count(static_cast<std::int64_t>(mine.size()), "a gather");
  std::vector<int> sizes(static_cast<size_t>(g_ranks)), offsets(static_cast<size_t>(g_ranks));
  PMPI_Allgather(&size, 1, MPI_INT, sizes.data(), 1, MPI_INT, MPI_COMM_WORLD);
  std::string all(static_cast<size_t>(lay_out(sizes, offsets)), '\0');
  PMPI_Allgatherv(mine.data(), size, MPI_BYTE, all.data(), sizes.data(), offsets.data(), MPI_BYTE, MPI_COMM_WORLD);
  g_bytes_sent += static_cast<std::int64_t>(size) * (g_ranks - 1);
  return split_up(all, sizes, offsets);
#else
  return {mine};
#endif
}

std::vector<std::string> gather_to_root(const std::string& mine) {
  if (g_ranks == 1) return {mine};
#ifdef AOS_HAVE_MPI
  const int size = checked_count(static_cast<std::int64_t>(mine.size()), "a gather");
  std::vector<int> sizes(static_cast<size_t>(g_ranks)), offsets(static_cast<size_t>(g_ranks));
  PMPI_Gather(&size, 1, MPI_INT, sizes.data(), 1, MPI_INT, 0, MPI_COMM_WORLD);
  std::string all(static_cast<size_t>(g_rank == 0 ? lay_out(sizes, offsets) : 0), '\0');
  PMPI_Gatherv(mine.data(), size, MPI_BYTE, all.data(), sizes.data(), offsets.data(), MPI_BYTE, 0, MPI_COMM_WORLD);
  if (g_rank != 0) {
    g_bytes_sent += size;
    return {};
  }
  return split_up(all, sizes, offsets);
#else
  return {mine};
#endif
}

std::string broadcast(const std::string& bytes) {
  if (g_ranks == 1) return bytes;
#ifdef AOS_HAVE_MPI
  std::int64_t size = static_cast<std::int64_t>(bytes.size());
  PMPI_Bcast(&size, 1, MPI_INT64_T, 0, MPI_COMM_WORLD);
  std::string out = g_rank == 0 ? bytes : std::string(static_cast<size_t>(size), '\0');
  PMPI_Bcast(out.data(), checked_count(size, "a broadcast"), MPI_BYTE, 0, MPI_COMM_WORLD);
  if (g_rank == 0) g_bytes_sent += size * (g_ranks - 1);
  return out;
#else
  return bytes;
#endif
}

void barrier() {
#ifdef AOS_HAVE_MPI
  if (g_ranks > 1) PMPI_Barrier(MPI_COMM_WORLD);
#endif
}

void ordered_sum(std::span<const float* const> local, int parts, std::span<float> out) {
  const auto [first, last] = block(parts, g_rank, g_ranks);
  if (static_cast<int>(local.size()) != last - first) {
    throw std::invalid_argument("dist::ordered_sum: rank " + std::to_string(g_rank) + " holds " +
                                std::to_string(local.size()) + " parts, its block has " + std::to_string(last - first));
  }
  const std::int64_t n = static_cast<std::int64_t>(out.size());
  if (g_ranks == 1) {
    std::fill(out.begin(), out.end(), 0.0f);
    for (const float* p : local) {
      for (std::int64_t i = 0; i < n; ++i) out[static_cast<size_t>(i)] += p[i];
    }
    return;
  }
#ifdef AOS_HAVE_MPI
  // Segment q of the vector is summed on rank q: every rank sends it the slices of its
  // parts (in part order), rank q adds all parts' slices in part order, then every rank
  // gathers the summed segments. Part order is rank order because blocks are contiguous.
  const int K = g_ranks;
  std::vector<int> seg_begin(static_cast<size_t>(K) + 1);
  for (int q = 0; q < K; ++q) seg_begin[static_cast<size_t>(q)] = block(checked_count(n, "a sum"), q, K).first;
  seg_begin[static_cast<size_t>(K)] = static_cast<int>(n);
  auto seg_size = [&](int q) { return seg_begin[static_cast<size_t>(q) + 1] - seg_begin[static_cast<size_t>(q)]; };
  const int mine = last - first;
  std::vector<int> send_counts(static_cast<size_t>(K)), send_offsets(static_cast<size_t>(K));
  std::vector<int> recv_counts(static_cast<size_t>(K)), recv_offsets(static_cast<size_t>(K));
  std::int64_t send_total = 0, recv_total = 0;
  for (int q = 0; q < K; ++q) {
    const auto [qf, ql] = block(parts, q, K);
    send_counts[static_cast<size_t>(q)] = checked_count(static_cast<std::int64_t>(mine) * seg_size(q), "a sum");
    send_offsets[static_cast<size_t>(q)] = checked_count(send_total, "a sum");
    send_total += send_counts[static_cast<size_t>(q)];
    recv_counts[static_cast<size_t>(q)] = checked_count(static_cast<std::int64_t>(ql - qf) * seg_size(g_rank), "a sum");
    recv_offsets[static_cast<size_t>(q)] = checked_count(recv_total, "a sum");
    recv_total += recv_counts[static_cast<size_t>(q)];
  }
  std::vector<float> send(static_cast<size_t>(send_total)), recv(static_cast<size_t>(recv_total));
  for (int q = 0; q < K; ++q) {
    float* dst = send.data() + send_offsets[static_cast<size_t>(q)];
    for (int p = 0; p < mine; ++p) {
      std::copy_n(local[static_cast<size_t>(p)] + seg_begin[static_cast<size_t>(q)], seg_size(q), dst);
      dst += seg_size(q);
    }
  }
  PMPI_Alltoallv(send.data(), send_counts.data(), send_offsets.data(), MPI_FLOAT, recv.data(), recv_counts.data(),
                recv_offsets.data(), MPI_FLOAT, MPI_COMM_WORLD);
  const int my_size = seg_size(g_rank);
  std::vector<float> segment(static_cast<size_t>(my_size), 0.0f);
  for (int p = 0; p < parts; ++p) {  // received in rank order = part order
    const float* src = recv.data() + static_cast<std::int64_t>(p) * my_size;
    for (int i = 0; i < my_size; ++i) segment[static_cast<size_t>(i)] += src[i];
  }
  std::vector<int> sizes(static_cast<size_t>(K));
  for (int q = 0; q < K; ++q) sizes[static_cast<size_t>(q)] = seg_size(q);
  PMPI_Allgatherv(segment.data(), my_size, MPI_FLOAT, out.data(), sizes.data(), seg_begin.data(), MPI_FLOAT,
                 MPI_COMM_WORLD);
  g_bytes_sent += static_cast<std::int64_t>(sizeof(float)) *
                  (send_total - static_cast<std::int64_t>(send_counts[static_cast<size_t>(g_rank)]) +
                   static_cast<std::int64_t>(my_size) * (K - 1));
#else
  throw std::logic_error("dist::ordered_sum: more than one rank without MPI");
#endif
}

namespace {

std::string pack_items(const std::vector<std::string>& items) {
  ByteWriter w;
  w.put<std::uint64_t>(items.size());
  for (const std::string& item : items) w.put_string(item);
  return w.take();
}

std::vector<std::string> interleave(const std::vector<std::string>& packed, int n) {
  std::vector<std::vector<std::string>> by_rank(packed.size());
  for (size_t r = 0; r < packed.size(); ++r) {
    ByteReader reader(packed[r]);
    const auto count = reader.get<std::uint64_t>();
    for (std::uint64_t k = 0; k < count; ++k) by_rank[r].push_back(reader.get_string());
  }
  const int K = static_cast<int>(packed.size());
  std::vector<std::string> out(static_cast<size_t>(n));
  for (int i = 0; i < n; ++i) {
    std::vector<std::string>& share = by_rank[static_cast<size_t>(i % K)];
    const size_t k = static_cast<size_t>(i / K);
    if (k >= share.size()) {
      throw std::runtime_error("distributed: rank " + std::to_string(i % K) + " sent " + std::to_string(share.size()) +
                               " items, item " + std::to_string(i) + " of " + std::to_string(n) + " is missing");
    }
    out[static_cast<size_t>(i)] = std::move(share[k]);
  }
  return out;
}

}  // namespace

std::vector<std::string> gather_strided_to_root(const std::vector<std::string>& mine, int n) {
  const std::vector<std::string> packed = gather_to_root(pack_items(mine));
  if (g_rank != 0) return {};
  return interleave(packed, n);
}

std::vector<std::string> all_gather_strided(const std::vector<std::string>& mine, int n) {
  return interleave(all_gather(pack_items(mine)), n);
}

std::int64_t bytes_sent() { return g_bytes_sent; }

void abort_job(int code) {
#ifdef AOS_HAVE_MPI
  if (g_active && g_ranks > 1) PMPI_Abort(MPI_COMM_WORLD, code);
#else
  (void)code;
#endif
}

std::string rank_prefix() {
  if (g_ranks == 1) return "";
  return "rank " + std::to_string(g_rank) + "/" + std::to_string(g_ranks) + ": ";
}

}  // namespace aos::dist
