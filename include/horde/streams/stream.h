// A stream: one source of observations that takes actions. A simulated robot
// (streams/robot_stream.h), a replayed sensorimotor log (streams/log_stream.h)
// and a live robot (streams/live_stream.h) are all streams, so `horde run`
// drives a horde from any of them with one loop:
//
//   Stream& s = ...;
//   std::vector<double> sensors(s.info().sensors.size());
//   StreamStep step{.sensors = sensors};
//   while (s.next(step).value()) {          // S_t (and A_t when the source chose it)
//     horde.observe(...);
//     if (!step.has_action) { ... choose A_t from the behaviour policy ... }
//     s.act(a, b);                            // A_t, b(A_t|S_t)
//   }
//
// next() and act() alternate, starting with next(). A source that chooses its
// own actions (a log; a robot running its own behaviour) says so with
// step.has_action, and act() must then be given that action.
#ifndef HORDE_STREAMS_STREAM_H_
#define HORDE_STREAMS_STREAM_H_

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "horde/util/status.h"

namespace horde {

class Robot;  // robots/robot.h

// What a stream carries, known once it is open.
struct StreamInfo {
  std::string source;                // for messages: "critterbot (simulated)", "log run.csv"
  std::string robot;                 // the robot's name, when known
  std::vector<std::string> sensors;  // the readings of an observation, in order
  std::vector<std::string> actions;  // the action names, in index order
  double time_step = 0.0;            // seconds per step; 0 when unknown
  std::uint64_t seed = 0;            // a simulator's seed; 0 when none
};

// One observation. The caller owns `sensors` and sizes it once; next()
// overwrites it and the scalars without allocating.
struct StreamStep {
  double time = 0.0;          // seconds
  std::span<double> sensors;  // (n_sensors) NaN for a missing reading
  bool has_action = false;    // whether the source chose A_t itself
  std::size_t action = 0;     // A_t, when has_action
  double b = 1.0;             // b(A_t|S_t), when has_action
};

// Health counters of a stream (a live robot's especially).
struct StreamCounters {
  std::uint64_t observations = 0;       // next() calls that gave one
  std::uint64_t malformed = 0;          // input lines skipped as malformed
  std::uint64_t missed_deadlines = 0;   // actions sent later than one time step after
                                        // their observation arrived
  std::uint64_t late_observations = 0;  // observations more than 1.5 time steps after
                                        // the one before
};

class Stream {
 public:
  virtual ~Stream() = default;

  virtual const StreamInfo& info() const = 0;

  // Reads the next observation into `step`: true when there is one, false
  // when the stream has ended (the log is done, the robot said goodbye or
  // disconnected). An error names the source and what was wrong.
  // REQUIRES: step.sensors.size() == info().sensors.size().
  virtual Result<bool> next(StreamStep& step) = 0;

  // Takes the action A_t for the last observation: a simulator steps, a live
  // robot is sent it, a log checks it is the one it recorded.
  // REQUIRES: action < info().actions.size(); 0 < b <= 1.
  virtual Status act(std::size_t action, double b) = 0;

  virtual StreamCounters counters() const { return {}; }

  // Events the source counts itself, by name: a simulated robot's
  // Robot::counters() (physics resets, the Lego robot's manual resets).
  virtual std::vector<std::pair<std::string, std::uint64_t>> events() const { return {}; }

  // The simulated robot behind the stream, which rollout evaluation
  // (run/evaluation.h) may step from a snapshot and restore; nullptr for a
  // log or a live robot, where no rollout is possible.
  virtual Robot* simulator() { return nullptr; }
};

}  // namespace horde

#endif  // HORDE_STREAMS_STREAM_H_
