#include "cli/run_evaluation.h"

#include <algorithm>
#include <filesystem>

namespace horde::cli {

void add_evaluation_flags(CLI::App* cmd, EvaluationFlags* flags) {
  cmd->add_option("--evaluate", flags->every,
                  "on a simulated robot: roll out every target policy from the state of every "
                  "Nth step and judge each demon by the true return (0: off; default with a "
                  "report: about 300 states)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--evaluate-budget", flags->budget,
                  "the most rollout steps, as a multiple of the run's steps (default 8)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--evaluate-horizon", flags->horizon,
                  "the longest rollout in steps (default: [engine] return_horizon)");
}

EvaluationOptions evaluation_options(const EvaluationFlags& flags, std::uint64_t steps,
                                     const std::string& report, std::uint64_t seed,
                                     std::size_t threads) {
  EvaluationOptions o{
      .budget = flags.budget, .horizon = flags.horizon, .seed = seed, .threads = threads};
  if (flags.every >= 0) {
    o.every = static_cast<std::uint64_t>(flags.every);
  } else {
    o.every = report.empty() ? 0 : std::max<std::uint64_t>(steps > 0 ? steps / 300 : 100, 1);
  }
  if (!report.empty()) o.csv = (std::filesystem::path(report) / "evaluation.csv").string();
  return o;
}

}  // namespace horde::cli
