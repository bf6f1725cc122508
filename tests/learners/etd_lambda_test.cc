// ETD(lambda): steps computed by hand from thesis eq. 5.6 (etd_lambda.h),
// and groups of demons sharing the trace and the follow-on trace.
#include "horde/learners/etd_lambda.h"

#include <gtest/gtest.h>

#include <memory>
#include <type_traits>
#include <vector>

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
class ETDLambdaTest : public ::testing::Test {};
using Variants = ::testing::Types<ETDLambda<double, SparseTrace>, ETDLambda<double, DenseTrace>,
                                  ETDLambda<float, SparseTrace>>;
TYPED_TEST_SUITE(ETDLambdaTest, Variants);

// alpha = 0.1, lambda = 0.5, three features:
//   a = [1, 1, 0] (binary), b = [0, 0.5, 2] (real), c = [0, 0, 1] (binary).
// step 1: x=a x'=b g=0   g'=0.9 rho=1.5 I=1   C=1
// step 2: x=b x'=c g=0.9 g'=0.9 rho=2   I=0.5 C=0
// step 3: x=c x'=a g=0.9 g'=0.9 rho=0   I=1   C=0.5
// step 4: x=a x'=b g=0.9 g'=0   rho=0.5 I=1   C=0.25 Z=2   (the episode ends)
// step 5: x=c x'=a g=0   g'=0.9 rho=1.5 I=1   C=1          (a new episode)
TYPED_TEST(ETDLambdaTest, FiveStepsByHand) {
  LearnerParams p;
  p.alpha = 0.1;
  TypeParam l(3, 1, p, TraceOptions{.threshold = 0.0});
  const double tol = Tolerance(l);
  const SparseVector a = Binary({0, 1}), b = Real({{1, 0.5}, {2, 2.0}}), c = Binary({2});

  // Step 1: F_{-1} = 0.
  const double F1 = 0.0 * 0.0 * 0.0 + 1.0;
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

  // Step 2: F = rho_1 gamma_2 F_1 + I_2.
  const double F2 = 1.5 * 0.9 * F1 + 0.5;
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
  const double F3 = 2.0 * 0.9 * F2 + 1.0;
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
  const double F4 = 0.0 * 0.9 * F3 + 1.0;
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

  // Step 5: gamma_t = 0 cuts z and gives F = I.
  const double F5 = 0.5 * 0.0 * F4 + 1.0;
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

// reset_traces() forgets z and F: the next step behaves like the first.
TEST(ETDLambdaProperties, ResetTracesRestartsTheFollowOnTrace) {
  LearnerParams p;
  p.alpha = 0.1;
  ETDLambda<double, SparseTrace> l(3, 1, p, TraceOptions{});
  const SparseVector a = Binary({0, 1}), b = Real({{1, 0.5}, {2, 2.0}});
  const Transition t{.x_t = a,
                     .x_tp1 = b,
                     .gamma_t = 0.9,
                     .gamma_tp1 = 0.9,
                     .lambda = 0.5,
                     .rho_t = 1.5,
                     .interest = 1.0};
  l.update(t, 0.0);
  l.update(t, 0.0);
  EXPECT_NEAR(l.followon(), 1.5 * 0.9 * 1.0 + 1.0, 1e-12);
  l.reset_traces();
  EXPECT_EQ(l.trace().size(), 0u);
  l.update(t, 0.0);
  EXPECT_NEAR(l.followon(), 0.0 + 1.0, 1e-12);  // F_{-1} = 0 again
}

// A group of demons sharing the traces equals the same demons learned apart.
TEST(ETDLambdaGroup, GroupEqualsSeparateDemons) {
  LearnerParams p;
  p.alpha = 0.02;
  ETDLambda<double, SparseTrace> group(6, 3, p, TraceOptions{});
  std::vector<std::unique_ptr<ETDLambda<double, SparseTrace>>> alone;
  for (int k = 0; k < 3; ++k)
    alone.push_back(std::make_unique<ETDLambda<double, SparseTrace>>(6, 1, p, TraceOptions{}));
  testing::LearnGroupAndAlone({.n_demons = 3, .random_interest = true}, 3, 200, group, alone);
  for (std::size_t k = 0; k < 3; ++k)
    for (std::size_t i = 0; i < 6; ++i) EXPECT_DOUBLE_EQ(group.w()(i, k), alone[k]->w()(i, 0));
}

}  // namespace
}  // namespace horde
