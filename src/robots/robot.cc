#include "horde/robots/robot.h"

#include <fmt/format.h>

#include <charconv>
#include <cmath>

#include "robots/factories.h"

namespace horde {

Robot::Robot(RobotInfo info) : info_(std::move(info)) {
  time_step_ = info_.time_steps.empty() ? 0.0 : info_.time_steps.front();
}

Status Robot::configure(const RobotOptions& o) {
  if (!o.action_set.empty()) {
    std::size_t found = info_.action_sets.size();
    std::string names;
    for (std::size_t i = 0; i < info_.action_sets.size(); ++i) {
      if (info_.action_sets[i].name == o.action_set) found = i;
      names += (names.empty() ? "" : ", ") + info_.action_sets[i].name;
    }
    if (found == info_.action_sets.size())
      return Status::InvalidArgument(fmt::format("{}: no action set \"{}\" (the action sets: {})",
                                                 info_.name, o.action_set, names));
    action_set_ = found;
  }
  if (o.time_step != 0.0) {
    bool ok = false;
    std::string steps;
    for (double t : info_.time_steps) {
      if (std::abs(t - o.time_step) <= 1e-9 * t) ok = true;
      steps += fmt::format("{}{:g} s", steps.empty() ? "" : ", ", t);
    }
    if (!ok)
      return Status::InvalidArgument(
          fmt::format("{}: a time step of {:g} s is not one of the robot's ({})", info_.name,
                      o.time_step, steps));
    time_step_ = o.time_step;
  }
  if (!(o.noise >= 0.0) || !std::isfinite(o.noise))
    return Status::InvalidArgument(
        fmt::format("{}: noise must be a finite number >= 0, got {}", info_.name, o.noise));
  noise_ = o.noise;
  return Status::Ok();
}

Status Robot::apply_settings(const RobotOptions& options) {
  for (const auto& [name, value] : options.settings)
    if (Status s = set(name, value); !s.ok()) return s;
  return Status::Ok();
}

Result<double> Robot::number_setting(std::string_view name, std::string_view value) const {
  double x = 0.0;
  const char* end = value.data() + value.size();
  const auto [ptr, ec] = std::from_chars(value.data(), end, x);
  if (ec != std::errc() || ptr != end || !std::isfinite(x))
    return Status::InvalidArgument(
        fmt::format("{}: setting \"{}\" must be a number, got \"{}\"", info_.name, name, value));
  return x;
}

Status Robot::set(std::string_view name, std::string_view /*value*/) {
  return Status::NotFound(fmt::format("{}: no setting \"{}\"", info_.name, name));
}

std::string Robot::configuration() const {
  return fmt::format("{} ({} sensors, action set {}, {:g} s steps, noise {:g})", info_.name,
                     info_.sensors.size(), action_set().name, time_step_, noise_);
}

RobotSnapshot Robot::snapshot() const { return RobotSnapshot(configuration(), time_, save()); }

Status Robot::restore(const RobotSnapshot& snapshot) {
  if (snapshot.empty())
    return Status::InvalidArgument(
        fmt::format("{}: cannot restore an empty snapshot (take one with snapshot())", info_.name));
  const std::string mine = configuration();
  if (snapshot.configuration() != mine)
    return Status::InvalidArgument(
        fmt::format("cannot restore a snapshot of a {} into a {}: a snapshot fits only the robot "
                    "kind and configuration it was taken from",
                    snapshot.configuration(), mine));
  load(*snapshot.state());
  time_ = snapshot.time();
  return Status::Ok();
}

const std::vector<std::string>& robot_names() {
  static const std::vector<std::string> kNames = {"critterbot", "kobuki", "dynamixel", "lego"};
  return kNames;
}

Result<std::unique_ptr<Robot>> make_robot(std::string_view name, const RobotOptions& options) {
  if (name == "critterbot") return make_critterbot(options);
  if (name == "kobuki") return make_kobuki(options);
  if (name == "dynamixel") return make_dynamixel(options);
  if (name == "lego") return make_lego(options);
  std::string names;
  for (const std::string& n : robot_names()) names += (names.empty() ? "" : ", ") + n;
  return Status::NotFound(fmt::format("no robot \"{}\" (the robots: {})", name, names));
}

}  // namespace horde
