// thesis-time-to-align, the experiment: what experiment.cc gathers from the
// sweep and the baselines, and report.cc writes up.
#ifndef HORDE_SRC_EXPERIMENTS_TIME_TO_ALIGN_EXPERIMENT_H_
#define HORDE_SRC_EXPERIMENTS_TIME_TO_ALIGN_EXPERIMENT_H_

#include <array>
#include <chrono>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "experiments/time_to_align/time_to_align.h"
#include "horde/experiments/experiment.h"
#include "horde/report/report.h"

namespace horde::experiments::time_to_align {

using Clock = std::chrono::steady_clock;

// What one cell of the sweep produced, kept for the report.
struct CellOutput {
  std::vector<SweepRow> rows;
  ActionValueCurve curve;
};

// The cells' outputs and the runs' recordings, gathered from the sweep's
// threads: the sweep writes only the metrics, figure 7.2 needs the weights.
class Collector {
 public:
  void keep(std::uint64_t seed, std::shared_ptr<const SweepRunData> data);
  void put(const std::string& id, CellOutput out);
  std::shared_ptr<const SweepRunData> data(std::uint64_t seed) const;
  const CellOutput* cell(const std::string& id) const;

 private:
  mutable std::mutex mu_;
  std::map<std::uint64_t, std::shared_ptr<const SweepRunData>> data_;
  std::map<std::string, CellOutput> cells_;
};

// The baselines' returns per start: [start][episode].
struct Baselines {
  std::vector<std::vector<double>> random, optimal;
  double mean(bool of_random) const;
  // The mean return of the optimal policy from start i.
  double optimal_from(std::size_t i) const;
};

// One learner's results over the runs: rows[run][point].
struct LearnerResult {
  std::string learner;
  std::string setting;
  std::vector<const CellOutput*> runs;
  std::size_t points() const { return runs.empty() ? 0 : runs.front()->rows.size(); }
  std::vector<double> at(std::size_t p, std::size_t metric = 0) const;
};

// Greedy-GQ's second step size: its selected setting with eta replaced by
// each of these, on every run (the thesis' eta = 4 is the grid's largest;
// eta = 0 leaves h at 0, which makes Greedy-GQ(0) Q-learning exactly).
inline constexpr std::array<double, 5> kEtaStudy = {0.0, 0.0625, 0.25, 1.0, 4.0};

// Everything the report is written from.
struct Findings {
  const SweepSpec* spec = nullptr;
  std::size_t runs = 0;
  std::vector<LearnerResult> results;
  const Baselines* baselines = nullptr;
  const Collector* collector = nullptr;
  std::optional<Table> eta_study;  // rows eta, run, return, q_max (full mode)
  std::size_t cells = 0;
  double sweep_seconds = 0.0;
  Clock::time_point start;
};

std::string learner_title(std::string_view learner);
double q_max(const ActionValueCurve& c);

// Writes DIR/report.md and the CSVs, and returns the experiment's numbers.
Result<ExperimentResult> write_report(const ExperimentOptions& options, const Findings& f);

}  // namespace horde::experiments::time_to_align

#endif  // HORDE_SRC_EXPERIMENTS_TIME_TO_ALIGN_EXPERIMENT_H_
