// `horde run`: learns every demon of a horde file from a stream of
// experience — a simulated robot, a recorded sensorimotor log or a live
// robot — writing predictions and online returns, recording the stream,
// checkpointing and resuming, and reporting (docs/cli.md).
//
//   horde run                                       the default horde on the simulated
//                                                   Critterbot, with a report (README)
//   horde run spin.toml --robot critterbot --steps 20000 --record run.csv --report out/
//   horde run spin.toml --log run.csv --out pred.csv --checkpoint ckpt --every 10000
//   horde run spin.toml --live tcp://127.0.0.1:5555 --checkpoint ckpt
//   horde run spin.toml --log run.csv --resume ckpt --out pred.csv
#ifndef HORDE_SRC_CLI_RUN_H_
#define HORDE_SRC_CLI_RUN_H_

#include <CLI/CLI.hpp>

#include "cli/common.h"

namespace horde::cli {

Subcommand add_run_command(CLI::App& app);

}  // namespace horde::cli

#endif  // HORDE_SRC_CLI_RUN_H_
