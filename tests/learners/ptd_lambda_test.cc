// PTD(lambda): steps computed by hand from thesis eq. 5.9 (ptd_lambda.h), the
// on-policy equivalence with TD(lambda), long runs against a dense literal
// PTD (the lazily scaled h, its renormalisation and its support), and groups.
#include "horde/learners/ptd_lambda.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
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

using testing::Binary;
using testing::ExpectWH;
using testing::Real;
using testing::Tolerance;

template <typename L>
class PTDLambdaTest : public ::testing::Test {};
using Variants = ::testing::Types<PTDLambda<double, SparseTrace>, PTDLambda<double, DenseTrace>,
                                  PTDLambda<float, SparseTrace>>;
TYPED_TEST_SUITE(PTDLambdaTest, Variants);

// alpha = 0.1, lambda = 0.5, three features:
//   a = [1, 1, 0] (binary), b = [0, 0.5, 2] (real), c = [0, 0, 1] (binary).
// step 1: x=a x'=b g=0   g'=0.9 rho=1.5 C=1
// step 2: x=b x'=a g=0.9 g'=0.5 rho=2   C=0    Z=1   (soft termination)
// step 3: x=a x'=c g=0.5 g'=0.9 rho=0.5 C=0.5
// step 4: x=c x'=b g=0.9 g'=0.9 rho=0   C=0
// step 5: x=b x'=a g=0.9 g'=0   rho=1.5 C=0.25 Z=2   (the episode ends)
// Here h after step t is the h_{t+1} of eq. 5.9, which step t+1 uses.
TYPED_TEST(PTDLambdaTest, FiveStepsByHand) {
  LearnerParams p;
  p.alpha = 0.1;
  TypeParam l(3, 1, p, TraceOptions{.threshold = 0.0});
  const double tol = Tolerance(l);
  const SparseVector a = Binary({0, 1}), b = Real({{1, 0.5}, {2, 2.0}}), c = Binary({2});
  const double h0[3] = {0.0, 0.0, 0.0};

  // Step 1: w = 0, h = 0.
  const double delta1 = 1.0 + (1.0 - 0.9) * 0.0 + 0.9 * 0.0 - 0.0;
  const double delta_bar1 = 1.0 + (1.0 - 0.9) * 0.0 + 0.0 - 0.0;
  const double z1[3] = {1.5 * (0.0 + 1.0), 1.5 * (0.0 + 1.0), 0.0};
  const double w1[3] = {0.1 * delta1 * z1[0] + (1.5 - 1.0) * h0[0],
                        0.1 * delta1 * z1[1] + (1.5 - 1.0) * h0[1],
                        0.1 * delta1 * z1[2] + (1.5 - 1.0) * h0[2]};
  const double h1[3] = {0.9 * 0.5 * (1.5 * h0[0] + 0.1 * delta_bar1 * z1[0]),
                        0.9 * 0.5 * (1.5 * h0[1] + 0.1 * delta_bar1 * z1[1]),
                        0.9 * 0.5 * (1.5 * h0[2] + 0.1 * delta_bar1 * z1[2])};
  l.update(
      Transition{
          .x_t = a, .x_tp1 = b, .gamma_t = 0.0, .gamma_tp1 = 0.9, .lambda = 0.5, .rho_t = 1.5},
      1.0);
  ExpectWH(l, w1, h1, tol, 1);

  // Step 2: gamma' = 0.5 with Z = 1 enters both TD errors as (1 - 0.5) * 1;
  // delta_bar bootstraps with weight 1 instead of gamma'.
  const double delta2 =
      0.0 + (1.0 - 0.5) * 1.0 + 0.5 * (w1[0] + w1[1]) - (0.5 * w1[1] + 2.0 * w1[2]);
  const double delta_bar2 = 0.0 + (1.0 - 0.5) * 1.0 + (w1[0] + w1[1]) - (0.5 * w1[1] + 2.0 * w1[2]);
  const double z2[3] = {2.0 * (0.9 * 0.5 * z1[0] + 0.0), 2.0 * (0.9 * 0.5 * z1[1] + 0.5),
                        2.0 * (0.9 * 0.5 * z1[2] + 2.0)};
  const double w2[3] = {w1[0] + 0.1 * delta2 * z2[0] + (2.0 - 1.0) * h1[0],
                        w1[1] + 0.1 * delta2 * z2[1] + (2.0 - 1.0) * h1[1],
                        w1[2] + 0.1 * delta2 * z2[2] + (2.0 - 1.0) * h1[2]};
  const double h2[3] = {0.5 * 0.5 * (2.0 * h1[0] + 0.1 * delta_bar2 * z2[0]),
                        0.5 * 0.5 * (2.0 * h1[1] + 0.1 * delta_bar2 * z2[1]),
                        0.5 * 0.5 * (2.0 * h1[2] + 0.1 * delta_bar2 * z2[2])};
  l.update(
      Transition{
          .x_t = b, .x_tp1 = a, .gamma_t = 0.9, .gamma_tp1 = 0.5, .lambda = 0.5, .rho_t = 2.0},
      0.0, 1.0);
  ExpectWH(l, w2, h2, tol, 2);

  // Step 3: rho = 0.5, so w takes -0.5 h.
  const double delta3 = 0.5 + (1.0 - 0.9) * 0.0 + 0.9 * w2[2] - (w2[0] + w2[1]);
  const double delta_bar3 = 0.5 + (1.0 - 0.9) * 0.0 + w2[2] - (w2[0] + w2[1]);
  const double z3[3] = {0.5 * (0.5 * 0.5 * z2[0] + 1.0), 0.5 * (0.5 * 0.5 * z2[1] + 1.0),
                        0.5 * (0.5 * 0.5 * z2[2] + 0.0)};
  const double w3[3] = {w2[0] + 0.1 * delta3 * z3[0] + (0.5 - 1.0) * h2[0],
                        w2[1] + 0.1 * delta3 * z3[1] + (0.5 - 1.0) * h2[1],
                        w2[2] + 0.1 * delta3 * z3[2] + (0.5 - 1.0) * h2[2]};
  const double h3[3] = {0.9 * 0.5 * (0.5 * h2[0] + 0.1 * delta_bar3 * z3[0]),
                        0.9 * 0.5 * (0.5 * h2[1] + 0.1 * delta_bar3 * z3[1]),
                        0.9 * 0.5 * (0.5 * h2[2] + 0.1 * delta_bar3 * z3[2])};
  l.update(
      Transition{
          .x_t = a, .x_tp1 = c, .gamma_t = 0.5, .gamma_tp1 = 0.9, .lambda = 0.5, .rho_t = 0.5},
      0.5);
  ExpectWH(l, w3, h3, tol, 3);

  // Step 4: rho = 0: z = 0, w takes -h, and h becomes 0.
  const double w4[3] = {w3[0] + (0.0 - 1.0) * h3[0], w3[1] + (0.0 - 1.0) * h3[1],
                        w3[2] + (0.0 - 1.0) * h3[2]};
  const double h4[3] = {0.9 * 0.5 * (0.0 * h3[0]), 0.9 * 0.5 * (0.0 * h3[1]),
                        0.9 * 0.5 * (0.0 * h3[2])};
  l.update(
      Transition{
          .x_t = c, .x_tp1 = b, .gamma_t = 0.9, .gamma_tp1 = 0.9, .lambda = 0.5, .rho_t = 0.0},
      0.0);
  ExpectWH(l, w4, h4, tol, 4);

  // Step 5: gamma' = 0 with Z = 2: delta = C + Z - w.x; h stays 0.
  const double delta5 =
      0.25 + (1.0 - 0.0) * 2.0 + 0.0 * (w4[0] + w4[1]) - (0.5 * w4[1] + 2.0 * w4[2]);
  const double z5[3] = {1.5 * (0.9 * 0.5 * 0.0 + 0.0), 1.5 * (0.9 * 0.5 * 0.0 + 0.5),
                        1.5 * (0.9 * 0.5 * 0.0 + 2.0)};
  const double w5[3] = {w4[0] + 0.1 * delta5 * z5[0] + (1.5 - 1.0) * h4[0],
                        w4[1] + 0.1 * delta5 * z5[1] + (1.5 - 1.0) * h4[1],
                        w4[2] + 0.1 * delta5 * z5[2] + (1.5 - 1.0) * h4[2]};
  const double h5[3] = {0.0, 0.0, 0.0};  // gamma' lambda = 0
  l.update(
      Transition{
          .x_t = b, .x_tp1 = a, .gamma_t = 0.9, .gamma_tp1 = 0.0, .lambda = 0.5, .rho_t = 1.5},
      0.25, 2.0);
  ExpectWH(l, w5, h5, tol, 5);
}

