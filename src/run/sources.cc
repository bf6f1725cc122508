#include "horde/run/sources.h"

#include <fmt/format.h>

#include <algorithm>
#include <filesystem>

#include "horde/questions/name_hints.h"
#include "horde/robots/robot.h"
#include "horde/streams/live_stream.h"
#include "horde/streams/log_stream.h"
#include "horde/streams/recording.h"
#include "horde/streams/robot_stream.h"

namespace horde {
namespace {

std::string join(const std::vector<std::string>& v) {
  std::string s;
  for (const std::string& x : v) s += (s.empty() ? "" : ", ") + x;
  return s;
}

// The simulated robot, with the action set that holds the horde's actions
// and the horde's time step.
Result<std::unique_ptr<Stream>> open_robot(const SourceOptions& src, const HordeSpec& spec,
                                           std::uint64_t seed) {
  auto probe = make_robot(src.robot, {.seed = src.seed});
  if (!probe.ok()) return probe.status();
  const RobotInfo& info = probe.value()->info();
  std::string action_set;
  for (const ActionSet& as : info.action_sets) {
    bool all = true;
    for (const std::string& a : spec.actions)
      all = all && std::find(as.actions.begin(), as.actions.end(), a) != as.actions.end();
    if (all) {
      action_set = as.name;
      break;
    }
  }
  if (action_set.empty()) {
    std::string sets;
    for (const ActionSet& as : info.action_sets)
      sets += fmt::format("\n  {}: {}", as.name, join(as.actions));
    return Status::InvalidArgument(fmt::format(
        "{}: the horde's actions ({}) are not all in one action set of the {}; its action "
        "sets:{}",
        spec.file, join(spec.actions), info.name, sets));
  }
  const RobotOptions o{.seed = seed,
                       .time_step = spec.time_step,
                       .action_set = action_set,
                       .noise = src.noise,
                       .settings = src.settings};
  auto robot = make_robot(src.robot, o);
  if (!robot.ok()) {
    const std::string& m = robot.status().message();
    if (m.find("time step") == std::string::npos) return robot.status();
    return Status::InvalidArgument(fmt::format(
        "{} (the horde file {} asks for [clock] step = {:g} s)", m, spec.file, spec.time_step));
  }
  // Every sensor signal must read one of the robot's sensors (its settings,
  // a camera's resolution say, may change which there are).
  const std::vector<SensorInfo>& sensors = robot.value()->info().sensors;
  for (const SignalSpec& sig : spec.signals) {
    if (sig.derived()) continue;
    const auto has = [&](const SensorInfo& si) { return si.name == sig.sensor; };
    if (std::any_of(sensors.begin(), sensors.end(), has)) continue;
    std::vector<std::string> names;
    names.reserve(sensors.size());
    for (const SensorInfo& si : sensors) names.push_back(si.name);
    const std::string where = sig.where.str();
    return Status::InvalidArgument(fmt::format("{}{}signal \"{}\": the {} has {}", where,
                                               where.empty() ? "" : ": ", sig.name, info.name,
                                               missing_sensor_message(sig.sensor, names)));
  }
  return std::unique_ptr<Stream>(
      new RobotStream(std::move(robot).value(), {.steps = src.steps, .seed = seed}));
}

}  // namespace

Result<std::vector<std::pair<std::string, std::string>>> parse_settings(
    const std::vector<std::string>& texts) {
  std::vector<std::pair<std::string, std::string>> out;
  for (const std::string& text : texts) {
    const std::size_t eq = text.find('=');
    if (eq == std::string::npos || eq == 0)
      return Status::InvalidArgument(
          fmt::format("{}: expected NAME=VALUE (e.g. floor=wood)", text));
    out.emplace_back(text.substr(0, eq), text.substr(eq + 1));
  }
  return out;
}

Result<std::unique_ptr<Stream>> open_source(const SourceOptions& src, const HordeSpec& spec,
                                            std::uint64_t resumed_at) {
  const int given = !src.robot.empty() + !src.log.empty() + !src.live.empty();
  if (given != 1) return Status::InvalidArgument("give one source: a robot, a log or a live robot");
  if (!src.log.empty()) {
    auto s = LogStream::open(src.log, spec.actions);
    if (!s.ok()) return s.status();
    return std::unique_ptr<Stream>(std::move(s).value());
  }
  // A resumed simulation starts a fresh episode with a seed of its own.
  if (!src.robot.empty()) return open_robot(src, spec, src.seed + resumed_at);
  auto s = src.live == "stdio" ? LiveStream::open_stdio() : LiveStream::connect(src.live);
  if (!s.ok()) return s.status();
  return std::unique_ptr<Stream>(std::move(s).value());
}

std::string missing_sensor_message(std::string_view sensor, const std::vector<std::string>& sensors,
                                   std::string_view noun) {
  // A camera's channels run to thousands: ten names and a count.
  constexpr std::size_t kShown = 10;
  return fmt::format("no {} \"{}\"{}; its {}s: {}", noun, sensor, did_you_mean(sensor, sensors),
                     noun, sensors.empty() ? "(none)" : name_list(sensors, kShown));
}

Status check_outputs_spare_log(const std::string& log, const std::vector<std::string>& outputs,
                               const std::string& record) {
  if (log.empty()) return Status::Ok();
  std::vector<std::string> all = outputs;
  if (!record.empty()) {
    all.push_back(record);
    all.push_back(sidecar_path(record));
  }
  for (const std::string& o : all) {
    if (o.empty()) continue;
    std::error_code ec;
    for (const std::string& in : {log, sidecar_path(log)})
      if (std::filesystem::weakly_canonical(o, ec) == std::filesystem::weakly_canonical(in, ec))
        return Status::InvalidArgument(
            fmt::format("{} is both an output and the log {} (or its sidecar): it would be "
                        "overwritten while it is read",
                        o, log));
  }
  return Status::Ok();
}

}  // namespace horde
