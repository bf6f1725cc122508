// Parameter sweeps: a grid over learner parameters and independent runs,
// evaluated in parallel over the cores, resumable, written as one tidy CSV
// with the papers' standard plots (`horde sweep SWEEPFILE`, docs/sweeps.md).
//
// A sweep file (TOML) names a task (what one cell computes: learn on one
// run's data with one learner and one parameter setting, and evaluate at
// points along the way), the number of runs, and per learner the grid:
//
//   task = "thesis-dynamixel"     # horde sweep --list-tasks
//   runs = 30
//   seed = 1
//   facet = "lambda"              # one plot per value of this parameter
//   [grid]                        # named value lists the learners take
//   alpha = { scale = 0.0125, powers_of_two = [-10, 3] }   # 0.1 * 2^x / 8
//   eta = { powers_of_two = [-10, 2], step = 2 }
//   lambda = [0, 0.2, 0.4, 0.6, 0.8, 0.9, 0.95, 1]
//   [[learner]]
//   algorithm = "td"
//   params = ["alpha", "lambda"]  # taken from [grid]
//   [[learner]]
//   algorithm = "gtd"
//   params = ["alpha", "eta", "lambda"]
//   lambda = [0, 0.95]            # a key given here overrides [grid]
//
// A value list is a TOML array of numbers, or a table
// { powers_of_two = [from, to], step = 1, scale = 1 } meaning
// scale * 2^x for x = from, from + step, ..., to.
//
// Cells: for each learner, the cross product of its parameters (in the
// order of `params`, then the inline keys in file order), times runs
// 0 .. runs-1. Each finished cell is written to DIR/cells/<hash>.csv
// atomically; a restarted sweep skips cells whose file is there, so an
// interrupted sweep loses at most the cells in flight.
//
// Parameters as the papers name them map onto LearnerParams
// (to_learner_spec): alpha, alpha_h (or eta: alpha_h = eta * alpha), beta,
// zeta, epsilon; lambda is the trace-decay parameter of the transitions, which
// a task reads with cell.param("lambda").
#ifndef HORDE_EXPERIMENTS_SWEEP_H_
#define HORDE_EXPERIMENTS_SWEEP_H_

#include <cstddef>
#include <cstdint>
#include <functional>
#include <limits>
#include <memory>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "horde/learners/registry.h"
#include "horde/questions/horde_spec.h"
#include "horde/util/status.h"

namespace horde {

// One cell of a sweep: a learner, one value of each of its parameters, a run.
struct SweepCell {
  std::string learner;                                      // canonical algorithm name
  std::vector<std::pair<std::string, double>> params = {};  // name, value
  std::size_t run = 0;
  std::uint64_t seed = 0;  // the sweep's seed + run

