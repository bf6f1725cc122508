// A saved copy of a simulated robot's whole state: MuJoCo's state (time,
// positions, velocities, activations, controls, the solver's warm start,
// applied forces, sensor data, warning counts), what the robot computes from
// history (filters, drift, counters, pending resets, its settings) and its
// noise generator's state.
//
//   RobotSnapshot s = robot->snapshot();
//   for (...) robot->step(a);            // a rollout from here
//   Status ok = robot->restore(s);       // back, bit for bit
//
// A snapshot is a plain value: copies share the immutable state, so keeping
// many is cheap (the state vectors, not mjData's solver buffers), and a robot
// can be restored to one any number of times. It fits only a robot of the same kind and
// configuration (sensors, action set, time step, noise); restore() refuses any other with a message
// naming both.
#ifndef HORDE_ROBOTS_ROBOT_SNAPSHOT_H_
#define HORDE_ROBOTS_ROBOT_SNAPSHOT_H_

#include <memory>
#include <string>
#include <utility>

namespace horde {

// A robot's own saved state: each robot subclasses it in its .cc file.
class RobotState {
 public:
  virtual ~RobotState() = default;
};

class RobotSnapshot {
 public:
  RobotSnapshot() = default;  // empty(): restore() refuses it
  RobotSnapshot(std::string configuration, double time, std::shared_ptr<const RobotState> state)
      : configuration_(std::move(configuration)), time_(time), state_(std::move(state)) {}

  bool empty() const { return state_ == nullptr; }
  // The robot it was taken from, in words: "kobuki (909 sensors, action set
  // drive, 0.1 s steps, noise 1)". restore() compares it with the robot's.
  const std::string& configuration() const { return configuration_; }
  // Robot::time() when it was taken.
  double time() const { return time_; }
  const RobotState* state() const { return state_.get(); }

 private:
  std::string configuration_;
  double time_ = 0.0;
  std::shared_ptr<const RobotState> state_;
};

}  // namespace horde

#endif  // HORDE_ROBOTS_ROBOT_SNAPSHOT_H_
