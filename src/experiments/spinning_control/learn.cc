// horde-spinning-control: the learning runs, the off-policy horde's and each
// on-policy demon's, copied at regular points for the evaluation.
#include <memory>
#include <utility>

#include "experiments/spinning_control/spinning_control.h"
#include "horde/engine/horde.h"
#include "horde/run/runner.h"
#include "horde/streams/robot_stream.h"
#include "horde/util/random.h"

namespace horde::experiments::spinning_control {

namespace {

// The behaviour of a learning run: the paper's biased random behaviour, or
// (when the spec has a [behaviour]) the engine's own, an epsilon-greedy
// policy of the demon learning on-policy.
class SpinBehaviour final : public Behaviour {
 public:
  SpinBehaviour(const HordeSpec& spec, double repeat, std::uint64_t seed)
      : own_(spec.behaviour != kNone), repeat_(repeat), rng_(seed), probs_(spec.actions.size()) {}
  ActionChoice choose(const Horde& horde, std::uint64_t /*t*/) override {
    if (own_)
      horde.behaviour(probs_);
    else
      biased_random_probabilities(previous_, repeat_, probs_);
    const std::size_t a = rng_.pick(probs_);
    previous_ = static_cast<int>(a);
    return {.action = a, .b = probs_[a]};
  }

 private:
  bool own_;
  double repeat_;
  Random rng_;
  std::vector<double> probs_;
  int previous_ = kNoAction;
};

// Feeds the mirror feature set every observation with the previous action,
// as the engine's feature set sees them, and copies learning at S_0,
// S_every, ... and S_last.
class SnapshotObserver final : public RunObserver {
 public:
  SnapshotObserver(const Setup& s, const HordeSpec& spec, FeatureSet mirror, std::uint64_t every,
                   std::uint64_t last, std::vector<Snapshot>* out)
      : s_(s),
        mirror_(std::move(mirror)),
        x_(mirror_.make_vector()),
        signals_(spec.signals.size()),
        every_(every),
        last_(last),
        out_(out) {}
  Status on_step(const RunStep& step) override {
    s_.signals_of(step.observation, signals_);
    mirror_.compute(signals_, previous_, &x_);  // the IHT sees what the engine's sees
    previous_ = static_cast<int>(step.action);
    if (step.t > last_ || (step.t % every_ != 0 && step.t != last_)) return Status::Ok();
    Snapshot snap{step.t, mirror_, {}};
    for (std::size_t k = 0; k < step.horde->n_demons(); ++k) {
      snap.w.push_back(step.horde->weights(k));
      if (step.horde->frozen(k)) ++snap.frozen;
    }
    out_->push_back(std::move(snap));
    return Status::Ok();
  }

 private:
  const Setup& s_;
  FeatureSet mirror_;
  SparseVector x_;
  std::vector<double> signals_;
  std::uint64_t every_, last_;
  std::vector<Snapshot>* out_;
  int previous_ = kNoAction;
};

}  // namespace

Result<std::vector<Snapshot>> learn(const Setup& s, const HordeSpec& spec, const Plan& plan,
                                    std::uint64_t steps, std::uint64_t every, std::uint64_t seed) {
  Result<std::unique_ptr<Horde>> made = Horde::create(spec);
  if (!made.ok()) return made.status();
  RobotOptions ro = s.robot;
  ro.seed = seed;
  Result<std::unique_ptr<Robot>> robot = make_robot("critterbot", ro);
  if (!robot.ok()) return robot.status();
  Result<FeatureSet> mirror = FeatureSet::create(spec.feature_sets[s.feature_set].config);
  if (!mirror.ok()) return mirror.status();
  std::vector<Snapshot> snapshots;
  SpinBehaviour behaviour(spec, plan.repeat, derive_seed(seed, {1}));
  SnapshotObserver observer(s, spec, std::move(mirror).value(), every, steps, &snapshots);
  // S_0 .. S_steps: the last observation is copied, and the action taken
  // there is never learned from.
  Result<std::unique_ptr<Runner>> runner =
      Runner::create(*made.value(), {.steps = steps + 1, .behaviour = &behaviour});
  if (!runner.ok()) return runner.status();
  runner.value()->add_observer(&observer);
  RobotStream stream(std::move(robot).value(), {.seed = seed});
  if (Result<RunSummary> run = runner.value()->run(stream); !run.ok()) return run.status();
  return snapshots;
}

Result<HordeSpec> onpolicy_spec(const HordeSpec& spec, std::size_t k, double epsilon) {
  HordeSpec one = spec;
  one.demons = {spec.demons[k]};
  PolicySpec behave;
  behave.name = "explore_" + spec.demons[k].name;
  behave.kind = PolicySpec::Kind::kEpsilonGreedy;
  behave.demon = 0;
  behave.epsilon = epsilon;
  one.policies = {behave};
  one.behaviour = 0;
  if (Status st = fill_dependencies(&one); !st.ok()) return st;
  if (Status st = validate(one); !st.ok()) return st;
  return one;
}

}  // namespace horde::experiments::spinning_control
