// What the parts of the Python module `horde` share: turning a Status into a
// Python exception (in one place, as the CLI turns it into an exit code in
// one place), reading feature vectors and numbers from Python objects, and
// the functions that register each concept on the module.
//
// The module is split by concept, one translation unit each: learners.cc
// (horde.Learner, horde.ControlLearner), tiles.cc (the tiles3 API, the hashed
// coder, horde.TileCoder), horde.cc (horde.Horde), robots.cc (horde.make_env).
// docs/python.md is the user guide.
#ifndef HORDE_SRC_PYTHON_BINDINGS_H_
#define HORDE_SRC_PYTHON_BINDINGS_H_

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "horde/features/sparse_vector.h"
#include "horde/util/status.h"

namespace horde {
class Horde;
}  // namespace horde

namespace horde::python {

namespace py = pybind11;

// ---- errors --------------------------------------------------------------------

// Raises `type` (a Python exception class) with `message`.
[[noreturn]] void raise(PyObject* type, const std::string& message);

// Where a failed Status came from: a file operation maps NotFound to
// FileNotFoundError rather than KeyError.
enum class StatusContext { kValue, kFile };

// Raises the Python exception of a failed status, with its message unchanged:
// InvalidArgument -> ValueError, NotFound -> KeyError (FileNotFoundError for
// a file), Corruption -> horde.CorruptionError (a ValueError), IOError ->
// OSError, Diverged -> horde.DivergedError (an ArithmeticError).
// REQUIRES: !status.ok().
[[noreturn]] void raise_status(const Status& status, StatusContext context = StatusContext::kValue);

// Returns r's value, or raises its status.
template <typename T>
T value_or_raise(Result<T> r, StatusContext context = StatusContext::kValue) {
  if (!r.ok()) raise_status(r.status(), context);
  return std::move(r).value();
}

// The module's own exception classes, created in module.cc.
PyObject* diverged_error();
PyObject* corruption_error();

// ---- numbers ---------------------------------------------------------------------

// float(value), raising TypeError "FIELD: expected a number, got TYPE".
double number(py::handle value, std::string_view field);
// number() that must be finite (ValueError "FIELD = nan: expected a finite number").
double finite_number(py::handle value, std::string_view field);
// A number in [0, 1] (ValueError "FIELD = 2 is out of range: expected a number in [0, 1]").
double unit_number(py::handle value, std::string_view field);
// An integer (anything with __index__), raising TypeError "FIELD: expected an
// integer, got TYPE" or ValueError when it does not fit 64 bits.
std::int64_t integer(py::handle value, std::string_view field);
// A seed: an integer in [0, 2^64), raising TypeError as integer() does or
// ValueError "FIELD = -1 is out of range: ..." (a negative seed is refused
// rather than wrapped around, everywhere a seed is taken).
std::uint64_t seed_number(py::handle value, std::string_view field);
// One number per demon: a scalar (every demon the same; a 0-d array is one)
// or a sequence of n.
void per_demon(py::handle value, std::string_view field, std::size_t n, std::vector<double>* out);

// A str, raising TypeError "FIELD: expected a str, got TYPE" (pybind's own
// cast names neither the argument nor the type).
std::string text_arg(py::handle value, std::string_view field);

// A path given as str or os.PathLike (os.fspath), as a string.
std::string path_of(py::handle path);

// ---- objects whose methods release the GIL ------------------------------------------

// A method that releases the GIL lets another Python thread call into the
// same object meanwhile, and the engine and robots behind the module are not
// thread-safe. So such a method marks its object busy while it runs without
// the GIL (BusyScope), and every method that touches the object's state
// refuses to run meanwhile (check_idle()): RuntimeError "this WHAT is in use
// by another thread", instead of a data race. Everything else runs with the
// GIL held, which serializes it.
[[noreturn]] void raise_busy(const char* what);

class BusyFlag {
 public:
  explicit BusyFlag(const char* what) : what_(what) {}
  void check_idle() const {
    if (busy_.load(std::memory_order_acquire)) raise_busy(what_);
  }

