// Loading horde files that are right (docs/horde-file.md): every kind of
// expression, policy, feature component and demon lands in the HordeSpec with
// the right kind, indices and values; generators expand in order with the
// right names; demon_order respects dependencies; a horde of 6000 generated
// demons loads quickly. The shipped examples: horde_file_examples_test.cc.
#include "horde/questions/horde_file.h"

#include <gtest/gtest.h>

#include <set>
#include <string>
#include <variant>

#include "horde/features/feature_set.h"

namespace horde {
namespace {

const std::string kHeader = R"TOML([clock]
step = 0.25

[actions]
names = ["a", "b", "c"]

[[signal]]
name = "x"
[[signal]]
name = "y"
sensor = "y_column"
missing = "hold"
[[signal]]
name = "xy"
formula = "x * y"

[[feature_set]]
name = "f"
  [[feature_set.component]]
  type = "tiles"
  inputs = [{ signal = "x", min = 0, max = 1, tiles = 4 }, { signal = "y", min = -1, max = 1, tiles = 2, wrap = true }]
  tilings = 2
  [[feature_set.component]]
  type = "last_action"
  shared = true
  [[feature_set.component]]
  type = "bias"

[[policy]]
name = "pa"
action = "b"
[[policy]]
name = "mix"
probabilities = { a = 0.25, c = 0.75 }
[[policy]]
name = "seek"
weights = { a = "x > y", c = 1 }
[[policy]]
name = "random"
uniform = true

[behaviour]
policy = "random"
)TOML";

HordeSpec Load(const std::string& text) {
  Result<HordeSpec> r = parse_horde_file(text, "t.toml");
  EXPECT_TRUE(r.ok()) << r.status().message();
  if (!r.ok()) return {};
  EXPECT_TRUE(validate(r.value()).ok()) << validate(r.value()).message();
  return std::move(r).value();
}

// "t.toml:L:C" of the first `needle` in `text`, `offset` characters into it.
std::string PositionOf(const std::string& text, const std::string& needle, std::size_t offset = 0) {
  const std::size_t p = text.find(needle) + offset;
  const std::size_t nl = text.rfind('\n', p - 1);
  const auto line =
      1 + std::count(text.begin(), text.begin() + static_cast<std::ptrdiff_t>(p), '\n');
  return "t.toml:" + std::to_string(line) + ":" +
         std::to_string(nl == std::string::npos ? p + 1 : p - nl);
}

TEST(HordeFile, TheHeaderLoads) {
  const HordeSpec s = Load(kHeader);
  EXPECT_EQ(s.file, "t.toml");
  EXPECT_DOUBLE_EQ(s.time_step, 0.25);
  EXPECT_EQ(s.actions, (std::vector<std::string>{"a", "b", "c"}));
  ASSERT_EQ(s.signals.size(), 3u);
  EXPECT_EQ(s.signals[0].sensor, "x");
  EXPECT_EQ(s.signals[0].missing, MissingPolicy::kSkip);
  EXPECT_EQ(s.signals[1].sensor, "y_column");
  EXPECT_EQ(s.signals[1].missing, MissingPolicy::kHold);
  EXPECT_TRUE(s.signals[2].derived());
  EXPECT_EQ(s.signals[2].formula.kind, Expression::Kind::kFormula);
  EXPECT_EQ(s.signals[2].formula.signals, (std::vector<std::size_t>{0, 1}));
  EXPECT_EQ(s.signals[2].where.str(), PositionOf(kHeader, "[[signal]]\nname = \"xy\""));
  EXPECT_EQ(s.sensor_signals(), (std::vector<std::size_t>{0, 1}));
  EXPECT_EQ(s.behaviour, 3u);
  EXPECT_TRUE(s.demons.empty());
  EXPECT_FALSE(s.engine.double_precision);
}

TEST(HordeFile, FeatureSetsResolveSignalsAndShareComponents) {
  const HordeSpec s = Load(kHeader);
  ASSERT_EQ(s.feature_sets.size(), 1u);
  const FeatureSetSpec& fs = s.feature_sets[0];
  EXPECT_EQ(fs.config.num_inputs, 3u);
  ASSERT_EQ(fs.config.components.size(), 3u);
  EXPECT_EQ(fs.shared, (std::vector<bool>{false, true, false}));
  const auto& tiles = std::get<TileCoderConfig>(fs.config.components[0]);
  ASSERT_EQ(tiles.inputs.size(), 2u);
  EXPECT_EQ(tiles.inputs[0].index, 0u);
  EXPECT_EQ(tiles.inputs[1].index, 1u);
  EXPECT_DOUBLE_EQ(tiles.inputs[1].min, -1.0);
  EXPECT_EQ(tiles.inputs[1].tiles, 2);
  EXPECT_TRUE(tiles.inputs[1].wrap);
  EXPECT_EQ(tiles.num_tilings, 2);
  EXPECT_EQ(tiles.layout, TilingLayout::kJoint);
  EXPECT_EQ(tiles.backend, TileBackend::kIHT);
  EXPECT_EQ(std::get<LastActionConfig>(fs.config.components[1]).num_actions, 3);
  EXPECT_TRUE(std::holds_alternative<BiasConfig>(fs.config.components[2]));
  // x: 5 reachable tiles, y wraps: 2; joint over 2 tilings: 2 * 5 * 2 = 20.
  const Result<FeatureSetLayout> l = feature_set_layout(fs);
  ASSERT_TRUE(l.ok()) << l.status().message();
  EXPECT_EQ(l.value().size, 20u + 3 + 1);
  EXPECT_EQ(l.value().stacked_size, 21u);
  EXPECT_EQ(l.value().shared_size, 3u);
  EXPECT_EQ(l.value().phi_size(3), 3u * 21 + 3);
  EXPECT_EQ(l.value().stacked_max_active, 3u);
  EXPECT_EQ(l.value().shared_max_active, 1u);
}

TEST(HordeFile, HashedTilesAndIndependentLayout) {
  const HordeSpec s = Load(R"TOML(
[actions]
names = ["a"]
[[signal]]
name = "x"
[[feature_set]]
name = "h"
  [[feature_set.component]]
  type = "tiles"
  inputs = [{ signal = "x", min = 0, max = 1, tiles = 4 }]
  tilings = 8
  layout = "independent"
  backend = "hashed"
  memory = 4096
  seed = 7
)TOML");
  const auto& t = std::get<TileCoderConfig>(s.feature_sets[0].config.components[0]);
  EXPECT_EQ(t.layout, TilingLayout::kIndependent);
  EXPECT_EQ(t.backend, TileBackend::kHashed);
  EXPECT_EQ(t.memory_size, 4096u);
  EXPECT_EQ(t.hash_seed, 7u);
  EXPECT_EQ(s.behaviour, kNone);
}

TEST(HordeFile, PolicyKinds) {
  const HordeSpec s = Load(kHeader + R"TOML(
[[policy]]
name = "g"
greedy = "q"
[[policy]]
name = "eg"
greedy = "q"
epsilon = 0.1
[[policy]]
name = "soft"
greedy = "q"
temperature = 0.5

[[demon]]
name = "q"
policy = "pa"
features = "f"
values = "action"
cumulant = 1
gamma = 0.5
learner = { algorithm = "gq", alpha = 0.1, alpha_h = 0.01 }
)TOML");
  ASSERT_EQ(s.policies.size(), 7u);
  const PolicySpec& pa = s.policies[s.find_policy("pa")];
  EXPECT_EQ(pa.kind, PolicySpec::Kind::kFixed);
  EXPECT_EQ(pa.probabilities, (std::vector<double>{0, 1, 0}));
  const PolicySpec& mix = s.policies[s.find_policy("mix")];
  EXPECT_EQ(mix.probabilities, (std::vector<double>{0.25, 0, 0.75}));
  const PolicySpec& seek = s.policies[s.find_policy("seek")];
  EXPECT_EQ(seek.kind, PolicySpec::Kind::kFormula);
  ASSERT_EQ(seek.weights.size(), 3u);
  EXPECT_EQ(seek.weights[0].kind, Expression::Kind::kFormula);
  EXPECT_EQ(seek.weights[0].signals, (std::vector<std::size_t>{0, 1}));
  EXPECT_EQ(seek.weights[1].kind, Expression::Kind::kConstant);
  EXPECT_EQ(seek.weights[1].value, 0.0);
  EXPECT_EQ(seek.weights[2].value, 1.0);
  const PolicySpec& random = s.policies[s.find_policy("random")];
  EXPECT_EQ(random.probabilities, (std::vector<double>(3, 1.0 / 3)));
  const PolicySpec& g = s.policies[s.find_policy("g")];
  EXPECT_EQ(g.kind, PolicySpec::Kind::kGreedy);
  EXPECT_EQ(g.demon, 0u);
  const PolicySpec& eg = s.policies[s.find_policy("eg")];
  EXPECT_EQ(eg.kind, PolicySpec::Kind::kEpsilonGreedy);
  EXPECT_DOUBLE_EQ(eg.epsilon, 0.1);
  const PolicySpec& soft = s.policies[s.find_policy("soft")];
  EXPECT_EQ(soft.kind, PolicySpec::Kind::kSoftmax);
  EXPECT_DOUBLE_EQ(soft.temperature, 0.5);
}

TEST(HordeFile, ExpressionKinds) {
  const std::string text = kHeader + R"TOML(
[[demon]]
name = "base"
policy = "mix"
features = "f"
cumulant = "x"
gamma = "0.9"
terminal = 2
lambda = " 1 - 1/4 "
learner = { algorithm = "gtd", alpha = 0.1, eta = 0.5 }

[[demon]]
name = "reader"
policy = "seek"
features = "f"
cumulant = "base"
gamma = "0.9 * (x < 0.5)"
terminal = "base + xy"
lambda = 0
learner = { algorithm = "td", alpha = 0.1, trace = { kind = "dense" } }
returns = "importance"
return_weight_cap = 4
output = false
)TOML";
  const HordeSpec s = Load(text);
  ASSERT_EQ(s.demons.size(), 2u);
  const DemonSpec& b = s.demons[0];
  EXPECT_EQ(b.kind, DemonSpec::Kind::kPrediction);
  EXPECT_EQ(b.values, DemonSpec::Values::kState);
  EXPECT_EQ(b.policy, s.find_policy("mix"));
  EXPECT_EQ(b.feature_set, 0u);
  EXPECT_EQ(b.cumulant.kind, Expression::Kind::kSignal);
  EXPECT_EQ(b.cumulant.index, 0u);
  EXPECT_EQ(b.gamma.kind, Expression::Kind::kConstant);
  EXPECT_DOUBLE_EQ(b.gamma.value, 0.9);
  EXPECT_EQ(b.gamma.text, "0.9");
  EXPECT_EQ(b.terminal.kind, Expression::Kind::kConstant);
  EXPECT_DOUBLE_EQ(b.terminal.value, 2.0);
  EXPECT_EQ(b.terminal.text, "2");
  // A formula without variables is folded; its text stays as written.
  EXPECT_EQ(b.lambda.kind, Expression::Kind::kConstant);
  EXPECT_DOUBLE_EQ(b.lambda.value, 0.75);
  EXPECT_EQ(b.lambda.text, " 1 - 1/4 ");
  EXPECT_EQ(b.learner.algorithm, "gtd");
  EXPECT_DOUBLE_EQ(b.learner.params.alpha, 0.1);
  EXPECT_DOUBLE_EQ(b.learner.params.alpha_h, 0.05);  // eta * alpha
  EXPECT_EQ(b.returns, OffPolicyReturn::kMatchedOnly);
  EXPECT_TRUE(b.output);
  EXPECT_TRUE(b.depends_on.empty());
  EXPECT_EQ(b.where.str(), PositionOf(text, "[[demon]]\nname = \"base\""));
  EXPECT_EQ(b.gamma.where.str(), PositionOf(text, "gamma = \"0.9\"", 8));

