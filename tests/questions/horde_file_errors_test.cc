// Every error a horde file can have (docs/horde-file.md): each message starts
// with the exact "file:line:column: " of the offending key or value, computed
// here from the test's text, and says what is wrong in words a test can find.
#include <gtest/gtest.h>

#include <initializer_list>
#include <string>
#include <string_view>

#include "horde/questions/horde_file.h"

namespace horde {
namespace {

// Signals x, y; actions a, b; feature set f; policies pa (always a), random.
const std::string kHeader = R"TOML([actions]
names = ["a", "b"]

[[signal]]
name = "x"
[[signal]]
name = "y"

[[feature_set]]
name = "f"
  [[feature_set.component]]
  type = "tiles"
  inputs = [{ signal = "x", min = 0, max = 1, tiles = 4 }]
  tilings = 2
  [[feature_set.component]]
  type = "bias"

[[policy]]
name = "pa"
action = "a"
[[policy]]
name = "random"
uniform = true

[behaviour]
policy = "random"
)TOML";

// A valid prediction demon called `name` with `extra` lines added.
std::string Demon(const std::string& name, const std::string& extra = "",
                  const std::string& learner = "{ algorithm = \"td\", alpha = 0.1 }") {
  return "\n[[demon]]\nname = \"" + name + "\"\npolicy = \"pa\"\nfeatures = \"f\"\n" + extra +
         (extra.find("cumulant") == std::string::npos ? "cumulant = 1\n" : "") +
         (extra.find("gamma") == std::string::npos ? "gamma = 0.9\n" : "") +
         (extra.find("learner") == std::string::npos ? "learner = " + learner + "\n" : "");
}

// "t.toml:L:C: " for the `nth` occurrence of `needle` in `text`, moved
// `offset` characters into it.
std::string At(const std::string& text, std::string_view needle, std::size_t offset = 0,
               int nth = 0) {
  std::size_t p = text.find(needle);
  for (int i = 0; i < nth && p != std::string::npos; ++i) p = text.find(needle, p + 1);
  EXPECT_NE(p, std::string::npos) << "no \"" << needle << "\" in the test text";
  if (p == std::string::npos) return "?";
  p += offset;
  const std::size_t line_start = text.rfind('\n', p == 0 ? 0 : p - 1);
  const std::size_t column = line_start == std::string::npos || p == 0 ? p + 1 : p - line_start;
  const std::size_t line =
      1 + static_cast<std::size_t>(
              std::count(text.begin(), text.begin() + static_cast<std::ptrdiff_t>(p), '\n'));
  return "t.toml:" + std::to_string(line) + ":" + std::to_string(column) + ": ";
}

// Loads `text`, expects an error that starts with `prefix` and contains every
// one of `words`.
void ExpectError(const std::string& text, const std::string& prefix,
                 std::initializer_list<std::string_view> words) {
  const Result<HordeSpec> r = parse_horde_file(text, "t.toml");
  ASSERT_FALSE(r.ok()) << "loaded, but expected an error starting " << prefix;
  const std::string& msg = r.status().message();
  EXPECT_EQ(r.status().code(), Status::Code::kInvalidArgument);
  EXPECT_TRUE(msg.starts_with(prefix)) << "message: " << msg << "\nexpected prefix: " << prefix;
  for (std::string_view w : words)
    EXPECT_NE(msg.find(w), std::string::npos) << "no \"" << w << "\" in: " << msg;
}

TEST(HordeFileErrors, TheHeaderAndADemonLoad) {
  const Result<HordeSpec> r = parse_horde_file(kHeader + Demon("d"), "t.toml");
  ASSERT_TRUE(r.ok()) << r.status().message();
}

TEST(HordeFileErrors, TomlSyntaxErrorHasTomlPlusPlusPosition) {
  const std::string text = kHeader + "\n[[demon]]\nname = \"d\"\ngamma = 0.9.1\n";
  ExpectError(text, At(text, "0.9.1", 3), {"TOML syntax error"});
  const std::string dup = "[actions]\nnames = [\"a\"]\nnames = [\"b\"]\n";
  ExpectError(dup, At(dup, "[\"b\"]"), {"TOML syntax error", "names"});
  const std::string open = "[actions]\nnames = [\"a\"\n";
  const Result<HordeSpec> r = parse_horde_file(open, "t.toml");
  ASSERT_FALSE(r.ok());
  EXPECT_TRUE(r.status().message().starts_with("t.toml:")) << r.status().message();
}

TEST(HordeFileErrors, UnknownTopLevelKey) {
  const std::string text = kHeader + "\n[[demons]]\nname = \"d\"\n";
  ExpectError(
      text, At(text, "[[demons]]", 2),
      {"unknown key \"demons\" in the horde file", "did you mean \"demon\"", "expected one of"});
}

TEST(HordeFileErrors, UnknownKeyInADemon) {
  const std::string text = kHeader + Demon("d", "gama = 0.9\n");
  ExpectError(text, At(text, "gama"),
              {"unknown key \"gama\" in demon \"d\"", "did you mean \"gamma\"", "expected one of",
               "cumulant"});
}

TEST(HordeFileErrors, UnknownKeyInEngineClockSignalPolicyComponentLearnerTrace) {
  {
    const std::string text = "[engine]\nprecison = \"double\"\n" + kHeader;
    ExpectError(text, At(text, "precison"), {"unknown key \"precison\" in [engine]", "precision"});
  }
  {
    const std::string text = "[clock]\nsteps = 0.1\n" + kHeader;
    ExpectError(text, At(text, "steps"), {"unknown key \"steps\" in [clock]"});
  }
  {
    const std::string text = kHeader + "[[signal]]\nname = \"z\"\nmising = \"hold\"\n";
    ExpectError(text, At(text, "mising"), {"unknown key \"mising\" in signal \"z\"", "missing"});
  }
  {
    const std::string text = kHeader + "[[policy]]\nname = \"p\"\naction = \"a\"\nepsilonn = 1\n";
    ExpectError(text, At(text, "epsilonn"), {"unknown key \"epsilonn\" in policy \"p\""});
  }
  {
    std::string text = kHeader;
    text.replace(text.find("  tilings = 2"), 0, "  tilling = 2\n");
    ExpectError(text, At(text, "tilling", 0),
                {"unknown key \"tilling\" in feature set \"f\" component 0 (tiles)", "tilings"});
  }
  {
    const std::string text = kHeader + Demon("d", "", "{ algorithm = \"td\", alpah = 0.1 }");
    ExpectError(text, At(text, "alpah"), {"unknown key \"alpah\" in demon \"d\" learner", "alpha"});
  }
  {
    const std::string text = kHeader + Demon("d", "",
                                             "{ algorithm = \"td\", alpha = 0.1, "
                                             "trace = { kind = \"dense\", size = 3 } }");
    ExpectError(text, At(text, "size"), {"unknown key \"size\"", "trace", "max_entries"});
  }
}

TEST(HordeFileErrors, WrongTypes) {
  {
    const std::string text = kHeader + Demon("d", "gamma = [0.9]\n");
    ExpectError(text, At(text, "[0.9]"),
                {"demon \"d\": gamma: expected a number or a string, got an array"});
  }
  {
    const std::string text = "[actions]\nnames = \"a\"\n";
    ExpectError(text, At(text, "\"a\""), {"[actions]: names: expected an array, got a string"});
  }
  {
    const std::string text = kHeader + Demon("d", "output = 1\n");
    ExpectError(text, At(text, "1\n", 0, 0), {"output: expected a boolean"});
  }
  {
    std::string text = kHeader;
    text.replace(text.find("tilings = 2"), 11, "tilings = 2.0");
    ExpectError(text, At(text, "2.0"), {"tilings: expected an integer, got a float"});
  }
  {
    const std::string text = kHeader + Demon("d", "learner = \"td\"\n");
    ExpectError(text, At(text, "\"td\"\n"), {"learner: expected a table, got a string"});
  }
  {
    const std::string text = kHeader + "[signal]\nname = \"z\"\n";
    // [signal] after [[signal]] is a TOML error already.
    const Result<HordeSpec> r = parse_horde_file(text, "t.toml");
    EXPECT_FALSE(r.ok());
  }
  {
    const std::string text = "[actions]\nnames = [\"a\"]\n[demon]\nname = \"d\"\n";
    ExpectError(text, At(text, "[demon]"),
                {"demon: expected an array of tables ([[demon]]), got a table"});
  }
}

TEST(HordeFileErrors, UnknownSignalInAFormulaIsAtTheVariable) {
  const std::string text = kHeader + Demon("d", "gamma = \"0.9 * (xx < 200)\"\n");
  ExpectError(text, At(text, "xx < 200"),
              {"demon \"d\": gamma: unknown signal or demon \"xx\"", "did you mean \"x\"",
               "signals are: \"x\", \"y\""});
}

TEST(HordeFileErrors, UnknownSignalAsAPlainNameAndInATileInput) {
  {
    const std::string text = kHeader + Demon("d", "cumulant = \"  zz\"\n");
    ExpectError(text, At(text, "zz\""), {"cumulant: unknown signal or demon \"zz\""});
  }
  {
    std::string text = kHeader;
    text.replace(text.find("signal = \"x\""), 12, "signal = \"q\"");
    ExpectError(text, At(text, "\"q\""), {"input 0: signal: unknown signal \"q\"", "signals are"});
  }
}

TEST(HordeFileErrors, UnknownPolicyFeatureSetActionDemonLearner) {
  {
    std::string text = kHeader + Demon("d");
    text.replace(text.find("policy = \"pa\"\nfeatures"), 13, "policy = \"pb\"");
    ExpectError(text, At(text, "\"pb\""),
                {"demon \"d\": policy: unknown policy \"pb\"", "did you mean \"pa\"",
                 "policies are: \"pa\", \"random\""});
  }
  {
    std::string text = kHeader + Demon("d");
    text.replace(text.find("features = \"f\""), 14, "features = \"g\"");
    ExpectError(text, At(text, "\"g\""), {"features: unknown feature set \"g\"", "\"f\""});
  }
  {
    const std::string text = kHeader + "[[policy]]\nname = \"p\"\naction = \"c\"\n";
    ExpectError(text, At(text, "\"c\""),
                {"policy \"p\": action: unknown action \"c\"", "actions are: \"a\", \"b\""});
  }
  {
    const std::string text =
        kHeader + "[[policy]]\nname = \"p\"\nprobabilities = { a = 0.5, bb = 0.5 }\n";
    ExpectError(text, At(text, "bb"),
                {"probabilities: unknown action \"bb\"", "did you mean \"b\""});
  }
  {
    const std::string text =
        kHeader + "[[policy]]\nname = \"p\"\ngreedy = \"nobody\"\n" + Demon("d");
    ExpectError(text, At(text, "\"nobody\""),
                {"policy \"p\": greedy: unknown demon \"nobody\"", "\"d\""});
  }
  {
    const std::string text = kHeader + Demon("d", "", "{ algorithm = \"gtdd\", alpha = 0.1 }");
    ExpectError(text, At(text, "\"gtdd\""),
                {"learner: algorithm: unknown learner \"gtdd\"", "did you mean \"gtd\"",
                 "\"td\", \"gtd\""});
  }
  {
    const std::string text = "[actions]\nnames = [\"a\"]\n[behaviour]\npolicy = \"p\"\n";
    ExpectError(text, At(text, "\"p\""), {"[behaviour]: policy: unknown policy \"p\""});
  }
}

TEST(HordeFileErrors, BadLearnerParameterIsAtTheParameter) {
  const std::string text =
      kHeader + Demon("d", "", "{ algorithm = \"gtd\", alpha = -0.1, eta = 0.1 }");
  ExpectError(text, At(text, "-0.1"), {"learner: alpha: parameter alpha = -0.1 is out of range"});
  const std::string eta =
      kHeader + Demon("d", "", "{ algorithm = \"etdb\", alpha = 0.1, beta = 2 }");
  ExpectError(eta, At(eta, "2 }"), {"beta: parameter beta = 2 is out of range", "[0, 1]"});
  const std::string missing = kHeader + Demon("d", "", "{ algorithm = \"gtd\", alpha_h = 0.1 }");
  ExpectError(missing, At(missing, "{ algorithm = \"gtd\""),
              {"demon \"d\" learner: missing required key \"alpha\""});
}

// A learner with second weights h needs their step size: alpha_h = 0 would
// keep h at zero and learn as TD without a word.
TEST(HordeFileErrors, AGradientLearnerWithoutTheStepSizeOfH) {
  for (const std::string algorithm : {"gtd", "gtd2", "htd"}) {
    const std::string text =
        kHeader + Demon("gradient", "", "{ algorithm = \"" + algorithm + "\", alpha = 0.1 }");
    ExpectError(text, At(text, "{ algorithm"),
                {"demon \"gradient\" learner: algorithm " + algorithm +
                 " needs the step size of h: give eta (alpha_h = eta * alpha) or alpha_h"});
  }
  const std::string gq =
      kHeader + Demon("q", "values = \"action\"\n", "{ algorithm = \"gq\", alpha = 0.1 }");
  ExpectError(gq, At(gq, "{ algorithm"), {"demon \"q\" learner: algorithm gq needs the step size"});
  // Either key is enough.
  EXPECT_TRUE(parse_horde_file(kHeader + Demon("d", "",
                                               "{ algorithm = \"gtd\", alpha = 0.1, "
                                               "eta = 0.5 }"),
                               "t.toml")
                  .ok());
  EXPECT_TRUE(parse_horde_file(kHeader + Demon("d", "",
                                               "{ algorithm = \"gtd\", alpha = 0.1, "
                                               "alpha_h = 0 }"),
                               "t.toml")
                  .ok());
}

TEST(HordeFileErrors, ALearnerParameterTheLearnerDoesNotRead) {
  const std::string text =
      kHeader + Demon("d", "", "{ algorithm = \"td\", alpha = 0.1, alpha_h = 0.01 }");
  ExpectError(text, At(text, "0.01"),
              {"learner: alpha_h: learner \"td\" does not read alpha_h; it reads: alpha"});
  const std::string eta = kHeader + Demon("d", "", "{ algorithm = \"td\", alpha = 0.1, eta = 2 }");
  ExpectError(eta, At(eta, "2 }"),
              {"eta: eta sets alpha_h = eta * alpha", "does not read alpha_h"});
  const std::string both =
      kHeader + Demon("d", "", "{ algorithm = \"gtd\", alpha = 0.1, alpha_h = 0.1, eta = 2 }");
  ExpectError(both, At(both, "2 }"), {"eta: give alpha_h or eta"});
  const std::string abtd =
      kHeader + Demon("d", "", "{ algorithm = \"abtd\", alpha = 0.1, beta = 0.5 }");
  ExpectError(abtd, At(abtd, "0.5 }"),
              {"does not read beta; it reads: alpha, zeta, psi0, psi_max"});
}

TEST(HordeFileErrors, DependencyCycleOfTwoDemons) {
  const std::string text =
      kHeader + Demon("a", "cumulant = \"b\"\n") + Demon("b", "cumulant = \"2 * a\"\n");
  ExpectError(text, At(text, "[[demon]]\nname = \"a\""),
              {"dependency cycle: demon \"a\" -> \"b\" -> \"a\""});
}

TEST(HordeFileErrors, DependencyCycleOfThreeDemonsStartsAtTheFirstInFileOrder) {
  // z reads a but is on no cycle; the cycle a -> b -> c -> a is reported from a.
  const std::string text = kHeader + Demon("z", "cumulant = \"a\"\n") +
                           Demon("a", "terminal = \"b\"\n") + Demon("b", "gamma = \"0.5 * c\"\n") +
                           Demon("c", "cumulant = \"a + x\"\n");
  ExpectError(text, At(text, "[[demon]]\nname = \"a\""),
              {"dependency cycle: demon \"a\" -> \"b\" -> \"c\" -> \"a\""});
}

TEST(HordeFileErrors, DependencyCycleThroughAGreedyPolicy) {
  // q follows greedy(p_demon); p_demon's cumulant reads q.
  const std::string text =
      kHeader + "[[policy]]\nname = \"g\"\ngreedy = \"pd\"\n" +
      "\n[[demon]]\nname = \"q\"\npolicy = \"g\"\nfeatures = \"f\"\nvalues = \"action\"\n"
      "cumulant = 1\ngamma = 0.9\nlearner = { algorithm = \"gq\", alpha = 0.1, alpha_h = 0.01 }\n"
      "\n[[control]]\nname = \"pd\"\nfeatures = \"f\"\ncumulant = \"q\"\ngamma = 0.9\n"
      "learner = { algorithm = \"greedy-gq\", alpha = 0.1, alpha_h = 0.01 }\n";
  ExpectError(text, At(text, "[[demon]]\nname = \"q\""),
              {"dependency cycle: demon \"q\" -> \"pd\" -> \"q\""});
}

TEST(HordeFileErrors, ADemonMayNotReadItself) {
  const std::string text = kHeader + Demon("d", "gamma = \"0.9 * (d < 1)\"\n");
  ExpectError(text, At(text, "\"0.9 * (d < 1)\""),
              {"demon \"d\": gamma: a demon may not read its own value"});
  const std::string plain = kHeader + Demon("d", "terminal = \"d\"\n");
  ExpectError(plain, At(plain, "\"d\"\n", 0, 1), {"terminal: a demon may not read its own value"});
}

TEST(HordeFileErrors, ADemonMayNotFollowAGreedyPolicyOfItself) {
  std::string text =
      kHeader + "[[policy]]\nname = \"g\"\ngreedy = \"d\"\n" +
      Demon("d", "values = \"action\"\n", "{ algorithm = \"gq\", alpha = 0.1, alpha_h = 0.01 }");
  text.replace(text.find("policy = \"pa\"\nfeatures"), 13, "policy = \"g\"");
  ExpectError(
      text, At(text, "\"g\"\nfeatures"),
      {"demon \"d\": policy: policy \"g\" is greedy in this demon's own values", "[[control]]"});
}

TEST(HordeFileErrors, FormulaSyntaxErrorIsAtMuParsersPosition) {
  const std::string text = kHeader + Demon("d", "gamma = \"0.9 * (x < )\"\n");
  // muParser: "Unexpected parenthesis" at the ')' (position 11 of the text).
  ExpectError(text, At(text, ")\"\n"),
              {"demon \"d\": gamma: formula \"0.9 * (x < )\"", "parenthesis"});
  const std::string open = kHeader + Demon("d", "cumulant = \"(x + 1\"\n");
  ExpectError(open, At(open, "(x + 1\"", 6), {"cumulant: formula \"(x + 1\"", "parenthesis"});
  const std::string assign = kHeader + Demon("d", "cumulant = \"x = 1\"\n");
  ExpectError(assign, At(assign, "= 1\"\n"), {"'=' assigns", "'=='"});
  const std::string func = kHeader + Demon("d", "cumulant = \"foo(x)\"\n");
  ExpectError(func, At(func, "(x)\""), {"cumulant: formula \"foo(x)\""});
}

TEST(HordeFileErrors, ASignalFormulaMayReadOnlyEarlierSignals) {
  std::string text = kHeader;
  text.replace(text.find("[[signal]]\nname = \"x\""), 0,
               "[[signal]]\nname = \"w\"\nformula = \"2 * y\"\n");
  ExpectError(
      text, At(text, "y\"\n"),
      {"signal \"w\": formula: signal \"y\" is defined after this one", "only earlier signals"});
  const std::string demon =
      kHeader + "[[signal]]\nname = \"v\"\nformula = \"d + 1\"\n" + Demon("d");
  ExpectError(demon, At(demon, "d + 1"),
              {"signal \"v\": formula: a signal's formula may read only "
               "signals, not demon \"d\""});
  const std::string both = kHeader + "[[signal]]\nname = \"v\"\nsensor = \"v\"\nformula = \"x\"\n";
  ExpectError(both, At(both, "\"v\"\nformula"), {"either a sensor or a formula"});
}

TEST(HordeFileErrors, PolicyWeightsMayReadOnlySignals) {
  const std::string text =
      kHeader + "[[policy]]\nname = \"p\"\nweights = { a = \"x > 0.5\", b = \"d\" }\n" + Demon("d");
  ExpectError(text, At(text, "d\" }"),
              {"policy \"p\": weights.b: a policy's weight may read only signals"});
  const std::string neg = kHeader + "[[policy]]\nname = \"p\"\nweights = { a = -1 }\n";
  ExpectError(neg, At(neg, "-1"), {"weights.a: a weight must be >= 0"});
  const std::string zero = kHeader + "[[policy]]\nname = \"p\"\nweights = { a = 0 }\n";
  ExpectError(zero, At(zero, "{ a = 0 }"), {"every weight is 0"});
}

TEST(HordeFileErrors, DuplicateNames) {
  {
    const std::string text = kHeader + "[[signal]]\nname = \"x\"\n";
    ExpectError(text, At(text, "\"x\"\n", 0, 1),
                {"signal \"x\": name: signal \"x\" is already defined at t.toml:4:1"});
  }
  {
    const std::string text = kHeader + Demon("d") + Demon("d");
    ExpectError(text, At(text, "\"d\"\npolicy", 0, 1),
                {"demon \"d\": name: demon \"d\" is already defined at " +
                 At(text, "\"d\"\npolicy").substr(0, At(text, "\"d\"\npolicy").size() - 2)});
  }
  {
    const std::string text = kHeader + Demon("y");
    ExpectError(text, At(text, "\"y\"\npolicy"),
                {"demon \"y\": name: \"y\" already names a signal"});
  }
  {
    const std::string text = kHeader + "[[policy]]\nname = \"pa\"\nuniform = true\n";
    ExpectError(text, At(text, "\"pa\"", 0, 1), {"policy \"pa\" is already defined"});
  }
  {
    std::string text =
        kHeader + "[[feature_set]]\nname = \"f\"\n[[feature_set.component]]\ntype = \"bias\"\n";
    ExpectError(text, At(text, "\"f\"\n[[feature_set.component]]"),
                {"feature set \"f\" is already defined"});
  }
  {
    const std::string text = "[actions]\nnames = [\"a\", \"b\", \"a\"]\n";
    ExpectError(text, At(text, "\"a\"", 0, 1), {"action \"a\" is named twice"});
  }
  {
    const std::string text = kHeader + "[[signal]]\nname = \"z\"\nsensor = \"x\"\n";
    ExpectError(text, At(text, "\"x\"\n", 0, 1),
                {"sensor channel \"x\" is already read by signal \"x\""});
  }
}

TEST(HordeFileErrors, NamesMustBeIdentifiers) {
  {
    const std::string text = kHeader + "[[signal]]\nname = \"ir-front\"\n";
    ExpectError(text, At(text, "\"ir-front\""),
                {"signal \"ir-front\": name: \"ir-front\" is not a valid name"});
  }
  {
    const std::string text = kHeader + Demon("1d");
    ExpectError(text, At(text, "\"1d\""), {"demon \"1d\": name: \"1d\" is not a valid name"});
  }
  {
    const std::string text = kHeader + "[[signal]]\nname = \"sin\"\n";
    ExpectError(text, At(text, "\"sin\""), {"muParser function or constant"});
  }
}

TEST(HordeFileErrors, ProbabilitiesMustSumToOne) {
  const std::string text =
      kHeader + "[[policy]]\nname = \"p\"\nprobabilities = { a = 0.5, b = 0.4 }\n";
  ExpectError(text, At(text, "{ a = 0.5"),
              {"policy \"p\": probabilities: the probabilities sum to 0.9, not 1"});
  const std::string range = kHeader + "[[policy]]\nname = \"p\"\nprobabilities = { a = 1.5 }\n";
  ExpectError(range, At(range, "1.5"), {"probabilities.a: expected a probability in [0, 1]"});
  const std::string forms = kHeader + "[[policy]]\nname = \"p\"\naction = \"a\"\nuniform = true\n";
  ExpectError(forms, At(forms, "[[policy]]\nname = \"p\""), {"give exactly one of action"});
}

TEST(HordeFileErrors, AGreedyPolicyNeedsAnActionValueDemon) {
  const std::string text = kHeader + "[[policy]]\nname = \"g\"\ngreedy = \"d\"\n" + Demon("d");
  ExpectError(text, At(text, "\"d\"\n\n"),
              {"policy \"g\": greedy: demon \"d\" learns state values",
               "values = \"action\", or a [[control]] demon"});
  const std::string eps = kHeader + "[[policy]]\nname = \"g\"\ngreedy = \"d\"\nepsilon = 1.5\n";
  ExpectError(eps, At(eps, "1.5"), {"epsilon: expected a number in [0, 1]"});
  const std::string both =
      kHeader + "[[policy]]\nname = \"g\"\ngreedy = \"d\"\nepsilon = 0.1\ntemperature = 1\n";
  ExpectError(both, At(both, "temperature = 1", 14),
              {"give epsilon (epsilon-greedy) or temperature (softmax), not both"});
  const std::string temp = kHeader + "[[policy]]\nname = \"p\"\naction = \"a\"\ntemperature = 1\n";
  ExpectError(temp, At(temp, "temperature = 1", 14),
              {"only a greedy policy takes epsilon or temperature"});
}

TEST(HordeFileErrors, LearnerKindsMatchDemonKinds) {
  const std::string control =
      kHeader +
      "[[control]]\nname = \"c\"\nfeatures = \"f\"\ncumulant = \"x\"\ngamma = 0.9\n"
      "learner = { algorithm = \"td\", alpha = 0.1 }\n";
  ExpectError(
      control, At(control, "\"td\""),
      {"control demon \"c\" learner: algorithm: \"td\" is a prediction learner", "greedy-gq"});
  std::string gq = control;
  gq.replace(gq.find("\"td\", alpha = 0.1"), 17, "\"gq\", alpha = 0.1, alpha_h = 0.1");
  ExpectError(gq, At(gq, "\"gq\""),
              {"\"gq\" learns the action values of a given target policy", "greedy-gq"});
  std::string sarsa = control;
  sarsa.replace(sarsa.find("\"td\""), 4, "\"sarsa\"");
  ExpectError(sarsa, At(sarsa, "\"sarsa\""),
              {"sarsa learns from the next action", "expected-sarsa"});
  const std::string state =
      kHeader + Demon("d", "", "{ algorithm = \"greedy-gq\", alpha = 0.1, alpha_h = 0.1 }");
  ExpectError(state, At(state, "\"greedy-gq\""),
              {"learns action values, but the demon has values = \"state\""});
  const std::string action = kHeader + Demon("d", "values = \"action\"\n");
  ExpectError(action, At(action, "\"td\""),
              {"values = \"action\" and a given target policy needs the learner gq"});
  const std::string control_policy =
      kHeader + "[[control]]\nname = \"c\"\npolicy = \"pa\"\nfeatures = \"f\"\n";
  ExpectError(control_policy, At(control_policy, "\"pa\"\nfeatures"),
              {"control demon \"c\": policy: a control demon's target policy is greedy"});
}

TEST(HordeFileErrors, MissingRequiredKeys) {
  {
    std::string text = kHeader + Demon("d");
    text.replace(text.find("cumulant = 1\n"), 13, "");
    ExpectError(text, At(text, "[[demon]]"), {"demon \"d\": missing required key \"cumulant\""});
  }
  {
    std::string text = kHeader + Demon("d");
    text.replace(text.find("features = \"f\"\n"), 15, "");
    ExpectError(text, At(text, "[[demon]]"), {"missing required key \"features\""});
  }
  {
    std::string text = kHeader + Demon("d");
    text.replace(text.find("policy = \"pa\"\nfeatures"), 14, "");
    ExpectError(text, At(text, "[[demon]]"), {"missing required key \"policy\""});
  }
  {
    const std::string text = "[clock]\nstep = 0.1\n";
    ExpectError(text, "t.toml:1:1: ", {"the horde file: missing required key \"actions\""});
  }
  {
    const std::string text = kHeader + "[[signal]]\nsensor = \"s\"\n";
    ExpectError(text, At(text, "[[signal]]\nsensor"), {"signal: missing required key \"name\""});
  }
  {
    std::string text = kHeader;
    text.replace(text.find("min = 0, "), 9, "");
    ExpectError(text, At(text, "{ signal = \"x\""), {"input 0: missing required key \"min\""});
  }
  {
    const std::string text = kHeader + "[[feature_set]]\nname = \"g\"\n";
    ExpectError(text, At(text, "[[feature_set]]\nname = \"g\""),
                {"missing required key \"component\""});
  }
}

TEST(HordeFileErrors, GeneratorWithAnUnknownTemplateVariable) {
  const std::string text = kHeader +
                           "\n[[generate]]\neach = { s = [\"x\", \"y\"] }\n  [generate.demon]\n"
                           "  name = \"{s}_d\"\n  policy = \"pa\"\n  features = \"f\"\n"
                           "  cumulant = \"{ss}\"\n  gamma = 0.9\n"
                           "  learner = { algorithm = \"td\", alpha = 0.1 }\n";
  ExpectError(text, At(text, "{ss}"),
              {"demon \"x_d\" (generated with s = \"x\"): unknown template variable \"ss\"",
               "did you mean \"s\"", "variables are: s"});
}

TEST(HordeFileErrors, GeneratorProblems) {
  const std::string unused = kHeader +
                             "\n[[generate]]\neach = { s = [\"x\"], g = [0.5] }\n[generate.demon]\n"
                             "name = \"{s}_d\"\n";
  ExpectError(unused, At(unused, "\"{s}_d\""), {"does not use the variable \"g\""});
  const std::string empty =
      kHeader + "\n[[generate]]\neach = { s = [] }\n[generate.demon]\nname = \"{s}\"\n";
  ExpectError(empty, At(empty, "[]"), {"generator: each.s: the list is empty"});
  const std::string at =
      kHeader + "\n[[generate]]\neach = { s = \"@sensor\" }\n[generate.demon]\nname = \"{s}\"\n";
  ExpectError(at, At(at, "\"@sensor\""), {"expected a list, \"@sensors\" or \"@signals\""});
  const std::string two =
      kHeader +
      "\n[[generate]]\neach = { s = [\"x\"] }\n[generate.demon]\nname = \"{s}\"\n"
      "[generate.control]\nname = \"{s}\"\n";
  ExpectError(two, At(two, "[[generate]]"), {"exactly one template"});
  const std::string brace =
      kHeader +
      "\n[[generate]]\neach = { s = [\"x\"] }\n[generate.demon]\n"
      "name = \"{s}_d\"\npolicy = \"pa\"\nfeatures = \"f\"\ncumulant = \"{s\"\n";
  ExpectError(brace, At(brace, "{s\"\n"), {"'{' without '}'"});
  // A generated demon whose name clashes with a signal.
  const std::string clash =
      kHeader + "\n[[generate]]\neach = { s = [\"x\"] }\n[generate.demon]\nname = \"{s}\"\n";
  ExpectError(clash, At(clash, "\"{s}\""),
              {"demon \"x\" (generated with s = \"x\"): name: \"x\" already names a signal"});
}

TEST(HordeFileErrors, TileCoderErrorsSurfaceAtTheComponent) {
  std::string text = kHeader;
  // 2001^3 tiles of one joint tiling exceed what an IHT can index exactly.
  const std::string inputs = "inputs = [{ signal = \"x\", min = 0, max = 1, tiles = 4 }]";
  text.replace(
      text.find(inputs), inputs.size(),
      "inputs = [{ signal = \"x\", min = 0, max = 1, tiles = 2000 }, { signal = \"y\", min "
      "= 0, max = 1, tiles = 2000 }, { signal = \"x\", min = 0, max = 2, tiles = 2000 }]");
  ExpectError(text, At(text, "[[feature_set.component]]\n  type = \"tiles\""),
              {"feature set \"f\" component 0 (tiles): the exact number of tiles exceeds"});
  std::string hashed = kHeader;
  hashed.replace(hashed.find("tilings = 2"), 11, "tilings = 2\n  backend = \"hashed\"");
  ExpectError(hashed, At(hashed, "[[feature_set.component]]\n  type = \"tiles\""),
              {"missing required key \"memory\""});
  std::string range = kHeader;
  range.replace(range.find("max = 1,"), 8, "max = 0,");
  ExpectError(range, At(range, "0, tiles"), {"input 0: max: expected max > min"});
  std::string type = kHeader;
  type.replace(type.find("\"bias\""), 6, "\"biass\"");
  ExpectError(type, At(type, "\"biass\""),
              {"type: expected one of \"tiles\", \"signals\", \"bias\", \"last_action\""});
  // A linear "signals" component: an unknown signal, a signal listed twice.
  std::string sig = kHeader;
  sig.replace(sig.find("type = \"bias\""), 13, "type = \"signals\"\n  signals = [\"x\", \"zz\"]");
  ExpectError(sig, At(sig, "\"zz\""), {"(signals): unknown signal \"zz\""});
  std::string twice = kHeader;
  twice.replace(twice.find("type = \"bias\""), 13,
                "type = \"signals\"\n  signals = [\"x\", \"y\", \"x\"]");
  ExpectError(twice, At(twice, "\"x\"]"), {"signal \"x\" is listed twice"});
}

TEST(HordeFileErrors, ValueRanges) {
  {
    const std::string text = kHeader + Demon("d", "gamma = 1.5\n");
    ExpectError(text, At(text, "1.5"), {"gamma: expected a value in [0, 1], got 1.5"});
  }
  {
    const std::string text = kHeader + Demon("d", "lambda = \"2 * 1\"\n");
    ExpectError(text, At(text, "\"2 * 1\""), {"lambda: expected a value in [0, 1], got 2"});
  }
  {
    const std::string text = kHeader + Demon("d", "cumulant = \"1/0\"\n");
    ExpectError(text, At(text, "\"1/0\""), {"reads no variable and is inf"});
  }
  {
    const std::string text = kHeader + Demon("d", "cumulant = inf\n");
    ExpectError(text, At(text, "inf"), {"expected a finite number"});
  }
  {
    const std::string text = "[clock]\nstep = 0\n" + kHeader;
    ExpectError(text, At(text, "0\n"), {"[clock]: step: expected seconds per step > 0"});
  }
  {
    const std::string text = "[engine]\nprecision = \"half\"\n" + kHeader;
    ExpectError(text, At(text, "\"half\""),
                {"precision: expected one of \"float\", \"double\", got \"half\""});
  }
  {
    const std::string text = "[engine]\nreturn_epsilon = 1\n" + kHeader;
    ExpectError(text, At(text, "1\n"), {"return_epsilon: expected a number in (0, 1)"});
  }
  {
    const std::string text = kHeader + Demon("d", "returns = \"all\"\n");
    ExpectError(text, At(text, "\"all\""),
                {"returns: expected one of \"matched\", \"importance\", \"on-policy\""});
  }
  {
    const std::string text = kHeader + Demon("d", "return_weight_cap = 2\n");
    ExpectError(text, At(text, "return_weight_cap = 2", 20),
                {"only returns = \"importance\" takes a weight cap"});
  }
  {
    const std::string text =
        kHeader + Demon("d", "", "{ algorithm = \"td\", alpha = 0.1, trace = { threshold = -1 } }");
    ExpectError(text, At(text, "{ threshold"), {"trace"});
  }
}

TEST(HordeFileErrors, MissingFileIsAnIOError) {
  const Result<HordeSpec> r = load_horde_file("/nonexistent/horde.toml");
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), Status::Code::kIOError);
  EXPECT_TRUE(r.status().message().starts_with("/nonexistent/horde.toml: "))
      << r.status().message();
}

}  // namespace
}  // namespace horde
