// GTD2(lambda): steps computed by hand from thesis eq. 5.2 (gtd2_lambda.h),
// the degenerate case without second weights, and groups of demons.
#include "horde/learners/gtd2_lambda.h"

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

using testing::ExpectWH;
using testing::Tolerance;

template <typename L>
class GTD2LambdaTest : public ::testing::Test {};
using Variants = ::testing::Types<GTD2Lambda<double, SparseTrace>, GTD2Lambda<double, DenseTrace>,
                                  GTD2Lambda<float, SparseTrace>>;
TYPED_TEST_SUITE(GTD2LambdaTest, Variants);

// alpha = 0.1, alpha_h = 0.2, lambda = 0.5, three features:
//   a = [1, 1, 0] (binary), b = [0, 0.5, 2] (real), c = [0, 0, 1] (binary).
// step 1: x=a x'=b g=0   g'=0.9 rho=1.5 C=1
// step 2: x=b x'=c g=0.9 g'=0.9 rho=2   C=0
// step 3: x=c x'=a g=0.9 g'=0.9 rho=0   C=0.5
// step 4: x=a x'=b g=0.9 g'=0   rho=0.5 C=0.25 Z=2   (the episode ends)
TYPED_TEST(GTD2LambdaTest, FourStepsByHand) {
  const testing::HandStepProblem hp;
  TypeParam l(3, 1, hp.params, hp.trace);
  const double tol = Tolerance(l);
  const SparseVector &a = hp.a, &b = hp.b, &c = hp.c;

  // Step 1: w = h = 0.
  const double delta1 = 1.0 + 0.9 * 0.0 - 0.0;
  const double z1[3] = {1.5 * 1.0, 1.5 * 1.0, 0.0};
  const double hx1 = 0.0, zh1 = 0.0;
  // w += alpha ((h.x) x - gamma' (1 - lambda) (z.h) x'), x = a = [1, 1, 0], x' = b = [0, 0.5, 2]
  const double w1[3] = {0.0 + 0.1 * (hx1 * 1.0), 0.0 + 0.1 * (hx1 * 1.0 - 0.9 * 0.5 * zh1 * 0.5),
                        0.0 + 0.1 * (0.0 - 0.9 * 0.5 * zh1 * 2.0)};
  const double h1[3] = {0.0 + 0.2 * (delta1 * z1[0] - hx1 * 1.0),
                        0.0 + 0.2 * (delta1 * z1[1] - hx1 * 1.0), 0.0};
  l.update(
      Transition{
          .x_t = a, .x_tp1 = b, .gamma_t = 0.0, .gamma_tp1 = 0.9, .lambda = 0.5, .rho_t = 1.5},
      1.0);
  ExpectWH(l, w1, h1, tol, 1);

  // Step 2: x = b, x' = c.
  const double delta2 = 0.0 + 0.9 * w1[2] - (0.5 * w1[1] + 2.0 * w1[2]);
  const double z2[3] = {2.0 * (0.9 * 0.5 * z1[0] + 0.0), 2.0 * (0.9 * 0.5 * z1[1] + 0.5),
                        2.0 * (0.9 * 0.5 * z1[2] + 2.0)};
  const double hx2 = 0.5 * h1[1] + 2.0 * h1[2];
  const double zh2 = z2[0] * h1[0] + z2[1] * h1[1] + z2[2] * h1[2];
  // w += alpha ((h.x) x - gamma' (1 - lambda) (z.h) x'), x' = c = [0, 0, 1]
  const double w2[3] = {w1[0], w1[1] + 0.1 * (hx2 * 0.5),
                        w1[2] + 0.1 * (hx2 * 2.0 - 0.9 * 0.5 * zh2 * 1.0)};
  const double h2[3] = {h1[0] + 0.2 * (delta2 * z2[0]), h1[1] + 0.2 * (delta2 * z2[1] - hx2 * 0.5),
                        h1[2] + 0.2 * (delta2 * z2[2] - hx2 * 2.0)};
  l.update(
      Transition{
          .x_t = b, .x_tp1 = c, .gamma_t = 0.9, .gamma_tp1 = 0.9, .lambda = 0.5, .rho_t = 2.0},
      0.0);
  ExpectWH(l, w2, h2, tol, 2);

  // Step 3: x = c, x' = a, rho = 0, so z = 0 and only the (h.x) x terms move.
  const double delta3 = 0.5 + 0.9 * (w2[0] + w2[1]) - w2[2];
  const double hx3 = h2[2];
  const double zh3 = 0.0;
  const double w3[3] = {w2[0] - 0.1 * 0.9 * 0.5 * zh3, w2[1] - 0.1 * 0.9 * 0.5 * zh3,
                        w2[2] + 0.1 * (hx3 * 1.0)};
  const double h3[3] = {h2[0] + 0.2 * delta3 * 0.0, h2[1] + 0.2 * delta3 * 0.0,
                        h2[2] + 0.2 * (delta3 * 0.0 - hx3 * 1.0)};
  l.update(
      Transition{
          .x_t = c, .x_tp1 = a, .gamma_t = 0.9, .gamma_tp1 = 0.9, .lambda = 0.5, .rho_t = 0.0},
      0.5);
  ExpectWH(l, w3, h3, tol, 3);

  // Step 4: x = a, x' = b, gamma' = 0 with Z = 2: delta = C + Z - w.x.
  const double delta4 = 0.25 + (1.0 - 0.0) * 2.0 + 0.0 - (w3[0] + w3[1]);
  const double z4[3] = {0.5 * (0.9 * 0.5 * 0.0 + 1.0), 0.5 * (0.9 * 0.5 * 0.0 + 1.0), 0.0};
  const double hx4 = h3[0] + h3[1];
  const double w4[3] = {w3[0] + 0.1 * hx4, w3[1] + 0.1 * hx4, w3[2]};  // gamma' = 0: no x' term
  const double h4[3] = {h3[0] + 0.2 * (delta4 * z4[0] - hx4), h3[1] + 0.2 * (delta4 * z4[1] - hx4),
                        h3[2]};
  l.update(
      Transition{
          .x_t = a, .x_tp1 = b, .gamma_t = 0.9, .gamma_tp1 = 0.0, .lambda = 0.5, .rho_t = 0.5},
      0.25, 2.0);
  ExpectWH(l, w4, h4, tol, 4);
}

