// The live robot stream: line-delimited JSON over a TCP connection or a pair
// of file descriptors. The protocol is specified in docs/live-robot.md; this
// file follows its sections: the address, the hello, observations, actions,
// the goodbye, and the clock.
//
// I/O is plain POSIX (poll, read, send/write) so that every wait has a
// deadline and nothing needs a library beyond nlohmann-json for the lines.
#include "horde/streams/live_stream.h"

#include <arpa/inet.h>
#include <fcntl.h>
#include <fmt/format.h>
#include <netdb.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cassert>
#include <cerrno>
#include <chrono>
#include <climits>
#include <cmath>
#include <cstring>
#include <iostream>
#include <iterator>
#include <limits>
#include <nlohmann/json.hpp>
#include <string_view>
#include <unordered_map>
#include <utility>
#include <vector>

#include "horde/streams/json_line.h"

namespace horde {

namespace {

using Clock = std::chrono::steady_clock;
using json = nlohmann::json;

// A line longer than this is skipped as malformed without being held whole:
// a robot that never sends '\n' must not grow our buffer without bound.
constexpr std::size_t kMaxLine = std::size_t{1} << 20;
constexpr std::size_t kReadChunk = 64 * 1024;
// An observation more than this many time steps after the one before is late.
constexpr double kLateFactor = 1.5;
// How long the destructor may spend saying goodbye and draining the socket.
constexpr double kByeSeconds = 0.25;
// While a stop may be requested, no wait is longer than this: a signal that
// lands just before poll() would otherwise go unnoticed until the robot
// speaks.
constexpr int kStopPollMs = 100;
constexpr char kByeLine[] = "{\"type\":\"bye\"}\n";
constexpr std::string_view kDefaultHost = "127.0.0.1";

double seconds_between(Clock::time_point from, Clock::time_point to) {
  return std::chrono::duration<double>(to - from).count();
}

// A point in time to stop waiting at, or never.
class Deadline {
 public:
  static Deadline never() { return Deadline(); }
  // seconds <= 0 (or absurdly large) means never.
  static Deadline after(double seconds) {
    Deadline d;
    if (seconds > 0 && seconds < 1e9) {
      d.forever_ = false;
      d.at_ = Clock::now() +
              std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(seconds));
    }
    return d;
  }
  static Deadline at(Clock::time_point t) {
    Deadline d;
    d.forever_ = false;
    d.at_ = t;
    return d;
  }
  bool passed() const { return !forever_ && Clock::now() >= at_; }
  // The timeout argument of poll(): -1 for never, else the milliseconds left
  // rounded up (so a wait never ends just before the deadline).
  int poll_ms() const {
    if (forever_) return -1;
    const auto left = at_ - Clock::now();
    if (left <= Clock::duration::zero()) return 0;
    const auto ms = std::chrono::ceil<std::chrono::milliseconds>(left).count();
    return static_cast<int>(std::min<decltype(ms)>(ms, INT_MAX));
  }

 private:
  bool forever_ = true;
  Clock::time_point at_{};
};

std::string errno_text(int err) { return std::strerror(err); }

bool is_disconnect(int err) {
  return err == ECONNRESET || err == EPIPE || err == ENOTCONN || err == ETIMEDOUT ||
         err == ECONNABORTED;
}

// A line's text for a message: quoted and cut short.
std::string show(std::string_view s) {
  constexpr std::size_t kMax = 60;
  std::string out =
      json(std::string(s.substr(0, kMax))).dump(-1, ' ', false, json::error_handler_t::replace);
  if (s.size() > kMax) out.insert(out.size() - 1, "...");
  return out;
}

bool blank(std::string_view line) {
  return std::all_of(line.begin(), line.end(),
                     [](char c) { return c == ' ' || c == '\t' || c == '\r'; });
}

// Writes to a pipe without letting a closed reader kill the process with
// SIGPIPE: the signal is blocked in this thread for the call, and the one the
// write raised (if any) is consumed before unblocking. Sockets use
// send(MSG_NOSIGNAL) instead, which needs none of this.
ssize_t write_without_sigpipe(int fd, const char* data, std::size_t n) {
  sigset_t pipe_set, old_set, pending;
  sigemptyset(&pipe_set);
  sigaddset(&pipe_set, SIGPIPE);
  pthread_sigmask(SIG_BLOCK, &pipe_set, &old_set);
  sigpending(&pending);
  const bool was_pending = sigismember(&pending, SIGPIPE) == 1;
  const ssize_t w = ::write(fd, data, n);
  const int err = errno;
  if (w < 0 && err == EPIPE && !was_pending) {
    const timespec zero{};
    while (sigtimedwait(&pipe_set, nullptr, &zero) < 0 && errno == EINTR) {
    }
  }
  pthread_sigmask(SIG_SETMASK, &old_set, nullptr);
  errno = err;
  return w;
}

// Reads '\n'-terminated lines from a file descriptor into one reused buffer.
// A line stays valid until the next call.
class LineReader {
 public:
  enum class Got { kLine, kEof, kReset, kTimeout, kStopped, kError };