  // The value of parameter `name`, or `fallback` when the cell has none.
  double param(std::string_view name,
               double fallback = std::numeric_limits<double>::quiet_NaN()) const;
  // "gtd alpha=0.0125 eta=0.25 lambda=0" (no run): the parameter setting.
  std::string setting() const;
  // setting() + " run=3": unique within a sweep.
  std::string id() const;
};

// The learner a cell describes: algorithm, alpha, alpha_h (eta * alpha when
// eta is given), beta, zeta, epsilon. Other LearnerParams fields keep their
// defaults; the task sets what depends on its data (ABTD's psi0, psi_max).
LearnerSpec to_learner_spec(const SweepCell& cell);

// Everything the cells of one run share (the recorded stream, the
// evaluation set), built once per run by SweepTask::prepare.
struct SweepRunData {
  virtual ~SweepRunData() = default;
};

// One evaluation point of a cell: x (the step, say) and one value per metric.
struct SweepRow {
  double x = 0.0;
  std::vector<double> metrics = {};  // in SweepTask::metrics order
};

// What each cell of a sweep computes.
struct SweepTask {
  std::string name;         // "thesis-dynamixel"
  std::string description;  // one line for `horde sweep --list-tasks`
  std::string x_name = "step";
  // Anything else a cell's result depends on (a user sweep's horde file,
  // source and metric): part of each cell file's key when not empty.
  std::string key = {};
  std::vector<std::string> metrics = {"msre"};  // the first ranks settings
  bool lower_is_better = true;
  // The asymptotic value of a cell is the mean of its first metric over the
  // last tail_fraction of its rows (at least one row): the thesis' measure.
  double tail_fraction = 0.1;
  // Builds the data every cell of run `run` shares. May be called for
  // different runs at once, from different threads.
  std::function<Result<std::shared_ptr<const SweepRunData>>(std::size_t run, std::uint64_t seed,
                                                            bool quick)>
      prepare;
  // Learns and evaluates one cell. May be called for many cells at once.
  // InvalidArgument for a learner or parameter the task cannot use.
  std::function<Result<std::vector<SweepRow>>(const SweepCell& cell, const SweepRunData& data,
                                              bool quick)>
      evaluate;
};

// The tasks horde ships (the thesis' three case studies).
const std::vector<SweepTask>& sweep_tasks();
const SweepTask* find_sweep_task(std::string_view name);

// A learner of a sweep file and its grid.
struct SweepLearner {
  std::string algorithm;                                               // canonical
  std::vector<std::pair<std::string, std::vector<double>>> grid = {};  // name, values
};

struct UserSweep;  // below

// A parsed sweep file.
struct SweepSpec {
  std::string file = {};  // for messages
  std::string task;
  std::size_t runs = 1;
  std::uint64_t seed = 1;
  std::string facet = {};  // a parameter name, or empty
  std::vector<SweepLearner> learners = {};
  // A user sweep (a [sweep] table): its horde, source and metric; null for
  // a sweep of a built-in task.
  std::shared_ptr<const UserSweep> user = {};

