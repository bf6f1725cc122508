// Stopping a run from outside: SIGINT (Ctrl-C), SIGTERM and SIGHUP ask the
// run to stop at the end of the current step, save its checkpoint, write its
// outputs and say goodbye to a live robot (docs/run.md, "Stopping a run").
//
//   if (Status s = horde::install_stop_signals(); !s.ok()) return fail(s);
//   options.stop = &horde::stop_flag();
//   ... runner->run(stream) ...
//   if (summary.stop_signal != 0) return horde::stop_exit_code(summary.stop_signal);
//
// The first of these signals stores its number in stop_flag(); a second one
// ends the process at once with _exit(128 + its number), leaving every file
// whole: checkpoints are written atomically (a temporary renamed over the
// file) and the CSV outputs are appended by whole rows, one write(2) each.
// The handlers are installed without SA_RESTART, so a blocking read returns
// EINTR and looks at the flag.
#ifndef HORDE_RUN_STOP_SIGNALS_H_
#define HORDE_RUN_STOP_SIGNALS_H_

#include <string>

#include "horde/run/runner.h"
#include "horde/util/status.h"
#include "horde/util/stop.h"

namespace horde {

// Installs the handlers of SIGINT, SIGTERM and SIGHUP, and ignores SIGXFSZ so
// that a write past the file size limit (ulimit -f) fails with a message
// naming the file instead of killing the process. Idempotent.
Status install_stop_signals();

// The exit status of a process stopped by signal `signo`: 128 + signo, the
// shell's convention for a process ended by that signal.
constexpr int stop_exit_code(int signo) { return 128 + signo; }

// "SIGINT", "SIGTERM", "SIGHUP", else "signal N" (N <= 0: "a stop request").
std::string stop_name(int signo);

// What a stopped run kept, for stderr: "stopped by SIGTERM after N steps; the
// state is saved to DIR/horde.ckpt (resume with --resume DIR)", or, without
// a checkpoint folder, "...; no --checkpoint: the N steps learned are not
// saved".
std::string stop_text(const RunSummary& summary, const std::string& checkpoint_dir);

// How a run ended, when that needs saying: stop_text() for a stopped run;
// for a live robot that ended the session, "the robot ended the session after
// N steps" (and "; the state is saved: resume with --resume DIR"); else "".
std::string end_text(const RunSummary& summary, const std::string& checkpoint_dir, bool live);

}  // namespace horde

#endif  // HORDE_RUN_STOP_SIGNALS_H_
