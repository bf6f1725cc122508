// The time-to-align case study (Rafiee 2018, MSc thesis, chapter 7; Rafiee,
// Ghiassian, White & Sutton 2019, AAMAS, section 6) on the simulated Kobuki.
//
// The question and features are the demon "align" of
// examples/experiments/thesis_time_to_align.toml: turn left or right in place
// until the front IR receiver sees the charging station, cumulant -1 per step,
// a wrap tile coder over the gyro's orientation. The thesis recorded 80
// batches of 1,000 steps of a behaviour that repeats its previous turn with
// probability 0.9, half starting aligned and half roughly opposite, and learned
// offline from 4 runs of 20 batches; it tested each learner's greedy policy on
// the robot after 1,000, 5,000, 10,000 and 20,000 steps from 4 starting
// orientations for 250 steps and reported the return (figure 7.4). Here the
// sweep task "thesis-time-to-align" does one learner setting on one run: the
// run's batches are recorded once (data.cc), each cell learns over them
// (learn.cc) and tests its greedy policy on a fresh simulated Kobuki
// (evaluate.cc). The experiment (experiment.cc, report.cc) runs the thesis'
// selected settings (examples/sweeps/thesis-time-to-align.toml) and adds
// figure 7.2 (the learned action values against orientation), a
// random-behaviour and an optimal-policy baseline.
#ifndef HORDE_SRC_EXPERIMENTS_TIME_TO_ALIGN_TIME_TO_ALIGN_H_
#define HORDE_SRC_EXPERIMENTS_TIME_TO_ALIGN_TIME_TO_ALIGN_H_

#include <array>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "experiments/robot_question.h"
#include "horde/experiments/sweep.h"
#include "horde/features/feature_set.h"
#include "horde/features/sparse_vector.h"
#include "horde/features/state_action_features.h"
#include "horde/learners/control_learner.h"
#include "horde/questions/horde_spec.h"
#include "horde/robots/robot.h"
#include "horde/util/random.h"
#include "horde/util/status.h"

namespace horde::experiments::time_to_align {

inline constexpr std::string_view kName = "thesis-time-to-align";
inline constexpr std::string_view kHordeFile = "thesis_time_to_align.toml";
inline constexpr std::string_view kSweepFile = "thesis-time-to-align.toml";
inline constexpr std::string_view kDemon = "align";
inline constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// The protocol: the thesis' numbers that are not part of the question.
// "The behavior policy selected between turning left and right randomly at
// each time step with a 90 percent bias toward repeating the previous action"
// (7.3); with no previous action (a batch's first step) both are equally likely.
inline constexpr double kRepeat = 0.9;
inline constexpr std::size_t kBatchSteps = 1000;   // "80 batches of data each of size 1000" (7.3)
inline constexpr std::size_t kBatchesPerRun = 20;  // "20 batches of data for each run" (7.3)
// Quick mode: 8,000 steps per run, by which Q-learning and Greedy-ABQ have
// learned in most runs (they need 5,000 to 10,000 steps).
inline constexpr std::size_t kQuickBatches = 8;
// "the evaluation points were 1000, 5000, 10000, 20000 times steps"; "The
// length of the tests were 250 time steps" (7.4).
inline constexpr std::array<std::size_t, 4> kEvaluationPoints = {1000, 5000, 10000, 20000};
inline constexpr std::size_t kTestSteps = 250;
// The four starting orientations of the tests, degrees from facing the
// station (counter-clockwise positive). Figure 7.3 shows them only as a
// picture; these four, two on each side, give an optimal policy about the
// -30 the thesis quotes (7.4): about 21 steps from +-90 and 38 from +-150.
inline constexpr std::array<double, 4> kStartHeadings = {90.0, 150.0, -150.0, -90.0};
// Where a batch starts: "For half of the batches, the Kobuki started from the
// orientation at which it was aligned with the charging station and for the
// other half, it started from roughly the opposite orientation" (7.3). The
// robot was put back by hand, so each start is jittered (uniform, degrees).
inline constexpr double kAlignedJitter = 5.0;
inline constexpr double kOppositeJitter = 20.0;
// Episodes of the random-behaviour baseline per starting orientation.
inline constexpr std::size_t kRandomRepeats = 25;
inline constexpr std::size_t kQuickRandomRepeats = 3;
// Figure 7.2's orientations: a grid over the circle.
inline constexpr std::size_t kCurvePoints = 101;

// ---- Seeds, the behaviour and the return (data.cc) -------------------------

// The seed of stream `stream` of `seed` (batches, tests, baselines).
std::uint64_t mix_seed(std::uint64_t seed, std::uint64_t stream);

// b(a | previous action): kRepeat for repeating, 1 - kRepeat for switching
// between the two turns; uniform with no previous action (previous < 0).
double behaviour_probability(int previous, std::size_t action, std::size_t n_actions = 2);
// Draws the behaviour's next action; probs (one per action) is scratch.
std::size_t behaviour_action(int previous, std::span<double> probs, Random& rng);

// The return of a test, accumulated forward:
// G_0 = C_1 + (1 - gamma_1) Z_1 + gamma_1 (C_2 + ...). With the question's
// cumulant -1 and continuation 0 once aligned it is the number of steps to
// alignment, negated; the test stops once the product of the gammas is 0.
struct ForwardReturn {
  double g = 0.0;
  double discount = 1.0;
  void add(double c_tp1, double z_tp1, double gamma_tp1) {
    g += discount * (c_tp1 + (1.0 - gamma_tp1) * z_tp1);
    discount *= gamma_tp1;
  }
  bool open() const { return discount != 0.0; }
};
double trajectory_return(std::span<const double> cumulants, std::span<const double> gammas);

std::vector<double> test_start_headings();

// ---- The question, evaluated on the robot's readings (data.cc) -------------

// The shipped horde file, parsed once.
const Result<HordeSpec>& align_spec();

// The demon "align" of the horde file on one robot: its question at S_t
// (RobotQuestion: the engine's signals, C, Z, gamma and lambda), x(s) from
// the demon's feature set and phi(s, a) stacked as the engine stacks it
// (StateActionFeatures).
class AlignQuestion {
 public:
  // `features`: the feature set to compute x(s) with (a recording's, whose
  // IHT has seen its tiles), or none for a fresh one. robot may be null when
  // only features of given signals are needed (compute_at).
  static Result<std::unique_ptr<AlignQuestion>> create(const HordeSpec& spec,
                                                       const RobotInfo* robot,
                                                       const FeatureSet* features);