  const DemonSpec& r = s.demons[1];
  EXPECT_EQ(r.cumulant.kind, Expression::Kind::kDemon);
  EXPECT_EQ(r.cumulant.index, 0u);
  EXPECT_EQ(r.gamma.kind, Expression::Kind::kFormula);
  EXPECT_EQ(r.gamma.text, "0.9 * (x < 0.5)");
  EXPECT_EQ(r.gamma.signals, (std::vector<std::size_t>{0}));
  EXPECT_TRUE(r.gamma.demons.empty());
  EXPECT_EQ(r.terminal.kind, Expression::Kind::kFormula);
  EXPECT_EQ(r.terminal.signals, (std::vector<std::size_t>{2}));
  EXPECT_EQ(r.terminal.demons, (std::vector<std::size_t>{0}));
  EXPECT_EQ(r.learner.trace.kind, TraceOptions::Kind::kDense);
  EXPECT_EQ(r.returns, OffPolicyReturn::kImportanceSampled);
  EXPECT_DOUBLE_EQ(r.return_weight_cap, 4.0);
  EXPECT_FALSE(r.output);
  EXPECT_EQ(r.depends_on, (std::vector<std::size_t>{0}));
}

TEST(HordeFile, ADemonDependingOnALaterOneComesAfterItInDemonOrder) {
  const HordeSpec s = Load(kHeader + R"TOML(
[[demon]]
name = "first"
policy = "pa"
features = "f"
cumulant = "2 * second"
gamma = 0
learner = { algorithm = "td", alpha = 0.1 }
[[demon]]
name = "second"
policy = "pa"
features = "f"
cumulant = 1
gamma = 0
learner = { algorithm = "td", alpha = 0.1 }
[[demon]]
name = "third"
policy = "g"
features = "f"
values = "action"
cumulant = 1
gamma = 0
learner = { algorithm = "gq", alpha = 0.1, alpha_h = 0.01 }
[[control]]
name = "boss"
features = "f"
cumulant = "first + y"
gamma = 0.9
learner = { algorithm = "greedy-gq", alpha = 0.1, alpha_h = 0.001 }
[[policy]]
name = "g"
greedy = "boss"
)TOML");
  ASSERT_EQ(s.demons.size(), 4u);
  EXPECT_EQ(s.demons[0].depends_on, (std::vector<std::size_t>{1}));
  EXPECT_EQ(s.demons[2].depends_on, (std::vector<std::size_t>{3}));  // through its policy
  EXPECT_EQ(s.demons[3].depends_on, (std::vector<std::size_t>{0}));
  EXPECT_EQ(s.demons[3].kind, DemonSpec::Kind::kControl);
  EXPECT_EQ(s.demons[3].values, DemonSpec::Values::kAction);
  EXPECT_EQ(s.demons[3].policy, kNone);
  // second, then first (reads second), then boss (reads first), then third.
  EXPECT_EQ(s.demon_order, (std::vector<std::size_t>{1, 0, 3, 2}));
}

