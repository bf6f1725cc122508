#include "horde/streams/robot_stream.h"

#include <fmt/format.h>

#include <cassert>

namespace horde {

RobotStream::RobotStream(std::unique_ptr<Robot> robot, const RobotStreamOptions& options)
    : robot_(std::move(robot)), options_(options) {
  const RobotInfo& ri = robot_->info();
  info_.source = fmt::format("{} (simulated)", ri.name);
  info_.robot = ri.name;
  for (const SensorInfo& s : ri.sensors) info_.sensors.push_back(s.name);
  info_.actions = robot_->action_set().actions;
  info_.time_step = robot_->time_step();
  info_.seed = options.seed;
}

Result<bool> RobotStream::next(StreamStep& step) {
  assert(step.sensors.size() == info_.sensors.size());
  if (options_.steps > 0 && counters_.observations >= options_.steps) return false;
  robot_->observe(step.sensors);
  step.time = robot_->time();
  step.has_action = false;
  ++counters_.observations;
  return true;
}

Status RobotStream::act(std::size_t action, double /*b*/) {
  assert(action < info_.actions.size());
  robot_->step(action);
  return Status::Ok();
}

}  // namespace horde
