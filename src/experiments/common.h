// What the experiments share: their shipped files, worker threads, progress
// lines, their reports' start and common values, and the statistics the
// papers report.
#ifndef HORDE_SRC_EXPERIMENTS_COMMON_H_
#define HORDE_SRC_EXPERIMENTS_COMMON_H_

#include <chrono>
#include <cstddef>
#include <functional>
#include <mutex>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "experiments/report_template.h"
#include "horde/experiments/experiment.h"
#include "horde/experiments/sweep.h"
#include "horde/questions/horde_spec.h"
#include "horde/report/report.h"
#include "horde/robots/robot.h"
#include "horde/util/status.h"

namespace horde::experiments {

// The horde file or sweep file shipped in examples/ under this base name
// ("time_to_stop.toml"), parsed; it is embedded in the binary, so experiments
// run from any directory.
Result<HordeSpec> shipped_horde(std::string_view file);
Result<SweepSpec> shipped_sweep(std::string_view file);
// Its text, for reports that quote it.
Result<std::string> shipped_text(std::string_view file);

// options.threads, or every core when it is 0 (at least 1).
std::size_t worker_threads(const ExperimentOptions& options);

// Runs fn(0) .. fn(n-1) on up to `threads` threads and returns the first
// failure (the rest still finish). fn must be safe to call concurrently.
Status parallel_for(std::size_t n, std::size_t threads,
                    const std::function<Status(std::size_t)>& fn);

// An experiment's report: DIR/report.md with its title, and its prose, the
// template src/experiments/templates/EXPERIMENT.md.
struct ProseReport {
  Report report;
  ReportTemplate prose;
};
Result<ProseReport> start_report(std::string_view experiment, const ExperimentOptions& options,
                                 std::string title);

// A demon's question and answer in a report's text: {{demon}}, {{horde_file}},
// {{gamma}} (its expression), {{lambda}}, {{learner}}, {{alpha}} and
// {{alpha_h}}, before `more`.
TemplateValues demon_values(const DemonSpec& d, std::string_view horde_file, TemplateValues more);

// The values of a report's "wall-time" section: {{wall}} (seconds),
// {{threads}} and {{quick_note}} (" (quick mode)" in quick mode, else "").
TemplateValues wall_time_values(double wall, const ExperimentOptions& options);

// Prints "horde experiment NAME: line" on stderr when options.progress.
void progress(const ExperimentOptions& options, std::string_view name, std::string_view line);

// "what done/total" progress lines for work finishing on many threads, at
// most one every `period` (and the last one always).
class RunProgress {
 public:
  RunProgress(const ExperimentOptions& options, std::string_view name, std::string what,
              std::size_t total, std::chrono::seconds period = std::chrono::seconds(2));
  void done();  // thread-safe

 private:
  const ExperimentOptions& options_;
  std::string name_;
  std::string what_;
  std::size_t total_;
  std::chrono::seconds period_;
  std::mutex mu_;
  std::size_t done_ = 0;
  std::chrono::steady_clock::time_point last_;
};

// How a robot's readings reach a horde, for the experiments that rebuild a
// demon's greedy policy from its weights with a mirror of the engine's
// feature set: which reading each of the horde's sensors is, and which of
// those each signal is.
struct SensorWiring {
  std::vector<std::size_t> robot_sensor;   // (horde sensors) index into the robot's readings
  std::vector<std::size_t> signal_sensor;  // (signals) horde sensor index, kNone if derived

  // The horde's observation, then the mirror's signals (derived ones NaN).
  void fill(std::span<const double> readings, std::span<double> observation,
            std::span<double> signals) const;
  void signals_of(std::span<const double> observation, std::span<double> signals) const;
};
// Wires every sensor signal of `spec` to the robot's reading of that name;
// an error naming the experiment and the sensor the robot lacks.
Result<SensorWiring> wire_sensors(std::string_view experiment, const HordeSpec& spec,
                                  const RobotInfo& robot);
// An error unless every tile input of feature set `set` reads a sensor (a
// mirror cannot compute derived signals).
Status check_features_read_sensors(std::string_view experiment, const HordeSpec& spec,
                                   const SensorWiring& wiring, std::size_t set);

// ABTD's psi0 = 1 / max_{s,a} max(pi, b) and psi_max = 1 / min_{s,a}
// max(pi, b) (docs/learners.md, after Mahmood et al. 2017) for policies that
// do not depend on the state, over the actions either policy takes.
std::pair<double, double> abtd_psi(std::span<const double> pi, std::span<const double> b);

// Mean and standard error (sample sd / sqrt(n); 0 for n < 2).
double mean(std::span<const double> v);
double standard_error(std::span<const double> v);

}  // namespace horde::experiments

#endif  // HORDE_SRC_EXPERIMENTS_COMMON_H_