// Without second weights (h = 0, alpha_h = 0) GTD2 never moves w: its only
// driver is h.
TEST(GTD2LambdaProperties, ZeroSecondStepSizeLeavesWFixed) {
  LearnerParams p;
  p.alpha = 0.1;
  p.alpha_h = 0.0;
  GTD2Lambda<double, SparseTrace> l(6, 1, p, TraceOptions{});
  for (std::size_t i = 0; i < 6; ++i) l.w()(i, 0) = 0.1 * static_cast<double>(i) - 0.2;
  testing::RandomTrajectory traj({}, 7);
  for (int step = 0; step < 300; ++step) {
    const testing::RandomStep& s = traj.next();
    l.update(s.t, s.C, s.Z);
  }
  for (std::size_t i = 0; i < 6; ++i) EXPECT_EQ(l.w()(i, 0), 0.1 * static_cast<double>(i) - 0.2);
}

// A group of demons sharing one trace equals the same demons learned apart.
TEST(GTD2LambdaGroup, GroupEqualsSeparateDemons) {
  LearnerParams p;
  p.alpha = 0.05;
  p.alpha_h = 0.1;
  GTD2Lambda<double, SparseTrace> group(6, 3, p, TraceOptions{});
  std::vector<std::unique_ptr<GTD2Lambda<double, SparseTrace>>> alone;
  for (int k = 0; k < 3; ++k)
    alone.push_back(std::make_unique<GTD2Lambda<double, SparseTrace>>(6, 1, p, TraceOptions{}));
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