  // `stop` (may be nullptr): a wait ends with kStopped once it holds non-zero.
  LineReader(int fd, const std::atomic<int>* stop) : fd_(fd), stop_(stop), buf_(kReadChunk) {}

  // The next line, less its '\n' (and a '\r' before it). `arrival` is when the
  // read that completed it returned; `overlong` says the line was longer than
  // kMaxLine and was dropped (`line` is then empty).
  Got next(const Deadline& deadline, std::string_view& line, Clock::time_point& arrival,
           bool& overlong) {
    for (;;) {
      const char* base = buf_.data();
      const void* nl = scan_ < end_ ? std::memchr(base + scan_, '\n', end_ - scan_) : nullptr;
      if (nl != nullptr) {
        const std::size_t pos = static_cast<std::size_t>(static_cast<const char*>(nl) - base);
        overlong = discarding_ || pos - begin_ > kMaxLine;
        line = overlong ? std::string_view() : std::string_view(base + begin_, pos - begin_);
        if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
        discarding_ = false;
        begin_ = scan_ = pos + 1;
        arrival = last_read_;
        return Got::kLine;
      }
      scan_ = end_;
      if (discarding_ || end_ - begin_ > kMaxLine) {
        discarding_ = true;
        begin_ = end_;
      }
      make_room();

      if (stopping()) return Got::kStopped;
      pollfd p{.fd = fd_, .events = POLLIN, .revents = 0};
      int ms = deadline.poll_ms();
      if (stop_ != nullptr && (ms < 0 || ms > kStopPollMs)) ms = kStopPollMs;
      const int r = ::poll(&p, 1, ms);
      if (r < 0) {
        if (errno == EINTR) continue;  // a signal: stopping() decides
        error_ = errno;
        return Got::kError;
      }
      if (r == 0) {
        if (deadline.passed()) return Got::kTimeout;
        continue;
      }
      const ssize_t n = ::read(fd_, buf_.data() + end_, buf_.size() - end_);
      if (n < 0) {
        if (errno == EINTR || errno == EAGAIN || errno == EWOULDBLOCK) continue;
        error_ = errno;
        return is_disconnect(errno) ? Got::kReset : Got::kError;
      }
      if (n == 0) {
        cut_short_ = end_ > begin_ || discarding_;
        return Got::kEof;
      }
      end_ += static_cast<std::size_t>(n);
      last_read_ = Clock::now();
    }
  }

  int error() const { return error_; }
  bool stopping() const { return stop_ != nullptr && stop_->load(std::memory_order_relaxed) != 0; }
  // Whether the input ended inside a line (bytes after the last '\n').
  bool cut_short() const { return cut_short_; }

 private:
  // Keeps at least a quarter chunk free after end_: moves the unread bytes to
  // the front, and grows the buffer only while one long line is arriving.
  void make_room() {
    if (begin_ == end_) {
      begin_ = end_ = scan_ = 0;
    } else if (begin_ > 0 && buf_.size() - end_ < kReadChunk / 4) {
      std::memmove(buf_.data(), buf_.data() + begin_, end_ - begin_);
      end_ -= begin_;
      scan_ -= begin_;
      begin_ = 0;
    }
    if (buf_.size() - end_ < kReadChunk / 4) buf_.resize(buf_.size() * 2);
  }

