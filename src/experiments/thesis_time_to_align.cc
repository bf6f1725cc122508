// PLACEHOLDER: replaced by the experiment's implementation (issue 5).
#include "experiments/experiments.h"

namespace horde::experiments {

Result<ExperimentResult> run_thesis_time_to_align(const ExperimentOptions&) {
  return Status::InvalidArgument("thesis_time_to_align: not implemented yet");
}

}  // namespace horde::experiments

namespace horde::experiments {
SweepTask time_to_align_task() { return SweepTask{.name = "thesis-time-to-align"}; }
}  // namespace horde::experiments
