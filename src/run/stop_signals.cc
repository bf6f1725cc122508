#include "horde/run/stop_signals.h"

#include <fmt/format.h>
#include <signal.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace horde {
namespace {

// Only async-signal-safe calls here: a lock-free atomic exchange and _exit.
extern "C" void on_stop_signal(int signo) {
  if (stop_flag().exchange(signo, std::memory_order_relaxed) != 0) ::_exit(stop_exit_code(signo));
}

}  // namespace

Status install_stop_signals() {
  struct sigaction action {};
  action.sa_handler = on_stop_signal;
  sigemptyset(&action.sa_mask);
  action.sa_flags = 0;  // no SA_RESTART: a blocked read wakes with EINTR
  for (const int signo : {SIGINT, SIGTERM, SIGHUP})
    if (::sigaction(signo, &action, nullptr) != 0)
      return Status::IOError(fmt::format("cannot install the handler of {}: {}", stop_name(signo),
                                         std::strerror(errno)));
  struct sigaction ignore {};
  ignore.sa_handler = SIG_IGN;
  sigemptyset(&ignore.sa_mask);
  if (::sigaction(SIGXFSZ, &ignore, nullptr) != 0)
    return Status::IOError(fmt::format("cannot ignore SIGXFSZ: {}", std::strerror(errno)));
  return Status::Ok();
}

std::string stop_name(int signo) {
  switch (signo) {
    case SIGINT:
      return "SIGINT";
    case SIGTERM:
      return "SIGTERM";
    case SIGHUP:
      return "SIGHUP";
    default:
      return signo > 0 ? fmt::format("signal {}", signo) : "a stop request";
  }
}

std::string stop_text(const RunSummary& summary, const std::string& checkpoint_dir) {
  std::string text = fmt::format("stopped by {} after {} steps", stop_name(summary.stop_signal),
                                 summary.learned_rows);
  if (!summary.checkpoint.empty())
    return text + fmt::format("; the state is saved to {} (resume with --resume {})",
                              summary.checkpoint, checkpoint_dir);
  if (checkpoint_dir.empty())
    return text + fmt::format("; no --checkpoint: the {} steps learned are not saved",
                              summary.learned_rows);
  return text + "; the checkpoint could not be saved";
}

std::string end_text(const RunSummary& summary, const std::string& checkpoint_dir, bool live) {
  if (summary.stop_signal != 0) return stop_text(summary, checkpoint_dir);
  if (!live || !summary.ended_by_stream) return "";
  return fmt::format(
      "the robot ended the session after {} steps{}", summary.learned_rows,
      checkpoint_dir.empty() ? "" : "; the state is saved: resume with --resume " + checkpoint_dir);
}

}  // namespace horde