// Eq. 5.9 literally, with full vectors (delta_bar with the terminal
// pseudo-reward, as ptd_lambda.h says).
struct DensePTD {
  DensePTD(std::size_t n, double alpha) : w(n), h(n), z(n), a(alpha) {}

  void Update(const Transition& t, double C, double Z) {
    const std::size_t n = w.size();
    std::vector<double> x(n, 0.0), xp(n, 0.0);
    for (std::size_t j = 0; j < t.x_t.size(); ++j) x[t.x_t.indices[j]] += t.x_t.value(j);
    for (std::size_t j = 0; j < t.x_tp1.size(); ++j) xp[t.x_tp1.indices[j]] += t.x_tp1.value(j);
    double wx = 0.0, wxp = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
      wx += w[i] * x[i];
      wxp += w[i] * xp[i];
    }
    const double g = t.gamma_tp1;
    const double delta = C + (1 - g) * Z + g * wxp - wx;
    const double delta_bar = C + (1 - g) * Z + wxp - wx;
    for (std::size_t i = 0; i < n; ++i) {
      z[i] = t.rho_t * (t.gamma_t * t.lambda * z[i] + x[i]);
      w[i] += a * delta * z[i] + (t.rho_t - 1) * h[i];
      h[i] = g * t.lambda * (t.rho_t * h[i] + a * delta_bar * z[i]);
    }
  }

  std::vector<double> w, h, z;
  double a;
};

