// horde.Horde: the engine (horde/engine/horde.h) built from a horde file (a
// path, its text, a built-in one, or a dict written out as TOML), fed one
// observation at a time from Python.
//
//   h = horde.Horde("examples/hordes/nexting.toml")
//   h.step({"ir0": 0.3, ...}, action="forward", behaviour_probability=0.2)
//   v = h.predictions()      # every demon, one numpy array
#include "horde/engine/horde.h"

#include <fmt/format.h>
#include <pybind11/stl.h>
#include <toml++/toml.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "horde/questions/horde_file.h"
#include "horde/run/shipped.h"
#include "python/bindings.h"
#include "questions/loader.h"

namespace horde::python {
namespace {

// ---- a horde file from a dict ----------------------------------------------------------

// Where a converted value goes: a key of a table, or the end of an array.
struct TomlSlot {
  toml::table* table = nullptr;
  std::string key = {};
  toml::array* array = nullptr;

  template <typename Node>
  void put(Node&& node) const {
    if (table != nullptr)
      table->insert_or_assign(key, std::forward<Node>(node));
    else
      array->push_back(std::forward<Node>(node));
  }
};

// Converts a Python value (dict, list, tuple, str, int, float, bool) to TOML.
void put_value(py::handle value, const std::string& where, const TomlSlot& slot) {
  if (PyBool_Check(value.ptr())) {
    slot.put(toml::value<bool>(value.cast<bool>()));
  } else if (PyLong_Check(value.ptr()) ||
             (!PyFloat_Check(value.ptr()) && PyIndex_Check(value.ptr()))) {
    slot.put(toml::value<std::int64_t>(integer(value, where)));
  } else if (PyFloat_Check(value.ptr())) {
    slot.put(toml::value<double>(value.cast<double>()));
  } else if (PyUnicode_Check(value.ptr())) {
    slot.put(toml::value<std::string>(value.cast<std::string>()));
  } else if (PyDict_Check(value.ptr())) {
    toml::table t;
    for (const auto& [k, v] : py::reinterpret_borrow<py::dict>(value)) {
      const std::string key = py::str(k);
      put_value(v, where + "." + key, TomlSlot{.table = &t, .key = key});
    }
    slot.put(std::move(t));
  } else if (PyList_Check(value.ptr()) || PyTuple_Check(value.ptr())) {
    toml::array a;
    std::size_t k = 0;
    for (py::handle v : py::reinterpret_borrow<py::iterable>(value))
      put_value(v, fmt::format("{}[{}]", where, k++), TomlSlot{.array = &a});
    slot.put(std::move(a));
  } else {
    raise(PyExc_TypeError,
          fmt::format("{}: a {} cannot be written in a horde file (expected a dict, list, str, "
                      "int, float or bool)",
                      where, std::string(py::str(value.get_type().attr("__name__")))));
  }
}

// The TOML text of a horde file given as nested dicts and lists, in the
// structure of docs/horde-file.md.
std::string horde_toml(py::handle spec) {
  if (!PyDict_Check(spec.ptr()))
    raise(PyExc_TypeError, "spec: expected a dict with the sections of a horde file");
  toml::table root;
  for (const auto& [k, v] : py::reinterpret_borrow<py::dict>(spec)) {
    const std::string key = py::str(k);
    put_value(v, key, TomlSlot{.table = &root, .key = key});
  }
  std::ostringstream out;
  out << root << "\n";
  return out.str();
}

// ---- returns that closed, kept for Python ------------------------------------------------

class ReturnBuffer final : public ReturnSink {
 public:
  void on_return(const CompletedReturn& r) override {
    if (r.demon < chosen_.size() && chosen_[r.demon]) rows_.push_back(r);
  }
  std::vector<bool>& chosen() { return chosen_; }
  std::vector<CompletedReturn>& rows() { return rows_; }

