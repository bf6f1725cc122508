// Proximal GTD(lambda): steps computed by hand from thesis eq. 5.4, the sparse
// formulation against a dense literal one that stores w_mid and h_mid, the
// case without second weights (extragradient TD), and groups of demons.
#include "horde/learners/proximal_gtd_lambda.h"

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
class ProximalGTDLambdaTest : public ::testing::Test {};
using Variants =
    ::testing::Types<ProximalGTDLambda<double, SparseTrace>, ProximalGTDLambda<double, DenseTrace>,
                     ProximalGTDLambda<float, SparseTrace>>;
TYPED_TEST_SUITE(ProximalGTDLambdaTest, Variants);

double Dot3(const double (&u)[3], const double (&v)[3]) {
  return u[0] * v[0] + u[1] * v[1] + u[2] * v[2];
}

// alpha = 0.1, alpha_h = 0.2, lambda = 0.5, so gamma' (1 - lambda) = 0.45
// while gamma' = 0.9. Three features:
//   A = [1, 1, 0] (binary), B = [0, 0.5, 2] (real), Cc = [0, 0, 1] (binary).
// step 1: x=A  x'=B  g=0   g'=0.9 rho=1.5 C=1
// step 2: x=B  x'=Cc g=0.9 g'=0.9 rho=2   C=0
// step 3: x=Cc x'=A  g=0.9 g'=0.9 rho=0   C=0.5
// step 4: x=A  x'=B  g=0.9 g'=0   rho=0.5 C=0.25 Z=2   (the episode ends)
// The half step is written out literally: w_mid and h_mid as vectors.
TYPED_TEST(ProximalGTDLambdaTest, FourStepsByHand) {
  const testing::HandStepProblem hp;
  TypeParam l(3, 1, hp.params, hp.trace);
  const double tol = Tolerance(l);
  const SparseVector &a = hp.a, &b = hp.b, &c = hp.c;
  const double A[3] = {1.0, 1.0, 0.0}, B[3] = {0.0, 0.5, 2.0}, Cc[3] = {0.0, 0.0, 1.0};
  const double w0[3] = {0.0, 0.0, 0.0}, h0[3] = {0.0, 0.0, 0.0};

  // Step 1.
  const double delta1 = 1.0 + 0.9 * Dot3(w0, B) - Dot3(w0, A);
  const double z1[3] = {1.5 * A[0], 1.5 * A[1], 1.5 * A[2]};
  const double xh1 = Dot3(A, h0), zh1 = Dot3(z1, h0);
  const double hm1[3] = {h0[0] + 0.2 * (delta1 * z1[0] - xh1 * A[0]),
                         h0[1] + 0.2 * (delta1 * z1[1] - xh1 * A[1]),
                         h0[2] + 0.2 * (delta1 * z1[2] - xh1 * A[2])};
  const double wm1[3] = {w0[0] + 0.1 * (delta1 * z1[0] - 0.45 * zh1 * B[0]),
                         w0[1] + 0.1 * (delta1 * z1[1] - 0.45 * zh1 * B[1]),
                         w0[2] + 0.1 * (delta1 * z1[2] - 0.45 * zh1 * B[2])};
  const double dm1 = 1.0 + 0.9 * Dot3(wm1, B) - Dot3(wm1, A);
  const double zhm1 = Dot3(z1, hm1), xhm1 = Dot3(A, hm1);
  const double w1[3] = {w0[0] + 0.1 * (dm1 * z1[0] - 0.45 * zhm1 * B[0]),
                        w0[1] + 0.1 * (dm1 * z1[1] - 0.45 * zhm1 * B[1]),
                        w0[2] + 0.1 * (dm1 * z1[2] - 0.45 * zhm1 * B[2])};
  const double h1[3] = {h0[0] + 0.2 * (dm1 * z1[0] - xhm1 * A[0]),
                        h0[1] + 0.2 * (dm1 * z1[1] - xhm1 * A[1]),
                        h0[2] + 0.2 * (dm1 * z1[2] - xhm1 * A[2])};
  l.update(
      Transition{
          .x_t = a, .x_tp1 = b, .gamma_t = 0.0, .gamma_tp1 = 0.9, .lambda = 0.5, .rho_t = 1.5},
      1.0);
  ExpectWH(l, w1, h1, tol, 1);

  // Step 2.
  const double delta2 = 0.0 + 0.9 * Dot3(w1, Cc) - Dot3(w1, B);
  const double z2[3] = {2.0 * (0.9 * 0.5 * z1[0] + B[0]), 2.0 * (0.9 * 0.5 * z1[1] + B[1]),
                        2.0 * (0.9 * 0.5 * z1[2] + B[2])};
  const double xh2 = Dot3(B, h1), zh2 = Dot3(z2, h1);
  const double hm2[3] = {h1[0] + 0.2 * (delta2 * z2[0] - xh2 * B[0]),
                         h1[1] + 0.2 * (delta2 * z2[1] - xh2 * B[1]),
                         h1[2] + 0.2 * (delta2 * z2[2] - xh2 * B[2])};
  const double wm2[3] = {w1[0] + 0.1 * (delta2 * z2[0] - 0.45 * zh2 * Cc[0]),
                         w1[1] + 0.1 * (delta2 * z2[1] - 0.45 * zh2 * Cc[1]),
                         w1[2] + 0.1 * (delta2 * z2[2] - 0.45 * zh2 * Cc[2])};
  const double dm2 = 0.0 + 0.9 * Dot3(wm2, Cc) - Dot3(wm2, B);
  const double zhm2 = Dot3(z2, hm2), xhm2 = Dot3(B, hm2);
  const double w2[3] = {w1[0] + 0.1 * (dm2 * z2[0] - 0.45 * zhm2 * Cc[0]),
                        w1[1] + 0.1 * (dm2 * z2[1] - 0.45 * zhm2 * Cc[1]),
                        w1[2] + 0.1 * (dm2 * z2[2] - 0.45 * zhm2 * Cc[2])};
  const double h2[3] = {h1[0] + 0.2 * (dm2 * z2[0] - xhm2 * B[0]),
                        h1[1] + 0.2 * (dm2 * z2[1] - xhm2 * B[1]),
                        h1[2] + 0.2 * (dm2 * z2[2] - xhm2 * B[2])};
  l.update(
      Transition{
          .x_t = b, .x_tp1 = c, .gamma_t = 0.9, .gamma_tp1 = 0.9, .lambda = 0.5, .rho_t = 2.0},
      0.0);
  ExpectWH(l, w2, h2, tol, 2);

  // Step 3: rho = 0, so z = 0: w_mid = w, w does not move, h moves by its (x.h) x terms.
  const double z3[3] = {0.0, 0.0, 0.0};
  const double xh3 = Dot3(Cc, h2);
  const double hm3[3] = {h2[0] - 0.2 * xh3 * Cc[0], h2[1] - 0.2 * xh3 * Cc[1],
                         h2[2] - 0.2 * xh3 * Cc[2]};
  const double xhm3 = Dot3(Cc, hm3);
  const double w3[3] = {w2[0] - 0.1 * 0.45 * Dot3(z3, hm3) * A[0],
                        w2[1] - 0.1 * 0.45 * Dot3(z3, hm3) * A[1],
                        w2[2] - 0.1 * 0.45 * Dot3(z3, hm3) * A[2]};
  const double h3[3] = {h2[0] - 0.2 * xhm3 * Cc[0], h2[1] - 0.2 * xhm3 * Cc[1],
                        h2[2] - 0.2 * xhm3 * Cc[2]};
  l.update(
      Transition{
          .x_t = c, .x_tp1 = a, .gamma_t = 0.9, .gamma_tp1 = 0.9, .lambda = 0.5, .rho_t = 0.0},
      0.5);
  ExpectWH(l, w3, h3, tol, 3);

  // Step 4: gamma' = 0 with Z = 2, so both TD errors are C + Z - w.x and the
  // x' terms vanish.
  const double delta4 = 0.25 + (1.0 - 0.0) * 2.0 + 0.0 * Dot3(w3, B) - Dot3(w3, A);
  const double z4[3] = {0.5 * (0.9 * 0.5 * z3[0] + A[0]), 0.5 * (0.9 * 0.5 * z3[1] + A[1]),
                        0.5 * (0.9 * 0.5 * z3[2] + A[2])};
  const double xh4 = Dot3(A, h3);
  const double hm4[3] = {h3[0] + 0.2 * (delta4 * z4[0] - xh4 * A[0]),
                         h3[1] + 0.2 * (delta4 * z4[1] - xh4 * A[1]),
                         h3[2] + 0.2 * (delta4 * z4[2] - xh4 * A[2])};
  const double wm4[3] = {w3[0] + 0.1 * delta4 * z4[0], w3[1] + 0.1 * delta4 * z4[1],
                         w3[2] + 0.1 * delta4 * z4[2]};
  const double dm4 = 0.25 + 2.0 + 0.0 * Dot3(wm4, B) - Dot3(wm4, A);
  const double xhm4 = Dot3(A, hm4);
  const double w4[3] = {w3[0] + 0.1 * dm4 * z4[0], w3[1] + 0.1 * dm4 * z4[1],
                        w3[2] + 0.1 * dm4 * z4[2]};
  const double h4[3] = {h3[0] + 0.2 * (dm4 * z4[0] - xhm4 * A[0]),
                        h3[1] + 0.2 * (dm4 * z4[1] - xhm4 * A[1]),
                        h3[2] + 0.2 * (dm4 * z4[2] - xhm4 * A[2])};
  l.update(
      Transition{
          .x_t = a, .x_tp1 = b, .gamma_t = 0.9, .gamma_tp1 = 0.0, .lambda = 0.5, .rho_t = 0.5},
      0.25, 2.0);
  ExpectWH(l, w4, h4, tol, 4);
}

