// Run under `mpirun -np K` by tests/mpi_cli_test.cpp: checks the collectives of
// src/common/distributed.h on K real ranks against what one process computes, bit for bit.
// Prints "mpi_probe: ok K ranks, B bytes sent" on rank 0 and exits 0, or names the first
// difference and exits 1.
//
// `mpi_probe --bench FLOATS PARTS REPEATS` instead times dist::ordered_sum of PARTS parts
// of FLOATS floats (the A2C update's all-reduce: parameters x chunks) and prints the
// median time and the bytes each rank sent per sum (docs/scaling.md).
#include <cmath>
#include <cstdio>
#include <algorithm>
#include <chrono>
#include <cstring>
#include <random>
#include <string>
#include <vector>

#include "src/common/distributed.h"

namespace {

// Part p of the test vectors (every rank can make every part).
std::vector<float> part(int p, int n) {
  std::mt19937 rng(static_cast<unsigned>(1000 + p));
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  std::vector<float> v(static_cast<size_t>(n));
  for (float& x : v) x = u(rng) * std::pow(10.0f, static_cast<float>(p % 5));  // mixed magnitudes: order matters
  return v;
}

// Item i of the gathers: lengths from 0 to ~30 KB (large messages go by rendezvous).
std::string item(int i) { return std::string(static_cast<size_t>((i % 4) * 10007), static_cast<char>('a' + i)); }

int fail(const std::string& what) {
  std::fprintf(stderr, "mpi_probe: %s%s\n", aos::dist::rank_prefix().c_str(), what.c_str());
  return 1;
}

}  // namespace

int bench(int floats, int parts, int repeats) {
  const auto [first, last] = aos::dist::my_block(parts);
  std::vector<std::vector<float>> mine;
  for (int p = first; p < last; ++p) mine.push_back(part(p, floats));
  std::vector<const float*> pointers;
  for (const auto& m : mine) pointers.push_back(m.data());
  std::vector<float> out(static_cast<size_t>(floats));
  std::vector<double> ms;
  aos::dist::ordered_sum(pointers, parts, out);  // warm-up
  const std::int64_t sent_before = aos::dist::bytes_sent();
  for (int r = 0; r < repeats; ++r) {
    aos::dist::barrier();
    const auto t0 = std::chrono::steady_clock::now();
    aos::dist::ordered_sum(pointers, parts, out);
    ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
  }
  std::sort(ms.begin(), ms.end());
  if (aos::dist::is_root()) {
    std::printf("mpi_probe --bench: %d ranks, %d parts of %d floats: median %.2f ms (min %.2f, max %.2f), "
                "%.2f MB sent per rank per sum\n",
                aos::dist::ranks(), parts, floats, ms[ms.size() / 2], ms.front(), ms.back(),
                static_cast<double>(aos::dist::bytes_sent() - sent_before) / repeats / 1e6);
  }
  return 0;
}

int main(int argc, char** argv) {
  aos::dist::Session session(&argc, &argv);
  if (argc == 5 && std::string(argv[1]) == "--bench") {
    return bench(std::stoi(argv[2]), std::stoi(argv[3]), std::stoi(argv[4]));
  }
  const int K = aos::dist::ranks();
  int errors = 0;
  // Sums of several part counts and lengths, including fewer elements than ranks.
  for (const auto& [parts, n] : std::vector<std::pair<int, int>>{{7, 1001}, {4, 3}, {9, 1}, {8, 100000}}) {
    if (parts < K) continue;
    const auto [first, last] = aos::dist::my_block(parts);
    std::vector<std::vector<float>> mine;
    for (int p = first; p < last; ++p) mine.push_back(part(p, n));
    std::vector<const float*> pointers;
    for (const auto& m : mine) pointers.push_back(m.data());
    std::vector<float> out(static_cast<size_t>(n), 123.0f);
    aos::dist::ordered_sum(pointers, parts, out);
    std::vector<float> expected(static_cast<size_t>(n), 0.0f);
    for (int p = 0; p < parts; ++p) {
      const std::vector<float> v = part(p, n);
      for (int i = 0; i < n; ++i) expected[static_cast<size_t>(i)] += v[static_cast<size_t>(i)];
    }
    if (std::memcmp(out.data(), expected.data(), out.size() * sizeof(float)) != 0) {
      errors += fail("ordered_sum of " + std::to_string(parts) + " parts of " + std::to_string(n) +
                     " floats differs from the sequential sum");
    }
  }
  // Strided gathers in global order, with items of different lengths (some empty).
  const int n = 11;
  std::vector<std::string> items;
  for (int i = 0; i < n; ++i) {
    if (aos::dist::is_mine_strided(i)) items.push_back(item(i));
  }
  const auto all = aos::dist::all_gather_strided(items, n);
  const auto at_root = aos::dist::gather_strided_to_root(items, n);
  for (int i = 0; i < n; ++i) {
    if (all.at(static_cast<size_t>(i)) != item(i)) {
      errors += fail("all_gather_strided: item " + std::to_string(i) + " out of place");
    }
  }
  if (aos::dist::is_root() ? at_root != all : !at_root.empty()) errors += fail("gather_strided_to_root");
  const std::string b = aos::dist::broadcast(aos::dist::is_root() ? std::string("from rank 0") : std::string("x"));
  if (b != "from rank 0") errors += fail("broadcast gave '" + b + "'");
  aos::dist::barrier();
  if (errors > 0) return 1;
  if (aos::dist::is_root()) {
    std::printf("mpi_probe: ok %d ranks, %lld bytes sent by rank 0 (MPI %s)\n", K,
                static_cast<long long>(aos::dist::bytes_sent()), aos::dist::built_with_mpi() ? "built" : "not built");
  }
  return 0;
}