 private:
  std::vector<bool> chosen_;  // (n_demons)
  std::vector<CompletedReturn> rows_;
};

// ---- the engine --------------------------------------------------------------------

class PyHorde {
 public:
  PyHorde(const HordeSpec& spec, py::handle threads) {
    const std::int64_t n = integer(threads, "threads");
    if (n < 1 || n > 256)
      raise(PyExc_ValueError,
            fmt::format("threads = {} is out of range: expected an integer in [1, 256]", n));
    threads_ = static_cast<std::size_t>(n);
    horde_ = value_or_raise(Horde::create(spec, {.threads = threads_}));
    const std::vector<std::string>& sensors = horde_->sensors();
    for (const std::string& s : sensors) keys_.push_back(py::str(s));
    obs_.assign(sensors.size(), 0.0);
    returns_.chosen().assign(horde_->n_demons(), false);
  }

  // The engine, for everything that reads or changes its state: refused
  // while another thread's observe() runs without the GIL.
  const Horde& horde() const {
    busy_.check_idle();
    return *horde_;
  }
  Horde& horde() {
    busy_.check_idle();
    return *horde_;
  }
  // The spec never changes, so it may be read at any time.
  const HordeSpec& spec() const { return horde_->spec(); }
  std::size_t threads() const { return threads_; }
  HordeHandle handle() { return {horde_.get(), &busy_}; }

  void observe(py::handle observation) {
    // Busy from the reading on: a reading's __float__ may let another thread in.
    BusyScope busy(busy_);
    read_observation(observation);
    ReturnSink* sink = tracking_ ? &returns_ : nullptr;
    py::gil_scoped_release release;
    horde_->observe(obs_, sink);
  }

  void act(py::handle action, py::handle b) {
    const std::size_t a = action_index(action);
    const double p = number(b, "behaviour_probability");
    if (!(p > 0.0 && p <= 1.0))
      raise(PyExc_ValueError, fmt::format("behaviour_probability = {} is out of range: expected a "
                                          "number in (0, 1]",
                                          p));
    horde().act(a, p);
  }

  void step(py::handle observation, py::handle action, py::handle b) {
    // Checked before anything is learned, so that a bad argument changes nothing.
    const std::size_t a = action_index(action);
    const double p = number(b, "behaviour_probability");
    if (!(p > 0.0 && p <= 1.0))
      raise(PyExc_ValueError, fmt::format("behaviour_probability = {} is out of range: expected a "
                                          "number in (0, 1]",
                                          p));
    observe(observation);
    horde().act(a, p);
  }

  // An action by index or by name.
  std::size_t action_index(py::handle action) const {
    const std::vector<std::string>& actions = spec().actions;
    if (PyUnicode_Check(action.ptr())) {
      const std::string name = action.cast<std::string>();
      const std::size_t i = spec().find_action(name);
      if (i == kNone)
        raise(PyExc_ValueError,
              fmt::format("action \"{}\" is not an action of {}{}; its actions: {}", name,
                          spec().file, questions_internal::did_you_mean(name, actions),
                          questions_internal::name_list(actions)));
      return i;
    }
    const std::int64_t i = integer(action, "action");
    if (i < 0 || static_cast<std::size_t>(i) >= actions.size())
      raise(PyExc_ValueError,
            fmt::format("action = {} is out of range: expected an index in [0, "
                        "{}) or a name: {}",
                        i, actions.size(), questions_internal::name_list(actions)));
    return static_cast<std::size_t>(i);
  }

