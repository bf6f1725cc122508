// Baird's counterexample: off-policy TD(0) diverges; GTD/TDC and GTD2 stay
// bounded (docs/learners.md, "Test problems with known answers").
#include "horde/experiments/baird.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "horde/engine/horde.h"
#include "horde/learners/registry.h"
#include "horde/questions/horde_file.h"

namespace horde {
namespace {

std::unique_ptr<PredictionLearner<double>> Make(const std::string& algorithm, double alpha,
                                                double alpha_h) {
  LearnerSpec spec;
  spec.algorithm = algorithm;
  spec.params.alpha = alpha;
  spec.params.alpha_h = alpha_h;
  auto r = make_prediction_learner<double>(spec, BairdCounterexample::kFeatures, 1);
  if (!r.ok()) return nullptr;
  auto learner = std::move(r).value();
  const auto w0 = BairdCounterexample::initial_weights();
  learner->w().set_demon<double>(0, w0);
  return learner;
}

Transition BairdTransition(const BairdCounterexample& b, const BairdCounterexample::Step& st,
                           bool first) {
  return Transition{.x_t = b.features(st.s),
                    .x_tp1 = b.features(st.sp),
                    .gamma_t = first ? 0.0 : BairdCounterexample::kGamma,
                    .gamma_tp1 = BairdCounterexample::kGamma,
                    .lambda = 0.0,
                    .rho_t = st.rho,
                    .pi_t = st.pi,
                    .mu_t = st.mu};
}

TEST(BairdCounterexample, StartingErrorIsAbout5Point3) {
  const auto w0 = BairdCounterexample::initial_weights();
  EXPECT_NEAR(BairdCounterexample::rms_value_error(w0), std::sqrt(198.0 / 7.0), 1e-12);
  EXPECT_NEAR(BairdCounterexample::rms_value_error(w0), 5.32, 0.01);
}

TEST(BairdCounterexample, BehaviourAndRatios) {
  BairdCounterexample b(11);
  int solid = 0;
  const int n = 70000;
  for (int t = 0; t < n; ++t) {
    const auto st = b.step();
    if (st.solid) {
      ++solid;
      EXPECT_EQ(st.sp, 6);
      EXPECT_DOUBLE_EQ(st.rho, 7.0);
    } else {
      EXPECT_LT(st.sp, 6);
      EXPECT_DOUBLE_EQ(st.rho, 0.0);
    }
  }
  EXPECT_NEAR(static_cast<double>(solid) / n, 1.0 / 7.0, 0.005);
}

TEST(BairdCounterexample, OffPolicyTDDiverges) {
  auto td = Make("td", 0.01, 0.0);
  BairdCounterexample b(1);
  long diverged_at = -1;
  for (long t = 0; t < 30000 && diverged_at < 0; ++t) {
    const auto st = b.step();
    const Transition tr = BairdTransition(b, st, t == 0);
    td->update(tr, 0.0);
    const double m = td->max_abs_touched(tr);
    if (!std::isfinite(m) || m > 1e12) diverged_at = t + 1;
  }
  ASSERT_GT(diverged_at, 0) << "TD(0) should pass |w| = 1e12 on Baird's counterexample";
  // docs/learners.md: "after about 10,000 steps".
  EXPECT_GT(diverged_at, 3000);
  EXPECT_LT(diverged_at, 25000);
}

// GTD/TDC and GTD2 stay bounded while TD diverges. With sampled updates
// (alpha 0.005, alpha_h 0.05, as in Sutton & Barto's figure 11.6) the RMS
// value error of TDC first rises a little above its start of 5.32 — measured
// at most 6.6 over seeds 1-3 — before falling; docs/learners.md's "stays below
// its starting value" holds for the expected update. So: it never exceeds
// 1.5 times the start, and it ends below the start.
class BairdCounterexampleBounded : public ::testing::TestWithParam<const char*> {};

TEST_P(BairdCounterexampleBounded, StaysBelowStartingError) {
  if (find_learner(GetParam()) == nullptr) GTEST_SKIP() << GetParam() << " not built";
  for (std::uint64_t seed : {1, 2, 3}) {
    auto learner = Make(GetParam(), 0.005, 0.05);
    ASSERT_NE(learner, nullptr);
    BairdCounterexample b(seed);
    const auto w0 = BairdCounterexample::initial_weights();
    const double start = BairdCounterexample::rms_value_error(w0);
    std::vector<double> w(BairdCounterexample::kFeatures);
    double worst = 0.0;
    for (long t = 0; t < 50000; ++t) {
      const auto st = b.step();
      learner->update(BairdTransition(b, st, t == 0), 0.0);
      learner->w().copy_demon<double>(0, w);
      worst = std::max(worst, BairdCounterexample::rms_value_error(w));
    }
    EXPECT_LT(worst, start * 1.5) << GetParam() << " seed " << seed;
    EXPECT_LT(BairdCounterexample::rms_value_error(w), start) << GetParam() << " seed " << seed;
  }
}

INSTANTIATE_TEST_SUITE_P(GradientTD, BairdCounterexampleBounded, ::testing::Values("gtd", "gtd2"));

// Baird's counterexample as a horde: off-policy TD(0) diverges and is frozen,
// while GTD(0) beside it, on the same stream, keeps learning.
TEST(BairdHorde, DivergingDemonIsFrozenWhileTheOthersLearn) {
  // The features are the sensors f0..f7 themselves (a "signals" component);
  // the cumulant 1 excites the unstable mode of off-policy TD's expected
  // update, while GTD converges to its fixed point.
  std::string text = R"(
[actions]
names = ["dashed", "solid"]
[engine]
divergence_threshold = 1e4
)";
  for (int i = 0; i < 8; ++i) text += "[[signal]]\nname = \"f" + std::to_string(i) + "\"\n";
  text += R"(
[[feature_set]]
name = "baird"
  [[feature_set.component]]
  type = "signals"
  signals = ["f0", "f1", "f2", "f3", "f4", "f5", "f6", "f7"]
[[policy]]
name = "solid"
action = "solid"
[[policy]]
name = "behaviour"
probabilities = { dashed = 0.857142857142857142, solid = 0.142857142857142857 }
[behaviour]
policy = "behaviour"
[[demon]]
name = "td"
policy = "solid"
features = "baird"
cumulant = 1
gamma = 0.99
learner = { algorithm = "td", alpha = 0.01 }
[[demon]]
name = "td_same_unit"
policy = "solid"
features = "baird"
cumulant = 0
gamma = 0.99
learner = { algorithm = "td", alpha = 0.01 }
[[demon]]
name = "gtd"
policy = "solid"
features = "baird"
cumulant = 1
gamma = 0.99
learner = { algorithm = "gtd", alpha = 0.005, alpha_h = 0.05 }
)";
  auto spec = parse_horde_file(text, "baird.toml");
  ASSERT_TRUE(spec.ok()) << spec.status().message();
  auto made = Horde::create(spec.value());
  ASSERT_TRUE(made.ok()) << made.status().message();
  Horde* h = made.value().get();
  ASSERT_EQ(h->units().size(), 2u);  // td and td_same_unit share a trace
  BairdCounterexample baird(3);
  std::vector<double> obs(8);
  auto observe = [&](int state) {
    const SparseView x = baird.features(state);
    std::fill(obs.begin(), obs.end(), 0.0);
    for (std::size_t j = 0; j < x.size(); ++j) obs[x.indices[j]] = x.value(j);
    h->observe(obs);
  };
  BairdCounterexample::Step st = baird.step();
  observe(st.s);
  std::vector<double> gtd_at_freeze;
  for (int t = 0; t < 20000; ++t) {
    h->act(st.solid ? 1 : 0, st.mu);
    observe(st.sp);
    if (h->frozen(0) && gtd_at_freeze.empty()) gtd_at_freeze = h->weights(2);
    st = baird.step();
  }
  ASSERT_TRUE(h->frozen(0)) << "off-policy TD did not diverge";
  EXPECT_GT(h->frozen_at(0), 10u);
  EXPECT_TRUE(std::isnan(h->values()[0]));
  EXPECT_EQ(h->counters().frozen, 1u);
  // Its unit-mate (cumulant 0, weights 0: delta is always 0) is untouched,
  // and GTD kept learning after the freeze, to a bounded answer.
  EXPECT_FALSE(h->frozen(1));
  EXPECT_FALSE(h->frozen(2));
  for (double w : h->weights(1)) EXPECT_EQ(w, 0.0);
  ASSERT_FALSE(gtd_at_freeze.empty());
  EXPECT_NE(h->weights(2), gtd_at_freeze);
  for (double w : h->weights(2)) EXPECT_LT(std::fabs(w), 1e3);
  EXPECT_TRUE(std::isfinite(h->values()[2]));
  EXPECT_GT(h->values()[2], 0.0);  // on its way to the true 1 / (1 - 0.99) = 100
}

}  // namespace
}  // namespace horde
