#include "cli/sweep.h"

#include <fmt/format.h>
#include <toml++/toml.h>

#include <cmath>
#include <cstddef>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "experiments/common.h"
#include "horde/experiments/sweep.h"

namespace horde::cli {
namespace {

constexpr std::string_view kCommand = "sweep";

struct SweepFlags {
  std::string file;
  std::string out;
  std::size_t threads = 0;
  bool quick = false;
  std::size_t runs = 0;
  bool no_plots = false;
  bool quiet = false;
  bool list_tasks = false;
};

int list_tasks() {
  std::size_t width = 0;
  for (const SweepTask& t : sweep_tasks()) width = std::max(width, t.name.size());
  for (const SweepTask& t : sweep_tasks())
    std::cout << fmt::format("{:<{}}  {}\n", t.name, width, t.description);
  return kExitOk;
}

// The sweep file's text: the path, or else a sweep shipped in the binary
// under that base name (examples/sweeps/), so `horde sweep thesis-dynamixel` and
// `horde sweep thesis-dynamixel.toml` work from any directory.
Result<std::string> sweep_text(const std::string& path) {
  std::error_code ec;
  if (std::filesystem::is_regular_file(path, ec)) {
    std::ifstream in(path, std::ios::binary);
    std::ostringstream s;
    s << in.rdbuf();
    if (!in) return Status::IOError(fmt::format("{}: cannot read the sweep file", path));
    return s.str();
  }
  // A shipped sweep by its base name, with or without ".toml".
  if (path.find('/') == std::string::npos && !path.empty()) {
    const std::string name = path.ends_with(".toml") ? path : path + ".toml";
    Result<std::string> shipped = experiments::shipped_text(name);
    if (shipped.ok()) return shipped;
  }
  return Status::IOError(
      fmt::format("{}: cannot open the sweep file (no such file, and no shipped sweep of that "
                  "name)",
                  path));
}

// "file:line:column: unknown sweep task ..." at the `task` value: the file
// parsed, so only the task's name can be wrong here.
std::string unknown_task(const std::string& text, const SweepSpec& spec) {
  std::string names;
  for (const SweepTask& t : sweep_tasks()) names += (names.empty() ? "" : ", ") + t.name;
  toml::source_position at{1, 1};
  try {
    const toml::table root = toml::parse(text, std::string_view(spec.file));
    if (const toml::node* n = root.get("task")) at = n->source().begin;
  } catch (const toml::parse_error&) {
  }
  return fmt::format(
      "{}:{}:{}: unknown sweep task \"{}\": expected one of {} (horde sweep "
      "--list-tasks)",
      spec.file, at.line, at.column, spec.task, names);
}

std::string number(double v) { return fmt::format("{:.4g}", v); }

void print_summary(const SweepSpec& spec, const SweepTask& task, const SweepResult& r,
                   const std::string& out, std::size_t threads) {
  std::cout << fmt::format(
      "horde sweep {}: {} cells ({} computed, {} reused) in {:.1f} s on {} "
      "threads\n",
      task.name, r.cells, r.computed, r.reused, r.wall_seconds,
      threads > 0 ? threads : std::max(1u, std::thread::hardware_concurrency()));
  std::cout << fmt::format("results: {}/results.csv, report: {}/report.md\n", out, out);
  if (spec.user != nullptr)
    std::cout << fmt::format("best setting ({}, mean over runs, {} is better):\n", task.metrics[0],
                             task.lower_is_better ? "lower" : "higher");
  else
    std::cout << fmt::format("best setting per learner{} (asymptotic {}, {} is better):\n",
                             spec.facet.empty() ? "" : " and " + spec.facet, task.metrics[0],
                             task.lower_is_better ? "lower" : "higher");
  // Columns: learner, facet value, asymptotic +- standard error, setting.
  std::vector<std::string> facets;
  std::size_t width = 0, facet_width = 0;
  for (const SweepResult::Best& b : r.best) {
    width = std::max(width, b.learner.size());
    facets.push_back(spec.facet.empty() ? std::string()
                     : std::isnan(b.facet_value)
                         ? fmt::format("(no {})", spec.facet)
                         : fmt::format("{} = {}", spec.facet, b.facet_value));
    facet_width = std::max(facet_width, facets.back().size());
  }
  for (std::size_t k = 0; k < r.best.size(); ++k) {
    const SweepResult::Best& b = r.best[k];
    const SweepSetting& s = r.settings[b.setting];
    std::string params;
    for (const auto& [n, v] : s.params)
      params += fmt::format("{}{}={}", params.empty() ? "" : " ", n, v);
    std::cout << fmt::format("  {:<{}}  {:<{}}  {:>10} +- {:<10}  {}\n", b.learner, width,
                             facets[k], facet_width, number(s.asymptotic),
                             number(s.asymptotic_stderr), params);
  }
  if (r.best.empty()) std::cout << "  none: every setting diverged\n";
  std::size_t diverged = 0;
  for (const SweepSetting& s : r.settings) diverged += s.diverged ? 1 : 0;
  if (diverged > 0)
    std::cout << fmt::format("{} of {} settings diverged (settings.csv)\n", diverged,
                             r.settings.size());
}

int run_sweep_command(const SweepFlags& f) {
  if (f.list_tasks) return list_tasks();
  if (f.file.empty()) {
    print_error(kCommand, "a sweep file is required (or --list-tasks): horde sweep SWEEPFILE");
    return kExitUsage;
  }
  Result<std::string> text = sweep_text(f.file);
  if (!text.ok()) {
    print_error(kCommand, text.status().message());
    return kExitUsage;
  }
  // A [sweep] table: a user sweep of any horde file; else a built-in task's.
  const bool user = is_user_sweep(text.value());
  Result<SweepSpec> spec =
      user ? parse_user_sweep(text.value(), f.file) : parse_sweep_file(text.value(), f.file);
  if (!spec.ok()) {
    print_error(kCommand, spec.status().message());
    return exit_code_for(spec.status());
  }
  SweepTask user_task;
  if (user) user_task = user_sweep_task(spec.value());
  const SweepTask* task = user ? &user_task : find_sweep_task(spec.value().task);
  if (task == nullptr) {
    print_error(kCommand, unknown_task(text.value(), spec.value()));
    return kExitUsage;
  }
  const SweepOptions options{.out_dir = f.out.empty() ? "sweep-" + task->name : f.out,
                             .threads = f.threads,
                             .quick = f.quick,
                             .max_runs = f.runs,
                             .progress = !f.quiet,
                             .plots = !f.no_plots};
  Result<SweepResult> r = run_sweep(spec.value(), *task, options);
  if (!r.ok()) {
    print_error(kCommand, r.status().message());
    return exit_code_for(r.status());
  }
  SweepSpec ran = spec.value();
  if (f.runs > 0) ran.runs = std::min(ran.runs, f.runs);
  print_summary(ran, *task, r.value(), options.out_dir, f.threads);
  return kExitOk;
}

}  // namespace

Subcommand add_sweep_command(CLI::App& app) {
  auto f = std::make_shared<SweepFlags>();
  CLI::App* cmd = app.add_subcommand(
      "sweep",
      "run a parameter sweep (learners x settings x runs) in parallel, resumably, with its "
      "results table and plots (docs/sweeps.md)");
  cmd->add_option("sweepfile", f->file,
                  "the sweep file (TOML), or the name of a shipped one, e.g. thesis-dynamixel");
  cmd->add_option("--out", f->out, "output directory (default: sweep-<task>); rerun to resume");
  cmd->add_option("--threads", f->threads, "worker threads (default: every core)")
      ->check(CLI::Range(std::size_t{1}, std::size_t{1024}));
  cmd->add_flag("--quick", f->quick, "the task's quick mode: short runs (built-in tasks only)");
  cmd->add_option("--runs", f->runs, "only the first N runs of the file")
      ->check(CLI::Range(std::size_t{1}, std::size_t{1000000}));
  cmd->add_flag("--no-plots", f->no_plots, "CSVs and report.md only, no matplotlib");
  cmd->add_flag("--quiet", f->quiet, "no progress bar");
  cmd->add_flag("--list-tasks", f->list_tasks, "list the sweep tasks and exit");
  return {cmd, [f] { return run_sweep_command(*f); }};
}

}  // namespace horde::cli
