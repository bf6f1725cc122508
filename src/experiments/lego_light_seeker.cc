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
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <mutex>
#include <random>
#include <span>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "experiments/common.h"
#include "experiments/experiments.h"
#include "horde/report/report.h"
#include "horde/features/action_features.h"
#include "horde/features/feature_set.h"
#include "horde/learners/control_registry.h"
#include "horde/robots/robot.h"

namespace horde::experiments {

namespace {

constexpr std::string_view kName = "lego-light-seeker";
constexpr std::string_view kHordeFile = "lego_light_seeker.toml";
constexpr std::size_t kActions = 5;
constexpr std::size_t kReadings = 3;  // Table 1's columns: Left, Middle, Right

// Table 1: the hand-coded weights, one row per action (Forward,
// Left/forward, Right/forward, Left, Right), one column per reading (Left,
// Middle, Right).
constexpr double kHandCoded[kActions][kReadings] = {
    {0.1, 0.8, 0.1}, {0.6, 0.3, 0.1}, {0.1, 0.3, 0.6}, {0.6, 0.2, 0.2}, {0.2, 0.2, 0.6}};

// What the shipped horde file says about the agent, resolved against the
// robot's sensors.
struct Question {
  HordeSpec spec;
  std::size_t demon_index = 0;
  const DemonSpec& demon() const { return spec.demons[demon_index]; }
  double epsilon = 0.0;  // the behaviour's epsilon (the base agent's)
  double gamma = 0.0;    // the demon's constant gamma (the base agent's)
  std::size_t reward = 0;                 // the cumulant's signal
  std::vector<std::size_t> sensor_index;  // (signals) each signal's place in the robot's readings
  std::array<std::size_t, kReadings> readings{};  // Left, Middle, Right: signal indices
  std::size_t at_goal = 0, manual_reset = 0;      // signal indices
};

Result<Question> read_question(const RobotInfo& robot) {
  Result<HordeSpec> spec = shipped_horde(kHordeFile);
  if (!spec.ok()) return spec.status();
  Question q;
  q.spec = std::move(spec).value();
  const HordeSpec& s = q.spec;
  auto bad = [](std::string_view what) {
    return Status::InvalidArgument(fmt::format("{}: {}", kHordeFile, what));
  };
  if (s.demons.size() != 1 || s.demons[0].kind != DemonSpec::Kind::kControl)
    return bad("expected one [[control]] demon");
  if (s.actions.size() != kActions) return bad("expected the five actions of the seek set");
  if (s.behaviour == kNone || s.policies[s.behaviour].kind != PolicySpec::Kind::kEpsilonGreedy)
    return bad("the behaviour must be an epsilon-greedy policy of the demon");
  q.epsilon = s.policies[s.behaviour].epsilon;
  const DemonSpec& d = q.demon();
  if (d.gamma.kind != Expression::Kind::kConstant) return bad("gamma must be a constant");
  q.gamma = d.gamma.value;
  if (d.cumulant.kind != Expression::Kind::kSignal)
    return bad("the cumulant must be a light reading");
  q.reward = d.cumulant.index;
  for (const SignalSpec& sig : s.signals) {
    if (sig.derived()) return bad("derived signals are not read by this experiment");
    auto it = std::find_if(robot.sensors.begin(), robot.sensors.end(),
                           [&](const SensorInfo& i) { return i.name == sig.sensor; });
    if (it == robot.sensors.end())
      return bad(fmt::format("the lego robot has no sensor \"{}\"", sig.sensor));
    q.sensor_index.push_back(static_cast<std::size_t>(it - robot.sensors.begin()));
  }
  const char* names[] = {"light_left", "light_forward", "light_right", "at_goal",
                         "manual_reset"};
  std::array<std::size_t, 5> idx{};
  for (std::size_t k = 0; k < 5; ++k) {
    idx[k] = s.find_signal(names[k]);
    if (idx[k] == kNone) return bad(fmt::format("no signal \"{}\"", names[k]));
  }
  q.readings = {idx[0], idx[1], idx[2]};
  q.at_goal = idx[3];
  q.manual_reset = idx[4];
  return q;
}

// The paper's agent: q(s, a) = w . phi(s, a), where phi(s, a) holds the
// horde file's features x(s) (the three readings) in block a and zeros
// elsewhere, learned by the project's control learner (Q-learning: the
// Widrow-Hoff rule with target r + gamma max_a q(s', a)).
class LinearAgent {
 public:
  static Result<LinearAgent> create(const Question& q) {
    const FeatureSetSpec& fs_spec = q.spec.feature_sets[q.demon().feature_set];
    Result<FeatureSet> fs = FeatureSet::create(fs_spec.config);
    if (!fs.ok()) return fs.status();
    Result<ActionStacker> stacker = ActionStacker::create(
        {.num_actions = q.spec.actions.size(), .state_size = fs.value().size(),
         .state_max_active = fs.value().max_active()});
    if (!stacker.ok()) return stacker.status();
    auto learner = make_control_learner<double>(q.demon().learner, stacker.value().size(),
                                                q.spec.actions.size());
    if (!learner.ok()) return learner.status();
    return LinearAgent(std::move(fs).value(), std::move(stacker).value(),
                       std::move(learner).value());
  }

