// lego-light-seeker: the whole of the paper "Reinforcement Learning in a
// Noisy Environment: Light-seeking Robot", on the simulated Lego robot
// (docs/robots/lego.md).
//
// A robot with one forward light sensor reads the light straight ahead and
// about 15 degrees to each side after each of its five 450 ms actions; the
// reading straight ahead is the reward, and a reading of 80 is the goal.
// Its action values are linear in the three readings (a 5 x 3 weight
// matrix, no bias), learned by the Widrow-Hoff rule with the Q-learning
// target (eqs. 2-6) at alpha = 0.0001, with epsilon-greedy actions. The
// paper's results: Table 1's hand-coded weights (19.3 steps per episode;
// 20.8 and 31.1 with epsilon 0.1 and 0.2), Figure 2 (the sensor's noise),
// Table 2 and Figure 3 (epsilon 0.1 / 0.2 x small random / optimistic
// initial weights) and Table 3 and Figure 4 (discount 0, 0.2, 0.5).
//
// The learner is the project's Q-learning control learner
// (make_control_learner, "q") over phi(s, a) = the readings in block a of a
// 15-vector, built from the shipped horde file's feature set; not the Horde
// engine, because the paper's agents start from given initial weights.
// agent.cc holds the agent, runs.cc the paper's agents and their runs,
// report.cc the experiment and its report.
#ifndef HORDE_SRC_EXPERIMENTS_LEGO_LEGO_H_
#define HORDE_SRC_EXPERIMENTS_LEGO_LEGO_H_

#include <array>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "horde/experiments/experiment.h"
#include "horde/features/feature_set.h"
#include "horde/features/state_action_features.h"
#include "horde/learners/control_learner.h"
#include "horde/questions/horde_spec.h"
#include "horde/robots/robot.h"
#include "horde/util/status.h"

namespace horde::experiments::lego {

inline constexpr std::string_view kName = "lego-light-seeker";
inline constexpr std::string_view kHordeFile = "lego_light_seeker.toml";
inline constexpr std::size_t kActions = 5;
inline constexpr std::size_t kReadings = 3;  // Table 1's columns: Left, Middle, Right
inline constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// ---- the agent (agent.cc) ------------------------------------------------------

// What the shipped horde file says about the agent.
struct Question {
  HordeSpec spec;
  std::size_t demon_index = 0;
  const DemonSpec& demon() const { return spec.demons[demon_index]; }
  double epsilon = 0.0;                           // the behaviour's epsilon (the base agent's)
  double gamma = 0.0;                             // the demon's constant gamma (the base agent's)
  std::array<std::size_t, kReadings> readings{};  // Left, Middle, Right: signal indices
  std::size_t at_goal = 0, manual_reset = 0;      // signal indices
};
// Reads the horde file and checks it against the robot's sensors.
Result<Question> read_question(const RobotInfo& robot);

// The paper's agent: q(s, a) = w . phi(s, a), where phi(s, a) holds the
// horde file's features x(s) (the three readings) in block a and zeros
// elsewhere, learned by the project's control learner (Q-learning: the
// Widrow-Hoff rule with target r + gamma max_a q(s', a)).
class LinearAgent {
 public:
  static Result<LinearAgent> create(const Question& q);

  std::size_t n_weights() const { return learner_->n_features(); }
  // The weights, action-major: w[a * n_state + j] multiplies reading j in
  // phi(s, a).
  std::vector<double> weights() const;
  void set_weights(std::span<const double> w);

  // phi(s, a) for every a, from the values of the horde file's signals, in
  // slot 0 or 1, so that phi(S_t, .) and phi(S_t+1, .) are held side by side.
  // Valid until the slot is computed again.
  std::span<const SparseView> features(std::span<const double> signals, std::size_t slot);

  std::size_t greedy(std::span<const SparseView> phi) const { return learner_->greedy_action(phi); }

  // One Widrow-Hoff step (eq. 4) with the Q-learning target (eq. 6):
  //   delta_t = r_{t+1} + gamma_{t+1} max_a w.phi(S_{t+1}, a) - w.phi(S_t, A_t)
  //   w      += alpha delta_t phi(S_t, A_t)
  void learn(std::span<const SparseView> phi_t, std::size_t a_t, double r_tp1,
             std::span<const SparseView> phi_tp1, double gamma_tp1);

 private:
  LinearAgent(FeatureSet fs, std::array<std::optional<StateActionFeatures>, 2> phi,
              std::unique_ptr<ControlLearner<double>> learner);

