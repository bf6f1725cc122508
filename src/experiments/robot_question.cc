#include "experiments/robot_question.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace horde::experiments {

Result<std::unique_ptr<RobotQuestion>> RobotQuestion::create(std::string_view experiment,
                                                             const HordeSpec& spec,
                                                             std::size_t demon,
                                                             const RobotInfo& robot) {
  if (demon >= spec.demons.size())
    return Status::InvalidArgument(
        fmt::format("{}: {} has no demon {}", experiment, spec.file, demon));
  std::unique_ptr<RobotQuestion> q(new RobotQuestion());
  q->experiment_ = std::string(experiment);
  Result<SensorWiring> wiring = wire_sensors(experiment, spec, robot);
  if (!wiring.ok()) return wiring.status();
  q->wiring_ = std::move(wiring).value();
  q->observation_.assign(q->wiring_.robot_sensor.size(), 0.0);
  q->demon_values_.assign(spec.demons.size(), std::numeric_limits<double>::quiet_NaN());
  Result<std::unique_ptr<SignalFrame>> signals = SignalFrame::create(spec, q->demon_values_);
  if (!signals.ok()) return signals.status();
  q->signals_ = std::move(signals).value();
  const std::size_t demons[] = {demon};
  Result<QuestionFrame> question =
      QuestionFrame::create(spec, demons, q->signals_->values(), q->demon_values_);
  if (!question.ok()) return question.status();
  q->question_ = std::move(question).value();
  return q;
}

Status RobotQuestion::observe(std::span<const double> readings) {
  for (std::size_t i = 0; i < observation_.size(); ++i)
    observation_[i] = readings[wiring_.robot_sensor[i]];
  if (!signals_->compute(observation_, &signal_counters_))
    return Status::InvalidArgument(
        fmt::format("{}: a signal is not finite (a missing reading)", experiment_));
  if (!question_.evaluate({}, &question_counters_))
    return Status::InvalidArgument(fmt::format(
        "{}: the cumulant, terminal, gamma or lambda is not finite (C = {}, Z = {}, gamma = {})",
        experiment_, question_.cumulants()[0], question_.terminals()[0], question_.gamma()));
  return Status::Ok();
}

Result<std::vector<std::size_t>> robot_actions(std::string_view experiment, const HordeSpec& spec,
                                               const ActionSet& set) {
  std::vector<std::size_t> out;
  for (const std::string& name : spec.actions) {
    const auto it = std::find(set.actions.begin(), set.actions.end(), name);
    if (it == set.actions.end())
      return Status::InvalidArgument(fmt::format("{}: action \"{}\": the robot's {} actions are {}",
                                                 experiment, name, set.name,
                                                 fmt::join(set.actions, ", ")));
    out.push_back(static_cast<std::size_t>(it - set.actions.begin()));
  }
  return out;
}

}  // namespace horde::experiments
