// The text a finished run ends with (`horde run` prints it on stdout):
// throughput, the engine's and the stream's counters, and for a few demons a
// CSV table of their online check (docs/cli.md, "horde run").
//
//   3000 rows (3000 learned from this run), 2999 transitions learned, 2593.3 steps/s with ...
//   observations skipped for a missing signal: 0; readings held: 0; demons frozen: 0; ...
//   demon,returns,mse,rmse,mean_error,mean_prediction,mean_return,frozen_at,note
//   time_to_obstacle,292,0.273889,0.523344,...,"off-policy: only returns along which ..."
#ifndef HORDE_RUN_SUMMARY_H_
#define HORDE_RUN_SUMMARY_H_

#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

#include "horde/engine/horde.h"
#include "horde/run/runner.h"
#include "horde/streams/stream.h"

namespace horde {

struct SummaryOptions {
  std::size_t threads = 1;
  bool live = false;                // a live robot: its stream's counters too
  std::vector<std::size_t> demons;  // the table's demons (none when more than 50)
};

std::string summary_text(const Horde& horde, const StreamInfo& stream, const RunSummary& summary,
                         const SummaryOptions& options);

// One line per demon frozen for divergence: "PREFIX: demon \"x\" diverged at
// step N and was frozen".
std::string frozen_text(const Horde& horde, std::string_view prefix);

// The run-time checks' findings (docs/horde.md, "Values at run time"), empty
// when there are none: one line of totals, then one line per demon whose
// question was never valid over the run ("demon \"x\": never learned: its
// cumulant was never finite (N steps)") and per policy whose weights were
// unusable at some state; at most `max_lines` of each, then a count of the rest.
std::string checks_text(const Horde& horde, std::size_t max_lines = 20);

// How demon d's returns were counted, in a few words ("on-policy",
// "off-policy: only returns along which the behaviour followed the target
// (12 excluded)", ...).
std::string return_note(const HordeSpec& spec, std::size_t d, const ReturnStats& r);

}  // namespace horde

#endif  // HORDE_RUN_SUMMARY_H_
