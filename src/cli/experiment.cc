#include "cli/experiment.h"

#include <fmt/format.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "horde/experiments/experiment.h"

namespace horde::cli {
namespace {

constexpr std::string_view kCommand = "experiment";

struct ExperimentFlags {
  std::string name;
  bool list = false;
  bool all = false;
  bool quick = false;
  std::string out;
  std::size_t threads = 0;
  std::uint64_t seed = 1;
  bool no_plots = false;
  bool quiet = false;
};

void print_list() {
  std::size_t width = 0;
  for (const ExperimentInfo& e : all_experiments()) width = std::max(width, e.name.size());
  for (const ExperimentInfo& e : all_experiments())
    std::cout << fmt::format("{:<{}}  {} ({})\n", e.name, width, e.title, e.source);
}

std::string known_names() {
  std::string names;
  for (const ExperimentInfo& e : all_experiments())
    names += (names.empty() ? "" : ", ") + std::string(e.name);
  return names;
}

// Runs one experiment into `dir` and prints where its report is and what it
// found. Returns the exit code.
int run_one(const ExperimentInfo& e, const ExperimentFlags& f, const std::string& dir) {
  ExperimentOptions options;
  options.quick = f.quick;
  options.out_dir = dir;
  options.threads = f.threads;
  options.seed = f.seed;
  options.plots = !f.no_plots;
  options.progress = !f.quiet;
  const auto start = std::chrono::steady_clock::now();
  Result<ExperimentResult> r = e.run(options);
  const double wall =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (!r.ok()) {
    print_error(kCommand, fmt::format("{}: {}", e.name, r.status().message()));
    return exit_code_for(r.status());
  }
  std::cout << fmt::format("{}{}: {:.1f} s; report: {}\n", e.name, f.quick ? " (quick)" : "", wall,
                           (std::filesystem::path(dir) / "report.md").string());
  for (const auto& [name, value] : r.value().numbers)
    std::cout << fmt::format("  {:<40} {:.6g}\n", name, value);
  return kExitOk;
}

int run_experiment(const ExperimentFlags& f) {
  if (f.list) {
    print_list();
    return kExitOk;
  }
  if (f.all) {
    if (!f.name.empty()) {
      print_error(kCommand, "give either an experiment's name or --all, not both");
      return kExitUsage;
    }
    const std::string root = f.out.empty() ? "horde-experiments" : f.out;
    int worst = kExitOk;
    for (const ExperimentInfo& e : all_experiments()) {
      const int rc = run_one(e, f, (std::filesystem::path(root) / std::string(e.name)).string());
      if (rc != kExitOk) worst = rc;
    }
    return worst;
  }
  if (f.name.empty()) {
    print_error(kCommand, "which experiment? Give its name (horde experiment --list), or --all");
    return kExitUsage;
  }
  const ExperimentInfo* e = find_experiment(f.name);
  if (e == nullptr) {
    print_error(kCommand, fmt::format("no experiment named \"{}\"; the experiments are: {}", f.name,
                                      known_names()));
    return kExitUsage;
  }
  const std::string dir =
      f.out.empty() ? (std::filesystem::path("horde-experiments") / f.name).string() : f.out;
  return run_one(*e, f, dir);
}

}  // namespace

Subcommand add_experiment_command(CLI::App& app) {
  auto flags = std::make_shared<ExperimentFlags>();
  CLI::App* cmd = app.add_subcommand(
      "experiment", "Reproduce an experiment of the papers and write its report with plots");
  cmd->add_option("name", flags->name, "the experiment (see --list)");
  cmd->add_flag("--list", flags->list, "list the experiments, one line each");
  cmd->add_flag("--all", flags->all, "run every experiment, each into OUT/NAME");
  cmd->add_flag("--quick", flags->quick,
                "a few short runs that still show the finding (what the tests run)");
  cmd->add_option("--out", flags->out,
                  "the report's directory (default horde-experiments/NAME; with --all the "
                  "parent directory)");
  cmd->add_option("--threads", flags->threads, "worker threads (default: every core)");
  cmd->add_option("--seed", flags->seed, "the first run's seed (default 1)");
  cmd->add_flag("--no-plots", flags->no_plots, "write the CSVs and report.md without PNGs");
  cmd->add_flag("--quiet", flags->quiet, "no progress lines on stderr");
  cmd->footer(
      "Each experiment writes DIR/report.md (the paper's finding and ours), PNG figures and a\n"
      "CSV of every number. docs/experiments.md has the findings of the full runs.");
  return Subcommand{cmd, [flags] { return run_experiment(*flags); }};
}

}  // namespace horde::cli
