// The run loop: drives any Stream into a Horde, one time step at a time.
//
// A run is the loop every user of the engine needs: match the stream's sensors
// and actions to the horde's by name, read S_t, let the horde learn from the
// transition that ends there, choose A_t (the stream's own when it chose one,
// else a behaviour), send it to the stream, and hand the step to whoever
// watches (observers: a prediction CSV, the report's collector, a progress
// line, a live view). Around the loop: resuming from a checkpoint, saving one
// every N steps and at the end, recording the stream to a log that replays bit
// for bit, and never losing the learning state to an error of the stream.
// `horde run`, the Python module and the experiments all run through it
// (docs/run.md).
//
//   auto runner = horde::Runner::create(horde, {.steps = 30000, .seed = 1,
//                                              .checkpoint_dir = "ck"}).value();
//   // (a simulated robot may be seeded by runner->resumed_at())
//   horde::RobotStream stream(std::move(robot));
//   horde::PredictionCsv csv("pred.csv", {0, 1});   // run/observers.h
//   runner->add_observer(&csv);
//   horde::Result<horde::RunSummary> s = runner->run(stream);
//
// One step, in order:
//   stream.next(S_t) -> horde.observe(S_t) [learns S_{t-1}, A_{t-1} -> S_t;
//   online returns that close reach the observers that want them] -> A_t,
//   b(A_t|S_t): the stream's, or the behaviour's -> horde.act(A_t, b) ->
//   stream.act(A_t, b) -> every observer's on_step -> a checkpoint when one
//   is due.
// With no observers the loop costs nothing beyond the engine and the stream:
// no allocation, no I/O, one virtual call per observer per step.
#ifndef HORDE_RUN_RUNNER_H_
#define HORDE_RUN_RUNNER_H_

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "horde/engine/horde.h"
#include "horde/engine/online_return.h"
#include "horde/run/excursions.h"
#include "horde/streams/stream.h"
#include "horde/util/status.h"