  int fd_;
  const std::atomic<int>* stop_;
  std::vector<char> buf_;  // unread bytes in [begin_, end_); no '\n' in [begin_, scan_)
  std::size_t begin_ = 0, end_ = 0, scan_ = 0;
  bool discarding_ = false;  // inside an overlong line, dropping bytes up to its '\n'
  bool cut_short_ = false;
  int error_ = 0;
  Clock::time_point last_read_ = Clock::now();
};

enum class Put { kOk, kClosed, kTimeout, kError };

// Writes all of `data`, waiting for the descriptor to accept it at most until
// `deadline`. `err` gets errno on kClosed and kError. The descriptor may be
// blocking (a connected socket, the caller's stdout), so no write may wait
// by itself: a socket is sent to with MSG_DONTWAIT, and a pipe or file is
// first polled for room and then given at most PIPE_BUF bytes, which a pipe
// with room accepts without waiting.
Put write_all(int fd, bool is_socket, std::string_view data, const Deadline& deadline, int& err) {
  while (!data.empty()) {
    if (!is_socket) {
      pollfd p{.fd = fd, .events = POLLOUT, .revents = 0};
      const int r = ::poll(&p, 1, deadline.poll_ms());
      if (r < 0) {
        if (errno == EINTR) continue;
        err = errno;
        return Put::kError;
      }
      if (r == 0) {
        if (deadline.passed()) return Put::kTimeout;
        continue;
      }
    }
    const ssize_t w =
        is_socket
            ? ::send(fd, data.data(), data.size(), MSG_NOSIGNAL | MSG_DONTWAIT)
            : write_without_sigpipe(fd, data.data(), std::min<std::size_t>(data.size(), PIPE_BUF));
    if (w >= 0) {
      data.remove_prefix(static_cast<std::size_t>(w));
      continue;
    }
    if (errno == EINTR) continue;
    if (errno != EAGAIN && errno != EWOULDBLOCK) {
      err = errno;
      return is_disconnect(errno) ? Put::kClosed : Put::kError;
    }
    pollfd p{.fd = fd, .events = POLLOUT, .revents = 0};
    const int r = ::poll(&p, 1, deadline.poll_ms());
    if (r < 0 && errno != EINTR) {
      err = errno;
      return Put::kError;
    }
    if (r == 0 && deadline.passed()) return Put::kTimeout;
  }
  return Put::kOk;
}

// Checks a hello's list of names ("sensors" or "actions") and copies it out.
Status read_names(const json& hello, const char* key, std::vector<std::string>& out) {
  const auto it = hello.find(key);
  if (it == hello.end()) return Status::InvalidArgument(fmt::format("\"{}\" is missing", key));
  if (!it->is_array() || it->empty())
    return Status::InvalidArgument(
        fmt::format("\"{}\" must be a non-empty array of names, got {}", key, dump_excerpt(*it)));
  for (std::size_t i = 0; i < it->size(); ++i) {
    const json& name = (*it)[i];
    if (!name.is_string() || name.get_ref<const std::string&>().empty())
      return Status::InvalidArgument(
          fmt::format("\"{}\"[{}] must be a non-empty string, got {}", key, i, dump_excerpt(name)));
    const std::string& s = name.get_ref<const std::string&>();
    if (std::find(out.begin(), out.end(), s) != out.end())
      return Status::InvalidArgument(fmt::format("\"{}\" names \"{}\" twice", key, s));
    out.push_back(s);
  }
  return Status::Ok();
}

std::unordered_map<std::string, std::size_t> index_of(const std::vector<std::string>& names) {
  std::unordered_map<std::string, std::size_t> m;
  for (std::size_t i = 0; i < names.size(); ++i) m.emplace(names[i], i);
  return m;
}

class LiveStreamImpl final : public LiveStream {
 public:
  LiveStreamImpl(int in_fd, int out_fd, bool owns_socket, std::string source,
                 const LiveStreamOptions& options)
      : in_fd_(in_fd),
        out_fd_(out_fd),
        owns_socket_(owns_socket),
        options_(options),
        reader_(in_fd, options.stop) {
    struct stat st {};
    out_is_socket_ = ::fstat(out_fd, &st) == 0 && S_ISSOCK(st.st_mode);
    info_.source = std::move(source);
    out_.reserve(256);
  }

  ~LiveStreamImpl() override {
    // Say goodbye unless the robot already has, or is gone; never block for
    // long on a robot that stopped reading.
    if (!peer_gone_) {
      int err = 0;
      (void)write_all(out_fd_, out_is_socket_, kByeLine, Deadline::after(kByeSeconds), err);
    }
    if (owns_socket_) {
      // Half-close, then read what the robot still sends until it closes too:
      // closing a socket with unread input resets the connection, and the
      // reset could destroy the goodbye before the robot reads it.
      ::shutdown(in_fd_, SHUT_WR);
      if (!peer_gone_) {
        const Deadline drain = Deadline::after(kByeSeconds);
        char sink[4096];
        for (;;) {
          pollfd p{.fd = in_fd_, .events = POLLIN, .revents = 0};
          const int r = ::poll(&p, 1, drain.poll_ms());
          if (r < 0 && errno == EINTR) continue;
          if (r <= 0) break;
          const ssize_t n = ::read(in_fd_, sink, sizeof sink);
          if (n < 0 && errno == EINTR) continue;
          if (n <= 0) break;
        }
      }
      ::close(in_fd_);
    }
  }

