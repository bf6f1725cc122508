#include "cli/run.h"

#include <fmt/format.h>

#include <filesystem>
#include <iostream>
#include <string>
#include <vector>

#include "cli/run_flags.h"
#include "horde/engine/horde.h"
#include "horde/questions/horde_file.h"
#include "horde/run/observers.h"
#include "horde/run/run_outputs.h"
#include "horde/run/run_report.h"
#include "horde/run/runner.h"
#include "horde/run/shipped.h"
#include "horde/run/sources.h"
#include "horde/run/stop_signals.h"
#include "horde/run/summary.h"

namespace horde::cli {
namespace {

// The default run: the built-in horde on the simulated Critterbot, with a report.
constexpr std::size_t kDefaultSteps = 30000;
const std::vector<std::string> kDefaultPlots = {"time_to_obstacle", "time_to_stop", "ir0_in_8",
                                                "light0_in_32"};

// `saved`: where the learning state was saved before the failure, if it was.
int fail(const Status& s, const std::string& saved = "") {
  print_error("run", s.message());
  if (!saved.empty()) std::cerr << "horde run: the learning state was saved to " << saved << "\n";
  return exit_code_for(s);
}

int run(RunFlags f) {
  auto usage = [](const std::string& m) { return print_error("run", m), kExitUsage; };
  const bool default_run = f.hordefile.empty();
  const int n_sources = !f.log.empty() + !f.robot.empty() + !f.live.empty();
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
  RunOutputOptions outputs{.predictions = f.out,
                           .returns = f.returns,
                           .report = f.report,
                           .every = f.out_every,
                           .rotate_bytes = std::uint64_t{f.rotate_mb} * 1000000};
  if (const std::string moved = default_output_paths(outputs); !moved.empty())
    std::cerr << "horde run: " << moved << "\n";
  if (Status s = check_outputs_spare_log(f.log, {outputs.predictions, outputs.returns}, f.record);
      !s.ok())
    return fail(s);

  auto spec = default_run ? load_shipped_horde() : load_horde_file(f.hordefile);
  if (!spec.ok()) return fail(spec.status());
  auto made = Horde::create(spec.value(), {.threads = f.threads});
  if (!made.ok()) return fail(made.status());
  Horde& horde = *made.value();
  auto chosen =
      select_run_demons(horde.spec(), f.demons, f.plot, !f.report.empty(),
                        default_run && f.plot == kDefaultPlots, f.demons.empty() && f.out.empty());
  if (!chosen.ok()) return fail(chosen.status());
  outputs.demons = chosen.value().written;
  outputs.plotted = chosen.value().plotted;
  if (!f.quiet)
    outputs.progress =
        ProgressOptions{.interval_s = f.progress,
                        .end_known = f.steps > 0 && (!f.robot.empty() || default_run),
                        .live = !f.live.empty()};

  if (Status s = install_stop_signals(); !s.ok()) return fail(s);  // SIGINT, SIGTERM, SIGHUP
  RunnerOptions options{.steps = f.steps,
                        .seed = f.seed,
                        .checkpoint_dir = f.checkpoint,
                        .checkpoint_every = f.every,
                        .resume_dir = f.resume,
                        .replay = !f.log.empty(),
                        .record = f.record,
                        .excursions = excursion_options(f.excursions, outputs.report),
                        .stop = &stop_flag()};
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
                          .steps = f.excursions.policy.empty() ? f.steps : 0};  // learned steps
  auto source = open_source(src, horde.spec(), runner.resumed_at());
  if (!source.ok()) return fail(source.status());
  Stream& stream = *source.value();
  auto evaluator = evaluation_for(
      horde, stream, evaluation_options(f.eval, f.steps, outputs.report, f.seed, f.threads));
  if (!evaluator.ok()) return fail(evaluator.status());
  runner.set_state_hook(evaluator.value().get());
  outputs.evaluation = evaluator.value().get();
  outputs.excursions = runner.excursions();
  RunOutputs run_outputs(outputs);
  run_outputs.attach(runner);
  Result<RunSummary> result = runner.run(stream);
  if (!result.ok()) return fail(result.status(), runner.last_summary().checkpoint);
  const RunSummary& s = result.value();
  if (Status e = evaluator.value() ? evaluator.value()->finish() : Status::Ok(); !e.ok())
    return fail(e);
  if (const std::string e = end_text(s, f.checkpoint, !f.live.empty());
      !e.empty() && (s.stop_signal != 0 || !f.quiet))
    std::cerr << "horde run: " << e << "\n";
  // With --live stdio, stdout is the robot's channel: the summary goes to stderr.
  std::ostream& out = f.live == "stdio" ? std::cerr : std::cout;
  out << summary_text(horde, stream.info(), s,
                      {.threads = f.threads, .live = !f.live.empty(), .demons = outputs.demons});
  if (const Excursions* x = runner.excursions()) out << x->summary_text(horde);
  const std::uint64_t seed = f.log.empty() && f.live.empty() ? f.seed : stream.info().seed;
  auto r = run_outputs.write_report(horde, stream.info(), s, seed, f.threads);
  if (!r.ok()) return fail(r.status());
  if (!r.value().empty()) std::cerr << "horde run: " << r.value() << "\n";
  if (!f.report.empty())
    out << "report: " << (std::filesystem::path(outputs.report) / "report.md").string() << "\n";
  std::cerr << frozen_text(horde, "horde run");
  if (s.stop_signal > 0) return stop_exit_code(s.stop_signal);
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
  add_output_flags(cmd, f.get());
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
  add_evaluation_flags(cmd, &f->eval);
  add_excursion_flags(cmd, &f->excursions);
  return {cmd, [f] { return run(*f); }};
}

}  // namespace horde::cli
