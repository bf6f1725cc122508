// PLACEHOLDER: replaced by the experiment's implementation (issue 5).
#include "experiments/experiments.h"

namespace horde::experiments {

Result<ExperimentResult> run_thesis_dynamixel(const ExperimentOptions&) {
  return Status::InvalidArgument("thesis_dynamixel: not implemented yet");
}

}  // namespace horde::experiments

namespace horde::experiments {
SweepTask dynamixel_task() { return SweepTask{.name = "thesis-dynamixel"}; }
}  // namespace horde::experiments
