#include "experiments/experiments.h"
#include "horde/experiments/sweep.h"

namespace horde {

const std::vector<SweepTask>& sweep_tasks() {
  static const std::vector<SweepTask> kTasks = {
      experiments::dynamixel_task(),
      experiments::collision_task(),
      experiments::time_to_align_task(),
  };
  return kTasks;
}

const SweepTask* find_sweep_task(std::string_view name) {
  for (const SweepTask& t : sweep_tasks())
    if (t.name == name) return &t;
  return nullptr;
}

}  // namespace horde
