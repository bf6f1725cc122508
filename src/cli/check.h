// `horde check HORDEFILE`: loads a horde file, builds the engine, and prints
// the demons, the units they were grouped into (one trace each), the feature
// sets and the memory the weights, traces and online returns will take.
// Exit 0 when the file is valid, 2 with the file:line:column message when not.
#ifndef HORDE_SRC_CLI_CHECK_H_
#define HORDE_SRC_CLI_CHECK_H_

#include <CLI/CLI.hpp>

#include "cli/common.h"

namespace horde::cli {

Subcommand add_check_command(CLI::App& app);

}  // namespace horde::cli

#endif  // HORDE_SRC_CLI_CHECK_H_
