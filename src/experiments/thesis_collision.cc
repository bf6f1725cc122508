// PLACEHOLDER: replaced by the experiment's implementation (issue 5).
#include "experiments/experiments.h"

namespace horde::experiments {

Result<ExperimentResult> run_thesis_collision(const ExperimentOptions&) {
  return Status::InvalidArgument("thesis_collision: not implemented yet");
}

}  // namespace horde::experiments

namespace horde::experiments {
SweepTask collision_task() { return SweepTask{.name = "thesis-collision"}; }
}  // namespace horde::experiments