  // Reads S_t from the robot's readings (info().sensors order) and computes
  // everything at it. InvalidArgument when the state is missing or the
  // question is not finite there. REQUIRES: made with a robot.
  Status observe(std::span<const double> readings);
  // Computes x(s) and phi(s, a) from given signal values (figure 7.2).
  void compute_at(std::span<const double> signals);

  std::span<const SparseView> phi() const { return phi_->phis(); }
  double cumulant() const { return question_->cumulant(); }
  double gamma() const { return question_->gamma(); }
  double terminal() const { return question_->terminal(); }
  double lambda() const { return question_->lambda(); }
  double signal(std::size_t i) const { return question_->signals()[i]; }
  std::size_t n_signals() const { return n_signals_; }
  std::size_t n_actions() const { return phi_->n_actions(); }
  std::size_t n_features() const { return phi_->size(); }
  // The robot's index of the question's action a.
  std::size_t robot_action(std::size_t a) const { return robot_action_[a]; }
  const FeatureSet& features() const { return *features_; }

 private:
  AlignQuestion() = default;

  std::size_t n_signals_ = 0;
  std::unique_ptr<RobotQuestion> question_;  // null without a robot
  std::optional<FeatureSet> features_;
  SparseVector x_;
  std::optional<StateActionFeatures> phi_;
  std::vector<std::size_t> robot_action_;
};

// ---- The recording (data.cc) --------------------------------------------------

// phi(S_t, a) of every recorded state and action, in flat arrays.
class PhiTable {
 public:
  explicit PhiTable(std::size_t n_actions) : n_actions_(n_actions) { begin_.push_back(0); }
  void add(std::span<const SparseView> phi);
  std::size_t states() const { return (begin_.size() - 1) / n_actions_; }
  // phi(S_t, a) for every a into out (n_actions views).
  void views(std::size_t t, std::span<SparseView> out) const;