  // Every cell, run-major (all cells of run 0 first), so that a run's shared
  // data can be freed once its cells are done.
  std::vector<SweepCell> cells() const;
};

// Reads a sweep file. Messages start with "file:line:column: " and say what
// was expected (an unknown learner lists the learners; an unknown parameter
// the ones that learner reads).
Result<SweepSpec> load_sweep_file(const std::string& path);
Result<SweepSpec> parse_sweep_file(std::string_view text, const std::string& file);

struct SweepOptions {
  std::string out_dir;       // created if missing
  std::size_t threads = 0;   // 0 = every core
  bool quick = false;        // passed to the task
  std::size_t max_runs = 0;  // > 0: only runs 0 .. max_runs-1
  bool progress = true;      // a progress bar with a time estimate on stderr
  bool plots = true;
};

// The summary of one parameter setting over its runs.
struct SweepSetting {
  std::string learner;
  std::vector<std::pair<std::string, double>> params = {};
  std::size_t runs = 0;
  double asymptotic = 0.0;         // mean over runs of each cell's asymptotic value
  double asymptotic_stderr = 0.0;  // standard error over runs
  double mean = 0.0;               // mean over runs and rows (area under the curve)
  bool diverged = false;           // a run produced a non-finite metric
};

struct SweepResult {
  std::size_t cells = 0;     // in the sweep
  std::size_t computed = 0;  // evaluated by this call
  std::size_t reused = 0;    // found on disk from an earlier call
  double wall_seconds = 0.0;
  std::vector<SweepSetting> settings = {};  // every setting, in cell order
  // Index into settings of the best setting of each learner (per facet value
  // when the sweep has a facet): learner, facet value (NaN without a facet).
  struct Best {
    std::string learner;
    double facet_value;
    std::size_t setting;
  };
  std::vector<Best> best = {};
};

// Runs every cell not already on disk, then writes DIR/results.csv (one row
// per cell and evaluation point: learner, each parameter, run, x, metrics),
// DIR/settings.csv (one row per setting), DIR/best.csv, DIR/sweep.toml (the
// spec), DIR/report.md and the standard plots: learning curves of the best
// setting per learner (mean and standard error over runs) and step-size
// sensitivity (asymptotic value against alpha, best over the other
// parameters), one of each per facet value.
// A cell that fails stops the sweep with its status; finished cells stay.
Result<SweepResult> run_sweep(const SweepSpec& spec, const SweepTask& task,
                              const SweepOptions& options);
// The same, with the task the spec names (NotFound lists the tasks), or the
// user sweep's own task.
Result<SweepResult> run_sweep(const SweepSpec& spec, const SweepOptions& options);

// ---- user sweeps -------------------------------------------------------------------
//
// A sweep of one's own question: any horde file, a source, a grid over the
// learner parameters of chosen demons, and a metric of chosen demons
// (docs/sweeps.md):
//
//   [sweep]
//   horde = "../hordes/nexting.toml"  # relative to the sweep file
//   robot = "critterbot"               # a simulated robot, or log = "run.csv"
//   steps = 3000
//   runs = 3                           # seeds seed .. seed + runs - 1 (seed = 1)
//   metric = "nrmse"                   # or "greedy_score" (a control demon's)
//   demons = "ir0_in_*"                # the judged demons: the median over them
//   [[sweep.grid]]
//   demons = "*_in_*"                  # whose parameters the grid sets
//   alpha = [0.001, 0.003, 0.01]
//
// The NRMSE of a demon is judged by rollouts (run/evaluation.h, every
// max(steps / 100, 1) steps) on a simulated robot, by its counted online
// returns (GroupErrors::final_nrmse) on a log or with evaluation =
// "returns": RMSE over the last 10 % of the run / the deviation of the
// demon's returns. One row per cell: x = the run's steps, the metric.

// One axis of a user sweep's grid: a parameter of the demons one
// [[sweep.grid]] entry selects.
struct UserSweepAxis {
  std::string name;                        // the column: the parameter, or "entry.parameter"
  std::string param;                       // alpha, alpha_h, eta, beta, ..., lambda
  std::string demons;                      // the entry's glob
  std::vector<std::size_t> selected = {};  // the demons it sets (engine order)
  std::vector<double> values = {};
};

struct UserSweep {
  std::string file;        // the sweep file, for messages
  std::string horde_file;  // as resolved
  std::shared_ptr<const HordeSpec> horde;
  std::string robot = {}, log = {};  // exactly one
  double noise = 1.0;
  std::uint64_t steps = 0;       // 0 with a log: all of it
  std::string metric = "nrmse";  // or "greedy_score"
  bool rollout = true;           // false: counted online returns
  std::uint64_t every = 1;       // rollout evaluation states, in steps
  double budget = 8.0;           // EvaluationOptions::budget
  std::uint64_t horizon = 0;     // EvaluationOptions::horizon (0: the horde's)
  std::string demons;            // the judged demons' glob
  std::vector<std::size_t> judged = {};
  std::vector<UserSweepAxis> axes = {};
  std::string x;  // the sensitivity plots' axis
  // A hash of the horde file's text and the log's size: with the rest, the
  // key of each cell file, so that a changed horde or log is recomputed.
  std::string fingerprint = {};
};

// Whether a sweep file's text is a user sweep (has a [sweep] table).
bool is_user_sweep(std::string_view text);
// Reads a user sweep: the horde file it names (relative to `file`'s folder,
// else shipped under its base name), the source, the grid. Messages are
// "file:line:column: key: what was expected".
Result<SweepSpec> parse_user_sweep(std::string_view text, const std::string& file);
// The task that runs a user sweep's cells.
SweepTask user_sweep_task(const SweepSpec& spec);
// '*' any run of characters, '?' one character, the rest itself.
bool glob_match(std::string_view pattern, std::string_view name);
// The metric of one cell, as run_sweep computes it: a fresh Horde with the
// cell's parameters, run on the source with the cell's seed.
Result<double> user_sweep_metric(const UserSweep& sweep, const SweepCell& cell);

}  // namespace horde

#endif  // HORDE_EXPERIMENTS_SWEEP_H_
