// The `horde` command: a thin dispatcher over the subcommands, one per file
// in src/cli/ (docs/cli.md). Each registers its flags on the app and returns
// what to run; errors become exit codes here and nowhere else.
#include <CLI/CLI.hpp>
#include <exception>
#include <iostream>
#include <new>
#include <string>
#include <vector>

#include "cli/baird.h"
#include "cli/bench.h"
#include "cli/check.h"
#include "cli/common.h"
#include "cli/experiment.h"
#include "cli/learn.h"
#include "cli/robots.h"
#include "cli/run.h"
#include "cli/sweep.h"

int main(int argc, char** argv) {
  using horde::cli::Subcommand;
  try {
    CLI::App app{"horde: off-policy learners for general value functions", "horde"};
    app.require_subcommand(1);
    const std::vector<Subcommand> commands = {
        horde::cli::add_learn_command(app),      horde::cli::add_baird_command(app),
        horde::cli::add_bench_command(app),      horde::cli::add_check_command(app),
        horde::cli::add_run_command(app),        horde::cli::add_robots_command(app),
        horde::cli::add_experiment_command(app), horde::cli::add_sweep_command(app),
    };
    try {
      app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
      if (e.get_exit_code() == 0) return app.exit(e);  // --help: printed on stdout
      std::string name;
      for (const Subcommand& c : commands)
        if (c.app->parsed()) name = c.app->get_name();
      horde::cli::print_error(name, e.what());
      std::cerr << "Run 'horde " << (name.empty() ? "" : name + " ") << "--help' for more "
                << "information.\n";
      return horde::cli::kExitUsage;
    }
    for (const Subcommand& c : commands)
      if (c.app->parsed()) return c.run();
    return horde::cli::kExitUsage;
  } catch (const std::bad_alloc&) {
    horde::cli::print_error("", "out of memory");
    return horde::cli::kExitInternal;
  } catch (const std::exception& e) {
    horde::cli::print_error("", std::string("internal error: ") + e.what());
    return horde::cli::kExitInternal;
  }
}