 private:
  std::size_t n_actions_;
  std::vector<FeatureIndex> indices_;
  std::vector<double> values_;  // empty while every phi is binary
  std::vector<std::size_t> begin_;
};

// One batch: S_0 .. S_n of the behaviour from one start.
struct Batch {
  bool aligned_start = false;
  double start_heading = 0.0;  // degrees
  PhiTable phi;
  std::vector<double> cumulant, gamma, terminal, lambda;  // (n + 1): at S_t
  std::vector<std::size_t> action;                        // (n): A_t
  std::vector<double> b;                                  // (n): b(A_t|S_t)
  std::size_t aligned_states = 0;                         // states with gamma = 0
  explicit Batch(std::size_t n_actions) : phi(n_actions) {}
};

// One run's recording, shared by every cell of the run.
struct RunData final : SweepRunData {
  std::uint64_t seed = 0;
  std::vector<Batch> batches;
  std::optional<FeatureSet> features;  // as the recording left it (its IHT)
  double min_b = 1.0;                  // the smallest b(A_t|S_t) recorded
  std::size_t steps() const {
    std::size_t n = 0;
    for (const Batch& b : batches) n += b.action.size();
    return n;
  }
};

RobotOptions kobuki_options(std::uint64_t seed);
// Puts the robot at `heading` (degrees) and reads S_0.
Status start_at(Robot& robot, double heading, std::uint64_t seed, AlignQuestion& q,
                std::vector<double>& readings);
// Takes the question's action a and reads S_t+1.
Status step(Robot& robot, std::size_t a, AlignQuestion& q, std::vector<double>& readings);

// A run's batches: half start aligned, half roughly opposite, alternating,
// the first one's kind set by the run's seed; each batch has its own robot
// seed (gyro bias, slide direction, noise).
Result<std::shared_ptr<const SweepRunData>> prepare(std::uint64_t seed, bool quick);

// The horde file's orientation at a gyro heading (rad).
Result<double> orientation_of_heading(double heading);
// phi(s, a) of the demon's feature set at an orientation, one index list per
// action, from a fresh feature set; and the length of phi.
Result<std::pair<std::vector<std::vector<FeatureIndex>>, std::size_t>> phi_of_orientation(
    std::span<const double> orientations);

// ---- Learning (learn.cc) -------------------------------------------------------

// The action values of figure 7.2 at the end of learning.
struct ActionValueCurve {
  std::vector<double> orientation;     // (kCurvePoints)
  std::vector<std::vector<double>> q;  // (n_actions x kCurvePoints)
};

// The evaluation points within `steps` recorded steps: the thesis' four, or
// only the last step in quick mode.
std::vector<std::size_t> evaluation_points(std::size_t steps, bool quick);

// One cell: learns over the run's batches, testing the greedy policy at
// each evaluation point (rows of {return, return from each start}), and
// with `curve` the action values of figure 7.2 at the end.
Result<std::vector<SweepRow>> learn_and_test(const SweepCell& cell, const RunData& data, bool quick,
                                             ActionValueCurve* curve);

// "return", "return_from_90", "return_from_m150", ...: the task's metrics.
std::vector<std::string> metric_names();

// ---- Evaluation (evaluate.cc) -------------------------------------------------

// The seed of the test from start `start` at evaluation point `point`.
std::uint64_t test_seed(std::uint64_t run_seed, std::size_t point, std::size_t start);

// One test: the greedy policy of `learner` on the robot from `heading` for up
// to kTestSteps steps, learning off. NaN when the action values are not
// finite (the learner diverged).
Result<double> greedy_return(Robot& robot, AlignQuestion& q, const ControlLearner<double>& learner,
                             double heading, std::uint64_t seed);

// The returns from start `start` (an index into kStartHeadings) of the
// thesis' optimal policy ("when the orientation of the robot is in range
// [0, 1], it should turn right ... and turn left otherwise", 7.4), or of the
// behaviour (random = true), `repeats` episodes of up to kTestSteps steps.
Result<std::vector<double>> baseline_returns_from(bool random, std::size_t start,
                                                  std::uint64_t seed, std::size_t repeats);
// The same from every start, start-major.
Result<std::vector<double>> baseline_returns(bool random, std::uint64_t seed, std::size_t repeats);

}  // namespace horde::experiments::time_to_align

#endif  // HORDE_SRC_EXPERIMENTS_TIME_TO_ALIGN_TIME_TO_ALIGN_H_
