// A recorded sensorimotor log as a stream (docs/sensorimotor-log.md): each
// row gives the observation and the action the behaviour took, so the log
// always chooses the action (StreamStep::has_action) and act() checks that
// the caller took it. The JSON sidecar written by recording (recording.h), when
// present, supplies the robot, time step and seed.
#ifndef HORDE_STREAMS_LOG_STREAM_H_
#define HORDE_STREAMS_LOG_STREAM_H_

#include <memory>
#include <string>
#include <vector>

#include "horde/streams/sensorimotor_log.h"
#include "horde/streams/stream.h"

namespace horde {

class LogStream final : public Stream {
 public:
  // Opens the log; `action_names` as SensorimotorLogReader::open takes them
  // (the horde's actions, so a log's named actions map onto its indices).
  // Errors name the file (and the line for the sidecar's JSON).
  static Result<std::unique_ptr<LogStream>> open(const std::string& path,
                                                 std::vector<std::string> action_names);

  const StreamInfo& info() const override { return info_; }
  Result<bool> next(StreamStep& step) override;
  Status act(std::size_t action, double b) override;
  StreamCounters counters() const override { return counters_; }

  // The reader, for its missing-value counts.
  const SensorimotorLogReader& reader() const { return reader_; }

 private:
  LogStream(SensorimotorLogReader reader, StreamInfo info);
  SensorimotorLogReader reader_;
  StreamInfo info_;
  StreamCounters counters_;
  std::size_t recorded_action_ = 0;
  std::size_t line_ = 0;
};

}  // namespace horde

#endif  // HORDE_STREAMS_LOG_STREAM_H_
