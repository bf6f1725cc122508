// The rollout-evaluation flags of `horde run` (run/evaluation.h).
#ifndef HORDE_CLI_RUN_EVALUATION_H_
#define HORDE_CLI_RUN_EVALUATION_H_

#include <CLI/CLI.hpp>
#include <cstdint>
#include <string>

#include "horde/run/evaluation.h"

namespace horde::cli {

struct EvaluationFlags {
  std::int64_t every = -1;  // -1: the default (on with a report on a simulated robot)
  double budget = EvaluationOptions{}.budget;
  std::uint64_t horizon = 0;
};

void add_evaluation_flags(CLI::App* cmd, EvaluationFlags* flags);

// The options of a run of `steps` steps (0: no limit) writing its report to
// `report` ("" none). By default a simulated run with a report evaluates
// about 300 states over the run, at most as many rollout steps as it has
// steps; the samples go to REPORT/evaluation.csv.
EvaluationOptions evaluation_options(const EvaluationFlags& flags, std::uint64_t steps,
                                     const std::string& report, std::uint64_t seed,
                                     std::size_t threads);

}  // namespace horde::cli

#endif  // HORDE_CLI_RUN_EVALUATION_H_
