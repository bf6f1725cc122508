// horde-spinning-control (Sutton et al. 2011, section 5.2): the biased random
// behaviour, the greedy policy rebuilt from a demon's weights
// (experiments/action_values.h), the competence measure, and the quick run's
// finding.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <random>
#include <span>
#include <string>
#include <vector>

#include "experiments/action_values.h"
#include "experiments/experiments.h"
#include "experiments/spinning_control/spinning_control.h"
#include "horde/engine/horde.h"
#include "horde/features/feature_set.h"
#include "horde/questions/horde_file.h"
#include "horde/robots/robot.h"

namespace horde {
namespace {

using experiments::ActionValues;
using experiments::spinning_control::biased_random_probabilities;
using experiments::spinning_control::steps_to_reach;

TEST(HordeSpinningControl, BehaviourRepeatsThePreviousActionTwoThirdsOfTheTime) {
  std::vector<double> p(3);
  biased_random_probabilities(1, 0.5, p);
  // 50% repeat, else one of three uniformly: 1/2 + 1/6 for the previous one.
  EXPECT_DOUBLE_EQ(p[0], 1.0 / 6.0);
  EXPECT_DOUBLE_EQ(p[1], 2.0 / 3.0);
  EXPECT_DOUBLE_EQ(p[2], 1.0 / 6.0);
  biased_random_probabilities(-1, 0.5, p);  // no previous action yet: uniform
  for (double v : p) EXPECT_DOUBLE_EQ(v, 1.0 / 3.0);
  biased_random_probabilities(2, 0.0, p);  // no bias: uniform
  for (double v : p) EXPECT_DOUBLE_EQ(v, 1.0 / 3.0);
}

// x(s) = tiles (one tiling of 4 over [0, 4)) + a last-action one-hot of 2
// (shared) + a bias (not shared): phi(s, a) has 2 x (4 + 1) + 2 = 12 entries.
TEST(HordeSpinningControl, ActionValuesFollowTheEnginesStacking) {
  FeatureSetConfig cfg;
  cfg.num_inputs = 1;
  TileCoderConfig tiles;
  tiles.inputs = {{.index = 0, .min = 0.0, .max = 4.0, .tiles = 4}};
  tiles.num_tilings = 1;
  tiles.memory_size = 4;
  cfg.components = {tiles, LastActionConfig{.num_actions = 2}, BiasConfig{}};
  FeatureSet set = FeatureSet::create(cfg).value();
  ASSERT_EQ(set.size(), 4u + 2u + 1u);
  const std::vector<bool> shared = {false, true, false};
  SparseVector x = set.make_vector();
  ASSERT_TRUE(set.compute(std::vector<double>{2.5}, /*last_action=*/1, &x));
  // w: action 0's block [0, 5), action 1's [5, 10), the shared last action [10, 12).
  std::vector<double> w(12, 0.0);
  for (std::size_t i = 0; i < w.size(); ++i) w[i] = static_cast<double>(1 << i);
  // The tile of 2.5 (the IHT's first tile: index 0), the bias (block index 4),
  // the previous action 1 (shared index 1).
  std::vector<double> q(2);
  ActionValues values = ActionValues::create(set, shared, 2).value();
  values.compute(x.view(), w, q);
  EXPECT_DOUBLE_EQ(q[0], w[0] + w[4] + w[11]);
  EXPECT_DOUBLE_EQ(q[1], w[5] + w[9] + w[11]);
  EXPECT_EQ(values.greedy(x.view(), w), 1u);  // w grows with the index
}

// The greedy policy rebuilt from Horde::weights() and a mirror feature set
// fed the same signals gives the engine's own max_a q(S_t, a) for every demon.
TEST(HordeSpinningControl, RebuiltActionValuesReproduceTheEnginesValues) {
  const HordeSpec spec =
      load_horde_file(std::string(HORDE_SOURCE_DIR) + "/examples/hordes/spinning_control.toml")
          .value();
  auto horde = Horde::create(spec).value();
  auto robot = make_robot("critterbot", {.seed = 5,
                                         .action_set = "rotate",
                                         .settings = {{"start_x", "0.85"}, {"start_y", "-0.1"}}})
                   .value();
  const RobotInfo& info = robot->info();
  std::vector<std::size_t> channel;  // engine sensor -> robot sensor
  for (const std::string& name : horde->sensors())
    for (std::size_t i = 0; i < info.sensors.size(); ++i)
      if (info.sensors[i].name == name) channel.push_back(i);
  ASSERT_EQ(channel.size(), horde->sensors().size());
  const FeatureSetSpec& fs = spec.feature_sets[spec.demons[0].feature_set];
  FeatureSet mirror = FeatureSet::create(fs.config).value();
  SparseVector x = mirror.make_vector();
  std::vector<double> readings(info.sensors.size()), obs(channel.size()), q(3);
  std::mt19937_64 rng(9);
  int previous = kNoAction;
  for (int t = 0; t < 400; ++t) {
    robot->observe(readings);
    for (std::size_t i = 0; i < channel.size(); ++i) obs[i] = readings[channel[i]];
    horde->observe(obs);
    // Every signal of this file is a sensor, in observation order.
    mirror.compute(obs, previous, &x);
    const std::size_t a = rng() % 3;
    horde->act(a, 1.0 / 3.0);
    robot->step(a);
    previous = static_cast<int>(a);
  }
  robot->observe(readings);
  for (std::size_t i = 0; i < channel.size(); ++i) obs[i] = readings[channel[i]];
  horde->observe(obs);
  mirror.compute(obs, previous, &x);
  std::size_t nonzero = 0;
  ActionValues values = ActionValues::create(mirror, fs.shared, 3).value();
  for (std::size_t k = 0; k < horde->n_demons(); ++k) {
    const std::vector<double> w = horde->weights(k);
    ASSERT_EQ(w.size(), 6148u);
    values.compute(x.view(), w, q);
    const double engine = horde->values()[k];
    EXPECT_NEAR(q[values.greedy(x.view(), w)], engine, 1e-9 * (1.0 + std::abs(engine)))
        << spec.demons[k].name;
    if (engine != 0.0) ++nonzero;
  }
  EXPECT_GE(nonzero, 6u);  // the check compared values that had been learned
}

// The experiment's question: the file's demons with normalised rewards and
// the step sizes per active feature (6 of them).
TEST(HordeSpinningControl, QuestionNormalisesRewardsAndStepSizes) {
  const HordeSpec file =
      load_horde_file(std::string(HORDE_SOURCE_DIR) + "/examples/hordes/spinning_control.toml")
          .value();
  const Result<HordeSpec> q = experiments::spinning_control::spinning_question(file);
  ASSERT_TRUE(q.ok()) << q.status().message();
  ASSERT_EQ(q.value().demons.size(), 8u);
  for (const DemonSpec& d : q.value().demons) {
    EXPECT_EQ(d.cumulant.kind, Expression::Kind::kFormula) << d.name;
    EXPECT_DOUBLE_EQ(d.learner.params.alpha, 0.1 / 6.0) << d.name;
    EXPECT_DOUBLE_EQ(d.learner.params.alpha_h, 0.001 / 6.0) << d.name;
    EXPECT_DOUBLE_EQ(d.gamma.value, 0.98);
  }
  EXPECT_EQ(q.value().demons[0].cumulant.text, "(ir0 - (0)) / 255");
  EXPECT_EQ(q.value().demons[4].cumulant.text, "(mag_x - (-13)) / 26");
  EXPECT_EQ(q.value().demons[6].cumulant.text, "(thermal0 - (22)) / 30");
  // The engine compiles the formulas.
  EXPECT_TRUE(Horde::create(q.value()).ok());
}

TEST(HordeSpinningControl, CompetenceIsTheFirstEvaluationThatReachesTheTarget) {
  const std::vector<double> steps = {0, 2500, 5000, 7500};
  const std::vector<double> scores = {0.2, 0.5, 0.8, 0.7};
  EXPECT_DOUBLE_EQ(steps_to_reach(steps, scores, 0.5), 2500.0);
  EXPECT_DOUBLE_EQ(steps_to_reach(steps, scores, 0.75), 5000.0);
  EXPECT_TRUE(std::isnan(steps_to_reach(steps, scores, 0.9)));
}

TEST(HordeSpinningControl, QuickDemonsBeatTheBehaviourOffPolicy) {
  const std::string dir = ::testing::TempDir() + "/horde_spinning_control_quick";
  std::filesystem::remove_all(dir);
  const Result<ExperimentResult> r = experiments::run_horde_spinning_control(
      {.quick = true, .out_dir = dir, .threads = 1, .seed = 1, .plots = false, .progress = false});
  ASSERT_TRUE(r.ok()) << r.status().message();
  const ExperimentResult& res = r.value();
  // Every demon's greedy policy beats the behaviour's own average on its
  // sensor after 10,000 off-policy steps, the weak thermal sensor and beacon
  // (about 1 degC and 40 counts of signal where the robot spins) included.
  for (const char* sensor :
       {"ir0", "ir3", "ir6", "ir9", "mag_x", "wheel0_velocity", "thermal0", "beacon"}) {
    const std::string s = sensor;
    EXPECT_GT(res.number("final_" + s), res.number("random_" + s)) << s;
  }
  // The IR demons, the magnetometer's and the wheel's get most of the way to
  // the upper bound.
  for (const char* sensor : {"ir0", "ir9", "wheel0_velocity"}) {
    const std::string s = sensor;
    const double gain = (res.number("final_" + s) - res.number("random_" + s)) /
                        (res.number("best_" + s) - res.number("random_" + s));
    EXPECT_GT(gain, 0.6) << s;
  }
  EXPECT_EQ(res.number("demons_beating_random"), 8.0);
  EXPECT_EQ(res.number("frozen_demons"), 0.0);
  EXPECT_FALSE(std::isnan(res.number("onpolicy_steps_wheel0_velocity")));
  for (const char* file : {"report.md", "learning_curves.csv", "evaluation_runs.csv", "summary.csv",
                           "upper_bound_runs.csv", "policy_headings.csv"})
    EXPECT_TRUE(std::filesystem::exists(dir + "/" + file)) << file;
}

}  // namespace
}  // namespace horde
