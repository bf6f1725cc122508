#include "horde/streams/recording.h"

#include <fmt/format.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "horde/util/atomic_file.h"

namespace horde {

std::string sidecar_path(const std::string& log_path) {
  std::filesystem::path p(log_path);
  if (p.has_extension())
    p.replace_extension(".json");
  else
    p += ".json";
  return p.string();
}

Result<std::optional<LogSidecar>> read_sidecar(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) return std::optional<LogSidecar>();
  std::ifstream in(path);
  if (!in) return Status::IOError(fmt::format("{}: cannot open", path));
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {
    return Status::Corruption(fmt::format("{}: not a log sidecar: {}", path, e.what()));
  }
  if (!j.is_object()) return Status::Corruption(fmt::format("{}: expected a JSON object", path));
  LogSidecar sc;
  // Each field is optional; a present one must have the right type.
  auto field = [&](const char* name, auto& out) -> Status {
    if (!j.contains(name)) return Status::Ok();
    try {
      j.at(name).get_to(out);
    } catch (const nlohmann::json::exception&) {
      return Status::Corruption(
          fmt::format("{}: field \"{}\" has the wrong type ({})", path, name, j.at(name).dump()));
    }
    return Status::Ok();
  };
  for (Status s :
       {field("robot", sc.robot), field("source", sc.source), field("actions", sc.actions),
        field("time_step", sc.time_step), field("seed", sc.seed), field("rows", sc.rows),
        field("horde_file", sc.horde_file)})
    if (!s.ok()) return s;
  if (j.contains("sensors") && !j["sensors"].is_array())
    return Status::Corruption(
        fmt::format("{}: field \"sensors\" has the wrong type ({})", path, j["sensors"].dump()));
  if (j.contains("sensors"))
    for (const auto& s : j["sensors"]) {
      if (s.is_string())
        sc.sensors.push_back(s.get<std::string>());
      else if (s.is_object() && s.contains("name") && s["name"].is_string())
        sc.sensors.push_back(s["name"].get<std::string>());
      else
        return Status::Corruption(
            fmt::format("{}: \"sensors\" holds {}, expected a name or "
                        "{{\"name\": ...}}",
                        path, s.dump()));
    }
  return std::optional<LogSidecar>(std::move(sc));
}

Result<std::unique_ptr<RecordingStream>> RecordingStream::create(Stream& inner,
                                                                 const std::string& path,
                                                                 std::string horde_file) {
  const StreamInfo& info = inner.info();
  auto writer = SensorimotorLogWriter::create(path, info.sensors, {.action_names = info.actions});
  if (!writer.ok()) return writer.status();
  return std::unique_ptr<RecordingStream>(
      new RecordingStream(inner, std::move(writer).value(), path, std::move(horde_file)));
}

RecordingStream::RecordingStream(Stream& inner, SensorimotorLogWriter writer, std::string path,
                                 std::string horde_file)
    : inner_(inner),
      writer_(std::move(writer)),
      path_(std::move(path)),
      horde_file_(std::move(horde_file)),
      sensors_(inner.info().sensors.size()) {}

RecordingStream::~RecordingStream() { (void)close(); }

Result<bool> RecordingStream::next(StreamStep& step) {
  Result<bool> more = inner_.next(step);
  if (!more.ok() || !more.value()) return more;
  std::copy(step.sensors.begin(), step.sensors.end(), sensors_.begin());
  time_ = step.time;
  pending_ = true;
  return true;
}

Status RecordingStream::act(std::size_t action, double b) {
  if (Status s = inner_.act(action, b); !s.ok()) return s;
  if (!pending_ || closed_) return Status::Ok();
  pending_ = false;
  SensorimotorRow row{.time = time_, .action = action, .b = b, .sensors = sensors_};
  if (Status s = writer_.write(row); !s.ok()) return s;
  ++rows_;
  return Status::Ok();
}

Status RecordingStream::close() {
  if (closed_) return Status::Ok();
  closed_ = true;
  if (Status s = writer_.close(); !s.ok()) return s;
  const StreamInfo& info = inner_.info();
  nlohmann::json j;
  j["format"] = "horde sensorimotor log sidecar";
  j["version"] = 1;
  j["log"] = std::filesystem::path(path_).filename().string();
  j["robot"] = info.robot;
  j["source"] = info.source;
  j["sensors"] = info.sensors;
  j["actions"] = info.actions;
  j["time_step"] = info.time_step;
  j["seed"] = info.seed;
  j["rows"] = rows_;
  j["horde_file"] = horde_file_;
  return write_file_atomically(sidecar_path(path_), j.dump(2) + "\n");
}

}  // namespace horde
