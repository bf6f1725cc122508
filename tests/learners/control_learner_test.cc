// The ControlLearner interface (greedy ties, action values, max_abs_touched,
// reset_traces) and the control part of the registry.
#include "horde/learners/control_learner.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "horde/learners/control_registry.h"
#include "horde/learners/greedy_abq.h"
#include "horde/learners/greedy_gq_lambda.h"
#include "horde/learners/registry.h"
#include "horde/learners/watkins_q_lambda.h"
#include "horde/traces/sparse_trace.h"
#include "horde/util/argmax.h"
#include "learners/control_problems.h"

namespace horde {
namespace {

using testing::Binary;
using testing::HandProblem;

const char* const kControlNames[] = {"gq",    "greedy-gq",     "q", "watkins-q", "greedy-abq",
                                     "sarsa", "expected-sarsa"};

LearnerSpec ValidSpec(const std::string& name) {
  LearnerSpec spec;
  spec.algorithm = name;
  spec.params.alpha = 0.1;
  spec.params.alpha_h = 0.01;
  spec.params.zeta = 0.5;
  spec.params.epsilon = 0.1;
  return spec;
}

// Ties break at the lowest index, for two, three and all four actions tied.
TEST(ControlLearnerTest, GreedyActionBreaksTiesAtTheLowestIndex) {
  auto made = make_control_learner<double>(ValidSpec("q"), 4, 4);
  ASSERT_TRUE(made.ok());
  ControlLearner<double>& l = *made.value();
  const SparseVector x0 = Binary({0}), x1 = Binary({1}), x2 = Binary({2}), x3 = Binary({3});
  const SparseView phi[4] = {x0, x1, x2, x3};
  EXPECT_EQ(l.greedy_action(phi), 0u);  // all four tie at 0
  l.w()(1, 0) = 0.5;
  l.w()(3, 0) = 0.5;
  EXPECT_EQ(l.greedy_action(phi), 1u);  // 1 and 3 tie
  l.w()(2, 0) = 0.5;
  EXPECT_EQ(l.greedy_action(phi), 1u);  // 1, 2 and 3 tie
  l.w()(3, 0) = 0.75;
  EXPECT_EQ(l.greedy_action(phi), 3u);
  l.w()(0, 0) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(l.greedy_action(phi), 3u);  // a NaN never wins
  double q[4];
  l.action_values(phi, q);
  EXPECT_TRUE(std::isnan(q[0]));
  EXPECT_EQ(q[1], 0.5);
  EXPECT_EQ(q[3], 0.75);
}

// Many actions (more than greedy_action takes at once): the same choice as
// argmax over all of q, across the places where it splits them.
TEST(ControlLearnerTest, GreedyActionOverManyActionsIsArgmax) {
  constexpr std::size_t kActions = 40;
  auto made = make_control_learner<double>(ValidSpec("q"), kActions, kActions);
  ASSERT_TRUE(made.ok());
  ControlLearner<double>& l = *made.value();
  std::vector<SparseVector> x;
  for (std::size_t a = 0; a < kActions; ++a) x.push_back(Binary({static_cast<FeatureIndex>(a)}));
  const std::vector<SparseView> phi(x.begin(), x.end());
  const double nan = std::numeric_limits<double>::quiet_NaN();
  // {action: value}; the rest 0. Each case names the action argmax picks.
  const std::vector<std::pair<std::vector<std::pair<std::size_t, double>>, std::size_t>> cases = {
      {{}, 0},                                // all tie
      {{{17, 1.0}, {33, 1.0}}, 17},           // a tie across parts: the lower
      {{{15, 1.0}, {16, 1.0}}, 15},           // a tie at the boundary
      {{{3, 1.0}, {39, 2.0}}, 39},            // the last
      {{{0, nan}, {20, -1.0}}, 1},            // NaN never wins; 0 beats -1
      {{{20, 5.0}, {35, nan}, {5, 4.0}}, 20}  // NaN in a later part
  };
  for (const auto& [values, want] : cases) {
    l.w().fill(0.0);
    for (const auto& [a, v] : values) l.w()(a, 0) = v;
    std::vector<double> q(kActions);
    l.action_values(phi, q);
    EXPECT_EQ(argmax(q), want);
    EXPECT_EQ(l.greedy_action(phi), want);
  }
  for (std::size_t a = 0; a < kActions; ++a) l.w()(a, 0) = nan;
  EXPECT_EQ(l.greedy_action(phi), 0u) << "all NaN";
}

// The learners that judge "A_t is greedy" use the same tie rule as greedy_action:
// at a state where both actions tie, action 0 keeps the old trace and action 1 cuts it.
template <typename Learner>
void ExpectTieKeepsTraceOnlyForActionZero(const LearnerParams& p) {
  HandProblem hp;
  for (std::size_t a : {0u, 1u}) {
    Learner l(HandProblem::kFeatures, 2, p, TraceOptions{.threshold = 0.0});
    l.update(hp.step(4), 0.0);        // A --0--> B from w = 0: e = phi(A,0), w stays 0
    ActionTransition t = hp.step(2);  // at B both actions have q = 0
    t.a_t = a;
    l.update(t, 0.0);
    if (a == 0)
      EXPECT_GT(l.trace().value(0), 0.0) << l.name();
    else
      EXPECT_EQ(l.trace().value(0), 0.0) << l.name();
  }
}

TEST(ControlLearnerTest, GreedyTargetsUseTheSameTieRule) {
  LearnerParams p;
  p.alpha = 0.1;
  p.alpha_h = 0.01;
  p.zeta = 0.5;
  ExpectTieKeepsTraceOnlyForActionZero<GreedyGQLambda<double, SparseTrace>>(p);
  ExpectTieKeepsTraceOnlyForActionZero<WatkinsQLambda<double, SparseTrace>>(p);
  ExpectTieKeepsTraceOnlyForActionZero<GreedyABQ<double, SparseTrace>>(p);
}

TEST(ControlRegistryTest, CatalogueListsTheSevenControlLearners) {
  for (const char* name : kControlNames) {
    const LearnerInfo* info = find_learner(name);
    ASSERT_NE(info, nullptr) << name;
    EXPECT_TRUE(info->control) << name;
    EXPECT_TRUE(uses_param(*info, "alpha")) << name;
    EXPECT_EQ(info->has_h, std::string(name) == "gq" || std::string(name) == "greedy-gq");
  }
  EXPECT_TRUE(uses_param(*find_learner("greedy-abq"), "psi_max"));
  EXPECT_TRUE(uses_param(*find_learner("expected-sarsa"), "epsilon"));
  EXPECT_EQ(find_learner("q-learning"), find_learner("q"));
  EXPECT_EQ(find_learner("sarsa-lambda"), find_learner("sarsa"));
  int control = 0;
  for (const LearnerInfo& info : learners()) control += info.control ? 1 : 0;
  EXPECT_EQ(control, 7);
}

TEST(ControlRegistryTest, BuildsEveryControlLearnerInBothPrecisionsAndTraceKinds) {
  for (const char* name : kControlNames) {
    for (auto kind : {TraceOptions::Kind::kSparse, TraceOptions::Kind::kDense}) {
      LearnerSpec spec = ValidSpec(name);
      spec.trace.kind = kind;
      auto d = make_control_learner<double>(spec, 6, 2);
      ASSERT_TRUE(d.ok()) << name << ": " << d.status().message();
      EXPECT_EQ(d.value()->name(), find_learner(name)->name);
      EXPECT_EQ(d.value()->n_features(), 6u);
      EXPECT_EQ(d.value()->n_actions(), 2u);
      EXPECT_EQ(d.value()->has_h(), find_learner(name)->has_h);
      auto f = make_control_learner<float>(spec, 6, 2);
      ASSERT_TRUE(f.ok()) << name;
      // One step of each runs and moves w.
      HandProblem hp;
      const double pi_tp1[2] = {0.5, 0.5};
      ActionTransition t = hp.step(1);
      t.pi_tp1 = pi_tp1;
      f.value()->update(t, 1.0);
      EXPECT_GT(f.value()->max_abs_touched(t), 0.0) << name;
    }
  }
}

TEST(ControlRegistryTest, RejectsPredictionLearnersUnknownNamesAndBadParameters) {
  auto pred = make_control_learner<double>(ValidSpec("gtd"), 6, 2);
  ASSERT_FALSE(pred.ok());
  EXPECT_EQ(pred.status().code(), Status::Code::kInvalidArgument);
  EXPECT_NE(pred.status().message().find("prediction learner"), std::string::npos);

  auto unknown = make_control_learner<double>(ValidSpec("sarsa-max"), 6, 2);
  ASSERT_FALSE(unknown.ok());
  EXPECT_NE(unknown.status().message().find("unknown algorithm"), std::string::npos);

  LearnerSpec bad = ValidSpec("expected-sarsa");
  bad.params.epsilon = 1.5;
  auto r = make_control_learner<double>(bad, 6, 2);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("epsilon"), std::string::npos);

