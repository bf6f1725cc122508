// The report of a `horde run` (`--report DIR`, and always for the default
// run): every demon's error against its online return, the error of each
// demon group over time, and a few demons' predictions against their actual
// returns, as CSV and as report.md with PNG plots made by matplotlib
// (src/cli/report.py, embedded in the binary).
//
// A demon group is the demons of one engine unit (they share features,
// target policy, gamma, lambda and learner), or, for demons alone in their
// unit, the demons one [[demon]], [[control]] or [[generate]] entry made.
#ifndef HORDE_RUN_RUN_REPORT_H_
#define HORDE_RUN_RUN_REPORT_H_

#include <cstdint>
#include <string>
#include <vector>

#include "horde/engine/horde.h"
#include "horde/util/status.h"

namespace horde::cli {

// Groups of demons, and their errors sampled every few steps from the
// running statistics (no per-demon work inside the step loop).
class GroupErrors {
 public:
  explicit GroupErrors(const Horde& horde);

  std::size_t n_groups() const { return labels_.size(); }
  const std::string& label(std::size_t g) const { return labels_[g]; }
  std::size_t group_of(std::size_t demon) const { return group_of_[demon]; }

  // Records, for each group, the returns completed since the last sample:
  // their count and the mean over the group's demons of RMSE and NRMSE.
  // With `record` false it only takes the current statistics as the base
  // (after a resume: the restored returns are not this run's).
  void sample(const Horde& horde, std::uint64_t step, bool record = true);

  // CSV: step,group,label,returns,rmse,nrmse
  std::string csv() const;

 private:
  std::vector<std::string> labels_;
  std::vector<std::size_t> group_of_;
  // Per demon, the last sample's sums: count, sum of squared errors, sum of
  // returns, sum of squared returns.
  std::vector<double> count_, sse_, sum_g_, sum_g2_;
  std::vector<double> g_returns_, g_rmse_, g_nrmse_;  // scratch per group
  std::vector<std::size_t> g_n_rmse_, g_n_nrmse_;
  std::string csv_;
};

// The normalised RMSE of one demon: RMSE / standard deviation of its
// returns (NaN when it has fewer than 2 returns or constant returns).
double nrmse(const ReturnStats& r);

struct ReportInputs {
  std::string dir;             // where report.md and its files go
  std::string title;           // "horde run: critterbot (simulated), 20000 steps"
  std::string predictions_csv; // the run's --out file (step,time,demon...)
  std::string returns_csv;     // the run's returns file (demon,step,closed_at,...)
  std::vector<std::string> plotted;  // demons whose prediction and return are plotted
  std::string run_json;        // facts of the run, as a JSON object's text
};

// Writes DIR/demons.csv (every demon's error), DIR/groups.csv (the group
// curves) and DIR/run.json, then runs the report script with Debian's
// python3 to write DIR/report.md and its PNGs. If python3 or matplotlib is
// missing, report.md still says where the numbers are, without plots, and
// the returned message says why (never an error: learning is done).
Result<std::string> write_report(const ReportInputs& in, const Horde& horde,
                                 const GroupErrors& groups);

}  // namespace horde::cli

#endif  // HORDE_RUN_RUN_REPORT_H_
