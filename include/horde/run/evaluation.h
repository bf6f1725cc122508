// True returns in simulation: rollout evaluation of every demon of a horde.
//
// At evaluation states (every `every` steps of a run on a simulated robot)
// the evaluator saves the robot's whole state, and from S_t rolls out each
// distinct target policy of the horde: every fixed or formula policy a
// prediction demon asks about, and the greedy policy of each control demon
// in its action values as they are at step t. Each rollout runs until every
// demon that follows it has converged (its product of continuations below
// the horde's return epsilon, exactly 0 at a termination) or the horizon,
// and gives each demon its return
//
//   G_t = sum_{k >= 1} gamma_{t+1} ... gamma_{t+k-1} (C_{t+k} + (1 - gamma_{t+k}) Z_{t+k})
//
// (the online check's return, engine/online_return.h). The robot is then
// put back and the run goes on: the stream the learners see is unchanged, so
// predictions are bit-identical with and without evaluation. This is the
// evaluation-sample method of Rafiee's thesis (section 5.1: the MSRE against
// returns sampled from states of the behaviour's distribution), for any
// horde on any simulated robot.
//
//   auto eval = horde::RolloutEvaluator::create(horde, robot, {.every = 100}).value();
//   RunnerOptions o{... .state_hook = eval.get()};
//   ... runner->run(stream) ...
//   const horde::EvaluationCurves& c = eval->curves();   // per window, per demon
//
// Each demon is judged by the pair (v(S_t), G_t): v the value the demon had
// at S_t (Horde::values(): v(s), the target-weighted q, or max_a q for a
// control demon). A control demon also gets the score of its greedy policy:
// the mean return of the greedy rollouts. The stream the evaluator reads
// is the robot's own, sensors in the horde's order, with its own random
// generator for stochastic target policies.
//
// Cost: every rollout step is a robot step plus the signals, and, for the
// policies that need the demons' values (greedy policies, questions that
// read other demons), the engine's values at the rollout state (a probe,
// engine/horde.h). The options bound it: `budget` caps the rollout steps at
// budget times the run's steps so far: an evaluation state is skipped while
// the rollouts so far exceed that (so the cap may be passed by one state's
// rollouts; skips are counted). The cap depends on steps, never on time, so
// an evaluation is the same on every machine.
#ifndef HORDE_RUN_EVALUATION_H_
#define HORDE_RUN_EVALUATION_H_

#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "horde/engine/horde.h"
#include "horde/robots/robot.h"
#include "horde/run/runner.h"
#include "horde/util/status.h"