namespace horde {

// The checkpoint file a run saves in its checkpoint folder.
inline constexpr const char* kCheckpointFile = "horde.ckpt";

// A_t and b(A_t|S_t).
struct ActionChoice {
  std::size_t action = 0;  // the horde's action index
  double b = 1.0;          // 0 < b <= 1
};

// Chooses A_t when the stream does not choose it itself (a simulator, a live
// robot that is told what to do). The runner's default behaviour is the horde
// file's [behaviour] policy (or uniform when it names none), sampled from a
// generator seeded by RunnerOptions::seed; an experiment plugs in its own (a
// timer, a scripted protocol).
class Behaviour {
 public:
  virtual ~Behaviour() = default;
  // `t` is the index of S_t among the run's observations (resumes continue
  // the count); the horde has observed S_t. Not called after a skipped
  // observation (no S_t): the runner then acts uniformly at random. A choice
  // out of range (action >= the horde's actions, b outside (0, 1]) ends the
  // run with InvalidArgument. REQUIRES: horde.has_state().
  virtual ActionChoice choose(const Horde& horde, std::uint64_t t) = 0;
};

// Looks at S_t once the horde has observed it and before A_t is chosen: the
// rollout evaluation of run/evaluation.h. It may step the stream's simulator
// (Stream::simulator()) but must leave it as it found it, and must not
// change the horde. An error ends the run as an observer's does.
class StateHook {
 public:
  virtual ~StateHook() = default;
  virtual Status at_state(const Horde& horde, std::uint64_t t) = 0;
};

// The facts of a run that observers need before its first step.
struct RunStart {
  const Horde* horde = nullptr;
  const Stream* stream = nullptr;  // as given to run(): info(), counters()
  std::uint64_t resumed_at = 0;    // observations learned before this run (0: fresh)
  bool appending = false;          // a resumed run: outputs continue earlier files
  std::uint64_t steps = 0;         // RunnerOptions::steps (0: until the stream ends)
};

// One step, as observers see it: after the horde has taken S_t and A_t and the
// stream has been sent A_t.
struct RunStep {
  std::uint64_t t = 0;                  // the index of S_t among all observations
  double time = 0.0;                    // the stream's time stamp of S_t, seconds
  std::span<const double> observation;  // S_t in horde.sensors() order
  std::size_t action = 0;               // A_t, the horde's index
  double b = 1.0;                       // b(A_t|S_t)
  bool has_state = true;                // false: S_t was skipped (a missing signal)
  const Horde* horde = nullptr;         // predictions(), values() at S_t
};

// The numbers of a finished run (also of one that ended with an error: what
// was learned until then).
struct RunSummary {
  std::uint64_t rows = 0;          // observations read from the stream in this run
  std::uint64_t learned_rows = 0;  // of them, those learned from (a resumed log skips rows)
  std::uint64_t resumed_at = 0;
  double seconds = 0.0;          // wall time of the loop
  bool ended_by_stream = false;  // the stream ended (not the step limit)
  // Non-zero: the run was asked to stop (RunnerOptions::stop, request_stop())
  // and ended after a whole step; the value asked with (a signal's number).
  int stop_signal = 0;
  std::string checkpoint;  // the checkpoint written at the end, if any
  HordeCounters counters;
  StreamCounters stream;
  std::vector<std::pair<std::string, std::uint64_t>> events;  // the stream's own counts
  double steps_per_second() const {
    return seconds > 0 ? static_cast<double>(learned_rows) / seconds : 0.0;
  }
};

// Watches a run. Every method but on_return may fail the run with a Status
// (an output that cannot be written); on_end is called even then, so that an
// observer flushes what it has.
class RunObserver {
 public:
  virtual ~RunObserver() = default;
  virtual Status on_start(const RunStart& /*start*/) { return Status::Ok(); }
  virtual Status on_step(const RunStep& /*step*/) { return Status::Ok(); }
  // Whether on_return is wanted: the engine computes its online returns in
  // parallel when nobody listens to them, serially when somebody does.
  // Asked once, before on_start.
  virtual bool wants_returns() const { return false; }
  // An online return that closed during this step's observe(), with the
  // engine's demon index (docs/online-returns.md). Called inside the
  // engine's step: it must not fail, and should only copy.
  virtual void on_return(const CompletedReturn& /*r*/) {}
  // After the last step: `status` is the run's outcome (Ok, or the error
  // that ended it).
  virtual Status on_end(const RunSummary& /*summary*/, const Status& /*status*/) {
    return Status::Ok();
  }
};

struct RunnerOptions {
  std::uint64_t steps = 0;  // steps of this run; 0 = until the stream ends
  std::uint64_t seed = 1;   // the default behaviour's sampler (with resumed_at)
  // Save DIR/horde.ckpt at the end, every `checkpoint_every` observations
  // (0: only at the end), and after an error that ends the run once something
  // was learned. "": no checkpoints. The folder is created.
  std::string checkpoint_dir = {};
  std::uint64_t checkpoint_every = 0;
  // Restore DIR/horde.ckpt before the first step. With `replay` (a recorded
  // log) the run skips the rows the checkpoint has seen and the trajectory
  // goes on; otherwise (a simulator, a live robot) the stream starts afresh
  // and nothing is learned across the restart.
  std::string resume_dir = {};
  bool replay = false;
  // Record the stream to this sensorimotor log (with its sidecar) as it is
  // read. "": no recording.
  std::string record = {};
  // The behaviour when the stream does not choose: by default the horde's
  // [behaviour] policy, else uniform. `behaviour_policy` names another
  // policy of the horde file (a control demon's greedy policy, say);
  // `behaviour` replaces both (not owned).
  std::string behaviour_policy = {};
  Behaviour* behaviour = nullptr;
  // Called at every S_t (not after a skipped observation), after observe()
  // and before A_t is chosen (not owned; nullptr: none).
  StateHook* state_hook = nullptr;
  // The excursion method (run/excursions.h): with a policy, the run leaves
  // the behaviour now and then to follow it and measure its demons' true
  // returns, steps the horde never learns from. Refused for a log (a log's
  // actions are fixed) and with `behaviour` (recoveries follow a policy of
  // the file at states the horde does not observe).
  ExcursionOptions excursions = {};
  // Checked once per step, before reading S_t (a relaxed load): when it
  // holds a non-zero value the run ends as if the step limit were reached:
  // outputs flushed, the checkpoint saved, RunSummary::stop_signal set. The
  // CLI points it at the flag its signal handlers set
  // (horde/run/stop_signals.h). Not owned; nullptr: only request_stop().
  const std::atomic<int>* stop = nullptr;
  // Warnings the runner gives once (a time step that disagrees with the horde
  // file; acting uniformly at random for want of a behaviour). Default: none.
  std::function<void(const std::string&)> warn = {};
};

class Runner {
 public:
  // Checks the options against the horde and, with resume_dir, restores the
  // checkpoint (an error names the file and what is wrong; the horde is then
  // unchanged). Restoring replaces the engine's state: references into
  // horde.spec() taken before are no longer valid.
  static Result<std::unique_ptr<Runner>> create(Horde& horde, RunnerOptions options);
  ~Runner();
  Runner(const Runner&) = delete;
  Runner& operator=(const Runner&) = delete;

  // The observations the restored checkpoint had learned from (0 when not
  // resuming): a simulated robot is seeded with it so that a resumed run is
  // a new episode.
  std::uint64_t resumed_at() const;
  // DIR/horde.ckpt of options.checkpoint_dir ("" without one).
  const std::string& checkpoint_path() const;

  // Observers are called in the order they were added. Not owned.
  void add_observer(RunObserver* observer);
  // Replaces RunnerOptions::state_hook (for a hook made once the stream is
  // open, as rollout evaluation is). Not owned; nullptr: none.
  void set_state_hook(StateHook* hook);

  // Runs until options.steps steps or the end of the stream. Errors name the
  // stream and what was wrong: a sensor or action the stream lacks, a bad
  // line, a dropped connection, a physics error. After an error the outputs
  // are flushed and, with a checkpoint folder, the learning state is saved
  // (last_summary().checkpoint names it). The summary is also available as
  // last_summary(). A second run() goes on learning from another stream, as
  // a new trajectory.
  Result<RunSummary> run(Stream& stream);
  const RunSummary& last_summary() const;
  // The excursions' samples and counts; nullptr without excursions.
  const Excursions* excursions() const;

  // Asks the run in progress (or the next one) to stop after its current
  // step, as RunnerOptions::stop does; `reason` (non-zero, a signal's number
  // say) becomes RunSummary::stop_signal. Safe from another thread and from
  // a signal handler. The request is used up by the run it stops.
  void request_stop(int reason = -1);

 private:
  struct Impl;
  explicit Runner(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace horde

#endif  // HORDE_RUN_RUNNER_H_
