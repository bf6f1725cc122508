// Tile coding from Python: the tiles3.py API (IHT, tiles, tileswrap) over the
// core's exact reproduction of it (horde/features/tiles3.h), the table-free
// hashed coder (hashed_tiles.h) and the configured TileCoder (tile_coder.h).
//
//   iht = horde.IHT(4096)
//   horde.tiles(iht, 8, [3.6, 7.21])        # [0, 1, 2, 3, 4, 5, 6, 7], as tiles3.py
//   horde.tiles(None, 8, [3.6, 7.21])       # the raw coordinates
//   horde.hashed_tiles(2**30, 8, [3.6, 7.21])
#include <fmt/format.h>

#include <cmath>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "horde/features/hashed_tiles.h"
#include "horde/features/tile_coder.h"
#include "horde/features/tiles3.h"
#include "python/bindings.h"

namespace horde::python {
namespace {

// tiles3.py's IHT, with its method names (count, fullp, getindex, size,
// overfullCount) and the message it prints when it first overflows.
class PyIHT {
 public:
  explicit PyIHT(py::handle size) : iht_(checked_size(size)) {
    iht_.set_full_callback([] {
      try {
        py::print(tiles3::kIHTFullMessage);
      } catch (py::error_already_set& e) {
        e.discard_as_unraisable("horde.IHT: printing the full message");
      }
    });
  }
  tiles3::IHT& iht() { return iht_; }
  const tiles3::IHT& iht() const { return iht_; }

  static std::size_t checked_size(py::handle size) {
    const std::int64_t n = integer(size, "IHT size");
    if (n < 1 || static_cast<std::uint64_t>(n) > tiles3::IHT::kMaxSize)
      raise(PyExc_ValueError, fmt::format("IHT size = {} is out of range: expected an integer in "
                                          "[1, {}]",
                                          n, tiles3::IHT::kMaxSize));
    return static_cast<std::size_t>(n);
  }

