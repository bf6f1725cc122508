// Rollout evaluation: see evaluation.h. At an evaluation state the robot's
// snapshot is taken once; each distinct target policy is rolled out from it
// (the robot restored before each), with the probe giving the signals, the
// policies and, where needed, the demons' values along the rollout.
#include "horde/run/evaluation.h"

#include <fmt/format.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <functional>
#include <limits>
#include <mutex>
#include <stdexcept>
#include <system_error>
#include <thread>

#include "horde/engine/probe.h"
#include "horde/features/feature_set.h"
#include "horde/run/observers.h"
#include "horde/run/rollout_returns.h"
#include "horde/util/argmax.h"
#include "horde/util/random.h"

namespace horde {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// One distinct target policy: a policy of the spec, or the greedy policy of
// a control demon in its own action values.
struct RolloutPolicy {
  std::size_t policy = kNone;  // an index of spec.policies
  std::size_t greedy = kNone;  // a control demon
  std::string name;
  bool needs_values = false;        // the probe must compute the demons' values
  bool stochastic = false;          // repeated rollouts from one state can differ
  std::vector<std::size_t> demons;  // those that follow it
};

// What one rollout thread owns: a robot (the stream's own for the first, a
// replica restored from the same snapshot for the others), a probe, and each
// policy's returns compiled against that probe.
struct Worker {
  Robot* robot = nullptr;
  std::unique_ptr<Robot> replica;
  std::unique_ptr<HordeProbe> probe;
  std::vector<PolicyReturns> returns;  // (policies)
  std::vector<double> robot_sensors, obs, probs;
};

// One rollout of an evaluation state, kept until all of the state's rollouts
// are done, so that they are recorded in one order whichever thread ran them.
struct Task {
  std::size_t policy = 0;
  std::uint32_t repeat = 0;
  std::uint64_t steps = 0;
  std::vector<double> ret;  // per demon of the policy
  std::vector<std::uint32_t> length;
  std::vector<std::uint8_t> converged;
};

}  // namespace

struct RolloutEvaluator::Impl {
  const Horde* horde = nullptr;
  Robot* robot = nullptr;
  EvaluationOptions options;
  std::vector<RolloutPolicy> policies;
  std::vector<Worker> workers;
  std::vector<Task> tasks;                 // every (policy, repeat) of one state
  std::vector<std::size_t> order;          // the tasks, longest (last time) first
  std::vector<std::size_t> sensor_column;  // horde sensor -> robot sensor
  std::vector<std::size_t> robot_action;   // horde action -> robot action
  std::vector<double> predictions;
  std::uint64_t horizon = 0;
  double epsilon = 1e-3;
  EvaluationCurves curves;
  std::uint64_t window = 0;  // steps per window now (doubled on each merge)
  std::uint64_t first_t = 0, last_t = 0;
  bool started = false;
  std::uint64_t n_states = 0, n_skipped = 0, n_rollout_steps = 0;
  double secs = 0.0;
  std::unique_ptr<BufferedFile> csv;
  std::vector<EvaluationSample> samples;
  std::vector<double> first_returns;  // (n_demons) the sample rollout's G, for repeats

  void record(std::size_t k, std::uint64_t t, double prediction, double g, std::uint32_t length,
              bool converged);
  std::size_t window_for(std::uint64_t t);
  Status add_worker(Robot* on, std::unique_ptr<Robot> replica);
  void rollout(Worker& w, Task& task, std::uint64_t t, const RobotSnapshot& snapshot);
  void record_task(const Task& task, std::uint64_t t);
};

