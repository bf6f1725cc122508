// Helpers for the tests of the `horde` command line: transition logs built in
// code, written as JSON Lines, and the same logs fed to the library by hand.
// Header-only: the test build compiles tests/**/*_test.cc and tests/support/.
#ifndef HORDE_TESTS_CLI_CLI_TEST_UTIL_H_
#define HORDE_TESTS_CLI_CLI_TEST_UTIL_H_

#include <stdlib.h>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <random>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "horde/features/sparse_vector.h"
#include "horde/learners/registry.h"
#include "horde/learners/transition.h"
#include "support/test_util.h"

namespace horde::testing {

// One feature vector of a log line: binary ("x": [0, 7]) or real-valued
// ("x": [[0, 2.0], [7, 1.0]]).
struct LogFeatures {
  std::vector<std::pair<FeatureIndex, double>> entries = {};
  bool binary = true;

  static LogFeatures Indices(std::vector<FeatureIndex> indices) {
    LogFeatures f;
    for (FeatureIndex i : indices) f.entries.emplace_back(i, 1.0);
    return f;
  }
  static LogFeatures Pairs(std::vector<std::pair<FeatureIndex, double>> pairs) {
    LogFeatures f;
    f.entries = std::move(pairs);
    f.binary = false;
    return f;
  }
  SparseVector ToSparse() const {
    SparseVector v(entries.size());
    for (const auto& [i, x] : entries) {
      if (binary)
        v.push_back(i);
      else
        v.push_back(i, x);
    }
    return v;
  }
  nlohmann::json ToJson() const {
    nlohmann::json a = nlohmann::json::array();
    for (const auto& [i, x] : entries) {
      if (binary)
        a.push_back(i);
      else
        a.push_back(nlohmann::json::array({i, x}));
    }
    return a;
  }
};

// One line of a transition log; unset optionals are left out of the line.
struct LogLine {
  LogFeatures x = {};
  LogFeatures xp = {};
  double r = 0.0;
  double gamma = 0.0;
  std::optional<double> rho = std::nullopt;
  std::optional<double> pi = std::nullopt;
  std::optional<double> mu = std::nullopt;
  std::optional<double> z = std::nullopt;
  std::optional<double> lambda = std::nullopt;
  std::optional<double> interest = std::nullopt;
};

// The JSON object of one line, and a whole log as JSON Lines.
inline std::string ToJson(const LogLine& line) {
  nlohmann::ordered_json j;
  j["x"] = line.x.ToJson();
  j["xp"] = line.xp.ToJson();
  j["r"] = line.r;
  j["gamma"] = line.gamma;
  if (line.rho) j["rho"] = *line.rho;
  if (line.pi) j["pi"] = *line.pi;
  if (line.mu) j["mu"] = *line.mu;
  if (line.z) j["z"] = *line.z;
  if (line.lambda) j["lambda"] = *line.lambda;
  if (line.interest) j["interest"] = *line.interest;
  return j.dump();
}
inline std::string ToJsonl(const std::vector<LogLine>& lines) {
  std::string out;
  for (const LogLine& l : lines) out += ToJson(l) + "\n";
  return out;
}

// What a learner ends with.
struct LearnedWeights {
  std::vector<double> w;
  std::vector<double> h;  // empty unless the learner has_h()
};

// Runs the library over `lines` the way docs/transition-log.md says: gamma_t
// is the previous line's gamma (0 on the first), rho is "rho" or pi / mu,
// lambda is the line's or `lambda`. With reset_at_episode_start, also calls
// reset_traces() on every line whose gamma_t is 0 (as `horde learn` does).
inline LearnedWeights RunLibrary(const LearnerSpec& spec, std::size_t n_features,
                                 const std::vector<LogLine>& lines, double lambda,
                                 const std::vector<double>& w0 = {},
                                 bool reset_at_episode_start = true) {
  auto made = make_prediction_learner<double>(spec, n_features, 1);
  if (!made.ok()) return {};
  PredictionLearner<double>& learner = *made.value();
  if (!w0.empty()) learner.w().set_demon(0, std::span<const double>(w0));
  double gamma_t = 0.0;
  for (const LogLine& l : lines) {
    if (reset_at_episode_start && gamma_t == 0.0) learner.reset_traces();
    const SparseVector x = l.x.ToSparse(), xp = l.xp.ToSparse();
    Transition t{.x_t = x,
                 .x_tp1 = xp,
                 .gamma_t = gamma_t,
                 .gamma_tp1 = l.gamma,
                 .lambda = l.lambda.value_or(lambda),
                 .rho_t = l.rho.value_or(1.0),
                 .pi_t = 1.0,
                 .mu_t = 1.0,
                 .interest = l.interest.value_or(1.0)};
    if (l.pi) {
      t.pi_t = *l.pi;
      t.mu_t = *l.mu;
      t.rho_t = *l.pi / *l.mu;
    }
    learner.update(t, l.r, l.z.value_or(0.0));
    gamma_t = l.gamma;
  }
  LearnedWeights out;
  out.w.resize(n_features);
  learner.w().copy_demon(0, std::span<double>(out.w));
  if (learner.has_h()) {
    out.h.resize(n_features);
    learner.copy_h(out.h);
  }
  return out;
}

// Baird's counterexample (Sutton & Barto 2018, Example 11.1) as log lines,
// from its own mt19937_64: each step draws rng() % 7, 0..5 being the dashed
// action to that upper state (pi 0, mu 6/7) and 6 the solid action to the
// lower state (pi 1, mu 1/7). gamma 0.99, cumulant 0. With rho_form, lines
// give "rho" (0 or 7) instead of pi and mu.
inline std::vector<LogLine> BairdLog(std::size_t steps, std::uint64_t seed, bool rho_form = false) {
  auto features = [](int s) {
    return s == 6 ? LogFeatures::Pairs({{6, 1.0}, {7, 2.0}})
                  : LogFeatures::Pairs({{static_cast<FeatureIndex>(s), 2.0}, {7, 1.0}});
  };
  std::mt19937_64 rng(seed);
  int s = static_cast<int>(rng() % 7);
  std::vector<LogLine> lines;
  for (std::size_t t = 0; t < steps; ++t) {
    const int next = static_cast<int>(rng() % 7);
    LogLine l{.x = features(s), .xp = features(next), .r = 0.0, .gamma = 0.99};
    const bool solid = next == 6;
    if (rho_form) {
      l.rho = solid ? 7.0 : 0.0;
    } else {
      l.pi = solid ? 1.0 : 0.0;
      l.mu = solid ? 1.0 / 7.0 : 6.0 / 7.0;
    }
    lines.push_back(l);
    s = next;
  }
  return lines;
}
// Baird's classic initial weights, as --w0 takes them.
inline constexpr const char* kBairdW0 = "1,1,1,1,1,1,10,1";

// A temporary directory, removed with its contents on destruction.
class TempDir {
 public:
  TempDir() {
    std::string tmpl = (std::filesystem::temp_directory_path() / "horde_cli_XXXXXX").string();
    if (mkdtemp(tmpl.data()) != nullptr) path_ = tmpl;
  }
  ~TempDir() {
    std::error_code ec;
    if (!path_.empty()) std::filesystem::remove_all(path_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  // Writes `content` to a file of that name in the directory; returns its path.
  std::string Write(const std::string& name, const std::string& content) const {
    const std::string p = (path_ / name).string();
    std::ofstream(p, std::ios::binary) << content;
    return p;
  }
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

// The result of running the horde binary.
struct CommandResult {
  int rc = -1;
  std::string out, err;
};
// Runs `horde <args>` through the shell.
inline CommandResult RunHorde(const std::string& args) {
  CommandResult r;
  r.rc = RunCommand(HordeBinary() + " " + args, &r.out, &r.err);
  return r;
}

}  // namespace horde::testing

#endif  // HORDE_TESTS_CLI_CLI_TEST_UTIL_H_