 private:
  tiles3::IHT iht_;
};

std::vector<double> floats_of(py::handle floats) {
  if (!PySequence_Check(floats.ptr()) && !py::isinstance<py::array>(floats))
    raise(PyExc_TypeError, "floats: expected a sequence of numbers");
  std::vector<double> out;
  for (py::handle f : py::reinterpret_borrow<py::iterable>(floats))
    out.push_back(number(f, "floats"));
  return out;
}

// A TypeError naming the argument, for a non-iterable where a sequence is
// expected (Python's own says only "'int' object is not iterable").
void check_iterable(py::handle value, std::string_view field, std::string_view expected) {
  if (!py::isinstance<py::iterable>(value))
    raise(PyExc_TypeError, fmt::format("{}: expected {}, got {}", field, expected,
                                       std::string(py::str(value.get_type().attr("__name__")))));
}

std::vector<std::int64_t> ints_of(py::handle ints, std::string_view field) {
  std::vector<std::int64_t> out;
  if (ints.is_none()) return out;
  check_iterable(ints, field, "a sequence of integers");
  for (py::handle i : py::reinterpret_borrow<py::iterable>(ints)) out.push_back(integer(i, field));
  return out;
}

// Wrap widths as tiles3.py reads them: None, False and 0 do not wrap; True
// is 1. A negative width has no meaning (a period of -3 tiles) and is refused.
std::vector<std::int64_t> widths_of(py::handle widths, std::size_t n_floats) {
  check_iterable(widths, "wrapwidths", "a sequence of wrap widths (None or 0: no wrap)");
  std::vector<std::int64_t> out;
  for (py::handle w : py::reinterpret_borrow<py::iterable>(widths)) {
    out.push_back(w.is_none() ? 0 : integer(w, "wrapwidths"));
    if (out.back() < 0)
      raise(PyExc_ValueError,
            fmt::format("wrapwidths[{}] = {} is out of range: expected a width >= 0 (None or 0: "
                        "no wrap)",
                        out.size() - 1, out.back()));
  }
  if (out.size() > n_floats)
    raise(PyExc_ValueError,
          fmt::format("wrapwidths: {} widths for {} floats: expected at most one per float",
                      out.size(), n_floats));
  return out;
}

int tilings_of(py::handle n) {
  const std::int64_t t = integer(n, "numtilings");
  if (t < 1 || t > (1 << 24))
    raise(PyExc_ValueError, fmt::format("numtilings = {} is out of range: expected an integer in "
                                        "[1, {}]",
                                        t, 1 << 24));
  return static_cast<int>(t);
}

// The ValueError of a float that cannot be tiled (tiles3.py raises too).
[[noreturn]] void bad_float(const std::vector<double>& floats, int num_tilings) {
  for (std::size_t k = 0; k < floats.size(); ++k)
    if (!std::isfinite(floats[k]) || !(std::abs(floats[k] * num_tilings) < 4611686018427387904.0))
      raise(PyExc_ValueError,
            fmt::format("floats[{}] = {}: cannot be tiled (expected a finite number with "
                        "|f * numtilings| < 2^62)",
                        k, floats[k]));
  raise(PyExc_ValueError, "floats: cannot be tiled");
}

py::list index_list(const std::vector<FeatureIndex>& out) {
  py::list l(out.size());
  for (std::size_t k = 0; k < out.size(); ++k) {
    if (out[k] == tiles3::kNoTile)
      l[k] = py::none();
    else
      l[k] = py::int_(out[k]);
  }
  return l;
}

py::list coord_rows(const std::vector<std::int64_t>& coords, int num_tilings) {
  const std::size_t width = coords.size() / static_cast<std::size_t>(num_tilings);
  py::list rows;
  for (int t = 0; t < num_tilings; ++t) {
    py::list row;
    for (std::size_t j = 0; j < width; ++j)
      row.append(coords[static_cast<std::size_t>(t) * width + j]);
    rows.append(row);
  }
  return rows;
}

// The modulus of tiles(m, ...): 1 .. kMaxSize.
std::size_t modulus(py::handle m, std::string_view field, std::size_t max) {
  const std::int64_t v = integer(m, field);
  if (v < 1 || static_cast<std::uint64_t>(v) > max)
    raise(PyExc_ValueError,
          fmt::format("{} = {} is out of range: expected an integer in [1, {}]", field, v, max));
  return static_cast<std::size_t>(v);
}

// tiles() and tileswrap() share everything but the widths (wrapwidths is
// null for tiles()).
py::list tile(py::handle iht_or_size, py::handle numtilings, py::handle floats_in,
              const py::handle* wrapwidths, py::handle ints_in, bool readonly) {
  const int n = tilings_of(numtilings);
  const std::vector<double> floats = floats_of(floats_in);
  const bool wrap = wrapwidths != nullptr;
  const std::vector<std::int64_t> widths =
      wrap ? widths_of(*wrapwidths, floats.size()) : std::vector<std::int64_t>{};
  const std::vector<std::int64_t> ints = ints_of(ints_in, "ints");
  if (iht_or_size.is_none()) {
    std::vector<std::int64_t> coords(static_cast<std::size_t>(n) *
                                     (1 + floats.size() + ints.size()));
    const bool ok = wrap ? tiles3::tileswrap_coords(n, floats, widths, ints, coords)
                         : tiles3::tile_coords(n, floats, ints, coords);
    if (!ok) bad_float(floats, n);
    return coord_rows(coords, n);
  }
  std::vector<FeatureIndex> out(static_cast<std::size_t>(n));
  bool ok = false;
  if (py::isinstance<PyIHT>(iht_or_size)) {
    tiles3::IHT& iht = iht_or_size.cast<PyIHT&>().iht();
    ok = wrap ? tiles3::tileswrap(iht, n, floats, widths, ints, out, readonly)
              : tiles3::tiles(iht, n, floats, ints, out, readonly);
  } else if (PyLong_Check(iht_or_size.ptr()) || PyIndex_Check(iht_or_size.ptr())) {
    const std::size_t m = modulus(iht_or_size, "ihtORsize", tiles3::IHT::kMaxSize);
    ok = wrap ? tiles3::tileswrap(m, n, floats, widths, ints, out)
              : tiles3::tiles(m, n, floats, ints, out);
  } else {
    raise(PyExc_TypeError, "ihtORsize: expected a horde.IHT, an integer size or None");
  }
  if (!ok) bad_float(floats, n);
  return index_list(out);
}

py::list hashed(py::handle m_in, py::handle numtilings, py::handle floats_in,
                const py::handle* wrapwidths, py::handle ints_in, py::handle seed_in) {
  const std::size_t m = modulus(m_in, "m", kMaxHashedSize);
  const int n = tilings_of(numtilings);
  const std::vector<double> floats = floats_of(floats_in);
  const std::vector<std::int64_t> ints = ints_of(ints_in, "ints");
  const std::uint64_t seed = seed_number(seed_in, "seed");
  std::vector<FeatureIndex> out(static_cast<std::size_t>(n));
  const bool ok =
      wrapwidths != nullptr
          ? hashed_tileswrap(m, n, floats, widths_of(*wrapwidths, floats.size()), ints, out, seed)
          : hashed_tiles(m, n, floats, ints, out, seed);
  if (!ok) bad_float(floats, n);
  return index_list(out);
}

// ---- TileCoder -------------------------------------------------------------------------

double dict_number(const py::dict& d, const char* key, double fallback, std::string_view where) {
  return d.contains(key) ? finite_number(d[key], fmt::format("{}.{}", where, key)) : fallback;
}

// An integer in [lo, hi], checked before it is narrowed (to int, size_t).
std::int64_t ranged_integer(py::handle value, const std::string& field, std::int64_t lo,
                            std::int64_t hi) {
  const std::int64_t v = integer(value, field);
  if (v < lo || v > hi)
    raise(PyExc_ValueError, fmt::format("{} = {} is out of range: expected an integer in [{}, {}]",
                                        field, v, lo, hi));
  return v;
}

// wrap is a bool, not anything with a truth value ("no" would be true).
bool dict_bool(const py::dict& d, const char* key, std::string_view where) {
  if (!d.contains(key)) return false;
  const py::object v = d[key];
  if (PyBool_Check(v.ptr())) return v.ptr() == Py_True;
  if (py::isinstance(v, py::module_::import("numpy").attr("bool_"))) return py::bool_(v);
  raise(PyExc_TypeError, fmt::format("{}.{}: expected a bool, got {}", where, key,
                                     std::string(py::str(v.get_type().attr("__name__")))));
}

TileCoderConfig coder_config(py::handle inputs, py::handle num_tilings, const std::string& layout,
                             const std::string& backend, py::handle memory_size,
                             py::handle hash_seed, const std::string& name) {
  TileCoderConfig c;
  c.name = name;
  check_iterable(inputs, "inputs", "a sequence of dicts (one per input)");
  std::size_t k = 0;
  for (py::handle in : py::reinterpret_borrow<py::iterable>(inputs)) {
    const std::string where = fmt::format("inputs[{}]", k++);
    if (!py::isinstance<py::dict>(in))
      raise(PyExc_TypeError, fmt::format("{}: expected a dict with index, min, max, tiles and "
                                         "wrap",
                                         where));
    const py::dict d = py::reinterpret_borrow<py::dict>(in);
    for (const auto& [key, v] : d) {
      const std::string s = py::str(key);
      if (s != "index" && s != "min" && s != "max" && s != "tiles" && s != "wrap")
        raise(PyExc_ValueError, fmt::format("{}: unknown key '{}': expected index, min, max, "
                                            "tiles, wrap",
                                            where, s));
    }
    TileInput t;
    // Ranges wide enough to reach the coder's own checks, narrow enough to
    // fit the fields they are narrowed to.
    t.index = d.contains("index") ? static_cast<std::size_t>(ranged_integer(
                                        d["index"], where + ".index", 0, std::int64_t{1} << 32))
                                  : k - 1;
    t.min = dict_number(d, "min", t.min, where);
    t.max = dict_number(d, "max", t.max, where);
    if (d.contains("tiles"))
      t.tiles = static_cast<int>(
          ranged_integer(d["tiles"], where + ".tiles", 1, std::numeric_limits<int>::max()));
    t.wrap = dict_bool(d, "wrap", where);
    c.inputs.push_back(t);
  }
  c.num_tilings = static_cast<int>(
      ranged_integer(num_tilings, "num_tilings", 1, std::numeric_limits<int>::max()));
  if (layout != "joint" && layout != "independent")
    raise(PyExc_ValueError,
          fmt::format("layout = '{}': expected 'joint' or 'independent'", layout));
  c.layout = layout == "joint" ? TilingLayout::kJoint : TilingLayout::kIndependent;
  if (backend != "iht" && backend != "hashed")
    raise(PyExc_ValueError, fmt::format("backend = '{}': expected 'iht' or 'hashed'", backend));
  c.backend = backend == "iht" ? TileBackend::kIHT : TileBackend::kHashed;
  const std::int64_t memory = integer(memory_size, "memory_size");
  if (memory < 0) raise(PyExc_ValueError, "memory_size: expected an integer >= 0");
  c.memory_size = static_cast<std::size_t>(memory);
  c.hash_seed = seed_number(hash_seed, "hash_seed");
  return c;
}

class PyTileCoder {
 public:
  explicit PyTileCoder(const TileCoderConfig& c)
      : coder_(value_or_raise(TileCoder::create(c))), x_(coder_.max_active()) {}

