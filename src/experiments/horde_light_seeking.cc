// PLACEHOLDER: replaced by the experiment's implementation (issue 5).
#include "experiments/experiments.h"

namespace horde::experiments {

Result<ExperimentResult> run_horde_light_seeking(const ExperimentOptions&) {
  return Status::InvalidArgument("horde_light_seeking: not implemented yet");
}

}  // namespace horde::experiments
