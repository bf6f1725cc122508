// horde-spinning-control: the evaluation runs, learning off: each snapshot's
// greedy policies, the behaviour's own runs, the upper bound's constant
// actions and figure 4's traces.
#include <fmt/format.h>

#include <chrono>
#include <cmath>
#include <memory>
#include <mutex>
#include <numbers>
#include <optional>
#include <utility>

#include "experiments/action_values.h"
#include "experiments/spinning_control/spinning_control.h"
#include "horde/util/random.h"

namespace horde::experiments::spinning_control {
namespace {

// Robots for the evaluation runs, reused across them: reset() puts a robot in
// its start state and reseeds its noise, so a run's result does not depend on
// which robot ran it.
class RobotPool {
 public:
  explicit RobotPool(RobotOptions options) : options_(std::move(options)) {}
  Result<std::unique_ptr<Robot>> acquire() {
    {
      std::lock_guard<std::mutex> lock(mu_);
      if (!free_.empty()) {
        std::unique_ptr<Robot> r = std::move(free_.back());
        free_.pop_back();
        return r;
      }
    }
    return make_robot("critterbot", options_);
  }
  void release(std::unique_ptr<Robot> r) {
    std::lock_guard<std::mutex> lock(mu_);
    free_.push_back(std::move(r));
  }

