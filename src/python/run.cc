// horde.Horde.run: the run loop of `horde run` (horde/run/runner.h) from
// Python, on a simulated robot, a recorded log or a live robot. The loop runs
// in C++ without the GIL; what it keeps for Python (predictions, returns) is
// gathered in C++ arrays and handed over as numpy arrays at the end, so a step
// makes no Python object.
//
//   h = horde.Horde(builtin="critterbot.toml")
//   s = h.run(robot="critterbot", steps=3000, seed=1)
//   s["predictions"]          # (steps, demons) float64, the CLI's --out numbers
#include <fmt/format.h>
#include <pybind11/stl.h>
#include <signal.h>

#include <chrono>
#include <cmath>
#include <iostream>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "horde/engine/horde.h"
#include "horde/run/evaluation.h"
#include "horde/run/excursions.h"
#include "horde/run/observers.h"
#include "horde/run/runner.h"
#include "horde/run/sources.h"
#include "python/bindings.h"

namespace horde::python {
namespace {

// A std::vector handed to numpy without a copy: the array owns it.
template <typename T>
py::array to_numpy(std::vector<T>&& v, std::vector<py::ssize_t> shape) {
  auto* owned = new std::vector<T>(std::move(v));
  py::capsule owner(owned, [](void* p) { delete static_cast<std::vector<T>*>(p); });
  return py::array_t<T>(std::move(shape), owned->data(), owner);
}

// Each step's predictions of some demons, with its step and time.
class PredictionArrays final : public RunObserver {
 public:
  explicit PredictionArrays(std::vector<std::size_t> demons) : demons_(std::move(demons)) {}
  Status on_start(const RunStart& start) override {
    if (start.steps > 0) {
      values_.reserve(start.steps * demons_.size());
      steps_.reserve(start.steps);
      times_.reserve(start.steps);
    }
    return Status::Ok();
  }
  Status on_step(const RunStep& step) override {
    steps_.push_back(static_cast<std::int64_t>(step.t));
    times_.push_back(step.time);
    const std::span<const double> p = step.horde->predictions();
    for (std::size_t d : demons_)
      values_.push_back(step.has_state ? p[d] : std::numeric_limits<double>::quiet_NaN());
    return Status::Ok();
  }
  void hand_over(py::dict& out) {
    const auto n = static_cast<py::ssize_t>(steps_.size());
    out["predictions"] =
        to_numpy(std::move(values_), {n, static_cast<py::ssize_t>(demons_.size())});
    out["steps"] = to_numpy(std::move(steps_), {n});
    out["time"] = to_numpy(std::move(times_), {n});
  }

 private:
  std::vector<std::size_t> demons_;
  std::vector<double> values_;  // (steps x demons), row-major
  std::vector<std::int64_t> steps_;
  std::vector<double> times_;
};

// The online returns of some demons, as they close.
class ReturnArrays final : public RunObserver {
 public:
  ReturnArrays(const std::vector<std::size_t>& demons, std::size_t n_demons)
      : chosen_(n_demons, false) {
    for (std::size_t d : demons) chosen_[d] = true;
  }
  bool wants_returns() const override { return true; }
  void on_return(const CompletedReturn& r) override {
    if (!chosen_[r.demon]) return;
    demon_.push_back(static_cast<std::int64_t>(r.demon));
    t_.push_back(static_cast<std::int64_t>(r.t));
    closed_.push_back(static_cast<std::int64_t>(r.closed_at));
    prediction_.push_back(r.prediction);
    ret_.push_back(r.ret);
    weight_.push_back(r.weight);
  }
  py::dict hand_over() {
    const auto n = static_cast<py::ssize_t>(t_.size());
    py::dict d;
    d["demon"] = to_numpy(std::move(demon_), {n});
    d["t"] = to_numpy(std::move(t_), {n});
    d["closed_at"] = to_numpy(std::move(closed_), {n});
    d["prediction"] = to_numpy(std::move(prediction_), {n});
    d["return"] = to_numpy(std::move(ret_), {n});
    d["weight"] = to_numpy(std::move(weight_), {n});
    return d;
  }