  // Reads lines until the hello; fills info_ and the lookup tables.
  Status read_hello() {
    const Deadline deadline = Deadline::after(options_.connect_timeout_s);
    for (;;) {
      std::string_view line;
      Clock::time_point arrival;
      bool overlong = false;
      const LineReader::Got got = reader_.next(deadline, line, arrival, overlong);
      switch (got) {
        case LineReader::Got::kLine:
          break;
        case LineReader::Got::kTimeout:
          return Status::IOError(fmt::format("{}: no hello from the robot within {} s",
                                             info_.source, options_.connect_timeout_s));
        case LineReader::Got::kStopped:
          return Status::IOError(
              fmt::format("{}: stopped while waiting for the robot's hello", info_.source));
        case LineReader::Got::kEof:
        case LineReader::Got::kReset:
          return Status::IOError(
              fmt::format("{}: the robot closed the connection before its hello", info_.source));
        case LineReader::Got::kError:
          return Status::IOError(
              fmt::format("{}: reading the hello: {}", info_.source, errno_text(reader_.error())));
      }
      ++line_;
      if (overlong) return hello_error(fmt::format("the line is longer than {} bytes", kMaxLine));
      if (blank(line)) continue;
      hello_time_ = arrival;
      last_observation_ = arrival;
      return parse_hello(line);
    }
  }

  const StreamInfo& info() const override { return info_; }
  StreamCounters counters() const override { return counters_; }

  Result<bool> next(StreamStep& step) override {
    assert(!awaiting_action_ && "next() twice without act()");
    assert(step.sensors.size() == info_.sensors.size());
    Clock::time_point now = Clock::now();
    for (;;) {
      if (ended_) return false;
      const Deadline deadline =
          options_.idle_timeout_s > 0
              ? Deadline::at(now + std::chrono::duration_cast<Clock::duration>(
                                       std::chrono::duration<double>(options_.idle_timeout_s)))
              : Deadline::never();
      std::string_view line;
      Clock::time_point arrival;
      bool overlong = false;
      switch (reader_.next(deadline, line, arrival, overlong)) {
        case LineReader::Got::kLine:
          break;
        case LineReader::Got::kTimeout:
          ended_ = true;
          note(fmt::format("no line from the robot for {} s; ending the stream as disconnected",
                           options_.idle_timeout_s));
          return false;
        case LineReader::Got::kStopped:
          ended_ = true;  // the robot is still there: the destructor says goodbye
          return false;
        case LineReader::Got::kEof:
          ended_ = peer_gone_ = true;
          if (reader_.cut_short()) malformed(line_ + 1, "cut short by the end of the input");
          return false;
        case LineReader::Got::kReset:
          ended_ = peer_gone_ = true;
          note(fmt::format("the connection ended: {}", errno_text(reader_.error())));
          return false;
        case LineReader::Got::kError:
          ended_ = peer_gone_ = true;
          return Status::IOError(
              fmt::format("{}: reading: {}", info_.source, errno_text(reader_.error())));
      }
      ++line_;
      // The idle clock restarts at each line (a buffered one may have arrived
      // before this call began).
      now = std::max(now, arrival);
      if (overlong) {
        malformed(line_, fmt::format("longer than {} bytes", kMaxLine));
        continue;
      }
      if (blank(line)) continue;
      // nlohmann-json allocates while parsing (the DOM's nodes and strings).
      // That is the one allocation per step here, and it is acceptable: a live
      // step is bound by the robot's clock and the I/O, not by memory.
      json message;
      const std::string unparsed = parse_line(line, &message);
      switch (unparsed.empty() ? read_message(message, line) : bad(unparsed)) {
        case Message::kObservation:
          break;
        case Message::kBye:
          ended_ = peer_gone_ = true;
          return false;
        case Message::kMalformed:
          continue;
      }
      std::copy(scratch_.begin(), scratch_.end(), step.sensors.begin());
      step.time = has_time_ ? time_ : seconds_between(hello_time_, arrival);
      step.has_action = has_action_;
      step.action = has_action_ ? action_ : 0;
      step.b = has_action_ ? b_ : 1.0;
      if (counters_.observations > 0 &&
          seconds_between(last_observation_, arrival) > kLateFactor * info_.time_step)
        ++counters_.late_observations;
      ++counters_.observations;
      last_observation_ = arrival;
      observation_time_ = step.time;
      awaiting_action_ = true;
      return true;
    }
  }

