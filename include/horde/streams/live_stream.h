// A live robot as a stream: line-delimited JSON over TCP or over
// stdin/stdout (docs/live-robot.md).
//
//   auto s = horde::LiveStream::connect("tcp://127.0.0.1:5555", {}).value();
//   auto s = horde::LiveStream::open_stdio({}).value();
//
// The robot speaks first with a hello naming its sensors, actions and time
// step; then it sends observations and horde answers each with an action. A
// real-time clock counts missed deadlines; malformed lines are counted and
// skipped with a warning; a goodbye or a disconnect ends the stream (next()
// returns false), so the caller can checkpoint and stop cleanly.
#ifndef HORDE_STREAMS_LIVE_STREAM_H_
#define HORDE_STREAMS_LIVE_STREAM_H_

#include <atomic>
#include <cstddef>
#include <iosfwd>
#include <memory>
#include <string>

#include "horde/streams/stream.h"
#include "horde/util/stop.h"

namespace horde {

struct LiveStreamOptions {
  double connect_timeout_s = 10.0;  // to connect and to receive the hello
  // How long next() waits for an observation before ending the stream as
  // disconnected; 0 = forever.
  double idle_timeout_s = 60.0;
  // How long act() (and the goodbye) waits for the robot to accept a line
  // before ending the stream as disconnected; 0 = forever.
  double write_timeout_s = 5.0;
  // While this holds a non-zero value, a wait for the robot ends within
  // 0.1 s and next() returns false (the stream ends; the goodbye is still
  // sent). Default: the process-wide flag a signal sets (horde/util/stop.h);
  // nullptr: never.
  const std::atomic<int>* stop = &stop_flag();
  // Where warnings (malformed lines) go, one line each; nullptr: stderr.
  std::ostream* warnings = nullptr;
  // At most this many warnings are printed; later ones are only counted.
  std::size_t max_warnings = 20;
};

class LiveStream : public Stream {
 public:
  // Connects to a robot at "tcp://HOST:PORT" (HOST defaults to 127.0.0.1:
  // "tcp://:5555") and reads its hello.
  static Result<std::unique_ptr<LiveStream>> connect(const std::string& address,
                                                     const LiveStreamOptions& options = {});
  // Talks to a robot over this process's stdin (its lines) and stdout (ours).
  static Result<std::unique_ptr<LiveStream>> open_stdio(const LiveStreamOptions& options = {});
  // Over two file descriptors already open (tests, pipes).
  static Result<std::unique_ptr<LiveStream>> open_fds(int in_fd, int out_fd, std::string source,
                                                      const LiveStreamOptions& options = {});
};

}  // namespace horde

#endif  // HORDE_STREAMS_LIVE_STREAM_H_
