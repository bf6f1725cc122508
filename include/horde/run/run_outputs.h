// The outputs of a run as `horde run` writes them: each step's predictions
// (CSV), the completed returns (CSV), the report's collector, the progress
// line, and the report once the run is done. Each observer is attached to the
// runner only when its output was asked for, so a run that writes nothing
// pays nothing for them.
#ifndef HORDE_RUN_RUN_OUTPUTS_H_
#define HORDE_RUN_RUN_OUTPUTS_H_

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "horde/run/observers.h"
#include "horde/run/run_report.h"
#include "horde/run/runner.h"

namespace horde {

class RolloutEvaluator;  // run/evaluation.h

struct RunOutputOptions {
  std::string predictions;                  // each step's predictions; "" for none
  std::string returns;                      // each completed return; "" for none
  std::string report;                       // the report's folder; "" for none
  std::vector<std::size_t> demons;          // the demons written
  std::vector<std::string> plotted;         // with a report: the demons plotted
  std::uint64_t every = 1;                  // write every Nth step's predictions
  std::uint64_t rotate_bytes = 0;           // start a new part of the predictions every N bytes
  std::optional<ProgressOptions> progress;  // none: no progress line
  // The run's rollout evaluation (attached to the runner by its owner, which
  // keeps it alive): with a report, its results judge the demons.
  const RolloutEvaluator* evaluation = nullptr;
  // The run's excursions (Runner::excursions()), for the report's section.
  const Excursions* excursions = nullptr;
};

// The results of a finished evaluator, for the report. REQUIRES: the run is over.
RolloutResults rollout_results(const RolloutEvaluator& evaluator);

// Where the outputs go. A report folder that already holds an earlier run's
// report (report.md, predictions.csv or returns.csv) is never written over:
// the report moves on to the first of DIR-2, DIR-3, ... that holds none, so
// that running the same command twice keeps both runs. Then the CSVs that
// were not given go inside the report's folder (predictions.csv,
// returns.csv), and the returns beside the predictions (OUT.returns.csv).
// Returns a note saying where the report moved, or "" when it did not.
std::string default_output_paths(RunOutputOptions& options);

// DIR when it holds no earlier run's report, else the first free DIR-N, N >= 2.
std::string unused_report_dir(const std::string& dir);

class RunOutputs {
 public:
  explicit RunOutputs(RunOutputOptions options);
  RunOutputs(const RunOutputs&) = delete;
  RunOutputs& operator=(const RunOutputs&) = delete;

  void attach(Runner& runner);

  // With a report folder: writes the report of the finished run (see
  // write_run_report); returns a note to show (why a plot is missing), or
  // "" . Without one: "".
  Result<std::string> write_report(const Horde& horde, const StreamInfo& stream,
                                   const RunSummary& summary, std::uint64_t seed,
                                   std::size_t threads) const;

 private:
  RunOutputOptions options_;
  PredictionCsv predictions_;
  ReturnsCsv returns_;
  ReportCollector collector_;
  ProgressLine progress_;
};

}  // namespace horde

#endif  // HORDE_RUN_RUN_OUTPUTS_H_
