// The report of a run (`horde run --report DIR`, and always for the default
// run): every demon's error against its online return, the error of each
// demon group over time, and a few demons' predictions against their actual
// returns, as CSV and as report.md with PNG plots. It is a report of the
// report layer (report/report.h): the figures are PlotSpecs drawn from the
// CSVs by its plot script, so they can be redrawn from the folder alone.
//
// A demon group is the demons of one engine unit (they share features,
// target policy, gamma, lambda and learner), or, for demons alone in their
// unit, the demons one [[demon]], [[control]] or [[generate]] entry made.
#ifndef HORDE_RUN_RUN_REPORT_H_
#define HORDE_RUN_RUN_REPORT_H_

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "horde/engine/horde.h"
#include "horde/run/excursions.h"
#include "horde/run/runner.h"
#include "horde/streams/stream.h"
#include "horde/util/status.h"

namespace horde {

// Groups of demons, and their errors over the run. Inside the step loop it
// only takes, every few steps, each demon's returns completed since the last
// sample (their count and squared error); after the run, finish() turns them
// into curves whose normaliser is fixed per demon: the standard deviation of
// all its returns over the run. (A window's own deviation would make a window
// of nearly constant returns spike to 1e5.)
class GroupErrors {
 public:
  explicit GroupErrors(const Horde& horde);
  std::size_t n_groups() const { return labels_.size(); }
  const std::string& label(std::size_t g) const { return labels_[g]; }
  std::size_t group_of(std::size_t demon) const { return group_of_[demon]; }
  // Records the returns completed since the last sample. With `record` false
  // it only takes the current statistics as the base (after a resume: the
  // restored returns are not this run's). Past kMaxSamples samples, adjacent
  // windows are merged, so memory stays bounded on a run of any length.
  void sample(const Horde& horde, std::uint64_t step, bool record = true);
  // Computes csv() and each demon's final error from the samples.
  void finish(const Horde& horde);
  // CSV: step,group,label,returns,rmse,nrmse: per window, the returns
  // completed in it and the mean over the group's demons (not frozen, with
  // returns in the window) of the window's RMSE and of RMSE / the demon's
  // fixed normaliser. Only the header before finish().
  const std::string& csv() const { return csv_; }
  // The groups with a finite NRMSE in some window (the lines of the plot).
  std::size_t groups_with_nrmse() const { return groups_with_nrmse_; }
  bool any_nrmse() const { return groups_with_nrmse_ > 0; }
  bool has_nrmse(std::size_t g) const { return has_nrmse_[g]; }
  // After finish(): the NRMSE of a demon over the returns completed in the
  // last 10 % of the run (its fixed normaliser), NaN when it has none there,
  // is frozen, or its returns do not vary.
  double final_nrmse(std::size_t demon) const { return final_nrmse_[demon]; }

  static constexpr std::size_t kMaxSamples = 400;

