// The papers' experiments, each reproducible with one command
// (`horde experiment NAME`, docs/experiments.md).
//
// An experiment is a shipped horde file (or sweep file) plus its evaluation:
// it simulates the robot, learns with the papers' parameters, evaluates the
// way the paper did, and writes DIR/report.md with PNG plots and a CSV of
// every number. Its quick mode (a few runs, short) is what the test suite
// runs; it checks the same qualitative finding as the full run.
//
//   const horde::ExperimentInfo* e = horde::find_experiment("horde-time-to-stop");
//   horde::Result<horde::ExperimentResult> r =
//       e->run({.quick = true, .out_dir = "/tmp/tts"});
//   double after = r.value().number("error_after_switch");
#ifndef HORDE_EXPERIMENTS_EXPERIMENT_H_
#define HORDE_EXPERIMENTS_EXPERIMENT_H_

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "horde/util/status.h"

namespace horde {

struct ExperimentOptions {
  bool quick = false;        // a few runs, short: minutes in total for all eight
  std::string out_dir = {};  // created if missing; report.md, *.csv, *.png go here
  std::size_t threads = 0;   // worker threads for runs and sweeps; 0 = every core
  std::uint64_t seed = 1;    // the first run's seed; run r uses seed + r
  bool plots = true;         // false: CSVs and report.md only, no matplotlib
  bool progress = true;      // progress lines on stderr
};

// What an experiment measured, as named numbers: the figures docs/experiments.md
// quotes and the quantities the tests check ("learned_final_light", ...).
struct ExperimentResult {
  std::vector<std::pair<std::string, double>> numbers = {};
  double wall_seconds = 0.0;
  // The number with this name, or NaN when there is none.
  double number(std::string_view name) const;
  void set(std::string name, double value);
};

struct ExperimentInfo {
  std::string_view name;    // "horde-time-to-obstacle"
  std::string_view title;   // one line for `horde experiment --list`
  std::string_view source;  // "Sutton et al. 2011, section 5.1, figure 2"
  Result<ExperimentResult> (*run)(const ExperimentOptions& options);
};

// Every experiment, in the order of the papers.
std::span<const ExperimentInfo> all_experiments();
// The experiment with this name, or nullptr.
const ExperimentInfo* find_experiment(std::string_view name);

}  // namespace horde

#endif  // HORDE_EXPERIMENTS_EXPERIMENT_H_