  Status act(std::size_t action, double b) override {
    assert(awaiting_action_ && "act() without an observation");
    assert(action < info_.actions.size());
    assert(b > 0.0 && b <= 1.0);
    (void)b;  // The robot has no use for b: it is horde's own bookkeeping.
    awaiting_action_ = false;
    if (peer_gone_) return Status::Ok();  // next() will say the stream has ended
    if (has_action_ && action != action_)
      return Status::InvalidArgument(fmt::format(
          "{}: act({}, \"{}\") but the robot chose action {} (\"{}\") for this observation",
          info_.source, action, info_.actions[action], action_, info_.actions[action_]));
    out_.clear();
    fmt::format_to(std::back_inserter(out_),
                   "{{\"type\":\"action\",\"action\":{},\"name\":{},\"t\":{}}}\n", action,
                   quoted_actions_[action], observation_time_);
    if (seconds_between(last_observation_, Clock::now()) > info_.time_step)
      ++counters_.missed_deadlines;
    int err = 0;
    const double write_timeout = options_.write_timeout_s > 0 ? options_.write_timeout_s : 0.0;
    switch (write_all(out_fd_, out_is_socket_, out_, Deadline::after(write_timeout), err)) {
      case Put::kOk:
        return Status::Ok();
      case Put::kClosed:
        ended_ = peer_gone_ = true;
        note(fmt::format("the connection ended: {}", errno_text(err)));
        return Status::Ok();
      case Put::kTimeout:
        ended_ = peer_gone_ = true;
        note(fmt::format("the robot read no action for {} s; ending the stream as disconnected",
                         write_timeout));
        return Status::Ok();
      case Put::kError:
        break;
    }
    ended_ = peer_gone_ = true;
    return Status::IOError(fmt::format("{}: sending an action: {}", info_.source, errno_text(err)));
  }

 private:
  enum class Message { kObservation, kBye, kMalformed };

  Status hello_error(const std::string& problem) const {
    return Status::InvalidArgument(
        fmt::format("{}: line {}: bad hello: {}", info_.source, line_, problem));
  }

  // Parses a line within the protocol's limits (json_line.h): "" when it
  // parsed, else what is wrong with it.
  static std::string parse_line(std::string_view line, json* out) {
    const Status s = parse_json_line(line, kLiveLineLimits, out);
    if (s.ok()) return {};
    if (s.message().starts_with("malformed JSON")) return fmt::format("not JSON: {}", show(line));
    return fmt::format("{}: {}", s.message(), show(line));
  }

  Status parse_hello(std::string_view line) {
    json hello;
    if (const std::string unparsed = parse_line(line, &hello); !unparsed.empty())
      return hello_error(
          fmt::format("{} (the robot must first send {{\"type\":\"hello\", ...}})", unparsed));
    if (!hello.is_object()) return hello_error(fmt::format("not a JSON object: {}", show(line)));
    const auto type = hello.find("type");
    if (type == hello.end() || !type->is_string() || *type != "hello")
      return hello_error(fmt::format(
          "the first message must have \"type\":\"hello\", got {}",
          type == hello.end() ? std::string("no \"type\"") : "\"type\":" + dump_excerpt(*type)));
    if (const auto robot = hello.find("robot"); robot != hello.end()) {
      if (!robot->is_string())
        return hello_error(fmt::format("\"robot\" must be a string, got {}", dump_excerpt(*robot)));
      info_.robot = robot->get<std::string>();
    }
    if (Status s = read_names(hello, "sensors", info_.sensors); !s.ok())
      return hello_error(s.message());
    if (Status s = read_names(hello, "actions", info_.actions); !s.ok())
      return hello_error(s.message());
    const auto ts = hello.find("time_step");
    if (ts == hello.end()) return hello_error("\"time_step\" is missing");
    if (!ts->is_number() || !std::isfinite(ts->get<double>()) || ts->get<double>() <= 0)
      return hello_error(
          fmt::format("\"time_step\" must be a number of seconds > 0, got {}", dump_excerpt(*ts)));
    info_.time_step = ts->get<double>();

    sensor_index_ = index_of(info_.sensors);
    action_index_ = index_of(info_.actions);
    for (const std::string& a : info_.actions) quoted_actions_.push_back(json(a).dump());
    scratch_.assign(info_.sensors.size(), 0.0);
    return Status::Ok();
  }