  std::size_t demon_index(py::handle demon) const {
    if (PyUnicode_Check(demon.ptr())) {
      const std::string name = demon.cast<std::string>();
      const std::size_t d = spec().find_demon(name);
      if (d == kNone) {
        std::vector<std::string> names;
        for (const DemonSpec& ds : spec().demons) names.push_back(ds.name);
        raise(PyExc_KeyError, fmt::format("no demon \"{}\" in {}{}", name, spec().file,
                                          questions_internal::did_you_mean(name, names)));
      }
      return d;
    }
    const std::int64_t d = integer(demon, "demon");
    if (d < 0 || static_cast<std::size_t>(d) >= horde_->n_demons())
      raise(PyExc_IndexError, fmt::format("demon = {} is out of range: the horde has {} demons", d,
                                          horde_->n_demons()));
    return static_cast<std::size_t>(d);
  }

  std::size_t policy_index(py::handle policy) const {
    const std::size_t n = spec().policies.size();
    if (PyUnicode_Check(policy.ptr())) {
      const std::string name = policy.cast<std::string>();
      const std::size_t p = spec().find_policy(name);
      if (p == kNone) {
        std::vector<std::string> names;
        for (const PolicySpec& ps : spec().policies) names.push_back(ps.name);
        raise(PyExc_KeyError, fmt::format("no policy \"{}\" in {}{}", name, spec().file,
                                          questions_internal::did_you_mean(name, names)));
      }
      return p;
    }
    const std::int64_t p = integer(policy, "policy");
    if (p < 0 || static_cast<std::size_t>(p) >= n)
      raise(PyExc_IndexError,
            fmt::format("policy = {} is out of range: the horde has {} policies", p, n));
    return static_cast<std::size_t>(p);
  }

  // Reads observations given as a sequence in this order from now on. Built
  // aside and swapped in whole: a failed assignment keeps the previous names.
  void set_observation_names(py::handle names) {
    busy_.check_idle();
    std::vector<std::string> order;
    std::vector<std::size_t> map;
    if (!names.is_none()) {
      if (PyUnicode_Check(names.ptr()) || !py::isinstance<py::iterable>(names))
        raise(PyExc_TypeError,
              fmt::format("observation_names: expected a sequence of sensor names or None, got {}",
                          std::string(py::str(names.get_type().attr("__name__")))));
      for (py::handle n : py::reinterpret_borrow<py::iterable>(names)) order.push_back(py::str(n));
      for (const std::string& s : horde_->sensors()) {
        const auto it = std::find(order.begin(), order.end(), s);
        if (it == order.end())
          raise(PyExc_KeyError,
                fmt::format("observation_names has no sensor \"{}\", a sensor of {} (the names "
                            "given: {})",
                            s, spec().file, questions_internal::name_list(order)));
        map.push_back(static_cast<std::size_t>(it - order.begin()));
      }
    }
    order_.swap(order);
    map_.swap(map);
  }
  py::object observation_names() const {
    if (order_.empty()) return py::none();
    return py::cast(order_);
  }

  py::array copy_out(std::span<const double> v, py::handle out) const {
    if (out.is_none()) return py::array_t<double>(static_cast<py::ssize_t>(v.size()), v.data());
    // Only an exact float64 array: a converted copy would be written instead of `out`.
    const bool exact = py::isinstance<py::array_t<double, py::array::c_style>>(out);
    auto a = py::reinterpret_borrow<py::array_t<double, py::array::c_style>>(out);
    if (!exact || a.ndim() != 1 || static_cast<std::size_t>(a.size()) != v.size() ||
        !a.writeable()) {
      raise(PyExc_ValueError,
            fmt::format("out: expected a writable float64 array of {} values", v.size()));
    }
    std::copy(v.begin(), v.end(), a.mutable_data());
    return a;
  }

  void track_returns(py::handle demons) {
    busy_.check_idle();  // the engine adds to returns_ while it observes
    // Every demon is checked before anything changes: a bad one changes nothing.
    std::vector<bool> chosen(horde_->n_demons(), demons.is_none());
    if (PyUnicode_Check(demons.ptr())) {
      chosen[demon_index(demons)] = true;
    } else if (!demons.is_none() && !py::isinstance<py::iterable>(demons)) {
      chosen[demon_index(demons)] = true;  // one index
    } else if (!demons.is_none()) {
      for (py::handle d : py::reinterpret_borrow<py::iterable>(demons))
        chosen[demon_index(d)] = true;
    }
    returns_.chosen().swap(chosen);
    tracking_ = true;
  }

