#include "support/fake_robot.h"

#include <netinet/in.h>
#include <poll.h>
#include <signal.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <mutex>
#include <thread>
#include <utility>

namespace horde::testing {

using json = nlohmann::json;
using Clock = std::chrono::steady_clock;

std::string FakeHello(const std::vector<std::string>& sensors,
                      const std::vector<std::string>& actions, double time_step,
                      const std::string& robot) {
  return json{{"type", "hello"},
              {"robot", robot},
              {"sensors", sensors},
              {"actions", actions},
              {"time_step", time_step}}
      .dump();
}

FakeRobotStep FakeRobotStep::Observation(json fields) {
  fields["type"] = "observation";
  return {.kind = Kind::kSend, .line = fields.dump(), .await_action = true};
}
FakeRobotStep FakeRobotStep::Raw(std::string line, bool await_action) {
  return {.kind = Kind::kSend, .line = std::move(line), .await_action = await_action};
}
FakeRobotStep FakeRobotStep::Bye() { return {.kind = Kind::kBye}; }
FakeRobotStep FakeRobotStep::Close() { return {.kind = Kind::kClose}; }
FakeRobotStep FakeRobotStep::Reset() { return {.kind = Kind::kReset}; }
FakeRobotStep FakeRobotStep::Sleep(double seconds) {
  return {.kind = Kind::kSleep, .seconds = seconds};
}

namespace {

// As in the stream: a write to a pipe whose reader is gone must not kill the
// test binary with SIGPIPE.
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

int poll_ms(Clock::time_point deadline) {
  const auto left = std::chrono::ceil<std::chrono::milliseconds>(deadline - Clock::now()).count();
  return left < 0 ? 0 : static_cast<int>(left);
}

Clock::time_point after(double seconds) {
  return Clock::now() +
         std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(seconds));
}

}  // namespace

class FakeRobot::Impl {
 public:
  enum class Read { kLine, kEnd, kTimeout };

  explicit Impl(double timeout_s) : timeout_s_(timeout_s) {}

  ~Impl() {
    if (thread_.joinable()) thread_.join();
    if (listen_fd_ >= 0) ::close(listen_fd_);
  }

  // Binds and listens on 127.0.0.1 at a port the kernel picks.
  bool listen() {
    listen_fd_ = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
    if (listen_fd_ < 0) return fail("socket");
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    a.sin_port = 0;
    socklen_t len = sizeof a;
    // sockaddr_in and sockaddr are layout-compatible by the sockets API's design.
    if (::bind(listen_fd_, reinterpret_cast<sockaddr*>(&a), sizeof a) < 0) return fail("bind");
    if (::listen(listen_fd_, 1) < 0) return fail("listen");
    if (::getsockname(listen_fd_, reinterpret_cast<sockaddr*>(&a), &len) < 0)
      return fail("getsockname");
    port_ = ntohs(a.sin_port);
    return true;
  }

  // Waits for horde's connection; the socket is then both descriptors.
  bool accept() {
    pollfd p{.fd = listen_fd_, .events = POLLIN, .revents = 0};
    if (::poll(&p, 1, static_cast<int>(timeout_s_ * 1000)) <= 0)
      return fail_with(cat("horde did not connect within ", timeout_s_, " s"));
    const int fd = ::accept4(listen_fd_, nullptr, nullptr, SOCK_CLOEXEC);
    if (fd < 0) return fail("accept");
    in_fd_ = out_fd_ = fd;
    socket_ = true;
    return true;
  }

  void use_fds(int in_fd, int out_fd) {
    in_fd_ = in_fd;
    out_fd_ = out_fd;
  }

  void run_script(const FakeRobotScript& script) {
    if (!send(script.hello)) return finish();
    for (const FakeRobotStep& step : script.steps) {
      if (horde_gone_) break;
      switch (step.kind) {
        case FakeRobotStep::Kind::kSend:
          if (!send(step.line)) return finish();
          if (script.lockstep && step.await_action && await_action() < 0) return finish();
          break;
        case FakeRobotStep::Kind::kBye:
          send(R"({"type":"bye"})");
          return finish();
        case FakeRobotStep::Kind::kClose:
          return close_now(false);
        case FakeRobotStep::Kind::kReset:
          return close_now(true);
        case FakeRobotStep::Kind::kSleep:
          pause(step.seconds);
          break;
      }
    }
    finish();
  }

