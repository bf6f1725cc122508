// The simulated robots (horde/robots/robot.h) as environments with the
// gymnasium conventions, without importing gymnasium:
//
//   env = horde.make_env("critterbot", seed=1, action_set="drive", max_steps=1000)
//   obs, info = env.reset(seed=1)
//   obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
//
// The reward is 0, or a formula over the sensors in the horde file's syntax
// ("light0 / 1023"), or a Python callable of the observation.
#include <fmt/format.h>
#include <pybind11/stl.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "horde/questions/compiled_expression.h"
#include "horde/robots/robot.h"
#include "python/bindings.h"
#include "questions/loader.h"

namespace horde::python {
namespace {

// gymnasium's Discrete(n): actions 0 .. n-1, with their names.
class DiscreteSpace {
 public:
  DiscreteSpace(std::vector<std::string> names, std::uint64_t seed)
      : names_(std::move(names)), rng_(seed) {}
  std::size_t n() const { return names_.size(); }
  const std::vector<std::string>& names() const { return names_; }
  std::size_t sample() {
    return std::uniform_int_distribution<std::size_t>(0, names_.size() - 1)(rng_);
  }
  void seed(std::uint64_t s) { rng_.seed(s); }
  bool contains(py::handle a) const {
    if (PyUnicode_Check(a.ptr()))
      return std::find(names_.begin(), names_.end(), a.cast<std::string>()) != names_.end();
    if (!PyIndex_Check(a.ptr()) || PyBool_Check(a.ptr())) return false;
    const std::int64_t i = integer(a, "action");
    return i >= 0 && static_cast<std::size_t>(i) < names_.size();
  }

 private:
  std::vector<std::string> names_;
  std::mt19937_64 rng_;
};

// gymnasium's Box(low, high, shape, float64): one reading per sensor.
class BoxSpace {
 public:
  BoxSpace(const RobotInfo& info, std::uint64_t seed) : rng_(seed) {
    for (const SensorInfo& s : info.sensors) {
      names_.push_back(s.name);
      units_.push_back(s.unit);
      low_.push_back(s.min);
      high_.push_back(s.max);
    }
  }
  py::tuple shape() const { return py::make_tuple(low_.size()); }
  py::array low() const {
    return py::array_t<double>(static_cast<py::ssize_t>(low_.size()), low_.data());
  }
  py::array high() const {
    return py::array_t<double>(static_cast<py::ssize_t>(high_.size()), high_.data());
  }
  const std::vector<std::string>& names() const { return names_; }
  const std::vector<std::string>& units() const { return units_; }
  py::array sample() {
    py::array_t<double> out(static_cast<py::ssize_t>(low_.size()));
    for (std::size_t i = 0; i < low_.size(); ++i)
      out.mutable_data()[i] = std::uniform_real_distribution<double>(low_[i], high_[i])(rng_);
    return out;
  }
  void seed(std::uint64_t s) { rng_.seed(s); }
  bool contains(py::handle x) const {
    const auto a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(x);
    if (!a || a.ndim() != 1 || static_cast<std::size_t>(a.size()) != low_.size()) {
      PyErr_Clear();
      return false;
    }
    for (std::size_t i = 0; i < low_.size(); ++i)
      if (!(a.data()[i] >= low_[i] && a.data()[i] <= high_[i])) return false;
    return true;
  }