 private:
  std::vector<bool> chosen_;
  std::vector<std::int64_t> demon_, t_, closed_;
  std::vector<double> prediction_, ret_, weight_;
};

// Lets Python's signal handlers run while the loop runs without the GIL:
// every 256 steps, once 100 ms have passed, it takes the GIL and calls
// PyErr_CheckSignals. A KeyboardInterrupt (or any exception a handler
// raises) is kept and the run asked to stop after this step; run() saves,
// then raises it again.
class SignalCheck final : public RunObserver {
 public:
  explicit SignalCheck(Runner& runner) : runner_(runner) {}
  Status on_step(const RunStep& /*step*/) override {
    if ((++steps_ & 255) != 0 || raised_) return Status::Ok();
    const auto now = std::chrono::steady_clock::now();
    if (now - last_ < std::chrono::milliseconds(100)) return Status::Ok();
    last_ = now;
    py::gil_scoped_acquire gil;
    if (PyErr_CheckSignals() != 0) {
      PyErr_Fetch(&type_, &value_, &traceback_);
      raised_ = true;
      runner_.request_stop(SIGINT);
    }
    return Status::Ok();
  }
  // With the GIL held: raises what a signal handler raised, if anything.
  void raise_if_any() {
    if (!raised_) return;
    raised_ = false;
    PyErr_Restore(type_, value_, traceback_);
    type_ = value_ = traceback_ = nullptr;
    throw py::error_already_set();
  }