TEST(HordeFile, IndependentDemonsKeepFileOrder) {
  std::string text = kHeader;
  for (const char* n : {"d3", "d1", "d2"})
    text += std::string("[[demon]]\nname = \"") + n +
            "\"\npolicy = \"pa\"\nfeatures = \"f\"\ncumulant = 1\ngamma = 0\n"
            "learner = { algorithm = \"td\", alpha = 0.1 }\n";
  const HordeSpec s = Load(text);
  EXPECT_EQ(s.demons[0].name, "d3");
  EXPECT_EQ(s.demon_order, (std::vector<std::size_t>{0, 1, 2}));
}

TEST(HordeFile, GeneratorExpansionOrderNamesAndValues) {
  const std::string text = kHeader + R"TOML(
[[demon]]
name = "before"
policy = "pa"
features = "f"
cumulant = 1
gamma = 0
learner = { algorithm = "td", alpha = 0.1 }

[[generate]]
each = { s = ["x", "xy"], g = [0.0, 0.9] }
  [generate.demon]
  name = "{s}_at_{g}"
  policy = "pa"
  features = "f"
  cumulant = "{s}"
  gamma = "{g}"
  lambda = "{g} / 2"
  learner = { algorithm = "td", alpha = "{g}1" }

[[control]]
name = "after"
features = "f"
cumulant = "x_at_0_9"
gamma = 0.5
learner = { algorithm = "q", alpha = 0.1 }

[[generate]]
each = { T = [1, 10], s = "@sensors" }
  [generate.demon]
  name = "t{T}_{s}"
  policy = "random"
  features = "f"
  cumulant = "{s}"
  gamma = "1 - 1/{T}"
  learner = { algorithm = "td", alpha = 0.1 }
)TOML";
  const HordeSpec s = Load(text);
  std::vector<std::string> names;
  for (const DemonSpec& d : s.demons) names.push_back(d.name);
  EXPECT_EQ(names,
            (std::vector<std::string>{"before", "x_at_0_0", "x_at_0_9", "xy_at_0_0", "xy_at_0_9",
                                      "after", "t1_x", "t1_y", "t10_x", "t10_y"}));
  const DemonSpec& d = s.demons[4];  // xy_at_0.9
  EXPECT_EQ(d.cumulant.kind, Expression::Kind::kSignal);
  EXPECT_EQ(d.cumulant.index, 2u);
  EXPECT_EQ(d.gamma.kind, Expression::Kind::kConstant);
  EXPECT_DOUBLE_EQ(d.gamma.value, 0.9);
  EXPECT_DOUBLE_EQ(d.lambda.value, 0.45);
  EXPECT_EQ(d.lambda.text, "0.9 / 2");
  EXPECT_DOUBLE_EQ(d.learner.params.alpha, 0.91);  // "{g}1" -> "0.91"
  // Generated demons are at their template.
  EXPECT_EQ(d.where.str(), PositionOf(text, "[generate.demon]\n  name = \"{s}_at_{g}\""));
  EXPECT_EQ(s.demons[5].cumulant.kind, Expression::Kind::kDemon);
  EXPECT_EQ(s.demons[5].cumulant.index, 2u);
  EXPECT_DOUBLE_EQ(s.demons[6].gamma.value, 0.0);
  EXPECT_DOUBLE_EQ(s.demons[8].gamma.value, 0.9);
  EXPECT_EQ(s.demons[9].cumulant.index, 1u);  // y; the derived xy is no sensor
}

