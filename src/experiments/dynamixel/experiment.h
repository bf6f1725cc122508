// thesis-dynamixel, the experiment: the runs recorded once and shared by the
// sweep's cells, and what the sweep found arranged as the thesis' figures
// need it (analysis.cc), written up by report.cc.
#ifndef HORDE_SRC_EXPERIMENTS_DYNAMIXEL_EXPERIMENT_H_
#define HORDE_SRC_EXPERIMENTS_DYNAMIXEL_EXPERIMENT_H_

#include <algorithm>
#include <cstddef>
#include <limits>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "experiments/dynamixel/dynamixel.h"
#include "horde/experiments/experiment.h"
#include "horde/experiments/sweep.h"

namespace horde::experiments::dynamixel {

inline constexpr std::string_view kName = "thesis-dynamixel";
inline constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

struct LearnerName {
  const char* name;   // canonical, as the sweep files name it
  const char* title;  // as the thesis writes it
};
// The thesis' ten prediction learners, in its order (section 5.1); the
// index is what best_learner_* reports.
inline constexpr LearnerName kLearners[] = {
    {"td", "TD(λ)"},     {"gtd", "GTD(λ)"},     {"gtd2", "GTD2(λ)"}, {"htd", "HTD(λ)"},
    {"pgtd", "PGTD(λ)"}, {"pgtd2", "PGTD2(λ)"}, {"etd", "ETD(λ)"},   {"etdb", "ETD(λ, β)"},
    {"abtd", "ABTD(ζ)"}, {"ptd", "PTD(λ)"}};
inline constexpr double kTraces[] = {0.0, 0.95};  // the lambdas of figures 6.2-6.5

const char* title_of(std::string_view learner);
double param_of(const SweepSetting& s, std::string_view name);
// The trace parameter: lambda, or zeta for ABTD (the thesis plots them as one).
double trace_of(const SweepSetting& s);
// "0.95" -> "lambda0.95": the suffix of the numbers' names.
std::string lambda_key(double lambda);

// Every run's recording, made once before the sweep (in parallel over the
// runs) and shared by the sweep's cells and the learning curves.
class Recordings {
 public:
  Status record(const SweepSpec& spec, const ExperimentOptions& options);
  const RunData& run(std::size_t r) const { return *runs_[r]; }
  // dynamixel_task() whose prepare hands out these recordings.
  SweepTask task() const;

 private:
  std::vector<std::shared_ptr<const RunData>> runs_;
};

// A learner's best setting at one trace value, and its learning curve.
struct Best {
  std::string learner;
  double lambda = kNaN;
  std::size_t setting = 0;   // index into the sweep's settings
  std::vector<double> mean;  // learning curve (the best settings at kTraces only)
  std::vector<double> stderr_;
  std::vector<double> steps;
  std::vector<double> finals;  // the last MSRE of each run
};

// What the sweep found, arranged as the thesis' figures need it.
struct Analysis {
  std::vector<SweepSetting> settings;
  std::vector<Best> best;           // per learner and trace value, learners in kLearners order
  double initial = kNaN;            // MSRE of w = 0, mean over runs
  std::vector<bool> target_sample;  // per run: an evaluation sample at the target
  std::size_t runs = 0;
  std::size_t cells = 0;
  double record_seconds = 0.0;
  double sweep_seconds = 0.0;

  const Best* find(std::string_view learner, double lambda) const;
  double asymptotic(std::string_view learner, double lambda) const;
  // The trace values swept for a learner, ascending.
  std::vector<double> lambdas(std::string_view learner) const;
};

// Each learner's lowest asymptotic MSRE at each trace value, over the other
// parameters; settings that diverged in any run never count.
std::vector<Best> choose_best(const std::vector<SweepSetting>& settings);

// Replays the best settings at lambda 0 and 0.95 on every run for their mean
// learning curves (the sweep keeps only per-cell files), and measures the
// MSRE of w = 0.
Status learning_curves(const SweepSpec& spec, const ExperimentOptions& options,
                       const Recordings& recordings, Analysis* a);

// The numbers the findings rest on (docs/experiments/thesis-dynamixel.md).
ExperimentResult numbers(const Analysis& a);

// Writes DIR/report.md and its CSVs; sets "wall_seconds" in r.
Status write_report(const ExperimentOptions& options, const SweepSpec& spec,
                    const std::string& sweep_file, const Analysis& a, ExperimentResult& r,
                    double wall);

// The experiment (run_thesis_dynamixel, experiments.h).
Result<ExperimentResult> run_experiment(const ExperimentOptions& options);

}  // namespace horde::experiments::dynamixel

#endif  // HORDE_SRC_EXPERIMENTS_DYNAMIXEL_EXPERIMENT_H_