  std::size_t n_weights() const { return learner_->n_features(); }
  // The weights, action-major: w[a * n_state + j] multiplies reading j in
  // phi(s, a).
  std::vector<double> weights() const {
    std::vector<double> w(n_weights());
    learner_->w().copy_demon(0, std::span<double>(w));
    return w;
  }
  void set_weights(std::span<const double> w) { learner_->w().set_demon<double>(0, w); }

  // phi(s, a) for every a, from the values of the horde file's signals.
  void features(std::span<const double> signals, std::vector<SparseVector>* phi) {
    fs_.compute(signals, &x_);
    if (phi->size() != stacker_.num_actions())
      phi->assign(stacker_.num_actions(), SparseVector(stacker_.max_active()));
    for (std::size_t a = 0; a < stacker_.num_actions(); ++a)
      stacker_.stack_one(x_, {}, a, &(*phi)[a]);
  }

  std::size_t greedy(const std::vector<SparseVector>& phi) const {
    return learner_->greedy_action(views(phi, &view_t_));
  }

  // One Widrow-Hoff step (eq. 4) with the Q-learning target (eq. 6):
  //   delta_t = r_{t+1} + gamma_{t+1} max_a w.phi(S_{t+1}, a) - w.phi(S_t, A_t)
  //   w      += alpha delta_t phi(S_t, A_t)
  void learn(const std::vector<SparseVector>& phi_t, std::size_t a_t, double r_tp1,
             const std::vector<SparseVector>& phi_tp1, double gamma_tp1) {
    const ActionTransition t{.phi_t = views(phi_t, &view_t_),
                             .a_t = a_t,
                             .phi_tp1 = views(phi_tp1, &view_tp1_),
                             .gamma_t = 1.0,
                             .gamma_tp1 = gamma_tp1};
    learner_->update(t, r_tp1);
  }

 private:
  LinearAgent(FeatureSet fs, ActionStacker stacker,
              std::unique_ptr<ControlLearner<double>> learner)
      : fs_(std::move(fs)), stacker_(std::move(stacker)), learner_(std::move(learner)),
        x_(fs_.make_vector()) {}

  static std::span<const SparseView> views(const std::vector<SparseVector>& phi,
                                           std::vector<SparseView>* out) {
    out->clear();
    for (const SparseVector& p : phi) out->push_back(p.view());
    return *out;
  }