 private:
  std::vector<std::string> names_, units_;
  std::vector<double> low_, high_;  // (n_sensors)
  std::mt19937_64 rng_;
};

py::dict info_dict(const RobotInfo& info) {
  py::dict d;
  d["name"] = info.name;
  d["description"] = info.description;
  py::list sensors;
  for (const SensorInfo& s : info.sensors) {
    py::dict e;
    e["name"] = s.name;
    e["unit"] = s.unit;
    e["min"] = s.min;
    e["max"] = s.max;
    e["noise"] = s.noise;
    e["description"] = s.description;
    sensors.append(e);
  }
  d["sensors"] = sensors;
  py::list sets;
  for (const ActionSet& a : info.action_sets) {
    py::dict e;
    e["name"] = a.name;
    e["actions"] = a.actions;
    e["description"] = a.description;
    sets.append(e);
  }
  d["action_sets"] = sets;
  d["time_steps"] = info.time_steps;
  py::list settings;
  for (const RobotSetting& s : info.settings) {
    py::dict e;
    e["name"] = s.name;
    e["values"] = s.values;
    e["initial"] = s.initial;
    e["description"] = s.description;
    settings.append(e);
  }
  d["settings"] = settings;
  return d;
}

// A setting's value as the robot takes it: text, with numbers written as
// Python writes them.
std::string setting_text(py::handle v) {
  if (PyUnicode_Check(v.ptr())) return v.cast<std::string>();
  if (PyBool_Check(v.ptr())) return v.cast<bool>() ? "true" : "false";
  return py::str(v);
}

// The reward as a formula over the sensors: the horde file's muParser syntax,
// bound once to the reading buffer.
class RewardFormula {
 public:
  RewardFormula(const std::string& text, const RobotInfo& info, std::vector<double>* readings) {
    namespace qi = questions_internal;
    std::vector<std::string> names;
    for (const SensorInfo& s : info.sensors) {
      spec_.signals.push_back(SignalSpec{.name = s.name, .sensor = s.name});
      names.push_back(s.name);
    }
    const qi::FormulaInfo f = qi::analyze_formula(text);
    if (!f.ok) raise(PyExc_ValueError, fmt::format("reward: formula \"{}\": {}", text, f.message));
    Expression e;
    e.text = text;
    if (f.variables.empty()) {
      e.kind = Expression::Kind::kConstant;
      e.value = f.value;
    } else {
      e.kind = Expression::Kind::kFormula;
      for (const auto& [name, position] : f.variables) {
        const std::size_t i = spec_.find_signal(name);
        if (i == kNone)
          raise(PyExc_ValueError,
                fmt::format("reward: formula \"{}\": unknown sensor \"{}\"{}; the {}'s sensors "
                            "are: {}",
                            text, name, qi::did_you_mean(name, names), info.name,
                            qi::name_list(names)));
        e.signals.push_back(i);
      }
    }
    compiled_ = value_or_raise(CompiledExpression::compile(e, spec_, *readings, {}));
  }
  double eval() const { return compiled_.eval(); }

 private:
  HordeSpec spec_;  // the sensors as signals, for the compiler's names
  CompiledExpression compiled_;
};

// The sensor that says an episode has ended (the Lego light seeker's goal);
// the other robots' worlds never end.
constexpr const char* kGoalSensor = "at_goal";
constexpr std::size_t kNoGoal = static_cast<std::size_t>(-1);

// Env.snapshot(): the robot's whole state and the episode's place in it.
// The spaces' samplers are not in it: rollouts from one snapshot under a
// random policy draw different actions.
struct EnvSnapshot {
  RobotSnapshot robot;
  std::uint64_t seed = 1;
  std::uint64_t episodes = 0;
  std::uint64_t steps = 0;
};

class PyEnv {
 public:
  PyEnv(const std::string& name, py::handle seed, py::handle action_set, py::handle time_step,
        double noise, py::handle settings, py::handle reward, py::handle max_steps) {
    RobotOptions o;
    seed_ = o.seed = static_cast<std::uint64_t>(integer(seed, "seed"));
    if (!action_set.is_none()) o.action_set = text_arg(action_set, "action_set");
    if (!time_step.is_none()) o.time_step = finite_number(time_step, "time_step");
    if (!(noise >= 0.0 && std::isfinite(noise)))
      raise(PyExc_ValueError, fmt::format("noise = {}: expected a finite number >= 0", noise));
    o.noise = noise;
    if (!settings.is_none()) {
      if (!PyDict_Check(settings.ptr()))
        raise(PyExc_TypeError, "settings: expected a dict of setting name -> value");
      for (const auto& [k, v] : py::reinterpret_borrow<py::dict>(settings))
        o.settings.emplace_back(py::str(k), setting_text(v));
    }
    robot_ = value_or_raise(make_robot(name, o));
    readings_.assign(robot_->info().sensors.size(), 0.0);
    const std::vector<SensorInfo>& sensors = robot_->info().sensors;
    for (std::size_t i = 0; i < sensors.size(); ++i)
      if (sensors[i].name == kGoalSensor) goal_ = i;
    action_space_ = std::make_unique<DiscreteSpace>(robot_->action_set().actions, seed_);
    observation_space_ = std::make_unique<BoxSpace>(robot_->info(), seed_);
    if (!max_steps.is_none()) {
      const std::int64_t m = integer(max_steps, "max_steps");
      if (m < 1)
        raise(PyExc_ValueError, fmt::format("max_steps = {}: expected an integer >= 1", m));
      max_steps_ = static_cast<std::uint64_t>(m);
    }
    if (PyUnicode_Check(reward.ptr())) {
      reward_text_ = reward.cast<std::string>();
      formula_ = std::make_unique<RewardFormula>(reward_text_, robot_->info(), &readings_);
    } else if (!reward.is_none()) {
      if (!PyCallable_Check(reward.ptr()))
        raise(PyExc_TypeError,
              "reward: expected None, a formula over the sensors (str) or a "
              "callable of the observation");
      reward_fn_ = py::reinterpret_borrow<py::object>(reward);
    }
  }