  // Classifies a parsed line and, for an observation, fills scratch_,
  // has_time_/time_ and has_action_/action_/b_.
  Message read_message(const json& m, std::string_view line) {
    if (m.is_discarded()) return bad(fmt::format("not JSON: {}", show(line)));
    if (!m.is_object()) return bad(fmt::format("not a JSON object: {}", show(line)));
    const auto type = m.find("type");
    if (type == m.end()) return bad("no \"type\"");
    if (!type->is_string())
      return bad(fmt::format("\"type\" must be a string, got {}", dump_excerpt(*type)));
    const std::string& t = type->get_ref<const std::string&>();
    if (t == "bye") return Message::kBye;
    if (t == "hello") return bad("a second hello (the session has already begun)");
    if (t != "observation") return bad(fmt::format("unknown \"type\" {}", dump_excerpt(*type)));

    const auto sensors = m.find("sensors");
    if (sensors == m.end()) return bad("observation without \"sensors\"");
    if (sensors->is_array()) {
      if (sensors->size() != scratch_.size())
        return bad(fmt::format("\"sensors\" has {} readings; the hello named {}", sensors->size(),
                               scratch_.size()));
      for (std::size_t i = 0; i < scratch_.size(); ++i)
        if (!reading((*sensors)[i], scratch_[i]))
          return bad(fmt::format("sensor {} (\"{}\") must be a finite number or null, got {}", i,
                                 info_.sensors[i], dump_excerpt((*sensors)[i])));
    } else if (sensors->is_object()) {
      std::fill(scratch_.begin(), scratch_.end(), std::numeric_limits<double>::quiet_NaN());
      for (auto it = sensors->begin(); it != sensors->end(); ++it) {
        const auto found = sensor_index_.find(it.key());
        if (found == sensor_index_.end())
          return bad(fmt::format("unknown sensor \"{}\" (not in the hello)", it.key()));
        if (!reading(it.value(), scratch_[found->second]))
          return bad(fmt::format("sensor \"{}\" must be a finite number or null, got {}", it.key(),
                                 dump_excerpt(it.value())));
      }
    } else {
      return bad(
          fmt::format("\"sensors\" must be an array or an object, got {}", dump_excerpt(*sensors)));
    }

    has_time_ = false;
    if (const auto tt = m.find("t"); tt != m.end()) {
      if (!tt->is_number() || !std::isfinite(tt->get<double>()))
        return bad(fmt::format("\"t\" must be a number of seconds, got {}", dump_excerpt(*tt)));
      has_time_ = true;
      time_ = tt->get<double>();
    }

    has_action_ = false;
    b_ = 1.0;
    const auto action = m.find("action");
    const auto b = m.find("b");
    if (action != m.end()) {
      if (action->is_number_integer()) {
        // is_number_integer() holds for both signed and unsigned integers.
        const bool in_range = action->is_number_unsigned()
                                  ? action->get<std::uint64_t>() < info_.actions.size()
                                  : action->get<std::int64_t>() >= 0 &&
                                        static_cast<std::uint64_t>(action->get<std::int64_t>()) <
                                            info_.actions.size();
        if (!in_range)
          return bad(fmt::format("\"action\" {} is not an index of the {} actions",
                                 dump_excerpt(*action), info_.actions.size()));
        action_ = static_cast<std::size_t>(action->get<std::uint64_t>());
      } else if (action->is_string()) {
        const auto found = action_index_.find(action->get_ref<const std::string&>());
        if (found == action_index_.end())
          return bad(
              fmt::format("unknown \"action\" {} (not in the hello)", dump_excerpt(*action)));
        action_ = found->second;
      } else {
        return bad(
            fmt::format("\"action\" must be an index or a name, got {}", dump_excerpt(*action)));
      }
      has_action_ = true;
      if (b != m.end()) {
        if (!b->is_number() || !(b->get<double>() > 0.0 && b->get<double>() <= 1.0))
          return bad(
              fmt::format("\"b\" must be a probability in (0, 1], got {}", dump_excerpt(*b)));
        b_ = b->get<double>();
      }
    } else if (b != m.end()) {
      return bad("\"b\" without \"action\"");
    }
    return Message::kObservation;
  }

