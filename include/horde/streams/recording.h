// Recording any stream to a sensorimotor log: a CSV with a header
// (docs/sensorimotor-log.md) plus a JSON sidecar naming the sensors, actions,
// time step, seed and robot. Replaying the log (log_stream.h) gives the same
// observations, actions and b bit for bit, so a horde learns exactly what it
// learned live.
//
//   horde::RecordingStream rec(inner, "run.csv");   // also writes run.json
//   ... use rec as the stream ...
//   horde::Status s = rec.close();
#ifndef HORDE_STREAMS_RECORDING_H_
#define HORDE_STREAMS_RECORDING_H_

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "horde/streams/sensorimotor_log.h"
#include "horde/streams/stream.h"

namespace horde {

// The sidecar of a log: `run.csv` -> `run.json` (the extension replaced; a
// path without one gets `.json` appended).
std::string sidecar_path(const std::string& log_path);

// What a sidecar says. Fields the file lacks are left empty / 0.
struct LogSidecar {
  std::string robot;
  std::string source;
  std::vector<std::string> sensors;
  std::vector<std::string> actions;
  double time_step = 0.0;
  std::uint64_t seed = 0;
  std::uint64_t rows = 0;
  std::string horde_file;
};

// Reads a sidecar; nullopt when the file does not exist; Corruption naming
// the file and what is wrong when it is not a sidecar.
Result<std::optional<LogSidecar>> read_sidecar(const std::string& path);

class RecordingStream final : public Stream {
 public:
  // Creates `path` (and its sidecar at close()). `horde_file` is noted in
  // the sidecar. Errors: the log cannot be written.
  static Result<std::unique_ptr<RecordingStream>> create(Stream& inner, const std::string& path,
                                                         std::string horde_file = {});

  const StreamInfo& info() const override { return inner_.info(); }
  Result<bool> next(StreamStep& step) override;
  // Passes the action on, then writes the row: time, A_t, b, the readings.
  Status act(std::size_t action, double b) override;
  StreamCounters counters() const override { return inner_.counters(); }
  std::vector<std::pair<std::string, std::uint64_t>> events() const override {
    return inner_.events();
  }
  Robot* simulator() override { return inner_.simulator(); }

  // Flushes the log and writes the sidecar. Idempotent.
  Status close();
  ~RecordingStream() override;

 private:
  RecordingStream(Stream& inner, SensorimotorLogWriter writer, std::string path,
                  std::string horde_file);
  Stream& inner_;
  SensorimotorLogWriter writer_;
  std::string path_;
  std::string horde_file_;
  std::vector<double> sensors_;  // the last observation's readings
  double time_ = 0.0;
  bool pending_ = false;  // an observation waits for its action
  std::uint64_t rows_ = 0;
  bool closed_ = false;
};

}  // namespace horde

#endif  // HORDE_STREAMS_RECORDING_H_
