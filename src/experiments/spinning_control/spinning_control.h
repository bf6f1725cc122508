// horde-spinning-control: eight control demons learn off-policy, in parallel,
// to maximise one sensor each while the Critterbot spins at random (Sutton et
// al. 2011, section 5.2, figures 4 and 5; the Horde slides, "Learning
// off-policy control").
//
// The question and the answer are examples/hordes/spinning_control.toml: the
// actions rotate right / rotate left / stop, eight Greedy-GQ(lambda) control
// demons (gamma 0.98, lambda 0.4, alpha_theta 0.1, alpha_w 0.001) over four
// joint tilings of the magnetometer, ir0 and wheel0's velocity, the previous
// action and a bias: 6,148 features. The behaviour (which depends on the
// previous action, so it lives here, not in the file) picks one of the three
// actions at random with a 50% bias toward repeating the previous one.
//
// Evaluation as the paper: at regular points the learned weights are copied
// and each demon's greedy policy is run with learning off for 250 steps, ten
// times from each of three start angles; the mean (normalised) cumulant over
// those steps is the demon's score (figure 5). Then one demon at a time is
// learned on-policy, behaving epsilon-greedily in its own values, to count the
// steps it takes to become as competent (the paper: about 25,000 each).
// The greedy policies are rebuilt from the demons' weights and a mirror of
// the engine's feature set (action_values.h).
//
// question.cc: the question and the plan; learn.cc: the learning runs;
// evaluate.cc: the evaluation runs; report.cc: the experiment and its report.
#ifndef HORDE_SRC_EXPERIMENTS_SPINNING_CONTROL_SPINNING_CONTROL_H_
#define HORDE_SRC_EXPERIMENTS_SPINNING_CONTROL_SPINNING_CONTROL_H_

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "experiments/common.h"
#include "horde/experiments/experiment.h"
#include "horde/features/feature_set.h"
#include "horde/questions/horde_spec.h"
#include "horde/robots/robot.h"
#include "horde/util/status.h"