 private:
  std::vector<std::string> labels_;
  std::vector<std::size_t> group_of_;
  // Per demon, the last sample's sums: count, sum of squared errors.
  std::vector<double> count_, sse_;
  // Per recorded window: its last step, and per demon (flattened window x
  // demon) the returns completed in it and their summed squared error.
  std::vector<std::uint64_t> steps_;
  std::vector<double> win_n_, win_sse_;
  std::vector<double> final_nrmse_;
  std::string csv_;
  std::vector<bool> has_nrmse_;  // (n_groups), after finish()
  std::size_t groups_with_nrmse_ = 0;
};

// The normalised RMSE of one demon: RMSE / standard deviation of its
// returns (NaN when it has fewer than 2 returns or constant returns).
double nrmse(const ReturnStats& r);

// The demons whose predictions and returns the report plots: those named
// (InvalidArgument "--plot: no demon ..." unless `lenient`, which skips
// unknown names), else the first demon of each of the first four groups of
// file entries.
Result<std::vector<std::string>> plotted_demons(const HordeSpec& spec,
                                                const std::vector<std::string>& names,
                                                bool lenient);

// The demons a run with a report writes: the plotted ones, and `chosen`
// unless `plotted_only` (a default run has a thousand demons: their every
// prediction would take most of the time). In the horde's order.
std::vector<std::size_t> report_demons(const HordeSpec& spec, std::vector<std::size_t> chosen,
                                       const std::vector<std::string>& plotted, bool plotted_only);

// The demons a run writes (`demons`: names from --demons, empty for those
// with output = true) and, with a report, the ones it plots (`plot`; unknown
// names skipped when `lenient`), narrowed by report_demons() when
// `plotted_only`.
struct RunDemons {
  std::vector<std::size_t> written;
  std::vector<std::string> plotted;
};
Result<RunDemons> select_run_demons(const HordeSpec& spec, const std::vector<std::string>& demons,
                                    const std::vector<std::string>& plot, bool report, bool lenient,
                                    bool plotted_only);

// run.json: the facts of a run (source, horde file, seed, steps, throughput,
// counters, memory), as a JSON object's text.
std::string run_json(const Horde& horde, const StreamInfo& stream, const RunSummary& summary,
                     std::uint64_t seed, std::size_t threads);

struct EvaluationCurves;  // run/evaluation.h

// What a rollout evaluation (run/evaluation.h) gives the report, as plain
// data (run_outputs.h's rollout_results() takes it from an evaluator): a
// report can then be written from curves made by hand.
struct RolloutResults {
  const EvaluationCurves* curves = nullptr;  // required; outlives the report's writing
  std::vector<std::string> reasons;   // (n_demons) why not evaluated by rollout, "" if it was
  std::vector<double> greedy_scores;  // (n_demons) control demons' greedy score, else NaN
  std::vector<std::string> policies;  // the rollout policies, in words
  std::uint64_t every = 0;            // steps between evaluation states
  std::uint64_t states = 0;           // evaluation states rolled out from
  std::uint64_t skipped = 0;          // states skipped for the budget
  std::uint64_t rollout_steps = 0;    // robot steps spent in rollouts
  double seconds = 0.0;               // wall time spent evaluating
  std::string csv;  // its samples (demon,step,prediction,return,length,converged); "": none
};

struct ReportInputs {
  std::string dir;          // where report.md and its files go
  std::string title;        // "horde run: 1099 demons on critterbot (simulated), 3000 steps"
  std::string returns_csv;  // the run's returns file (demon,step,closed_at,...)
  std::optional<std::uint64_t> last_step;  // its last step (ReturnsCsv::last_step())
  std::vector<std::string> plotted;        // demons whose prediction and return are plotted
  std::string run_json;                    // facts of the run, as a JSON object's text
  // The run's rollout evaluation, when it had one: then the primary
  // judgement of every demon (nullptr: the counted returns alone).
  const RolloutResults* rollouts = nullptr;
  // The run's excursions (run/excursions.h), when it had some: a section of
  // their demons' errors against the excursions' returns.
  const Excursions* excursions = nullptr;
};

// Writes DIR/demons.csv (every demon's error), DIR/groups.csv,
// DIR/group_errors.csv (the group curves), DIR/final_errors.csv (each
// group's error over the run), DIR/plotted.csv and DIR/run.json, then
// report.md with predictions.png, group_errors.png and final_errors.png
// drawn by the report layer's plot script, and, when off-policy demons'
// counted returns are in the returns file, return_lengths.csv and .png (their
// lengths against the rollouts' when there are rollouts). Returns the
// verdict, one line on how the demons were judged ("1099 demons: 880
// evaluated by their returns, median final NRMSE 0.4; 219 no counted
// return"), which also opens report.md.
//
// With `rollouts`, the rollout returns judge every demon they can:
// evaluation_groups.csv and evaluation_groups.png (the group curves from the
// rollouts), greedy_scores.csv and .png (control demons' greedy score per
// window), demons.csv's columns rollout_samples, rollout_final_nrmse and
// greedy_score, and a verdict "1099 demons: 1061 evaluated by rollout,
// median final NRMSE 0.31; 3 frozen; ...". A demon's rollout NRMSE in a
// window is sqrt(sse / n) / EvaluationCurves::normaliser(k); its final NRMSE
// pools the windows that end in the last 10 % of the run (and the last).
//
// If Python or matplotlib is missing or the script fails, report.md still has
// every table and the returned message also says why (never an error:
// learning is done). IOError when a file cannot be written.
Result<std::string> write_report(const ReportInputs& in, const Horde& horde,
                                 const GroupErrors& groups);

// The report of a finished run, titled and with run.json from the run's own
// facts: what `horde run --report DIR` writes once the runner returns.
struct RunReportRequest {
  std::string dir;
  std::string returns_csv;
  std::optional<std::uint64_t> last_step;
  std::vector<std::string> plotted;
  std::uint64_t seed = 0;  // recorded in run.json
  std::size_t threads = 1;
  const RolloutResults* rollouts = nullptr;  // see ReportInputs
  const Excursions* excursions = nullptr;    // see ReportInputs
};
Result<std::string> write_run_report(const RunReportRequest& request, const Horde& horde,
                                     const StreamInfo& stream, const RunSummary& summary,
                                     const GroupErrors& groups);

}  // namespace horde

#endif  // HORDE_RUN_RUN_REPORT_H_
