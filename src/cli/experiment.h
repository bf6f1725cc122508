// `horde experiment`: the papers' experiments, one command each
// (docs/experiments.md).
//
//   horde experiment --list                      one line per experiment
//   horde experiment horde-time-to-stop          full run -> horde-experiments/horde-time-to-stop/
//   horde experiment thesis-dynamixel --quick --out /tmp/dyn
//   horde experiment --all --quick               every experiment's quick mode
#ifndef HORDE_SRC_CLI_EXPERIMENT_H_
#define HORDE_SRC_CLI_EXPERIMENT_H_

#include <CLI/CLI.hpp>

#include "cli/common.h"

namespace horde::cli {

Subcommand add_experiment_command(CLI::App& app);

}  // namespace horde::cli

#endif  // HORDE_SRC_CLI_EXPERIMENT_H_