namespace horde {

struct EvaluationOptions {
  std::uint64_t every = 100;  // steps between evaluation states (0: none)
  std::uint64_t first = 0;  // the first evaluated step is the first t >= first with t % every == 0
  // The most rollout steps over the run, as a multiple of the run's steps so
  // far; an evaluation state that would go beyond it is skipped.
  double budget = 8.0;
  // The longest rollout in steps; 0: the horde's [engine] return_horizon.
  std::uint64_t horizon = 0;
  std::uint64_t seed = 1;  // stochastic target policies' actions
  // A stochastic target policy (one that is not deterministic at every
  // state) is rolled out this many times from each state (at least 1); with
  // 2 or more, the spread of the returns from one state estimates what no
  // predictor can remove (EvaluationCurves::floor). The first rollout is the
  // sample; the others count for the floor only.
  std::uint32_t repeats = 2;
  // Threads for the rollouts of one state (each with its own replica of the
  // robot); the results do not depend on it.
  std::size_t threads = 1;
  // Every sample as CSV (demon,step,prediction,return,length,converged); "": none.
  std::string csv = {};
  // Keep every sample in memory too (samples()): for Python, which hands
  // them over as arrays. Grows with the run.
  bool keep_samples = false;
};

// One demon at one evaluated state.
struct EvaluationSample {
  std::uint64_t step = 0;    // t of S_t
  std::size_t demon = 0;     // the engine's index
  double prediction = 0.0;   // the demon's value at S_t (NaN when frozen)
  double ret = 0.0;          // G_t from the rollout
  std::uint32_t length = 0;  // rollout steps until it converged or terminated
  bool converged = true;     // false: cut at the horizon (not counted)
};

// The samples gathered per window of steps, per demon, bounded in memory as
// GroupErrors is (adjacent windows merged past kMaxWindows).
struct EvaluationCurves {
  static constexpr std::size_t kMaxWindows = 400;
  std::size_t n_demons = 0;
  std::vector<std::uint64_t> window_end;  // (W) the last step of each window
  // (W x n_demons), flattened window-major: counted samples, and their sums
  // of (v - G)^2, G, G^2.
  std::vector<double> n, sse, sum_ret, sum_ret2;
  // Per demon over the whole run: counted samples and sums of G and G^2 (the
  // fixed normaliser is the deviation of G), and the samples not counted.
  std::vector<double> total_n, total_ret, total_ret2;
  std::vector<std::uint64_t> cut;  // (n_demons) rollouts cut at the horizon
  // Per demon: pairs of repeated rollouts from one state and the sum of
  // (G - G')^2 / 2 over them, an unbiased estimate of Var(G | S_t): the error
  // a perfect predictor of the state's expected return would still have.
  std::vector<double> floor_n, floor_sum;
  // The standard deviation of demon k's evaluation returns (NaN below 2
  // samples or constant returns).
  double normaliser(std::size_t k) const;
  // The NRMSE a perfect predictor would have against these returns:
  // sqrt(floor_sum / floor_n) / normaliser(k); 0 for a deterministic target
  // policy (no repeats: the simulator and the snapshot fix the return), NaN
  // without a normaliser.
  double floor(std::size_t k) const;
  // Demon k's RMSE over every counted sample of the run, and that over
  // normaliser(k) (NaN without a sample or a normaliser).
  double rmse(std::size_t k) const;
  double nrmse(std::size_t k) const;
  // Its NRMSE over the windows that end in the last 10 % of the run (and the
  // last window), as GroupErrors::final_nrmse does with counted returns.
  double final_nrmse(std::size_t k) const;
};

class RolloutEvaluator final : public StateHook {
 public:
  // InvalidArgument when the robot's sensors or actions do not hold the
  // horde's (naming the first missing), or an option is out of range.
  static Result<std::unique_ptr<RolloutEvaluator>> create(const Horde& horde, Robot& robot,
                                                          EvaluationOptions options);
  ~RolloutEvaluator() override;

  // StateHook: evaluates S_t when t is due, and puts the robot back.
  Status at_state(const Horde& horde, std::uint64_t t) override;
  // Flushes the CSV.
  Status finish();

  const EvaluationOptions& options() const;
  const EvaluationCurves& curves() const;
  // Why demon k is not evaluated by rollout ("" when it is): its policy's
  // rollouts all cut at the horizon, or it was frozen throughout.
  std::string reason(std::size_t k) const;
  // A control demon's greedy score: the mean return of its greedy rollouts
  // over the last 10 % of the run's evaluation states (NaN for other demons
  // or none).
  double greedy_score(std::size_t k) const;
  // Every sample, in the order taken, when options().keep_samples.
  const std::vector<EvaluationSample>& samples() const;
  // Demon k's NRMSE over every counted sample of the run: the RMSE of its
  // value against the rollout returns over normaliser(k) (NaN without one).
  double nrmse(std::size_t k) const;
  // The distinct rollout policies, in words ("wander", "greedy in max_ir0").
  std::vector<std::string> policies() const;

  std::uint64_t states() const;         // evaluation states rolled out from
  std::uint64_t skipped() const;        // states skipped for the budget
  std::uint64_t rollout_steps() const;  // robot steps spent in rollouts
  double seconds() const;               // wall time spent evaluating

 private:
  struct Impl;
  explicit RolloutEvaluator(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

// The evaluator of a run on `stream`, or nullptr (not an error) when the
// stream has no simulator (a log, a live robot) or options.every is 0.
Result<std::unique_ptr<RolloutEvaluator>> evaluation_for(const Horde& horde, Stream& stream,
                                                         const EvaluationOptions& options);

}  // namespace horde

#endif  // HORDE_RUN_EVALUATION_H_
