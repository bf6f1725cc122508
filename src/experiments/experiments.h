// The experiments and sweep tasks horde ships, one file each in
// src/experiments/, listed by experiment.cc and sweep_tasks.cc.
#ifndef HORDE_SRC_EXPERIMENTS_EXPERIMENTS_H_
#define HORDE_SRC_EXPERIMENTS_EXPERIMENTS_H_

#include "horde/experiments/experiment.h"
#include "horde/experiments/sweep.h"

namespace horde::experiments {

// The Horde paper, section 5 (Sutton et al. 2011).
Result<ExperimentResult> run_horde_time_to_obstacle(const ExperimentOptions& options);
Result<ExperimentResult> run_horde_time_to_stop(const ExperimentOptions& options);
Result<ExperimentResult> run_horde_spinning_control(const ExperimentOptions& options);
Result<ExperimentResult> run_horde_light_seeking(const ExperimentOptions& options);
// Rafiee's thesis, chapters 6-8 (the AAMAS 2019 paper, sections 4-6).
Result<ExperimentResult> run_thesis_dynamixel(const ExperimentOptions& options);
Result<ExperimentResult> run_thesis_collision(const ExperimentOptions& options);
Result<ExperimentResult> run_thesis_time_to_align(const ExperimentOptions& options);
// The Lego light seeker ("Reinforcement Learning in a Noisy Environment: Light-seeking Robot").
Result<ExperimentResult> run_lego_light_seeker(const ExperimentOptions& options);

// The sweep tasks of the thesis' case studies.
SweepTask dynamixel_task();
SweepTask collision_task();
SweepTask time_to_align_task();

}  // namespace horde::experiments

#endif  // HORDE_SRC_EXPERIMENTS_EXPERIMENTS_H_
