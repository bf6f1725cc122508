// The shipped horde files, examples/hordes/ (docs/horde-file.md, "Worked
// examples"): the Horde paper's demons (Sutton et al. 2011, section 5) and
// nexting load and validate with the paper's kinds, parameters and feature
// counts (6148 for the spinning demons, 27,675 for the light seeker).
#include <gtest/gtest.h>

#include <filesystem>
#include <set>
#include <string>
#include <variant>

#include "horde/engine/horde.h"
#include "horde/questions/horde_file.h"

namespace horde {
namespace {

std::string ExamplePath(const std::string& name) {
  std::filesystem::path p(HORDE_SOURCE_DIR);
  return (p / "examples" / "hordes" / name).string();
}

HordeSpec LoadExample(const std::string& name) {
  Result<HordeSpec> r = load_horde_file(ExamplePath(name));
  EXPECT_TRUE(r.ok()) << r.status().message();
  if (!r.ok()) return {};
  EXPECT_TRUE(validate(r.value()).ok()) << validate(r.value()).message();
  return std::move(r).value();
}

TEST(HordeFileExamples, EveryShippedExampleLoadsAndValidates) {
  std::size_t n = 0;
  for (const auto& entry :
       std::filesystem::directory_iterator(std::string(HORDE_SOURCE_DIR) + "/examples/hordes")) {
    if (entry.path().extension() != ".toml") continue;
    SCOPED_TRACE(entry.path().string());
    const HordeSpec s = LoadExample(entry.path().filename().string());
    EXPECT_FALSE(s.demons.empty());
    ++n;
  }
  EXPECT_GE(n, 5u);
}

// The engine takes every example: the spec and the engine agree.
TEST(HordeFileExamples, TheEngineBuildsEveryExample) {
  for (const char* name : {"time_to_obstacle.toml", "time_to_stop.toml", "spinning_control.toml",
                           "light_seeking.toml", "nexting.toml"}) {
    SCOPED_TRACE(name);
    const HordeSpec s = LoadExample(name);
    const Result<std::unique_ptr<Horde>> h = Horde::create(s);
    ASSERT_TRUE(h.ok()) << h.status().message();
    EXPECT_EQ(h.value()->n_demons(), s.demons.size());
    EXPECT_EQ(h.value()->sensors().size(), s.sensor_signals().size());
  }
}

TEST(HordeFileExamples, TimeToObstacle) {
  const HordeSpec s = LoadExample("time_to_obstacle.toml");
  ASSERT_EQ(s.demons.size(), 1u);
  const DemonSpec& d = s.demons[0];
  EXPECT_EQ(d.kind, DemonSpec::Kind::kPrediction);
  EXPECT_EQ(d.values, DemonSpec::Values::kAction);
  EXPECT_EQ(s.policies[d.policy].probabilities, (std::vector<double>{1, 0, 0}));
  EXPECT_EQ(d.learner.algorithm, "gq");
  EXPECT_DOUBLE_EQ(d.learner.params.alpha, 0.3);
  EXPECT_DOUBLE_EQ(d.learner.params.alpha_h, 1e-5);
  EXPECT_DOUBLE_EQ(d.lambda.value, 0.4);
  EXPECT_DOUBLE_EQ(d.cumulant.value, 1.0);
  EXPECT_EQ(d.gamma.kind, Expression::Kind::kFormula);
  EXPECT_EQ(d.gamma.signals, (std::vector<std::size_t>{0}));
  const auto& t = std::get<TileCoderConfig>(s.feature_sets[0].config.components[0]);
  EXPECT_EQ(t.num_tilings, 1);
  EXPECT_EQ(t.inputs[0].tiles, 26);
  const FeatureSetLayout l = feature_set_layout(s.feature_sets[0]).value();
  EXPECT_EQ(l.size, 26u);
  EXPECT_EQ(l.phi_size(3), 78u);
  EXPECT_EQ(s.behaviour, s.find_policy("to_the_wall_and_back"));
  EXPECT_NE(s.behaviour, kNone);
  EXPECT_DOUBLE_EQ(s.time_step, 0.03);
}

TEST(HordeFileExamples, TimeToStop) {
  const HordeSpec s = LoadExample("time_to_stop.toml");
  ASSERT_EQ(s.demons.size(), 1u);
  const DemonSpec& d = s.demons[0];
  EXPECT_EQ(s.actions[s.policies[d.policy].probabilities[1] == 1.0 ? 1 : 0], "stop");
  EXPECT_DOUBLE_EQ(d.lambda.value, 0.1);
  EXPECT_DOUBLE_EQ(d.learner.params.alpha, 0.1);
  EXPECT_DOUBLE_EQ(d.learner.params.alpha_h, 0.001);
  EXPECT_EQ(feature_set_layout(s.feature_sets[0]).value().size, 8u);
}

TEST(HordeFileExamples, SpinningControl) {
  const HordeSpec s = LoadExample("spinning_control.toml");
  ASSERT_EQ(s.demons.size(), 8u);
  const std::vector<std::string> sensors = {
      "ir0", "ir3", "ir6", "ir9", "mag_x", "wheel0_velocity", "thermal0", "beacon"};
  for (std::size_t k = 0; k < 8; ++k) {
    const DemonSpec& d = s.demons[k];
    EXPECT_EQ(d.name, "max_" + sensors[k]);
    EXPECT_EQ(d.kind, DemonSpec::Kind::kControl);
    EXPECT_EQ(d.values, DemonSpec::Values::kAction);
    EXPECT_EQ(d.policy, kNone);
    EXPECT_EQ(d.cumulant.kind, Expression::Kind::kSignal);
    EXPECT_EQ(d.cumulant.index, k);
    EXPECT_DOUBLE_EQ(d.gamma.value, 0.98);
    EXPECT_DOUBLE_EQ(d.lambda.value, 0.4);
    EXPECT_EQ(d.learner.algorithm, "greedy-gq");
    EXPECT_DOUBLE_EQ(d.learner.params.alpha, 0.1);
    EXPECT_DOUBLE_EQ(d.learner.params.alpha_h, 0.001);
  }
  const FeatureSetLayout l = feature_set_layout(s.feature_sets[0]).value();
  EXPECT_EQ(l.stacked_size, 2048u);  // 4 x 8^3 tiles
  EXPECT_EQ(l.shared_size, 4u);      // 3 previous-action features + 1 bias
  EXPECT_EQ(l.phi_size(s.actions.size()), 6148u);
  EXPECT_EQ(l.stacked_max_active + l.shared_max_active, 6u);
  const PolicySpec& follow = s.policies[s.find_policy("follow_ir0")];
  EXPECT_EQ(follow.kind, PolicySpec::Kind::kGreedy);
  EXPECT_EQ(follow.demon, 0u);
}

TEST(HordeFileExamples, LightSeeking) {
  const HordeSpec s = LoadExample("light_seeking.toml");
  EXPECT_EQ(s.actions.size(), 27u);
  EXPECT_EQ(std::set<std::string>(s.actions.begin(), s.actions.end()).size(), 27u);
  EXPECT_EQ(s.actions.front(), "+10/+10/+10");
  EXPECT_EQ(s.actions.back(), "0/0/0");
  ASSERT_EQ(s.demons.size(), 1u);
  const DemonSpec& d = s.demons[0];
  EXPECT_EQ(d.kind, DemonSpec::Kind::kControl);
  EXPECT_DOUBLE_EQ(d.gamma.value, 0.9);
  EXPECT_EQ(d.cumulant.kind, Expression::Kind::kSignal);
  EXPECT_EQ(s.signals[d.cumulant.index].name, "light0_scaled");
  const auto& t = std::get<TileCoderConfig>(s.feature_sets[0].config.components[0]);
  EXPECT_EQ(t.num_tilings, 32);
  EXPECT_EQ(t.layout, TilingLayout::kIndependent);
  EXPECT_EQ(t.inputs.size(), 4u);
  const FeatureSetLayout l = feature_set_layout(s.feature_sets[0]).value();
  EXPECT_EQ(l.phi_size(27), 27675u);      // 27 x (32 x 4 x 8 + 1)
  EXPECT_EQ(l.stacked_max_active, 129u);  // 32 x 4 + 1
  EXPECT_EQ(s.behaviour, s.find_policy("random"));
  EXPECT_EQ(s.policies[s.find_policy("seek")].demon, 0u);
}

TEST(HordeFileExamples, Nexting) {
  const HordeSpec s = LoadExample("nexting.toml");
  const std::size_t n_sensors = s.sensor_signals().size();
  EXPECT_EQ(n_sensors, 8u);
  ASSERT_EQ(s.demons.size(), n_sensors * 6);
  const double gammas[] = {0.0, 0.5, 0.8, 0.9, 0.95, 0.98};
  const int timescales[] = {1, 2, 5, 10, 20, 50};
  for (std::size_t i = 0; i < n_sensors; ++i)
    for (std::size_t j = 0; j < 6; ++j) {
      const DemonSpec& d = s.demons[i * 6 + j];
      EXPECT_EQ(d.name, s.signals[i].name + "_in_" + std::to_string(timescales[j]));
      EXPECT_EQ(d.cumulant.kind, Expression::Kind::kSignal);
      EXPECT_EQ(d.cumulant.index, i);
      EXPECT_EQ(d.gamma.kind, Expression::Kind::kConstant);
      EXPECT_NEAR(d.gamma.value, gammas[j], 1e-15);
      EXPECT_DOUBLE_EQ(d.lambda.value, 0.9);
      EXPECT_EQ(d.learner.algorithm, "td");
      EXPECT_EQ(d.policy, s.behaviour);
      EXPECT_EQ(d.returns, OffPolicyReturn::kOnPolicy);
    }
  EXPECT_EQ(s.signals[0].missing, MissingPolicy::kHold);
}

}  // namespace
}  // namespace horde