 private:
  RobotOptions options_;
  std::mutex mu_;
  std::vector<std::unique_ptr<Robot>> free_;
};

// Who chooses the actions of an evaluation run.
struct Controller {
  const Snapshot* snapshot = nullptr;  // the greedy policy of snapshot->w[weights]
  std::size_t weights = 0;
  int constant = -1;  // >= 0: always this action
  // Otherwise the paper's biased random behaviour, with this bias.
  double repeat = 0.5;
};

// One evaluation run: from start_heading, `steps` steps under the controller,
// learning off. Returns the mean reading of every robot sensor over S_1 ..
// S_steps; `headings`, when given, gets the heading (degrees, from the
// magnetometer) of S_0 .. S_steps.
Result<std::vector<double>> run_episode(const Setup& s, Robot& robot, const Controller& control,
                                        double start_heading, std::size_t steps, std::uint64_t seed,
                                        std::vector<double>* headings = nullptr) {
  if (Status st = robot.set("start_heading", fmt::format("{}", start_heading)); !st.ok()) return st;
  robot.reset(seed);
  const HordeSpec& spec = s.spec;
  const std::size_t n_sensors = robot.info().sensors.size();
  std::vector<double> readings(n_sensors), sums(n_sensors, 0.0), observation(s.robot_sensor.size()),
      signals(spec.signals.size()), probs(spec.actions.size());
  Random rng(derive_seed(seed, {2}));
  std::optional<FeatureSet> features;
  std::optional<ActionValues> values;
  if (control.snapshot) {
    features.emplace(control.snapshot->features);  // its IHT may grow
    Result<ActionValues> made = ActionValues::create(
        *features, spec.feature_sets[s.feature_set].shared, spec.actions.size());
    if (!made.ok()) return made.status();
    values.emplace(std::move(made).value());
  }
  SparseVector x(features ? features->max_active() : 0);
  int previous = kNoAction;
  for (std::size_t t = 0;; ++t) {
    robot.observe(readings);
    if (headings)
      headings->push_back(std::atan2(readings[s.mag_x], readings[s.mag_y]) * 180.0 /
                          std::numbers::pi);
    if (t > 0)
      for (std::size_t i = 0; i < n_sensors; ++i) sums[i] += readings[i];
    if (t == steps) break;
    std::size_t a = 0;
    if (control.snapshot) {
      s.fill(readings, observation, signals);
      features->compute(signals, previous, &x);
      a = values->greedy(x.view(), control.snapshot->w[control.weights]);
    } else if (control.constant >= 0) {
      a = static_cast<std::size_t>(control.constant);
    } else {
      biased_random_probabilities(previous, control.repeat, probs);
      a = rng.pick(probs);
    }
    robot.step(a);
    previous = static_cast<int>(a);
  }
  for (double& v : sums) v /= static_cast<double>(steps);
  return sums;
}

}  // namespace

Status evaluate(const Setup& s, const Plan& plan, const std::vector<Snapshot>& offpolicy,
                const std::vector<std::vector<Snapshot>>& onpolicy,
                const ExperimentOptions& options, Results* out) {
  const std::size_t n_demons = s.spec.demons.size();
  const std::size_t per_point = plan.start_headings.size() * plan.repetitions;
  struct Job {
    CurvePoint* point = nullptr;         // a learning-curve evaluation
    std::vector<double>* row = nullptr;  // a behaviour or upper-bound run: every demon's sensor
    Controller control;
    std::size_t demon = 0, slot = 0;
    double heading = 0.0;
    std::uint64_t seed = 0;
  };
  std::vector<Job> jobs;
  auto add_curve = [&](const std::string& phase, std::size_t demon, const Snapshot& snap) {
    out->curves.push_back({phase, demon, snap.step, std::vector<double>(per_point)});
  };
  for (const Snapshot& snap : offpolicy)
    for (std::size_t k = 0; k < n_demons; ++k) add_curve("off-policy", k, snap);
  std::vector<std::size_t> on_demons = plan.onpolicy_demons;
  if (on_demons.empty())
    for (std::size_t k = 0; k < n_demons; ++k) on_demons.push_back(k);
  for (std::size_t j = 0; j < onpolicy.size(); ++j)
    for (const Snapshot& snap : onpolicy[j]) add_curve("on-policy", on_demons[j], snap);
  // Jobs point into out->curves: built after it stops growing.
  std::size_t c = 0;
  auto add_jobs = [&](const Snapshot& snap, std::size_t weights, std::uint64_t tag) {
    CurvePoint& p = out->curves[c++];
    for (std::size_t h = 0; h < plan.start_headings.size(); ++h)
      for (std::size_t r = 0; r < plan.repetitions; ++r)
        jobs.push_back({.point = &p,
                        .control = {.snapshot = &snap, .weights = weights, .repeat = plan.repeat},
                        .demon = p.demon,
                        .slot = h * plan.repetitions + r,
                        .heading = plan.start_headings[h],
                        .seed = derive_seed(options.seed, {tag, p.demon, snap.step, h, r})});
  };
  for (const Snapshot& snap : offpolicy)
    for (std::size_t k = 0; k < n_demons; ++k) add_jobs(snap, k, 10);
  for (std::size_t j = 0; j < onpolicy.size(); ++j)
    for (const Snapshot& snap : onpolicy[j]) add_jobs(snap, 0, 11);

  out->random.assign(per_point, std::vector<double>(n_demons));
  for (std::size_t h = 0; h < plan.start_headings.size(); ++h)
    for (std::size_t r = 0; r < plan.repetitions; ++r)
      jobs.push_back({.row = &out->random[h * plan.repetitions + r],
                      .control = {.repeat = plan.repeat},
                      .heading = plan.start_headings[h],
                      .seed = derive_seed(options.seed, {12, h, r})});
  // The upper bound: each constant action from each of the oracle headings
  // (stopping there, or spinning on), the best of which a policy that first
  // had to turn could only approach.
  for (std::size_t a = 0; a < s.spec.actions.size(); ++a)
    for (std::size_t h = 0; h < plan.oracle_headings; ++h)
      out->oracle_label.push_back(
          fmt::format("{} from {}", s.spec.actions[a],
                      360.0 * static_cast<double>(h) / static_cast<double>(plan.oracle_headings)));
  out->oracle.assign(out->oracle_label.size(), std::vector<double>(n_demons));
  for (std::size_t a = 0, i = 0; a < s.spec.actions.size(); ++a)
    for (std::size_t h = 0; h < plan.oracle_headings; ++h, ++i)
      jobs.push_back(
          {.row = &out->oracle[i],
           .control = {.constant = static_cast<int>(a)},
           .heading = 360.0 * static_cast<double>(h) / static_cast<double>(plan.oracle_headings),
           .seed = derive_seed(options.seed, {13, a, h})});

  RunProgress ticker(options, kName, "evaluation runs", jobs.size() + n_demons,
                     std::chrono::seconds(5));
  RobotPool pool(s.robot);
  Status st = parallel_for(jobs.size(), worker_threads(options), [&](std::size_t i) -> Status {
    const Job& job = jobs[i];
    Result<std::unique_ptr<Robot>> robot = pool.acquire();
    if (!robot.ok()) return robot.status();
    Result<std::vector<double>> means =
        run_episode(s, *robot.value(), job.control, job.heading, plan.eval_steps, job.seed);
    pool.release(std::move(robot).value());
    if (!means.ok()) return means.status();
    if (job.point) {
      job.point->scores[job.slot] =
          normalise(s.cumulant_name[job.demon], means.value()[s.cumulant_sensor[job.demon]]);
    } else {
      for (std::size_t k = 0; k < n_demons; ++k)
        (*job.row)[k] = normalise(s.cumulant_name[k], means.value()[s.cumulant_sensor[k]]);
    }
    ticker.done();
    return Status::Ok();
  });
  if (!st.ok()) return st;
  // Figure 4: each final policy from the standard start (heading 0).
  out->traces.assign(n_demons, {});
  return parallel_for(n_demons, worker_threads(options), [&](std::size_t k) -> Status {
    Result<std::unique_ptr<Robot>> robot = pool.acquire();
    if (!robot.ok()) return robot.status();
    Result<std::vector<double>> means =
        run_episode(s, *robot.value(), {.snapshot = &offpolicy.back(), .weights = k}, 0.0,
                    plan.trace_steps, derive_seed(options.seed, {14, k}), &out->traces[k]);
    pool.release(std::move(robot).value());
    ticker.done();
    return means.ok() ? Status::Ok() : means.status();
  });
}

// Headings unwrapped into a continuous angle, so a spin climbs instead of

}  // namespace horde::experiments::spinning_control
