#include "horde/experiments/experiment.h"

#include <cmath>
#include <limits>

#include "experiments/experiments.h"

namespace horde {

double ExperimentResult::number(std::string_view name) const {
  for (const auto& [n, v] : numbers)
    if (n == name) return v;
  return std::numeric_limits<double>::quiet_NaN();
}

void ExperimentResult::set(std::string name, double value) {
  for (auto& [n, v] : numbers)
    if (n == name) {
      v = value;
      return;
    }
  numbers.emplace_back(std::move(name), value);
}

std::span<const ExperimentInfo> all_experiments() {
  using namespace horde::experiments;
  static const ExperimentInfo kExperiments[] = {
      {"horde-time-to-obstacle", "GQ(lambda) predicts the steps to an obstacle from one IR sensor",
       "Sutton et al. 2011, section 5.1, figure 2", run_horde_time_to_obstacle},
      {"horde-time-to-stop", "GQ(lambda) predicts the time to stop, adapting to each floor",
       "Sutton et al. 2011, section 5.1, figure 3", run_horde_time_to_stop},
      {"horde-spinning-control",
       "eight Greedy-GQ control demons learn off-policy to maximise one sensor each",
       "Sutton et al. 2011, section 5.2, figures 4-5", run_horde_spinning_control},
      {"horde-light-seeking", "a control demon learns to drive to the light from random data",
       "Sutton et al. 2011, section 5.3, figure 6", run_horde_light_seeking},
      {"thesis-dynamixel", "the 10 prediction learners on a servo sweeping back and forth",
       "Rafiee 2018, chapter 6; Rafiee et al. 2019, section 4", run_thesis_dynamixel},
      {"thesis-collision",
       "the 10 prediction learners predict collisions of the Kobuki from camera pixels",
       "Rafiee 2018, chapter 8; Rafiee et al. 2019, section 5", run_thesis_collision},
      {"thesis-time-to-align",
       "Q-learning, Greedy-GQ and Greedy-ABQ learn to face the Kobuki's dock",
       "Rafiee 2018, chapter 7; Rafiee et al. 2019, section 6", run_thesis_time_to_align},
      {"lego-light-seeker",
       "linear Q-learning drives a Lego robot to a lamp through noisy light sensors",
       "the Lego light-seeker paper, tables 1-3, figures 2-4", run_lego_light_seeker},
  };
  return kExperiments;
}

const ExperimentInfo* find_experiment(std::string_view name) {
  for (const ExperimentInfo& e : all_experiments())
    if (e.name == name) return &e;
  return nullptr;
}

}  // namespace horde
