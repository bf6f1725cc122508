// The Collision chain: TD, GTD and ETD reach a small RMS value error against
// the true values 0.9^(7 - s) (docs/learners.md).
#include "horde/experiments/collision_chain.h"

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <Eigen/LU>
#include <Eigen/QR>
#include <cmath>

#include "horde/learners/registry.h"

namespace horde {
namespace {

TEST(CollisionChain, DynamicsAndValues) {
  CollisionChain c(5);
  std::array<long, CollisionChain::kStates> visits{};
  long steps = 200000;
  for (long t = 0; t < steps; ++t) {
    const auto st = c.step();
    ++visits[static_cast<std::size_t>(st.s)];
    if (st.s < 4) {
      EXPECT_TRUE(st.forward);
    }
    if (st.sp < 0) {
      EXPECT_EQ(st.gamma_tp1, 0.0);
    }
    if (st.forward && st.s == 7) {
      EXPECT_EQ(st.r, 1.0);
    }
    if (!st.forward) {
      EXPECT_EQ(st.rho, 0.0);
    }
  }
  const auto d = CollisionChain::behaviour_distribution();
  for (int s = 0; s < CollisionChain::kStates; ++s)
    EXPECT_NEAR(static_cast<double>(visits[static_cast<std::size_t>(s)]) / steps,
                d[static_cast<std::size_t>(s)], 0.005);
  EXPECT_DOUBLE_EQ(CollisionChain::true_value(7), 1.0);
  EXPECT_DOUBLE_EQ(CollisionChain::true_value(5), 0.81);
  for (int s = 0; s < CollisionChain::kStates; ++s) EXPECT_EQ(c.features(s).size(), 3u);
}

struct ChainMatrices {
  Eigen::MatrixXd X;  // (8 x 6) features
  Eigen::VectorXd d;  // behaviour state distribution
  Eigen::VectorXd v;  // true values
  Eigen::MatrixXd P;  // target-policy transitions among non-terminal states
  Eigen::VectorXd r;  // expected reward under the target
};

ChainMatrices Matrices(const CollisionChain& c) {
  const int n = CollisionChain::kStates;
  ChainMatrices m{Eigen::MatrixXd::Zero(n, CollisionChain::kFeatures), Eigen::VectorXd(n),
                  Eigen::VectorXd(n), Eigen::MatrixXd::Zero(n, n), Eigen::VectorXd::Zero(n)};
  const auto d = CollisionChain::behaviour_distribution();
  for (int s = 0; s < n; ++s) {
    for (FeatureIndex i : c.features(s).indices) m.X(s, i) = 1.0;
    m.d(s) = d[static_cast<std::size_t>(s)];
    m.v(s) = CollisionChain::true_value(s);
    if (s + 1 < n) m.P(s, s + 1) = 1.0;  // forward; from state 7 it terminates
  }
  m.r(n - 1) = 1.0;
  return m;
}

double Error(const CollisionChain& c, const Eigen::VectorXd& w) {
  const std::vector<double> wv(w.data(), w.data() + w.size());
  return c.rms_value_error(wv);
}

// The off-policy TD(lambda) fixed point, weighted by d_b (emphatic = false),
// or the emphatic TD(0) fixed point, weighted by the follow-on f = (I - g P')^-1 d_b.
Eigen::VectorXd FixedPoint(const ChainMatrices& m, double lambda, bool emphatic) {
  const double g = CollisionChain::kGamma;
  const Eigen::MatrixXd I = Eigen::MatrixXd::Identity(m.P.rows(), m.P.cols());
  const Eigen::VectorXd weight =
      emphatic ? Eigen::VectorXd((I - g * m.P.transpose()).lu().solve(m.d)) : m.d;
  const Eigen::MatrixXd D = weight.asDiagonal();
  const Eigen::MatrixXd L = (I - g * lambda * m.P).inverse();
  const Eigen::MatrixXd A = m.X.transpose() * D * L * (I - g * m.P) * m.X;
  return A.colPivHouseholderQr().solve(m.X.transpose() * D * L * m.r);
}

struct CollisionCase {
  const char* algorithm;
  double lambda;
  bool emphatic;
};

class CollisionLearns : public ::testing::TestWithParam<CollisionCase> {};

// Each learner reaches the error of its own fixed point, and that error is
// small: with lambda = 0.9 the TD fixed point's error is close to the best the
// features allow (~0.07), and ETD(0)'s emphatic weighting keeps it near 0.1.
// (Off-policy TD(0)'s fixed point, weighted by the behaviour, is ~0.3 here:
// that is why lambda = 0.9 is used for TD and GTD.)
TEST_P(CollisionLearns, ReachesSmallError) {
  const CollisionCase cc = GetParam();
  if (find_learner(cc.algorithm) == nullptr) GTEST_SKIP() << cc.algorithm << " not built";
  double total = 0.0, fixed_total = 0.0;
  const int runs = 10;
  for (int run = 0; run < runs; ++run) {
    CollisionChain c(100 + static_cast<std::uint64_t>(run));
    LearnerSpec spec;
    spec.algorithm = cc.algorithm;
    spec.params.alpha = 0.005;
    spec.params.alpha_h = 0.005;
    auto made = make_prediction_learner<double>(spec, CollisionChain::kFeatures, 1);
    ASSERT_TRUE(made.ok()) << made.status().message();
    auto learner = std::move(made).value();
    double gamma_t = 0.0;
    SparseVector empty;
    std::vector<double> w(CollisionChain::kFeatures);
    Eigen::VectorXd w_avg = Eigen::VectorXd::Zero(CollisionChain::kFeatures);
    const long steps = 60000;
    for (long t = 0; t < steps; ++t) {
      const auto st = c.step();
      Transition tr{.x_t = c.features(st.s),
                    .x_tp1 = st.sp >= 0 ? c.features(st.sp) : empty.view(),
                    .gamma_t = gamma_t,
                    .gamma_tp1 = st.gamma_tp1,
                    .lambda = cc.lambda,
                    .rho_t = st.rho,
                    .pi_t = st.pi,
                    .mu_t = st.mu};
      learner->update(tr, st.r);
      gamma_t = st.gamma_tp1;
      if (t >= steps / 2) {
        learner->w().copy_demon<double>(0, w);
        for (std::size_t i = 0; i < w.size(); ++i)
          w_avg(static_cast<Eigen::Index>(i)) += w[i] / static_cast<double>(steps - steps / 2);
      }
    }
    total += Error(c, w_avg);
    fixed_total += Error(c, FixedPoint(Matrices(c), cc.lambda, cc.emphatic));
  }
  const double mean = total / runs, fixed = fixed_total / runs;
  // All-zero weights start at an error of about 0.7.
  EXPECT_LT(fixed, 0.15) << cc.algorithm;
  EXPECT_LT(mean, 0.15) << cc.algorithm << " mean RMSVE " << mean;
  EXPECT_NEAR(mean, fixed, 0.03) << cc.algorithm << " mean RMSVE " << mean
                                 << " vs its fixed point's " << fixed;
}

INSTANTIATE_TEST_SUITE_P(Learners, CollisionLearns,
                         ::testing::Values(CollisionCase{"td", 0.9, false},
                                           CollisionCase{"gtd", 0.9, false},
                                           CollisionCase{"etd", 0.0, true}),
                         [](const ::testing::TestParamInfo<CollisionCase>& i) {
                           return std::string(i.param.algorithm);
                         });

}  // namespace
}  // namespace horde
