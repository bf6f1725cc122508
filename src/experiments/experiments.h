// The experiments and sweep tasks horde ships, listed by experiment.cc and
// sweep_tasks.cc: a file each in src/experiments/ for the short ones, a folder
// each, split by concern (data, learning, evaluation, report), for the thesis'
// case studies, the Lego light seeker and the spinning demons. The prose of
// every report is a Markdown template (templates/NAME.md, report_template.h).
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
