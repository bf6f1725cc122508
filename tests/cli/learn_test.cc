// `horde learn` end to end: the built binary on logs written here, its
// weights compared with the library driven by hand over the same transitions,
// and every kind of bad input refused with exit code 2 and a message naming
// the input, the line and the field.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "cli/cli_test_util.h"
#include "horde/learners/registry.h"

namespace horde::testing {
namespace {

using nlohmann::json;

// Features of a small log: binary and real-valued vectors, 6 features.
std::vector<LogLine> SmallLog() {
  using F = LogFeatures;
  return {
      {.x = F::Indices({0, 1}), .xp = F::Indices({1, 2}), .r = 1.0, .gamma = 0.9, .rho = 1.0},
      {.x = F::Indices({1, 2}),
       .xp = F::Pairs({{3, 2.0}, {5, -0.5}}),
       .r = 0.0,
       .gamma = 0.9,
       .rho = 2.0},
      {.x = F::Pairs({{3, 2.0}, {5, -0.5}}),
       .xp = F::Indices({4}),
       .r = 0.5,
       .gamma = 0.8,
       .rho = 0.5},
      {.x = F::Indices({4}), .xp = F::Indices({0, 5}), .r = -1.0, .gamma = 0.9, .rho = 1.5},
      {.x = F::Indices({0, 5}), .xp = F::Indices({2}), .r = 2.0, .gamma = 0.9, .rho = 0.0},
  };
}

// A log with two terminations (line 3 and line 6), so that lines 4 and 7 start
// new episodes.
std::vector<LogLine> EpisodicLog() {
  using F = LogFeatures;
  return {
      {.x = F::Indices({0}), .xp = F::Indices({1}), .r = 0.0, .gamma = 0.9, .rho = 1.0},
      {.x = F::Indices({1}), .xp = F::Indices({2}), .r = 0.0, .gamma = 0.9, .rho = 1.2},
      {.x = F::Indices({2}), .xp = F::Indices({}), .r = 1.0, .gamma = 0.0, .rho = 0.8},
      {.x = F::Indices({3}), .xp = F::Indices({1}), .r = 0.0, .gamma = 0.9, .rho = 1.0},
      {.x = F::Indices({1}), .xp = F::Indices({2}), .r = 0.5, .gamma = 0.9, .rho = 1.0},
      {.x = F::Indices({2}), .xp = F::Indices({}), .r = 1.0, .gamma = 0.0, .rho = 1.0},
      {.x = F::Indices({0}), .xp = F::Indices({2}), .r = 0.0, .gamma = 0.9, .rho = 1.0},
      {.x = F::Indices({2}), .xp = F::Indices({}), .r = 2.0, .gamma = 0.0, .rho = 1.0},
  };
}

LearnerSpec Spec(const std::string& algorithm, double alpha, double alpha_h = 0.0) {
  LearnerSpec spec;
  spec.algorithm = algorithm;
  spec.params.alpha = alpha;
  spec.params.alpha_h = alpha_h;
  return spec;
}

// A path quoted for the shell.
std::string Quote(const std::string& path) {
  std::string q = "'";
  q += path;
  q += "'";
  return q;
}

std::vector<double> Doubles(const json& a) { return a.get<std::vector<double>>(); }

void ExpectWeightsEq(const std::vector<double>& got, const std::vector<double>& want,
                     const std::string& what) {
  ASSERT_EQ(got.size(), want.size()) << what;
  for (std::size_t i = 0; i < got.size(); ++i)
    EXPECT_DOUBLE_EQ(got[i], want[i]) << what << " " << i;
}

double MaxAbs(const std::vector<double>& v) {
  double m = 0.0;
  for (double x : v) m = std::max(m, std::abs(x));
  return m;
}

class CliLearnTest : public ::testing::Test {
 protected:
  // Runs `horde learn <args>`.
  CommandResult Learn(const std::string& args) { return RunHorde("learn " + args); }
  // Writes a log and runs `horde learn '<path>' <args>`.
  CommandResult LearnLog(const std::string& content, const std::string& args,
                         const std::string& name = "log.jsonl") {
    return Learn(Quote(dir_.Write(name, content)) + " " + args);
  }
  // Parses a successful run's stdout.
  static json Output(const CommandResult& r) {
    EXPECT_EQ(r.rc, 0) << r.err;
    EXPECT_TRUE(r.err.empty()) << r.err;
    json j = json::parse(r.out, nullptr, /*allow_exceptions=*/false);
    EXPECT_TRUE(j.is_object()) << r.out;
    return j;
  }

