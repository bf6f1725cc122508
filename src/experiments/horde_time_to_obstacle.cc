// PLACEHOLDER: replaced by the experiment's implementation (issue 5).
#include "experiments/experiments.h"

namespace horde::experiments {

Result<ExperimentResult> run_horde_time_to_obstacle(const ExperimentOptions&) {
  return Status::InvalidArgument("horde_time_to_obstacle: not implemented yet");
}

}  // namespace horde::experiments
