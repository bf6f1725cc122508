#include "horde/streams/log_stream.h"

#include <fmt/format.h>

#include <algorithm>

#include "horde/streams/recording.h"

namespace horde {

namespace {

std::string names(const std::vector<std::string>& v) {
  std::string out;
  for (const std::string& n : v) {
    if (!out.empty()) out += ", ";
    if (out.size() > 200) return out + fmt::format("... ({} in all)", v.size());
    out += n;
  }
  return out;
}

// A sidecar describes its log: the sensors are the header's, in order, and
// every action the horde takes is one the recorded run could take.
Status check_sidecar(const LogSidecar& sc, const std::string& log_path,
                     const SensorimotorLogReader& reader,
                     const std::vector<std::string>& action_names) {
  const std::string side = sidecar_path(log_path);
  if (sc.sensors != reader.sensors())
    return Status::Corruption(fmt::format(
        "{}: the sidecar's sensors are not the log's: the sidecar names [{}], the header of {} "
        "[{}]",
        side, names(sc.sensors), log_path, names(reader.sensors())));
  for (const std::string& a : action_names)
    if (std::find(sc.actions.begin(), sc.actions.end(), a) == sc.actions.end())
      return Status::Corruption(fmt::format(
          "{}: action \"{}\" is not among the sidecar's actions [{}], but the log {} is read "
          "with the actions [{}]",
          side, a, names(sc.actions), log_path, names(action_names)));
  if (reader.has_distribution() && reader.n_actions() != sc.actions.size())
    return Status::Corruption(
        fmt::format("{}: the sidecar names {} actions [{}], the log {} gives b for {}", side,
                    sc.actions.size(), names(sc.actions), log_path, reader.n_actions()));
  return Status::Ok();
}

}  // namespace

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
    if (Status s = check_sidecar(*sc, path, reader.value(), action_names); !s.ok()) return s;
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
