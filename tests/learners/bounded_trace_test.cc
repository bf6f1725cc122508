// What bounding a sparse trace costs the learners: a long run showing that
// TD(lambda) and GTD(lambda) with a bounded trace keep their weights within a
// stated tolerance of the same learners with the exact dense trace.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "horde/learners/gtd_lambda.h"
#include "horde/learners/td_lambda.h"
#include "horde/traces/dense_trace.h"
#include "horde/traces/sparse_trace.h"

namespace horde {
namespace {

// Over a long off-policy run (100,000 steps, lambda = gamma = 0.95, rho in
// {0.6, 1.4}, 5 of 400 features active), TD(lambda) and GTD(lambda) with a
// bounded trace keep their weights within a stated tolerance of the same
// learners with an exact dense trace:
//  - threshold 1e-4 alone: within 0.1 % of the largest weight (measured:
//    4e-6 for TD, 2e-5 for GTD);
//  - threshold 1e-4 and a cap of 100 entries, a quarter of the exact support
//    of ~400: within 1 % (measured: 0.15 % for TD, 0.2 % for GTD).
// The dropped entries are the most decayed ones, so the error they cause per
// step is at most alpha |delta| times their sum, and it does not accumulate
// because the learners are contractive here. (GTD with a 10x larger alpha_h
// is more sensitive to a cap this tight: keep max_entries above the natural
// support, about active / (1 - gamma lambda rho) entries; docs/learners.md.)
struct BoundCase {
  double threshold;
  std::size_t max_entries;
  double tolerance;  // relative to the largest dense weight
};

class BoundedTrace : public ::testing::TestWithParam<BoundCase> {};

TEST_P(BoundedTrace, LongRunStaysCloseToDense) {
  const BoundCase bc = GetParam();
  const std::size_t n = 400;
  LearnerParams p;
  p.alpha = 0.01;
  p.alpha_h = 0.0005;
  const TraceOptions bounded{.threshold = bc.threshold, .max_entries = bc.max_entries};
  TDLambda<double, SparseTrace> td_b(n, 1, p, bounded);
  TDLambda<double, DenseTrace> td_d(n, 1, p, TraceOptions{});
  GTDLambda<double, SparseTrace> gtd_b(n, 1, p, bounded);
  GTDLambda<double, DenseTrace> gtd_d(n, 1, p, TraceOptions{});
  std::mt19937_64 rng(99);
  // A random walk over 200 "states" with 5 active features each.
  std::vector<SparseVector> xs;
  for (int s = 0; s < 200; ++s) {
    SparseVector x(5);
    for (int k = 0; k < 5; ++k) x.push_back(static_cast<FeatureIndex>((s * 2 + k * 37) % n));
    xs.push_back(x);
  }
  std::uniform_int_distribution<int> step(-3, 3);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  int s = 0;
  std::size_t max_bounded = 0;
  for (long t = 0; t < 100000; ++t) {
    const int sp = (s + step(rng) + 200) % 200;
    const double rho = u(rng) < 0.5 ? 0.6 : 1.4;
    const double c = std::sin(0.05 * sp);
    Transition tr{.x_t = xs[s],
                  .x_tp1 = xs[sp],
                  .gamma_t = t == 0 ? 0.0 : 0.95,
                  .gamma_tp1 = 0.95,
                  .lambda = 0.95,
                  .rho_t = rho};
    td_b.update(tr, c);
    td_d.update(tr, c);
    gtd_b.update(tr, c);
    gtd_d.update(tr, c);
    max_bounded = std::max(max_bounded, td_b.trace().size());
    ASSERT_LE(td_b.trace().size(), bc.max_entries);
    s = sp;
  }
  if (bc.max_entries < n) {
    EXPECT_EQ(max_bounded, bc.max_entries) << "the cap must bind for this case to mean anything";
  }
  double td_scale = 0, td_err = 0, gtd_scale = 0, gtd_err = 0;
  for (std::size_t i = 0; i < n; ++i) {
    td_scale = std::max(td_scale, std::fabs(td_d.w()(i, 0)));
    td_err = std::max(td_err, std::fabs(td_b.w()(i, 0) - td_d.w()(i, 0)));
    gtd_scale = std::max(gtd_scale, std::fabs(gtd_d.w()(i, 0)));
    gtd_err = std::max(gtd_err, std::fabs(gtd_b.w()(i, 0) - gtd_d.w()(i, 0)));
  }
  ASSERT_TRUE(std::isfinite(td_err) && std::isfinite(gtd_err));
  EXPECT_GT(td_scale, 1.0);
  EXPECT_LT(td_err, bc.tolerance * td_scale) << "TD: max |w_bounded - w_dense| = " << td_err;
  EXPECT_LT(gtd_err, bc.tolerance * gtd_scale) << "GTD: max |w_bounded - w_dense| = " << gtd_err;
  EXPECT_GT(td_err, 0.0) << "the bounded trace should differ at least a little";
}

INSTANTIATE_TEST_SUITE_P(Bounds, BoundedTrace,
                         ::testing::Values(BoundCase{1e-4, std::size_t{1} << 20, 1e-3},
                                           BoundCase{1e-4, 100, 1e-2}));

}  // namespace
}  // namespace horde
