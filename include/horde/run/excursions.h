// The excursion method: true returns on a robot that cannot be reset.
//
// On a live robot (or a simulator used as one: no snapshots) the only way to
// learn the return of a target policy from a state of the behaviour's
// distribution is to go and follow that policy from there. Data collection
// then alternates three phases (Rafiee 2018, MSc thesis, chapter 8;
// Rafiee et al. 2019, AAMAS):
//
//   learning   follow the behaviour; these transitions are learned from.
//              At each learned state S_t, with probability `probability`,
//   excursion  follow the target policy for at most `steps` steps, or until
//              the return of every demon of that policy has converged; the
//              return G_t of S_t and the demon's value v(S_t) are an
//              evaluation sample;
//   recovery   follow the behaviour for U{recovery_min..recovery_max} steps,
//              back to the behaviour's distribution; then learning resumes
//              as a new trajectory.
//
// Excursion and recovery steps never reach the learners: the horde does not
// observe them (its trajectory is broken when an excursion starts, so no
// transition spans one), the observers do not see them, and the step limit
// and the progress line count learned steps only. The signals, values and
// policies of those states come from a probe of the horde's current weights
// (engine/probe.h); the returns are summed with the engine's rules
// (run/rollout_returns.h).
//
//   RunnerOptions o{.steps = 100000, .excursions = {.policy = "go_left"}};
//   auto runner = horde::Runner::create(horde, o).value();
//   ... runner->run(stream) ...
//   const horde::EvaluationCurves& c = runner->excursions()->curves();  // run/evaluation.h
//
// A stream whose actions are fixed (a log; a robot running its own
// behaviour) cannot make excursions: Runner::create refuses a log, and a
// stream that chooses an action ends the run with InvalidArgument.
#ifndef HORDE_RUN_EXCURSIONS_H_
#define HORDE_RUN_EXCURSIONS_H_

#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "horde/engine/horde.h"
#include "horde/util/status.h"

namespace horde {

// run/evaluation.h: runner.h holds ExcursionOptions, and evaluation.h needs runner.h.
struct EvaluationCurves;

struct ExcursionOptions {
  // The target policy followed on excursions, a policy of the horde file;
  // "": no excursions. Its demons are those whose target policy it is (and a
  // control demon it is the greedy policy of).
  std::string policy = {};
  double probability = 0.01;  // per learned state, in [0, 1]
  std::uint64_t steps = 100;  // the longest excursion (>= 1)
  // The recovery's length, drawn uniformly from min..max (1 <= min <= max).
  std::uint64_t recovery_min = 100, recovery_max = 200;
  // Every sample as CSV (demon,step,prediction,return,length,converged); "": none.
  std::string csv = {};
  // Learned steps per window of the curves; 0: as the run report's,
  // max(100, steps / 100) (1,000 without a step limit).
  std::uint64_t window = 0;
};

// What the Runner does with ExcursionOptions (run/runner.h); tests and the
// report read it back through Runner::excursions().
class Excursions {
 public:
  // InvalidArgument for a policy the horde file does not name (listing its
  // policies), one no demon follows, or an option out of range.
  // `behaviour_policy`: the runner's behaviour, followed in recoveries (kNone:
  // uniform).
  static Result<std::unique_ptr<Excursions>> create(const Horde& horde, ExcursionOptions options,
                                                    std::size_t behaviour_policy);
  ~Excursions();
  Excursions(const Excursions&) = delete;
  Excursions& operator=(const Excursions&) = delete;

  // Before a run's first step: opens the CSV (appending to an earlier run's
  // when `appending`), sizes the windows for `run_steps`, seeds the
  // generator from `seed` and `resumed_at`, and ends any excursion a
  // previous run left.
  Status start(const Horde& horde, std::uint64_t run_steps, std::uint64_t seed,
               std::uint64_t resumed_at, bool appending);
  // Whether the run is in an excursion or its recovery: the next state is
  // not the horde's.
  bool active() const;
  // At the learned state S_t (REQUIRES: horde.has_state(), !active()): draws
  // whether an excursion starts here. When it does, the values of the
  // policy's demons are kept as predictions and A_t is drawn from the target
  // policy: `action`, `b` (pi's probability).
  bool begin(const Horde& horde, std::uint64_t t, std::size_t& action, double& b);
  // At a state of an excursion or of its recovery (REQUIRES: active()), in
  // horde.sensors() order: adds it to the excursion's returns, closes the
  // excursion when they converged or it is `steps` long (the samples are
  // recorded and the recovery drawn), and chooses the action to take there.
  // The state after the recovery's last action is learned from.
  Status off_step(std::span<const double> sensors, std::size_t& action, double& b);
  // Flushes the CSV; an excursion still open (the stream ended, the run was
  // stopped) gives no samples.
  Status finish();

  const ExcursionOptions& options() const;
  const std::vector<std::size_t>& demons() const;  // the policy's demons
  const EvaluationCurves& curves() const;
  std::uint64_t excursions() const;       // excursions completed
  std::uint64_t excursion_steps() const;  // robot steps spent on them
  std::uint64_t recovery_steps() const;
  std::uint64_t samples() const;  // samples recorded (counted and cut)
  // "excursions: 12 following "go_left" (...)", one line and one per demon.
  std::string summary_text(const Horde& horde) const;

 private:
  struct Impl;
  explicit Excursions(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace horde

#endif  // HORDE_RUN_EXCURSIONS_H_