 private:
  friend class BusyScope;
  std::atomic<bool> busy_{false};
  const char* what_;  // the class, for the message: "Horde", "Env"
};

// Marks a BusyFlag busy for its lifetime; raises if it already was. Declare
// it before the py::gil_scoped_release, so that the flag is cleared only
// once the GIL is held again.
class BusyScope {
 public:
  explicit BusyScope(BusyFlag& flag) : flag_(flag) {
    if (flag_.busy_.exchange(true, std::memory_order_acq_rel)) raise_busy(flag_.what_);
  }
  ~BusyScope() { flag_.busy_.store(false, std::memory_order_release); }
  BusyScope(const BusyScope&) = delete;
  BusyScope& operator=(const BusyScope&) = delete;

 private:
  BusyFlag& flag_;
};

// ---- feature vectors ---------------------------------------------------------------

// A set of feature indices for finding duplicates in O(listed) time: one bit
// per feature, set while a vector is read and cleared after.
class IndexSet {
 public:
  // Returns false if i was already in the set. REQUIRES: i < the size set by resize().
  bool insert(FeatureIndex i) {
    std::uint64_t& word = bits_[i >> 6];
    const std::uint64_t bit = std::uint64_t{1} << (i & 63);
    if ((word & bit) != 0) return false;
    word |= bit;
    return true;
  }
  void erase(std::span<const FeatureIndex> indices) {
    for (FeatureIndex i : indices) bits_[i >> 6] &= ~(std::uint64_t{1} << (i & 63));
  }
  void resize(std::size_t n_features) { bits_.assign((n_features + 63) / 64, 0); }
  bool empty() const { return bits_.empty(); }

 private:
  std::vector<std::uint64_t> bits_;  // (ceil(n_features / 64))
};

// One feature vector read from Python into buffers it owns and reuses, so
// that reading the same shape again allocates nothing. Accepted forms (the
// transition log's, plus numpy's):
//   None or []                      the zero vector
//   [0, 7, 12] / an integer array   active indices of a binary vector
//   (indices, values)               a real-valued vector
//   [[0, 2.0], [7, 1.0]] / (k, 2)   [index, value] pairs
//   a float or bool array of n_features entries: a dense vector (its non-zeros)
//   a list of n_features bools      a dense mask, as a bool array (never indices)
// Every index must be in [0, n_features) and listed once; every value finite.
// Errors name `field`: "x: feature index 12 is out of range: ...".
class FeatureInput {
 public:
  void read(py::handle x, std::string_view field, std::size_t n_features, IndexSet* seen);
  SparseView view() const {
    return SparseView{indices_,
                      binary_ ? std::span<const double>{} : std::span<const double>{values_}};
  }

 private:
  void read_indices(py::handle x, std::string_view field, std::size_t n_features);
  void read_array(const py::array& a, std::string_view field, std::size_t n_features);
  void read_index_array(const py::array& a, std::string_view field, std::size_t n_features);
  void read_bool_list(py::handle x, std::string_view field, std::size_t n_features);
  void read_pairs(const py::array& a, std::string_view field, std::size_t n_features);
  void read_dense(const py::array& a, std::string_view field, std::size_t n_features);
  void add_index(std::int64_t i, std::string_view field, std::size_t n_features);
  void add_unsigned_index(std::uint64_t i, std::string_view field, std::size_t n_features);
  void check_values(std::string_view field) const;
  void check_distinct(std::string_view field, std::size_t n_features, IndexSet* seen) const;

  std::vector<FeatureIndex> indices_;
  std::vector<double> values_;  // one per index unless binary_
  bool binary_ = true;
};

// ---- the module's parts ------------------------------------------------------------

void add_learners(py::module_& m);
void add_tiles(py::module_& m);
void add_horde(py::module_& m);
void add_robots(py::module_& m);
void add_run(py::module_& m);  // run.cc: Horde.run, after add_horde

// The engine behind a horde.Horde object and the flag that marks it busy
// while a method runs without the GIL (horde.cc), for the parts that drive it
// (run.cc). TypeError when `obj` is not a horde.Horde.
struct HordeHandle {
  Horde* horde = nullptr;
  BusyFlag* busy = nullptr;
};
HordeHandle horde_handle(py::handle obj);

}  // namespace horde::python

#endif  // HORDE_SRC_PYTHON_BINDINGS_H_