  LearnerSpec no_alpha = ValidSpec("greedy-gq");
  no_alpha.params.alpha = 0.0;
  EXPECT_FALSE(make_control_learner<double>(no_alpha, 6, 2).ok());

  EXPECT_FALSE(make_control_learner<double>(ValidSpec("q"), 0, 2).ok());
  EXPECT_FALSE(make_control_learner<double>(ValidSpec("q"), 6, 0).ok());

  // And the prediction factory refuses control learners.
  EXPECT_FALSE(make_prediction_learner<double>(ValidSpec("greedy-gq"), 6, 1).ok());
}

// reset_traces forgets the trace and keeps w.
TEST(ControlLearnerTest, ResetTracesKeepsWeights) {
  auto made = make_control_learner<double>(ValidSpec("watkins-q"), 6, 2);
  ASSERT_TRUE(made.ok());
  ControlLearner<double>& l = *made.value();
  HandProblem hp;
  l.update(hp.step(1), 1.0);
  const double w3 = l.w()(3, 0);
  l.reset_traces();
  ActionTransition t = hp.step(3);  // gamma_t = 0.9, but the trace was reset
  t.phi_tp1 = {};
  l.update(t, 0.0);
  // Only phi(C, 1) = 2 e3 is in the trace, so w4 (from step 1) did not move.
  EXPECT_NEAR(l.w()(4, 0), 0.1 * 1.0, 1e-12);
  EXPECT_NE(l.w()(3, 0), w3);
}

}  // namespace
}  // namespace horde
