#include "horde/run/summary.h"

#include <fmt/format.h>

#include <cmath>
#include <cstdint>
#include <utility>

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
  out += checks_text(horde);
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

namespace {

// "its cumulant was never finite, its gamma was never finite", or empty.
std::string never_finite(const DemonChecks& k) {
  std::string out;
  for (auto [name, n] : {std::pair<const char*, std::uint64_t>{"cumulant", k.nonfinite_cumulant},
                         {"terminal", k.nonfinite_terminal},
                         {"gamma", k.nonfinite_gamma},
                         {"lambda", k.nonfinite_lambda}})
    if (n == k.states)
      out += fmt::format("{}its {} was never finite", out.empty() ? "" : ", ", name);
  return out;
}

}  // namespace

std::string checks_text(const Horde& horde, std::size_t max_lines) {
  const HordeCounters& c = horde.counters();
  const HordeSpec& spec = horde.spec();
  if (c.nonfinite_cumulant + c.nonfinite_terminal + c.nonfinite_gamma + c.nonfinite_lambda +
          c.clamped_gamma + c.clamped_lambda + c.invalid_policy ==
      0)
    return {};
  std::string out = fmt::format(
      "run-time checks (demon-steps): cumulant not finite {}, terminal not finite {}, gamma not "
      "finite {}, lambda not finite {}, gamma clamped {}, lambda clamped {}; policy states with "
      "unusable weights (uniform there): {}\n",
      c.nonfinite_cumulant, c.nonfinite_terminal, c.nonfinite_gamma, c.nonfinite_lambda,
      c.clamped_gamma, c.clamped_lambda, c.invalid_policy);
  std::size_t never = 0;
  for (std::size_t d = 0; d < horde.n_demons(); ++d) {
    const DemonChecks k = horde.checks(d);
    if (k.states == 0 || k.valid_steps > 0) continue;
    if (++never > max_lines) continue;
    const std::string own = never_finite(k);
    if (!own.empty()) {
      out += fmt::format("demon \"{}\": never learned: {} ({} steps)\n", spec.demons[d].name, own,
                         k.states);
    } else {
      out += fmt::format(
          "demon \"{}\": never learned: at each of its {} steps a quantity of a demon it shares "
          "a unit with was not finite (its own: cumulant {}, terminal {}, gamma {}, lambda {})\n",
          spec.demons[d].name, k.states, k.nonfinite_cumulant, k.nonfinite_terminal,
          k.nonfinite_gamma, k.nonfinite_lambda);
    }
  }
  if (never > max_lines)
    out += fmt::format("... and {} more demons that never learned\n", never - max_lines);
  std::size_t bad = 0;
  for (std::size_t p = 0; p < spec.policies.size(); ++p) {
    const PolicyChecks& k = horde.policy_checks(p);
    if (k.invalid() == 0) continue;
    if (++bad > max_lines) continue;
    out += fmt::format(
        "policy \"{}\": weights unusable at {} of {} states ({} not finite, {} negative, {} all "
        "zero); it was uniform there\n",
        spec.policies[p].name, k.invalid(), k.states, k.nonfinite, k.negative, k.all_zero);
  }
  if (bad > max_lines)
    out += fmt::format("... and {} more policies with unusable weights\n", bad - max_lines);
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