  // One reading: a finite number, or null for a missing one (NaN).
  static bool reading(const json& v, double& out) {
    if (v.is_null()) {
      out = std::numeric_limits<double>::quiet_NaN();
      return true;
    }
    if (!v.is_number()) return false;
    out = v.get<double>();
    return std::isfinite(out);
  }

  Message bad(const std::string& problem) {
    malformed(line_, problem);
    return Message::kMalformed;
  }

  std::ostream& warnings() const {
    return options_.warnings != nullptr ? *options_.warnings : std::cerr;
  }

  void malformed(std::size_t line, const std::string& problem) {
    ++counters_.malformed;
    if (counters_.malformed <= options_.max_warnings) {
      warnings() << fmt::format("{}: line {}: {}; skipped\n", info_.source, line, problem);
    } else if (counters_.malformed == options_.max_warnings + 1 && options_.max_warnings > 0) {
      warnings() << fmt::format(
          "{}: more than {} malformed lines; the rest are counted but not shown\n", info_.source,
          options_.max_warnings);
    }
  }

  void note(const std::string& what) const {
    warnings() << fmt::format("{}: {}\n", info_.source, what);
  }

  const int in_fd_, out_fd_;
  const bool owns_socket_;  // in_fd_ == out_fd_ is our socket, closed on destruction
  bool out_is_socket_ = false;
  const LiveStreamOptions options_;
  StreamInfo info_;
  StreamCounters counters_;
  LineReader reader_;

  std::unordered_map<std::string, std::size_t> sensor_index_;  // name -> index
  std::unordered_map<std::string, std::size_t> action_index_;  // name -> index
  std::vector<std::string> quoted_actions_;  // (n_actions) each name as a JSON string
  std::vector<double> scratch_;              // (n_sensors) the observation being parsed
  std::string out_;                          // the action line being sent; capacity reused

  std::size_t line_ = 0;  // 1-based number of the last line read
  Clock::time_point hello_time_{};
  Clock::time_point last_observation_{};  // arrival of the last observation
  double observation_time_ = 0.0;         // its t, echoed in the action
  bool has_time_ = false;
  double time_ = 0.0;
  bool has_action_ = false;  // the robot chose action_ with probability b_
  std::size_t action_ = 0;
  double b_ = 1.0;
  bool awaiting_action_ = false;
  bool ended_ = false;      // next() returns false from now on
  bool peer_gone_ = false;  // said bye, closed or reset: nothing more is sent
};

// "tcp://HOST:PORT", "tcp://:PORT", "tcp://[::1]:PORT" into host and port.
Status parse_address(const std::string& address, std::string& host, std::string& port) {
  constexpr std::string_view kScheme = "tcp://";
  const auto bad = [&](std::string_view why) {
    return Status::InvalidArgument(fmt::format(
        "live robot address \"{}\": {} (expected tcp://HOST:PORT, tcp://:PORT or stdio)", address,
        why));
  };
  std::string_view rest = address;
  if (!rest.starts_with(kScheme)) return bad("no tcp:// in front");
  rest.remove_prefix(kScheme.size());
  std::string_view h;
  if (rest.starts_with('[')) {
    const std::size_t close = rest.find(']');
    if (close == std::string_view::npos) return bad("no ']' after an IPv6 host");
    h = rest.substr(1, close - 1);
    rest.remove_prefix(close + 1);
    if (!rest.starts_with(':')) return bad("no :PORT");
    rest.remove_prefix(1);
  } else {
    const std::size_t colon = rest.rfind(':');
    if (colon == std::string_view::npos) return bad("no :PORT");
    h = rest.substr(0, colon);
    rest.remove_prefix(colon + 1);
  }
  if (rest.empty() || rest.size() > 5 ||
      !std::all_of(rest.begin(), rest.end(), [](char c) { return c >= '0' && c <= '9'; }))
    return bad("the port must be a number from 1 to 65535");
  const int p = std::stoi(std::string(rest));
  if (p < 1 || p > 65535) return bad("the port must be a number from 1 to 65535");
  host = h.empty() ? std::string(kDefaultHost) : std::string(h);
  port = std::to_string(p);
  return Status::Ok();
}

// Connects a TCP socket to one resolved address within the deadline; -1 and
// errno on failure.
int connect_one(const addrinfo& ai, const Deadline& deadline) {
  const int fd = ::socket(ai.ai_family, ai.ai_socktype | SOCK_CLOEXEC, ai.ai_protocol);
  if (fd < 0) return -1;
  const int flags = ::fcntl(fd, F_GETFL);
  ::fcntl(fd, F_SETFL, flags | O_NONBLOCK);
  int err = 0;
  if (::connect(fd, ai.ai_addr, ai.ai_addrlen) < 0) {
    if (errno != EINPROGRESS) {
      err = errno;
    } else {
      for (;;) {
        pollfd p{.fd = fd, .events = POLLOUT, .revents = 0};
        const int r = ::poll(&p, 1, deadline.poll_ms());
        if (r < 0 && errno == EINTR) continue;
        if (r < 0) {
          err = errno;
        } else if (r == 0) {
          if (!deadline.passed()) continue;
          err = ETIMEDOUT;
        } else {
          socklen_t len = sizeof err;
          if (::getsockopt(fd, SOL_SOCKET, SO_ERROR, &err, &len) < 0) err = errno;
        }
        break;
      }
    }
  }
  if (err != 0) {
    ::close(fd);
    errno = err;
    return -1;
  }
  ::fcntl(fd, F_SETFL, flags);
  // Lines are small and each waits for an answer: Nagle's algorithm would
  // hold them back for the robot's delayed acknowledgement (tens of ms).
  const int one = 1;
  ::setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
  return fd;
}

}  // namespace

