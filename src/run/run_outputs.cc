#include "horde/run/run_outputs.h"

#include <filesystem>
#include <utility>

namespace horde {
namespace {

std::string in_dir(const std::string& dir, const char* name) {
  return (std::filesystem::path(dir) / name).string();
}

}  // namespace

void default_output_paths(RunOutputOptions& o) {
  if (!o.report.empty() && o.predictions.empty())
    o.predictions = in_dir(o.report, "predictions.csv");
  if (!o.report.empty() && o.returns.empty()) o.returns = in_dir(o.report, "returns.csv");
  if (!o.predictions.empty() && o.returns.empty()) o.returns = o.predictions + ".returns.csv";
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
  return write_run_report({.dir = options_.report,
                           .returns_csv = options_.returns,
                           .last_step = returns_.last_step(),
                           .plotted = options_.plotted,
                           .seed = seed,
                           .threads = threads},
                          horde, stream, summary, collector_.groups());
}

}  // namespace horde