  FeatureSet fs_;
  std::array<std::optional<StateActionFeatures>, 2> phi_;
  std::unique_ptr<ControlLearner<double>> learner_;
  SparseVector x_;
};

// Agent weights (w[a * n_state + j]) from Table 1's layout
// (t[a * 3 + column]) and back.
std::vector<double> from_table1(const Question& q, std::span<const double> t);
std::vector<double> to_table1(const Question& q, std::span<const double> w);
// Table 1's weights in the agent's layout.
std::vector<double> hand_coded_weights(const Question& q);

// Table 1's greedy action for the readings (left, middle, right).
std::size_t hand_coded_action(std::span<const double> left_middle_right);

// One step of the experiment's agent, built from the shipped horde file,
// from weights w (Table 1's layout: 5 rows of (left, middle, right)) for
// the readings s_t = (left, middle, right), action a_t, reward r_tp1 and the
// next readings s_tp1; returns the new weights in the same layout.
Result<std::vector<double>> q_learning_step(std::span<const double> w, std::span<const double> s_t,
                                            std::size_t a_t, double r_tp1,
                                            std::span<const double> s_tp1, double gamma_tp1);

// ---- the paper's agents and their runs (runs.cc) -----------------------------------

// One agent of the paper's tables.
struct AgentConfig {
  std::string key;    // for the result's numbers: "eps0.1_rand"
  std::string label;  // as the paper's tables write it
  double epsilon = 0.0;
  double gamma = 0.0;
  double w_lo = 0.0, w_hi = 0.0;  // initial weights uniform in [w_lo, w_hi)
  bool hand_coded = false;        // Table 1's weights, no learning
  // The paper's total steps, average of the 3 best and manual resets (NaN:
  // not reported).
  double paper_total = kNaN;
  double paper_best3 = kNaN;
  double paper_resets = kNaN;
};

// Table 2's four agents, then Table 3's two discounted ones (its gamma = 0
// row is Table 2's epsilon = 0.2, random row), then Table 1's hand-coded
// agent at epsilon 0, 0.1 and 0.2 (the paper: 19.3, 20.8, 31.1 steps).
std::vector<AgentConfig> all_agents(const Question& q);
// The paper's hand-coded averages (section 4), by epsilon key.
double paper_hand_coded(const std::string& key);

struct Shape {
  std::size_t episodes;       // per run
  std::size_t runs_per_set;   // the paper's "five runs"
  std::size_t sets;           // independent repetitions of the paper's five runs
  std::size_t max_steps;      // an episode that has not reached the goal ends here
  bool all_agents;            // quick: only one learning agent and the hand-coded one
  std::size_t noise_samples;  // Figure 2: samples at each light level
};

// Our reading of the paper: 10 episodes per run (its Figure 3 is not in our
// copy; 10 episodes fit Table 2's totals and best-3 averages, and the
// hand-coded agent was run for 10). Five runs per agent, as the paper, and
// that five-run experiment repeated 3 times to show its spread.
inline constexpr Shape kFull{.episodes = 10,
                             .runs_per_set = 5,
                             .sets = 3,
                             .max_steps = 1000,
                             .all_agents = true,
                             .noise_samples = 150};
inline constexpr Shape kQuick{.episodes = 8,
                              .runs_per_set = 2,
                              .sets = 1,
                              .max_steps = 600,
                              .all_agents = false,
                              .noise_samples = 30};
// The quick mode's learning agent: the one that learns fastest here (its
// first episodes are the shortest), so that a short run shows the finding.
inline constexpr std::string_view kQuickAgent = "eps0.1_oiv";

// What one run of one agent did, per episode.
struct RunResult {
  std::vector<double> steps;          // actions taken until the goal
  std::vector<double> resets;         // manual resets during it
  std::vector<double> reached;        // 1 when it reached the goal, 0 when it ran out of steps
  std::vector<double> final_weights;  // Table 1's layout
};

// One run: `episodes` episodes of one agent from the fixed start.
Result<RunResult> run_agent(const Question& q, const AgentConfig& c, std::uint64_t seed,
                            const Shape& shape);

// Figure 2: `n` readings straight ahead at each of two distances from the
// lamp where the mean reading is about 22.5 and 60.
Result<std::vector<std::vector<double>>> noise_samples(std::uint64_t seed, std::size_t n);

// Table 2's "average 3 best": the mean of the three shortest episodes of a
// steps-per-episode curve (all of them when there are fewer).
double best_three_average(std::span<const double> steps_per_episode);

// The per-agent summary across every run and every set.
struct AgentSummary {
  double total = 0.0, total_se = 0.0;
  double best3 = 0.0, best3_se = 0.0;
  double resets = 0.0, resets_se = 0.0;
  double mean_steps = 0.0;  // per episode, over every episode of every run
  double resets_per_10 = 0.0;
  double not_reached = 0.0;             // episodes that ran out of steps, in all
  std::vector<double> curve, curve_se;  // steps per episode, over all runs
  std::vector<double> weights;          // the final weights' mean, Table 1's layout
};
AgentSummary summarize(std::span<const RunResult> runs, const Shape& shape);

// ---- the report (report.cc) ------------------------------------------------------

Status write_report(const ExperimentOptions& options, const Shape& shape, const Question& q,
                    const std::vector<AgentConfig>& agents,
                    const std::vector<AgentSummary>& summaries,
                    const std::vector<std::vector<double>>& noise, ExperimentResult* out,
                    double wall);

// The experiment (run_lego_light_seeker, experiments.h).
Result<ExperimentResult> run_experiment(const ExperimentOptions& options);

}  // namespace horde::experiments::lego

#endif  // HORDE_SRC_EXPERIMENTS_LEGO_LEGO_H_
