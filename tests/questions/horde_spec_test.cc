// HordeSpec built in code, as the bench and the engine's tests build it:
// fill_dependencies orders the demons and finds cycles; validate accepts a
// consistent spec and names the part of an inconsistent one; the look-ups and
// SourceLocation::str.
#include "horde/questions/horde_spec.h"

#include <gtest/gtest.h>

#include <string>

namespace horde {
namespace {

Expression Signal(std::size_t i, const std::string& name) {
  Expression e;
  e.kind = Expression::Kind::kSignal;
  e.index = i;
  e.text = name;
  return e;
}

Expression Demon(std::size_t i, const std::string& name) {
  Expression e;
  e.kind = Expression::Kind::kDemon;
  e.index = i;
  e.text = name;
  return e;
}

Expression Formula(const std::string& text, std::vector<std::size_t> signals,
                   std::vector<std::size_t> demons) {
  Expression e;
  e.kind = Expression::Kind::kFormula;
  e.text = text;
  e.signals = std::move(signals);
  e.demons = std::move(demons);
  return e;
}

// Two sensors, one derived signal, a tile coder and a bias, two policies,
// three demons: "v" (td over x), "w" (reads v), "q" (gq, greedy-able).
HordeSpec Spec() {
  HordeSpec s;
  s.actions = {"left", "right"};
  s.signals.push_back({.name = "x", .sensor = "x"});
  s.signals.push_back({.name = "y", .sensor = "y_col"});
  s.signals.push_back({.name = "s", .formula = Formula("x + y", {0, 1}, {})});
  FeatureSetSpec fs;
  fs.name = "f";
  fs.config.num_inputs = 3;
  TileCoderConfig t;
  t.inputs = {{.index = 0, .min = 0, .max = 1, .tiles = 4},
              {.index = 2, .min = 0, .max = 2, .tiles = 4}};
  t.num_tilings = 4;
  fs.config.components = {t, BiasConfig{}, LastActionConfig{.num_actions = 2}};
  fs.shared = {false, false, true};
  s.feature_sets.push_back(fs);
  PolicySpec left{.name = "left", .probabilities = {1, 0}};
  PolicySpec greedy{
      .name = "greedy_q", .kind = PolicySpec::Kind::kEpsilonGreedy, .demon = 2, .epsilon = 0.1};
  s.policies = {left, greedy};
  s.behaviour = 0;
  DemonSpec v;
  v.name = "v";
  v.policy = 0;
  v.cumulant = Signal(0, "x");
  v.gamma = Expression::constant(0.9);
  v.learner = {.algorithm = "td", .params = {.alpha = 0.1}};
  DemonSpec w = v;
  w.name = "w";
  w.cumulant = Formula("2 * v + y", {1}, {0});
  w.policy = 1;  // greedy in q
  DemonSpec q = v;
  q.name = "q";
  q.values = DemonSpec::Values::kAction;
  q.learner = {.algorithm = "gq", .params = {.alpha = 0.1, .alpha_h = 0.01}};
  s.demons = {v, w, q};
  return s;
}

TEST(HordeSpec, SourceLocationStr) {
  EXPECT_EQ((SourceLocation{.file = "a.toml", .line = 3, .column = 7}).str(), "a.toml:3:7");
  EXPECT_EQ((SourceLocation{.file = "a.toml", .line = 3}).str(), "a.toml:3");
  EXPECT_EQ((SourceLocation{.file = "a.toml"}).str(), "a.toml");
  EXPECT_EQ((SourceLocation{.line = 3, .column = 7}).str(), "3:7");
  EXPECT_EQ(SourceLocation{}.str(), "");
}

TEST(HordeSpec, LookUps) {
  const HordeSpec s = Spec();
  EXPECT_EQ(s.find_signal("y"), 1u);
  EXPECT_EQ(s.find_signal("nope"), kNone);
  EXPECT_EQ(s.find_policy("greedy_q"), 1u);
  EXPECT_EQ(s.find_feature_set("f"), 0u);
  EXPECT_EQ(s.find_demon("q"), 2u);
  EXPECT_EQ(s.find_action("right"), 1u);
  EXPECT_EQ(s.find_action("up"), kNone);
  EXPECT_EQ(s.sensor_signals(), (std::vector<std::size_t>{0, 1}));
}

TEST(HordeSpec, FillDependenciesThenValidate) {
  HordeSpec s = Spec();
  EXPECT_FALSE(validate(s).ok());  // no demon_order yet
  ASSERT_TRUE(fill_dependencies(&s).ok());
  EXPECT_TRUE(s.demons[0].depends_on.empty());
  EXPECT_EQ(s.demons[1].depends_on, (std::vector<std::size_t>{0, 2}));  // v, and q via its policy
  EXPECT_EQ(s.demon_order, (std::vector<std::size_t>{0, 2, 1}));
  const Status st = validate(s);
  EXPECT_TRUE(st.ok()) << st.message();
}

TEST(HordeSpec, FillDependenciesFindsCycles) {
  HordeSpec s = Spec();
  s.demons[0].terminal = Demon(1, "w");  // v reads w, w reads v
  s.demons[0].where = {.file = "h.toml", .line = 4, .column = 1};
  const Status st = fill_dependencies(&s);
  EXPECT_EQ(st.message(), "h.toml:4:1: dependency cycle: demon \"v\" -> \"w\" -> \"v\"");
  HordeSpec self = Spec();
  self.demons[2].gamma = Formula("0.5 * q", {}, {2});
  EXPECT_NE(fill_dependencies(&self).message().find("demon \"q\" depends on itself"),
            std::string::npos);
}

TEST(HordeSpec, FeatureSetLayout) {
  const HordeSpec s = Spec();
  const Result<FeatureSetLayout> l = feature_set_layout(s.feature_sets[0]);
  ASSERT_TRUE(l.ok()) << l.status().message();
  // Joint over x (4 tiles + edge) and s (4 + edge), 4 tilings: 4 * 5 * 5 = 100.
  EXPECT_EQ(l.value().size, 100u + 1 + 2);
  EXPECT_EQ(l.value().stacked_size, 101u);
  EXPECT_EQ(l.value().shared_size, 2u);
  EXPECT_EQ(l.value().phi_size(2), 204u);
  EXPECT_EQ(l.value().max_active, 6u);
  FeatureSetSpec bad = s.feature_sets[0];
  bad.shared.pop_back();
  EXPECT_FALSE(feature_set_layout(bad).ok());
}

// Breaks a filled, valid spec with `edit` and expects validate to say `words`.
template <typename Edit>
void ExpectInvalid(Edit edit, const std::string& words) {
  HordeSpec s = Spec();
  ASSERT_TRUE(fill_dependencies(&s).ok());
  edit(s);
  const Status st = validate(s);
  ASSERT_FALSE(st.ok()) << "valid, but expected: " << words;
  EXPECT_NE(st.message().find(words), std::string::npos) << st.message();
}

TEST(HordeSpec, ValidateNamesWhatIsWrong) {
  ExpectInvalid([](HordeSpec& s) { s.time_step = 0; }, "time_step");
  ExpectInvalid([](HordeSpec& s) { s.actions.clear(); }, "no actions");
  ExpectInvalid([](HordeSpec& s) { s.actions[1] = "left"; }, "action \"left\" is named twice");
  ExpectInvalid([](HordeSpec& s) { s.signals[1].name = "x"; }, "signal \"x\": is defined twice");
  ExpectInvalid([](HordeSpec& s) { s.signals[1].name = "a-b"; }, "not a valid name");
  ExpectInvalid([](HordeSpec& s) { s.signals[1].sensor = "x"; }, "sensor channel \"x\"");
  ExpectInvalid([](HordeSpec& s) { s.signals[2].formula = Formula("x + z", {0}, {}); },
                "signal \"s\": formula: formula \"x + z\" reads \"z\"");
  ExpectInvalid(
      [](HordeSpec& s) {
        s.signals[0].formula = Formula("y", {1}, {});
        s.signals[0].sensor.clear();
      },
      "signal \"x\": formula: signals lists index 1");
  ExpectInvalid([](HordeSpec& s) { s.signals[2].formula = Formula("x +", {0}, {}); },
                "formula \"x +\"");
  ExpectInvalid([](HordeSpec& s) { s.feature_sets[0].config.num_inputs = 2; },
                "feature set \"f\": config.num_inputs is 2");
  ExpectInvalid([](HordeSpec& s) { s.feature_sets[0].shared = {true}; }, "shared has 1 entries");
  ExpectInvalid(
      [](HordeSpec& s) {
        std::get<LastActionConfig>(s.feature_sets[0].config.components[2]).num_actions = 3;
      },
      "last-action component has 3 actions");
  ExpectInvalid([](HordeSpec& s) { s.policies[0].probabilities = {0.5, 0.6}; }, "sum to");
  ExpectInvalid([](HordeSpec& s) { s.policies[0].probabilities = {1}; },
                "1 probabilities for 2 actions");
  ExpectInvalid([](HordeSpec& s) { s.policies[1].demon = 0; }, "which learns state values");
  ExpectInvalid([](HordeSpec& s) { s.policies[1].demon = 7; }, "demon index 7 is out of range");
  ExpectInvalid([](HordeSpec& s) { s.behaviour = 5; }, "behaviour");
  ExpectInvalid([](HordeSpec& s) { s.demons[1].name = "x"; }, "has the name of a signal");
  ExpectInvalid([](HordeSpec& s) { s.demons[1].feature_set = 1; }, "feature set index 1");
  ExpectInvalid([](HordeSpec& s) { s.demons[0].policy = kNone; }, "policy index");
  ExpectInvalid([](HordeSpec& s) { s.demons[0].gamma = Expression::constant(1.5); }, "gamma 1.5");
  ExpectInvalid([](HordeSpec& s) { s.demons[0].cumulant = Signal(3, "?"); }, "signal index 3");
  ExpectInvalid([](HordeSpec& s) { s.demons[0].cumulant = Demon(0, "v"); }, "demon index 0");
  ExpectInvalid([](HordeSpec& s) { s.demons[0].learner.algorithm = "nope"; }, "unknown algorithm");
  ExpectInvalid([](HordeSpec& s) { s.demons[0].learner.params.alpha = 0; }, "alpha");
  ExpectInvalid([](HordeSpec& s) { s.demons[0].learner.algorithm = "greedy-gq"; },
                "learns action values");
  ExpectInvalid([](HordeSpec& s) { s.demons[2].learner.algorithm = "td"; }, "needs gq");
  ExpectInvalid(
      [](HordeSpec& s) {
        s.demons[2].kind = DemonSpec::Kind::kControl;
        s.demons[2].policy = kNone;
        s.demons[2].learner.algorithm = "gtd";
      },
      "cannot learn a control demon");
  ExpectInvalid([](HordeSpec& s) { s.demons[2].kind = DemonSpec::Kind::kControl; },
                "a control demon has no target policy");
  ExpectInvalid([](HordeSpec& s) { s.demons[1].depends_on = {0}; }, "depends_on does not list");
  ExpectInvalid([](HordeSpec& s) { s.demon_order = {0, 1, 2}; }, "before demon \"q\"");
  ExpectInvalid([](HordeSpec& s) { s.demon_order = {0, 0, 1}; }, "not a permutation");
  ExpectInvalid([](HordeSpec& s) { s.demons[1].cumulant = Formula("2 * v + y", {1}, {}); },
                "reads \"v\", which is not among");
}

TEST(HordeSpec, AControlDemonIsValid) {
  HordeSpec s = Spec();
  s.demons[2].kind = DemonSpec::Kind::kControl;
  s.demons[2].policy = kNone;
  s.demons[2].learner.algorithm = "greedy-gq";
  ASSERT_TRUE(fill_dependencies(&s).ok());
  const Status st = validate(s);
  EXPECT_TRUE(st.ok()) << st.message();
}

}  // namespace
}  // namespace horde