// Runs `steps` steps of a learner and of DensePTD side by side and checks w
// and h after every step to a relative tolerance.
template <typename Real, typename Trace>
void RunAgainstDense(const testing::TrajectoryOptions& o, unsigned seed, int steps,
                     const TraceOptions& trace, double tol, std::uint64_t* renormalisations) {
  const double alpha = 0.005;
  LearnerParams p;
  p.alpha = alpha;
  PTDLambda<Real, Trace> l(o.n_features, 1, p, trace);
  DensePTD ref(o.n_features, alpha);
  testing::RandomTrajectory traj(o, seed);
  std::vector<double> h(o.n_features);
  double max_w = 0.0;
  for (int step = 0; step < steps; ++step) {
    const testing::RandomStep& s = traj.next();
    l.update(s.t, s.C, s.Z);
    ref.Update(s.t, s.C[0], s.Z[0]);
    l.copy_h(h);
    for (std::size_t i = 0; i < o.n_features; ++i) {
      ASSERT_NEAR(l.w()(i, 0), ref.w[i], tol * (1 + std::abs(ref.w[i]))) << "step " << step;
      ASSERT_NEAR(h[i], ref.h[i], tol * (1 + std::abs(ref.h[i]))) << "step " << step;
      max_w = std::max(max_w, std::abs(ref.w[i]));
    }
  }
  EXPECT_LT(max_w, 1e3);  // the run stayed in a meaningful range
  *renormalisations = l.renormalisations();
}

// Signed features can cancel an entry of z_t to exactly zero while h_t is
// not zero there; h_{t+1} = gamma lambda rho_t h_t must keep it (a log where
// x_t(0) = -0.5 cancels z_{t-1}(0) = 1).
TEST(PTDLambdaProperties, TraceEntryCancellingToZeroKeepsH) {
  const SparseVector a = Real({{0, 1.0}}), b = Real({{1, 1.0}}), c = Real({{0, -0.5}, {1, 1.0}});
  const Transition steps[] = {
      {.x_t = a, .x_tp1 = b, .gamma_t = 0.0, .gamma_tp1 = 0.5, .lambda = 1.0, .rho_t = 1.0},
      {.x_t = c, .x_tp1 = b, .gamma_t = 0.5, .gamma_tp1 = 0.5, .lambda = 1.0, .rho_t = 2.0},
      {.x_t = b, .x_tp1 = a, .gamma_t = 0.5, .gamma_tp1 = 0.5, .lambda = 1.0, .rho_t = 0.5},
      {.x_t = a, .x_tp1 = b, .gamma_t = 0.5, .gamma_tp1 = 0.5, .lambda = 1.0, .rho_t = 3.0},
  };
  const double C[] = {1.0, 1.0, 0.0, 0.0};
  LearnerParams p;
  p.alpha = 0.5;
  PTDLambda<double, DenseTrace> dense(2, 1, p, TraceOptions{});
  PTDLambda<double, SparseTrace> sparse(2, 1, p, TraceOptions{.threshold = 0.0});
  DensePTD ref(2, 0.5);
  std::vector<double> h(2);
  for (int k = 0; k < 4; ++k) {
    dense.update(steps[k], C[k]);
    sparse.update(steps[k], C[k]);
    ref.Update(steps[k], C[k], 0.0);
    if (k == 1) {
      ASSERT_EQ(ref.z[0], 0.0) << "the test needs z_t(0) to cancel exactly";
      ASSERT_NE(ref.h[0], 0.0) << "and h_{t+1}(0) to stay non-zero";
    }
    for (auto* l : {static_cast<PredictionLearner<double>*>(&dense),
                    static_cast<PredictionLearner<double>*>(&sparse)}) {
      l->copy_h(h);
      for (std::size_t i = 0; i < 2; ++i) {
        EXPECT_NEAR(l->w()(i, 0), ref.w[i], 1e-12) << "step " << k << " feature " << i;
        EXPECT_NEAR(h[i], ref.h[i], 1e-12) << "step " << k << " feature " << i;
      }
    }
  }
}

