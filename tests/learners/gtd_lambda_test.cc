// GTD(lambda): steps computed by hand from docs/learners.md (gtd_lambda.h),
// the reduction to TD(lambda) without second weights, groups of demons, and
// the divergence bound over h.
#include "horde/learners/gtd_lambda.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <memory>
#include <vector>

#include "horde/learners/td_lambda.h"
#include "horde/traces/dense_trace.h"
#include "horde/traces/sparse_trace.h"
#include "learners/hand_steps.h"
#include "learners/thesis_random_steps.h"
#include "support/test_util.h"

namespace horde {
namespace {

using testing::Binary;
using testing::ExpectWH;
using testing::Tolerance;

template <typename L>
class GTDLambdaTest : public ::testing::Test {};
using Variants = ::testing::Types<GTDLambda<double, SparseTrace>, GTDLambda<double, DenseTrace>,
                                  GTDLambda<float, SparseTrace>, GTDLambda<float, DenseTrace>>;
TYPED_TEST_SUITE(GTDLambdaTest, Variants);

// HandStepProblem's features a, b, c with lambda = 0.5 and a state-dependent
// gamma: gamma(b) = 0.9, gamma(c) = 0.6, gamma(a) = 0.8 (0 where an episode
// starts or ends), off-policy on every step.
// step 1: x=a x'=b g=0   g'=0.9 rho=1.5  C=1
// step 2: x=b x'=c g=0.9 g'=0.6 rho=2    C=0
// step 3: x=c x'=a g=0.6 g'=0.8 rho=0.5  C=0.5
// step 4: x=a x'=b g=0.8 g'=0   rho=1.25 C=0.25 Z=2   (the episode ends)
//
//   delta = C + (1 - g') Z + g' w.x' - w.x
//   z  = rho (g lam z + x)
//   w += alpha   (delta z - g' (1 - lam) (z.h) x')
//   h += alpha_h (delta z - (h.x) x)            (both with the old h)
TYPED_TEST(GTDLambdaTest, FourStepsByHand) {
  const testing::HandStepProblem hp;
  TypeParam l(3, 1, hp.params, hp.trace);
  const double tol = Tolerance(l);
  const SparseVector &a = hp.a, &b = hp.b, &c = hp.c;

  // Step 1: w = h = 0, so delta = C and both corrections vanish.
  const double delta1 = 1.0 + 0.9 * 0.0 - 0.0;
  const double z1[3] = {1.5 * 1.0, 1.5 * 1.0, 0.0};
  const double w1[3] = {0.1 * delta1 * z1[0], 0.1 * delta1 * z1[1], 0.0};
  const double h1[3] = {0.2 * delta1 * z1[0], 0.2 * delta1 * z1[1], 0.0};
  l.update(
      Transition{
          .x_t = a, .x_tp1 = b, .gamma_t = 0.0, .gamma_tp1 = 0.9, .lambda = 0.5, .rho_t = 1.5},
      1.0);
  ExpectWH(l, w1, h1, tol, 1);

  // Step 2: x = b, x' = c = [0, 0, 1].
  const double delta2 = 0.0 + 0.6 * w1[2] - (0.5 * w1[1] + 2.0 * w1[2]);
  const double z2[3] = {2.0 * (0.9 * 0.5 * z1[0] + 0.0), 2.0 * (0.9 * 0.5 * z1[1] + 0.5),
                        2.0 * (0.9 * 0.5 * z1[2] + 2.0)};
  const double zh2 = z2[0] * h1[0] + z2[1] * h1[1] + z2[2] * h1[2];
  const double hx2 = 0.5 * h1[1] + 2.0 * h1[2];
  const double w2[3] = {w1[0] + 0.1 * delta2 * z2[0], w1[1] + 0.1 * delta2 * z2[1],
                        w1[2] + 0.1 * (delta2 * z2[2] - 0.6 * 0.5 * zh2 * 1.0)};
  const double h2[3] = {h1[0] + 0.2 * delta2 * z2[0], h1[1] + 0.2 * (delta2 * z2[1] - hx2 * 0.5),
                        h1[2] + 0.2 * (delta2 * z2[2] - hx2 * 2.0)};
  l.update(
      Transition{
          .x_t = b, .x_tp1 = c, .gamma_t = 0.9, .gamma_tp1 = 0.6, .lambda = 0.5, .rho_t = 2.0},
      0.0);
  ExpectWH(l, w2, h2, tol, 2);

  // Step 3: x = c, x' = a = [1, 1, 0].
  const double delta3 = 0.5 + 0.8 * (w2[0] + w2[1]) - w2[2];
  const double z3[3] = {0.5 * (0.6 * 0.5 * z2[0]), 0.5 * (0.6 * 0.5 * z2[1]),
                        0.5 * (0.6 * 0.5 * z2[2] + 1.0)};
  const double zh3 = z3[0] * h2[0] + z3[1] * h2[1] + z3[2] * h2[2];
  const double hx3 = h2[2];
  const double w3[3] = {w2[0] + 0.1 * (delta3 * z3[0] - 0.8 * 0.5 * zh3 * 1.0),
                        w2[1] + 0.1 * (delta3 * z3[1] - 0.8 * 0.5 * zh3 * 1.0),
                        w2[2] + 0.1 * delta3 * z3[2]};
  const double h3[3] = {h2[0] + 0.2 * delta3 * z3[0], h2[1] + 0.2 * delta3 * z3[1],
                        h2[2] + 0.2 * (delta3 * z3[2] - hx3 * 1.0)};
  l.update(
      Transition{
          .x_t = c, .x_tp1 = a, .gamma_t = 0.6, .gamma_tp1 = 0.8, .lambda = 0.5, .rho_t = 0.5},
      0.5);
  ExpectWH(l, w3, h3, tol, 3);

  // Step 4: x = a, x' = b, g' = 0 with Z = 2: delta = C + Z - w.x, and the
  // correction of w (a multiple of g') vanishes.
  const double delta4 = 0.25 + (1.0 - 0.0) * 2.0 + 0.0 - (w3[0] + w3[1]);
  const double z4[3] = {1.25 * (0.8 * 0.5 * z3[0] + 1.0), 1.25 * (0.8 * 0.5 * z3[1] + 1.0),
                        1.25 * (0.8 * 0.5 * z3[2])};
  const double hx4 = h3[0] + h3[1];
  const double w4[3] = {w3[0] + 0.1 * delta4 * z4[0], w3[1] + 0.1 * delta4 * z4[1],
                        w3[2] + 0.1 * delta4 * z4[2]};
  const double h4[3] = {h3[0] + 0.2 * (delta4 * z4[0] - hx4), h3[1] + 0.2 * (delta4 * z4[1] - hx4),
                        h3[2] + 0.2 * delta4 * z4[2]};
  l.update(
      Transition{
          .x_t = a, .x_tp1 = b, .gamma_t = 0.8, .gamma_tp1 = 0.0, .lambda = 0.5, .rho_t = 1.25},
      0.25, 2.0);
  ExpectWH(l, w4, h4, tol, 4);
}

// The GTD family's reduction (docs/learners.md): with alpha_h = 0, h stays 0,
// the correction vanishes and GTD(lambda) is TD(lambda) bit for bit, off-policy
// too.
template <typename Real, typename Trace>
void ExpectZeroSecondStepSizeIsTD() {
  LearnerParams p;
  p.alpha = 0.05;
  p.alpha_h = 0.0;
  GTDLambda<Real, Trace> gtd(6, 1, p, TraceOptions{});
  TDLambda<Real, Trace> td(6, 1, p, TraceOptions{});
  testing::LearnSideBySide({}, 11, 400, gtd, td);
  std::vector<double> h(6, 1.0);
  gtd.copy_h(h);
  for (std::size_t i = 0; i < 6; ++i) {
    EXPECT_EQ(gtd.w()(i, 0), td.w()(i, 0)) << i;
    EXPECT_EQ(h[i], 0.0) << i;
  }
}

TEST(GTDLambdaProperties, ZeroSecondStepSizeEqualsTD) {
  ExpectZeroSecondStepSizeIsTD<double, SparseTrace>();
  ExpectZeroSecondStepSizeIsTD<double, DenseTrace>();
  ExpectZeroSecondStepSizeIsTD<float, SparseTrace>();
  ExpectZeroSecondStepSizeIsTD<float, DenseTrace>();
}

// A group of K demons sharing one trace equals the same K demons learned
// apart, w and h, bit for bit.
TEST(GTDLambdaGroup, GroupEqualsSeparateDemons) {
  constexpr std::size_t kDemons = 4;
  LearnerParams p;
  p.alpha = 0.05;
  p.alpha_h = 0.1;
  GTDLambda<double, SparseTrace> group(6, kDemons, p, TraceOptions{});
  std::vector<std::unique_ptr<GTDLambda<double, SparseTrace>>> alone;
  for (std::size_t k = 0; k < kDemons; ++k)
    alone.push_back(std::make_unique<GTDLambda<double, SparseTrace>>(6, 1, p, TraceOptions{}));
  testing::LearnGroupAndAlone({.n_demons = kDemons}, 5, 300, group, alone);
  std::vector<double> hg(6 * kDemons), ha(6);
  group.copy_h(hg);
  for (std::size_t k = 0; k < kDemons; ++k) {
    alone[k]->copy_h(ha);
    for (std::size_t i = 0; i < 6; ++i) {
      EXPECT_EQ(group.w()(i, k), alone[k]->w()(i, 0)) << "w(" << i << ", " << k << ")";
      EXPECT_EQ(hg[i * kDemons + k], ha[i]) << "h(" << i << ", " << k << ")";
      EXPECT_NE(ha[i], 0.0) << "h(" << i << ", " << k << ") learned";
    }
  }
}

// max_abs_touched covers h over every row an update reaches (x_t, x_tp1 and
// the trace) and nothing else; a NaN counts as infinite.
TYPED_TEST(GTDLambdaTest, MaxAbsTouchedCoversH) {
  LearnerParams p;
  p.alpha = 0.1;
  p.alpha_h = 0.1;
  TypeParam l(6, 1, p, TraceOptions{.threshold = 0.0});
  const SparseVector f3 = Binary({3}), f01 = Binary({0, 1}), f2 = Binary({2});
  l.update(
      Transition{
          .x_t = f3, .x_tp1 = f01, .gamma_t = 0.0, .gamma_tp1 = 0.9, .lambda = 0.5, .rho_t = 1.0},
      0.5);
  // The trace now holds feature 3; after this step also 0 and 1.
  const Transition t{
      .x_t = f01, .x_tp1 = f2, .gamma_t = 0.9, .gamma_tp1 = 0.9, .lambda = 0.5, .rho_t = 1.0};
  l.update(t, 0.5);
  for (std::size_t i = 0; i < 6; ++i) ASSERT_LT(std::fabs(l.w()(i, 0)), 1.0) << i;
  // Row 4 is reached by nothing; row 5 is far larger but never reached either.
  std::vector<double> h = {0.0, -3.0, 0.0, 0.0, 50.0, 100.0};
  l.set_h(h);
  EXPECT_EQ(l.max_abs_touched(t), 3.0) << "x_t";
  h[3] = 4.0;
  l.set_h(h);
  EXPECT_EQ(l.max_abs_touched(t), 4.0) << "the trace";
  h[2] = -5.0;
  l.set_h(h);
  EXPECT_EQ(l.max_abs_touched(t), 5.0) << "x_tp1";
  h[0] = std::numeric_limits<double>::quiet_NaN();
  l.set_h(h);
  EXPECT_EQ(l.max_abs_touched(t), INFINITY) << "NaN";
}

}  // namespace
}  // namespace horde
