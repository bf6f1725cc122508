// horde-time-to-stop's pieces that its tests check: the behaviour's timer,
// the floor's schedule and the error measure (the experiment is
// run_horde_time_to_stop, experiments.h).
#ifndef HORDE_SRC_EXPERIMENTS_HORDE_TIME_TO_STOP_H_
#define HORDE_SRC_EXPERIMENTS_HORDE_TIME_TO_STOP_H_

#include <cstddef>
#include <cstdint>
#include <span>

namespace horde::experiments::time_to_stop {

// The behaviour of the slides ("Drive 2 seconds; Brake 2 seconds; repeat"):
// 67 steps of 30 ms spinning, then 67 resting. The longest stop, on wood
// (1.56 s = 52 steps), ends inside the rest, so every return is observed.
inline constexpr std::uint64_t kSpinSteps = 67;
inline constexpr std::uint64_t kRestSteps = 67;

// Whether step t of the timer rests (true) or spins (false).
bool resting(std::uint64_t t);

// The surface of visit v (1-based) when the floor changes after visits
// `first_switch` and `second_switch`: 0 carpet, 1 air, 2 wood (the paper's
// order: "from stopping on carpet, to stopping when suspended in the air, to
// stopping on a wood floor").
int surface_of_visit(std::size_t v, std::size_t first_switch, std::size_t second_switch);

// The mean |prediction - return| over visits [from, to) (NaN when empty).
double mean_abs_error(std::span<const double> prediction, std::span<const double> ret,
                      std::size_t from, std::size_t to);

}  // namespace horde::experiments::time_to_stop

#endif  // HORDE_SRC_EXPERIMENTS_HORDE_TIME_TO_STOP_H_