  void run_track(const FakeTrackOptions& o) {
    if (!send(FakeHello({"position", "distance", "bump"}, {"forward", "reverse", "rest"},
                        o.time_step, "track")))
      return finish();
    int cell = o.start;
    double bump = 0.0;
    for (std::size_t k = 0; k < o.steps; ++k) {
      const double position = static_cast<double>(cell) / o.cells;
      const json obs{{"type", "observation"},
                     {"t", static_cast<double>(k) * o.time_step},
                     {"sensors", {position, 1.0 - position, bump}}};
      if (!send(obs.dump())) return finish();
      const int a = await_action();
      if (a < 0) return finish();
      bump = 0.0;
      if (a == 0) {
        if (cell == o.cells) bump = 1.0;
        cell = std::min(cell + 1, o.cells);
      } else if (a == 1) {
        cell = std::max(cell - 1, 0);
      }
    }
    send(R"({"type":"bye"})");
    finish();
  }

  std::thread thread_;
  mutable std::mutex mu_;
  std::vector<std::string> received_;
  std::vector<json> actions_;
  bool got_bye_ = false;
  std::string error_;
  int port_ = 0;

 private:
  template <typename... T>
  static std::string cat(const T&... parts) {
    std::string s;
    ((s += to_text(parts)), ...);
    return s;
  }
  static std::string to_text(const char* s) { return s; }
  static std::string to_text(const std::string& s) { return s; }
  static std::string to_text(double v) { return json(v).dump(); }
  static std::string to_text(std::size_t v) { return std::to_string(v); }

  bool fail(const char* what) { return fail_with(cat(what, ": ", std::strerror(errno))); }
  bool fail_with(std::string message) {
    std::lock_guard<std::mutex> lock(mu_);
    if (error_.empty()) error_ = std::move(message);
    return false;
  }

  // Sends one line; false when horde is gone.
  bool send(const std::string& line) {
    std::string data = line + "\n";
    std::string_view rest = data;
    while (!rest.empty()) {
      const ssize_t w = socket_ ? ::send(out_fd_, rest.data(), rest.size(), MSG_NOSIGNAL)
                                : write_without_sigpipe(out_fd_, rest.data(), rest.size());
      if (w < 0 && errno == EINTR) continue;
      if (w < 0) {
        horde_gone_ = true;
        return false;
      }
      rest.remove_prefix(static_cast<std::size_t>(w));
    }
    return true;
  }

