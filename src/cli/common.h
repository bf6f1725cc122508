// What every `horde` subcommand shares: exit codes, the shape of a
// subcommand as main.cc dispatches it, error reporting, and opening an input
// that is a file or stdin.
//
// A subcommand lives in its own src/cli/<name>.{h,cc} and exposes one
// function that registers it on the top-level CLI11 app:
//
//   horde::cli::Subcommand add_learn_command(CLI::App& app);
//
// main.cc parses the command line and calls the `run` of the subcommand that
// was chosen; `run` returns the process exit code. Errors are printed once, on
// stderr, as "horde <name>: <message>"; stdout carries only results.
#ifndef HORDE_SRC_CLI_COMMON_H_
#define HORDE_SRC_CLI_COMMON_H_

#include <CLI/CLI.hpp>
#include <fstream>
#include <functional>
#include <iosfwd>
#include <memory>
#include <string>
#include <string_view>

#include "horde/util/status.h"

namespace horde::cli {

// Process exit codes of every subcommand (docs/cli.md).
inline constexpr int kExitOk = 0;        // success
inline constexpr int kExitInternal = 1;  // an unexpected internal error
inline constexpr int kExitUsage = 2;     // bad command line or bad input
inline constexpr int kExitDiverged = 3;  // the learner's weights diverged

// A registered subcommand: its CLI11 app (owned by the parent app) and what to
// run once the command line has been parsed into it.
struct Subcommand {
  CLI::App* app = nullptr;
  std::function<int()> run;
};

// Prints "horde <command>: <message>" and a newline on stderr ("horde:
// <message>" when command is empty).
void print_error(std::string_view command, std::string_view message);

// The exit code for a failed status: kExitDiverged for Code::kDiverged,
// kExitUsage for every other failure. REQUIRES: !status.ok().
int exit_code_for(const Status& status);

// An input stream named by a path, or stdin for "-".
class Input {
 public:
  // Opens `path`; "-" means stdin. Fails (IOError) when the file cannot be
  // opened; the message names the path and the reason.
  static Result<std::unique_ptr<Input>> open(const std::string& path);

  std::istream& stream() { return *stream_; }
  // How messages name this input: the path as given, or "stdin".
  const std::string& name() const { return name_; }

 private:
  Input() = default;
  std::ifstream file_;
  std::istream* stream_ = nullptr;
  std::string name_;
};

}  // namespace horde::cli

#endif  // HORDE_SRC_CLI_COMMON_H_
