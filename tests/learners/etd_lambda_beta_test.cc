// ETD(lambda, beta): steps computed by hand from thesis eq. 5.7
// (etd_lambda_beta.h), its reductions to TD(lambda) (beta = 0) and to
// ETD(lambda) (beta = gamma, constant gamma), and groups of demons.
#include "horde/learners/etd_lambda_beta.h"

#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <type_traits>
#include <vector>

#include "horde/learners/etd_lambda.h"
#include "horde/learners/td_lambda.h"
#include "horde/traces/dense_trace.h"
#include "horde/traces/sparse_trace.h"
#include "learners/hand_steps.h"
#include "learners/thesis_random_steps.h"
#include "support/test_util.h"

namespace horde {
namespace {

using testing::Binary;
using testing::ExpectW;
using testing::Real;
using testing::Tolerance;

template <typename L>
class ETDLambdaBetaTest : public ::testing::Test {};
using Variants =
    ::testing::Types<ETDLambdaBeta<double, SparseTrace>, ETDLambdaBeta<double, DenseTrace>,
                     ETDLambdaBeta<float, SparseTrace>>;
TYPED_TEST_SUITE(ETDLambdaBetaTest, Variants);

// alpha = 0.1, beta = 0.6, lambda = 0.5, three features:
//   a = [1, 1, 0] (binary), b = [0, 0.5, 2] (real), c = [0, 0, 1] (binary).
// step 1: x=a x'=b g=0   g'=0.9 rho=1.5 I=1   C=1
// step 2: x=b x'=c g=0.9 g'=0.9 rho=2   I=0.5 C=0
// step 3: x=c x'=a g=0.9 g'=0.9 rho=0   I=1   C=0.5
// step 4: x=a x'=b g=0.9 g'=0   rho=0.5 I=1   C=0.25 Z=2   (the episode ends)
// step 5: x=c x'=a g=0   g'=0.9 rho=1.5 I=1   C=1          (a new episode)
TYPED_TEST(ETDLambdaBetaTest, FiveStepsByHand) {
  LearnerParams p;
  p.alpha = 0.1;
  p.beta = 0.6;
  TypeParam l(3, 1, p, TraceOptions{.threshold = 0.0});
  const double tol = Tolerance(l);
  const SparseVector a = Binary({0, 1}), b = Real({{1, 0.5}, {2, 2.0}}), c = Binary({2});

  // Step 1: gamma_t = 0, so F = I.
  const double F1 = 1.0;
  const double M1 = 0.5 * 1.0 + (1.0 - 0.5) * F1;
  const double delta1 = 1.0 + 0.9 * 0.0 - 0.0;
  const double z1[3] = {1.5 * (M1 * 1.0), 1.5 * (M1 * 1.0), 0.0};
  const double w1[3] = {0.1 * delta1 * z1[0], 0.1 * delta1 * z1[1], 0.1 * delta1 * z1[2]};
  l.update(Transition{.x_t = a,
                      .x_tp1 = b,
                      .gamma_t = 0.0,
                      .gamma_tp1 = 0.9,
                      .lambda = 0.5,
                      .rho_t = 1.5,
                      .interest = 1.0},
           1.0);
  EXPECT_NEAR(l.followon(), F1, 1e-12);
  ExpectW(l, w1, tol, 1);

  // Step 2: F = rho_1 beta F_1 + I_2 (beta, not gamma).
  const double F2 = 1.5 * 0.6 * F1 + 0.5;
  const double M2 = 0.5 * 0.5 + (1.0 - 0.5) * F2;
  const double delta2 = 0.0 + 0.9 * w1[2] - (0.5 * w1[1] + 2.0 * w1[2]);
  const double z2[3] = {2.0 * (0.9 * 0.5 * z1[0] + M2 * 0.0), 2.0 * (0.9 * 0.5 * z1[1] + M2 * 0.5),
                        2.0 * (0.9 * 0.5 * z1[2] + M2 * 2.0)};
  const double w2[3] = {w1[0] + 0.1 * delta2 * z2[0], w1[1] + 0.1 * delta2 * z2[1],
                        w1[2] + 0.1 * delta2 * z2[2]};
  l.update(Transition{.x_t = b,
                      .x_tp1 = c,
                      .gamma_t = 0.9,
                      .gamma_tp1 = 0.9,
                      .lambda = 0.5,
                      .rho_t = 2.0,
                      .interest = 0.5},
           0.0);
  EXPECT_NEAR(l.followon(), F2, 1e-12);
  ExpectW(l, w2, tol, 2);

  // Step 3: rho = 0, so z = 0 and w stays; F still accumulates.
  const double F3 = 2.0 * 0.6 * F2 + 1.0;
  const double w3[3] = {w2[0], w2[1], w2[2]};
  l.update(Transition{.x_t = c,
                      .x_tp1 = a,
                      .gamma_t = 0.9,
                      .gamma_tp1 = 0.9,
                      .lambda = 0.5,
                      .rho_t = 0.0,
                      .interest = 1.0},
           0.5);
  EXPECT_NEAR(l.followon(), F3, 1e-12);
  ExpectW(l, w3, tol, 3);

  // Step 4: rho_3 = 0 restarts F; gamma' = 0 with Z = 2: delta = C + Z - w.x.
  const double F4 = 0.0 * 0.6 * F3 + 1.0;
  const double M4 = 0.5 * 1.0 + (1.0 - 0.5) * F4;
  const double delta4 = 0.25 + (1.0 - 0.0) * 2.0 + 0.0 - (w3[0] + w3[1]);
  const double z4[3] = {0.5 * (0.9 * 0.5 * 0.0 + M4 * 1.0), 0.5 * (0.9 * 0.5 * 0.0 + M4 * 1.0),
                        0.0};
  const double w4[3] = {w3[0] + 0.1 * delta4 * z4[0], w3[1] + 0.1 * delta4 * z4[1], w3[2]};
  l.update(Transition{.x_t = a,
                      .x_tp1 = b,
                      .gamma_t = 0.9,
                      .gamma_tp1 = 0.0,
                      .lambda = 0.5,
                      .rho_t = 0.5,
                      .interest = 1.0},
           0.25, 2.0);
  EXPECT_NEAR(l.followon(), F4, 1e-12);
  ExpectW(l, w4, tol, 4);

  // Step 5: gamma_t = 0, so F = I although rho_4 beta F_4 = 0.3 is not 0.
  const double F5 = 1.0;
  const double M5 = 0.5 * 1.0 + (1.0 - 0.5) * F5;
  const double delta5 = 1.0 + 0.9 * (w4[0] + w4[1]) - w4[2];
  const double z5[3] = {0.0, 0.0, 1.5 * (0.0 + M5 * 1.0)};
  const double w5[3] = {w4[0], w4[1], w4[2] + 0.1 * delta5 * z5[2]};
  l.update(Transition{.x_t = c,
                      .x_tp1 = a,
                      .gamma_t = 0.0,
                      .gamma_tp1 = 0.9,
                      .lambda = 0.5,
                      .rho_t = 1.5,
                      .interest = 1.0},
           1.0);
  EXPECT_NEAR(l.followon(), F5, 1e-12);
  ExpectW(l, w5, tol, 5);
}

// beta = 0 and I = 1: F = M = 1, so ETD(lambda, 0) is TD(lambda) (docs/learners.md).
TEST(ETDLambdaBetaProperties, ZeroBetaEqualsTD) {
  LearnerParams p;
  p.alpha = 0.02;
  p.beta = 0.0;
  ETDLambdaBeta<double, SparseTrace> etdb(6, 1, p, TraceOptions{});
  TDLambda<double, SparseTrace> td(6, 1, p, TraceOptions{});
  testing::LearnSideBySide({}, 13, 400, etdb, td);
  for (std::size_t i = 0; i < 6; ++i)
    EXPECT_NEAR(etdb.w()(i, 0), td.w()(i, 0), 1e-12 * (1 + std::abs(td.w()(i, 0)))) << i;
}

// With a constant gamma, beta = gamma makes ETD(lambda, beta) ETD(lambda)
// (docs/learners.md); with random interest, so that F matters.
TEST(ETDLambdaBetaProperties, BetaEqualToConstantGammaEqualsETD) {
  LearnerParams p;
  p.alpha = 0.01;
  p.beta = 0.8;
  ETDLambdaBeta<double, SparseTrace> etdb(6, 1, p, TraceOptions{});
  ETDLambda<double, SparseTrace> etd(6, 1, p, TraceOptions{});
  testing::RandomTrajectory traj({.gamma_hi = 0.8, .random_interest = true, .constant_gamma = true},
                                 17);
  for (int step = 0; step < 400; ++step) {
    const testing::RandomStep& s = traj.next();
    etdb.update(s.t, s.C, s.Z);
    etd.update(s.t, s.C, s.Z);
    ASSERT_DOUBLE_EQ(etdb.followon(), etd.followon()) << step;
  }
  for (std::size_t i = 0; i < 6; ++i)
    EXPECT_NEAR(etdb.w()(i, 0), etd.w()(i, 0), 1e-12 * (1 + std::abs(etd.w()(i, 0)))) << i;
}

// A group of demons sharing the traces equals the same demons learned apart.
TEST(ETDLambdaBetaGroup, GroupEqualsSeparateDemons) {
  LearnerParams p;
  p.alpha = 0.02;
  p.beta = 0.7;
  ETDLambdaBeta<double, SparseTrace> group(6, 3, p, TraceOptions{});
  std::vector<std::unique_ptr<ETDLambdaBeta<double, SparseTrace>>> alone;
  for (int k = 0; k < 3; ++k)
    alone.push_back(std::make_unique<ETDLambdaBeta<double, SparseTrace>>(6, 1, p, TraceOptions{}));
  testing::LearnGroupAndAlone({.n_demons = 3, .random_interest = true}, 3, 200, group, alone);
  for (std::size_t k = 0; k < 3; ++k)
    for (std::size_t i = 0; i < 6; ++i) EXPECT_DOUBLE_EQ(group.w()(i, k), alone[k]->w()(i, 0));
}

}  // namespace
}  // namespace horde
