#include "horde/run/summary.h"

#include <fmt/format.h>

#include <cmath>

namespace horde {

std::string return_note(const HordeSpec& spec, std::size_t d, const ReturnStats& r) {
  const DemonSpec& ds = spec.demons[d];
  if (!spec.engine.online_returns) return "online check off";
  std::string note;
  if (ds.kind == DemonSpec::Kind::kPrediction && ds.policy == spec.behaviour) {
    note = "on-policy";
  } else if (ds.returns == OffPolicyReturn::kMatchedOnly) {
    note = fmt::format(
        "off-policy: only returns along which the behaviour followed the target "
        "({} excluded)",
        r.excluded);
  } else if (ds.returns == OffPolicyReturn::kImportanceSampled) {
    note = fmt::format("off-policy: importance-sampled, weight truncated at {} ({} clipped)",
                       ds.return_weight_cap, r.clipped);
  } else {
    note = "behaviour returns (off-policy demon checked as if on-policy)";
  }
  if (r.dropped > 0) note += fmt::format("; {} still open at the horizon or a gap", r.dropped);
  if (r.nonfinite > 0) note += fmt::format("; {} not finite", r.nonfinite);
  return note;
}

std::string summary_text(const Horde& horde, const StreamInfo& stream, const RunSummary& summary,
                         const SummaryOptions& options) {
  const HordeSpec& spec = horde.spec();
  const HordeCounters& c = summary.counters;
  const StreamCounters& sc = summary.stream;
  std::string out = fmt::format(
      "{} rows ({} learned from this run), {} transitions learned, {:.1f} steps/s with {} "
      "thread(s)\n",
      c.observations, summary.learned_rows, c.updates, summary.steps_per_second(), options.threads);
  out += fmt::format(
      "observations skipped for a missing signal: {}; readings held: {}; demons frozen: {}; "
      "steps not learned (non-finite): {}; gamma/lambda clamped: {}\n",
      c.skipped, c.held, c.frozen, c.nonfinite, c.clamped);
  if (options.live)
    out += fmt::format(
        "stream: {} observations, {} malformed lines skipped, {} missed "
        "deadlines, {} late observations\n",
        sc.observations, sc.malformed, sc.missed_deadlines, sc.late_observations);
  if (!summary.events.empty()) {
    std::string line;
    for (const auto& [name, n] : summary.events)
      line += fmt::format("{}{} {}", line.empty() ? "" : ", ", name, n);
    out += fmt::format("{}: {}\n", stream.robot.empty() ? stream.source : stream.robot, line);
  }
  if (options.demons.size() > 50) return out;
  out += "demon,returns,mse,rmse,mean_error,mean_prediction,mean_return,frozen_at,note\n";
  for (std::size_t d : options.demons) {
    const ReturnStats& r = horde.return_stats(d);
    out += fmt::format("{},{},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{},\"{}\"\n", spec.demons[d].name,
                       r.count, r.mse, std::sqrt(r.mse), r.mean_error, r.mean_prediction,
                       r.mean_return, horde.frozen(d) ? std::to_string(horde.frozen_at(d)) : "",
                       return_note(spec, d, r));
  }
  return out;
}

std::string frozen_text(const Horde& horde, std::string_view prefix) {
  std::string out;
  for (std::size_t d = 0; d < horde.n_demons(); ++d)
    if (horde.frozen(d))
      out += fmt::format("{}: demon \"{}\" diverged at step {} and was frozen\n", prefix,
                         horde.spec().demons[d].name, horde.frozen_at(d));
  return out;
}

}  // namespace horde
