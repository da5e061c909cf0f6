// The single-process side of src/common/distributed.h and the byte encoding the ranks
// exchange (tests/mpi_cli_test.cpp and tests/mpi_probe.cpp run them on several ranks).
#include <cmath>
#include <limits>
#include <random>

#include <gtest/gtest.h>

#include "src/common/byte_buffer.h"
#include "src/common/distributed.h"

namespace aos {
namespace {

TEST(Distributed, BlocksCoverEveryItemOnceInOrder) {
  for (int n : {0, 1, 5, 12, 13}) {
    for (int k : {1, 2, 3, 4, 7}) {
      int next = 0;
      for (int r = 0; r < k; ++r) {
        const auto [first, last] = dist::block(n, r, k);
        EXPECT_EQ(first, next) << n << " " << k << " " << r;
        EXPECT_GE(last - first, n / k);
        EXPECT_LE(last - first, n / k + 1);
        next = last;
      }
      EXPECT_EQ(next, n);
    }
  }
  EXPECT_THROW(dist::block(4, 2, 2), std::invalid_argument);
  EXPECT_THROW(dist::block(4, 0, 0), std::invalid_argument);
}

TEST(Distributed, OneProcessIsRankZeroOfOne) {
  EXPECT_EQ(dist::rank(), 0);
  EXPECT_EQ(dist::ranks(), 1);
  EXPECT_TRUE(dist::is_root());
  EXPECT_EQ(dist::rank_prefix(), "");
  EXPECT_EQ(dist::all_gather("abc"), std::vector<std::string>{"abc"});
  EXPECT_EQ(dist::broadcast("xyz"), "xyz");
  const std::vector<std::string> items{"a", "", "ccc"};
  EXPECT_EQ(dist::gather_strided_to_root(items, 3), items);
  EXPECT_THROW(dist::gather_strided_to_root(items, 4), std::runtime_error);  // an item is missing
}

// The sum starts from +0 and adds the parts in order: -0 + -0 gives +0, and the float
// rounding is that of the sequential loop, not of a tree.
TEST(Distributed, OrderedSumIsTheSequentialSumFromZero) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> u(-1e3f, 1e3f);
  const int parts = 5, n = 257;
  std::vector<std::vector<float>> data(parts, std::vector<float>(n));
  for (auto& p : data) {
    for (float& x : p) x = u(rng);
  }
  for (auto& p : data) p[0] = -0.0f;
  std::vector<const float*> pointers;
  for (const auto& p : data) pointers.push_back(p.data());
  std::vector<float> out(n, 99.0f);
  dist::ordered_sum(pointers, parts, out);
  for (int i = 0; i < n; ++i) {
    float expected = 0.0f;
    for (int p = 0; p < parts; ++p) expected += data[p][i];
    EXPECT_EQ(std::memcmp(&expected, &out[i], sizeof(float)), 0) << i;
  }
  EXPECT_FALSE(std::signbit(out[0]));
  // One process holds every part: fewer is a caller's error.
  pointers.pop_back();
  EXPECT_THROW(dist::ordered_sum(pointers, parts, out), std::invalid_argument);
}

TEST(ByteBuffer, RoundTripsValuesVectorsStringsAndPlainStructs) {
  struct Plain {
    double a;
    int b;
  };
  ByteWriter w;
  w.put(42), w.put(2.5), w.put_vector(std::vector<float>{1.0f, -2.0f}), w.put_string("room 7");
  w.put_vector(std::vector<int>{}), w.put_plain(Plain{3.25, -9});
  const std::string bytes = w.take();
  ByteReader r(bytes);
  EXPECT_EQ(r.get<int>(), 42);
  EXPECT_EQ(r.get<double>(), 2.5);
  EXPECT_EQ(r.get_vector<float>(), (std::vector<float>{1.0f, -2.0f}));
  EXPECT_EQ(r.get_string(), "room 7");
  EXPECT_TRUE(r.get_vector<int>().empty());
  Plain p{};
  r.get_plain(p);
  EXPECT_EQ(p.a, 3.25);
  EXPECT_EQ(p.b, -9);
  EXPECT_TRUE(r.done());
  EXPECT_THROW(r.get<int>(), std::runtime_error);
}

TEST(ByteBuffer, ATruncatedOrCorruptBufferIsAnErrorNotARead) {
  ByteWriter w;
  w.put_vector(std::vector<double>{1, 2, 3});
  const std::string whole = w.take();
  const std::string cut = whole.substr(0, whole.size() - 1);
  ByteReader r(cut);
  EXPECT_THROW(r.get_vector<double>(), std::runtime_error);
  std::string huge(8, '\xff');  // a length of 2^64 - 1
  ByteReader h(huge);
  EXPECT_THROW(h.get_vector<double>(), std::runtime_error);
  EXPECT_THROW(h.get_string(), std::runtime_error);
}

}  // namespace
}  // namespace aos
