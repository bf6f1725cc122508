// thesis-time-to-align: tests of a greedy policy on a fresh simulated Kobuki,
// and the baselines (the behaviour itself and the thesis' optimal policy).
#include <cmath>

#include "experiments/time_to_align/time_to_align.h"

namespace horde::experiments::time_to_align {

std::uint64_t test_seed(std::uint64_t run_seed, std::size_t point, std::size_t start) {
  return mix_seed(run_seed ^ 0x7E57ULL, point * kStartHeadings.size() + start);
}

Result<double> greedy_return(Robot& robot, AlignQuestion& q, const ControlLearner<double>& learner,
                             double heading, std::uint64_t seed) {
  std::vector<double> readings(robot.info().sensors.size());
  if (Status s = start_at(robot, heading, seed, q, readings); !s.ok()) return s;
  std::vector<double> values(q.n_actions());
  ForwardReturn g;
  for (std::size_t k = 0; k < kTestSteps && g.open(); ++k) {
    learner.action_values(q.phi(), values);
    for (double v : values)
      if (!std::isfinite(v)) return kNaN;
    if (Status s = step(robot, learner.greedy_action(q.phi()), q, readings); !s.ok()) return s;
    g.add(q.cumulant(), q.terminal(), q.gamma());
  }
  return g.g;
}

Result<std::vector<double>> baseline_returns_from(bool random, std::size_t start,
                                                  std::uint64_t seed, std::size_t repeats) {
  const Result<HordeSpec>& spec = align_spec();
  if (!spec.ok()) return spec.status();
  const HordeSpec& s = spec.value();
  const std::size_t o = s.find_signal("orientation");
  const std::size_t left = s.find_action("turn_left"), right = s.find_action("turn_right");
  if (o == kNone || left == kNone || right == kNone)
    return Status::NotFound("the horde file needs the orientation signal and both turns");
  auto robot = make_robot("kobuki", kobuki_options(seed));
  if (!robot.ok()) return robot.status();
  auto made = AlignQuestion::create(s, &robot.value()->info(), nullptr);
  if (!made.ok()) return made.status();
  AlignQuestion& q = *made.value();
  std::vector<double> readings(robot.value()->info().sensors.size()), probs(q.n_actions());
  std::vector<double> returns;
  for (std::size_t r = 0; r < repeats; ++r) {
    const std::uint64_t episode = mix_seed(seed ^ 0xBA5EULL, start * repeats + r);
    Random rng(episode);
    if (Status st = start_at(*robot.value(), kStartHeadings[start], episode, q, readings); !st.ok())
      return st;
    ForwardReturn g;
    int previous = -1;
    for (std::size_t k = 0; k < kTestSteps && g.open(); ++k) {
      const std::size_t a =
          random ? behaviour_action(previous, probs, rng) : (q.signal(o) > 0.0 ? right : left);
      previous = static_cast<int>(a);
      if (Status st = step(*robot.value(), a, q, readings); !st.ok()) return st;
      g.add(q.cumulant(), q.terminal(), q.gamma());
    }
    returns.push_back(g.g);
  }
  return returns;
}

Result<std::vector<double>> baseline_returns(bool random, std::uint64_t seed, std::size_t repeats) {
  std::vector<double> all;
  for (std::size_t i = 0; i < kStartHeadings.size(); ++i) {
    auto r = baseline_returns_from(random, i, seed, repeats);
    if (!r.ok()) return r.status();
    all.insert(all.end(), r.value().begin(), r.value().end());
  }
  return all;
}

}  // namespace horde::experiments::time_to_align
