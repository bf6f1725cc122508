#include "horde/streams/log_stream.h"

#include <fmt/format.h>

#include "horde/streams/recording.h"

namespace horde {

Result<std::unique_ptr<LogStream>> LogStream::open(const std::string& path,
                                                   std::vector<std::string> action_names) {
  auto sidecar = read_sidecar(sidecar_path(path));
  if (!sidecar.ok()) return sidecar.status();
  auto reader = SensorimotorLogReader::open(path, action_names);
  if (!reader.ok()) return reader.status();
  StreamInfo info;
  info.source = fmt::format("log {}", path);
  info.sensors = reader.value().sensors();
  info.actions = action_names;
  if (const auto& sc = sidecar.value()) {
    info.robot = sc->robot;
    info.time_step = sc->time_step;
    info.seed = sc->seed;
    if (info.actions.empty()) info.actions = sc->actions;
  }
  return std::unique_ptr<LogStream>(new LogStream(std::move(reader).value(), std::move(info)));
}

LogStream::LogStream(SensorimotorLogReader reader, StreamInfo info)
    : reader_(std::move(reader)), info_(std::move(info)) {}

Result<bool> LogStream::next(StreamStep& step) {
  SensorimotorRow row{.sensors = step.sensors};
  Result<bool> more = reader_.next(row);
  if (!more.ok() || !more.value()) return more;
  step.time = row.time;
  step.has_action = true;
  step.action = row.action;
  step.b = row.b;
  recorded_action_ = row.action;
  line_ = row.line;
  ++counters_.observations;
  return true;
}

Status LogStream::act(std::size_t action, double /*b*/) {
  if (action != recorded_action_)
    return Status::InvalidArgument(
        fmt::format("{}:{}: the log recorded action {} here, but action {} was taken",
                    info_.source.substr(4), line_, recorded_action_, action));
  return Status::Ok();
}

}  // namespace horde
