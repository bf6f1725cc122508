// PLACEHOLDER: replaced by the experiment's implementation (issue 5).
#include "experiments/experiments.h"

namespace horde::experiments {

Result<ExperimentResult> run_lego_light_seeker(const ExperimentOptions&) {
  return Status::InvalidArgument("lego_light_seeker: not implemented yet");
}

}  // namespace horde::experiments