  py::tuple reset(py::handle seed) {
    BusyScope busy(busy_);  // first: a refused reset changes nothing, not even the seed
    if (!seed.is_none())
      seed_ = static_cast<std::uint64_t>(integer(seed, "seed"));
    else if (episodes_ > 0)
      ++seed_;  // a new episode of its own, repeatable from the first seed
    {
      py::gil_scoped_release release;
      robot_->reset(seed_);
    }
    ++episodes_;
    steps_ = 0;
    py::array obs = observe();
    return py::make_tuple(obs, info());
  }

  py::tuple step(py::handle action) {
    if (episodes_ == 0)
      raise(PyExc_RuntimeError, "call reset() before step(), as gymnasium requires");
    const std::size_t a = action_index(action);
    py::array obs;
    py::dict step_info;
    bool terminated = false;
    {
      // Busy from the step to its observation. The reward callable runs
      // after, free to use this env (and to let other threads in).
      BusyScope busy(busy_);
      {
        py::gil_scoped_release release;
        robot_->step(a);
      }
      ++steps_;
      obs = observe();
      step_info = info();
      terminated = goal_ != kNoGoal && readings_[goal_] > 0.5;
    }
    const bool truncated = max_steps_ > 0 && steps_ >= max_steps_;
    // Evaluated after the robot stepped (it is a function of the new
    // observation): a reward that raises leaves the step taken.
    const double r = reward(obs);
    return py::make_tuple(obs, r, terminated, truncated, step_info);
  }

  std::size_t action_index(py::handle action) const {
    const std::vector<std::string>& names = robot_->action_set().actions;
    if (PyUnicode_Check(action.ptr())) {
      const std::string name = action.cast<std::string>();
      const auto it = std::find(names.begin(), names.end(), name);
      if (it == names.end())
        raise(PyExc_ValueError,
              fmt::format("action \"{}\" is not in the {}'s action set \"{}\"{}: {}", name,
                          robot_->info().name, robot_->action_set().name,
                          questions_internal::did_you_mean(name, names),
                          questions_internal::name_list(names)));
      return static_cast<std::size_t>(it - names.begin());
    }
    const std::int64_t i = integer(action, "action");
    if (i < 0 || static_cast<std::size_t>(i) >= names.size())
      raise(PyExc_ValueError,
            fmt::format("action = {} is out of range: the action set \"{}\" has {} actions ({})", i,
                        robot_->action_set().name, names.size(),
                        questions_internal::name_list(names)));
    return static_cast<std::size_t>(i);
  }

  EnvSnapshot snapshot() const {
    busy_.check_idle();
    return {robot_->snapshot(), seed_, episodes_, steps_};
  }