// Eq. 5.4 literally, with full vectors: w_mid and h_mid are stored.
struct DenseProximalGTD {
  DenseProximalGTD(std::size_t n, double alpha, double alpha_h)
      : w(n), h(n), z(n), a(alpha), a_h(alpha_h) {}

  static std::vector<double> Dense(SparseView x, std::size_t n) {
    std::vector<double> d(n, 0.0);
    for (std::size_t j = 0; j < x.size(); ++j) d[x.indices[j]] += x.value(j);
    return d;
  }
  static double Dot(const std::vector<double>& u, const std::vector<double>& v) {
    double s = 0.0;
    for (std::size_t i = 0; i < u.size(); ++i) s += u[i] * v[i];
    return s;
  }

  void Update(const Transition& t, double C, double Z) {
    const std::size_t n = w.size();
    const std::vector<double> x = Dense(t.x_t, n), xp = Dense(t.x_tp1, n);
    const double g = t.gamma_tp1, lam = t.lambda;
    const double delta = C + (1 - g) * Z + g * Dot(w, xp) - Dot(w, x);
    for (std::size_t i = 0; i < n; ++i) z[i] = t.rho_t * (t.gamma_t * lam * z[i] + x[i]);
    const double xh = Dot(x, h), zh = Dot(z, h);
    std::vector<double> h_mid(n), w_mid(n);
    for (std::size_t i = 0; i < n; ++i) {
      h_mid[i] = h[i] + a_h * (delta * z[i] - xh * x[i]);
      w_mid[i] = w[i] + a * (delta * z[i] - g * (1 - lam) * zh * xp[i]);
    }
    const double delta_mid = C + (1 - g) * Z + g * Dot(w_mid, xp) - Dot(w_mid, x);
    const double zh_mid = Dot(z, h_mid), xh_mid = Dot(x, h_mid);
    for (std::size_t i = 0; i < n; ++i) {
      w[i] += a * (delta_mid * z[i] - g * (1 - lam) * zh_mid * xp[i]);
      h[i] += a_h * (delta_mid * z[i] - xh_mid * x[i]);
    }
  }