TEST(HordeFile, SignalsGeneratorIncludesDerivedSignals) {
  const HordeSpec s = Load(kHeader + R"TOML(
[[generate]]
each = { s = "@signals" }
  [generate.demon]
  name = "v_{s}"
  policy = "pa"
  features = "f"
  cumulant = "{s}"
  gamma = 0.5
  learner = { algorithm = "td", alpha = 0.1 }
)TOML");
  ASSERT_EQ(s.demons.size(), 3u);
  EXPECT_EQ(s.demons[2].name, "v_xy");
}

TEST(HordeFile, EngineSection) {
  const HordeSpec s = Load(
      "[engine]\nprecision = \"double\"\ndivergence_threshold = 1e9\n"
      "return_epsilon = 0.01\nreturn_horizon = 500\nonline_returns = false\n" +
      kHeader);
  EXPECT_TRUE(s.engine.double_precision);
  EXPECT_DOUBLE_EQ(s.engine.divergence_threshold, 1e9);
  EXPECT_DOUBLE_EQ(s.engine.return_epsilon, 0.01);
  EXPECT_EQ(s.engine.return_horizon, 500u);
  EXPECT_FALSE(s.engine.online_returns);
}

TEST(HordeFile, LearnerParametersAndAliases) {
  const HordeSpec s = Load(kHeader + R"TOML(
[[demon]]
name = "v"
policy = "pa"
features = "f"
cumulant = 1
gamma = 0.5
learner = { algorithm = "vtrace", alpha = 0.1, rho_bar = 2, c_bar = 0.5 }
[[demon]]
name = "t"
policy = "pa"
features = "f"
cumulant = 1
gamma = 0.5
learner = { algorithm = "tdc", alpha = 0.1, alpha_h = 0.2, trace = { threshold = 0, max_entries = 64 } }
[[control]]
name = "es"
features = "f"
cumulant = 1
gamma = 0.5
learner = { algorithm = "expected-sarsa", alpha = 0.1, epsilon = 0.2 }
)TOML");
  EXPECT_DOUBLE_EQ(s.demons[0].learner.params.rho_bar, 2.0);
  EXPECT_DOUBLE_EQ(s.demons[0].learner.params.c_bar, 0.5);
  EXPECT_EQ(s.demons[1].learner.algorithm, "gtd");  // the canonical name
  EXPECT_DOUBLE_EQ(s.demons[1].learner.params.alpha_h, 0.2);
  EXPECT_EQ(s.demons[1].learner.trace.threshold, 0.0);
  EXPECT_EQ(s.demons[1].learner.trace.max_entries, 64u);
  EXPECT_DOUBLE_EQ(s.demons[2].learner.params.epsilon, 0.2);
}

