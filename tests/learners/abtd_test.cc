// ABTD(zeta): steps computed by hand from thesis eq. 5.8 with nu_t and psi
// as docs/learners.md gives them (abtd.h), psi at the ends of zeta's range,
// the on-policy reduction to TD(1), and groups of demons.
#include "horde/learners/abtd.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <type_traits>
#include <utility>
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
using testing::ExpectW;
using testing::Real;
using testing::Tolerance;

template <typename L>
class ABTDTest : public ::testing::Test {};
using Variants =
    ::testing::Types<ABTD<double, SparseTrace>, ABTD<double, DenseTrace>, ABTD<float, SparseTrace>>;
TYPED_TEST_SUITE(ABTDTest, Variants);

// alpha = 0.1, zeta = 0.75, psi0 = 0.5, psi_max = 2, so
//   psi = 2 * 0.75 * 0.5 + max(0, 2 * 0.75 - 1) * (2 - 2 * 0.5) = 0.75 + 0.5 = 1.25.
// Three features: a = [1, 1, 0] (binary), b = [0, 0.5, 2] (real), c = [0, 0, 1] (binary).
// step 1: x=a x'=b g=0   g'=0.9 pi=0.6  mu=0.4  rho=1.5 C=1
// step 2: x=b x'=c g=0.9 g'=0.9 pi=0.9  mu=0.45 rho=2   C=0
// step 3: x=c x'=a g=0.9 g'=0.9 pi=0    mu=0.5  rho=0   C=0.5
// step 4: x=a x'=b g=0.9 g'=0   pi=0.25 mu=0.5  rho=0.5 C=0.25 Z=2   (the episode ends)
// lambda is not used (0.5 is passed to show it).
TYPED_TEST(ABTDTest, FourStepsByHand) {
  LearnerParams p;
  p.alpha = 0.1;
  p.zeta = 0.75;
  p.psi0 = 0.5;
  p.psi_max = 2.0;
  TypeParam l(3, 1, p, TraceOptions{.threshold = 0.0});
  const double tol = Tolerance(l);
  const SparseVector a = Binary({0, 1}), b = Real({{1, 0.5}, {2, 2.0}}), c = Binary({2});
  const double psi = 2 * 0.75 * 0.5 + std::max(0.0, 2 * 0.75 - 1) * (2.0 - 2 * 0.5);
  EXPECT_NEAR(l.psi(), psi, 1e-15);

  // Step 1: gamma_t = 0 cuts the trace. nu_1 = min(1.25, 1/0.6) = 1.25 (psi binds).
  const double delta1 = 1.0 + 0.9 * 0.0 - 0.0;
  const double z1[3] = {1.0, 1.0, 0.0};
  const double w1[3] = {0.1 * 1.5 * delta1 * z1[0], 0.1 * 1.5 * delta1 * z1[1], 0.0};
  const double nu1 = 1.25;
  l.update(Transition{.x_t = a,
                      .x_tp1 = b,
                      .gamma_t = 0.0,
                      .gamma_tp1 = 0.9,
                      .lambda = 0.5,
                      .rho_t = 1.5,
                      .pi_t = 0.6,
                      .mu_t = 0.4},
           1.0);
  ExpectW(l, w1, tol, 1);

  // Step 2: z = gamma nu_1 pi_1 z + x. nu_2 = min(1.25, 1/0.9) = 1/0.9 (1/max(pi, mu) binds).
  const double delta2 = 0.0 + 0.9 * w1[2] - (0.5 * w1[1] + 2.0 * w1[2]);
  const double z2[3] = {0.9 * nu1 * 0.6 * z1[0] + 0.0, 0.9 * nu1 * 0.6 * z1[1] + 0.5,
                        0.9 * nu1 * 0.6 * z1[2] + 2.0};
  const double w2[3] = {w1[0] + 0.1 * 2.0 * delta2 * z2[0], w1[1] + 0.1 * 2.0 * delta2 * z2[1],
                        w1[2] + 0.1 * 2.0 * delta2 * z2[2]};
  const double nu2 = 1.0 / 0.9;
  l.update(Transition{.x_t = b,
                      .x_tp1 = c,
                      .gamma_t = 0.9,
                      .gamma_tp1 = 0.9,
                      .lambda = 0.5,
                      .rho_t = 2.0,
                      .pi_t = 0.9,
                      .mu_t = 0.45},
           0.0);
  ExpectW(l, w2, tol, 2);

  // Step 3: rho = 0, so w stays, but the trace decays by nu_2 pi_2 = 1 and goes on.
  const double z3[3] = {0.9 * nu2 * 0.9 * z2[0] + 0.0, 0.9 * nu2 * 0.9 * z2[1] + 0.0,
                        0.9 * nu2 * 0.9 * z2[2] + 1.0};
  const double w3[3] = {w2[0], w2[1], w2[2]};
  l.update(Transition{.x_t = c,
                      .x_tp1 = a,
                      .gamma_t = 0.9,
                      .gamma_tp1 = 0.9,
                      .lambda = 0.5,
                      .rho_t = 0.0,
                      .pi_t = 0.0,
                      .mu_t = 0.5},
           0.5);
  ExpectW(l, w3, tol, 3);
  EXPECT_NEAR(l.trace().value(2), z3[2], 1e-12);

  // Step 4: pi_3 = 0 cuts the trace (nu_3 pi_3 = 0); gamma' = 0 with Z = 2.
  const double nu3 = std::min(1.25, 1.0 / 0.5);
  const double delta4 = 0.25 + (1.0 - 0.0) * 2.0 + 0.0 - (w3[0] + w3[1]);
  const double z4[3] = {0.9 * nu3 * 0.0 * z3[0] + 1.0, 0.9 * nu3 * 0.0 * z3[1] + 1.0,
                        0.9 * nu3 * 0.0 * z3[2] + 0.0};
  const double w4[3] = {w3[0] + 0.1 * 0.5 * delta4 * z4[0], w3[1] + 0.1 * 0.5 * delta4 * z4[1],
                        w3[2] + 0.1 * 0.5 * delta4 * z4[2]};
  l.update(Transition{.x_t = a,
                      .x_tp1 = b,
                      .gamma_t = 0.9,
                      .gamma_tp1 = 0.0,
                      .lambda = 0.5,
                      .rho_t = 0.5,
                      .pi_t = 0.25,
                      .mu_t = 0.5},
           0.25, 2.0);
  ExpectW(l, w4, tol, 4);
}