  std::vector<double> w, h, z;
  double a, a_h;
};

template <typename Trace>
void ExpectMatchesDenseReference(unsigned seed) {
  LearnerParams p;
  p.alpha = 0.05;
  p.alpha_h = 0.1;
  ProximalGTDLambda<double, Trace> l(6, 1, p, TraceOptions{.threshold = 0.0});
  DenseProximalGTD ref(6, p.alpha, p.alpha_h);
  testing::RandomTrajectory traj({}, seed);
  std::vector<double> h(6);
  for (int step = 0; step < 400; ++step) {
    const testing::RandomStep& s = traj.next();
    l.update(s.t, s.C, s.Z);
    ref.Update(s.t, s.C[0], s.Z[0]);
    l.copy_h(h);
    for (std::size_t i = 0; i < 6; ++i) {
      ASSERT_NEAR(l.w()(i, 0), ref.w[i], 1e-10 * (1 + std::abs(ref.w[i]))) << step;
      ASSERT_NEAR(h[i], ref.h[i], 1e-10 * (1 + std::abs(ref.h[i]))) << step;
    }
  }
}

// The sparse half step (dot products of w_mid and h_mid computed from the old
// weights) equals the literal eq. 5.4.
TEST(ProximalGTDLambdaProperties, MatchesDenseReference) {
  ExpectMatchesDenseReference<SparseTrace>(21);
  ExpectMatchesDenseReference<DenseTrace>(22);
}

