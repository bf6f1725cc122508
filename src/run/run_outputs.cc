#include "horde/run/run_outputs.h"

#include <fmt/format.h>

#include <cstdint>
#include <filesystem>
#include <system_error>
#include <utility>

#include "horde/run/evaluation.h"

namespace horde {
namespace {

std::string in_dir(const std::string& dir, const char* name) {
  return (std::filesystem::path(dir) / name).string();
}

// The files a run writes into its report folder that a later run would
// write over.
bool holds_a_report(const std::filesystem::path& dir) {
  std::error_code ec;
  for (const char* name : {"report.md", "predictions.csv", "returns.csv"})
    if (std::filesystem::exists(dir / name, ec)) return true;
  return false;
}

}  // namespace

RolloutResults rollout_results(const RolloutEvaluator& e) {
  RolloutResults r{.curves = &e.curves(),
                   .reasons = {},
                   .greedy_scores = {},
                   .policies = e.policies(),
                   .every = e.options().every,
                   .states = e.states(),
                   .skipped = e.skipped(),
                   .rollout_steps = e.rollout_steps(),
                   .seconds = e.seconds(),
                   .csv = e.options().csv};
  for (std::size_t k = 0; k < e.curves().n_demons; ++k) {
    r.reasons.push_back(e.reason(k));
    r.greedy_scores.push_back(e.greedy_score(k));
  }
  return r;
}

std::string unused_report_dir(const std::string& dir) {
  if (!holds_a_report(dir)) return dir;
  // "horde-run/" and "horde-run" name the same folder: number its name.
  std::string base = std::filesystem::path(dir).lexically_normal().string();
  while (base.size() > 1 && base.back() == '/') base.pop_back();
  for (std::uint64_t n = 2;; ++n) {
    std::string candidate = fmt::format("{}-{}", base, n);
    if (!holds_a_report(candidate)) return candidate;
  }
}

std::string default_output_paths(RunOutputOptions& o) {
  std::string note;
  if (!o.report.empty()) {
    std::string dir = unused_report_dir(o.report);
    if (dir != o.report)
      note = fmt::format(
          "{} holds an earlier run's report, which is kept: this run's report goes to {} "
          "(give --report DIR for another folder)",
          o.report, dir);
    o.report = std::move(dir);
  }
  if (!o.report.empty() && o.predictions.empty())
    o.predictions = in_dir(o.report, "predictions.csv");
  if (!o.report.empty() && o.returns.empty()) o.returns = in_dir(o.report, "returns.csv");
  if (!o.predictions.empty() && o.returns.empty()) o.returns = o.predictions + ".returns.csv";
  return note;
}

RunOutputs::RunOutputs(RunOutputOptions options)
    : options_(std::move(options)),
      predictions_(options_.predictions, options_.demons, options_.every),
      returns_(options_.returns, options_.demons),
      progress_(options_.progress.value_or(ProgressOptions{})) {
  predictions_.rotate_every(options_.rotate_bytes);
}

void RunOutputs::attach(Runner& runner) {
  if (!options_.predictions.empty()) runner.add_observer(&predictions_);
  if (!options_.returns.empty()) runner.add_observer(&returns_);
  if (!options_.report.empty()) runner.add_observer(&collector_);
  if (options_.progress.has_value()) runner.add_observer(&progress_);
}

Result<std::string> RunOutputs::write_report(const Horde& horde, const StreamInfo& stream,
                                             const RunSummary& summary, std::uint64_t seed,
                                             std::size_t threads) const {
  if (options_.report.empty()) return std::string();
  std::optional<RolloutResults> rollouts;
  if (options_.evaluation != nullptr) rollouts = rollout_results(*options_.evaluation);
  return write_run_report({.dir = options_.report,
                           .returns_csv = options_.returns,
                           .last_step = returns_.last_step(),
                           .plotted = options_.plotted,
                           .seed = seed,
                           .threads = threads,
                           .rollouts = rollouts ? &*rollouts : nullptr,
                           .excursions = options_.excursions},
                          horde, stream, summary, collector_.groups());
}

}  // namespace horde
