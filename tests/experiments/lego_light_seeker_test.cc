// lego-light-seeker (the Lego light-seeker paper): Table 1's hand-coded action, Table 2's
// "average 3 best", one Widrow-Hoff (Q-learning) step of the agent built
// from the shipped horde file against a hand computation, and the quick
// experiment's finding (a learning agent reaches the goal, and its best
// episodes are much shorter than its first ones).
#include <gtest/gtest.h>

#include <cmath>
#include <cstddef>
#include <filesystem>
#include <span>
#include <string>
#include <vector>

#include "experiments/common.h"
#include "experiments/experiments.h"
#include "experiments/lego/lego.h"

namespace horde::experiments {

namespace {

// Table 1, rows Forward, Left/forward, Right/forward, Left, Right; columns
// Left, Middle, Right.
const std::vector<double> kTable1 = {0.1, 0.8, 0.1, 0.6, 0.3, 0.1, 0.1, 0.3,
                                     0.6, 0.6, 0.2, 0.2, 0.2, 0.2, 0.6};

TEST(LegoLightSeeker, HandCodedAgentTurnsTowardsTheBrighterSide) {
  using V = std::vector<double>;
  EXPECT_EQ(lego::hand_coded_action(V{30, 40, 30}), 0u);  // brightest ahead: forward
  EXPECT_EQ(lego::hand_coded_action(V{40, 30, 20}), 1u);  // left/forward: 35 > left's 34
  EXPECT_EQ(lego::hand_coded_action(V{20, 30, 40}), 2u);  // right/forward
  EXPECT_EQ(lego::hand_coded_action(V{50, 10, 20}), 3u);  // left: 36 > left/forward's 35
  EXPECT_EQ(lego::hand_coded_action(V{20, 10, 50}), 4u);  // right
}

TEST(LegoLightSeeker, AverageOfTheThreeBestEpisodes) {
  using V = std::vector<double>;
  EXPECT_DOUBLE_EQ(lego::best_three_average(V{50, 20, 30, 25, 40}), 25.0);
  EXPECT_DOUBLE_EQ(lego::best_three_average(V{10, 20}), 15.0);
}

TEST(LegoLightSeeker, WidrowHoffStepMatchesAHandComputation) {
  // From Table 1's weights, readings s_t = (20, 30, 25), action
  // Left/forward, reward 33, next readings (24, 33, 28).
  //   q(s_t, left/forward) = 0.6*20 + 0.3*30 + 0.1*25 = 23.5
  //   q(s_tp1, .) = 31.6, 27.1, 29.1, 26.6, 28.2: the max is 31.6 (forward)
  //   gamma 0.5: delta = 33 + 0.5 * 31.6 - 23.5 = 25.3
  //   w[left/forward] += 1e-4 * 25.3 * (20, 30, 25) = (0.0506, 0.0759, 0.06325)
  const std::vector<double> s_t = {20, 30, 25}, s_tp1 = {24, 33, 28};
  Result<std::vector<double>> w = lego::q_learning_step(kTable1, s_t, 1, 33.0, s_tp1, 0.5);
  ASSERT_TRUE(w.ok()) << w.status().message();
  std::vector<double> want = kTable1;
  want[3] += 0.0506, want[4] += 0.0759, want[5] += 0.06325;
  ASSERT_EQ(w.value().size(), want.size());
  for (std::size_t i = 0; i < want.size(); ++i) EXPECT_NEAR(w.value()[i], want[i], 1e-12) << i;
  // gamma 0 (the paper's Table 2): the target is the reward alone,
  // delta = 33 - 23.5 = 9.5.
  w = lego::q_learning_step(kTable1, s_t, 1, 33.0, s_tp1, 0.0);
  ASSERT_TRUE(w.ok());
  want = kTable1;
  want[3] += 0.019, want[4] += 0.0285, want[5] += 0.02375;
  for (std::size_t i = 0; i < want.size(); ++i) EXPECT_NEAR(w.value()[i], want[i], 1e-12) << i;
}

TEST(LegoLightSeeker, ShippedHordeFileIsThePapersAgent) {
  Result<HordeSpec> spec = shipped_horde("lego_light_seeker.toml");
  ASSERT_TRUE(spec.ok()) << spec.status().message();
  const HordeSpec& s = spec.value();
  ASSERT_EQ(s.demons.size(), 1u);
  EXPECT_EQ(s.demons[0].kind, DemonSpec::Kind::kControl);
  EXPECT_EQ(s.demons[0].learner.algorithm, "q");
  EXPECT_DOUBLE_EQ(s.demons[0].learner.params.alpha, 1e-4);
  EXPECT_EQ(s.actions.size(), 5u);
  // 5 actions x 3 readings, no bias.
  const FeatureSetLayout l = feature_set_layout(s.feature_sets[s.demons[0].feature_set]).value();
  EXPECT_EQ(l.size, 3u);
  EXPECT_EQ(l.phi_size(5), 15u);
}

TEST(LegoLightSeeker, QuickLearningAgentReachesTheLampAndImproves) {
  const std::string dir = ::testing::TempDir() + "/lego_light_seeker_quick";
  std::filesystem::remove_all(dir);
  ExperimentOptions o{
      .quick = true, .out_dir = dir, .threads = 2, .seed = 1, .plots = false, .progress = false};
  Result<ExperimentResult> r = run_lego_light_seeker(o);
  ASSERT_TRUE(r.ok()) << r.status().message();
  const ExperimentResult& e = r.value();
  // Table 1's agent reaches the lamp without being put back.
  EXPECT_GT(e.number("hand_coded_steps"), 20.0);
  EXPECT_LT(e.number("hand_coded_steps"), 60.0);
  EXPECT_LT(e.number("hand_coded_resets_per_10_episodes"), 1.0);
  // The learner reaches the goal in every episode, and its three best
  // episodes are much shorter than its first, exploring one.
  EXPECT_EQ(e.number("eps0.1_oiv_not_reached"), 0.0);
  const double first = e.number("eps0.1_oiv_first_episode");
  const double best3 = e.number("eps0.1_oiv_best3");
  EXPECT_LT(best3, 0.5 * first);
  EXPECT_GT(e.number("eps0.1_oiv_total_steps"), 0.0);
  // Figure 2: the sensor is noisier at the brighter level.
  EXPECT_GT(e.number("light_high_sd"), e.number("light_low_sd"));
  EXPECT_TRUE(std::filesystem::exists(dir + "/report.md"));
  EXPECT_TRUE(std::filesystem::exists(dir + "/tables.csv"));
}

}  // namespace
}  // namespace horde::experiments