  TempDir dir_;
};

// ---- results against the library -------------------------------------------

TEST_F(CliLearnTest, BothFeatureFormsMatchTheLibraryForTD) {
  const std::vector<LogLine> log = SmallLog();
  const json out = Output(LearnLog(ToJsonl(log), "--algorithm td --alpha 0.1 --lambda 0.5"));
  const LearnedWeights want = RunLibrary(Spec("td", 0.1), 6, log, 0.5);
  ExpectWeightsEq(Doubles(out["w"]), want.w, "w");
  EXPECT_EQ(out["steps"], 5);
}

TEST_F(CliLearnTest, BothFeatureFormsMatchTheLibraryForGTD) {
  const std::vector<LogLine> log = SmallLog();
  const json out =
      Output(LearnLog(ToJsonl(log), "--algorithm gtd --alpha 0.1 --alpha-h 0.05 --lambda 0.7"));
  const LearnedWeights want = RunLibrary(Spec("gtd", 0.1, 0.05), 6, log, 0.7);
  ExpectWeightsEq(Doubles(out["w"]), want.w, "w");
  ExpectWeightsEq(Doubles(out["h"]), want.h, "h");
}

TEST_F(CliLearnTest, OutputShapeHasHOnlyForLearnersWithSecondWeights) {
  const std::string log = ToJsonl(SmallLog());
  const json td = Output(LearnLog(log, "--algorithm td --alpha 0.1"));
  // The keys in the order printed.
  auto keys_of = [](const std::string& out) {
    std::vector<std::string> keys;
    const nlohmann::ordered_json j = nlohmann::ordered_json::parse(out);
    for (const auto& [k, v] : j.items()) keys.push_back(k);
    return keys;
  };
  EXPECT_EQ(keys_of(LearnLog(log, "--algorithm td --alpha 0.1").out),
            (std::vector<std::string>{"algorithm", "steps", "w"}));
  EXPECT_EQ(keys_of(LearnLog(log, "--algorithm gtd --alpha 0.1 --eta 0.5").out),
            (std::vector<std::string>{"algorithm", "steps", "w", "h"}));
  std::vector<std::string> keys;
  for (const auto& [k, v] : td.items()) keys.push_back(k);
  EXPECT_EQ(keys, (std::vector<std::string>{"algorithm", "steps", "w"}));  // sorted
  EXPECT_EQ(td["algorithm"], "td");
  EXPECT_TRUE(td["steps"].is_number_integer());
  EXPECT_EQ(td["w"].size(), 6u);

  // The alias tdc is reported by its canonical name.
  const json gtd = Output(LearnLog(log, "--algorithm tdc --alpha 0.1 --eta 0.5"));
  keys.clear();
  for (const auto& [k, v] : gtd.items()) keys.push_back(k);
  EXPECT_EQ(keys, (std::vector<std::string>{"algorithm", "h", "steps", "w"}));  // sorted
  EXPECT_EQ(gtd["algorithm"], "gtd");
  EXPECT_EQ(gtd["h"].size(), 6u);
  // stdout is exactly one line.
  const CommandResult r = LearnLog(log, "--algorithm td --alpha 0.1");
  EXPECT_EQ(std::count(r.out.begin(), r.out.end(), '\n'), 1);
  EXPECT_EQ(r.out.back(), '\n');
}

TEST_F(CliLearnTest, EtaScalesAlphaForTheStepSizeOfH) {
  const std::string log = ToJsonl(SmallLog());
  const json eta = Output(LearnLog(log, "--algorithm gtd --alpha 0.1 --eta 0.5"));
  const json alpha_h = Output(LearnLog(log, "--algorithm gtd --alpha 0.1 --alpha-h 0.05"));
  EXPECT_EQ(eta["w"], alpha_h["w"]);
  EXPECT_EQ(eta["h"], alpha_h["h"]);
}

TEST_F(CliLearnTest, StdinIsReadForADash) {
  const std::string path = dir_.Write("log.jsonl", ToJsonl(SmallLog()));
  const std::string flags = " --algorithm gtd --alpha 0.1 --eta 0.5 --lambda 0.5";
  const json from_file = Output(Learn(Quote(path) + flags));
  const json redirected = Output(Learn("-" + flags + " < " + Quote(path)));
  EXPECT_EQ(from_file, redirected);
  CommandResult piped;
  piped.rc = RunCommand("cat '" + path + "' | " + HordeBinary() + " learn -" + flags, &piped.out,
                        &piped.err);
  EXPECT_EQ(Output(piped), from_file);
}

TEST_F(CliLearnTest, GammaChainsAcrossLinesAndATerminationResetsTraces) {
  const std::vector<LogLine> log = EpisodicLog();
  const json out = Output(LearnLog(ToJsonl(log), "--algorithm td --alpha 0.1 --lambda 0.9"));
  // The library driven by hand: gamma_t is the previous line's gamma, and
  // gamma_t = 0 alone resets the traces (no reset_traces() call).
  const LearnedWeights want = RunLibrary(Spec("td", 0.1), 4, log, 0.9, {}, false);
  ExpectWeightsEq(Doubles(out["w"]), want.w, "w");

  // A termination matters: the same lines with the terminations turned into
  // continuations (so traces carry over) give other weights.
  std::vector<LogLine> continuing = log;
  for (LogLine& l : continuing)
    if (l.gamma == 0.0) l.gamma = 0.5;
  const LearnedWeights carried = RunLibrary(Spec("td", 0.1), 4, continuing, 0.9);
  EXPECT_NE(Doubles(out["w"]), carried.w);

  // The episodes are independent: the weights equal those of learning the
  // three episodes as three logs in turn, each from the previous weights.
  std::vector<double> w(4, 0.0);
  std::size_t begin = 0;
  for (std::size_t end = 0; end < log.size(); ++end) {
    if (log[end].gamma != 0.0) continue;
    const std::vector<LogLine> episode(log.begin() + static_cast<std::ptrdiff_t>(begin),
                                       log.begin() + static_cast<std::ptrdiff_t>(end) + 1);
    w = RunLibrary(Spec("td", 0.1), 4, episode, 0.9, w).w;
    begin = end + 1;
  }
  ExpectWeightsEq(Doubles(out["w"]), w, "episode by episode");
}

TEST_F(CliLearnTest, GammaChainingForGTD) {
  const std::vector<LogLine> log = EpisodicLog();
  const json out =
      Output(LearnLog(ToJsonl(log), "--algorithm gtd --alpha 0.1 --eta 0.5 --lambda 0.9"));
  const LearnedWeights want = RunLibrary(Spec("gtd", 0.1, 0.05), 4, log, 0.9, {}, false);
  ExpectWeightsEq(Doubles(out["w"]), want.w, "w");
  ExpectWeightsEq(Doubles(out["h"]), want.h, "h");
}

TEST_F(CliLearnTest, RhoAndPiOverMuAreTheSame) {
  std::vector<LogLine> by_rho = SmallLog(), by_pi_mu = SmallLog();
  const double pi[] = {0.5, 1.0, 0.25, 0.75, 0.0};
  const double mu[] = {0.5, 0.5, 0.5, 0.5, 0.25};
  for (std::size_t t = 0; t < by_pi_mu.size(); ++t) {
    by_pi_mu[t].rho.reset();
    by_pi_mu[t].pi = pi[t];
    by_pi_mu[t].mu = mu[t];
    by_rho[t].rho = pi[t] / mu[t];
  }
  const std::string flags = "--algorithm gtd --alpha 0.1 --eta 0.5 --lambda 0.6";
  const json a = Output(LearnLog(ToJsonl(by_rho), flags, "rho.jsonl"));
  const json b = Output(LearnLog(ToJsonl(by_pi_mu), flags, "pimu.jsonl"));
  EXPECT_EQ(a["w"], b["w"]);
  EXPECT_EQ(a["h"], b["h"]);
  ExpectWeightsEq(Doubles(b["w"]), RunLibrary(Spec("gtd", 0.1, 0.05), 6, by_pi_mu, 0.6).w, "w");
}

TEST_F(CliLearnTest, TerminalPseudoRewardZReachesTheLearner) {
  std::vector<LogLine> log = EpisodicLog();
  log[2].z = 3.0;
  log[7].z = -1.5;
  log[4].z = 10.0;  // a continuing step: Z_{t+1} is weighted by 1 - gamma_{t+1}
  const json out = Output(LearnLog(ToJsonl(log), "--algorithm td --alpha 0.1 --lambda 0.5"));
  const std::vector<double> want = RunLibrary(Spec("td", 0.1), 4, log, 0.5).w;
  ExpectWeightsEq(Doubles(out["w"]), want, "w");
  EXPECT_NE(want, RunLibrary(Spec("td", 0.1), 4, EpisodicLog(), 0.5).w);
}

TEST_F(CliLearnTest, LineLambdaOverridesTheFlag) {
  std::vector<LogLine> log = SmallLog();
  log[1].lambda = 1.0;
  log[3].lambda = 0.0;
  log[4].lambda = 0.25;
  const json out = Output(LearnLog(ToJsonl(log), "--algorithm td --alpha 0.1 --lambda 0.8"));
  const std::vector<double> want = RunLibrary(Spec("td", 0.1), 6, log, 0.8).w;
  ExpectWeightsEq(Doubles(out["w"]), want, "w");
  EXPECT_NE(want, RunLibrary(Spec("td", 0.1), 6, SmallLog(), 0.8).w);
  // Without --lambda, lambda is 0 where a line does not say.
  const json dflt = Output(LearnLog(ToJsonl(log), "--algorithm td --alpha 0.1"));
  ExpectWeightsEq(Doubles(dflt["w"]), RunLibrary(Spec("td", 0.1), 6, log, 0.0).w, "default");
}

TEST_F(CliLearnTest, InterestReachesTheLearner) {
  std::vector<LogLine> log = SmallLog();
  log[0].interest = 0.0;
  log[2].interest = 2.5;
  // TD ignores I_t; the run must still accept it and match the library.
  const json td = Output(LearnLog(ToJsonl(log), "--algorithm td --alpha 0.1 --lambda 0.5"));
  ExpectWeightsEq(Doubles(td["w"]), RunLibrary(Spec("td", 0.1), 6, log, 0.5).w, "td");
  // Emphatic TD weighs each update by I_t.
  const LearnerInfo* etd = find_learner("etd");
  if (etd == nullptr) GTEST_SKIP() << "etd is not in the registry yet";
  const json out = Output(LearnLog(ToJsonl(log), "--algorithm etd --alpha 0.1 --lambda 0.5"));
  const std::vector<double> want = RunLibrary(Spec("etd", 0.1), 6, log, 0.5).w;
  ExpectWeightsEq(Doubles(out["w"]), want, "etd");
  EXPECT_NE(want, RunLibrary(Spec("etd", 0.1), 6, SmallLog(), 0.5).w);
}

TEST_F(CliLearnTest, InitialWeights) {
  const std::vector<LogLine> log = SmallLog();
  const std::vector<double> w0 = {0.5, -1.0, 2.0, 0.0, 1e-3, -7.25};
  const json out = Output(
      LearnLog(ToJsonl(log), "--algorithm gtd --alpha 0.1 --eta 0.5 --w0 0.5,-1,2,0,1e-3,-7.25"));
  const LearnedWeights want = RunLibrary(Spec("gtd", 0.1, 0.05), 6, log, 0.0, w0);
  ExpectWeightsEq(Doubles(out["w"]), want.w, "w");
  ExpectWeightsEq(Doubles(out["h"]), want.h, "h");
  // An empty log leaves w0 as it is.
  const json none = Output(LearnLog("", "--algorithm td --alpha 0.1 --features 3 --w0 1,2,3"));
  EXPECT_EQ(none["steps"], 0);
  EXPECT_EQ(Doubles(none["w"]), (std::vector<double>{1, 2, 3}));
}

TEST_F(CliLearnTest, FeaturesFlagSetsTheNumberOfWeights) {
  const std::vector<LogLine> log = SmallLog();
  const json out = Output(LearnLog(ToJsonl(log), "--algorithm td --alpha 0.1 --features 10"));
  ASSERT_EQ(out["w"].size(), 10u);
  ExpectWeightsEq(Doubles(out["w"]), RunLibrary(Spec("td", 0.1), 10, log, 0.0).w, "w");
  // By default: one more than the largest index (5 in SmallLog).
  EXPECT_EQ(Output(LearnLog(ToJsonl(log), "--algorithm td --alpha 0.1"))["w"].size(), 6u);
}

TEST_F(CliLearnTest, BlankLinesAreSkippedAndCountedForLineNumbers) {
  const std::vector<LogLine> log = SmallLog();
  const std::string text = ToJson(log[0]) + "\n\n  \r\n" + ToJson(log[1]) + "\r\n" +
                           ToJson(log[2]) + "\n" + ToJson(log[3]) + "\n" + ToJson(log[4]);
  const json out = Output(LearnLog(text, "--algorithm td --alpha 0.1"));
  EXPECT_EQ(out["steps"], 5);
  ExpectWeightsEq(Doubles(out["w"]), RunLibrary(Spec("td", 0.1), 6, log, 0.0).w, "w");
  const CommandResult bad =
      LearnLog(ToJson(log[0]) + "\n\n\n{\"x\": 1}\n", "--algorithm td --alpha 0.1");
  EXPECT_EQ(bad.rc, 2);
  EXPECT_NE(bad.err.find("log.jsonl:4: field \"x\""), std::string::npos) << bad.err;
}

TEST_F(CliLearnTest, DenseAndSparseTracesAgree) {
  const std::vector<LogLine> log = EpisodicLog();
  const std::string flags =
      "--algorithm gtd --alpha 0.1 --eta 0.5 --lambda 0.9 --trace-threshold 0";
  const json sparse = Output(LearnLog(ToJsonl(log), flags + " --trace sparse"));
  const json dense = Output(LearnLog(ToJsonl(log), flags + " --trace dense"));
  ExpectWeightsEq(Doubles(sparse["w"]), Doubles(dense["w"]), "w");
  const CommandResult bad = LearnLog(ToJsonl(log), flags + " --trace bogus");
  EXPECT_EQ(bad.rc, 2);
  EXPECT_NE(bad.err.find("--trace"), std::string::npos) << bad.err;
}

// ---- the registry drives the flags ------------------------------------------

// A value for every parameter flag, valid for every learner that reads it.
struct FlagValue {
  const char* field;
  const char* flag;
  const char* value;
  double LearnerParams::*member;
  bool has_default;
};
const FlagValue kFlagValues[] = {
    {"alpha", "--alpha", "0.05", &LearnerParams::alpha, false},
    {"beta", "--beta", "0.5", &LearnerParams::beta, false},
    {"zeta", "--zeta", "0.5", &LearnerParams::zeta, false},
    {"psi0", "--psi0", "1", &LearnerParams::psi0, false},
    {"psi_max", "--psi-max", "2", &LearnerParams::psi_max, false},
    {"rho_bar", "--rho-bar", "0.9", &LearnerParams::rho_bar, true},
    {"c_bar", "--c-bar", "0.8", &LearnerParams::c_bar, true},
    {"tdrc_beta", "--tdrc-beta", "0.5", &LearnerParams::tdrc_beta, true},
};

// The fields of LearnerInfo::uses.
std::vector<std::string> Uses(const LearnerInfo& info) {
  return {info.uses.begin(), info.uses.end()};
}

// Every flag a learner needs, with spec->params filled to match.
std::string FlagsFor(const LearnerInfo& info, LearnerSpec* spec, const std::string& omit = "") {
  spec->algorithm = std::string(info.name);
  std::string flags = std::string("--algorithm ").append(info.name);
  for (const FlagValue& f : kFlagValues) {
    if (!uses_param(info, f.field)) continue;
    spec->params.*(f.member) = std::stod(f.value);
    if (omit != f.flag) flags += std::string(" ") + f.flag + " " + f.value;
  }
  if (uses_param(info, "alpha_h")) {
    spec->params.alpha_h = 0.01;
    if (omit != "--alpha-h") flags += " --alpha-h 0.01";
  }
  return flags;
}

// A log every learner can read: pi and mu on every line, two episodes.
std::vector<LogLine> PiMuLog() {
  std::vector<LogLine> log = EpisodicLog();
  const double pi[] = {0.5, 1.0, 0.25, 0.75, 0.0, 1.0, 0.5, 0.9};
  const double mu[] = {0.5, 0.5, 0.5, 0.5, 0.25, 1.0, 0.25, 0.9};
  for (std::size_t t = 0; t < log.size(); ++t) {
    log[t].rho.reset();
    log[t].pi = pi[t];
    log[t].mu = mu[t];
  }
  return log;
}

bool HasFlagFor(const LearnerInfo& info) {
  for (const std::string& field : Uses(info)) {
    bool known = field == "alpha_h";
    for (const FlagValue& f : kFlagValues) known = known || field == f.field;
    if (!known) return false;
  }
  return true;
}

TEST_F(CliLearnTest, EveryPredictionLearnerInTheRegistryMatchesTheLibrary) {
  const std::vector<LogLine> log = PiMuLog();
  const std::string path = dir_.Write("pimu.jsonl", ToJsonl(log));
  int tested = 0;
  for (const LearnerInfo& info : learners()) {
    if (info.control || !HasFlagFor(info)) continue;
    LearnerSpec spec;
    const std::string flags = FlagsFor(info, &spec);
    const CommandResult r = Learn(Quote(path) + " " + flags + " --lambda 0.7");
    ASSERT_EQ(r.rc, 0) << info.name << ": " << r.err;
    const json out = json::parse(r.out);
    const LearnedWeights want = RunLibrary(spec, 4, log, 0.7);
    EXPECT_EQ(out["algorithm"], std::string(info.name));
    EXPECT_EQ(out.contains("h"), info.has_h) << info.name;
    ExpectWeightsEq(Doubles(out["w"]), want.w, std::string(info.name) + " w");
    if (info.has_h) ExpectWeightsEq(Doubles(out["h"]), want.h, std::string(info.name) + " h");
    ++tested;
  }
  EXPECT_GE(tested, 2);
}

TEST_F(CliLearnTest, EveryParameterWithoutADefaultIsRequired) {
  const std::string path = dir_.Write("pimu.jsonl", ToJsonl(PiMuLog()));
  for (const LearnerInfo& info : learners()) {
    if (info.control || !HasFlagFor(info)) continue;
    for (const FlagValue& f : kFlagValues) {
      if (!uses_param(info, f.field)) continue;
      LearnerSpec spec;
      const CommandResult r = Learn(Quote(path) + " " + FlagsFor(info, &spec, f.flag));
      if (f.has_default) {
        EXPECT_EQ(r.rc, 0) << info.name << " without " << f.flag << ": " << r.err;
      } else {
        EXPECT_EQ(r.rc, 2) << info.name << " without " << f.flag;
        EXPECT_NE(r.err.find(f.flag), std::string::npos) << info.name << ": " << r.err;
      }
    }
    if (uses_param(info, "alpha_h")) {
      LearnerSpec spec;
      const CommandResult r = Learn(Quote(path) + " " + FlagsFor(info, &spec, "--alpha-h"));
      EXPECT_EQ(r.rc, 2) << info.name;
      EXPECT_NE(r.err.find("--eta"), std::string::npos) << r.err;
      EXPECT_NE(r.err.find("--alpha-h"), std::string::npos) << r.err;
      const CommandResult both = Learn(Quote(path) + " " + FlagsFor(info, &spec) + " --eta 0.1");
      EXPECT_EQ(both.rc, 2) << info.name;
      EXPECT_NE(both.err.find("not both"), std::string::npos) << both.err;
    }
  }
}

TEST_F(CliLearnTest, EveryFlagALearnerDoesNotUseIsRejected) {
  const std::string path = dir_.Write("pimu.jsonl", ToJsonl(PiMuLog()));
  for (const LearnerInfo& info : learners()) {
    if (info.control || !HasFlagFor(info)) continue;
    LearnerSpec spec;
    const std::string base = Quote(path) + " " + FlagsFor(info, &spec);
    for (const FlagValue& f : kFlagValues) {
      if (uses_param(info, f.field)) continue;
      const CommandResult r = Learn(base + " " + f.flag + " " + f.value);
      EXPECT_EQ(r.rc, 2) << info.name << " with " << f.flag;
      EXPECT_NE(r.err.find(std::string(f.flag) + " is not a parameter of algorithm " +
                           std::string(info.name)),
                std::string::npos)
          << r.err;
      EXPECT_TRUE(r.out.empty());
    }
    if (!uses_param(info, "alpha_h")) {
      for (const char* flag : {"--eta", "--alpha-h"}) {
        const CommandResult r = Learn(base + " " + flag + " 0.1");
        EXPECT_EQ(r.rc, 2) << info.name << " with " << flag;
        EXPECT_NE(r.err.find(flag), std::string::npos) << r.err;
      }
    }
  }
}

TEST_F(CliLearnTest, HelpListsEveryAlgorithmWithTitleAndParameters) {
  const CommandResult r = Learn("--help");
  ASSERT_EQ(r.rc, 0) << r.err;
  for (const LearnerInfo& info : learners()) {
    if (info.control) continue;
    EXPECT_NE(r.out.find(std::string("  ").append(info.name)), std::string::npos) << info.name;
    EXPECT_NE(r.out.find(std::string(info.title)), std::string::npos) << info.title;
  }
  EXPECT_NE(r.out.find("uses --alpha, --eta or --alpha-h"), std::string::npos) << r.out;
  for (const char* flag :
       {"--alpha", "--eta", "--alpha-h", "--lambda", "--beta", "--zeta", "--psi0", "--psi-max",
        "--rho-bar", "--c-bar", "--tdrc-beta", "--features", "--w0", "--trace", "--trace-threshold",
        "--trace-max-entries"})
    EXPECT_NE(r.out.find(flag), std::string::npos) << flag;
}

// ---- bad command lines --------------------------------------------------------

TEST_F(CliLearnTest, UnknownAlgorithm) {
  const CommandResult r = LearnLog(ToJsonl(SmallLog()), "--algorithm sgd --alpha 0.1");
  EXPECT_EQ(r.rc, 2);
  EXPECT_TRUE(r.out.empty());
  EXPECT_NE(r.err.find("--algorithm: unknown algorithm 'sgd'"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("td"), std::string::npos) << r.err;
}

TEST_F(CliLearnTest, ControlLearnerIsRejected) {
  const LearnerInfo* control = nullptr;
  for (const LearnerInfo& info : learners())
    if (info.control && control == nullptr) control = &info;
  if (control == nullptr) GTEST_SKIP() << "no control learner in the registry yet";
  const CommandResult r = LearnLog(
      ToJsonl(SmallLog()), std::string("--algorithm ").append(control->name) + " --alpha 0.1");
  EXPECT_EQ(r.rc, 2);
  EXPECT_NE(r.err.find("control learner"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find(std::string(control->name)), std::string::npos) << r.err;
}

TEST_F(CliLearnTest, BadFlagValues) {
  const std::string path = dir_.Write("log.jsonl", ToJsonl(SmallLog()));
  struct Case {
    std::string flags, expect;
  };
  const Case cases[] = {
      {"--algorithm td", "needs --alpha"},
      {"--algorithm td --alpha -0.1", "alpha"},
      {"--algorithm td --alpha 0", "alpha"},
      {"--algorithm td --alpha inf", "--alpha"},
      {"--algorithm td --alpha nan", "--alpha"},
      {"--algorithm td --alpha abc", "--alpha"},
      {"--algorithm td --alpha 0.1 --lambda 1.5", "--lambda"},
      {"--algorithm td --alpha 0.1 --lambda -0.1", "--lambda"},
      {"--algorithm td --alpha 0.1 --lambda nan", "--lambda"},
      {"--algorithm gtd --alpha 0.1 --eta -1", "--eta"},
      {"--algorithm gtd --alpha 0.1 --alpha-h -1", "alpha_h"},
      {"--algorithm td --alpha 0.1 --features 0", "--features"},
      {"--algorithm td --alpha 0.1 --features -3", "--features"},
      {"--algorithm td --alpha 0.1 --features 99999999999", "--features"},
      {"--algorithm td --alpha 0.1 --trace-threshold -1", "threshold"},
      {"--algorithm td --alpha 0.1 --trace-max-entries 0", "--trace-max-entries"},
      {"--algorithm td --alpha 0.1 --w0 1,2,3", "--w0"},
      {"--algorithm td --alpha 0.1 --w0 1,2,3,4,5,x", "--w0"},
      {"--algorithm td --alpha 0.1 --w0 1,2,,4,5,6", "--w0"},
      {"--algorithm td --alpha 0.1 --w0 1,2,3,4,5,1e999", "--w0"},
      {"--algorithm td --alpha 0.1 --bogus 1", "--bogus"},
      {"--alpha 0.1", "--algorithm"},
  };
  for (const Case& c : cases) {
    const CommandResult r = Learn(Quote(path) + " " + c.flags);
    EXPECT_EQ(r.rc, 2) << c.flags << ": " << r.err;
    EXPECT_TRUE(r.out.empty()) << c.flags;
    EXPECT_NE(r.err.find(c.expect), std::string::npos) << c.flags << ": " << r.err;
    EXPECT_EQ(r.err.rfind("horde learn: ", 0), 0u) << r.err;
  }
  const CommandResult no_input = Learn("--algorithm td --alpha 0.1");
  EXPECT_EQ(no_input.rc, 2);
  EXPECT_NE(no_input.err.find("input"), std::string::npos) << no_input.err;
}

TEST_F(CliLearnTest, MissingFileIsNamed) {
  const std::string path = (dir_.path() / "absent.jsonl").string();
  const CommandResult r = Learn(Quote(path) + " --algorithm td --alpha 0.1");
  EXPECT_EQ(r.rc, 2);
  EXPECT_NE(r.err.find(path), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("No such file"), std::string::npos) << r.err;
  const CommandResult dir = Learn(Quote(dir_.path().string()) + " --algorithm td --alpha 0.1");
  EXPECT_EQ(dir.rc, 2) << dir.err;
  EXPECT_NE(dir.err.find(dir_.path().string()), std::string::npos) << dir.err;
}

TEST_F(CliLearnTest, LogWithoutFeaturesNeedsTheFlag) {
  const std::string line = R"({"x": [], "xp": [], "r": 1, "gamma": 0, "rho": 1})";
  const CommandResult r = LearnLog(line + "\n", "--algorithm td --alpha 0.1");
  EXPECT_EQ(r.rc, 2);
  EXPECT_NE(r.err.find("--features"), std::string::npos) << r.err;
  const json ok = Output(LearnLog(line + "\n", "--algorithm td --alpha 0.1 --features 2"));
  EXPECT_EQ(Doubles(ok["w"]), (std::vector<double>{0, 0}));
}

// A log naming feature 134,217,727 among a few: without --features the count
// would be 2^27 (1 GiB of weights for three features); it is refused with the
// line and field of the index, before anything is allocated.
TEST_F(CliLearnTest, SparseIndexBeyondTheInferredLimitIsRefused) {
  const std::string log =
      "{\"x\": [1], \"xp\": [2], \"r\": 0, \"gamma\": 0.9, \"rho\": 1}\n"
      "{\"x\": [2], \"xp\": [134217727], \"r\": 1, \"gamma\": 0.9, \"rho\": 1}\n";
  const CommandResult r = LearnLog(log, "--algorithm td --alpha 0.1");
  EXPECT_EQ(r.rc, 2) << r.err;
  EXPECT_NE(r.err.find(":2: field \"xp\": feature index 134217727"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("for 3 distinct features"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("--features 134217728"), std::string::npos) << r.err;
}

// ---- bad lines ----------------------------------------------------------------

struct BadLine {
  std::string name;
  std::string line;    // written as line 2, after one good line
  std::string field;   // the field the message must name; "" for none
  std::string expect;  // more of the message
  std::string flags = "--algorithm td --alpha 0.1";
};

const std::string kGood = R"({"x": [0, 1], "xp": [2], "r": 0, "gamma": 0.9, "rho": 1})";

std::vector<BadLine> BadLines() {
  return {
      {"malformed", R"({"x": [0, 1], "xp": [2], "r": 0,, "gamma": 0.9, "rho": 1})", "",
       "malformed JSON"},
      {"truncated", R"({"x": [0, 1], "xp": [2)", "xp", "malformed JSON"},
      {"trailing", kGood + " 3", "", "malformed JSON"},
      {"not_an_object", R"([0, 1, 2])", "", "expected a JSON object"},
      {"missing_x", R"({"xp": [2], "r": 0, "gamma": 0.9, "rho": 1})", "x", "missing"},
      {"missing_xp", R"({"x": [2], "r": 0, "gamma": 0.9, "rho": 1})", "xp", "missing"},
      {"missing_r", R"({"x": [2], "xp": [], "gamma": 0.9, "rho": 1})", "r", "missing"},
      {"missing_gamma", R"({"x": [2], "xp": [], "r": 0, "rho": 1})", "gamma", "missing"},
      {"missing_rho", R"({"x": [2], "xp": [], "r": 0, "gamma": 0.9})", "rho", "missing"},
      {"missing_mu", R"({"x": [2], "xp": [], "r": 0, "gamma": 0.9, "pi": 1})", "mu", "missing"},
      {"missing_pi", R"({"x": [2], "xp": [], "r": 0, "gamma": 0.9, "mu": 1})", "pi", "missing"},
      {"rho_and_pi", R"({"x": [2], "xp": [], "r": 0, "gamma": 0.9, "rho": 1, "pi": 1, "mu": 1})",
       "rho", "not both"},
      {"unknown_field", R"({"x": [2], "xp": [], "r": 0, "gama": 0.9, "rho": 1})", "gama",
       "unknown field"},
      {"x_not_array", R"({"x": 3, "xp": [], "r": 0, "gamma": 0.9, "rho": 1})", "x",
       "expected an array of indices or [index, value] pairs"},
      {"xp_object", R"({"x": [1], "xp": {"a": 1}, "r": 0, "gamma": 0.9, "rho": 1})", "xp",
       "expected an array of indices or [index, value] pairs"},
      {"mixed_forms", R"({"x": [1, [2, 1.0]], "xp": [], "r": 0, "gamma": 0.9, "rho": 1})", "x",
       "mixed"},
      {"mixed_forms_pairs_first",
       R"({"x": [[2, 1.0], 1], "xp": [], "r": 0, "gamma": 0.9, "rho": 1})", "x",
       "not an [index, value] pair"},
      {"short_pair", R"({"x": [[2]], "xp": [], "r": 0, "gamma": 0.9, "rho": 1})", "x",
       "not an [index, value] pair"},
      {"negative_index", R"({"x": [-1], "xp": [], "r": 0, "gamma": 0.9, "rho": 1})", "x",
       "x[0] is -1"},
      {"fractional_index", R"({"x": [1.5], "xp": [], "r": 0, "gamma": 0.9, "rho": 1})", "x",
       "feature index"},
      {"string_index", R"({"x": ["1"], "xp": [], "r": 0, "gamma": 0.9, "rho": 1})", "x",
       "feature index"},
      {"huge_index", R"({"x": [4294967296], "xp": [], "r": 0, "gamma": 0.9, "rho": 1})", "x",
       "out of range"},
      {"pair_value_string", R"({"x": [[1, "2"]], "xp": [], "r": 0, "gamma": 0.9, "rho": 1})", "x",
       "x[0][1]"},
      {"pair_value_overflow", R"({"x": [[1, 1e999]], "xp": [], "r": 0, "gamma": 0.9, "rho": 1})",
       "x", "finite"},
      {"duplicate_index", R"({"x": [1, 3, 1], "xp": [], "r": 0, "gamma": 0.9, "rho": 1})", "x",
       "listed twice"},
      {"index_beyond_features", R"({"x": [1], "xp": [9], "r": 0, "gamma": 0.9, "rho": 1})", "xp",
       "--features is 4", "--algorithm td --alpha 0.1 --features 4"},
      {"r_overflow", R"({"x": [1], "xp": [], "r": 1e999, "gamma": 0.9, "rho": 1})", "r", "finite"},
      {"r_negative_overflow", R"({"x": [1], "xp": [], "r": -2e400, "gamma": 0.9, "rho": 1})", "r",
       "finite"},
      {"r_nan_string", R"({"x": [1], "xp": [], "r": "NaN", "gamma": 0.9, "rho": 1})", "r",
       "expected a number"},
      {"r_null", R"({"x": [1], "xp": [], "r": null, "gamma": 0.9, "rho": 1})", "r",
       "expected a number"},
      {"gamma_string", R"({"x": [1], "xp": [], "r": 0, "gamma": "0.9", "rho": 1})", "gamma",
       "expected a number"},
      {"gamma_bool", R"({"x": [1], "xp": [], "r": 0, "gamma": true, "rho": 1})", "gamma",
       "expected a number"},
      {"gamma_above_one", R"({"x": [1], "xp": [], "r": 0, "gamma": 1.01, "rho": 1})", "gamma",
       "[0, 1]"},
      {"gamma_negative", R"({"x": [1], "xp": [], "r": 0, "gamma": -0.5, "rho": 1})", "gamma",
       "[0, 1]"},
      {"rho_negative", R"({"x": [1], "xp": [], "r": 0, "gamma": 0.9, "rho": -1})", "rho", ">= 0"},
      {"rho_infinite", R"({"x": [1], "xp": [], "r": 0, "gamma": 0.9, "rho": 1e309})", "rho",
       "finite"},
      {"pi_above_one", R"({"x": [1], "xp": [], "r": 0, "gamma": 0.9, "pi": 1.5, "mu": 0.5})", "pi",
       "[0, 1]"},
      {"pi_negative", R"({"x": [1], "xp": [], "r": 0, "gamma": 0.9, "pi": -0.1, "mu": 0.5})", "pi",
       "[0, 1]"},
      {"mu_above_one", R"({"x": [1], "xp": [], "r": 0, "gamma": 0.9, "pi": 0.5, "mu": 2})", "mu",
       "[0, 1]"},
      {"mu_zero", R"({"x": [1], "xp": [], "r": 0, "gamma": 0.9, "pi": 0.5, "mu": 0})", "mu",
       "mu = 0"},
      {"lambda_above_one", R"({"x": [1], "xp": [], "r": 0, "gamma": 0.9, "rho": 1, "lambda": 2})",
       "lambda", "[0, 1]"},
      {"lambda_negative", R"({"x": [1], "xp": [], "r": 0, "gamma": 0.9, "rho": 1, "lambda": -0.5})",
       "lambda", "[0, 1]"},
      {"z_string", R"({"x": [1], "xp": [], "r": 0, "gamma": 0, "rho": 1, "z": "1"})", "z",
       "expected a number"},
      {"interest_negative",
       R"({"x": [1], "xp": [], "r": 0, "gamma": 0.9, "rho": 1, "interest": -1})", "interest",
       ">= 0"},
      {"interest_array", R"({"x": [1], "xp": [], "r": 0, "gamma": 0.9, "rho": 1, "interest": [1]})",
       "interest", "expected a number"},
  };
}

TEST_F(CliLearnTest, EveryBadLineIsRefusedWithItsLineAndField) {
  for (const BadLine& c : BadLines()) {
    const std::string name = c.name + ".jsonl";
    const CommandResult r = LearnLog(kGood + "\n" + c.line + "\n" + kGood + "\n", c.flags, name);
    EXPECT_EQ(r.rc, 2) << c.name << ": " << r.err;
    EXPECT_TRUE(r.out.empty()) << c.name;
    const std::string where =
        std::string("horde learn: ").append((dir_.path() / name).string()) + ":2: ";
    EXPECT_EQ(r.err.rfind(where, 0), 0u) << c.name << ": " << r.err;
    if (!c.field.empty()) {
      EXPECT_NE(r.err.find(where + "field \"" + c.field + "\": "), std::string::npos)
          << c.name << ": " << r.err;
    }
    EXPECT_NE(r.err.find(c.expect), std::string::npos) << c.name << ": " << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << c.name << ": " << r.err;
  }
}

TEST_F(CliLearnTest, BadLineOnStdinNamesStdin) {
  const std::string path = dir_.Write(
      "log.jsonl", kGood + "\n" + kGood + "\n" +
                       R"({"x": [1], "xp": [], "r": 0, "gamma": 0.9, "rho": -2})" + "\n");
  const CommandResult r = Learn("- --algorithm td --alpha 0.1 < " + Quote(path));
  EXPECT_EQ(r.rc, 2);
  EXPECT_NE(r.err.find("horde learn: stdin:3: field \"rho\": "), std::string::npos) << r.err;
}

TEST_F(CliLearnTest, LearnerThatNeedsPiAndMuRefusesRho) {
  const LearnerInfo* needs = nullptr;
  for (const LearnerInfo& info : learners())
    if (!info.control && info.needs_pi_mu && HasFlagFor(info) && needs == nullptr) needs = &info;
  if (needs == nullptr) GTEST_SKIP() << "no prediction learner that needs pi and mu yet";
  LearnerSpec spec;
  const std::string flags = FlagsFor(*needs, &spec);
  const std::string pi_mu = R"({"x": [0], "xp": [1], "r": 0, "gamma": 0.9, "pi": 1, "mu": 0.5})";
  const CommandResult r = LearnLog(pi_mu + "\n" + kGood + "\n", flags);
  EXPECT_EQ(r.rc, 2);
  EXPECT_NE(r.err.find("log.jsonl:2: field \"pi\": "), std::string::npos) << r.err;
  EXPECT_NE(r.err.find(std::string(needs->name)), std::string::npos) << r.err;
  EXPECT_EQ(LearnLog(pi_mu + "\n", flags).rc, 0);
}

// ---- divergence -----------------------------------------------------------------

TEST_F(CliLearnTest, TDDivergesOnBairdsCounterexampleAndGTDDoesNot) {
  const std::vector<LogLine> log = BairdLog(20000, /*seed=*/42);
  const std::string path = dir_.Write("baird.jsonl", ToJsonl(log));
  const std::string w0 = std::string(" --w0 ") + kBairdW0;
  const CommandResult td = Learn(Quote(path) + " --algorithm td --alpha 0.01" + w0);
  EXPECT_EQ(td.rc, 3) << td.err;
  EXPECT_TRUE(td.out.empty()) << td.out;
  const std::string prefix = "horde learn: " + path + ":";
  ASSERT_EQ(td.err.rfind(prefix, 0), 0u) << td.err;
  const std::size_t at = td.err.find("diverged at step ");
  ASSERT_NE(at, std::string::npos) << td.err;
  const long line = std::stol(td.err.substr(prefix.size()));
  const long step = std::stol(td.err.substr(at + 17));
  EXPECT_EQ(line, step);  // no blank lines
  EXPECT_GT(step, 2000) << td.err;
  EXPECT_LT(step, 20000) << td.err;

  // The same log in rho form diverges at the same step.
  const std::string rho_path = dir_.Write("baird_rho.jsonl", ToJsonl(BairdLog(20000, 42, true)));
  const CommandResult td_rho = Learn(Quote(rho_path) + " --algorithm td --alpha 0.01" + w0);
  EXPECT_EQ(td_rho.rc, 3);
  EXPECT_NE(td_rho.err.find("diverged at step " + std::to_string(step) + ":"), std::string::npos)
      << td_rho.err;

  // Just before that step, TD is still finite and agrees with the library.
  const std::vector<LogLine> head(log.begin(), log.begin() + step - 1);
  const std::string head_path = dir_.Write("head.jsonl", ToJsonl(head));
  const json before = Output(Learn(Quote(head_path) + " --algorithm td --alpha 0.01" + w0));
  const std::vector<double> want =
      RunLibrary(Spec("td", 0.01), 8, head, 0.0, {1, 1, 1, 1, 1, 1, 10, 1}).w;
  ExpectWeightsEq(Doubles(before["w"]), want, "td before divergence");
  EXPECT_GT(MaxAbs(want), 1e9);

  const json gtd = Output(Learn(Quote(path) + " --algorithm gtd --alpha 0.005 --eta 10" + w0));
  EXPECT_EQ(gtd["steps"], 20000);
  EXPECT_LT(MaxAbs(Doubles(gtd["w"])), 100.0);
}

}  // namespace
}  // namespace horde::testing

namespace horde::testing {
namespace {

// The true online learners carry w_{t-1}.x_t from line to line, so within an
// episode a line's "x" must be the previous line's "xp".
TEST_F(CliLearnTest, TrueOnlineLearnersNeedAChainedLog) {
  const std::string chained =
      "{\"x\":[0],\"xp\":[1],\"r\":1,\"gamma\":0.9,\"rho\":1}\n"
      "{\"x\":[1],\"xp\":[[0,0.5]],\"r\":0,\"gamma\":0,\"rho\":1}\n"
      "{\"x\":[1],\"xp\":[0],\"r\":0,\"gamma\":0.9,\"rho\":1}\n";  // new episode: any x
  const std::string broken =
      "{\"x\":[0],\"xp\":[1],\"r\":1,\"gamma\":0.9,\"rho\":1}\n"
      "{\"x\":[0],\"xp\":[1],\"r\":0,\"gamma\":0.9,\"rho\":1}\n";
  for (const char* algorithm : {"totd", "togtd"}) {
    const std::string flags = std::string("--algorithm ") + algorithm + " --alpha 0.1" +
                              (std::string(algorithm) == "togtd" ? " --eta 1" : "");
    const CommandResult ok = LearnLog(chained, flags);
    EXPECT_EQ(ok.rc, 0) << algorithm << ": " << ok.err;
    const CommandResult bad = LearnLog(broken, flags);
    EXPECT_EQ(bad.rc, 2) << algorithm;
    EXPECT_NE(bad.err.find(":2: field \"x\": differs from the previous line's \"xp\""),
              std::string::npos)
        << bad.err;
    // Other learners take unchained logs (shuffled transitions are fine for them).
    EXPECT_EQ(LearnLog(broken, "--algorithm td --alpha 0.1").rc, 0);
  }
}

}  // namespace
}  // namespace horde::testing

namespace horde::testing {
namespace {

// A parameter out of range is reported by the flag the user typed.
TEST_F(CliLearnTest, OutOfRangeParametersAreNamedByTheirFlags) {
  const std::string log = "{\"x\":[0],\"xp\":[1],\"r\":1,\"gamma\":0.9,\"pi\":0.5,\"mu\":0.5}\n";
  const std::pair<const char*, const char*> cases[] = {
      {"--algorithm td --alpha 0", "parameter --alpha = 0 is out of range"},
      {"--algorithm gtd --alpha 0.1 --alpha-h -1", "parameter --alpha-h"},
      {"--algorithm abtd --alpha 0.1 --zeta 0.5 --psi0 2 --psi-max 1", "parameter --psi-max = 1"},
      {"--algorithm tdrc --alpha 0.1 --alpha-h 0.5 --tdrc-beta 3", "and --tdrc-beta = 3"},
      {"--algorithm vtrace --alpha 0.1 --rho-bar 0", "parameter --rho-bar = 0"},
  };
  for (const auto& [flags, expected] : cases) {
    const CommandResult r = LearnLog(log, flags);
    EXPECT_EQ(r.rc, 2) << flags;
    EXPECT_NE(r.err.find(expected), std::string::npos) << flags << ": " << r.err;
  }
}

}  // namespace
}  // namespace horde::testing
