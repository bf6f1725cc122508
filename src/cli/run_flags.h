// The flags of `horde run` (src/cli/run.cc), and the output flags' options.
#ifndef HORDE_CLI_RUN_FLAGS_H_
#define HORDE_CLI_RUN_FLAGS_H_

#include <CLI/CLI.hpp>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "cli/run_evaluation.h"
#include "cli/run_excursions.h"

namespace horde::cli {

// The command line; the run itself is the run layer's (docs/run.md).
struct RunFlags {
  std::string hordefile, log, robot, live;  // the source: exactly one (none: the default run)
  std::uint64_t seed = 1;                   // the simulated robot's and the behaviour's
  double noise = 1.0;
  std::vector<std::string> settings, demons, plot;
  std::string out, returns, record, report, checkpoint, resume;
  std::size_t every = 0, threads = 1, steps = 0, out_every = 1, rotate_mb = 0;  // steps 0: all
  double progress = 2.0;  // seconds between progress lines
  bool quiet = false;
  EvaluationFlags eval;  // rollouts on a simulated robot

  // The excursion method, on a robot that is told what to do.
  ExcursionFlags excursions;
};

// --out, --out-every, --rotate-mb, --returns, --demons, --record, --report, --plot.
void add_output_flags(CLI::App* cmd, RunFlags* f);

}  // namespace horde::cli

#endif  // HORDE_CLI_RUN_FLAGS_H_