TEST(HordeFile, SixThousandGeneratedDemonsLoadQuickly) {
  std::string text = "[actions]\nnames = [\"a\"]\n";
  std::string inputs;
  for (int i = 0; i < 100; ++i) {
    text += "[[signal]]\nname = \"s" + std::to_string(i) + "\"\n";
    inputs += (i ? ", " : "") + std::string("{ signal = \"s") + std::to_string(i) +
              "\", min = 0, max = 1, tiles = 4 }";
  }
  std::string gammas;
  for (int g = 1; g <= 60; ++g) gammas += (g > 1 ? ", " : "") + std::to_string(g);
  text += "[[feature_set]]\nname = \"f\"\n[[feature_set.component]]\ntype = \"tiles\"\ninputs = [" +
          inputs + "]\ntilings = 4\nlayout = \"independent\"\n" +
          "[[policy]]\nname = \"p\"\nuniform = true\n[behaviour]\npolicy = \"p\"\n"
          "[[generate]]\neach = { s = \"@sensors\", T = [" +
          gammas +
          "] }\n[generate.demon]\n"
          "name = \"{s}_{T}\"\npolicy = \"p\"\nfeatures = \"f\"\ncumulant = \"{s}\"\n"
          "gamma = \"1 - 1/{T}\"\nlambda = 0.9\nlearner = { algorithm = \"td\", alpha = 0.01 }\n";
  const HordeSpec s = Load(text);  // (its cost is measured in docs/performance.md)
  EXPECT_EQ(s.demons.size(), 6000u);
  EXPECT_EQ(s.demons.back().name, "s99_60");
}

}  // namespace
}  // namespace horde
