// HTD(lambda): steps computed by hand from thesis eq. 5.3 with the corrected
// plus sign (htd_lambda.h), on-policy equivalence with TD(lambda), and groups.
#include "horde/learners/htd_lambda.h"

#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <type_traits>
#include <vector>

#include "horde/learners/td_lambda.h"
#include "horde/traces/dense_trace.h"
#include "horde/traces/sparse_trace.h"
#include "learners/hand_steps.h"
#include "learners/thesis_random_steps.h"
#include "support/test_util.h"

namespace horde {
namespace {

using testing::ExpectWH;
using testing::Tolerance;

template <typename L>
class HTDLambdaTest : public ::testing::Test {};
using Variants = ::testing::Types<HTDLambda<double, SparseTrace>, HTDLambda<double, DenseTrace>,
                                  HTDLambda<float, SparseTrace>>;
TYPED_TEST_SUITE(HTDLambdaTest, Variants);

// alpha = 0.1, alpha_h = 0.2, lambda = 0.5, three features:
//   a = [1, 1, 0] (binary), b = [0, 0.5, 2] (real), c = [0, 0, 1] (binary).
// step 1: x=a x'=b g=0   g'=0.9 rho=1.5 C=1
// step 2: x=b x'=c g=0.9 g'=0.9 rho=2   C=0
// step 3: x=c x'=a g=0.9 g'=0.9 rho=0   C=0.5
// step 4: x=a x'=b g=0.9 g'=0   rho=0.5 C=0.25 Z=2   (the episode ends)
TYPED_TEST(HTDLambdaTest, FourStepsByHand) {
  const testing::HandStepProblem hp;
  TypeParam l(3, 1, hp.params, hp.trace);
  const double tol = Tolerance(l);
  const SparseVector &a = hp.a, &b = hp.b, &c = hp.c;

  // Step 1: w = h = 0, so both corrections vanish.
  const double delta1 = 1.0 + 0.9 * 0.0 - 0.0;
  const double z1[3] = {1.5 * 1.0, 1.5 * 1.0, 0.0};
  const double zb1[3] = {1.0, 1.0, 0.0};
  const double zh1 = 0.0, zbh1 = 0.0;
  const double d1[3] = {1.0 - 0.9 * 0.0, 1.0 - 0.9 * 0.5, 0.0 - 0.9 * 2.0};  // x - g' x'
  const double w1[3] = {0.1 * (delta1 * z1[0] + d1[0] * (zh1 - zbh1)),
                        0.1 * (delta1 * z1[1] + d1[1] * (zh1 - zbh1)),
                        0.1 * (delta1 * z1[2] + d1[2] * (zh1 - zbh1))};
  const double h1[3] = {0.2 * (delta1 * z1[0] - d1[0] * zbh1),
                        0.2 * (delta1 * z1[1] - d1[1] * zbh1),
                        0.2 * (delta1 * z1[2] - d1[2] * zbh1)};
  l.update(
      Transition{
          .x_t = a, .x_tp1 = b, .gamma_t = 0.0, .gamma_tp1 = 0.9, .lambda = 0.5, .rho_t = 1.5},
      1.0);
  ExpectWH(l, w1, h1, tol, 1);
  EXPECT_NEAR(l.behaviour_trace().value(0), zb1[0], 1e-12);

  // Step 2: x = b, x' = c.
  const double delta2 = 0.0 + 0.9 * w1[2] - (0.5 * w1[1] + 2.0 * w1[2]);
  const double z2[3] = {2.0 * (0.9 * 0.5 * z1[0] + 0.0), 2.0 * (0.9 * 0.5 * z1[1] + 0.5),
                        2.0 * (0.9 * 0.5 * z1[2] + 2.0)};
  const double zb2[3] = {0.9 * 0.5 * zb1[0] + 0.0, 0.9 * 0.5 * zb1[1] + 0.5,
                         0.9 * 0.5 * zb1[2] + 2.0};
  const double zh2 = z2[0] * h1[0] + z2[1] * h1[1] + z2[2] * h1[2];
  const double zbh2 = zb2[0] * h1[0] + zb2[1] * h1[1] + zb2[2] * h1[2];
  const double d2[3] = {0.0 - 0.9 * 0.0, 0.5 - 0.9 * 0.0, 2.0 - 0.9 * 1.0};
  const double w2[3] = {w1[0] + 0.1 * (delta2 * z2[0] + d2[0] * (zh2 - zbh2)),
                        w1[1] + 0.1 * (delta2 * z2[1] + d2[1] * (zh2 - zbh2)),
                        w1[2] + 0.1 * (delta2 * z2[2] + d2[2] * (zh2 - zbh2))};
  const double h2[3] = {h1[0] + 0.2 * (delta2 * z2[0] - d2[0] * zbh2),
                        h1[1] + 0.2 * (delta2 * z2[1] - d2[1] * zbh2),
                        h1[2] + 0.2 * (delta2 * z2[2] - d2[2] * zbh2)};
  l.update(
      Transition{
          .x_t = b, .x_tp1 = c, .gamma_t = 0.9, .gamma_tp1 = 0.9, .lambda = 0.5, .rho_t = 2.0},
      0.0);
  ExpectWH(l, w2, h2, tol, 2);

  // Step 3: x = c, x' = a, rho = 0: z = 0 but z_b goes on, so both weights
  // still move through the correction terms.
  const double delta3 = 0.5 + 0.9 * (w2[0] + w2[1]) - w2[2];
  const double zb3[3] = {0.9 * 0.5 * zb2[0] + 0.0, 0.9 * 0.5 * zb2[1] + 0.0,
                         0.9 * 0.5 * zb2[2] + 1.0};
  const double zh3 = 0.0;
  const double zbh3 = zb3[0] * h2[0] + zb3[1] * h2[1] + zb3[2] * h2[2];
  const double d3[3] = {0.0 - 0.9 * 1.0, 0.0 - 0.9 * 1.0, 1.0 - 0.9 * 0.0};
  const double w3[3] = {w2[0] + 0.1 * (delta3 * 0.0 + d3[0] * (zh3 - zbh3)),
                        w2[1] + 0.1 * (delta3 * 0.0 + d3[1] * (zh3 - zbh3)),
                        w2[2] + 0.1 * (delta3 * 0.0 + d3[2] * (zh3 - zbh3))};
  const double h3[3] = {h2[0] + 0.2 * (delta3 * 0.0 - d3[0] * zbh3),
                        h2[1] + 0.2 * (delta3 * 0.0 - d3[1] * zbh3),
                        h2[2] + 0.2 * (delta3 * 0.0 - d3[2] * zbh3)};
  l.update(
      Transition{
          .x_t = c, .x_tp1 = a, .gamma_t = 0.9, .gamma_tp1 = 0.9, .lambda = 0.5, .rho_t = 0.0},
      0.5);
  ExpectWH(l, w3, h3, tol, 3);

  // Step 4: x = a, x' = b, gamma' = 0 with Z = 2: delta = C + Z - w.x and x - g' x' = x.
  const double delta4 = 0.25 + (1.0 - 0.0) * 2.0 + 0.0 - (w3[0] + w3[1]);
  const double z4[3] = {0.5 * (0.9 * 0.5 * 0.0 + 1.0), 0.5 * (0.9 * 0.5 * 0.0 + 1.0), 0.0};
  const double zb4[3] = {0.9 * 0.5 * zb3[0] + 1.0, 0.9 * 0.5 * zb3[1] + 1.0, 0.9 * 0.5 * zb3[2]};
  const double zh4 = z4[0] * h3[0] + z4[1] * h3[1] + z4[2] * h3[2];
  const double zbh4 = zb4[0] * h3[0] + zb4[1] * h3[1] + zb4[2] * h3[2];
  const double w4[3] = {w3[0] + 0.1 * (delta4 * z4[0] + 1.0 * (zh4 - zbh4)),
                        w3[1] + 0.1 * (delta4 * z4[1] + 1.0 * (zh4 - zbh4)),
                        w3[2] + 0.1 * (delta4 * z4[2] + 0.0 * (zh4 - zbh4))};
  const double h4[3] = {h3[0] + 0.2 * (delta4 * z4[0] - 1.0 * zbh4),
                        h3[1] + 0.2 * (delta4 * z4[1] - 1.0 * zbh4),
                        h3[2] + 0.2 * (delta4 * z4[2] - 0.0 * zbh4)};
  l.update(
      Transition{
          .x_t = a, .x_tp1 = b, .gamma_t = 0.9, .gamma_tp1 = 0.0, .lambda = 0.5, .rho_t = 0.5},
      0.25, 2.0);
  ExpectWH(l, w4, h4, tol, 4);
}

// On-policy (rho = 1 everywhere) z = z_b, the corrections vanish and HTD(lambda)
// is TD(lambda) exactly (docs/learners.md).
TEST(HTDLambdaProperties, OnPolicyEqualsTD) {
  LearnerParams p;
  p.alpha = 0.05;
  p.alpha_h = 0.1;
  HTDLambda<double, SparseTrace> htd(6, 1, p, TraceOptions{});
  TDLambda<double, SparseTrace> td(6, 1, p, TraceOptions{});
  testing::LearnSideBySide({.on_policy = true}, 5, 400, htd, td);
  for (std::size_t i = 0; i < 6; ++i) EXPECT_EQ(htd.w()(i, 0), td.w()(i, 0)) << i;
}

// Off-policy the two differ (the previous test is not vacuous).
TEST(HTDLambdaProperties, OffPolicyDiffersFromTD) {
  LearnerParams p;
  p.alpha = 0.05;
  p.alpha_h = 0.1;
  HTDLambda<double, SparseTrace> htd(6, 1, p, TraceOptions{});
  TDLambda<double, SparseTrace> td(6, 1, p, TraceOptions{});
  testing::LearnSideBySide({.pi_hi = 0.5}, 5, 100, htd, td);
  double diff = 0.0;
  for (std::size_t i = 0; i < 6; ++i) diff += std::abs(htd.w()(i, 0) - td.w()(i, 0));
  EXPECT_GT(diff, 1e-3);
}

// A group of demons sharing both traces equals the same demons learned apart.
TEST(HTDLambdaGroup, GroupEqualsSeparateDemons) {
  LearnerParams p;
  p.alpha = 0.05;
  p.alpha_h = 0.1;
  HTDLambda<double, SparseTrace> group(6, 3, p, TraceOptions{});
  std::vector<std::unique_ptr<HTDLambda<double, SparseTrace>>> alone;
  for (int k = 0; k < 3; ++k)
    alone.push_back(std::make_unique<HTDLambda<double, SparseTrace>>(6, 1, p, TraceOptions{}));
  testing::LearnGroupAndAlone({.n_demons = 3}, 3, 200, group, alone);
  std::vector<double> hg(18), ha(6);
  group.copy_h(hg);
  for (std::size_t k = 0; k < 3; ++k) {
    alone[k]->copy_h(ha);
    for (std::size_t i = 0; i < 6; ++i) {
      EXPECT_DOUBLE_EQ(group.w()(i, k), alone[k]->w()(i, 0));
      EXPECT_DOUBLE_EQ(hg[i * 3 + k], ha[i]);
    }
  }
}

}  // namespace
}  // namespace horde
