// The Collision case study (Rafiee 2018, chapter 8; Rafiee et al. 2019,
// section 5): a Kobuki wanders its pen and predicts "if I go forward, how
// close am I to bumping into something?" from 50 random camera pixels, and
// the ten off-policy prediction learners are compared by the thesis'
// excursion method (section 8.4).
//
// The question and the features are the shipped horde file
// examples/experiments/thesis_collision.toml; the grids are the sweep files
// examples/sweeps/thesis-collision.toml (the reduced default) and
// thesis-collision-full.toml (the paper's grid). docs/experiments/
// thesis-collision.md says what we do, what the thesis did and found, and
// where they differ.
//
// data.cc simulates a run of data (the three phases of figure 8.2); learn.cc
// learns one sweep cell from it and measures the MSRE; study.cc arranges the
// sweep's cells as the thesis' figures need them; report.cc runs the
// experiment and writes its report.
#ifndef HORDE_SRC_EXPERIMENTS_COLLISION_COLLISION_H_
#define HORDE_SRC_EXPERIMENTS_COLLISION_COLLISION_H_

#include <array>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <map>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "horde/experiments/experiment.h"
#include "horde/experiments/sweep.h"
#include "horde/features/sparse_vector.h"
#include "horde/util/status.h"

namespace horde::experiments::collision {

// ---- the method's constants (thesis section 8.4) ----------------------------

inline constexpr std::string_view kHordeFile = "thesis_collision.toml";
inline constexpr std::string_view kSweepFile = "thesis-collision.toml";
inline constexpr std::string_view kName = "thesis-collision";
// "The probability of starting an excursion at each time step of the
// learning-data collection phase was 0.01 and the target policy was followed
// for 100 time steps at the excursion phase."
inline constexpr double kExcursionProbability = 0.01;
inline constexpr int kExcursionSteps = 100;
// "the behavior policy was followed for a random number of time steps coming
// from the uniform distribution U(100, 200)."
inline constexpr int kRecoveryMin = 100;
inline constexpr int kRecoveryMax = 200;
// "Each run contained 150 excursions." Quick mode: 10, so that two runs of
// data cost a few seconds (the camera is most of it).
inline constexpr std::size_t kExcursions = 150;
inline constexpr std::size_t kQuickExcursions = 10;
// Ours, not the thesis': pushing forward into a wall keeps the bumper
// pressed, and with only 10 % left turns the simulated Kobuki spends 97 % of
// its time against a wall. After a bump the robot turns left in place for
// U(25, 50) steps (90 to 180 degrees), as a bump-and-turn reflex; those steps
// are not behaviour-policy steps and are never learned from (the learning
// stream ends at the bump, where gamma = 0, and restarts after the turn).
inline constexpr int kReflexMin = 25;
inline constexpr int kReflexMax = 50;
// The cheapest camera that keeps the thesis' idea: 50 random pixels of an
// image (300 here, 307,200 on the Orbbec). The image is ray cast every step,
// so its size sets the cost of the whole simulation (docs: 2,030 steps/s at
// 20 x 15 against 834 at 40 x 30).
inline constexpr std::string_view kCamera = "20x15";
inline constexpr int kCameraWidth = 20;
inline constexpr int kCameraHeight = 15;
// A cell whose MSRE passes this has diverged: its later rows are +inf and it
// stops learning (returns are in [0, 1], so a sane MSRE is below 1).
inline constexpr double kDivergedMsre = 1e10;
inline constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// ---- small pure pieces (data.cc) ----------------------------------------------

// The return of an excursion's start state S_t from what followed it:
// signal[k] = C_{t+k+1} + (1 - gamma_{t+k+1}) Z_{t+k+1} and gamma[k] =
// gamma_{t+k+1}, so G_t = sum_k (prod_{j<k} gamma[j]) signal[k]: the thesis'
// return (section 8.4) truncated at the excursion's end.
double excursion_return(std::span<const double> signal, std::span<const double> gamma);

// n distinct pixels (row, column) of a width x height image, chosen at random
// from `seed` by a partial Fisher-Yates shuffle, sorted row-major. This is how
// the horde file's 50 pixels were drawn (seed 2018, the thesis' year).
std::vector<std::pair<int, int>> random_pixels(std::uint64_t seed, int width, int height,
                                               std::size_t n);

// ---- one run of data (thesis figure 8.2; data.cc) -----------------------------

// Everything the cells of one run share: the concatenated learning streams,
// the evaluation samples, and what the phases looked like.
struct RunData final : SweepRunData {
  std::size_t n_features = 0;
  std::size_t eval_every = 0;     // learning steps between evaluation points
  double lambda = 0.0;            // the horde file's lambda
  bool double_precision = false;  // the horde file's [engine] precision
  double psi0 = 1.0;              // ABTD's psi0 and psi_max (docs/learners.md)
  double psi_max = 1.0;
  std::vector<double> b, pi;  // (actions)
  // The recorded states: x of state k is indices[offsets[k] .. offsets[k + 1]).
  std::vector<FeatureIndex> indices;
  std::vector<std::size_t> offsets = {0};  // (states + 1)
  // A learning transition from `state` to state + 1.
  struct Step {
    std::uint32_t state = 0;
    std::uint32_t action = 0;
    bool first = false;  // the first of a stream: gamma_t = 0 resets the traces
    double cumulant = 0.0;
    double terminal = 0.0;
    double gamma_tp1 = 0.0;
  };
  std::vector<Step> steps;
  // An evaluation sample: the excursion's start state and its return.
  struct Sample {
    std::uint32_t state = 0;
    double ret = 0.0;
  };
  std::vector<Sample> samples;
  // Per excursion: the phases' lengths (behaviour steps of learning-data
  // collection, target steps of the excursion, behaviour steps of recovery),
  // the reflex steps and bumps of the whole cycle, and the excursion's first
  // bump (its step, 1-based; 0 when it did not bump).
  struct Cycle {
    std::size_t learning = 0;
    std::size_t excursion = 0;
    std::size_t recovery = 0;
    std::size_t reflex = 0;
    std::size_t bumps = 0;
    std::size_t first_bump = 0;
  };
  std::vector<Cycle> cycles;
  std::size_t simulated_steps = 0;

