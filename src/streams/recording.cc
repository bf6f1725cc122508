#include "horde/streams/recording.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "horde/streams/json_line.h"
#include "horde/util/atomic_file.h"

namespace horde {

namespace {
constexpr const char* kSidecarFormat = "horde sensorimotor log sidecar";
}  // namespace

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
  std::ifstream in(path, std::ios::binary);
  if (!in) return Status::IOError(fmt::format("{}: cannot open", path));
  // Read at most one byte past the limit: a larger file is refused unread.
  std::string text(kSidecarLimits.max_bytes + 1, '\0');
  in.read(text.data(), static_cast<std::streamsize>(text.size()));
  if (in.bad()) return Status::IOError(fmt::format("{}: cannot read", path));
  text.resize(static_cast<std::size_t>(in.gcount()));
  if (text.size() > kSidecarLimits.max_bytes)
    return Status::Corruption(
        fmt::format("{}: not a log sidecar: larger than {} bytes", path, kSidecarLimits.max_bytes));
  if (text.starts_with("\xEF\xBB\xBF")) text.erase(0, 3);  // UTF-8 BOM
  nlohmann::json j;
  if (Status s = parse_json_line(text, kSidecarLimits, &j); !s.ok())
    return Status::Corruption(fmt::format("{}: not a log sidecar: {}", path, s.message()));
  if (!j.is_object())
    return Status::Corruption(fmt::format("{}: not a log sidecar: expected a JSON object, got {}",
                                          path, dump_excerpt(j)));
  const auto wrong = [&](const char* name, std::string_view expected) {
    return Status::Corruption(
        fmt::format("{}: field \"{}\" has the wrong type: expected {}, got {}", path, name,
                    expected, dump_excerpt(j.at(name))));
  };
  LogSidecar sc;
  // docs/sensorimotor-log.md: every field's type, then the required ones.
  const auto text_field = [&](const char* name, std::string* out) -> Status {
    if (!j.contains(name)) return Status::Ok();
    if (!j.at(name).is_string()) return wrong(name, "a string");
    *out = j.at(name).get<std::string>();
    return Status::Ok();
  };
  const auto count_field = [&](const char* name, std::uint64_t* out) -> Status {
    if (!j.contains(name)) return Status::Ok();
    if (!j.at(name).is_number_unsigned()) return wrong(name, "an integer >= 0");
    *out = j.at(name).get<std::uint64_t>();
    return Status::Ok();
  };
  const auto names_field = [&](const char* name, std::vector<std::string>* out) -> Status {
    if (!j.contains(name)) return Status::Ok();
    const nlohmann::json& a = j.at(name);
    if (!a.is_array()) return wrong(name, "an array of names");
    for (std::size_t i = 0; i < a.size(); ++i) {
      const nlohmann::json& e = a[i];
      const nlohmann::json* n = &e;
      if (e.is_object() && e.contains("name")) n = &e["name"];
      if (!n->is_string() || n->get_ref<const std::string&>().empty())
        return Status::Corruption(
            fmt::format("{}: \"{}\"[{}] is {}: expected a name or {{\"name\": ...}}", path, name, i,
                        dump_excerpt(e)));
      const std::string& s = n->get_ref<const std::string&>();
      if (std::find(out->begin(), out->end(), s) != out->end())
        return Status::Corruption(
            fmt::format("{}: \"{}\" names {} twice", path, name, quote_excerpt(s)));
      out->push_back(s);
    }
    return Status::Ok();
  };
  std::string format, log;
  std::uint64_t version = 0;
  for (Status s : {text_field("format", &format), count_field("version", &version),
                   text_field("log", &log), text_field("robot", &sc.robot),
                   text_field("source", &sc.source), names_field("sensors", &sc.sensors),
                   names_field("actions", &sc.actions), count_field("seed", &sc.seed),
                   count_field("rows", &sc.rows), text_field("horde_file", &sc.horde_file)})
    if (!s.ok()) return s;
  if (j.contains("time_step")) {
    const nlohmann::json& ts = j.at("time_step");
    if (!ts.is_number() || !(ts.get<double>() > 0.0) || !std::isfinite(ts.get<double>()))
      return wrong("time_step", "a number of seconds > 0");
    sc.time_step = ts.get<double>();
  }
  for (const char* key : {"format", "version", "sensors", "actions", "time_step"})
    if (!j.contains(key))
      return Status::Corruption(
          fmt::format("{}: not a log sidecar: the required field \"{}\" "
                      "is missing (docs/sensorimotor-log.md)",
                      path, key));
  if (format != kSidecarFormat)
    return Status::Corruption(
        fmt::format("{}: not a log sidecar: field \"format\" is {}, "
                    "expected \"{}\"",
                    path, quote_excerpt(format), kSidecarFormat));
  if (version != 1)
    return Status::Corruption(fmt::format(
        "{}: field \"version\" is {}: this build reads version 1 sidecars", path, version));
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
  j["format"] = kSidecarFormat;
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