// Long episodes, rho never 0 and mostly below 1, gamma lambda near 1: the
// scale factor of h underflows past 1e-150 and is renormalised many times.
constexpr testing::TrajectoryOptions kLongRun{.n_features = 8,
                                              .p_end = 0.0002,
                                              .gamma_lo = 0.98,
                                              .gamma_hi = 0.999,
                                              .lambda_lo = 0.95,
                                              .lambda_hi = 0.99,
                                              .p_pi_zero = 0.0,
                                              .pi_lo = 0.2,
                                              .pi_hi = 0.9,
                                              .mu_lo = 0.5,
                                              .mu_hi = 1.0};

TEST(PTDLambdaProperties, LongRunRenormalisesAndMatchesDense) {
  std::uint64_t renorm = 0;
  RunAgainstDense<double, DenseTrace>(kLongRun, 41, 20000, TraceOptions{}, 1e-9, &renorm);
  EXPECT_GT(renorm, 5u);
  RunAgainstDense<double, SparseTrace>(kLongRun, 42, 20000, TraceOptions{.threshold = 0.0}, 1e-9,
                                       &renorm);
  EXPECT_GT(renorm, 5u);
}

// Float weights keep s within [1e-15, 1e15], so they renormalise far more often.
TEST(PTDLambdaProperties, FloatWeightsRenormaliseAndMatchDense) {
  std::uint64_t renorm = 0;
  RunAgainstDense<float, DenseTrace>(kLongRun, 43, 3000, TraceOptions{}, 1e-4, &renorm);
  EXPECT_GT(renorm, 20u);
}

// Short episodes with rho = 0 and gamma' = 0 often: h is zeroed and rebuilt on
// the trace's support again and again. With a thresholded sparse trace the
// result stays within the trace's own approximation.
TEST(PTDLambdaProperties, FrequentResetsMatchDense) {
  std::uint64_t renorm = 0;
  const testing::TrajectoryOptions o{.n_features = 10, .p_end = 0.05, .p_pi_zero = 0.1};
  RunAgainstDense<double, SparseTrace>(o, 44, 3000, TraceOptions{.threshold = 0.0}, 1e-10, &renorm);
  RunAgainstDense<double, SparseTrace>(o, 45, 3000, TraceOptions{}, 1e-6, &renorm);
}

// h is stored only where the trace is: when a sparse trace drops an entry
// below its threshold, h drops it too, so h never holds more entries than z
// and an update's cost stays proportional to the trace.
TEST(PTDLambdaProperties, HLivesOnTheTraceSupport) {
  LearnerParams p;
  p.alpha = 0.01;
  PTDLambda<double, SparseTrace> l(100, 1, p, TraceOptions{.threshold = 1e-2});
  testing::TrajectoryOptions o = kLongRun;
  o.n_features = 100;
  o.p_active = 0.03;
  testing::RandomTrajectory traj(o, 46);
  std::size_t most = 0;
  for (int step = 0; step < 2000; ++step) {
    const testing::RandomStep& s = traj.next();
    l.update(s.t, s.C, s.Z);
    ASSERT_LE(l.h_entries(), l.trace().size()) << "step " << step;
    most = std::max(most, l.h_entries());
  }
  EXPECT_GT(most, 0u);
  EXPECT_LT(most, 100u);  // the threshold keeps both below every feature
}