  FeatureSet fs_;
  ActionStacker stacker_;
  std::unique_ptr<ControlLearner<double>> learner_;
  SparseVector x_;
  mutable std::vector<SparseView> view_t_, view_tp1_;
};

// For each of the agent's state features j (the horde file's order), the
// column of Table 1 (0 Left, 1 Middle, 2 Right) of its reading.
std::vector<std::size_t> table1_columns(const Question& q) {
  const auto& cfg = std::get<SignalFeaturesConfig>(
      q.spec.feature_sets[q.demon().feature_set].config.components[0]);
  std::vector<std::size_t> column(cfg.indices.size(), 0);
  for (std::size_t j = 0; j < cfg.indices.size(); ++j)
    for (std::size_t c = 0; c < kReadings; ++c)
      if (cfg.indices[j] == q.readings[c]) column[j] = c;
  return column;
}

// Agent weights (w[a * n_state + j]) from Table 1's layout
// (t[a * 3 + column]) and back.
std::vector<double> from_table1(const Question& q, std::span<const double> t) {
  const std::vector<std::size_t> column = table1_columns(q);
  std::vector<double> w(kActions * column.size());
  for (std::size_t a = 0; a < kActions; ++a)
    for (std::size_t j = 0; j < column.size(); ++j)
      w[a * column.size() + j] = t[a * kReadings + column[j]];
  return w;
}
std::vector<double> to_table1(const Question& q, std::span<const double> w) {
  const std::vector<std::size_t> column = table1_columns(q);
  std::vector<double> t(kActions * kReadings, 0.0);
  for (std::size_t a = 0; a < kActions; ++a)
    for (std::size_t j = 0; j < column.size(); ++j)
      t[a * kReadings + column[j]] = w[a * column.size() + j];
  return t;
}

// Table 1's weights in the agent's layout.
std::vector<double> hand_coded_weights(const Question& q) {
  std::vector<double> t;
  for (const auto& row : kHandCoded) t.insert(t.end(), std::begin(row), std::end(row));
  return from_table1(q, t);
}

// Uniform in [0, 1) from 53 random bits (the same on every platform).
double uniform01(std::mt19937_64& rng) {
  return static_cast<double>(rng() >> 11) * 0x1.0p-53;
}

}  // namespace

// Exposed for tests/experiments/lego_light_seeker_test.cc, which declares
// them again.
namespace lego {

// Table 1's greedy action for the readings (left, middle, right).
std::size_t hand_coded_action(std::span<const double> left_middle_right) {
  std::size_t best = 0;
  double best_q = -std::numeric_limits<double>::infinity();
  for (std::size_t a = 0; a < kActions; ++a) {
    double q = 0.0;
    for (std::size_t c = 0; c < kReadings; ++c) q += kHandCoded[a][c] * left_middle_right[c];
    if (q > best_q) best = a, best_q = q;
  }
  return best;
}

// Table 2's "average 3 best": the mean of the three shortest episodes of a
// steps-per-episode curve (all of them when there are fewer).
double best_three_average(std::span<const double> steps_per_episode) {
  std::vector<double> s(steps_per_episode.begin(), steps_per_episode.end());
  std::sort(s.begin(), s.end());
  s.resize(std::min<std::size_t>(3, s.size()));
  return mean(s);
}

// One step of the experiment's agent, built from the shipped horde file,
// from weights w (Table 1's layout: 5 rows of (left, middle, right)) for
// the readings s_t = (left, middle, right), action a_t, reward r_tp1 and the
// next readings s_tp1; returns the new weights in the same layout.
Result<std::vector<double>> q_learning_step(std::span<const double> w,
                                            std::span<const double> s_t, std::size_t a_t,
                                            double r_tp1, std::span<const double> s_tp1,
                                            double gamma_tp1) {
  RobotOptions ro;
  Result<std::unique_ptr<Robot>> robot = make_robot("lego", ro);
  if (!robot.ok()) return robot.status();
  Result<Question> q = read_question(robot.value()->info());
  if (!q.ok()) return q.status();
  Result<LinearAgent> agent = LinearAgent::create(q.value());
  if (!agent.ok()) return agent.status();
  LinearAgent& ag = agent.value();
  ag.set_weights(from_table1(q.value(), w));
  auto signals = [&](std::span<const double> s) {
    std::vector<double> v(q.value().spec.signals.size(), 0.0);
    for (std::size_t c = 0; c < kReadings; ++c) v[q.value().readings[c]] = s[c];
    return v;
  };
  std::vector<SparseVector> phi_t, phi_tp1;
  ag.features(signals(s_t), &phi_t);
  ag.features(signals(s_tp1), &phi_tp1);
  ag.learn(phi_t, a_t, r_tp1, phi_tp1, gamma_tp1);
  return to_table1(q.value(), ag.weights());
}

}  // namespace lego

namespace {

using lego::best_three_average;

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
  double paper_total = std::numeric_limits<double>::quiet_NaN();
  double paper_best3 = std::numeric_limits<double>::quiet_NaN();
  double paper_resets = std::numeric_limits<double>::quiet_NaN();
};

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Table 2's four agents, then Table 3's two discounted ones (its gamma = 0
// row is Table 2's epsilon = 0.2, random row), then Table 1's hand-coded
// agent at epsilon 0, 0.1 and 0.2 (the paper: 19.3, 20.8, 31.1 steps).
std::vector<AgentConfig> all_agents(const Question& q) {
  const double g0 = q.gamma;
  std::vector<AgentConfig> a;
  a.push_back({"eps0.1_rand", "epsilon=0.1, rand.", 0.1, g0, 0.0, 0.1, false, 516, 21.6, 15});
  a.push_back({"eps0.2_rand", "epsilon=0.2, rand.", 0.2, g0, 0.0, 0.1, false, 388, 27.4, 13});
  a.push_back({"eps0.1_oiv", "epsilon=0.1, OIV", 0.1, g0, 1.0, 2.0, false, 426, 24.9, 16});
  a.push_back({"eps0.2_oiv", "epsilon=0.2, OIV", 0.2, g0, 1.0, 2.0, false, 468, 30.1, 16});
  a.push_back({"gamma0.2", "gamma=0.2", 0.2, 0.2, 0.0, 0.1, false, 498, 29.9, 29});
  a.push_back({"gamma0.5", "gamma=0.5", 0.2, 0.5, 0.0, 0.1, false, 479, 29.1, 17});
  a.push_back({"hand_coded", "hand-coded, epsilon=0", 0.0, 0.0, 0.0, 0.0, true, kNaN, kNaN, kNaN});
  a.push_back({"hand_coded_eps0.1", "hand-coded, epsilon=0.1", 0.1, 0.0, 0.0, 0.0, true, kNaN,
               kNaN, kNaN});
  a.push_back({"hand_coded_eps0.2", "hand-coded, epsilon=0.2", 0.2, 0.0, 0.0, 0.0, true, kNaN,
               kNaN, kNaN});
  return a;
}

// The paper's hand-coded averages (section 4), by epsilon key.
double paper_hand_coded(const std::string& key) {
  if (key == "hand_coded") return 19.3;
  return key == "hand_coded_eps0.1" ? 20.8 : 31.1;
}

struct Shape {
  std::size_t episodes;      // per run
  std::size_t runs_per_set;  // the paper's "five runs"
  std::size_t sets;          // independent repetitions of the paper's five runs
  std::size_t max_steps;     // an episode that has not reached the goal ends here
  bool all_agents;           // quick: only epsilon = 0.2, random, and the hand-coded
  std::size_t noise_samples; // Figure 2: samples at each light level
};

// Our reading of the paper: 10 episodes per run (its Figure 3 is not in our
// copy; 10 episodes fit Table 2's totals and best-3 averages, and the
// hand-coded agent was run for 10). Five runs per agent, as the paper, and
// that five-run experiment repeated 3 times to show its spread.
constexpr Shape kFull{.episodes = 10, .runs_per_set = 5, .sets = 3, .max_steps = 1000,
                      .all_agents = true, .noise_samples = 150};
constexpr Shape kQuick{.episodes = 8, .runs_per_set = 2, .sets = 1, .max_steps = 600,
                       .all_agents = false, .noise_samples = 30};
// The quick mode's learning agent: the one that learns fastest here (its
// first episodes are the shortest), so that a short run shows the finding.
constexpr std::string_view kQuickAgent = "eps0.1_oiv";

// What one run of one agent did, per episode.
struct RunResult {
  std::vector<double> steps;   // actions taken until the goal
  std::vector<double> resets;  // manual resets during it
  std::vector<double> reached; // 1 when it reached the goal, 0 when it ran out of steps
  std::vector<double> final_weights;  // Table 1's layout
};

// The values of the horde file's signals in the robot's current state.
void read_signals(const Question& q, const Robot& robot, std::vector<double>* readings,
                  std::vector<double>* signals) {
  robot.observe(*readings);
  signals->resize(q.sensor_index.size());
  for (std::size_t k = 0; k < q.sensor_index.size(); ++k)
    (*signals)[k] = (*readings)[q.sensor_index[k]];
}

// One run: `episodes` episodes of one agent from the fixed start.
Result<RunResult> run_agent(const Question& q, const AgentConfig& c, std::uint64_t seed,
                            const Shape& shape) {
  Result<std::unique_ptr<Robot>> made = make_robot("lego", {.seed = seed});
  if (!made.ok()) return made.status();
  Robot& robot = *made.value();
  Result<LinearAgent> created = LinearAgent::create(q);
  if (!created.ok()) return created.status();
  LinearAgent& agent = created.value();
  std::mt19937_64 rng(seed * 0x9E3779B97F4A7C15ULL + 0x5EED);  // not the robot's stream
  if (c.hand_coded) {
    agent.set_weights(hand_coded_weights(q));
  } else {
    std::vector<double> w(agent.n_weights());
    for (double& x : w) x = c.w_lo + (c.w_hi - c.w_lo) * uniform01(rng);
    agent.set_weights(w);
  }
  auto choose = [&](const std::vector<SparseVector>& phi) {
    if (uniform01(rng) < c.epsilon)  // "an arbitrary action ... using a uniform distribution"
      return std::min<std::size_t>(kActions - 1, static_cast<std::size_t>(uniform01(rng) * kActions));
    return agent.greedy(phi);
  };

  RunResult out;
  std::vector<double> readings(robot.info().sensors.size()), signals, next;
  std::vector<SparseVector> phi_t, phi_tp1;
  read_signals(q, robot, &readings, &signals);
  agent.features(signals, &phi_t);
  std::uint64_t restarts = 0;
  for (std::size_t e = 0; e < shape.episodes; ++e) {
    std::size_t steps = 0, resets = 0;
    bool goal = false;
    while (steps < shape.max_steps) {
      const std::size_t a = choose(phi_t);
      robot.step(a);
      ++steps;
      read_signals(q, robot, &readings, &next);
      agent.features(next, &phi_tp1);
      goal = next[q.at_goal] == 1.0;
      // The goal ends the episode: nothing follows it to bootstrap from.
      if (!c.hand_coded)
        agent.learn(phi_t, a, next[q.reward], phi_tp1, goal ? 0.0 : c.gamma);
      if (goal || next[q.manual_reset] == 1.0) {
        // The experimenter puts the robot back at the start (the next step
        // is theirs, its action not carried out); that move is not learned
        // from. After a manual reset the episode goes on.
        if (!goal) ++resets;
        robot.step(0);
        read_signals(q, robot, &readings, &next);
        agent.features(next, &phi_tp1);
      }
      std::swap(phi_t, phi_tp1);
      if (goal) break;
    }
    if (!goal) {  // ran out of steps: start the next episode afresh
      robot.reset(seed + 1000003 * ++restarts);
      read_signals(q, robot, &readings, &next);
      agent.features(next, &phi_t);
    }
    out.steps.push_back(static_cast<double>(steps));
    out.resets.push_back(static_cast<double>(resets));
    out.reached.push_back(goal ? 1.0 : 0.0);
  }
  out.final_weights = to_table1(q, agent.weights());
  return out;
}

// Figure 2: `n` readings straight ahead at each of two distances from the
// lamp where the mean reading is about 22.5 and 60 (the robot's centre 1.70
// and 0.50 m from the lamp, facing it: docs/robots/lego.md).
Result<std::vector<std::vector<double>>> noise_samples(std::uint64_t seed, std::size_t n) {
  std::vector<std::vector<double>> out;
  for (const char* x : {"1.70", "0.50"}) {
    RobotOptions ro{.seed = seed};
    ro.settings = {{"start_x", x}};
    Result<std::unique_ptr<Robot>> robot = make_robot("lego", ro);
    if (!robot.ok()) return robot.status();
    Robot& r = *robot.value();
    std::vector<double> s(r.info().sensors.size()), samples;
    const auto& sensors = r.info().sensors;
    const auto fwd = static_cast<std::size_t>(
        std::find_if(sensors.begin(), sensors.end(),
                     [](const SensorInfo& i) { return i.name == "light_forward"; }) -
        sensors.begin());
    // Each reset reseeds the sensor's noise and reads once at rest: a
    // sample of the reading at that spot.
    for (std::size_t k = 0; k < n; ++k) {
      r.reset(seed + k);
      r.observe(s);
      samples.push_back(s[fwd]);
    }
    out.push_back(std::move(samples));
  }
  return out;
}

// Table 2's statistics of one agent over one set of runs, as the paper
// computed them from its five runs.
struct SetStats {
  double total = 0.0;   // the sum over episodes of the mean steps per episode
  double best3 = 0.0;   // the mean of the three best episodes of that curve
  double resets = 0.0;  // the manual resets of all episodes and runs
};

SetStats set_stats(std::span<const RunResult> runs) {
  SetStats s;
  const std::size_t episodes = runs[0].steps.size();
  std::vector<double> curve(episodes, 0.0);
  for (const RunResult& r : runs)
    for (std::size_t e = 0; e < episodes; ++e) {
      curve[e] += r.steps[e] / static_cast<double>(runs.size());
      s.resets += r.resets[e];
    }
  for (double c : curve) s.total += c;
  s.best3 = best_three_average(curve);
  return s;
}

// The per-agent summary across every run and every set.
struct AgentSummary {
  double total = 0.0, total_se = 0.0;
  double best3 = 0.0, best3_se = 0.0;
  double resets = 0.0, resets_se = 0.0;
  double mean_steps = 0.0;  // per episode, over every episode of every run
  double resets_per_10 = 0.0;
  double not_reached = 0.0;  // episodes that ran out of steps, in all
  std::vector<double> curve, curve_se;  // steps per episode, over all runs
  std::vector<double> weights;          // the final weights' mean, Table 1's layout
};

AgentSummary summarize(std::span<const RunResult> runs, const Shape& shape) {
  AgentSummary a;
  std::vector<double> totals, best3s, resets;
  for (std::size_t set = 0; set < shape.sets; ++set) {
    const SetStats s = set_stats(runs.subspan(set * shape.runs_per_set, shape.runs_per_set));
    totals.push_back(s.total);
    best3s.push_back(s.best3);
    resets.push_back(s.resets);
  }
  a.total = mean(totals), a.total_se = standard_error(totals);
  a.best3 = mean(best3s), a.best3_se = standard_error(best3s);
  a.resets = mean(resets), a.resets_se = standard_error(resets);
  std::vector<double> all, all_resets;
  for (std::size_t e = 0; e < shape.episodes; ++e) {
    std::vector<double> v;
    for (const RunResult& r : runs) {
      v.push_back(r.steps[e]);
      all.push_back(r.steps[e]);
      all_resets.push_back(r.resets[e]);
      a.not_reached += 1.0 - r.reached[e];
    }
    a.curve.push_back(mean(v));
    a.curve_se.push_back(standard_error(v));
  }
  a.weights.assign(kActions * kReadings, 0.0);
  for (const RunResult& r : runs)
    for (std::size_t i = 0; i < a.weights.size(); ++i)
      a.weights[i] += r.final_weights[i] / static_cast<double>(runs.size());
  a.mean_steps = mean(all);
  a.resets_per_10 = 10.0 * mean(all_resets);
  return a;
}

std::string fmt_pm(double v, double se) { return fmt::format("{:.1f} ± {:.1f}", v, se); }

Status write_report(const ExperimentOptions& options, const Shape& shape, const Question& q,
                    const std::vector<AgentConfig>& agents,
                    const std::vector<AgentSummary>& summaries,
                    const std::vector<std::vector<double>>& noise, ExperimentResult* out,
                    double wall) {
  Result<Report> created =
      Report::create(options.out_dir, "Lego light seeker (tables 1-3, figures 2-4)");
  if (!created.ok()) return created.status();
  Report& report = created.value();

  // Figure 2.
  Table samples({"sample", "level", "reading"});
  Table noise_stats({"level", "samples", "mean", "sd", "min", "max", "paper_mean"});
  const double paper_levels[] = {22.5, 60.0};
  for (std::size_t l = 0; l < noise.size(); ++l) {
    const std::vector<double>& v = noise[l];
    double ss = 0.0;
    const double m = mean(v);
    for (std::size_t k = 0; k < v.size(); ++k) {
      samples.add({static_cast<std::int64_t>(k + 1), paper_levels[l], v[k]});
      ss += (v[k] - m) * (v[k] - m);
    }
    const double sd = v.size() > 1 ? std::sqrt(ss / static_cast<double>(v.size() - 1)) : 0.0;
    noise_stats.add({paper_levels[l], static_cast<std::int64_t>(v.size()), m, sd,
                     *std::min_element(v.begin(), v.end()), *std::max_element(v.begin(), v.end()),
                     paper_levels[l]});
    const std::string key = l == 0 ? "low" : "high";
    out->set("light_" + key + "_mean", m);
    out->set("light_" + key + "_sd", sd);
  }
  if (Status s = report.write_csv("figure2_samples.csv", samples); !s.ok()) return s;
  if (Status s = report.write_csv("figure2_noise.csv", noise_stats); !s.ok()) return s;

  // Tables 1-3 and the curves of Figures 3-4.
  Table tables({"agent", "table", "epsilon", "gamma", "initial_weights", "total_steps",
                "total_steps_se", "average_3_best", "average_3_best_se", "manual_resets",
                "manual_resets_se", "mean_steps_per_episode", "episodes_not_reached",
                "paper_total_steps", "paper_average_3_best", "paper_manual_resets"});
  Table curves({"agent", "episode", "steps", "steps_se"});
  for (std::size_t i = 0; i < agents.size(); ++i) {
    const AgentConfig& c = agents[i];
    const AgentSummary& s = summaries[i];
    const std::string table = c.hand_coded ? "1" : (c.gamma != q.gamma ? "3" : "2");
    const std::string init =
        c.hand_coded ? "Table 1" : fmt::format("[{:g}, {:g})", c.w_lo, c.w_hi);
    tables.add({c.label, table, c.epsilon, c.gamma, init, s.total, s.total_se, s.best3,
                s.best3_se, s.resets, s.resets_se, s.mean_steps, s.not_reached, c.paper_total,
                c.paper_best3, c.paper_resets});
    for (std::size_t e = 0; e < s.curve.size(); ++e)
      curves.add({c.key, static_cast<std::int64_t>(e + 1), s.curve[e], s.curve_se[e]});
    if (c.hand_coded) {
      out->set(c.key == "hand_coded" ? "hand_coded_steps" : c.key + "_steps", s.mean_steps);
      out->set(c.key + "_resets_per_10_episodes", s.resets_per_10);
    } else {
      out->set(c.key + "_total_steps", s.total);
      out->set(c.key + "_best3", s.best3);
      out->set(c.key + "_manual_resets", s.resets);
      out->set(c.key + "_first_episode", s.curve.front());
      out->set(c.key + "_not_reached", s.not_reached);
    }
  }
  if (Status s = report.write_csv("tables.csv", tables); !s.ok()) return s;
  Table weights({"agent", "action", "left", "middle", "right"});
  for (std::size_t i = 0; i < agents.size(); ++i)
    for (std::size_t a = 0; a < kActions; ++a) {
      const double* w = &summaries[i].weights[a * kReadings];
      weights.add({agents[i].key, q.spec.actions[a], w[0], w[1], w[2]});
    }
  if (Status s = report.write_csv("final_weights.csv", weights); !s.ok()) return s;
  if (Status s = report.write_csv("episodes.csv", curves); !s.ok()) return s;

  report.heading("What the paper did and found");
  report.text(
      "The paper \"Reinforcement Learning in a Noisy Environment: Light-seeking Robot\": a Lego "
      "Mindstorms robot reads its light sensor straight ahead and about 15 degrees to each side "
      "after each of five 450 ms actions; the forward reading is the reward and a reading of 80 "
      "the goal; it starts about 110 cm from a lamp, facing it, and is put back by hand when it "
      "hits something or drives behind the lamp. Its action values are linear in the three "
      "readings (a 5 x 3 weight matrix, no bias), learned by the Widrow-Hoff rule with the "
      "Q-learning target (eqs. 2-6), alpha = 0.0001; epsilon-greedy with epsilon 0.1 and 0.2; "
      "weights initialised in [0, 0.1) or optimistically in [1, 2); five runs per agent. "
      "Findings: the hand-coded weights of Table 1 need 19.3 steps (20.8 and 31.1 with epsilon "
      "0.1 and 0.2, two manual resets at 0.2); in Table 2, epsilon = 0.2 with small random "
      "weights does best (388 total steps, 27.4 for its 3 best episodes, 13 manual resets), "
      "better than the hand-coded agent at the same epsilon; optimistic weights help at epsilon "
      "0.1 but not at 0.2; epsilon 0.1 with small random weights starts with very long "
      "episodes. Table 3: discounting (gamma 0.2, 0.5) makes the agent worse (498 and 479 "
      "total steps against 388).");
  report.heading("What we did");
  report.text(fmt::format(
      "The simulated Lego robot (docs/robots/lego.md: the same five actions, the reading "
      "procedure, the goal at 80, the manual reset done by the simulation, the fixed start "
      "1.1 m from the lamp). The agent is the shipped horde file `{}`: the features are the "
      "signals light_left, light_forward, light_right, stacked once per action (phi(s, a) has "
      "15 entries, no bias), the learner is the project's `{}` control learner with alpha = {}, "
      "the reward the forward reading after the action. Each agent ran {} episodes per run "
      "(our reading: the paper does not print its episode count, and 10 fit its totals), "
      "{} runs per set like the paper's five, and {} independent sets, all in parallel "
      "(run seeds {}..). Total steps, the average of the 3 best episodes (of the set's "
      "mean curve, as the paper took them from Figure 3) and the manual resets (the set's "
      "total) are computed per set, as the paper did, then averaged over sets (± the standard "
      "error over sets). The goal ends an episode (no bootstrapping from it); the step in "
      "which the experimenter puts the robot back is not learned from and not counted; an "
      "episode that has not reached the goal after {} steps ends there (counted in "
      "episodes_not_reached). The hand-coded agent is the same linear agent with Table 1's "
      "weights and no learning.",
      kHordeFile, q.demon().learner.algorithm, q.demon().learner.params.alpha, shape.episodes,
      shape.runs_per_set, shape.sets, options.seed, shape.max_steps));

  report.heading("Table 1: the hand-coded agent");
  Table t1({"epsilon", "steps_per_episode", "paper_steps", "manual_resets_per_10_episodes",
            "paper_resets"});
  for (std::size_t i = 0; i < agents.size(); ++i) {
    if (!agents[i].hand_coded) continue;
    t1.add({agents[i].epsilon, summaries[i].mean_steps, paper_hand_coded(agents[i].key),
            summaries[i].resets_per_10, agents[i].epsilon == 0.2 ? 2.0 : 0.0});
  }
  report.table(t1);
  report.text(
      "Our episodes are longer than the paper's 19.3 steps because the paper's own figures do "
      "not fit it: from 110 cm to a goal 1-15 cm from the lamp at about 3 cm per forward step "
      "takes at least 28 steps (docs/robots/lego.md). Compare ratios: exploration lengthens "
      "the paper's episodes by 1.08 (epsilon 0.1) and 1.61 (0.2).");

  report.heading("Tables 2 and 3: the learning agents");
  Table t23({"agent", "total_steps", "average_3_best", "manual_resets", "paper_total",
             "paper_3_best", "paper_resets", "not_reached"});
  for (std::size_t i = 0; i < agents.size(); ++i) {
    const AgentConfig& c = agents[i];
    const AgentSummary& s = summaries[i];
    if (c.hand_coded) continue;
    t23.add({c.label, fmt_pm(s.total, s.total_se), fmt_pm(s.best3, s.best3_se),
             fmt_pm(s.resets, s.resets_se), c.paper_total, c.paper_best3, c.paper_resets,
             s.not_reached});
  }
  report.table(t23);

  std::vector<PlotSeries> fig3, fig4;
  for (const AgentConfig& c : agents) {
    if (c.hand_coded) continue;
    PlotSeries s{.csv = "episodes.csv", .x = "episode", .y = "steps", .label = c.label,
                 .yerr = "steps_se", .where = {"agent=" + c.key}};
    if (c.gamma == q.gamma) fig3.push_back(s);
    if (c.epsilon == 0.2 && c.w_hi < 1.0) fig4.push_back(s);
  }
  report.plot({.file = "figure3.png",
               .title = "Figure 3: steps per episode (mean over runs)",
               .xlabel = "episode", .ylabel = "steps to the goal", .series = fig3,
               .caption = "epsilon 0.1 / 0.2 with small random (rand.) or optimistic (OIV) "
                          "initial weights; bands: standard error over runs."});
  report.plot({.file = "figure4.png",
               .title = "Figure 4: effect of the discount rate (epsilon 0.2, rand.)",
               .xlabel = "episode", .ylabel = "steps to the goal", .series = fig4,
               .caption = "gamma = 0 is Table 2's epsilon = 0.2, rand. agent."});
  report.heading("Figure 2: the light sensor's noise");
  report.table(noise_stats);
  report.plot({.file = "figure2.png",
               .title = "Figure 2: light samples at two light levels",
               .xlabel = "sample", .ylabel = "light reading",
               .series = {{.csv = "figure2_samples.csv", .x = "sample", .y = "reading",
                           .where = {"level=22.5"}, .split_by = "level", .style = "points"},
                          {.csv = "figure2_samples.csv", .x = "sample", .y = "reading",
                           .where = {"level=60"}, .split_by = "level", .style = "points"}},
               .caption = "Readings straight ahead at two distances from the lamp (one sample "
                          "per reseeded reading)."});
  report.heading("Simplifications");
  report.text(
      "The robot, its room and its sensor are a model (docs/robots/lego.md): the sensor's "
      "noise is Gaussian and independent between readings, with an sd chosen to grow with the "
      "level (Figure 2's image is not in our copy), the motors' imprecision is a random factor "
      "per command, and the manual reset is immediate. The number of episodes per run is our "
      "reading of the paper. The full paper's experiment (five runs per agent) is repeated in "
      "several independent sets because five runs of a noisy robot are themselves noisy: the "
      "spread over sets says how far apart two five-run tables can be by chance. Every number "
      "is in tables.csv, episodes.csv and figure2_*.csv.");
  report.text(fmt::format("Wall time: {:.1f} s with {} threads{}.", wall, worker_threads(options),
                          options.quick ? " (quick mode)" : ""));
  return report.finish(options.plots);
}

}  // namespace

Result<ExperimentResult> run_lego_light_seeker(const ExperimentOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  Result<std::unique_ptr<Robot>> probe = make_robot("lego", {});
  if (!probe.ok()) return probe.status();
  Result<Question> question = read_question(probe.value()->info());
  if (!question.ok()) return question.status();
  const Question& q = question.value();
  const Shape shape = options.quick ? kQuick : kFull;

  std::vector<AgentConfig> agents;
  for (const AgentConfig& c : all_agents(q))
    if (shape.all_agents || c.key == kQuickAgent || c.key == "hand_coded") agents.push_back(c);
  const std::size_t runs = shape.runs_per_set * shape.sets;
  // One task per (agent, run), and one for Figure 2's samples.
  const std::size_t tasks = agents.size() * runs;
  std::vector<RunResult> results(tasks);
  std::vector<std::vector<double>> noise;
  RunProgress bar(options, kName, "runs", tasks, std::chrono::seconds(3));
  Status s = parallel_for(tasks + 1, worker_threads(options), [&](std::size_t k) -> Status {
    if (k == tasks) {
      Result<std::vector<std::vector<double>>> n = noise_samples(options.seed, shape.noise_samples);
      if (!n.ok()) return n.status();
      noise = std::move(n).value();
      return Status::Ok();
    }
    const std::size_t agent = k / runs, run = k % runs;
    Result<RunResult> r = run_agent(q, agents[agent], options.seed + run, shape);
    if (!r.ok()) return r.status();
    results[k] = std::move(r).value();
    bar.done();
    return Status::Ok();
  });
  if (!s.ok()) return s;

  std::vector<AgentSummary> summaries;
  for (std::size_t a = 0; a < agents.size(); ++a)
    summaries.push_back(
        summarize(std::span<const RunResult>(results).subspan(a * runs, runs), shape));
  ExperimentResult out;
  const double wall =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (Status w = write_report(options, shape, q, agents, summaries, noise, &out, wall); !w.ok())
    return w;
  out.wall_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return out;
}

}  // namespace horde::experiments