  py::tuple restore(const EnvSnapshot& s) {
    BusyScope busy(busy_);
    if (Status st = robot_->restore(s.robot); !st.ok()) raise_status(st);
    seed_ = s.seed;
    episodes_ = s.episodes;
    steps_ = s.steps;
    py::array obs = observe();
    return py::make_tuple(obs, info());
  }

  void set(const std::string& name, py::handle value) {
    busy_.check_idle();
    if (Status s = robot_->set(name, setting_text(value)); !s.ok()) raise_status(s);
  }

  py::array picture(int width, int height) const {
    if (width < 1 || height < 1 || width > 4096 || height > 4096)
      raise(PyExc_ValueError,
            fmt::format("picture: {}x{}: expected 1 to 4096 pixels each way", width, height));
    std::vector<std::uint8_t> rgb;
    robot().picture(width, height, rgb);
    return py::array_t<std::uint8_t>(
        {static_cast<py::ssize_t>(height), static_cast<py::ssize_t>(width), py::ssize_t{3}},
        rgb.data());
  }

  py::dict counters() const {
    py::dict d;
    for (const auto& [name, n] : robot().counters()) d[py::str(name)] = n;
    return d;
  }

  // The robot, for everything that reads its state: refused while another
  // thread's reset() or step() runs without the GIL.
  const Robot& robot() const {
    busy_.check_idle();
    return *robot_;
  }
  DiscreteSpace& action_space() { return *action_space_; }
  BoxSpace& observation_space() { return *observation_space_; }
  std::uint64_t seed() const { return seed_; }
  std::uint64_t steps() const { return steps_; }
  py::object max_steps() const {
    return max_steps_ == 0 ? py::object(py::none()) : py::object(py::int_(max_steps_));
  }
  py::object reward_spec() const {
    if (formula_) return py::str(reward_text_);
    if (reward_fn_) return reward_fn_;
    return py::none();
  }

 private:
  py::array observe() {
    robot_->observe(readings_);
    return py::array_t<double>(static_cast<py::ssize_t>(readings_.size()), readings_.data());
  }

  double reward(py::handle obs) const {
    double r = 0.0;
    if (formula_) {
      r = formula_->eval();
      if (!std::isfinite(r))
        raise(PyExc_ValueError,
              fmt::format("reward = {}: the formula \"{}\" gave a non-finite reward", r,
                          reward_text_));
    } else if (reward_fn_) {
      r = finite_number(reward_fn_(obs), "reward");
    }
    return r;
  }

  py::dict info() const {
    py::dict d;
    d["time"] = robot_->time();
    d["step"] = steps_;
    d["seed"] = seed_;
    return d;
  }