  py::dict completed_returns() {
    busy_.check_idle();
    std::vector<CompletedReturn>& rows = returns_.rows();
    const auto n = static_cast<py::ssize_t>(rows.size());
    py::array_t<std::int64_t> demon(n), t(n), closed(n);
    py::array_t<double> prediction(n), ret(n), weight(n);
    // Which rows the demon's return_stats count: a matched-only demon
    // excludes a return along which the behaviour left the target (weight
    // 0), and no demon counts a prediction or return that is not finite.
    py::array_t<bool> excluded(n), counted(n);
    for (std::size_t k = 0; k < rows.size(); ++k) {
      const DemonSpec& d = spec().demons[rows[k].demon];
      const bool out = d.returns == OffPolicyReturn::kMatchedOnly && rows[k].weight == 0.0;
      const double target = d.returns == OffPolicyReturn::kImportanceSampled
                                ? std::min(rows[k].weight, d.return_weight_cap) * rows[k].ret
                                : rows[k].ret;
      excluded.mutable_data()[k] = out;
      counted.mutable_data()[k] =
          !out && std::isfinite(rows[k].prediction) && std::isfinite(target);
    }
    for (std::size_t k = 0; k < rows.size(); ++k) {
      demon.mutable_data()[k] = static_cast<std::int64_t>(rows[k].demon);
      t.mutable_data()[k] = static_cast<std::int64_t>(rows[k].t);
      closed.mutable_data()[k] = static_cast<std::int64_t>(rows[k].closed_at);
      prediction.mutable_data()[k] = rows[k].prediction;
      ret.mutable_data()[k] = rows[k].ret;
      weight.mutable_data()[k] = rows[k].weight;
    }
    rows.clear();
    py::dict d;
    d["demon"] = demon;
    d["t"] = t;
    d["closed_at"] = closed;
    d["prediction"] = prediction;
    d["return"] = ret;
    d["weight"] = weight;
    d["excluded"] = excluded;
    d["counted"] = counted;
    return d;
  }

 private:
  [[noreturn]] void missing_sensor(std::size_t i) const {
    raise(PyExc_KeyError, fmt::format("observation has no sensor \"{}\", a sensor of {} (give "
                                      "NaN for a missing reading); its sensors: {}",
                                      horde_->sensors()[i], spec().file,
                                      questions_internal::name_list(horde_->sensors())));
  }

  // The observation into obs_, in the horde's sensor order.
  void read_observation(py::handle observation) {
    const std::size_t n = obs_.size();
    if (PyDict_Check(observation.ptr())) {
      for (std::size_t i = 0; i < n; ++i) {
        PyObject* v = PyDict_GetItemWithError(observation.ptr(), keys_[i].ptr());
        if (v == nullptr) {
          if (PyErr_Occurred()) throw py::error_already_set();
          missing_sensor(i);
        }
        obs_[i] = number(v, horde_->sensors()[i]);
      }
      return;
    }
    const auto a =
        py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(observation);
    if (!a || a.ndim() != 1) {
      PyErr_Clear();
      raise(PyExc_TypeError,
            "observation: expected a dict (sensor name -> reading) or a 1-D "
            "sequence of readings");
    }
    // order_ and map_ are set together (set_observation_names), map_ with n entries.
    const std::size_t expected = order_.empty() ? n : order_.size();
    if (static_cast<std::size_t>(a.size()) != expected)
      raise(PyExc_ValueError,
            fmt::format("observation: {} readings, but {}", a.size(),
                        order_.empty() ? fmt::format("the horde reads {} sensors (in the order of "
                                                     "Horde.sensors); pass a dict, or set "
                                                     "observation_names",
                                                     n)
                                       : fmt::format("observation_names has {}", order_.size())));
    const double* data = a.data();
    if (order_.empty()) {
      std::copy(data, data + n, obs_.begin());
    } else {
      if (map_.size() != n)  // cannot happen: set_observation_names sets both
        raise(PyExc_RuntimeError, "internal error: observation_names is out of step with sensors");
      for (std::size_t i = 0; i < n; ++i) obs_[i] = data[map_[i]];
    }
  }

