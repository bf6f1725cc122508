// Bounded sparse traces: the operations and the two bounds (threshold and
// cap). What the bounds cost learners: tests/learners/bounded_trace_test.cc.
#include "horde/traces/sparse_trace.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "horde/traces/dense_trace.h"
#include "support/test_util.h"

namespace horde {
namespace {

using testing::Binary;
using testing::Real;

TEST(SparseTrace, ScaleAddDot) {
  SparseTrace z(10, TraceOptions{.threshold = 0.0});
  z.add(Binary({1, 4}), 2.0);               // z = 2 e1 + 2 e4
  z.add(Real({{4, 0.5}, {9, -1.0}}), 1.0);  // z = 2 e1 + 2.5 e4 - e9
  EXPECT_EQ(z.size(), 3u);
  EXPECT_DOUBLE_EQ(z.value(4), 2.5);
  z.scale(0.5);  // e1 1, e4 1.25, e9 -0.5
  EXPECT_DOUBLE_EQ(z.value(1), 1.0);
  EXPECT_DOUBLE_EQ(z.value(9), -0.5);
  EXPECT_DOUBLE_EQ(z.dot(Real({{1, 2.0}, {9, 2.0}, {3, 7.0}})), 2.0 - 1.0);
  z.scale(0.0);
  EXPECT_EQ(z.size(), 0u);
  EXPECT_DOUBLE_EQ(z.value(4), 0.0);
}

TEST(SparseTrace, ThresholdDropsSmallEntriesAfterDecay) {
  SparseTrace z(8, TraceOptions{.threshold = 0.1});
  z.add(Real({{0, 1.0}, {1, 0.15}, {2, -0.15}}), 1.0);
  z.scale(0.5);  // 0.5, 0.075, -0.075: the last two go
  EXPECT_EQ(z.size(), 1u);
  EXPECT_DOUBLE_EQ(z.value(0), 0.5);
  EXPECT_DOUBLE_EQ(z.value(1), 0.0);
  // A dropped index can come back.
  z.add(Binary({1}), 1.0);
  EXPECT_DOUBLE_EQ(z.value(1), 1.0);
  EXPECT_EQ(z.size(), 2u);
}

TEST(SparseTrace, CapDropsTheSmallestEntries) {
  SparseTrace z(100, TraceOptions{.threshold = 0.0, .max_entries = 3});
  z.add(Real({{10, 0.1}, {11, -0.9}, {12, 0.5}}), 1.0);
  z.add(Real({{13, 0.3}, {14, -0.05}}), 1.0);  // five entries: 0.1 and -0.05 go
  EXPECT_EQ(z.size(), 3u);
  EXPECT_DOUBLE_EQ(z.value(11), -0.9);
  EXPECT_DOUBLE_EQ(z.value(12), 0.5);
  EXPECT_DOUBLE_EQ(z.value(13), 0.3);
  EXPECT_DOUBLE_EQ(z.value(10), 0.0);
  EXPECT_DOUBLE_EQ(z.value(14), 0.0);
  EXPECT_EQ(z.evicted(), 2u);
  // Slots stay consistent after eviction.
  z.add(Binary({12}), 1.0);
  EXPECT_DOUBLE_EQ(z.value(12), 1.5);
}

TEST(SparseTrace, AssignAndEntries) {
  SparseTrace z(5, TraceOptions{});
  const SparseTrace::Entry e[] = {{3, 0.25}, {0, -2.0}};
  z.assign(e);
  EXPECT_EQ(z.size(), 2u);
  EXPECT_DOUBLE_EQ(z.value(3), 0.25);
  double sum = 0.0;
  z.for_each([&](FeatureIndex, double v) { sum += v; });
  EXPECT_DOUBLE_EQ(sum, -1.75);
}

TEST(DenseTrace, MatchesSparseWithoutBounds) {
  SparseTrace s(6, TraceOptions{.threshold = 0.0});
  DenseTrace d(6, TraceOptions{});
  std::mt19937_64 rng(3);
  std::uniform_int_distribution<FeatureIndex> pick(0, 5);
  for (int t = 0; t < 200; ++t) {
    const double f = (t % 17 == 0) ? 0.0 : 0.8;
    s.scale(f);
    d.scale(f);
    SparseVector x = Real({{pick(rng), 0.5 + t % 3}});
    s.add(x, 1.5);
    d.add(x, 1.5);
    for (FeatureIndex i = 0; i < 6; ++i) ASSERT_NEAR(s.value(i), d.value(i), 1e-12);
    EXPECT_EQ(s.size(), d.size());
  }
}

}  // namespace
}  // namespace horde
