// PLACEHOLDER: replaced by the experiment's implementation (issue 5).
#include "experiments/experiments.h"

namespace horde::experiments {

Result<ExperimentResult> run_horde_spinning_control(const ExperimentOptions&) {
  return Status::InvalidArgument("horde_spinning_control: not implemented yet");
}

}  // namespace horde::experiments