  std::size_t threads_ = 1;
  std::unique_ptr<Horde> horde_;
  std::vector<py::str> keys_;       // (n_sensors): the dict keys
  std::vector<double> obs_;         // (n_sensors): this observation
  std::vector<std::string> order_;  // observation_names, when set
  std::vector<std::size_t> map_;    // (n_sensors): where each sensor is in order_
  ReturnBuffer returns_;
  bool tracking_ = false;
  BusyFlag busy_{"Horde"};  // set while observe() runs without the GIL
};

HordeSpec load_path(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec))
    raise(PyExc_FileNotFoundError,
          fmt::format("{}: cannot open the horde file: no such file", path));
  return value_or_raise(load_horde_file(path), StatusContext::kFile);
}

HordeSpec load_builtin(const std::string& name) {
  const std::optional<std::string_view> text = shipped_file(name);
  if (!text || !name.ends_with(".toml")) {
    std::vector<std::string> names;
    for (std::string_view n : shipped_file_names())
      if (n.ends_with(".toml")) names.emplace_back(n);
    raise(PyExc_KeyError, fmt::format("no built-in horde file \"{}\"; they are: {}", name,
                                      questions_internal::name_list(names, 100)));
  }
  return value_or_raise(parse_horde_file(*text, fmt::format("(built in) {}", name)));
}

std::unique_ptr<PyHorde> make_horde(py::handle source, py::handle text, py::handle spec,
                                    py::handle builtin, const std::string& name, py::handle threads,
                                    py::handle observation_names) {
  const int given = !source.is_none() + !text.is_none() + !spec.is_none() + !builtin.is_none();
  if (given != 1)
    raise(PyExc_TypeError, "Horde(): give exactly one of a path, text=, spec= or builtin=");
  HordeSpec s;
  if (!source.is_none()) {
    s = load_path(path_of(source));
  } else if (!text.is_none()) {
    s = value_or_raise(parse_horde_file(text_arg(text, "text"), name.empty() ? "<text>" : name));
  } else if (!spec.is_none()) {
    s = value_or_raise(parse_horde_file(horde_toml(spec), name.empty() ? "<dict>" : name));
  } else {
    s = load_builtin(text_arg(builtin, "builtin"));
  }
  auto h = std::make_unique<PyHorde>(s, threads);
  h->set_observation_names(observation_names);
  return h;
}

py::dict stats_dict(const ReturnStats& r) {
  py::dict d;
  d["count"] = r.count;
  d["mse"] = r.mse;
  d["mean_error"] = r.mean_error;
  d["mean_prediction"] = r.mean_prediction;
  d["mean_return"] = r.mean_return;
  d["mean_return_sq"] = r.mean_return_sq;
  d["excluded"] = r.excluded;
  d["clipped"] = r.clipped;
  d["dropped"] = r.dropped;
  d["nonfinite"] = r.nonfinite;
  return d;
}

py::dict demon_dict(const HordeSpec& spec, std::size_t k) {
  const DemonSpec& d = spec.demons[k];
  py::dict out;
  out["name"] = d.name;
  out["kind"] = d.kind == DemonSpec::Kind::kControl ? "control" : "prediction";
  out["values"] = d.values == DemonSpec::Values::kAction ? "action" : "state";
  out["policy"] =
      d.policy == kNone ? py::object(py::none()) : py::cast(spec.policies[d.policy].name);
  out["features"] = spec.feature_sets[d.feature_set].name;
  out["cumulant"] = d.cumulant.text;
  out["terminal"] = d.terminal.text;
  out["gamma"] = d.gamma.text;
  out["lambda_"] = d.lambda.text;
  out["algorithm"] = d.learner.algorithm;
  out["where"] = d.where.str();
  return out;
}

