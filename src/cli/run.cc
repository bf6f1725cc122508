#include "cli/run.h"

#include <fmt/format.h>

#include <filesystem>
#include <iostream>
#include <string>
#include <vector>

#include "horde/engine/horde.h"
#include "horde/questions/horde_file.h"
#include "horde/run/observers.h"
#include "horde/run/run_report.h"
#include "horde/run/runner.h"
#include "horde/run/shipped.h"
#include "horde/run/sources.h"
#include "horde/run/summary.h"

namespace horde::cli {
namespace {

// The command line; the run itself is the run layer's (docs/run.md).
struct RunFlags {
  std::string hordefile, log, robot, live;  // the source: exactly one (none: the default run)
  std::uint64_t seed = 1;                   // the simulated robot's and the behaviour's
  double noise = 1.0;
  std::vector<std::string> settings, demons, plot;
  std::string out, returns, record, report, checkpoint, resume;
  std::size_t every = 0, threads = 1, steps = 0;  // steps 0: the whole log
  double progress = 2.0;                          // seconds between progress lines
  bool quiet = false;
};

// The default run: the built-in horde on the simulated Critterbot, with a report.
constexpr std::size_t kDefaultSteps = 30000;
const std::vector<std::string> kDefaultPlots = {"time_to_obstacle", "time_to_stop", "ir0_in_8",
                                                "light0_in_32"};

std::string in_dir(const std::string& dir, const char* name) {
  return (std::filesystem::path(dir) / name).string();
}

int fail(const Status& s) {
  print_error("run", s.message());
  return exit_code_for(s);
}

int run(RunFlags f) {
  auto usage = [](const std::string& m) { return print_error("run", m), kExitUsage; };
  const bool default_run = f.hordefile.empty();
  const int n_sources = !f.log.empty() + !f.robot.empty() + !f.live.empty();
  if (n_sources > 1) return usage("give one source: --log, --robot or --live");
  if (f.every > 0 && f.checkpoint.empty()) return usage("--every needs --checkpoint DIR");
  if (default_run) {
    if (n_sources == 0) f.robot = "critterbot";
    if (f.steps == 0 && f.robot == "critterbot") f.steps = kDefaultSteps;
    if (f.report.empty()) f.report = "horde-run";
    if (f.plot.empty()) f.plot = kDefaultPlots;
  } else if (n_sources == 0) {
    return usage(
        fmt::format("{}: where does the experience come from? Give --robot NAME "
                    "(`horde robots` lists them), --log LOG.csv or --live ADDRESS",
                    f.hordefile));
  }
  if (!f.robot.empty() && f.steps == 0)
    return usage("--robot needs --steps N (a simulator never ends by itself)");
  const bool out_given = !f.out.empty();
  if (!f.report.empty() && f.out.empty()) f.out = in_dir(f.report, "predictions.csv");
  if (!f.report.empty() && f.returns.empty()) f.returns = in_dir(f.report, "returns.csv");
  if (!f.out.empty() && f.returns.empty()) f.returns = f.out + ".returns.csv";
  if (Status s = check_outputs_spare_log(f.log, {f.out, f.returns}, f.record); !s.ok())
    return fail(s);

  auto spec = default_run ? load_shipped_horde() : load_horde_file(f.hordefile);
  if (!spec.ok()) return fail(spec.status());
  auto made = Horde::create(spec.value(), {.threads = f.threads});
  if (!made.ok()) return fail(made.status());
  Horde& horde = *made.value();
  auto chosen = select_demons(horde.spec(), f.demons, "--demons");
  if (!chosen.ok()) return fail(chosen.status());
  std::vector<std::size_t> demons = chosen.value();
  std::vector<std::string> plotted;
  if (!f.report.empty()) {
    auto p = plotted_demons(horde.spec(), f.plot, default_run && f.plot == kDefaultPlots);
    if (!p.ok()) return fail(p.status());
    plotted = p.value();
    demons = report_demons(horde.spec(), demons, plotted, f.demons.empty() && !out_given);
  }

  RunnerOptions options{.steps = f.steps,
                        .seed = f.seed,
                        .checkpoint_dir = f.checkpoint,
                        .checkpoint_every = f.every,
                        .resume_dir = f.resume,
                        .replay = !f.log.empty(),
                        .record = f.record};
  if (!f.quiet)
    options.warn = [](const std::string& m) { std::cerr << "horde run: " << m << "\n"; };
  auto runner_made = Runner::create(horde, std::move(options));
  if (!runner_made.ok()) return fail(runner_made.status());
  Runner& runner = *runner_made.value();
  auto settings = parse_settings(f.settings);
  if (!settings.ok()) return usage("--set " + settings.status().message());
  const SourceOptions src{.robot = f.robot,
                          .log = f.log,
                          .live = f.live,
                          .seed = f.seed,
                          .noise = f.noise,
                          .settings = settings.value(),
                          .steps = f.steps};
  auto source = open_source(src, horde.spec(), runner.resumed_at());
  if (!source.ok()) return fail(source.status());
  Stream& stream = *source.value();

  PredictionCsv predictions(f.out, demons);
  ReturnsCsv returns(f.returns, demons);
  ReportCollector collector;
  ProgressLine progress({.interval_s = f.progress,
                         .end_known = f.steps > 0 && (!f.robot.empty() || default_run),
                         .live = !f.live.empty()});
  if (!f.out.empty()) runner.add_observer(&predictions);
  if (!f.returns.empty()) runner.add_observer(&returns);
  if (!f.report.empty()) runner.add_observer(&collector);
  if (!f.quiet) runner.add_observer(&progress);
  Result<RunSummary> result = runner.run(stream);
  if (!result.ok()) {
    const int code = fail(result.status());
    if (!runner.last_summary().checkpoint.empty())
      std::cerr << "horde run: the learning state was saved to " << runner.checkpoint_path()
                << "\n";
    return code;
  }
  const RunSummary& s = result.value();
  if (!f.live.empty() && s.ended_by_stream && !f.quiet)
    std::cerr << fmt::format("horde run: the robot ended the session after {} steps{}\n",
                             s.learned_rows,
                             f.checkpoint.empty() ? ""
                                                  : "; the state is saved: resume with "
                                                    "--resume " +
                                                        f.checkpoint);
  // With --live stdio, stdout is the robot's channel: the summary goes to stderr.
  std::ostream& out = f.live == "stdio" ? std::cerr : std::cout;
  out << summary_text(horde, stream.info(), s,
                      {.threads = f.threads, .live = !f.live.empty(), .demons = demons});
  if (!f.report.empty()) {
    const std::uint64_t seed = f.log.empty() && f.live.empty() ? f.seed : stream.info().seed;
    auto r =
        write_report({.dir = f.report,
                      .title = fmt::format("horde run: {} demons on {}, {} steps", horde.n_demons(),
                                           stream.info().source, s.counters.observations),
                      .returns_csv = f.returns,
                      .last_step = returns.last_step(),
                      .plotted = plotted,
                      .run_json = run_json(horde, stream.info(), s, seed, f.threads)},
                     horde, collector.groups());
    if (!r.ok()) return fail(r.status());
    if (!r.value().empty()) std::cerr << "horde run: " << r.value() << "\n";
    out << "report: " << in_dir(f.report, "report.md") << "\n";
  }
  std::cerr << frozen_text(horde, "horde run");
  return horde.counters().frozen > 0 ? kExitDiverged : kExitOk;
}

}  // namespace

Subcommand add_run_command(CLI::App& app) {
  auto f = std::make_shared<RunFlags>();
  CLI::App* cmd = app.add_subcommand(
      "run",
      "learn a horde file's demons from a simulated robot, a log or a live robot (no "
      "arguments: the default horde on the simulated Critterbot, with a report)");
  cmd->add_option("hordefile", f->hordefile,
                  "the horde file (docs/horde-file.md); default: the built-in Critterbot horde");
  auto* log = cmd->add_option("--log", f->log,
                              "replay a sensorimotor log, CSV "
                              "(docs/sensorimotor-log.md)");
  auto* robot = cmd->add_option("--robot", f->robot, "run on a simulated robot (`horde robots`)");
  auto* live = cmd->add_option("--live", f->live, "a live robot: tcp://HOST:PORT or stdio");
  log->excludes(robot)->excludes(live);
  robot->excludes(live);
  cmd->add_option("--seed", f->seed, "the simulated robot's seed and the behaviour's");
  cmd->add_option("--noise", f->noise, "scale the simulated sensors' noise (0 = none)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--set", f->settings, "a robot setting NAME=VALUE, e.g. --set floor=wood");
  cmd->add_option("--out", f->out,
                  "write each step's predictions of the chosen demons here (CSV); the returns "
                  "go to OUT.returns.csv unless --returns is given");
  cmd->add_option("--returns", f->returns, "write each completed online return here (CSV)");
  cmd->add_option("--demons", f->demons, "the demons to write (default: those with output = true)")
      ->delimiter(',');
  cmd->add_option("--record", f->record,
                  "record the stream to this sensorimotor log (CSV, with a .json sidecar)");
  cmd->add_option("--report", f->report,
                  "write DIR/report.md with plots of the demons' errors (default: horde-run/)");
  cmd->add_option("--plot", f->plot, "with --report: the demons whose predictions are plotted")
      ->delimiter(',');
  cmd->add_option(
      "--checkpoint", f->checkpoint,
      "save the learning state to DIR/horde.ckpt (at the end, and every --every steps)");
  cmd->add_option("--every", f->every, "with --checkpoint: save every N steps")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--resume", f->resume,
                  "restore DIR/horde.ckpt and go on (a log: after the rows it has seen)");
  cmd->add_option("--threads", f->threads, "worker threads (results do not depend on it)")
      ->check(CLI::Range(std::size_t{1}, std::size_t{256}));
  cmd->add_option("--steps", f->steps,
                  "stop after N steps of this run (a log: default the whole log; a robot: "
                  "required; the default run: 30000)");
  cmd->add_option("--progress", f->progress, "seconds between progress lines on stderr")
      ->check(CLI::PositiveNumber);
  cmd->add_flag("--quiet", f->quiet, "no progress lines");
  return {cmd, [f] { return run(*f); }};
}

}  // namespace horde::cli