// psi runs from 0 (zeta = 0) through psi0 (zeta = 1/2) to psi_max (zeta = 1).
TEST(ABTDProperties, PsiSpansItsRange) {
  LearnerParams p;
  p.psi0 = 0.5;
  p.psi_max = 3.0;
  for (const auto& [zeta, psi] : {std::pair{0.0, 0.0}, std::pair{0.25, 0.25}, std::pair{0.5, 0.5},
                                  std::pair{0.75, 0.75 + 0.5 * 2.0}, std::pair{1.0, 3.0}}) {
    p.zeta = zeta;
    ABTD<double, SparseTrace> l(2, 1, p, TraceOptions{});
    EXPECT_NEAR(l.psi(), psi, 1e-15) << "zeta = " << zeta;
  }
}

// On-policy with zeta = 1 and psi_max >= 1 / min mu: nu pi = pi / max(pi, mu) = 1,
// so the trace is gamma z + x and ABTD is TD(lambda = 1).
TEST(ABTDProperties, OnPolicyFullBootstrapEqualsTDOne) {
  LearnerParams p;
  p.alpha = 0.02;
  p.zeta = 1.0;
  p.psi0 = 1.0;
  p.psi_max = 10.0;
  ABTD<double, SparseTrace> abtd(6, 1, p, TraceOptions{});
  TDLambda<double, SparseTrace> td(6, 1, p, TraceOptions{});
  testing::RandomTrajectory traj({.on_policy = true}, 19);
  for (int step = 0; step < 400; ++step) {
    testing::RandomStep s = traj.next();
    abtd.update(s.t, s.C, s.Z);
    s.t.lambda = 1.0;
    td.update(s.t, s.C, s.Z);
  }
  for (std::size_t i = 0; i < 6; ++i)
    EXPECT_NEAR(abtd.w()(i, 0), td.w()(i, 0), 1e-10 * (1 + std::abs(td.w()(i, 0)))) << i;
}

// A group of demons sharing the trace equals the same demons learned apart.
TEST(ABTDGroup, GroupEqualsSeparateDemons) {
  LearnerParams p;
  p.alpha = 0.02;
  p.zeta = 0.6;
  p.psi0 = 1.0;
  p.psi_max = 5.0;
  ABTD<double, SparseTrace> group(6, 3, p, TraceOptions{});
  std::vector<std::unique_ptr<ABTD<double, SparseTrace>>> alone;
  for (int k = 0; k < 3; ++k)
    alone.push_back(std::make_unique<ABTD<double, SparseTrace>>(6, 1, p, TraceOptions{}));
  testing::LearnGroupAndAlone({.n_demons = 3}, 3, 200, group, alone);
  for (std::size_t k = 0; k < 3; ++k)
    for (std::size_t i = 0; i < 6; ++i) EXPECT_DOUBLE_EQ(group.w()(i, k), alone[k]->w()(i, 0));
}

}  // namespace
}  // namespace horde
