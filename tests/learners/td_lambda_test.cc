// TD(lambda): steps computed by hand from the equations in td_lambda.h.
#include "horde/learners/td_lambda.h"

#include <gtest/gtest.h>

#include "horde/traces/dense_trace.h"
#include "horde/traces/sparse_trace.h"
#include "support/test_util.h"

namespace horde {
namespace {

using testing::Binary;
using testing::Real;

template <typename L>
class TDLambdaTest : public ::testing::Test {};
using Variants = ::testing::Types<TDLambda<double, SparseTrace>, TDLambda<double, DenseTrace>,
                                  TDLambda<float, SparseTrace>>;
TYPED_TEST_SUITE(TDLambdaTest, Variants);

// alpha = 0.1, lambda = 0.5, three features. Hand computation:
// step 1: x=[1,1,0] x'=[0,1,1] g=0 g'=0.9 C=1 rho=1, w=0
//   delta = 1; z = [1,1,0]; w = [0.1, 0.1, 0]
// step 2: x=[0,1,1] x'=[2,0,0] g=g'=0.9 C=0 rho=2
//   delta = 0.9*0.2 - 0.1 = 0.08; z = 2*(0.45*[1,1,0] + [0,1,1]) = [0.9, 2.9, 2]
//   w += 0.008 z -> [0.1072, 0.1232, 0.016]
// step 3: x=[2,0,0] x'=[] g=0.9 g'=0 C=0.5 Z=2 rho=0.5
//   delta = 0.5 + 2 - 0.2144 = 2.2856; z = 0.5*(0.45*z + [2,0,0]) = [1.2025, 0.6525, 0.45]
//   w += 0.22856 z -> [0.3820434, 0.2723354, 0.118852]
// step 4 (new episode, g=0 resets z): x=[1,1,0] x'=[0,1,1] g'=0.9 C=0 rho=1
//   delta = 0.9*0.3911874 - 0.6543788 = -0.30231014; z = [1,1,0]
//   w -> [0.351812386, 0.242104386, 0.118852]
TYPED_TEST(TDLambdaTest, FourStepsByHand) {
  LearnerParams p;
  p.alpha = 0.1;
  TypeParam td(3, 1, p, TraceOptions{.threshold = 0.0});
  const double tol = std::is_same_v<decltype(td.w()(0, 0)), float&> ? 1e-6 : 1e-12;
  const SparseVector a = Binary({0, 1}), b = Binary({1, 2}), c = Real({{0, 2.0}}), e;

  td.update(
      Transition{.x_t = a, .x_tp1 = b, .gamma_t = 0, .gamma_tp1 = 0.9, .lambda = 0.5, .rho_t = 1},
      1.0);
  EXPECT_NEAR(td.w()(0, 0), 0.1, tol);
  EXPECT_NEAR(td.w()(1, 0), 0.1, tol);
  EXPECT_NEAR(td.w()(2, 0), 0.0, tol);

  td.update(
      Transition{.x_t = b, .x_tp1 = c, .gamma_t = 0.9, .gamma_tp1 = 0.9, .lambda = 0.5, .rho_t = 2},
      0.0);
  EXPECT_NEAR(td.w()(0, 0), 0.1072, tol);
  EXPECT_NEAR(td.w()(1, 0), 0.1232, tol);
  EXPECT_NEAR(td.w()(2, 0), 0.016, tol);

  td.update(
      Transition{
          .x_t = c, .x_tp1 = e, .gamma_t = 0.9, .gamma_tp1 = 0.0, .lambda = 0.5, .rho_t = 0.5},
      0.5, 2.0);
  EXPECT_NEAR(td.w()(0, 0), 0.3820434, tol);
  EXPECT_NEAR(td.w()(1, 0), 0.2723354, tol);
  EXPECT_NEAR(td.w()(2, 0), 0.118852, tol);

  td.update(
      Transition{.x_t = a, .x_tp1 = b, .gamma_t = 0.0, .gamma_tp1 = 0.9, .lambda = 0.5, .rho_t = 1},
      0.0);
  EXPECT_NEAR(td.w()(0, 0), 0.351812386, tol);
  EXPECT_NEAR(td.w()(1, 0), 0.242104386, tol);
  EXPECT_NEAR(td.w()(2, 0), 0.118852, tol);
}

// A group of demons sharing one trace equals the same demons learned apart.
TEST(TDLambdaGroup, GroupEqualsSeparateDemons) {
  LearnerParams p;
  p.alpha = 0.05;
  TDLambda<double, SparseTrace> group(4, 3, p, TraceOptions{});
  std::vector<std::unique_ptr<TDLambda<double, SparseTrace>>> alone;
  for (int k = 0; k < 3; ++k)
    alone.push_back(std::make_unique<TDLambda<double, SparseTrace>>(4, 1, p, TraceOptions{}));
  const SparseVector xs[] = {Binary({0, 1}), Binary({1, 2}), Binary({2, 3}), Real({{3, 0.5}})};
  for (int step = 0; step < 40; ++step) {
    const SparseVector& x = xs[step % 4];
    const SparseVector& xp = xs[(step + 1) % 4];
    const double C[] = {1.0, -0.5 * step, 0.25};
    const double Z[] = {0.0, 0.0, 1.0};
    Transition t{.x_t = x,
                 .x_tp1 = xp,
                 .gamma_t = step % 7 == 0 ? 0.0 : 0.8,
                 .gamma_tp1 = step % 7 == 6 ? 0.0 : 0.8,
                 .lambda = 0.7,
                 .rho_t = step % 3 == 0 ? 0.0 : 1.5};
    group.update(t, C, Z);
    for (int k = 0; k < 3; ++k) alone[k]->update(t, C[k], Z[k]);
  }
  for (int k = 0; k < 3; ++k)
    for (std::size_t i = 0; i < 4; ++i) EXPECT_DOUBLE_EQ(group.w()(i, k), alone[k]->w()(i, 0));
}

}  // namespace
}  // namespace horde
