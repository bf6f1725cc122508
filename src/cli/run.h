// `horde run HORDEFILE --log LOG.csv`: learns every demon of a horde file from
// a recorded sensorimotor log (docs/sensorimotor-log.md), writing predictions
// and online returns, checkpointing and resuming (docs/cli.md).
//
//   horde run spin.toml --log run.csv --out pred.csv --checkpoint ckpt --every 10000
//   horde run spin.toml --log run.csv --resume ckpt --out pred.csv
#ifndef HORDE_SRC_CLI_RUN_H_
#define HORDE_SRC_CLI_RUN_H_

#include <CLI/CLI.hpp>

#include "cli/common.h"

namespace horde::cli {

Subcommand add_run_command(CLI::App& app);

}  // namespace horde::cli

#endif  // HORDE_SRC_CLI_RUN_H_