  // Reads one of horde's lines and records it.
  Read read(Clock::time_point deadline, std::string& line) {
    for (;;) {
      const std::size_t nl = buf_.find('\n');
      if (nl != std::string::npos) {
        line = buf_.substr(0, nl);
        buf_.erase(0, nl + 1);
        record(line);
        return Read::kLine;
      }
      pollfd p{.fd = in_fd_, .events = POLLIN, .revents = 0};
      const int r = ::poll(&p, 1, poll_ms(deadline));
      if (r < 0 && errno == EINTR) continue;
      if (r == 0) return Read::kTimeout;
      char chunk[4096];
      const ssize_t n = r < 0 ? -1 : ::read(in_fd_, chunk, sizeof chunk);
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) {
        horde_gone_ = true;
        return Read::kEnd;
      }
      buf_.append(chunk, static_cast<std::size_t>(n));
    }
  }

  void record(const std::string& line) {
    const json m = json::parse(line, nullptr, false);
    std::lock_guard<std::mutex> lock(mu_);
    received_.push_back(line);
    if (!m.is_object() || !m.contains("type")) return;
    if (m["type"] == "action") actions_.push_back(m);
    if (m["type"] == "bye") got_bye_ = true;
  }

  // Waits for horde's action: its index, or -1 when horde ended instead.
  int await_action() {
    const Clock::time_point deadline = after(timeout_s_);
    std::string line;
    for (;;) {
      switch (read(deadline, line)) {
        case Read::kTimeout:
          fail_with(cat("no action from horde within ", timeout_s_, " s"));
          return -1;
        case Read::kEnd:
          return -1;
        case Read::kLine:
          break;
      }
      const json m = json::parse(line, nullptr, false);
      if (!m.is_object()) continue;
      if (m.value("type", "") == "bye") return -1;
      if (m.value("type", "") == "action" && m.contains("action") &&
          m["action"].is_number_integer())
        return m["action"].get<int>();
    }
  }

  void pause(double seconds) {
    const Clock::time_point deadline = after(seconds);
    std::string line;
    while (!horde_gone_ && Clock::now() < deadline)
      if (read(deadline, line) == Read::kTimeout) break;
  }

  // Reads until horde closes its side, then closes ours.
  void finish() {
    const Clock::time_point deadline = after(timeout_s_);
    std::string line;
    while (!horde_gone_) {
      if (read(deadline, line) == Read::kTimeout) {
        fail_with(cat("horde did not close the connection within ", timeout_s_, " s"));
        break;
      }
    }
    close_now(false);
  }

  void close_now(bool reset) {
    if (reset && socket_) {
      const linger l{.l_onoff = 1, .l_linger = 0};
      ::setsockopt(out_fd_, SOL_SOCKET, SO_LINGER, &l, sizeof l);
    }
    if (in_fd_ >= 0) ::close(in_fd_);
    if (out_fd_ >= 0 && out_fd_ != in_fd_) ::close(out_fd_);
    in_fd_ = out_fd_ = -1;
  }

  double timeout_s_;
  int listen_fd_ = -1;
  int in_fd_ = -1, out_fd_ = -1;
  bool socket_ = false;
  bool horde_gone_ = false;  // horde closed its side (or a write failed)
  std::string buf_;          // horde's bytes not yet split into lines
};

FakeRobot::FakeRobot(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
FakeRobot::~FakeRobot() { join(); }

std::unique_ptr<FakeRobot> FakeRobot::Serve(FakeRobotScript script) {
  auto impl = std::make_unique<Impl>(script.timeout_s);
  Impl* p = impl.get();
  if (p->listen())
    p->thread_ = std::thread([p, script = std::move(script)] {
      if (p->accept()) p->run_script(script);
    });
  return std::unique_ptr<FakeRobot>(new FakeRobot(std::move(impl)));
}

std::unique_ptr<FakeRobot> FakeRobot::ServeTrack(FakeTrackOptions options) {
  auto impl = std::make_unique<Impl>(options.timeout_s);
  Impl* p = impl.get();
  if (p->listen())
    p->thread_ = std::thread([p, options] {
      if (p->accept()) p->run_track(options);
    });
  return std::unique_ptr<FakeRobot>(new FakeRobot(std::move(impl)));
}

std::unique_ptr<FakeRobot> FakeRobot::OverFds(int in_fd, int out_fd, FakeRobotScript script) {
  auto impl = std::make_unique<Impl>(script.timeout_s);
  Impl* p = impl.get();
  p->use_fds(in_fd, out_fd);
  p->thread_ = std::thread([p, script = std::move(script)] { p->run_script(script); });
  return std::unique_ptr<FakeRobot>(new FakeRobot(std::move(impl)));
}

int FakeRobot::port() const { return impl_->port_; }
std::string FakeRobot::address() const { return "tcp://127.0.0.1:" + std::to_string(impl_->port_); }

void FakeRobot::join() {
  if (impl_->thread_.joinable()) impl_->thread_.join();
}

std::vector<std::string> FakeRobot::received() const {
  std::lock_guard<std::mutex> lock(impl_->mu_);
  return impl_->received_;
}
std::vector<json> FakeRobot::actions() const {
  std::lock_guard<std::mutex> lock(impl_->mu_);
  return impl_->actions_;
}
bool FakeRobot::got_bye() const {
  std::lock_guard<std::mutex> lock(impl_->mu_);
  return impl_->got_bye_;
}
std::string FakeRobot::error() const {
  std::lock_guard<std::mutex> lock(impl_->mu_);
  return impl_->error_;
}

}  // namespace horde::testing
