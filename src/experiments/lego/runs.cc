// lego-light-seeker: the paper's agents, one run of an agent on the
// simulated robot, Figure 2's light samples and the tables' statistics.
#include <algorithm>
#include <cmath>

#include "experiments/common.h"
#include "experiments/lego/lego.h"
#include "experiments/robot_question.h"
#include "horde/util/random.h"

namespace horde::experiments::lego {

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
  a.push_back(
      {"hand_coded_eps0.1", "hand-coded, epsilon=0.1", 0.1, 0.0, 0.0, 0.0, true, kNaN, kNaN, kNaN});
  a.push_back(
      {"hand_coded_eps0.2", "hand-coded, epsilon=0.2", 0.2, 0.0, 0.0, 0.0, true, kNaN, kNaN, kNaN});
  return a;
}

double paper_hand_coded(const std::string& key) {
  if (key == "hand_coded") return 19.3;
  return key == "hand_coded_eps0.1" ? 20.8 : 31.1;
}

Result<RunResult> run_agent(const Question& q, const AgentConfig& c, std::uint64_t seed,
                            const Shape& shape) {
  Result<std::unique_ptr<Robot>> made = make_robot("lego", {.seed = seed});
  if (!made.ok()) return made.status();
  Robot& robot = *made.value();
  Result<std::unique_ptr<RobotQuestion>> asked =
      RobotQuestion::create(kName, q.spec, q.demon_index, robot.info());
  if (!asked.ok()) return asked.status();
  RobotQuestion& question = *asked.value();
  Result<LinearAgent> created = LinearAgent::create(q);
  if (!created.ok()) return created.status();
  LinearAgent& agent = created.value();
  Random rng(seed * kGoldenGamma + 0x5EED);  // not the robot's stream
  if (c.hand_coded) {
    agent.set_weights(hand_coded_weights(q));
  } else {
    std::vector<double> w(agent.n_weights());
    for (double& x : w) x = c.w_lo + (c.w_hi - c.w_lo) * rng.uniform();
    agent.set_weights(w);
  }
  auto choose = [&](std::span<const SparseView> phi) {
    if (rng.uniform() < c.epsilon)  // "an arbitrary action ... using a uniform distribution"
      return std::min<std::size_t>(kActions - 1,
                                   static_cast<std::size_t>(rng.uniform() * kActions));
    return agent.greedy(phi);
  };
  // Reads the robot's state into the question's signals (S_t's, then S_t+1's).
  std::vector<double> readings(robot.info().sensors.size());
  auto observe = [&]() -> Status {
    robot.observe(readings);
    return question.observe(readings);
  };

  RunResult out;
  std::size_t now = 0;  // the agent's slot of phi(S_t, .)
  if (Status s = observe(); !s.ok()) return s;
  std::span<const SparseView> phi_t = agent.features(question.signals(), now);
  std::uint64_t restarts = 0;
  for (std::size_t e = 0; e < shape.episodes; ++e) {
    std::size_t steps = 0, resets = 0;
    bool goal = false;
    while (steps < shape.max_steps) {
      const std::size_t a = choose(phi_t);
      robot.step(a);
      ++steps;
      if (Status s = observe(); !s.ok()) return s;
      std::span<const SparseView> phi_tp1 = agent.features(question.signals(), 1 - now);
      goal = question.signals()[q.at_goal] == 1.0;
      // The goal ends the episode: nothing follows it to bootstrap from.
      if (!c.hand_coded) agent.learn(phi_t, a, question.cumulant(), phi_tp1, goal ? 0.0 : c.gamma);
      if (goal || question.signals()[q.manual_reset] == 1.0) {
        // The experimenter puts the robot back at the start (the next step
        // is theirs, its action not carried out); that move is not learned
        // from. After a manual reset the episode goes on.
        if (!goal) ++resets;
        robot.step(0);
        if (Status s = observe(); !s.ok()) return s;
        phi_tp1 = agent.features(question.signals(), 1 - now);
      }
      now = 1 - now;
      phi_t = phi_tp1;
      if (goal) break;
    }
    if (!goal) {  // ran out of steps: start the next episode afresh
      robot.reset(seed + 1000003 * ++restarts);
      if (Status s = observe(); !s.ok()) return s;
      phi_t = agent.features(question.signals(), now);
    }
    out.steps.push_back(static_cast<double>(steps));
    out.resets.push_back(static_cast<double>(resets));
    out.reached.push_back(goal ? 1.0 : 0.0);
  }
  out.final_weights = to_table1(q, agent.weights());
  return out;
}

Result<std::vector<std::vector<double>>> noise_samples(std::uint64_t seed, std::size_t n) {
  std::vector<std::vector<double>> out;
  // The robot's centre 1.70 and 0.50 m from the lamp, facing it
  // (docs/robots/lego.md).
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

double best_three_average(std::span<const double> steps_per_episode) {
  std::vector<double> s(steps_per_episode.begin(), steps_per_episode.end());
  std::sort(s.begin(), s.end());
  s.resize(std::min<std::size_t>(3, s.size()));
  return mean(s);
}

namespace {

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

}  // namespace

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

}  // namespace horde::experiments::lego
