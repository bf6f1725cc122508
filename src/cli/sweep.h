// `horde sweep SWEEPFILE`: runs a parameter sweep (docs/sweeps.md) — every
// learner, parameter setting and run of the file — on all cores, resumably,
// and writes DIR/results.csv, the per-setting summary and the standard plots.
//
//   horde sweep examples/sweeps/thesis-dynamixel.toml --out sweep-dyn --threads 2
//   horde sweep thesis-dynamixel.toml --quick --runs 2   a shipped sweep, by name
//   horde sweep --list-tasks
//
// Exit 0 when every cell ran, 2 with the file:line:column message for a bad
// sweep file (or a failing cell, named by its id).
#ifndef HORDE_SRC_CLI_SWEEP_H_
#define HORDE_SRC_CLI_SWEEP_H_

#include <CLI/CLI.hpp>

#include "cli/common.h"

namespace horde::cli {

Subcommand add_sweep_command(CLI::App& app);

}  // namespace horde::cli

#endif  // HORDE_SRC_CLI_SWEEP_H_