  SparseView x(std::size_t state) const {
    return SparseView{std::span<const FeatureIndex>(indices.data() + offsets[state],
                                                    offsets[state + 1] - offsets[state]),
                      {}};
  }
  std::size_t states() const { return offsets.size() - 1; }
};

// A run of `excursions` excursions from `seed`.
Result<std::shared_ptr<const RunData>> prepare_data(std::uint64_t seed, std::size_t excursions);
// The task's prepare: one run of the thesis' data (150 excursions; 10 quick).
Result<std::shared_ptr<const SweepRunData>> prepare_run(std::size_t run, std::uint64_t seed,
                                                        bool quick);
// prepare_run's data with another count of excursions (the tests use a few).
Result<std::shared_ptr<const SweepRunData>> prepare_excursions(std::uint64_t seed,
                                                               std::size_t excursions);

// Views for the tests. Per excursion: {learning, excursion, recovery,
// reflex, bumps, first_bump}.
std::vector<std::array<std::size_t, 6>> run_cycles(const SweepRunData& data);
// The evaluation samples' returns.
std::vector<double> sample_returns(const SweepRunData& data);
// The number of features, and the active features of every recorded state.
std::size_t feature_count(const SweepRunData& data);
std::vector<std::vector<FeatureIndex>> recorded_features(const SweepRunData& data);
// The learning transitions recorded.
std::size_t learning_steps(const SweepRunData& data);

// ---- one cell (learn.cc) --------------------------------------------------------

// The learner learns the concatenated learning streams of its run in order,
// and the MSRE over the run's evaluation samples is measured before learning
// and every eval_every steps (thesis section 8.4). The weights' precision is
// the horde file's ([engine] precision).
Result<std::vector<SweepRow>> evaluate_cell(const SweepCell& cell, const SweepRunData& data,
                                            bool quick);

// ---- the sweep's cells, as the figures need them (study.cc) -----------------------

// Quick mode: two runs and a handful of settings, taken from the default
// sweep so that it checks the same files: each learner's first [[learner]]
// entry at its smallest and largest lambda, its two middle step sizes and
// the middle value of every other list.
SweepSpec quick_spec(SweepSpec s);

// One parameter setting over its runs, from the rows its cells returned.
struct Setting {
  std::string learner;
  std::vector<std::pair<std::string, double>> params;
  std::string text;                                // SweepCell::setting()
  std::vector<const std::vector<SweepRow>*> runs;  // in run order
  std::vector<double> per_run;                     // the last row's MSRE of each run
  double asymptotic = kNaN;
  double stderr_ = kNaN;
  bool diverged = false;  // a non-finite MSRE in some run: never the best

  double param(std::string_view name) const;
};

// The settings in the sweep's order, with the thesis' asymptotic measure:
// the MSRE of the last evaluation point (the last ~150 steps; the thesis:
// "the average of the error for the last 100 time steps"), averaged over
// runs, as the sweep runner computes it with tail_fraction.
Result<std::vector<Setting>> collect(const SweepSpec& spec,
                                     const std::map<std::string, std::vector<SweepRow>>& rows);

// Mean and standard error over runs at each evaluation point the runs share.
struct Curve {
  std::vector<double> x, mean, stderr_;
};
Curve mean_curve(const Setting& st);

// Everything the report and the numbers are made of.
struct Study {
  std::vector<std::string> learners;  // in the sweep's order
  std::vector<double> lambdas;        // ascending
  std::vector<Setting> settings;
  double zero_msre = kNaN;  // the MSRE of w = 0 (mean over runs)
  // best[learner][lambda index]: the index of the best setting, or none.
  std::map<std::string, std::vector<std::optional<std::size_t>>> best;

  const Setting* best_at(const std::string& l, std::size_t k) const;
  std::size_t lambda_index(double lambda) const;
};
Study make_study(std::vector<Setting> settings);

// A learner's best asymptotic MSRE at each step size (over its other
// parameters) at lambda index k, and those rows' settings.
std::vector<std::pair<double, const Setting*>> step_sizes(const Study& s, const std::string& l,
                                                          std::size_t k,
                                                          std::string_view fixed_name = {},
                                                          double fixed = kNaN);
// The step sizes at which the learner "converged": not diverged and better
// than predicting 0 everywhere (w = 0).
std::size_t converging(const std::vector<std::pair<double, const Setting*>>& alphas,
                       double zero_msre);
// The values a parameter takes among a learner's settings, ascending.
std::vector<double> values_of(const Study& s, const std::string& l, std::string_view name);
// "td lambda=0" -> the key part of a number's name: "td_lambda0".
std::string key(std::string_view learner, double lambda);
// The numbers the findings rest on.
void set_numbers(const Study& s, ExperimentResult* r);

// ---- the experiment (report.cc) ---------------------------------------------------

Result<ExperimentResult> run_experiment(const ExperimentOptions& options);

}  // namespace horde::experiments::collision

#endif  // HORDE_SRC_EXPERIMENTS_COLLISION_COLLISION_H_