constexpr const char* kHordeDoc =
    R"(The Horde: many demons learning together from one stream (docs/horde.md).

Horde(path=None, *, text=None, spec=None, builtin=None, name='', threads=1,
      observation_names=None)

Give one source: the path of a horde file (docs/horde-file.md), its text, a
dict of the same structure (written out as TOML: horde.horde_toml(spec) shows
the text that error positions refer to), or the base name of a horde file
built into the library (horde.builtin_hordes()). Errors are the CLI's
messages ("file:line:column: ..."). Results do not depend on threads.

Observations are a dict (sensor name -> reading) or a sequence in the order
of .sensors, or of observation_names when set (e.g. a robot's sensor names).)";

}  // namespace

HordeHandle horde_handle(py::handle obj) {
  if (!py::isinstance<PyHorde>(obj)) raise(PyExc_TypeError, "expected a horde.Horde");
  return obj.cast<PyHorde&>().handle();
}

void add_horde(py::module_& m) {
  m.def("horde_toml", &horde_toml, py::arg("spec"),
        "The TOML text a dict passed as Horde(spec=...) becomes.");
  m.def(
      "builtin_hordes",
      [] {
        py::list out;
        for (std::string_view n : shipped_file_names())
          if (n.ends_with(".toml")) out.append(std::string(n));
        return out;
      },
      "The base names of the horde files built into the library (examples/hordes/, "
      "examples/experiments/).");

  py::class_<PyHorde>(m, "Horde", kHordeDoc)
      .def(py::init(&make_horde), py::arg("path") = py::none(), py::kw_only(),
           py::arg("text") = py::none(), py::arg("spec") = py::none(),
           py::arg("builtin") = py::none(), py::arg("name") = "", py::arg("threads") = 1,
           py::arg("observation_names") = py::none())
      .def("step", &PyHorde::step, py::arg("observation"), py::arg("action"),
           py::arg("behaviour_probability"),
           R"(observe(observation), then act(action, behaviour_probability).

Learns S_{t-1}, A_{t-1} -> S_t and records A_t (an index or a name) with
b(A_t|S_t) in (0, 1].)")
      .def("observe", &PyHorde::observe, py::arg("observation"),
           "Takes S_t and learns from S_{t-1}, A_{t-1} -> S_t (when act() was called on S_{t-1}). "
           "A NaN reading is a missing one (the signal's missing policy decides).")
      .def("act", &PyHorde::act, py::arg("action"), py::arg("behaviour_probability"),
           "Records A_t and b(A_t|S_t) for the current state.")
      .def(
          "predictions",
          [](const PyHorde& h, py::handle out) { return h.copy_out(h.horde().predictions(), out); },
          py::arg("out") = py::none(),
          "Every demon's prediction on this step, as one array (a copy, or written into out): "
          "v(S_t), or q(S_t, A_t) for action-value demons once act() was called.")
      .def(
          "values",
          [](const PyHorde& h, py::handle out) { return h.copy_out(h.horde().values(), out); },
          py::arg("out") = py::none(),
          "Every demon's value at S_t (NaN for frozen demons), as one array.")
      .def(
          "behaviour",
          [](const PyHorde& h) -> py::object {
            if (!h.horde().has_state()) return py::none();
            std::vector<double> p(h.spec().actions.size());
            if (!h.horde().behaviour(p)) return py::none();
            return py::array_t<double>(static_cast<py::ssize_t>(p.size()), p.data());
          },
          "The behaviour policy's probabilities at S_t, or None (no [behaviour], or no state).")
      .def(
          "break_trajectory", [](PyHorde& h) { h.horde().break_trajectory(); },
          "Ends the trajectory: nothing is learned across the break.")
      .def_property_readonly("has_state", [](const PyHorde& h) { return h.horde().has_state(); })
      .def_property_readonly(
          "sensors", [](const PyHorde& h) { return h.horde().sensors(); },
          "The sensor channels an observation holds, in order.")
      .def_property_readonly("actions", [](const PyHorde& h) { return h.spec().actions; })
      .def_property_readonly("n_demons", [](const PyHorde& h) { return h.horde().n_demons(); })
      .def_property_readonly("demon_names",
                             [](const PyHorde& h) {
                               py::list out;
                               for (const DemonSpec& d : h.spec().demons) out.append(d.name);
                               return out;
                             })
      .def("demon_index", &PyHorde::demon_index, py::arg("name"))
      .def(
          "demon",
          [](const PyHorde& h, py::handle d) { return demon_dict(h.spec(), h.demon_index(d)); },
          py::arg("demon"), "What demon (a name or an index) asks and how it learns.")
      .def_property("observation_names", &PyHorde::observation_names,
                    &PyHorde::set_observation_names,
                    "The order of the readings in a sequence observation (None: .sensors).")
      .def_property_readonly("file", [](const PyHorde& h) { return h.spec().file; })
      .def_property_readonly("time_step", [](const PyHorde& h) { return h.spec().time_step; })
      .def_property_readonly("threads", &PyHorde::threads)
      .def(
          "weights",
          [](const PyHorde& h, py::handle d) {
            const std::vector<double> w = h.horde().weights(h.demon_index(d));
            return py::array_t<double>(static_cast<py::ssize_t>(w.size()), w.data());
          },
          py::arg("demon"), "The weights w of a demon (a copy, as float64).")
      .def(
          "return_stats",
          [](const PyHorde& h, py::handle d) {
            return stats_dict(h.horde().return_stats(h.demon_index(d)));
          },
          py::arg("demon"), "The online check of a demon: count, mse, mean error, ...")
      .def(
          "return_summary",
          [](const PyHorde& h, py::handle d) {
            // The engine's line numbers the demon within its unit; a user
            // knows it by name.
            const std::size_t k = h.demon_index(d);
            std::string line = h.horde().return_summary(k);
            const std::size_t colon = line.find(": ");
            const std::string rest = colon == std::string::npos ? line : line.substr(colon + 2);
            return fmt::format("demon \"{}\": {}", h.spec().demons[k].name, rest);
          },
          py::arg("demon"),
          "The online check of a demon as one line, naming it and saying how off-policy "
          "returns were treated.")
      .def(
          "frozen",
          [](const PyHorde& h, py::handle d) { return h.horde().frozen(h.demon_index(d)); },
          py::arg("demon"), "Whether the demon was frozen for divergence.")
      .def(
          "frozen_at",
          [](const PyHorde& h, py::handle d) { return h.horde().frozen_at(h.demon_index(d)); },
          py::arg("demon"))
      .def("track_returns", &PyHorde::track_returns, py::arg("demons") = py::none(),
           "Keeps the online returns of these demons (names or indices; None: all) as they "
           "close, for completed_returns().")
      .def("completed_returns", &PyHorde::completed_returns,
           "The returns closed since the last call, as arrays: demon, t, closed_at, prediction "
           "(made at t), return, weight, excluded (a matched-only demon's return along which the "
           "behaviour left the target) and counted (in return_stats).")
      .def_property_readonly("counters",
                             [](const PyHorde& h) {
                               const HordeCounters& c = h.horde().counters();
                               py::dict d;
                               d["observations"] = c.observations;
                               d["updates"] = c.updates;
                               d["skipped"] = c.skipped;
                               d["held"] = c.held;
                               d["frozen"] = c.frozen;
                               d["nonfinite"] = c.nonfinite;
                               d["clamped"] = c.clamped;
                               d["nonfinite_cumulant"] = c.nonfinite_cumulant;
                               d["nonfinite_terminal"] = c.nonfinite_terminal;
                               d["nonfinite_gamma"] = c.nonfinite_gamma;
                               d["nonfinite_lambda"] = c.nonfinite_lambda;
                               d["clamped_gamma"] = c.clamped_gamma;
                               d["clamped_lambda"] = c.clamped_lambda;
                               d["invalid_policy"] = c.invalid_policy;
                               return d;
                             })
      .def(
          "checks",
          [](const PyHorde& h, py::handle demon) {
            const DemonChecks k = h.horde().checks(h.demon_index(demon));
            py::dict d;
            d["states"] = k.states;
            d["valid_steps"] = k.valid_steps;
            d["nonfinite_cumulant"] = k.nonfinite_cumulant;
            d["nonfinite_terminal"] = k.nonfinite_terminal;
            d["nonfinite_gamma"] = k.nonfinite_gamma;
            d["nonfinite_lambda"] = k.nonfinite_lambda;
            d["clamped_gamma"] = k.clamped_gamma;
            d["clamped_lambda"] = k.clamped_lambda;
            return d;
          },
          py::arg("demon"),
          "The run-time checks of a demon's question (docs/horde.md, \"Values at run time\"): "
          "states evaluated, valid_steps, and the states its cumulant, terminal, gamma or lambda "
          "was not finite, or gamma or lambda was clamped into [0, 1].")
      .def(
          "policy_checks",
          [](const PyHorde& h, py::handle policy) {
            const PolicyChecks& k = h.horde().policy_checks(h.policy_index(policy));
            py::dict d;
            d["states"] = k.states;
            d["nonfinite"] = k.nonfinite;
            d["negative"] = k.negative;
            d["all_zero"] = k.all_zero;
            d["invalid"] = k.invalid();
            return d;
          },
          py::arg("policy"),
          "The states a formula policy's weights were unusable at (not finite, negative, all "
          "zero), where it was the uniform policy.")
      .def(
          "units",
          [](const PyHorde& h) {
            py::list out;
            for (const UnitInfo& u : h.horde().units()) {
              py::dict d;
              d["learner"] = u.learner;
              d["demons"] = u.demons;
              d["feature_set"] = h.spec().feature_sets[u.feature_set].name;
              d["n_features"] = u.n_features;
              d["stage"] = u.stage;
              d["weight_bytes"] = u.weight_bytes;
              d["trace_bytes"] = u.trace_bytes;
              d["action_values"] = u.action_values;
              out.append(d);
            }
            return out;
          },
          "The engine's units (as `horde check` lists them).")
      .def_property_readonly("memory_bytes",
                             [](const PyHorde& h) { return h.horde().memory_bytes(); })
      .def(
          "save",
          [](const PyHorde& h, py::handle path) {
            const std::string p = path_of(path);
            if (Status s = h.horde().save(p); !s.ok()) raise_status(s, StatusContext::kFile);
          },
          py::arg("path"),
          "Writes all learning state to a checkpoint file, atomically (docs/checkpoint.md).")
      .def(
          "restore",
          [](PyHorde& h, py::handle path) {
            const std::string p = path_of(path);
            if (Status s = h.horde().restore(p); !s.ok()) raise_status(s, StatusContext::kFile);
          },
          py::arg("path"),
          "Replaces all learning state with a checkpoint saved from a horde of the same spec; "
          "on error nothing changes.")
      .def("__repr__", [](const PyHorde& h) {
        return fmt::format("horde.Horde('{}': {} demons, {} sensors, {} actions)", h.spec().file,
                           h.horde().n_demons(), h.horde().sensors().size(),
                           h.spec().actions.size());
      });
}

}  // namespace horde::python
