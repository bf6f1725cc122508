// horde-time-to-obstacle's pieces that its tests check: the behaviour's
// timer and the entries of the approaches into figure 2's regions (the
// experiment is run_horde_time_to_obstacle, experiments.h).
#ifndef HORDE_SRC_EXPERIMENTS_HORDE_TIME_TO_OBSTACLE_H_
#define HORDE_SRC_EXPERIMENTS_HORDE_TIME_TO_OBSTACLE_H_

#include <cstdint>
#include <span>
#include <vector>

namespace horde::experiments::time_to_obstacle {

// The behaviour's timer (our design; the paper says only that it "cycled
// between three actions: driving forward, reverse, and resting"): 70 steps
// (2.1 s) forward, long enough to reach the wall from where reversing left
// the robot and to push against it for a while; 50 steps (1.5 s) reverse,
// about 0.45 m back, where the front IR reads about 40; 20 steps (0.6 s)
// rest, so that every approach starts from standstill. Phase 0 is forward,
// 1 reverse, 2 rest.
inline constexpr std::uint64_t kForwardSteps = 70;
inline constexpr std::uint64_t kReverseSteps = 50;
inline constexpr std::uint64_t kRestSteps = 20;
inline constexpr std::uint64_t kCycleSteps = kForwardSteps + kReverseSteps + kRestSteps;

// The timer's phase at step t.
int cycle_phase(std::uint64_t t);

// For every approach (a maximal run of steps whose action is `forward`), the
// first step of it whose reading lies in [lo, hi), or -1 when the approach
// skipped the region (the noisy reading can jump over a 10-wide region).
// REQUIRES: ir0.size() == actions.size().
std::vector<std::int64_t> region_entries(std::span<const double> ir0, std::span<const int> actions,
                                         int forward, double lo, double hi);

}  // namespace horde::experiments::time_to_obstacle

#endif  // HORDE_SRC_EXPERIMENTS_HORDE_TIME_TO_OBSTACLE_H_