// With alpha_h = 0 and h = 0, h stays 0 and proximal GTD(lambda) is
// extragradient TD(lambda): w_mid is the TD(lambda) step, and the full step is
// w + alpha delta_mid z with delta_mid the TD error of w_mid.
TEST(ProximalGTDLambdaProperties, ZeroSecondStepSizeIsExtragradientTD) {
  LearnerParams p;
  p.alpha = 0.05;
  p.alpha_h = 0.0;
  ProximalGTDLambda<double, SparseTrace> l(6, 1, p, TraceOptions{.threshold = 0.0});
  TDLambda<double, SparseTrace> td(6, 1, p, TraceOptions{.threshold = 0.0});
  testing::RandomTrajectory traj({}, 9);
  std::vector<double> w_old(6), h(6);
  for (int step = 0; step < 300; ++step) {
    const testing::RandomStep& s = traj.next();
    l.w().copy_demon(0, std::span<double>(w_old));
    td.w().set_demon(0, std::span<const double>(w_old));
    td.update(s.t, s.C, s.Z);  // td.w() = w_mid, td.trace() = z_t
    const double delta_mid = s.C[0] + (1 - s.t.gamma_tp1) * s.Z[0] +
                             s.t.gamma_tp1 * td.value(s.t.x_tp1) - td.value(s.t.x_t);
    l.update(s.t, s.C, s.Z);
    for (std::size_t i = 0; i < 6; ++i) {
      const double expected =
          w_old[i] + p.alpha * delta_mid * td.trace().value(static_cast<FeatureIndex>(i));
      ASSERT_NEAR(l.w()(i, 0), expected, 1e-12 * (1 + std::abs(expected))) << step;
    }
  }
  l.copy_h(h);
  for (double v : h) EXPECT_EQ(v, 0.0);
}

// A group of demons sharing one trace equals the same demons learned apart.
TEST(ProximalGTDLambdaGroup, GroupEqualsSeparateDemons) {
  LearnerParams p;
  p.alpha = 0.05;
  p.alpha_h = 0.1;
  ProximalGTDLambda<double, SparseTrace> group(6, 3, p, TraceOptions{});
  std::vector<std::unique_ptr<ProximalGTDLambda<double, SparseTrace>>> alone;
  for (int k = 0; k < 3; ++k)
    alone.push_back(
        std::make_unique<ProximalGTDLambda<double, SparseTrace>>(6, 1, p, TraceOptions{}));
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
