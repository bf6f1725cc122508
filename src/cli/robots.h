// `horde robots`: the simulated robots, their sensors, action sets, time
// steps and settings (docs/robots.md); `--picture` renders one in its arena.
//
//   horde robots                      one line per robot
//   horde robots critterbot           its sensors, actions, time steps, settings
//   horde robots critterbot --json    the same as JSON
//   horde robots kobuki --picture kobuki.ppm --width 640 --height 480
#ifndef HORDE_SRC_CLI_ROBOTS_H_
#define HORDE_SRC_CLI_ROBOTS_H_

#include <CLI/CLI.hpp>

#include "cli/common.h"

namespace horde::cli {

Subcommand add_robots_command(CLI::App& app);

}  // namespace horde::cli

#endif  // HORDE_SRC_CLI_ROBOTS_H_