namespace horde::experiments::spinning_control {

inline constexpr std::string_view kName = "horde-spinning-control";

// Where the robot spins: 0.4 m from the east wall, so the IR sensors see it
// (at the pen's centre every IR reads ~0: the walls are 1 m away), 1.2 m from
// the charging station's beacon and 1.7 m from the lamp, so the beacon and
// the thermal sensor each have a best heading too (docs/robots/critterbot.md).
inline constexpr double kStartX = 0.85;
inline constexpr double kStartY = -0.1;

// ---- the question and the plan (question.cc) --------------------------------------

// The paper's behaviour: "randomly select one of the three actions, with a
// bias (50% probability) toward repeating the action taken on the previous
// time step" (section 5.2). With probability `repeat` the previous action,
// else one of the n uniformly: b(prev) = repeat + (1 - repeat) / n, every
// other action (1 - repeat) / n; uniform before the first action
// (previous < 0).
void biased_random_probabilities(int previous, double repeat, std::span<double> probs);

// The first evaluation point whose score reaches `target`, or NaN when none
// does: the steps a learner needed to become that competent.
double steps_to_reach(std::span<const double> steps, std::span<const double> scores, double target);

// A sensor's reading scaled by its physical range (docs/robots/critterbot.md)
// to about [0, 1], the paper's "approximately normalized" reward.
double normalise(std::string_view sensor, double reading);

// The question the experiment asks, from the file's. Two readings of the
// paper that the file cannot carry as written (its test pins the paper's
// literal numbers):
//  - rewards: each cumulant, a raw sensor in the file, becomes
//    (reading - lo) / (hi - lo), the paper's "approximately normalized to a 0
//    to 1 range". It matters: the thermal sensor's 22 degC floor swamps its
//    1 degC of signal in the values, and its demon learns nothing raw.
//  - step sizes: alpha_theta = 0.1 and alpha_w = 0.001 are taken per active
//    feature, i.e. divided by ||phi||_1 = 6 (4 tilings, the previous action and
//    the bias), the usual convention of the Horde code base. Used literally
//    per feature (an effective step of 0.6, times rho up to 6) the off-policy
//    curves swing between near-optimal and random from one evaluation to the
//    next (docs/experiments/horde-spinning-control.md).
Result<HordeSpec> spinning_question(HordeSpec spec);

// What the experiment measures and how often (the paper's numbers; quick mode
// shrinks them).
struct Plan {
  std::uint64_t offpolicy_steps = 100'000;  // "for 100,000 time steps"
  std::uint64_t offpolicy_every = 10'000;   // "occasionally interrupted learning"
  std::uint64_t onpolicy_steps = 50'000;    // twice the paper's ~25,000
  std::uint64_t onpolicy_every = 2'500;
  double onpolicy_epsilon = 0.1;                  // the paper does not say; see the report
  std::vector<std::size_t> onpolicy_demons = {};  // empty: every demon
  std::size_t eval_steps = 250;                   // "for 250 time steps"
  std::size_t repetitions = 10;                   // "ten times from each of three ..."
  std::vector<double> start_headings = {0.0, 120.0, 240.0};  // "... starting positions (angles)"
  std::size_t oracle_headings = 36;  // the upper bound's stationary headings
  std::size_t trace_steps = 100;     // figure 4's motions
  double repeat = 0.5;               // "a bias (50% probability) toward repeating"
  double competence = 0.9;           // the fraction of the off-policy gain to reach
};
Plan make_plan(bool quick);

// The spec and how the robot's readings reach it.
struct Setup : SensorWiring {
  HordeSpec spec;
  RobotOptions robot;
  std::vector<std::size_t> cumulant_sensor;  // (demons) robot sensor of the demon's cumulant
  std::vector<std::string> cumulant_name;    // (demons) that sensor's name
  std::size_t feature_set = 0;
  std::size_t mag_x = kNone, mag_y = kNone;  // robot sensors, for the headings of figure 4
  double file_alpha = 0, file_alpha_h = 0;   // the file's step sizes, before spinning_question()
};
Result<Setup> make_setup(std::uint64_t seed);

// ---- the learning runs (learn.cc) --------------------------------------------------

// A copy of learning at one moment: the step, the mirror feature set (its IHT)
// and the weights of the demons that were learning.
struct Snapshot {
  std::uint64_t step;
  FeatureSet features;
  std::vector<std::vector<double>> w;
  std::size_t frozen = 0;  // demons the engine had frozen for divergence
};

// One learning run of `steps` steps of `spec` on a robot seeded `seed`
// (RobotStream, Runner), copied every `every` steps and at the end. With no [behaviour] in the spec
// the robot follows the paper's biased random behaviour, else the spec's own
// (an epsilon-greedy policy of the demon learning on-policy).
Result<std::vector<Snapshot>> learn(const Setup& s, const HordeSpec& spec, const Plan& plan,
                                    std::uint64_t steps, std::uint64_t every, std::uint64_t seed);

// The spec that learns demon k alone, on-policy: its behaviour is the
// epsilon-greedy policy of the demon's own values.
Result<HordeSpec> onpolicy_spec(const HordeSpec& spec, std::size_t k, double epsilon);

// ---- the evaluation runs (evaluate.cc) --------------------------------------------

// One evaluation of one demon at one snapshot: what the learning curves plot.
struct CurvePoint {
  std::string phase;  // "off-policy" or "on-policy"
  std::size_t demon = 0;
  std::uint64_t step = 0;
  std::vector<double> scores;  // (headings x repetitions) mean normalised cumulant
};

struct Results {
  std::vector<CurvePoint> curves;
  std::vector<std::vector<double>> random;  // (runs) x (demons)
  std::vector<std::vector<double>> oracle;  // (policies) x (demons)
  std::vector<std::string> oracle_label;
  std::vector<std::vector<double>> traces;  // (demons) headings of the final policy
};

// Every evaluation run, in parallel: the snapshots of every learning run, the
// behaviour's own runs, the upper bound's constant-action runs and figure 4's
// traces.
Status evaluate(const Setup& s, const Plan& plan, const std::vector<Snapshot>& offpolicy,
                const std::vector<std::vector<Snapshot>>& onpolicy,
                const ExperimentOptions& options, Results* out);

// ---- the experiment (report.cc) ----------------------------------------------------

// The experiment (run_horde_spinning_control, experiments.h).
Result<ExperimentResult> run_experiment(const ExperimentOptions& options);

}  // namespace horde::experiments::spinning_control

#endif  // HORDE_SRC_EXPERIMENTS_SPINNING_CONTROL_SPINNING_CONTROL_H_
