// The Python module `horde`: its exceptions, the conversions every part uses,
// and the registration of each part (bindings.h).
#include <fmt/format.h>

#include <cmath>
#include <string>

#include "python/bindings.h"

namespace horde::python {
namespace {

PyObject* g_diverged = nullptr;
PyObject* g_corruption = nullptr;

std::string type_name(py::handle value) {
  return std::string(py::str(value.get_type().attr("__name__")));
}

}  // namespace

PyObject* diverged_error() { return g_diverged; }
PyObject* corruption_error() { return g_corruption; }

void raise(PyObject* type, const std::string& message) {
  PyErr_SetString(type, message.c_str());
  throw py::error_already_set();
}

void raise_status(const Status& status, StatusContext context) {
  switch (status.code()) {
    case Status::Code::kInvalidArgument:
      raise(PyExc_ValueError, status.message());
    case Status::Code::kNotFound:
      raise(context == StatusContext::kFile ? PyExc_FileNotFoundError : PyExc_KeyError,
            status.message());
    case Status::Code::kCorruption:
      raise(g_corruption, status.message());
    case Status::Code::kIOError:
      raise(PyExc_OSError, status.message());
    case Status::Code::kDiverged:
      raise(g_diverged, status.message());
    case Status::Code::kOk:
      break;
  }
  raise(PyExc_RuntimeError, "internal error: an ok status raised");
}

// ---- numbers ---------------------------------------------------------------------

double number(py::handle value, std::string_view field) {
  // PyFloat_AsDouble takes floats, ints and anything with __float__ (numpy
  // scalars), as float() does.
  const double v = PyFloat_AsDouble(value.ptr());
  if (v == -1.0 && PyErr_Occurred()) {
    PyErr_Clear();
    raise(PyExc_TypeError, fmt::format("{}: expected a number, got {}", field, type_name(value)));
  }
  return v;
}

double finite_number(py::handle value, std::string_view field) {
  const double v = number(value, field);
  if (!std::isfinite(v))
    raise(PyExc_ValueError, fmt::format("{} = {}: expected a finite number", field, v));
  return v;
}

double unit_number(py::handle value, std::string_view field) {
  const double v = number(value, field);
  if (!(v >= 0.0 && v <= 1.0))
    raise(PyExc_ValueError,
          fmt::format("{} = {} is out of range: expected a number in [0, 1]", field, v));
  return v;
}

std::int64_t integer(py::handle value, std::string_view field) {
  PyObject* index = PyNumber_Index(value.ptr());
  if (index == nullptr) {
    PyErr_Clear();
    raise(PyExc_TypeError, fmt::format("{}: expected an integer, got {}", field, type_name(value)));
  }
  int overflow = 0;
  const long long v = PyLong_AsLongLongAndOverflow(index, &overflow);
  Py_DECREF(index);
  if (overflow != 0)
    raise(PyExc_ValueError,
          fmt::format("{}: {} does not fit in 64 bits", field, std::string(py::str(value))));
  return v;
}

std::uint64_t seed_number(py::handle value, std::string_view field) {
  PyObject* index = PyNumber_Index(value.ptr());
  if (index == nullptr) {
    PyErr_Clear();
    raise(PyExc_TypeError, fmt::format("{}: expected an integer, got {}", field, type_name(value)));
  }
  const unsigned long long v = PyLong_AsUnsignedLongLong(index);
  Py_DECREF(index);
  if (v == static_cast<unsigned long long>(-1) && PyErr_Occurred()) {
    PyErr_Clear();
    raise(PyExc_ValueError, fmt::format("{} = {} is out of range: expected an integer in [0, 2^64)",
                                        field, std::string(py::str(value))));
  }
  return v;
}

std::string text_arg(py::handle value, std::string_view field) {
  if (!PyUnicode_Check(value.ptr()))
    raise(PyExc_TypeError, fmt::format("{}: expected a str, got {}", field, type_name(value)));
  return value.cast<std::string>();
}

void per_demon(py::handle value, std::string_view field, std::size_t n, std::vector<double>* out) {
  out->resize(n);
  // A 0-d array (np.array(1.0)) is a scalar, as numpy treats it.
  const bool scalar_array =
      py::isinstance<py::array>(value) && py::reinterpret_borrow<py::array>(value).ndim() == 0;
  if (PyFloat_Check(value.ptr()) || PyLong_Check(value.ptr()) || PyUnicode_Check(value.ptr()) ||
      !PySequence_Check(value.ptr()) || scalar_array) {
    const double v = finite_number(value, field);
    std::fill(out->begin(), out->end(), v);
    return;
  }
  const auto a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(value);
  if (!a || a.ndim() != 1 || static_cast<std::size_t>(a.size()) != n) {
    PyErr_Clear();
    raise(PyExc_ValueError,
          fmt::format("{}: expected a number or one number per demon ({})", field, n));
  }
  for (std::size_t k = 0; k < n; ++k) {
    (*out)[k] = a.data()[k];
    if (!std::isfinite((*out)[k]))
      raise(PyExc_ValueError,
            fmt::format("{}[{}] = {}: expected a finite number", field, k, (*out)[k]));
  }
}

std::string path_of(py::handle path) {
  return py::str(py::module_::import("os").attr("fspath")(path));
}

// ---- objects whose methods release the GIL ------------------------------------------

void raise_busy(const char* what) {
  raise(PyExc_RuntimeError, fmt::format("this {} is in use by another thread (one object is "
                                        "not safe to use from two threads at once)",
                                        what));
}

// ---- feature vectors ---------------------------------------------------------------

namespace {

// i is printed as given: signed, or unsigned for a uint64 array.
template <typename Int>
[[noreturn]] void index_out_of_range(Int i, std::string_view field, std::size_t n_features) {
  raise(PyExc_ValueError, fmt::format("{}: feature index {} is out of range: the learner has {} "
                                      "features (indices 0 to {})",
                                      field, i, n_features, n_features - 1));
}

}  // namespace

void FeatureInput::add_index(std::int64_t i, std::string_view field, std::size_t n_features) {
  if (i < 0 || static_cast<std::uint64_t>(i) >= n_features)
    index_out_of_range(i, field, n_features);
  indices_.push_back(static_cast<FeatureIndex>(i));
}

void FeatureInput::add_unsigned_index(std::uint64_t i, std::string_view field,
                                      std::size_t n_features) {
  if (i >= n_features) index_out_of_range(i, field, n_features);
  indices_.push_back(static_cast<FeatureIndex>(i));
}

// An integer array of indices; a uint64 one is read unsigned, so that an
// index >= 2^63 is reported as it is, not wrapped to a negative number.
void FeatureInput::read_index_array(const py::array& a, std::string_view field,
                                    std::size_t n_features) {
  if (a.dtype().kind() == 'u') {
    const auto d = py::array_t<std::uint64_t, py::array::c_style | py::array::forcecast>::ensure(a);
    for (py::ssize_t k = 0; k < d.size(); ++k) add_unsigned_index(d.data()[k], field, n_features);
    return;
  }
  const auto d = py::array_t<std::int64_t, py::array::c_style | py::array::forcecast>::ensure(a);
  for (py::ssize_t k = 0; k < d.size(); ++k) add_index(d.data()[k], field, n_features);
}

void FeatureInput::check_values(std::string_view field) const {
  for (std::size_t k = 0; k < values_.size(); ++k)
    if (!std::isfinite(values_[k]))
      raise(PyExc_ValueError, fmt::format("{}: the value of feature {} is {}: expected a finite "
                                          "number",
                                          field, indices_[k], values_[k]));
}

void FeatureInput::check_distinct(std::string_view field, std::size_t n_features,
                                  IndexSet* seen) const {
  if (indices_.size() < 2) return;
  if (seen->empty()) seen->resize(n_features);
  for (std::size_t k = 0; k < indices_.size(); ++k) {
    if (seen->insert(indices_[k])) continue;
    seen->erase(std::span<const FeatureIndex>(indices_).first(k));
    raise(PyExc_ValueError,
          fmt::format("{}: feature index {} is listed twice", field, indices_[k]));
  }
  seen->erase(indices_);
}

// A list of Python ints, read without numpy: the common case of a hand-written
// or tile-coded vector.
void FeatureInput::read_indices(py::handle x, std::string_view field, std::size_t n_features) {
  const Py_ssize_t n = PyList_GET_SIZE(x.ptr());
  for (Py_ssize_t k = 0; k < n; ++k) {
    int overflow = 0;
    PyObject* item = PyList_GET_ITEM(x.ptr(), k);
    // bool is an int to Python, but [False, True] is a mask, not indices 0 and 1.
    if (PyBool_Check(item))
      raise(PyExc_TypeError, fmt::format("{}[{}]: expected an integer feature index, got bool (a "
                                         "list of bools is a dense mask: give one per feature, "
                                         "all bools)",
                                         field, k));
    const long long i = PyLong_AsLongLongAndOverflow(item, &overflow);
    if (i == -1 && PyErr_Occurred()) {
      PyErr_Clear();
      raise(PyExc_TypeError, fmt::format("{}[{}]: expected an integer feature index, got {}", field,
                                         k, type_name(item)));
    }
    if (overflow != 0)
      raise(PyExc_ValueError, fmt::format("{}: feature index {} is out of range", field,
                                          std::string(py::str(PyList_GET_ITEM(x.ptr(), k)))));
    add_index(i, field, n_features);
  }
}

// A list of bools: a dense mask of n_features entries, as a bool array.
void FeatureInput::read_bool_list(py::handle x, std::string_view field, std::size_t n_features) {
  const Py_ssize_t n = PyList_GET_SIZE(x.ptr());
  for (Py_ssize_t k = 0; k < n; ++k) {
    PyObject* item = PyList_GET_ITEM(x.ptr(), k);
    if (!PyBool_Check(item))
      raise(PyExc_TypeError, fmt::format("{}[{}]: a list that starts with a bool is a dense mask, "
                                         "so every entry must be a bool, got {}",
                                         field, k, type_name(item)));
  }
  read_dense(py::array_t<bool>(py::reinterpret_borrow<py::object>(x)), field, n_features);
}

void FeatureInput::read_pairs(const py::array& a, std::string_view field, std::size_t n_features) {
  const auto p = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(a);
  const std::size_t k = static_cast<std::size_t>(p.shape(0));
  binary_ = false;
  for (std::size_t j = 0; j < k; ++j) {
    const double i = p.data()[2 * j];
    if (!(i == std::floor(i)) || !(std::abs(i) < 9.0e15))
      raise(PyExc_ValueError, fmt::format("{}[{}]: the index {} of an [index, value] pair is not "
                                          "an integer",
                                          field, j, i));
    add_index(static_cast<std::int64_t>(i), field, n_features);
    values_.push_back(p.data()[2 * j + 1]);
  }
}

void FeatureInput::read_dense(const py::array& a, std::string_view field, std::size_t n_features) {
  if (static_cast<std::size_t>(a.size()) != n_features)
    raise(PyExc_ValueError,
          fmt::format("{}: a {} array is read as a dense vector of {} features, but it has {} "
                      "entries; give active features as integer indices",
                      field, std::string(py::str(a.dtype())), n_features, a.size()));
  if (a.dtype().kind() == 'b') {
    const auto d = py::array_t<bool, py::array::c_style | py::array::forcecast>::ensure(a);
    for (std::size_t i = 0; i < n_features; ++i)
      if (d.data()[i]) indices_.push_back(static_cast<FeatureIndex>(i));
    return;
  }
  const auto d = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(a);
  binary_ = false;
  for (std::size_t i = 0; i < n_features; ++i) {
    if (d.data()[i] == 0.0) continue;
    indices_.push_back(static_cast<FeatureIndex>(i));
    values_.push_back(d.data()[i]);
  }
}

void FeatureInput::read_array(const py::array& a, std::string_view field, std::size_t n_features) {
  const char kind = a.dtype().kind();
  if (a.size() == 0) return;  // [] of any dtype: the zero vector
  if (a.ndim() == 2 && a.shape(1) == 2 && (kind == 'i' || kind == 'u' || kind == 'f')) {
    read_pairs(a, field, n_features);
    return;
  }
  if (a.ndim() != 1)
    raise(PyExc_ValueError,
          fmt::format("{}: expected feature indices, (indices, values), [index, value] pairs or "
                      "a dense vector; got an array of shape {}",
                      field, std::string(py::str(a.attr("shape")))));
  if (kind == 'i' || kind == 'u') {
    read_index_array(a, field, n_features);
    return;
  }
  if (kind == 'f' || kind == 'b') {
    read_dense(a, field, n_features);
    return;
  }
  raise(PyExc_TypeError, fmt::format("{}: expected feature indices (integers), (indices, values) "
                                     "or a dense float vector, got an array of dtype {}",
                                     field, std::string(py::str(a.dtype()))));
}

void FeatureInput::read(py::handle x, std::string_view field, std::size_t n_features,
                        IndexSet* seen) {
  indices_.clear();
  values_.clear();
  binary_ = true;
  if (x.is_none()) return;
  // (indices, values): a tuple of two sequences.
  if (PyTuple_Check(x.ptr()) && PyTuple_GET_SIZE(x.ptr()) == 2 &&
      !PyLong_Check(PyTuple_GET_ITEM(x.ptr(), 0)) &&
      PySequence_Check(PyTuple_GET_ITEM(x.ptr(), 0))) {
    const py::array given = py::array::ensure(PyTuple_GET_ITEM(x.ptr(), 0));
    if (!given ||
        (given.size() > 0 && given.dtype().kind() != 'i' && given.dtype().kind() != 'u')) {
      PyErr_Clear();
      raise(PyExc_TypeError,
            fmt::format("{}: (indices, values): the indices must be integers (a 2-tuple is always "
                        "(indices, values); give [index, value] pairs as a list)",
                        field));
    }
    const auto val = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(
        PyTuple_GET_ITEM(x.ptr(), 1));
    if (!val || given.ndim() != 1 || val.ndim() != 1 || given.size() != val.size()) {
      PyErr_Clear();
      raise(
          PyExc_ValueError,
          fmt::format("{}: (indices, values) must be two 1-D sequences of the same length", field));
    }
    binary_ = false;
    read_index_array(given, field, n_features);
    values_.assign(val.data(), val.data() + val.size());
  } else if (PyList_Check(x.ptr()) && PyList_GET_SIZE(x.ptr()) > 0 &&
             PyBool_Check(PyList_GET_ITEM(x.ptr(), 0))) {
    read_bool_list(x, field, n_features);
  } else if (PyList_Check(x.ptr()) &&
             (PyList_GET_SIZE(x.ptr()) == 0 || PyLong_Check(PyList_GET_ITEM(x.ptr(), 0)))) {
    read_indices(x, field, n_features);
  } else {
    const py::array a = py::array::ensure(x);
    if (!a) {
      PyErr_Clear();
      raise(PyExc_TypeError, fmt::format("{}: expected feature indices, (indices, values), "
                                         "[index, value] pairs or a numpy array, got {}",
                                         field, type_name(x)));
    }
    read_array(a, field, n_features);
  }
  check_values(field);
  check_distinct(field, n_features, seen);
}

}  // namespace horde::python

