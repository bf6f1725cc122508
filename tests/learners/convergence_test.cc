// Convergence: on small random MDPs, on- and off-policy, every prediction
// learner approaches the fixed point its theory promises, computed exactly
// with Eigen (support/mdp.h). Iterates are averaged over the second half of
// the run (Polyak averaging) so a constant step size can be used.
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <Eigen/Eigenvalues>
#include <cmath>
#include <map>
#include <string>

#include "horde/learners/registry.h"
#include "support/mdp.h"

namespace horde {
namespace {

using testing::FiniteMDP;

enum class FixedPoint { kTD, kEmphatic, kNone };

struct Expectation {
  FixedPoint at_lambda0_off;  // lambda = 0, off-policy
  FixedPoint at_lambda_off;   // lambda = 0.6, off-policy
  FixedPoint at_lambda_on;    // lambda = 0.6, on-policy
};

// What each learner converges to. A learner missing from this table fails
// the test: every learner must state its fixed point.
const std::map<std::string, Expectation>& Expectations() {
  static const std::map<std::string, Expectation> table = {
      // One-step learners at lambda = 0 all reduce to TD(0)'s fixed point.
      {"td", {FixedPoint::kTD, FixedPoint::kTD, FixedPoint::kTD}},
      {"gtd", {FixedPoint::kTD, FixedPoint::kTD, FixedPoint::kTD}},
      {"gtd2", {FixedPoint::kTD, FixedPoint::kTD, FixedPoint::kTD}},
      {"htd", {FixedPoint::kTD, FixedPoint::kTD, FixedPoint::kTD}},
      {"pgtd", {FixedPoint::kTD, FixedPoint::kTD, FixedPoint::kTD}},
      {"pgtd2", {FixedPoint::kTD, FixedPoint::kTD, FixedPoint::kTD}},
      {"totd", {FixedPoint::kTD, FixedPoint::kTD, FixedPoint::kTD}},
      {"togtd", {FixedPoint::kTD, FixedPoint::kTD, FixedPoint::kTD}},
      {"tdrc", {FixedPoint::kTD, FixedPoint::kTD, FixedPoint::kTD}},
      // Without truncation V-trace's trace times rho_t is TD(lambda)'s trace.
      {"vtrace", {FixedPoint::kTD, FixedPoint::kTD, FixedPoint::kTD}},
      // Emphatic weighting; on-policy with constant gamma the emphasis is a
      // constant, so the fixed point is TD(lambda)'s.
      {"etd", {FixedPoint::kEmphatic, FixedPoint::kNone, FixedPoint::kTD}},
      {"etdb", {FixedPoint::kEmphatic, FixedPoint::kNone, FixedPoint::kTD}},
      // Tree backup and ABTD cut their traces by pi (resp. nu pi): their
      // lambda > 0 fixed points are not TD(lambda)'s. PTD is proven only for
      // tabular features beyond lambda = 0, and with rho = 1 it is TD.
      {"tb", {FixedPoint::kTD, FixedPoint::kNone, FixedPoint::kNone}},
      {"abtd", {FixedPoint::kTD, FixedPoint::kNone, FixedPoint::kNone}},
      {"ptd", {FixedPoint::kTD, FixedPoint::kNone, FixedPoint::kTD}},
  };
  return table;
}

struct RunResult {
  Eigen::VectorXd w_avg;
  bool finite = true;
};

RunResult RunLearner(const LearnerInfo& info, const FiniteMDP& m, double lambda, long steps,
                     std::uint64_t seed) {
  LearnerSpec spec;
  spec.algorithm = std::string(info.name);
  spec.params.alpha = 0.004;
  spec.params.alpha_h = 0.008;
  spec.params.beta = m.gamma;  // ETD(lambda, beta = gamma) = ETD(lambda) here
  spec.params.zeta = 0.0;      // ABTD(0) is one-step
  // ABTD's task constants (docs/learners.md): psi0 = 1 / max max(pi, mu), psi_max = 1 / min.
  const Eigen::MatrixXd mx = m.pi.cwiseMax(m.b);
  spec.params.psi0 = 1.0 / mx.maxCoeff();
  spec.params.psi_max = 1.0 / mx.minCoeff();
  spec.params.rho_bar = 1e6;  // no truncation
  spec.params.c_bar = 1e6;
  spec.params.tdrc_beta = 1.0;
  spec.params.alpha_h = info.name == "tdrc" ? spec.params.alpha : spec.params.alpha_h;
  if (info.name == "etd" || info.name == "etdb") spec.params.alpha = 0.001;
  spec.trace.kind = TraceOptions::Kind::kDense;
  auto made = make_prediction_learner<double>(spec, static_cast<std::size_t>(m.X.cols()), 1);
  EXPECT_TRUE(made.ok()) << made.status().message();
  auto learner = std::move(made).value();

  std::vector<SparseVector> xs;
  for (int s = 0; s < m.n_states; ++s) xs.push_back(testing::StateFeatures(m, s));
  std::mt19937_64 rng(seed);
  int s = 0;
  RunResult out;
  out.w_avg = Eigen::VectorXd::Zero(m.X.cols());
  long averaged = 0;
  for (long t = 0; t < steps; ++t) {
    const testing::SampledStep st = testing::SampleStep(m, s, rng);
    Transition tr{.x_t = xs[st.s],
                  .x_tp1 = xs[st.sp],
                  .gamma_t = t == 0 ? 0.0 : m.gamma,
                  .gamma_tp1 = m.gamma,
                  .lambda = lambda,
                  .rho_t = st.pi / st.mu,
                  .pi_t = st.pi,
                  .mu_t = st.mu};
    learner->update(tr, st.r);
    if (t >= steps / 2) {
      for (int j = 0; j < m.X.cols(); ++j) out.w_avg(j) += learner->w()(j, 0);
      ++averaged;
    }
    s = st.sp;
  }
  out.w_avg /= static_cast<double>(averaged);
  out.finite = out.w_avg.allFinite();
  return out;
}

// Error in value space weighted by the behaviour's state distribution,
// relative to the size of the fixed point's values.
double RelativeValueError(const FiniteMDP& m, const Eigen::VectorXd& w,
                          const Eigen::VectorXd& w_star) {
  const Eigen::VectorXd d = m.d_behaviour();
  const Eigen::VectorXd e = m.X * (w - w_star);
  const Eigen::VectorXd v = m.X * w_star;
  return std::sqrt((d.array() * e.array().square()).sum() / (d.array() * v.array().square()).sum());
}

struct Case {
  const char* label;
  double lambda;
  bool on_policy;
  FixedPoint Expectation::*which;
};

class Convergence : public ::testing::TestWithParam<Case> {};

TEST_P(Convergence, PredictionLearnersReachTheirFixedPoint) {
  const Case c = GetParam();
  std::mt19937_64 rng(20261212);
  const FiniteMDP m =
      testing::RandomMDP(/*n_states=*/6, /*n_actions=*/2, /*n_features=*/4, c.on_policy, rng);
  // The problem must be one where off-policy TD(0) is stable, so TD's fixed
  // point is a fair target for every learner: A must be positive stable.
  const Eigen::VectorXcd eig = m.A_td0().eigenvalues();
  for (int i = 0; i < eig.size(); ++i) ASSERT_GT(eig(i).real(), 0.0);

  int checked = 0;
  for (const LearnerInfo& info : learners()) {
    if (info.control) continue;
    auto it = Expectations().find(std::string(info.name));
    ASSERT_NE(it, Expectations().end())
        << "learner '" << info.name << "' has no stated fixed point in this test";
    const FixedPoint fp = it->second.*c.which;
    if (fp == FixedPoint::kNone) continue;
    const Eigen::VectorXd w_star =
        fp == FixedPoint::kTD ? m.td_fixed_point(c.lambda) : m.etd0_fixed_point();
    const RunResult r = RunLearner(info, m, c.lambda, 400000, 7);
    ASSERT_TRUE(r.finite) << info.name;
    const double err = RelativeValueError(m, r.w_avg, w_star);
    EXPECT_LT(err, 0.05) << info.name << " (" << c.label << "): relative value error " << err
                         << "\n w = " << r.w_avg.transpose() << "\n w* = " << w_star.transpose();
    ++checked;
  }
  EXPECT_GE(checked, 2);
}

INSTANTIATE_TEST_SUITE_P(
    RandomMDP, Convergence,
    ::testing::Values(Case{"lambda 0, off-policy", 0.0, false, &Expectation::at_lambda0_off},
                      Case{"lambda 0.6, off-policy", 0.6, false, &Expectation::at_lambda_off},
                      Case{"lambda 0.6, on-policy", 0.6, true, &Expectation::at_lambda_on}),
    [](const ::testing::TestParamInfo<Case>& i) {
      return std::string(i.param.lambda == 0.0 ? "Lambda0" : "Lambda06") +
             (i.param.on_policy ? "OnPolicy" : "OffPolicy");
    });

}  // namespace
}  // namespace horde