RolloutEvaluator::RolloutEvaluator(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
RolloutEvaluator::~RolloutEvaluator() = default;

Result<std::unique_ptr<RolloutEvaluator>> RolloutEvaluator::create(const Horde& horde, Robot& robot,
                                                                   EvaluationOptions options) {
  if (!(options.budget >= 0.0) || !std::isfinite(options.budget))
    return Status::InvalidArgument(
        fmt::format("evaluation budget must be a finite number >= 0, got {}", options.budget));
  auto m = std::make_unique<Impl>();
  m->horde = &horde;
  m->robot = &robot;
  m->options = options;
  const HordeSpec& spec = horde.spec();
  m->horizon = options.horizon > 0 ? options.horizon : spec.engine.return_horizon;
  if (m->horizon == 0) m->horizon = 10000;
  m->epsilon = spec.engine.return_epsilon;
  const RobotInfo& ri = robot.info();
  for (const std::string& s : horde.sensors()) {
    std::size_t c = 0;
    while (c < ri.sensors.size() && ri.sensors[c].name != s) ++c;
    if (c == ri.sensors.size())
      return Status::InvalidArgument(
          fmt::format("rollout evaluation: {} reads sensor \"{}\", which the {} robot lacks",
                      spec.file, s, ri.name));
    m->sensor_column.push_back(c);
  }
  const std::vector<std::string>& acts = robot.action_set().actions;
  for (const std::string& a : spec.actions) {
    const auto it = std::find(acts.begin(), acts.end(), a);
    if (it == acts.end())
      return Status::InvalidArgument(
          fmt::format("rollout evaluation: {} has action \"{}\", which the {} robot's action "
                      "set {} lacks",
                      spec.file, a, ri.name, robot.action_set().name));
    m->robot_action.push_back(static_cast<std::size_t>(it - acts.begin()));
  }
  // The distinct rollout policies and the demons that follow each.
  std::vector<std::vector<std::size_t>> members;
  for (std::size_t d = 0; d < spec.demons.size(); ++d) {
    const DemonSpec& ds = spec.demons[d];
    const bool control = ds.kind == DemonSpec::Kind::kControl;
    std::size_t r = 0;
    for (; r < m->policies.size(); ++r)
      if (control ? m->policies[r].greedy == d : m->policies[r].policy == ds.policy) break;
    if (r == m->policies.size()) {
      RolloutPolicy p;
      if (control) {
        p.greedy = d;
        p.name = "greedy in " + ds.name;
        p.needs_values = true;
      } else {
        p.policy = ds.policy;
        p.name = spec.policies[ds.policy].name;
        const PolicySpec& ps = spec.policies[ds.policy];
        const PolicySpec::Kind kind = ps.kind;
        p.needs_values = kind != PolicySpec::Kind::kFixed && kind != PolicySpec::Kind::kFormula;
        // Deterministic: a fixed action or plain greedy. A formula, softmax or
        // epsilon-greedy policy may choose differently on a second rollout.
        p.stochastic = kind == PolicySpec::Kind::kFormula || kind == PolicySpec::Kind::kSoftmax ||
                       (kind == PolicySpec::Kind::kEpsilonGreedy && ps.epsilon > 0.0) ||
                       (kind == PolicySpec::Kind::kFixed &&
                        std::none_of(ps.probabilities.begin(), ps.probabilities.end(),
                                     [](double x) { return x == 1.0; }));
      }
      m->policies.push_back(std::move(p));
      members.emplace_back();
    }
    members[r].push_back(d);
    // A question that reads demons' values needs them along the rollout.
    if (!ds.depends_on.empty()) m->policies[r].needs_values = true;
  }
  for (std::size_t r = 0; r < m->policies.size(); ++r) {
    m->policies[r].demons = members[r];
    const std::uint32_t n =
        m->policies[r].stochastic ? std::max<std::uint32_t>(options.repeats, 1) : 1;
    for (std::uint32_t rep = 0; rep < n; ++rep) {
      const std::size_t k = members[r].size();
      m->tasks.push_back(Task{.policy = r,
                              .repeat = rep,
                              .ret = std::vector<double>(k),
                              .length = std::vector<std::uint32_t>(k),
                              .converged = std::vector<std::uint8_t>(k)});
    }
  }
  for (std::size_t i = 0; i < m->tasks.size(); ++i) m->order.push_back(i);
  // Workers: the stream's robot, then replicas (a robot of the same
  // configuration takes the snapshot as well as the robot it came from).
  if (Status s = m->add_worker(&robot, nullptr); !s.ok()) return s;
  for (std::size_t i = 1; i < std::max<std::size_t>(options.threads, 1); ++i) {
    auto replica = make_robot(ri.name, {.time_step = robot.time_step(),
                                        .action_set = robot.action_set().name,
                                        .noise = robot.noise()});
    if (!replica.ok() || replica.value()->configuration() != robot.configuration()) break;
    Robot* r = replica.value().get();
    if (Status s = m->add_worker(r, std::move(replica).value()); !s.ok()) return s;
  }
  m->predictions.resize(spec.demons.size());
  EvaluationCurves& c = m->curves;
  c.n_demons = spec.demons.size();
  c.total_n.assign(c.n_demons, 0.0);
  c.total_ret.assign(c.n_demons, 0.0);
  c.total_ret2.assign(c.n_demons, 0.0);
  c.cut.assign(c.n_demons, 0);
  c.floor_n.assign(c.n_demons, 0.0);
  c.floor_sum.assign(c.n_demons, 0.0);
  m->first_returns.resize(spec.demons.size());
  m->window = std::max<std::uint64_t>(options.every, 1) * 10;
  if (!options.csv.empty()) {
    m->csv = std::make_unique<BufferedFile>(options.csv);
    auto opened = m->csv->open(false);
    if (!opened.ok()) return opened.status();
    m->csv->buffer() += "demon,step,prediction,return,length,converged\n";
  }
  return std::unique_ptr<RolloutEvaluator>(new RolloutEvaluator(std::move(m)));
}

std::size_t RolloutEvaluator::Impl::window_for(std::uint64_t t) {
  EvaluationCurves& c = curves;
  const std::uint64_t end = (t / window + 1) * window - 1;
  if (!c.window_end.empty() && c.window_end.back() >= t) return c.window_end.size() - 1;
  if (c.window_end.size() == EvaluationCurves::kMaxWindows) {
    // Merge adjacent pairs: memory stays bounded on a run of any length.
    const std::size_t n = c.n_demons, w = c.window_end.size();
    for (std::size_t i = 0; i < w / 2; ++i) {
      c.window_end[i] = c.window_end[2 * i + 1];
      for (std::vector<double>* v : {&c.n, &c.sse, &c.sum_ret, &c.sum_ret2})
        for (std::size_t k = 0; k < n; ++k)
          (*v)[i * n + k] = (*v)[2 * i * n + k] + (*v)[(2 * i + 1) * n + k];
    }
    c.window_end.resize(w / 2);
    for (std::vector<double>* v : {&c.n, &c.sse, &c.sum_ret, &c.sum_ret2}) v->resize(w / 2 * n);
    window *= 2;
    return window_for(t);
  }
  c.window_end.push_back(end);
  for (std::vector<double>* v : {&c.n, &c.sse, &c.sum_ret, &c.sum_ret2})
    v->resize(c.window_end.size() * c.n_demons, 0.0);
  return c.window_end.size() - 1;
}

void RolloutEvaluator::Impl::record(std::size_t k, std::uint64_t t, double prediction, double g,
                                    std::uint32_t length, bool converged) {
  if (csv) {
    fmt::format_to(std::back_inserter(csv->buffer()), "{},{},{:.9g},{:.9g},{},{}\n",
                   horde->spec().demons[k].name, t, prediction, g, length, converged ? 1 : 0);
  }
  if (options.keep_samples)
    samples.push_back({.step = t,
                       .demon = k,
                       .prediction = prediction,
                       .ret = g,
                       .length = length,
                       .converged = converged});
  if (!converged) {
    ++curves.cut[k];
    return;
  }
  curves.total_n[k] += 1;
  curves.total_ret[k] += g;
  curves.total_ret2[k] += g * g;
  // A frozen demon has no prediction: its return still counts for the
  // normaliser, not in the windows.
  if (!std::isfinite(prediction)) return;
  const std::size_t i = window_for(t) * curves.n_demons + k;
  curves.n[i] += 1;
  curves.sse[i] += (prediction - g) * (prediction - g);
  curves.sum_ret[i] += g;
  curves.sum_ret2[i] += g * g;
}

Status RolloutEvaluator::Impl::add_worker(Robot* on, std::unique_ptr<Robot> replica) {
  Worker w;
  w.robot = on;
  w.replica = std::move(replica);
  auto probe = HordeProbe::create(*horde);
  if (!probe.ok()) return probe.status();
  w.probe = std::move(probe).value();
  for (const RolloutPolicy& r : policies) {
    auto pr = PolicyReturns::create(horde->spec(), r.demons, w.probe->signals(), w.probe->values());
    if (!pr.ok()) return pr.status();
    w.returns.push_back(std::move(pr).value());
  }
  w.robot_sensors.resize(on->info().sensors.size());
  w.obs.resize(horde->sensors().size());
  w.probs.resize(horde->spec().actions.size());
  workers.push_back(std::move(w));
  return Status::Ok();
}

void RolloutEvaluator::Impl::rollout(Worker& w, Task& task, std::uint64_t t,
                                     const RobotSnapshot& snapshot) {
  const RolloutPolicy& r = policies[task.policy];
  // The snapshot fits every worker's robot (one configuration, checked when
  // the replicas were made); a refusal would roll out from elsewhere.
  if (Status s = w.robot->restore(snapshot); !s.ok()) throw std::runtime_error(s.message());
  w.probe->reset(*horde);  // S_t, with the horde's tables and held readings
  // Its own generator per state, policy and repeat: the actions of a
  // rollout depend neither on which states were skipped for the budget nor
  // on which thread runs it.
  Random rng(derive_seed(options.seed, {t, task.policy, task.repeat}));
  PolicyReturns& ret = w.returns[task.policy];
  ret.start();
  std::uint64_t steps = 0;
  while (ret.open() && steps < horizon) {
    // A_{t+j} from the target at S_{t+j}.
    std::size_t a = 0;
    if (r.greedy != kNone) {
      a = argmax(w.probe->action_values(r.greedy));
    } else {
      w.probe->policy(r.policy, w.probs);
      a = sample_index(w.probs, rng.uniform());
    }
    w.robot->step(robot_action[a]);
    ++steps;
    w.robot->observe(w.robot_sensors);
    for (std::size_t i = 0; i < w.obs.size(); ++i) w.obs[i] = w.robot_sensors[sensor_column[i]];
    if (!w.probe->observe(w.obs, static_cast<int>(a), r.needs_values)) {
      ret.stop();  // a missing reading: the returns cannot be completed
      break;
    }
    ret.step(epsilon);
  }
  task.steps = steps;
  for (std::size_t i = 0; i < r.demons.size(); ++i) {
    task.ret[i] = ret.ret(i);
    task.length[i] = ret.length(i);
    task.converged[i] = ret.converged(i) ? 1 : 0;
  }
}

void RolloutEvaluator::Impl::record_task(const Task& task, std::uint64_t t) {
  n_rollout_steps += task.steps;
  const std::vector<std::size_t>& demons = policies[task.policy].demons;
  for (std::size_t i = 0; i < demons.size(); ++i) {
    const std::size_t k = demons[i];
    const bool converged = task.converged[i] != 0;
    if (task.repeat == 0) {
      record(k, t, predictions[k], task.ret[i], task.length[i], converged);
      first_returns[k] = converged ? task.ret[i] : kNaN;
    } else if (converged && std::isfinite(first_returns[k])) {
      const double d = task.ret[i] - first_returns[k];
      curves.floor_n[k] += 1;
      curves.floor_sum[k] += 0.5 * d * d;
    }
  }
}

Status RolloutEvaluator::at_state(const Horde& horde, std::uint64_t t) {
  Impl& m = *impl_;
  const EvaluationOptions& o = m.options;
  if (o.every == 0 || t < o.first || (t - o.first) % o.every != 0) return Status::Ok();
  if (!m.started) {
    m.started = true;
    m.first_t = t;
  }
  m.last_t = t;
  // The budget counts steps, never time: the same run evaluates the same
  // states on any machine.
  const double allowed = o.budget * static_cast<double>(t - m.first_t + o.every);
  if (static_cast<double>(m.n_rollout_steps) > allowed) {
    ++m.n_skipped;
    return Status::Ok();
  }
  const auto t0 = std::chrono::steady_clock::now();
  const std::span<const double> v = horde.values();
  std::copy(v.begin(), v.end(), m.predictions.begin());
  const RobotSnapshot snapshot = m.robot->snapshot();
  // The rollouts of this state, over the workers: each takes the next task
  // (the longest first, by the last state's lengths), and the results are
  // recorded in task order, so they do not depend on the threads.
  std::atomic<std::size_t> next{0};
  std::mutex failed;  // taken only when a rollout fails
  std::string error;
  auto work = [&](Worker& w) {
    for (std::size_t i; (i = next.fetch_add(1)) < m.tasks.size();) {
      // A physics error (MuJoCo's, thrown from its error callback) ends the
      // evaluation like the run's own: as an error, never across a thread.
      try {
        m.rollout(w, m.tasks[m.order[i]], t, snapshot);
      } catch (const std::exception& e) {
        const std::lock_guard<std::mutex> lock(failed);
        if (error.empty()) error = e.what();
        next = m.tasks.size();
      }
    }
  };
  if (m.workers.size() == 1) {
    work(m.workers[0]);
  } else {
    std::vector<std::thread> threads;
    for (std::size_t i = 1; i < m.workers.size(); ++i) {
      // A thread that cannot be started leaves its tasks to the others.
      try {
        threads.emplace_back(work, std::ref(m.workers[i]));
      } catch (const std::system_error&) {
        break;
      }
    }
    work(m.workers[0]);
    for (std::thread& th : threads) th.join();
  }
  if (!error.empty()) {
    (void)m.robot->restore(snapshot);
    return Status::IOError(
        fmt::format("rollout evaluation at step {}: {}: {}", t, m.robot->info().name, error));
  }
  for (const Task& task : m.tasks) m.record_task(task, t);
  std::stable_sort(m.order.begin(), m.order.end(), [&m](std::size_t a, std::size_t b) {
    return m.tasks[a].steps > m.tasks[b].steps;
  });
  Status status;
  if (Status s = m.robot->restore(snapshot); !s.ok()) return s;
  ++m.n_states;
  if (m.csv && status.ok()) status = m.csv->maybe_flush();
  m.secs += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return status;
}

Status RolloutEvaluator::finish() { return impl_->csv ? impl_->csv->close() : Status::Ok(); }

const EvaluationOptions& RolloutEvaluator::options() const { return impl_->options; }
const EvaluationCurves& RolloutEvaluator::curves() const { return impl_->curves; }

std::string RolloutEvaluator::reason(std::size_t k) const {
  const Impl& m = *impl_;
  const EvaluationCurves& c = m.curves;
  if (m.n_states == 0) return "no evaluation state reached";
  if (c.total_n[k] == 0 && c.cut[k] > 0)
    return fmt::format("every rollout ({}) cut at the horizon of {} steps", c.cut[k], m.horizon);
  if (c.total_n[k] == 0) return "no rollout return (a signal went missing)";
  if (m.horde->frozen(k)) return fmt::format("frozen at step {}", m.horde->frozen_at(k));
  if (!std::isfinite(c.normaliser(k))) return "its rollout returns do not vary";
  return "";
}

double RolloutEvaluator::greedy_score(std::size_t k) const {
  const Impl& m = *impl_;
  const EvaluationCurves& c = m.curves;
  if (m.horde->spec().demons[k].kind != DemonSpec::Kind::kControl || c.window_end.empty())
    return kNaN;
  const std::uint64_t span = m.last_t - m.first_t;
  const std::uint64_t from = m.last_t - span / 10;
  double n = 0.0, sum = 0.0;
  for (std::size_t w = 0; w < c.window_end.size(); ++w) {
    if (c.window_end[w] < from) continue;
    const std::size_t i = w * c.n_demons + k;
    n += c.n[i];
    sum += c.sum_ret[i];
  }
  return n > 0 ? sum / n : kNaN;
}

const std::vector<EvaluationSample>& RolloutEvaluator::samples() const { return impl_->samples; }

double RolloutEvaluator::nrmse(std::size_t k) const { return impl_->curves.nrmse(k); }

std::vector<std::string> RolloutEvaluator::policies() const {
  std::vector<std::string> out;
  for (const RolloutPolicy& r : impl_->policies) out.push_back(r.name);
  return out;
}

std::uint64_t RolloutEvaluator::states() const { return impl_->n_states; }
std::uint64_t RolloutEvaluator::skipped() const { return impl_->n_skipped; }
std::uint64_t RolloutEvaluator::rollout_steps() const { return impl_->n_rollout_steps; }
double RolloutEvaluator::seconds() const { return impl_->secs; }

Result<std::unique_ptr<RolloutEvaluator>> evaluation_for(const Horde& horde, Stream& stream,
                                                         const EvaluationOptions& options) {
  Robot* robot = stream.simulator();
  if (robot == nullptr || options.every == 0) return std::unique_ptr<RolloutEvaluator>();
  return RolloutEvaluator::create(horde, *robot, options);
}

}  // namespace horde