Result<std::unique_ptr<LiveStream>> LiveStream::connect(const std::string& address,
                                                        const LiveStreamOptions& options) {
  if (address == "stdio") return open_stdio(options);
  std::string host, port;
  if (Status s = parse_address(address, host, port); !s.ok()) return s;
  const std::string where = host.find(':') != std::string::npos
                                ? fmt::format("tcp://[{}]:{}", host, port)
                                : fmt::format("tcp://{}:{}", host, port);

  addrinfo hints{};
  hints.ai_family = AF_UNSPEC;
  hints.ai_socktype = SOCK_STREAM;
  hints.ai_flags = AI_NUMERICSERV;
  addrinfo* found = nullptr;
  if (const int rc = ::getaddrinfo(host.c_str(), port.c_str(), &hints, &found); rc != 0)
    return Status::IOError(fmt::format("cannot connect to the live robot at {}: host \"{}\": {}",
                                       where, host, ::gai_strerror(rc)));
  const Deadline deadline = Deadline::after(options.connect_timeout_s);
  int fd = -1;
  int err = 0;
  for (const addrinfo* ai = found; ai != nullptr && fd < 0; ai = ai->ai_next) {
    fd = connect_one(*ai, deadline);
    if (fd < 0) err = errno;
  }
  ::freeaddrinfo(found);
  if (fd < 0) {
    if (err == ETIMEDOUT)
      return Status::IOError(
          fmt::format("cannot connect to the live robot at {}: no answer within {} s", where,
                      options.connect_timeout_s));
    return Status::IOError(fmt::format(
        "cannot connect to the live robot at {}: {} (is the robot's server listening there?)",
        where, errno_text(err)));
  }
  auto stream = std::make_unique<LiveStreamImpl>(fd, fd, /*owns_socket=*/true,
                                                 "live robot " + where, options);
  if (Status s = stream->read_hello(); !s.ok()) return s;
  return std::unique_ptr<LiveStream>(std::move(stream));
}

Result<std::unique_ptr<LiveStream>> LiveStream::open_stdio(const LiveStreamOptions& options) {
  return open_fds(STDIN_FILENO, STDOUT_FILENO, "live robot on stdin/stdout", options);
}

Result<std::unique_ptr<LiveStream>> LiveStream::open_fds(int in_fd, int out_fd, std::string source,
                                                         const LiveStreamOptions& options) {
  for (const int fd : {in_fd, out_fd})
    if (fd < 0 || ::fcntl(fd, F_GETFD) < 0)
      return Status::InvalidArgument(fmt::format("{}: file descriptor {} is not open", source, fd));
  // The descriptors stay the caller's: the stream never closes them.
  auto stream = std::make_unique<LiveStreamImpl>(in_fd, out_fd, /*owns_socket=*/false,
                                                 std::move(source), options);
  if (Status s = stream->read_hello(); !s.ok()) return s;
  return std::unique_ptr<LiveStream>(std::move(stream));
}

}  // namespace horde