  py::array code(py::handle inputs) {
    const auto a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(inputs);
    if (!a || a.ndim() != 1) {
      PyErr_Clear();
      raise(PyExc_TypeError, "inputs: expected a 1-D sequence of numbers");
    }
    if (static_cast<std::size_t>(a.size()) < coder_.min_inputs())
      raise(PyExc_ValueError, fmt::format("inputs: {} values, but the coder reads index {}: "
                                          "expected at least {}",
                                          a.size(), coder_.min_inputs() - 1, coder_.min_inputs()));
    x_.clear();
    coder_.append(std::span<const double>(a.data(), static_cast<std::size_t>(a.size())), 0, &x_,
                  &diagnostics_);
    const std::span<const FeatureIndex> idx = x_.indices();
    return py::array_t<FeatureIndex>(static_cast<py::ssize_t>(idx.size()), idx.data());
  }

  const TileCoder& coder() const { return coder_; }
  const FeatureDiagnostics& diagnostics() const { return diagnostics_; }

 private:
  TileCoder coder_;
  SparseVector x_;
  FeatureDiagnostics diagnostics_;
};

}  // namespace

void add_tiles(py::module_& m) {
  py::class_<PyIHT>(m, "IHT", R"(tiles3.py's index hash table: tuples of tile coordinates to indices
0, 1, 2, ... in first-seen order; once full, new tuples collide (hash % size)
and overfullCount counts them. IHT(size) with 1 <= size <= 2^32 - 1.)")
      .def(py::init<py::handle>(), py::arg("sizeval"))
      .def_property_readonly("size", [](const PyIHT& h) { return h.iht().size(); })
      .def(
          "count", [](const PyIHT& h) { return h.iht().count(); }, "The number of stored tuples.")
      .def(
          "fullp", [](const PyIHT& h) { return h.iht().full(); }, "Whether count() >= size.")
      .def_property_readonly("overfullCount",
                             [](const PyIHT& h) { return h.iht().overfull_count(); })
      .def_property_readonly("overfull_count",
                             [](const PyIHT& h) { return h.iht().overfull_count(); })
      .def(
          "getindex",
          [](PyIHT& h, py::handle obj, bool readonly) -> py::object {
            const std::vector<std::int64_t> coords = ints_of(obj, "obj");
            const FeatureIndex i = h.iht().get_index(coords, readonly);
            if (i == tiles3::kNoTile) return py::none();
            return py::int_(i);
          },
          py::arg("obj"), py::arg("readonly") = false,
          "The index of a tuple of integers (None for an unseen tuple when readonly).")
      .def("__len__", [](const PyIHT& h) { return h.iht().count(); })
      .def("__repr__", [](const PyIHT& h) {
        return fmt::format("horde.IHT({}) with {} tuples, overfullCount {}", h.iht().size(),
                           h.iht().count(), h.iht().overfull_count());
      });

  m.def(
      "tiles",
      [](py::handle iht, py::handle numtilings, py::handle floats, py::handle ints, bool readonly,
         bool readOnly) {
        return tile(iht, numtilings, floats, nullptr, ints, readonly || readOnly);
      },
      py::arg("ihtORsize"), py::arg("numtilings"), py::arg("floats"), py::arg("ints") = py::none(),
      py::arg("readonly") = false, py::arg("readOnly") = false,
      R"(tiles3.py's tiles(ihtORsize, numtilings, floats, ints=[], readOnly=False).

One index per tiling, as a list: from a horde.IHT, modulo an integer size, or
the raw coordinate lists for None. A read-only look-up of an unseen tile gives
None. Scale floats first so that one unit spans one tile.)");
  m.def(
      "tileswrap",
      [](py::handle iht, py::handle numtilings, py::handle floats, py::handle wrapwidths,
         py::handle ints, bool readonly, bool readOnly) {
        return tile(iht, numtilings, floats, &wrapwidths, ints, readonly || readOnly);
      },
      py::arg("ihtORsize"), py::arg("numtilings"), py::arg("floats"), py::arg("wrapwidths"),
      py::arg("ints") = py::none(), py::arg("readonly") = false, py::arg("readOnly") = false,
      R"(tiles3.py's tileswrap(ihtORsize, numtilings, floats, wrapwidths, ints=[], readOnly=False).

Float k wraps around with period wrapwidths[k] tiles; None, False or 0 do not
wrap, True is 1, missing widths at the end do not wrap.)");
  m.def(
      "hashed_tiles",
      [](py::handle mm, py::handle numtilings, py::handle floats, py::handle ints,
         py::handle seed) { return hashed(mm, numtilings, floats, nullptr, ints, seed); },
      py::arg("m"), py::arg("numtilings"), py::arg("floats"), py::arg("ints") = py::none(),
      py::arg("seed") = 0,
      "The tiles3 geometry with each tile's coordinates hashed straight to [0, m): no table, "
      "any m up to 2^32 - 1 (docs/features.md). Tiles of one call may collide.");
  m.def(
      "hashed_tileswrap",
      [](py::handle mm, py::handle numtilings, py::handle floats, py::handle wrapwidths,
         py::handle ints,
         py::handle seed) { return hashed(mm, numtilings, floats, &wrapwidths, ints, seed); },
      py::arg("m"), py::arg("numtilings"), py::arg("floats"), py::arg("wrapwidths"),
      py::arg("ints") = py::none(), py::arg("seed") = 0,
      "hashed_tiles() with the tileswrap() geometry.");
  m.def(
      "hash_coords",
      [](py::handle coords, py::handle seed) {
        return hash_coords(ints_of(coords, "coords"), seed_number(seed, "seed"));
      },
      py::arg("coords"), py::arg("seed") = 0,
      "The 64-bit hash of a tuple of integer coordinates that hashed_tiles() reduces mod m.");

  py::class_<PyTileCoder>(m, "TileCoder",
                          R"(A configured tile coder over an input array (docs/features.md).

TileCoder(inputs, num_tilings=8, layout='joint', backend='iht', memory_size=0,
          hash_seed=0, name='')

inputs: one dict per input: index (into the array; default its position), min,
max (the range, clipped, or wrapped when wrap=True), tiles (across the range).
layout: 'joint' (one set of tilings over all inputs) or 'independent' (one per
input). backend: 'iht' (tiles3 indices; memory_size 0 sizes the table to fit
every reachable tile) or 'hashed' (memory_size required). Calling the coder on
an array returns the active indices (uint32).)")
      .def(py::init([](py::handle inputs, py::handle num_tilings, const std::string& layout,
                       const std::string& backend, py::handle memory_size, py::handle hash_seed,
                       const std::string& name) {
             return std::make_unique<PyTileCoder>(
                 coder_config(inputs, num_tilings, layout, backend, memory_size, hash_seed, name));
           }),
           py::arg("inputs"), py::arg("num_tilings") = 8, py::arg("layout") = "joint",
           py::arg("backend") = "iht", py::arg("memory_size") = 0, py::arg("hash_seed") = 0,
           py::arg("name") = "")
      .def("__call__", &PyTileCoder::code, py::arg("inputs"),
           "The active features of these readings, as an array of indices.")
      .def_property_readonly(
          "size", [](const PyTileCoder& c) { return c.coder().size(); }, "The number of features.")
      .def_property_readonly("max_active",
                             [](const PyTileCoder& c) { return c.coder().max_active(); })
      .def_property_readonly("min_inputs",
                             [](const PyTileCoder& c) { return c.coder().min_inputs(); })
      .def_property_readonly("diagnostics", [](const PyTileCoder& c) {
        const FeatureDiagnostics& d = c.diagnostics();
        py::dict out;
        out["computes"] = d.computes;
        out["degraded_computes"] = d.degraded_computes;
        out["non_finite_inputs"] = d.non_finite_inputs;
        out["merged_tiles"] = d.merged_tiles;
        return out;
      });
}

}  // namespace horde::python