PYBIND11_MODULE(horde, m) {
  namespace hp = horde::python;
  m.doc() =
      "horde: many general value functions learned off-policy in real time (Sutton et al. "
      "2011), from Python.\n\nThe learners (Learner, ControlLearner), tiles3-compatible and "
      "hashed tile coding (IHT, tiles, tileswrap, hashed_tiles, TileCoder), the Horde engine "
      "(Horde) and the simulated robots as environments (make_env). See docs/python.md.";
  // Created once per process and never freed: the module lives as long.
  hp::g_diverged = PyErr_NewExceptionWithDoc(
      "horde.DivergedError",
      "A learner's weights grew beyond the divergence limit or stopped being finite.",
      PyExc_ArithmeticError, nullptr);
  hp::g_corruption = PyErr_NewExceptionWithDoc("horde.CorruptionError",
                                               "A checkpoint file is truncated or damaged.",
                                               PyExc_ValueError, nullptr);
  m.attr("DivergedError") = hp::py::handle(hp::g_diverged);
  m.attr("CorruptionError") = hp::py::handle(hp::g_corruption);
  m.attr("__version__") = "0.1.0";
  hp::add_learners(m);
  hp::add_tiles(m);
  hp::add_horde(m);
  hp::add_run(m);
  hp::add_robots(m);
}