  std::unique_ptr<Robot> robot_;
  std::vector<double> readings_;  // (n_sensors): the last observation, read by the formula
  std::unique_ptr<DiscreteSpace> action_space_;
  std::unique_ptr<BoxSpace> observation_space_;
  std::unique_ptr<RewardFormula> formula_;
  std::string reward_text_;
  py::object reward_fn_;
  std::uint64_t seed_ = 1;
  std::uint64_t episodes_ = 0;
  std::uint64_t steps_ = 0;      // steps since the last reset
  std::uint64_t max_steps_ = 0;  // 0: never truncated
  std::size_t goal_ = kNoGoal;   // the index of kGoalSensor, if the robot has it
  BusyFlag busy_{"Env"};         // set while reset() or step() runs the robot
};

}  // namespace

void add_robots(py::module_& m) {
  m.def(
      "robots", [] { return robot_names(); }, "The simulated robots' names.");
  m.def(
      "robot_info",
      [](const std::string& name) {
        return info_dict(value_or_raise(make_robot(name, {}))->info());
      },
      py::arg("name"),
      "What a robot is (as `horde robots NAME` prints it): sensors with units, ranges and "
      "noise, action sets, time steps, settings.");

  py::class_<DiscreteSpace>(m, "Discrete",
                            "A finite set of actions 0 .. n-1 (gymnasium's Discrete).")
      .def_property_readonly("n", &DiscreteSpace::n)
      .def_property_readonly("names", &DiscreteSpace::names)
      .def_property_readonly("start", [](const DiscreteSpace&) { return 0; })
      .def_property_readonly("shape", [](const DiscreteSpace&) { return py::tuple(); })
      .def("sample", &DiscreteSpace::sample, "A uniformly random action (seeded with the env).")
      .def("seed", &DiscreteSpace::seed, py::arg("seed"))
      .def("contains", &DiscreteSpace::contains, py::arg("action"))
      .def("__contains__", &DiscreteSpace::contains)
      .def("__repr__", [](const DiscreteSpace& s) { return fmt::format("Discrete({})", s.n()); });

  py::class_<BoxSpace>(m, "Box",
                       "The readings: one float64 per sensor in [low, high] (gymnasium's Box).")
      .def_property_readonly("shape", &BoxSpace::shape)
      .def_property_readonly("low", &BoxSpace::low)
      .def_property_readonly("high", &BoxSpace::high)
      .def_property_readonly("dtype", [](const BoxSpace&) { return py::dtype("float64"); })
      .def_property_readonly("names", &BoxSpace::names, "The sensors' names, in order.")
      .def_property_readonly("units", &BoxSpace::units)
      .def("sample", &BoxSpace::sample)
      .def("seed", &BoxSpace::seed, py::arg("seed"))
      .def("contains", &BoxSpace::contains, py::arg("x"))
      .def("__contains__", &BoxSpace::contains)
      .def("__repr__", [](const BoxSpace& s) {
        return fmt::format("Box({} sensors, float64)", s.names().size());
      });

  py::class_<EnvSnapshot>(m, "EnvSnapshot",
                          R"(The whole state of an Env's robot, from Env.snapshot().

Give it to Env.restore() of the same env, or of an env made with the same
robot, action set, time step, noise and camera, as often as needed: stepping
from there repeats, bit for bit, what stepping from where it was taken gave.
Copies (copy.copy) share the saved state, which never changes.)")
      .def_property_readonly(
          "time", [](const EnvSnapshot& s) { return s.robot.time(); },
          "Simulated seconds since the episode's reset, when it was taken.")
      .def_property_readonly(
          "steps", [](const EnvSnapshot& s) { return s.steps; }, "Steps since the reset.")
      .def_property_readonly(
          "seed", [](const EnvSnapshot& s) { return s.seed; }, "The episode's seed.")
      .def_property_readonly(
          "robot", [](const EnvSnapshot& s) { return s.robot.configuration(); },
          "The robot and configuration it fits, in words.")
      .def("__copy__", [](const EnvSnapshot& s) { return s; })
      .def("__deepcopy__", [](const EnvSnapshot& s, py::handle) { return s; })
      .def("__repr__", [](const EnvSnapshot& s) {
        return fmt::format("horde.EnvSnapshot({}, step {}, time {:g} s)", s.robot.configuration(),
                           s.steps, s.robot.time());
      });

  py::class_<PyEnv>(m, "Env", R"(A simulated robot as an environment with the gymnasium conventions.

Made by horde.make_env(). reset(seed=None) -> (obs, info); step(action) ->
(obs, reward, terminated, truncated, info). obs: one float64 per sensor, in
observation_space.names order. terminated is True when the robot reached its
goal (the Lego light seeker's at_goal sensor; the other robots' worlds never
end); truncated is True from step max_steps of an episode on.)")
      .def(
          "reset", [](PyEnv& e, py::handle seed, py::handle /*options*/) { return e.reset(seed); },
          py::kw_only(), py::arg("seed") = py::none(), py::arg("options") = py::none(),
          "Puts the robot at its start and reseeds its noise: with seed, that seed; without, the "
          "previous episode's seed + 1 (the first episode: make_env's seed).")
      .def("step", &PyEnv::step, py::arg("action"),
           "Holds the action (an index or a name of the action set) for one time step.")
      .def_property_readonly("action_space", &PyEnv::action_space,
                             py::return_value_policy::reference_internal)
      .def_property_readonly("observation_space", &PyEnv::observation_space,
                             py::return_value_policy::reference_internal)
      .def_property_readonly("sensor_names",
                             [](const PyEnv& e) {
                               std::vector<std::string> names;
                               for (const SensorInfo& s : e.robot().info().sensors)
                                 names.push_back(s.name);
                               return names;
                             })
      .def_property_readonly("action_names",
                             [](const PyEnv& e) { return e.robot().action_set().actions; })
      .def_property_readonly("action_set",
                             [](const PyEnv& e) { return e.robot().action_set().name; })
      .def_property_readonly("time_step", [](const PyEnv& e) { return e.robot().time_step(); })
      .def_property_readonly(
          "time", [](const PyEnv& e) { return e.robot().time(); },
          "Simulated seconds since the last reset.")
      .def_property_readonly("name", [](const PyEnv& e) { return e.robot().info().name; })
      .def_property_readonly("info", [](const PyEnv& e) { return info_dict(e.robot().info()); })
      .def_property_readonly("seed", &PyEnv::seed, "The seed of the current episode.")
      .def_property_readonly("steps", &PyEnv::steps, "Steps since the last reset.")
      .def_property_readonly("max_steps", &PyEnv::max_steps)
      .def_property_readonly("reward", &PyEnv::reward_spec)
      .def_property_readonly("metadata",
                             [](const PyEnv&) {
                               py::dict d;
                               d["render_modes"] = py::make_tuple("rgb_array");
                               return d;
                             })
      .def("snapshot", &PyEnv::snapshot,
           "The robot's whole state (MuJoCo's, the robot's own, its noise generator's) and the "
           "step count: an EnvSnapshot for restore().")
      .def("restore", &PyEnv::restore, py::arg("snapshot"),
           "Puts the robot back where snapshot() was taken and returns (obs, info) there. "
           "ValueError, the env unchanged, for a snapshot of another robot or configuration.")
      .def("set", &PyEnv::set, py::arg("name"), py::arg("value"),
           "Changes a setting at run time (env.info['settings'] lists them).")
      .def("counters", &PyEnv::counters, "Event counts since construction (physics resets, ...).")
      .def("picture", &PyEnv::picture, py::arg("width") = 320, py::arg("height") = 240,
           "An RGB picture of the robot in its arena, (height, width, 3) uint8.")
      .def(
          "render", [](const PyEnv& e) { return e.picture(320, 240); },
          "picture(320, 240): the 'rgb_array' render mode.")
      .def("close", [](PyEnv&) {})
      .def("__repr__", [](const PyEnv& e) {
        return fmt::format("horde.Env('{}', action_set='{}', time_step={:g}, {} sensors)",
                           e.robot().info().name, e.robot().action_set().name,
                           e.robot().time_step(), e.robot().info().sensors.size());
      });

  m.def(
      "make_env",
      [](const std::string& name, py::handle seed, py::handle action_set, py::handle time_step,
         double noise, py::handle settings, py::handle reward, py::handle max_steps) {
        return std::make_unique<PyEnv>(name, seed, action_set, time_step, noise, settings, reward,
                                       max_steps);
      },
      py::arg("name"), py::kw_only(), py::arg("seed") = 1, py::arg("action_set") = py::none(),
      py::arg("time_step") = py::none(), py::arg("noise") = 1.0, py::arg("settings") = py::none(),
      py::arg("reward") = py::none(), py::arg("max_steps") = py::none(),
      R"(A simulated robot as an environment (docs/python.md, docs/robots.md).

make_env(name, *, seed=1, action_set=None, time_step=None, noise=1.0,
         settings=None, reward=None, max_steps=None)

name: critterbot, kobuki, dynamixel or lego (horde.robots()). action_set,
time_step: one of the robot's (default its first). noise scales the sensor
noise (0: none). settings: {name: value} as `--set NAME=VALUE`. reward: None
(0), a formula over the sensors in the horde file's syntax ("light0 / 1023"),
or a callable of the observation. max_steps: truncate episodes there.)");
}

}  // namespace horde::python