// On-policy (rho = 1 everywhere) the h term vanishes and PTD(lambda) is
// TD(lambda) exactly (docs/learners.md).
TEST(PTDLambdaProperties, OnPolicyEqualsTD) {
  LearnerParams p;
  p.alpha = 0.05;
  PTDLambda<double, SparseTrace> ptd(6, 1, p, TraceOptions{});
  TDLambda<double, SparseTrace> td(6, 1, p, TraceOptions{});
  testing::LearnSideBySide({.on_policy = true}, 5, 400, ptd, td);
  for (std::size_t i = 0; i < 6; ++i) EXPECT_EQ(ptd.w()(i, 0), td.w()(i, 0)) << i;
}

// Off-policy the two differ (the previous test is not vacuous).
TEST(PTDLambdaProperties, OffPolicyDiffersFromTD) {
  LearnerParams p;
  p.alpha = 0.05;
  PTDLambda<double, SparseTrace> ptd(6, 1, p, TraceOptions{});
  TDLambda<double, SparseTrace> td(6, 1, p, TraceOptions{});
  testing::LearnSideBySide({}, 5, 100, ptd, td);
  double diff = 0.0;
  for (std::size_t i = 0; i < 6; ++i) diff += std::abs(ptd.w()(i, 0) - td.w()(i, 0));
  EXPECT_GT(diff, 1e-3);
}

// max_abs_touched sees h, and the w entries that only the (rho - 1) h term
// changed, outside x_t, x_tp1 and z.
TEST(PTDLambdaProperties, MaxAbsTouchedIncludesH) {
  LearnerParams p;
  p.alpha = 0.1;
  const SparseVector a = Binary({0, 1}), d = Binary({0});
  {
    PTDLambda<double, SparseTrace> l(3, 1, p, TraceOptions{});
    const double h[3] = {0.0, 100.0, 0.0};
    l.set_h(h);
    const Transition t{
        .x_t = a, .x_tp1 = d, .gamma_t = 0.9, .gamma_tp1 = 0.9, .lambda = 0.5, .rho_t = 1.0};
    l.update(t, 0.0);
    EXPECT_GE(l.max_abs_touched(t), 0.9 * 0.5 * 100.0);  // h_{t+1}[1] = 0.45 * 100 + ...
  }
  {
    PTDLambda<double, SparseTrace> l(3, 1, p, TraceOptions{});
    const double h[3] = {0.0, 0.0, 100.0};
    l.set_h(h);
    const Transition t{
        .x_t = a, .x_tp1 = d, .gamma_t = 0.9, .gamma_tp1 = 0.9, .lambda = 0.5, .rho_t = 2.0};
    l.update(t, 0.0);
    EXPECT_NEAR(l.w()(2, 0), (2.0 - 1.0) * 100.0, 1e-12);
    EXPECT_GE(l.max_abs_touched(t), 100.0);
  }
}

// reset_traces() zeroes h with z.
TEST(PTDLambdaProperties, ResetTracesZeroesH) {
  LearnerParams p;
  p.alpha = 0.1;
  PTDLambda<double, SparseTrace> l(3, 1, p, TraceOptions{});
  const SparseVector a = Binary({0, 1}), b = Real({{1, 0.5}, {2, 2.0}});
  l.update(
      Transition{
          .x_t = a, .x_tp1 = b, .gamma_t = 0.0, .gamma_tp1 = 0.9, .lambda = 0.5, .rho_t = 1.5},
      1.0);
  std::vector<double> h(3);
  l.copy_h(h);
  EXPECT_NE(h[0], 0.0);
  l.reset_traces();
  l.copy_h(h);
  for (double v : h) EXPECT_EQ(v, 0.0);
  EXPECT_EQ(l.trace().size(), 0u);
}

// A group of demons sharing the trace and the scale of h equals the same
// demons learned apart.
TEST(PTDLambdaGroup, GroupEqualsSeparateDemons) {
  LearnerParams p;
  p.alpha = 0.02;
  PTDLambda<double, SparseTrace> group(6, 3, p, TraceOptions{});
  std::vector<std::unique_ptr<PTDLambda<double, SparseTrace>>> alone;
  for (int k = 0; k < 3; ++k)
    alone.push_back(std::make_unique<PTDLambda<double, SparseTrace>>(6, 1, p, TraceOptions{}));
  testing::LearnGroupAndAlone({.n_demons = 3}, 3, 300, group, alone);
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