 private:
  Runner& runner_;
  std::uint64_t steps_ = 0;
  std::chrono::steady_clock::time_point last_ = std::chrono::steady_clock::now();
  bool raised_ = false;
  PyObject *type_ = nullptr, *value_ = nullptr, *traceback_ = nullptr;  // owned until restored
};

bool truth(py::handle value) {
  const int t = PyObject_IsTrue(value.ptr());
  if (t < 0) throw py::error_already_set();
  return t != 0;
}

std::string optional_path(py::handle value) {
  return value.is_none() ? std::string() : path_of(value);
}

std::uint64_t count(py::handle value, std::string_view field) {
  const std::int64_t n = integer(value, field);
  if (n < 0)
    raise(PyExc_ValueError,
          fmt::format("{} = {} is out of range: expected an integer >= 0", field, n));
  return static_cast<std::uint64_t>(n);
}

// The demons to keep: names or indices, or None for those with output = true
// (what `horde run --out` writes).
std::vector<std::size_t> chosen_demons(const HordeSpec& spec, py::handle demons) {
  std::vector<std::string> names;
  std::vector<std::size_t> indices;
  if (!demons.is_none()) {
    if (PyUnicode_Check(demons.ptr()) || !py::isinstance<py::iterable>(demons))
      raise(PyExc_TypeError, "demons: expected a sequence of demon names or indices, or None");
    for (py::handle d : py::reinterpret_borrow<py::iterable>(demons)) {
      if (PyUnicode_Check(d.ptr())) {
        names.push_back(d.cast<std::string>());
        continue;
      }
      const std::int64_t i = integer(d, "demons");
      if (i < 0 || static_cast<std::size_t>(i) >= spec.demons.size())
        raise(PyExc_IndexError, fmt::format("demons: {} is out of range: the horde has {} demons",
                                            i, spec.demons.size()));
      names.push_back(spec.demons[static_cast<std::size_t>(i)].name);
    }
    if (names.empty()) return {};
  }
  auto r = select_demons(spec, names, "demons");
  if (!r.ok()) raise(PyExc_KeyError, r.status().message());
  return r.value();
}

py::dict summary_dict(const RunSummary& s, const StreamInfo& info) {
  py::dict d;
  d["rows"] = s.rows;
  d["learned_rows"] = s.learned_rows;
  d["resumed_at"] = s.resumed_at;
  d["seconds"] = s.seconds;
  d["steps_per_second"] = s.steps_per_second();
  d["ended_by_stream"] = s.ended_by_stream;
  d["checkpoint"] = s.checkpoint.empty() ? py::object(py::none()) : py::cast(s.checkpoint);
  py::dict c;
  c["observations"] = s.counters.observations;
  c["updates"] = s.counters.updates;
  c["skipped"] = s.counters.skipped;
  c["held"] = s.counters.held;
  c["frozen"] = s.counters.frozen;
  c["nonfinite"] = s.counters.nonfinite;
  c["clamped"] = s.counters.clamped;
  d["counters"] = c;
  py::dict st;
  st["observations"] = s.stream.observations;
  st["malformed"] = s.stream.malformed;
  st["missed_deadlines"] = s.stream.missed_deadlines;
  st["late_observations"] = s.stream.late_observations;
  d["stream"] = st;
  py::dict events;
  for (const auto& [name, n] : s.events) events[py::str(name)] = n;
  d["events"] = events;
  d["source"] = info.source;
  d["seed"] = info.seed;
  return d;
}

// The rollout evaluation's samples as arrays, and per demon its NRMSE over
// the run and (control demons) its greedy score.
py::dict evaluation_dict(const RolloutEvaluator& e, const HordeSpec& spec) {
  const std::vector<EvaluationSample>& s = e.samples();
  std::vector<std::int64_t> demon, step, length;
  std::vector<double> prediction, ret;
  std::vector<std::uint8_t> converged;
  for (const EvaluationSample& x : s) {
    demon.push_back(static_cast<std::int64_t>(x.demon));
    step.push_back(static_cast<std::int64_t>(x.step));
    length.push_back(x.length);
    prediction.push_back(x.prediction);
    ret.push_back(x.ret);
    converged.push_back(x.converged ? 1 : 0);
  }
  const auto n = static_cast<py::ssize_t>(s.size());
  py::dict d;
  d["demon"] = to_numpy(std::move(demon), {n});
  d["step"] = to_numpy(std::move(step), {n});
  d["prediction"] = to_numpy(std::move(prediction), {n});
  d["return"] = to_numpy(std::move(ret), {n});
  d["length"] = to_numpy(std::move(length), {n});
  d["converged"] = to_numpy(std::move(converged), {n}).attr("astype")("bool");
  py::dict nrmse, floor, score, why;
  for (std::size_t k = 0; k < spec.demons.size(); ++k) {
    nrmse[py::str(spec.demons[k].name)] = e.nrmse(k);
    floor[py::str(spec.demons[k].name)] = e.curves().floor(k);
    if (spec.demons[k].kind == DemonSpec::Kind::kControl)
      score[py::str(spec.demons[k].name)] = e.greedy_score(k);
    if (const std::string r = e.reason(k); !r.empty()) why[py::str(spec.demons[k].name)] = r;
  }
  d["nrmse"] = nrmse;
  d["floor"] = floor;
  d["greedy_score"] = score;
  d["not_evaluated"] = why;
  d["policies"] = e.policies();
  d["states"] = e.states();
  d["skipped"] = e.skipped();
  d["rollout_steps"] = e.rollout_steps();
  d["seconds"] = e.seconds();
  return d;
}

py::dict run(py::handle self, py::handle robot, py::handle log, py::handle live, py::handle steps,
             py::handle seed, py::handle settings, py::handle noise, py::handle checkpoint,
             py::handle every, py::handle resume, py::handle record, py::handle predictions,
             py::handle returns, py::handle demons, py::handle progress,
             py::handle behaviour_policy, py::handle evaluate, py::handle evaluate_budget,
             py::handle evaluate_horizon, py::handle excursions, py::handle excursion_probability,
             py::handle excursion_steps, py::handle recovery, py::handle excursion_csv) {
  const HordeHandle h = horde_handle(self);
  h.busy->check_idle();
  Horde& horde = *h.horde;
  // A copy: restoring a checkpoint (resume=) replaces the engine's state and
  // with it what horde.spec() refers to.
  const HordeSpec spec = horde.spec();

  // Every argument is read before anything changes: a bad one changes nothing.
  SourceOptions src;
  if (!robot.is_none()) src.robot = text_arg(robot, "robot");
  src.log = optional_path(log);
  if (!live.is_none()) src.live = text_arg(live, "live");
  if (!src.robot.empty() + !src.log.empty() + !src.live.empty() != 1)
    raise(PyExc_TypeError, "Horde.run(): give one source: robot=, log= or live=");
  src.steps = count(steps, "steps");
  src.seed = seed_number(seed, "seed");
  src.noise = number(noise, "noise");
  if (!(src.noise >= 0.0))
    raise(PyExc_ValueError, fmt::format("noise = {}: expected a number >= 0", src.noise));
  if (!src.robot.empty() && src.steps == 0)
    raise(PyExc_ValueError, "robot: needs steps=N (a simulator never ends by itself)");
  if (!settings.is_none()) {
    if (!PyDict_Check(settings.ptr()))
      raise(PyExc_TypeError, "settings: expected a dict of robot settings (name -> value)");
    for (const auto& [k, v] : py::reinterpret_borrow<py::dict>(settings))
      src.settings.emplace_back(py::str(k), py::str(v));
  }
  RunnerOptions options{.steps = src.steps,
                        .seed = src.seed,
                        .checkpoint_dir = optional_path(checkpoint),
                        .checkpoint_every = count(every, "every"),
                        .resume_dir = optional_path(resume),
                        .replay = !src.log.empty(),
                        .record = optional_path(record)};
  if (!behaviour_policy.is_none())
    options.behaviour_policy = text_arg(behaviour_policy, "behaviour_policy");
  if (!excursions.is_none()) {
    ExcursionOptions& x = options.excursions;
    x.policy = text_arg(excursions, "excursions");
    x.probability = number(excursion_probability, "excursion_probability");
    x.steps = count(excursion_steps, "excursion_steps");
    if (!py::isinstance<py::sequence>(recovery) || py::len(recovery) != 2)
      raise(PyExc_TypeError, "recovery: expected (MIN, MAX), two counts of steps");
    const py::sequence r = py::reinterpret_borrow<py::sequence>(recovery);
    x.recovery_min = count(r[0], "recovery MIN");
    x.recovery_max = count(r[1], "recovery MAX");
    x.csv = optional_path(excursion_csv);
    // The stream goes on through excursions and recoveries: steps= counts
    // the learned ones (the runner's limit), not the robot's.
    if (!src.robot.empty()) src.steps = 0;
  }
  if (options.checkpoint_every > 0 && options.checkpoint_dir.empty())
    raise(PyExc_ValueError, "every needs checkpoint=DIR");
  if (Status s = check_outputs_spare_log(src.log, {}, options.record); !s.ok()) raise_status(s);
  const bool want_predictions = truth(predictions);
  const bool want_returns = truth(returns);
  const bool show_progress = truth(progress);
  const std::vector<std::size_t> kept = chosen_demons(spec, demons);
  std::vector<std::string> warnings;
  options.warn = [&warnings](const std::string& m) { warnings.push_back(m); };

  EvaluationOptions eval{.every = count(evaluate, "evaluate"),
                         .budget = number(evaluate_budget, "evaluate_budget"),
                         .horizon = count(evaluate_horizon, "evaluate_horizon"),
                         .seed = src.seed,
                         .keep_samples = true};
  if (!(eval.budget >= 0.0) || !std::isfinite(eval.budget))
    raise(PyExc_ValueError,
          fmt::format("evaluate_budget = {}: expected a finite number >= 0", eval.budget));
  if (eval.every > 0 && src.robot.empty())
    raise(PyExc_ValueError,
          "evaluate: rollouts need a simulated robot (robot=NAME); a log or a live robot has "
          "only its counted returns (returns=True)");

  BusyScope busy(*h.busy);
  auto runner = value_or_raise(Runner::create(horde, std::move(options)), StatusContext::kFile);
  auto stream = value_or_raise(open_source(src, spec, runner->resumed_at()));
  auto evaluator = value_or_raise(evaluation_for(horde, *stream, eval));
  runner->set_state_hook(evaluator.get());
  PredictionArrays pred(kept);
  ReturnArrays rets(kept, spec.demons.size());
  ProgressLine line({.end_known = src.steps > 0 && src.log.empty(),
                     .live = !src.live.empty(),
                     .prefix = "Horde.run"});
  if (want_predictions) runner->add_observer(&pred);
  if (want_returns) runner->add_observer(&rets);
  if (show_progress) runner->add_observer(&line);
  SignalCheck signals(*runner);
  runner->add_observer(&signals);
  std::optional<Result<RunSummary>> result;
  {
    py::gil_scoped_release release;
    result.emplace(runner->run(*stream));
  }
  signals.raise_if_any();  // after the checkpoint was saved and the outputs flushed
  for (const std::string& w : warnings)
    if (PyErr_WarnEx(PyExc_RuntimeWarning, w.c_str(), 1) < 0) throw py::error_already_set();
  if (!result->ok()) raise_status(result->status());
  py::dict out = summary_dict(result->value(), stream->info());
  out["warnings"] = warnings;
  if (want_predictions || want_returns) {
    py::list names;
    for (std::size_t d : kept) names.append(spec.demons[d].name);
    out["demons"] = names;
  }
  if (want_predictions) pred.hand_over(out);
  if (want_returns) out["returns"] = rets.hand_over();
  if (evaluator) out["evaluation"] = evaluation_dict(*evaluator, spec);
  if (const Excursions* x = runner->excursions()) {
    py::dict d;
    d["excursions"] = x->excursions();
    d["excursion_steps"] = x->excursion_steps();
    d["recovery_steps"] = x->recovery_steps();
    d["samples"] = x->samples();
    py::dict nrmse;
    const EvaluationCurves& c = x->curves();
    for (std::size_t k : x->demons()) nrmse[py::str(spec.demons[k].name)] = c.nrmse(k);
    d["nrmse"] = nrmse;
    d["summary"] = x->summary_text(horde);
    out["excursions"] = d;
  }
  return out;
}

constexpr const char* kRunDoc =
    R"(run(*, robot=None, log=None, live=None, steps=0, seed=1, settings=None, noise=1.0,
    checkpoint=None, every=0, resume=None, record=None, predictions=True,
    returns=False, demons=None, progress=False, behaviour_policy=None,
    evaluate=0, evaluate_budget=8.0, evaluate_horizon=0, excursions=None,
    excursion_probability=0.01, excursion_steps=100, recovery=(100, 200),
    excursion_csv=None) -> dict

Runs the horde on one stream as `horde run` does (docs/run.md): a simulated
robot (robot=NAME, steps=N required; its action set and time step fitted to
the horde file, settings={"floor": "wood"}), a recorded sensorimotor log
(log=PATH) or a live robot (live="tcp://HOST:PORT"). The behaviour is the
file's [behaviour] policy (or behaviour_policy=NAME), sampled from a generator
seeded by seed; a log's own actions are taken. checkpoint=DIR saves
DIR/horde.ckpt at the end (and every `every` steps, and after an error);
resume=DIR restores it first (a log: the rows it has seen are skipped);
record=PATH records the stream as a log that replays bit for bit.

Returns a dict: rows, learned_rows, resumed_at, seconds, steps_per_second,
ended_by_stream, checkpoint, counters (observations, updates, skipped, held,
frozen, nonfinite, clamped), stream (observations, malformed,
missed_deadlines, late_observations), events, source, seed, warnings; with
predictions=True, "predictions" (steps x demons, float64; NaN for a skipped
observation), "steps", "time" and "demons" (the columns: demons=, else those
with output = true, as `horde run --out` writes); with returns=True,
"returns": arrays demon, t, closed_at, prediction, return, weight; with
evaluate=N on a simulated robot, rollout evaluation every N steps
(docs/run.md, "Rollout evaluation"; at most evaluate_budget rollout steps per
step, rollouts of at most evaluate_horizon steps): "evaluation", a dict of
arrays demon, step, prediction, return, length, converged (one row per demon
and evaluation state), and nrmse, floor (the NRMSE a perfect predictor would have: the spread
of repeated rollouts), greedy_score and not_evaluated by demon
name, policies, states, skipped, rollout_steps, seconds. With
excursions=POLICY (a simulated or live robot), the excursion method
(docs/run.md, "Excursions"): with probability excursion_probability per
learned step the run follows POLICY for at most excursion_steps steps, then
the behaviour for recovery=(MIN, MAX) steps, neither learned from; steps=
counts learned steps; "excursions": excursions, excursion_steps,
recovery_steps, samples, nrmse by demon, summary (and every sample in
excursion_csv).
Errors are the CLI's messages as exceptions; the GIL is released meanwhile.
A KeyboardInterrupt (Ctrl-C) stops the run after a whole step: the
checkpoint is saved (with checkpoint=DIR) and the KeyboardInterrupt is then
raised again.)";

}  // namespace

void add_run(py::module_& m) {
  py::object cls = m.attr("Horde");
  py::setattr(
      cls, "run",
      py::cpp_function(
          &run, py::name("run"), py::is_method(cls),
          py::sibling(py::getattr(cls, "run", py::none())), py::kw_only(),
          py::arg("robot") = py::none(), py::arg("log") = py::none(), py::arg("live") = py::none(),
          py::arg("steps") = 0, py::arg("seed") = 1, py::arg("settings") = py::none(),
          py::arg("noise") = 1.0, py::arg("checkpoint") = py::none(), py::arg("every") = 0,
          py::arg("resume") = py::none(), py::arg("record") = py::none(),
          py::arg("predictions") = true, py::arg("returns") = false, py::arg("demons") = py::none(),
          py::arg("progress") = false, py::arg("behaviour_policy") = py::none(),
          py::arg("evaluate") = 0, py::arg("evaluate_budget") = 8.0,
          py::arg("evaluate_horizon") = 0, py::arg("excursions") = py::none(),
          py::arg("excursion_probability") = 0.01, py::arg("excursion_steps") = 100,
          py::arg("recovery") = py::make_tuple(100, 200), py::arg("excursion_csv") = py::none(),
          kRunDoc));
}

}  // namespace horde::python
