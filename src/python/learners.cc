// horde.Learner and horde.ControlLearner: every learner of the registry, with
// the names and parameters of `horde learn` (src/cli/learn.cc) and the
// transition log's conventions (docs/transition-log.md), so that the same
// stream gives the same weights through Python as through the CLI.
//
//   l = horde.Learner("gtd", 1024, alpha=0.01, eta=0.1, lambda_=0.9)
//   l.update(x=[0, 7], xp=[1, 7], r=1.0, gamma=0.9, rho=1.5)
//   l.w      # numpy view of the weights, no copy
#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "horde/engine/finite_state.h"
#include "horde/learners/control_registry.h"
#include "horde/learners/registry.h"
#include "horde/state/checkpoint.h"
#include "horde/state/state_visitor.h"
#include "python/bindings.h"
#include "questions/loader.h"

namespace horde::python {
namespace {

// ---- parameters: the names of `horde learn`, without the dashes -------------------

// A LearnerParams field set from a keyword of its own. alpha_h is not here:
// it comes from eta or alpha_h, as in `horde learn`.
struct ParamKey {
  const char* key;
  double LearnerParams::*member;
  bool has_default;  // the default of `horde learn` when it has one
  double default_value;
};
constexpr ParamKey kParamKeys[] = {
    {"alpha", &LearnerParams::alpha, false, 0.0},
    {"beta", &LearnerParams::beta, false, 0.0},
    {"zeta", &LearnerParams::zeta, false, 0.0},
    {"psi0", &LearnerParams::psi0, false, 0.0},
    {"psi_max", &LearnerParams::psi_max, false, 0.0},
    {"rho_bar", &LearnerParams::rho_bar, true, 1.0},
    {"c_bar", &LearnerParams::c_bar, true, 1.0},
    {"tdrc_beta", &LearnerParams::tdrc_beta, true, 1.0},
    {"epsilon", &LearnerParams::epsilon, false, 0.0},
};
// The keywords that are not learner parameters.
constexpr const char* kOptionKeys[] = {
    "n_demons",          "dtype",   "trace",           "trace_threshold",
    "trace_max_entries", "lambda_", "divergence_limit"};

// What `horde learn` calls kDivergenceLimit.
constexpr double kDefaultDivergenceLimit = 1e12;

// How far from 1 the probabilities of pi_next may sum.
constexpr double kProbabilitySumTolerance = 1e-6;

// The keywords a learner reads, as messages list them: "alpha, eta or alpha_h".
std::string describe_uses(const LearnerInfo& info) {
  std::string out;
  for (const std::string_view field : info.uses)
    out += (out.empty() ? "" : ", ") + std::string(field == "alpha_h" ? "eta or alpha_h" : field);
  return out.empty() ? "no parameters" : out;
}

std::string algorithm_names(bool control) {
  std::string names;
  for (const LearnerInfo& info : learners())
    if (info.control == control) names += fmt::format("{}{}", names.empty() ? "" : ", ", info.name);
  return names;
}

// The learner of this name, of the kind asked for; ValueError otherwise.
const LearnerInfo& find_info(const std::string& algorithm, bool control) {
  const LearnerInfo* info = find_learner(algorithm);
  if (info == nullptr)
    raise(PyExc_ValueError, fmt::format("unknown algorithm '{}': expected one of {}", algorithm,
                                        algorithm_names(control)));
  if (info->control && !control)
    raise(PyExc_ValueError, fmt::format("{} is a control learner (it learns action values): use "
                                        "horde.ControlLearner, or a prediction learner: one of {}",
                                        info->name, algorithm_names(false)));
  if (!info->control && control)
    raise(PyExc_ValueError,
          fmt::format("{} is a prediction learner (it learns state values): use horde.Learner, "
                      "or a control learner: one of {}",
                      info->name, algorithm_names(true)));
  return *info;
}

// Everything the keywords of a constructor say.
struct LearnerOptions {
  LearnerSpec spec;
  std::size_t n_demons = 1;
  bool float32 = false;
  double lambda = 0.0;  // the lambda of an update that gives none
  double divergence_limit = kDefaultDivergenceLimit;
};

// A keyword that is neither a parameter nor an option: TypeError, as Python
// says for an unexpected keyword, with the nearest names.
[[noreturn]] void unknown_keyword(const std::string& key, const LearnerInfo& info, bool control) {
  std::vector<std::string> names = {"eta", "alpha_h"};
  for (const ParamKey& p : kParamKeys) names.emplace_back(p.key);
  for (const char* o : kOptionKeys)
    if (!(control && std::string_view(o) == "n_demons")) names.emplace_back(o);
  const std::string hint = key == "lambda" || key == "lam"
                               ? " (lambda is spelt lambda_ in Python)"
                               : questions_internal::did_you_mean(key, names);
  raise(PyExc_TypeError, fmt::format("unknown keyword '{}'{}: algorithm {} uses {}", key, hint,
                                     info.name, describe_uses(info)));
}

// Fills spec.params from the keywords the learner reads and rejects those it
// does not, with the messages of `horde learn` (keywords for flags).
void resolve_params(const py::dict& given, const LearnerInfo& info, LearnerSpec* spec) {
  const std::string uses = describe_uses(info);
  for (const ParamKey& p : kParamKeys) {
    const bool has = given.contains(p.key);
    if (!uses_param(info, p.key)) {
      if (has)
        raise(PyExc_ValueError, fmt::format("{} is not a parameter of algorithm {} (it uses {})",
                                            p.key, info.name, uses));
      continue;
    }
    if (has) {
      spec->params.*p.member = finite_number(given[p.key], p.key);
    } else if (p.has_default) {
      spec->params.*p.member = p.default_value;
    } else {
      raise(PyExc_ValueError,
            fmt::format("algorithm {} needs {} (it uses {})", info.name, p.key, uses));
    }
  }
  const bool eta = given.contains("eta"), alpha_h = given.contains("alpha_h");
  if (!uses_param(info, "alpha_h")) {
    if (eta || alpha_h)
      raise(PyExc_ValueError,
            fmt::format("{} is not a parameter of algorithm {} (it has no second weights h; it "
                        "uses {})",
                        eta ? "eta" : "alpha_h", info.name, uses));
    return;
  }
  if (eta && alpha_h)
    raise(PyExc_ValueError, "give either eta (alpha_h = eta * alpha) or alpha_h, not both");
  if (!eta && !alpha_h)
    raise(PyExc_ValueError,
          fmt::format("algorithm {} needs the step size of h: give eta (alpha_h = eta * alpha) or "
                      "alpha_h",
                      info.name));
  if (eta) {
    const double e = finite_number(given["eta"], "eta");
    if (e < 0.0)
      raise(PyExc_ValueError, fmt::format("eta = {} is out of range: expected a number >= 0", e));
    spec->params.alpha_h = e * spec->params.alpha;
  } else {
    spec->params.alpha_h = finite_number(given["alpha_h"], "alpha_h");
  }
}

std::size_t positive_count(py::handle value, std::string_view field, std::uint64_t max) {
  const std::int64_t n = integer(value, field);
  if (n < 1 || static_cast<std::uint64_t>(n) > max)
    raise(PyExc_ValueError,
          fmt::format("{} = {} is out of range: expected an integer in [1, {}]", field, n, max));
  return static_cast<std::size_t>(n);
}

LearnerOptions parse_options(const LearnerInfo& info, bool control, const py::kwargs& kwargs) {
  LearnerOptions o;
  o.spec.algorithm = std::string(info.name);
  py::dict params;
  for (const auto& [k, v] : kwargs) {
    const std::string key = py::str(k);
    if (key == "n_demons" && !control) {
      o.n_demons = positive_count(v, "n_demons", std::uint64_t{1} << 24);
    } else if (key == "dtype") {
      const std::string d = py::str(py::module_::import("numpy").attr("dtype")(v));
      if (d != "float64" && d != "float32")
        raise(PyExc_ValueError,
              fmt::format("dtype = {}: expected float64 (the default) or float32", d));
      o.float32 = d == "float32";
    } else if (key == "trace") {
      const std::string t = py::str(v);
      if (t != "sparse" && t != "dense")
        raise(PyExc_ValueError,
              fmt::format("trace = '{}': expected 'sparse' (bounded) or 'dense' (exact)", t));
      o.spec.trace.kind = t == "dense" ? TraceOptions::Kind::kDense : TraceOptions::Kind::kSparse;
    } else if (key == "trace_threshold") {
      o.spec.trace.threshold = finite_number(v, "trace_threshold");
      if (o.spec.trace.threshold < 0.0)
        raise(PyExc_ValueError,
              fmt::format("trace_threshold = {} is out of range: expected a number >= 0",
                          o.spec.trace.threshold));
    } else if (key == "trace_max_entries") {
      const std::int64_t n = integer(v, "trace_max_entries");
      if (n < 1)
        raise(PyExc_ValueError,
              fmt::format("trace_max_entries = {} is out of range: expected at least 1", n));
      o.spec.trace.max_entries = static_cast<std::size_t>(n);
    } else if (key == "lambda_") {
      o.lambda = unit_number(v, "lambda_");
    } else if (key == "divergence_limit") {
      o.divergence_limit = v.is_none() ? INFINITY : number(v, "divergence_limit");
      if (!(o.divergence_limit > 0))
        raise(PyExc_ValueError, "divergence_limit: expected a number > 0, or None for no check");
    } else {
      bool known = key == "eta" || key == "alpha_h";
      for (const ParamKey& p : kParamKeys) known = known || key == p.key;
      if (!known) unknown_keyword(key, info, control);
      params[k] = v;
    }
  }
  resolve_params(params, info, &o.spec);
  if (Status s = validate(o.spec); !s.ok()) raise_status(s);
  return o;
}

// Refuses weights that could not fit in this machine's memory before
// allocating them, as `horde learn` does (an allocation that large would be
// killed, not refused).
void check_memory(std::size_t n_features, std::size_t n_demons, const LearnerInfo& info,
                  const LearnerOptions& o) {
  const long pages = sysconf(_SC_PHYS_PAGES), page = sysconf(_SC_PAGE_SIZE);
  if (pages <= 0 || page <= 0) return;
  const double physical = static_cast<double>(pages) * static_cast<double>(page);
  const double vectors = (info.has_h ? 2.0 : 1.0) * static_cast<double>(n_demons) +
                         (o.spec.trace.kind == TraceOptions::Kind::kDense ? 1.0 : 0.0);
  const double needed = static_cast<double>(n_features) * (o.float32 ? 4.0 : 8.0) * vectors;
  if (needed < physical) return;
  raise(PyExc_MemoryError,
        fmt::format("{} features need {:.1f} GiB of weights, more than this machine's {:.1f} GiB "
                    "of memory",
                    n_features, needed / (1 << 30), physical / (1 << 30)));
}

// The number of features: 1 to 2^32, as `horde learn --features`.
std::size_t feature_count(py::handle n) {
  return positive_count(n, "n_features", std::uint64_t{1} << 32);
}

py::dict params_dict(const LearnerInfo& info, const LearnerOptions& o) {
  py::dict d;
  for (const ParamKey& p : kParamKeys)
    if (uses_param(info, p.key)) d[p.key] = o.spec.params.*p.member;
  if (uses_param(info, "alpha_h")) d["alpha_h"] = o.spec.params.alpha_h;
  d["lambda_"] = o.lambda;
  d["trace"] = o.spec.trace.kind == TraceOptions::Kind::kDense ? "dense" : "sparse";
  d["trace_threshold"] = o.spec.trace.threshold;
  d["trace_max_entries"] = o.spec.trace.max_entries;
  return d;
}

// ---- weights as numpy --------------------------------------------------------------

// A numpy view of (n_features x n_demons) feature-major weights, kept alive
// by `owner`: the WeightMatrix is allocated once and never moves.
template <typename Real>
py::array weight_view(WeightMatrix<Real>& w, py::handle owner, bool flatten) {
  std::vector<py::ssize_t> shape = {static_cast<py::ssize_t>(w.n_features())};
  std::vector<py::ssize_t> strides = {static_cast<py::ssize_t>(sizeof(Real) * w.n_demons())};
  if (!flatten) {
    shape.push_back(static_cast<py::ssize_t>(w.n_demons()));
    strides.push_back(static_cast<py::ssize_t>(sizeof(Real)));
  }
  return py::array_t<Real>(shape, strides, w.data().data(), owner);
}

// Copies `in` (broadcast to the view's shape) into the weights, refusing
// non-finite weights (ValueError naming `field` and the first bad index) with
// the weights unchanged: they are converted and checked in a copy first.
void assign_weights(py::array view, py::handle in, std::string_view field) {
  const py::module_ np = py::module_::import("numpy");
  const py::array given = np.attr("empty_like")(view);
  np.attr("copyto")(given, in, py::arg("casting") = "same_kind");
  const py::array bad = np.attr("argwhere")(np.attr("logical_not")(np.attr("isfinite")(given)));
  if (bad.shape(0) > 0) {
    const py::list first = bad.attr("__getitem__")(0).attr("tolist")();
    std::string index;
    for (py::handle i : first) index += (index.empty() ? "" : ", ") + std::string(py::str(i));
    const py::object value = given.attr("__getitem__")(py::tuple(first));
    raise(PyExc_ValueError, fmt::format("{}[{}] = {}: expected finite weights", field, index,
                                        std::string(py::str(value))));
  }
  np.attr("copyto")(view, given);
}

// ---- checkpoints of one learner ------------------------------------------------------

constexpr const char* kLearnerPrefix = "learner/";

// The sections that identify a learner file: what it is and its sizes.
struct Identity {
  std::string algorithm;
  std::vector<std::uint32_t>
      sizes;  // n_features (low, high 32 bits), n_demons or n_actions, float32
};

void check_identity(const Checkpoint& c, const Identity& me) {
  const Result<std::string_view> algorithm = c.string("python/algorithm");
  const Result<std::span<const std::uint32_t>> sizes = c.u32("python/sizes");
  if (!algorithm.ok() || !sizes.ok())
    raise(PyExc_ValueError, fmt::format("{}: not a learner checkpoint written by horde's Python "
                                        "module (no python/algorithm and python/sizes sections)",
                                        c.path()));
  if (algorithm.value() != me.algorithm ||
      !std::equal(sizes.value().begin(), sizes.value().end(), me.sizes.begin(), me.sizes.end()))
    raise(PyExc_ValueError,
          fmt::format("{}: a checkpoint of a {} learner of another shape or precision; this "
                      "learner is {}",
                      c.path(), algorithm.value(), me.algorithm));
}

// Saves the learner's state and the Python side's (gamma_t, the update
// count) to `path`, atomically.
template <typename L>
void save_learner(L& learner, const Identity& id, double& gamma_t, std::uint64_t& updates,
                  const std::string& path) {
  CheckpointWriter writer;
  writer.add_string("python/algorithm", id.algorithm);
  writer.add_u32("python/sizes", id.sizes);
  StateSaver saver(kLearnerPrefix, &writer);
  learner.visit_state(saver);
  saver.set_prefix("python/");
  saver.visit("gamma_t", gamma_t);
  saver.visit("updates", updates);
  if (Status s = writer.write_atomically(path); !s.ok()) raise_status(s, StatusContext::kFile);
}

// Loads the checkpoint at `path` into `learner` in place, so that numpy views
// of its weights stay valid: first into `fresh` (a learner of the same spec
// and sizes), which a bad file may leave half-loaded, and only when that
// succeeded into `learner` itself, which then cannot fail.
template <typename L>
void restore_learner(L& learner, std::unique_ptr<L> fresh, const Identity& id, double* gamma_t,
                     std::uint64_t* updates, const std::string& path) {
  Checkpoint c = value_or_raise(Checkpoint::read(path), StatusContext::kFile);
  check_identity(c, id);
  auto load = [&](L& into, double* g, std::uint64_t* n) {
    StateLoader loader(kLearnerPrefix, c);
    into.visit_state(loader);
    loader.set_prefix("python/");
    loader.visit("gamma_t", *g);
    loader.visit("updates", *n);
    return loader.status();
  };
  double g = 0.0;
  std::uint64_t n = 0;
  if (Status s = load(*fresh, &g, &n); !s.ok()) raise_status(s, StatusContext::kFile);
  // Checksums that agree do not make a NaN weight one a learner wrote.
  FiniteStateCheck finite;
  PrefixedVisitor named(kLearnerPrefix, finite);
  fresh->visit_state(named);
  if (!finite.ok())
    raise_status(Status::Corruption(path + ": " + finite.status().message()), StatusContext::kFile);
  if (Status s = load(learner, gamma_t, updates); !s.ok()) raise_status(s, StatusContext::kFile);
}

// ---- the prediction learner ------------------------------------------------------

// Whether two sparse vectors hold the same (index, value) pairs, in any order
// (the chaining check of the true online learners, as `horde learn` does it).
bool same_features(SparseView a, SparseView b) {
  if (a.size() != b.size()) return false;
  std::vector<std::pair<FeatureIndex, double>> pa, pb;
  for (std::size_t j = 0; j < a.size(); ++j) pa.emplace_back(a.indices[j], a.value(j));
  for (std::size_t j = 0; j < b.size(); ++j) pb.emplace_back(b.indices[j], b.value(j));
  std::sort(pa.begin(), pa.end());
  std::sort(pb.begin(), pb.end());
  return pa == pb;
}

class PyLearner {
 public:
  PyLearner(const std::string& algorithm, py::handle n_features, const py::kwargs& kwargs)
      : info_(&find_info(algorithm, /*control=*/false)),
        options_(parse_options(*info_, false, kwargs)),
        n_features_(feature_count(n_features)) {
    check_memory(n_features_, options_.n_demons, *info_, options_);
    if (options_.float32)
      f_ = make_learner<float>();
    else
      d_ = make_learner<double>();
    needs_chain_ = info_->name == "totd" || info_->name == "togtd";
    r_.assign(options_.n_demons, 0.0);
    z_.assign(options_.n_demons, 0.0);
  }

  template <typename F>
  decltype(auto) apply(F&& f) {
    return d_ ? f(*d_) : f(*f_);
  }
  template <typename F>
  decltype(auto) apply(F&& f) const {
    return d_ ? f(*d_) : f(*f_);
  }

  void update(py::handle x, py::handle xp, py::handle r, py::handle gamma, py::handle rho,
              py::handle pi, py::handle mu, py::handle z, py::handle lambda, py::handle interest,
              py::handle gamma_t) {
    x_.read(x, "x", n_features_, &seen_);
    xp_.read(xp, "xp", n_features_, &seen_);
    per_demon(r, "r", options_.n_demons, &r_);
    if (z.is_none())
      std::fill(z_.begin(), z_.end(), 0.0);
    else
      per_demon(z, "z", options_.n_demons, &z_);
    Transition t{.x_t = x_.view(), .x_tp1 = xp_.view()};
    t.gamma_tp1 = unit_number(gamma, "gamma");
    t.gamma_t = gamma_t.is_none() ? gamma_prev_ : unit_number(gamma_t, "gamma_t");
    read_ratio(rho, pi, mu, &t);
    t.lambda = lambda.is_none() ? options_.lambda : unit_number(lambda, "lambda_");
    t.interest = interest.is_none() ? 1.0 : finite_number(interest, "interest");
    if (t.interest < 0.0)
      raise(PyExc_ValueError,
            fmt::format("interest = {} is out of range: expected a number >= 0", t.interest));
    check_chain(t);
    apply([&](auto& l) {
      if (t.gamma_t == 0.0) l.reset_traces();
      l.update(t, r_, z_);
      const double m = l.max_abs_touched(t);
      // The update is applied whether or not it diverged, so everything it
      // chains to the next one is recorded before the check raises.
      ++updates_;
      gamma_prev_ = t.gamma_tp1;
      if (needs_chain_) {
        const SparseView v = xp_.view();
        prev_xp_indices_.assign(v.indices.begin(), v.indices.end());
        prev_xp_values_.assign(v.values.begin(), v.values.end());
      }
      if (!(m <= options_.divergence_limit))
        raise(diverged_error(),
              fmt::format("diverged at update {}: a weight reached |w| = {:.6g}, beyond {:g}",
                          updates_, m, options_.divergence_limit));
    });
  }

  py::object value(py::handle x) {
    x_.read(x, "x", n_features_, &seen_);
    std::vector<double> out(options_.n_demons);
    apply([&](auto& l) { l.predict(x_.view(), out); });
    if (options_.n_demons == 1) return py::float_(out[0]);
    return py::array_t<double>(static_cast<py::ssize_t>(out.size()), out.data());
  }

  void reset_traces() {
    apply([](auto& l) { l.reset_traces(); });
    gamma_prev_ = 0.0;
  }

  py::array w(py::handle self) {
    const bool flat = options_.n_demons == 1;
    return d_ ? weight_view(d_->w(), self, flat) : weight_view(f_->w(), self, flat);
  }

  py::object h() const {
    if (!info_->has_h) return py::none();
    std::vector<py::ssize_t> shape = {static_cast<py::ssize_t>(n_features_)};
    if (options_.n_demons > 1) shape.push_back(static_cast<py::ssize_t>(options_.n_demons));
    py::array_t<double> out(shape);
    apply([&](const auto& l) {
      l.copy_h(std::span<double>(out.mutable_data(), n_features_ * options_.n_demons));
    });
    return out;
  }

  void set_h(py::handle in) {
    if (!info_->has_h)
      raise(PyExc_AttributeError, fmt::format("algorithm {} has no second weights h", info_->name));
    std::vector<py::ssize_t> shape = {static_cast<py::ssize_t>(n_features_)};
    if (options_.n_demons > 1) shape.push_back(static_cast<py::ssize_t>(options_.n_demons));
    py::array_t<double> buffer(shape);
    assign_weights(buffer, in, "h");
    apply([&](auto& l) {
      l.set_h(std::span<const double>(buffer.data(), n_features_ * options_.n_demons));
    });
  }

  void save(py::handle where) {
    const std::string path = path_of(where);
    apply([&](auto& l) { save_learner(l, identity(), gamma_prev_, updates_, path); });
    // The chain check starts afresh after a restore; nothing to save for it.
  }

  void restore(py::handle where) {
    const std::string path = path_of(where);
    if (d_)
      restore_learner(*d_, make_learner<double>(), identity(), &gamma_prev_, &updates_, path);
    else
      restore_learner(*f_, make_learner<float>(), identity(), &gamma_prev_, &updates_, path);
    prev_xp_indices_.clear();
    prev_xp_values_.clear();
    chain_known_ = false;
  }

  const LearnerInfo& info() const { return *info_; }
  const LearnerOptions& options() const { return options_; }
  std::size_t n_features() const { return n_features_; }
  std::uint64_t updates() const { return updates_; }
  double gamma_t() const { return gamma_prev_; }

 private:
  template <typename Real>
  std::unique_ptr<PredictionLearner<Real>> make_learner() const {
    return value_or_raise(
        make_prediction_learner<Real>(options_.spec, n_features_, options_.n_demons));
  }

  Identity identity() const {
    const std::uint64_t n = n_features_;
    return {std::string(info_->name),
            {static_cast<std::uint32_t>(n), static_cast<std::uint32_t>(n >> 32),
             static_cast<std::uint32_t>(options_.n_demons), options_.float32 ? 1u : 0u}};
  }

  // rho_t from rho, or from pi and mu, with the transition log's rules.
  void read_ratio(py::handle rho, py::handle pi, py::handle mu, Transition* t) const {
    const bool has_rho = !rho.is_none(), has_pi = !pi.is_none(), has_mu = !mu.is_none();
    if (has_rho && (has_pi || has_mu))
      raise(PyExc_ValueError, "rho: give either rho or pi and mu, not both");
    if (info_->needs_pi_mu && !(has_pi && has_mu))
      raise(PyExc_ValueError,
            fmt::format("pi: missing: algorithm {} needs pi and mu on every update{}", info_->name,
                        has_rho ? ", not rho" : ""));
    if (has_rho) {
      t->rho_t = finite_number(rho, "rho");
      if (t->rho_t < 0.0)
        raise(PyExc_ValueError,
              fmt::format("rho = {} is out of range: expected a number >= 0", t->rho_t));
      return;
    }
    if (!has_pi && !has_mu) return;  // on-policy: rho_t = 1
    if (!has_pi) raise(PyExc_ValueError, "pi: missing: mu is given, so pi is needed too");
    if (!has_mu) raise(PyExc_ValueError, "mu: missing: pi is given, so mu is needed too");
    t->pi_t = unit_number(pi, "pi");
    t->mu_t = unit_number(mu, "mu");
    if (t->mu_t == 0.0)
      raise(PyExc_ValueError,
            "mu = 0: the behaviour policy cannot have taken an action it never takes (expected "
            "a number in (0, 1])");
    t->rho_t = t->pi_t / t->mu_t;
  }

  // The true online learners carry w_{t-1}.x_t from one update to the next,
  // so inside an episode each x must be the previous xp.
  void check_chain(const Transition& t) {
    if (!needs_chain_) return;
    const bool known = chain_known_;
    chain_known_ = true;
    if (t.gamma_t == 0.0 || !known) return;
    const SparseView prev{prev_xp_indices_, prev_xp_values_};
    if (!same_features(t.x_t, prev))
      raise(PyExc_ValueError,
            fmt::format("x: differs from the previous update's xp; {} needs a chained stream "
                        "(each update's x is the previous update's xp until gamma = 0 ends the "
                        "episode)",
                        info_->name));
  }

  const LearnerInfo* info_;
  LearnerOptions options_;
  std::size_t n_features_;
  std::unique_ptr<PredictionLearner<double>> d_;  // exactly one of d_, f_
  std::unique_ptr<PredictionLearner<float>> f_;
  FeatureInput x_, xp_;
  IndexSet seen_;
  std::vector<double> r_, z_;  // (n_demons): C_{t+1}, Z_{t+1}
  double gamma_prev_ = 0.0;    // gamma_t of the next update: this one's gamma_{t+1}
  std::uint64_t updates_ = 0;
  bool needs_chain_ = false;
  bool chain_known_ = false;
  std::vector<FeatureIndex> prev_xp_indices_;
  std::vector<double> prev_xp_values_;
};

// ---- the control learner ------------------------------------------------------------

class PyControlLearner {
 public:
  PyControlLearner(const std::string& algorithm, py::handle n_features, py::handle n_actions,
                   const py::kwargs& kwargs)
      : info_(&find_info(algorithm, /*control=*/true)),
        options_(parse_options(*info_, true, kwargs)),
        n_features_(feature_count(n_features)),
        n_actions_(positive_count(n_actions, "n_actions", 1u << 16)) {
    check_memory(n_features_, 1, *info_, options_);
    if (options_.float32)
      f_ = make_learner<float>();
    else
      d_ = make_learner<double>();
    phi_t_.assign(n_actions_, FeatureInput{});
    phi_tp1_.assign(n_actions_, FeatureInput{});
    views_t_.assign(n_actions_, SparseView{});
    views_tp1_.assign(n_actions_, SparseView{});
    pi_tp1_.assign(n_actions_, 0.0);
  }

  template <typename F>
  decltype(auto) apply(F&& f) {
    return d_ ? f(*d_) : f(*f_);
  }

  void update(py::handle phi, py::handle a, py::handle phi_next, py::handle r, py::handle gamma,
              py::handle b, py::handle pi, py::handle pi_next, py::handle a_next, py::handle z,
              py::handle lambda, py::handle gamma_t) {
    ActionTransition t;
    t.phi_t = read_phi(phi, "phi", phi_t_, views_t_);
    t.a_t = action(a, "a");
    t.gamma_tp1 = unit_number(gamma, "gamma");
    t.gamma_t = gamma_t.is_none() ? gamma_prev_ : unit_number(gamma_t, "gamma_t");
    t.lambda = lambda.is_none() ? options_.lambda : unit_number(lambda, "lambda_");
    if (phi_next.is_none()) {
      if (t.gamma_tp1 != 0.0)
        raise(PyExc_ValueError,
              "phi_next: None is allowed only when gamma = 0 (the episode ends at S_{t+1})");
    } else {
      t.phi_tp1 = read_phi(phi_next, "phi_next", phi_tp1_, views_tp1_);
    }
    t.b_t = b.is_none() ? 1.0 : unit_number(b, "b");
    if (t.b_t == 0.0)
      raise(PyExc_ValueError,
            "b = 0: the behaviour policy cannot have taken an action it never takes (expected a "
            "number in (0, 1])");
    t.pi_t = pi.is_none() ? 1.0 : unit_number(pi, "pi");
    read_target(pi_next, t.gamma_tp1, &t);
    if (info_->name == "sarsa" && a_next.is_none())
      raise(PyExc_ValueError, "a_next: algorithm sarsa needs the next action A_{t+1}");
    t.a_tp1 = a_next.is_none() ? 0 : action(a_next, "a_next");
    const double c = finite_number(r, "r");
    const double zz = z.is_none() ? 0.0 : finite_number(z, "z");
    apply([&](auto& l) {
      if (t.gamma_t == 0.0) l.reset_traces();
      l.update(t, c, zz);
      const double m = l.max_abs_touched(t);
      ++updates_;
      gamma_prev_ = t.gamma_tp1;
      if (!(m <= options_.divergence_limit))
        raise(diverged_error(),
              fmt::format("diverged at update {}: a weight reached |w| = {:.6g}, beyond {:g}",
                          updates_, m, options_.divergence_limit));
    });
  }

  py::array action_values(py::handle phi) {
    const std::span<const SparseView> v = read_phi(phi, "phi", phi_t_, views_t_);
    py::array_t<double> q(static_cast<py::ssize_t>(n_actions_));
    apply([&](auto& l) { l.action_values(v, std::span<double>(q.mutable_data(), n_actions_)); });
    return q;
  }

  std::size_t greedy_action(py::handle phi) {
    const std::span<const SparseView> v = read_phi(phi, "phi", phi_t_, views_t_);
    return apply([&](auto& l) { return l.greedy_action(v); });
  }

  void reset_traces() {
    apply([](auto& l) { l.reset_traces(); });
    gamma_prev_ = 0.0;
  }

  py::array w(py::handle self) {
    return d_ ? weight_view(d_->w(), self, true) : weight_view(f_->w(), self, true);
  }

  py::object h() {
    if (!info_->has_h) return py::none();
    py::array_t<double> out(static_cast<py::ssize_t>(n_features_));
    apply([&](auto& l) { l.copy_h(std::span<double>(out.mutable_data(), n_features_)); });
    return out;
  }

  void save(py::handle where) {
    const std::string path = path_of(where);
    apply([&](auto& l) { save_learner(l, identity(), gamma_prev_, updates_, path); });
  }
  void restore(py::handle where) {
    const std::string path = path_of(where);
    if (d_)
      restore_learner(*d_, make_learner<double>(), identity(), &gamma_prev_, &updates_, path);
    else
      restore_learner(*f_, make_learner<float>(), identity(), &gamma_prev_, &updates_, path);
  }

  const LearnerInfo& info() const { return *info_; }
  const LearnerOptions& options() const { return options_; }
  std::size_t n_features() const { return n_features_; }
  std::size_t n_actions() const { return n_actions_; }
  std::uint64_t updates() const { return updates_; }

 private:
  template <typename Real>
  std::unique_ptr<ControlLearner<Real>> make_learner() const {
    return value_or_raise(make_control_learner<Real>(options_.spec, n_features_, n_actions_));
  }

  Identity identity() const {
    const std::uint64_t n = n_features_;
    return {std::string(info_->name),
            {static_cast<std::uint32_t>(n), static_cast<std::uint32_t>(n >> 32),
             static_cast<std::uint32_t>(n_actions_), options_.float32 ? 1u : 0u}};
  }

  std::size_t action(py::handle a, std::string_view field) const {
    const std::int64_t i = integer(a, field);
    if (i < 0 || static_cast<std::size_t>(i) >= n_actions_)
      raise(PyExc_ValueError, fmt::format("{} = {} is out of range: expected an action in [0, {})",
                                          field, i, n_actions_));
    return static_cast<std::size_t>(i);
  }

  // phi(s, a) for every action: a sequence of n_actions feature vectors.
  std::span<const SparseView> read_phi(py::handle phi, std::string_view field,
                                       std::vector<FeatureInput>& in,
                                       std::vector<SparseView>& out) {
    if (!PySequence_Check(phi.ptr()) ||
        PySequence_Size(phi.ptr()) != static_cast<Py_ssize_t>(n_actions_)) {
      PyErr_Clear();
      raise(PyExc_ValueError,
            fmt::format("{}: expected one feature vector per action ({} of them): phi(s, a) for "
                        "a = 0 .. {}",
                        field, n_actions_, n_actions_ - 1));
    }
    const py::sequence seq = py::reinterpret_borrow<py::sequence>(phi);
    for (std::size_t k = 0; k < n_actions_; ++k) {
      in[k].read(seq[k], fmt::format("{}[{}]", field, k), n_features_, &seen_);
      out[k] = in[k].view();
    }
    return out;
  }

  // pi(.|S_{t+1}) for GQ(lambda): n_actions probabilities; may be None only
  // at termination.
  void read_target(py::handle pi_next, double gamma_tp1, ActionTransition* t) {
    if (info_->name != "gq") return;
    if (pi_next.is_none()) {
      if (gamma_tp1 != 0.0)
        raise(PyExc_ValueError,
              "pi_next: algorithm gq needs the target policy's probabilities pi(.|S_{t+1}) "
              "(one per action) unless gamma = 0");
      return;
    }
    per_demon(pi_next, "pi_next", n_actions_, &pi_tp1_);
    double sum = 0.0;
    for (std::size_t k = 0; k < n_actions_; ++k) {
      if (pi_tp1_[k] < 0.0 || pi_tp1_[k] > 1.0)
        raise(PyExc_ValueError,
              fmt::format("pi_next[{}] = {} is out of range: expected a number in [0, 1]", k,
                          pi_tp1_[k]));
      sum += pi_tp1_[k];
    }
    // A distribution over the actions; the tolerance allows for rounding.
    if (!(std::abs(sum - 1.0) <= kProbabilitySumTolerance))
      raise(PyExc_ValueError,
            fmt::format("pi_next: the probabilities sum to {}: expected a distribution over the "
                        "{} actions (sum 1, to within {:g})",
                        sum, n_actions_, kProbabilitySumTolerance));
    t->pi_tp1 = pi_tp1_;
  }

  const LearnerInfo* info_;
  LearnerOptions options_;
  std::size_t n_features_;
  std::size_t n_actions_;
  std::unique_ptr<ControlLearner<double>> d_;  // exactly one of d_, f_
  std::unique_ptr<ControlLearner<float>> f_;
  std::vector<FeatureInput> phi_t_, phi_tp1_;    // (n_actions)
  std::vector<SparseView> views_t_, views_tp1_;  // (n_actions): views of the above
  std::vector<double> pi_tp1_;                   // (n_actions)
  IndexSet seen_;
  double gamma_prev_ = 0.0;
  std::uint64_t updates_ = 0;
};

py::list split_list(std::string_view list) {
  py::list out;
  while (!list.empty()) {
    const std::size_t comma = list.find(',');
    out.append(std::string(list.substr(0, comma)));
    if (comma == std::string_view::npos) break;
    list.remove_prefix(comma + 1);
  }
  return out;
}

py::dict info_dict(const LearnerInfo& info) {
  py::dict d;
  d["name"] = std::string(info.name);
  d["aliases"] = split_list(info.aliases);
  d["title"] = std::string(info.title);
  d["source"] = std::string(info.source);
  py::list uses;
  for (const std::string_view field : info.uses) uses.append(std::string(field));
  d["uses"] = uses;
  d["control"] = info.control;
  d["has_h"] = info.has_h;
  d["needs_pi_mu"] = info.needs_pi_mu;
  return d;
}

template <typename L>
std::string describe(const L& l, std::string_view cls, std::string sizes) {
  std::string params;
  for (const auto& [k, v] : params_dict(l.info(), l.options()))
    params += fmt::format(", {}={}", std::string(py::str(k)), std::string(py::repr(v)));
  return fmt::format("horde.{}('{}', {}{})", cls, l.info().name, sizes, params);
}

constexpr const char* kLearnerDoc =
    R"(A prediction learner of the registry: linear state values v(s) = w.x(s).

Learner(algorithm, n_features, *, n_demons=1, dtype='float64', lambda_=0.0,
        trace='sparse', trace_threshold=1e-8, trace_max_entries=2**20,
        divergence_limit=1e12, **parameters)

algorithm: a name or alias of `horde learn --algorithm` (horde.learners() lists
them). parameters: the flags of `horde learn` without dashes, '-' as '_':
alpha, eta or alpha_h (alpha_h = eta * alpha), beta, zeta, psi0, psi_max,
rho_bar, c_bar, tdrc_beta; each learner takes exactly those it uses.
lambda_ (lambda is a Python keyword) is the lambda of an update that gives none.
n_demons > 1 makes a group of demons sharing features, rho, gamma and lambda,
each with its own cumulant r and terminal pseudo-reward z.)";

constexpr const char* kUpdateDoc =
    R"(Learns from one transition S_t -> S_{t+1}, a line of a transition log.

update(x, xp, r, gamma, *, rho=None, pi=None, mu=None, z=0, lambda_=None,
       interest=1, gamma_t=None)

x, xp: x(S_t), x(S_{t+1}): a list or integer array of active indices (binary),
(indices, values), [index, value] pairs, a dense float array of n_features, or
None / [] (zero). r, z: the cumulant C_{t+1} and terminal pseudo-reward Z_{t+1}
(one per demon, or a scalar). gamma: gamma_{t+1}. rho, or pi and mu:
rho_t = pi / mu (default 1: on-policy). gamma_t defaults to the previous
update's gamma (0 at first and after reset_traces()): as in a transition log,
gamma_t = 0 starts an episode with fresh traces.)";

}  // namespace

void add_learners(py::module_& m) {
  m.def(
      "learners",
      [] {
        py::list out;
        for (const LearnerInfo& info : learners()) out.append(info_dict(info));
        return out;
      },
      "Every learner of the registry, prediction first: name, aliases, title, source, the "
      "parameters it uses, whether it is a control learner, has second weights h, needs pi and "
      "mu.");

  py::class_<PyLearner>(m, "Learner", kLearnerDoc)
      .def(py::init<const std::string&, py::handle, const py::kwargs&>(), py::arg("algorithm"),
           py::arg("n_features"))
      .def(
          "update",
          [](PyLearner& l, py::handle x, py::handle xp, py::handle r, py::handle gamma,
             py::handle rho, py::handle pi, py::handle mu, py::handle z, py::handle lambda,
             py::handle interest, py::handle gamma_t) {
            l.update(x, xp, r, gamma, rho, pi, mu, z, lambda, interest, gamma_t);
          },
          py::arg("x"), py::arg("xp"), py::arg("r"), py::arg("gamma"), py::kw_only(),
          py::arg("rho") = py::none(), py::arg("pi") = py::none(), py::arg("mu") = py::none(),
          py::arg("z") = py::none(), py::arg("lambda_") = py::none(),
          py::arg("interest") = py::none(), py::arg("gamma_t") = py::none(), kUpdateDoc)
      .def("value", &PyLearner::value, py::arg("x"),
           "w.x: a float for one demon, an array of n_demons for a group.")
      .def("predict", &PyLearner::value, py::arg("x"), "The same as value().")
      .def("reset_traces", &PyLearner::reset_traces,
           "Forgets the traces (and every per-episode quantity); the next update starts an "
           "episode (gamma_t = 0 unless given). Keeps the weights.")
      .def_property(
          "w", [](py::object self) { return self.cast<PyLearner&>().w(self); },
          [](py::object self, py::handle in) {
            assign_weights(self.cast<PyLearner&>().w(self), in, "w");
          },
          "The weights: a numpy view (no copy) of shape (n_features,), or (n_features, n_demons) "
          "for a group; writable. It keeps the learner alive.")
      .def_property("h", &PyLearner::h, &PyLearner::set_h,
                    "The second weights h (a copy), or None for a learner without them.")
      .def("save", &PyLearner::save, py::arg("path"),
           "Writes the learning state (weights, traces, every per-step quantity) to a "
           "checkpoint file, atomically.")
      .def("restore", &PyLearner::restore, py::arg("path"),
           "Replaces the learning state with a checkpoint saved from a learner of the same "
           "algorithm, parameters and sizes; on error the learner is unchanged.")
      .def_property_readonly("algorithm",
                             [](const PyLearner& l) { return std::string(l.info().name); })
      .def_property_readonly("info", [](const PyLearner& l) { return info_dict(l.info()); })
      .def_property_readonly("params",
                             [](const PyLearner& l) { return params_dict(l.info(), l.options()); })
      .def_property_readonly("n_features", &PyLearner::n_features)
      .def_property_readonly("n_demons", [](const PyLearner& l) { return l.options().n_demons; })
      .def_property_readonly(
          "dtype",
          [](const PyLearner& l) { return py::dtype(l.options().float32 ? "float32" : "float64"); })
      .def_property_readonly("updates", &PyLearner::updates, "Updates so far.")
      .def_property_readonly("gamma_t", &PyLearner::gamma_t,
                             "The gamma_t the next update uses unless it gives one.")
      .def("__repr__", [](const PyLearner& l) {
        return describe(l, "Learner",
                        fmt::format("{}{}", l.n_features(),
                                    l.options().n_demons > 1
                                        ? fmt::format(", n_demons={}", l.options().n_demons)
                                        : ""));
      });

  py::class_<PyControlLearner>(m, "ControlLearner",
                               R"(A control learner: linear action values q(s, a) = w.phi(s, a).

ControlLearner(algorithm, n_features, n_actions, *, dtype='float64', lambda_=0.0,
               trace='sparse', trace_threshold=1e-8, trace_max_entries=2**20,
               divergence_limit=1e12, **parameters)

algorithm: gq, greedy-gq, q, watkins-q, greedy-abq, sarsa, expected-sarsa (or an
alias); parameters as for Learner (expected-sarsa also takes epsilon). phi
arguments are one feature vector per action, phi(s, a), in any form Learner
takes.)")
      .def(py::init<const std::string&, py::handle, py::handle, const py::kwargs&>(),
           py::arg("algorithm"), py::arg("n_features"), py::arg("n_actions"))
      .def(
          "update",
          [](PyControlLearner& l, py::handle phi, py::handle a, py::handle phi_next, py::handle r,
             py::handle gamma, py::handle b, py::handle pi, py::handle pi_next, py::handle a_next,
             py::handle z, py::handle lambda, py::handle gamma_t) {
            l.update(phi, a, phi_next, r, gamma, b, pi, pi_next, a_next, z, lambda, gamma_t);
          },
          py::arg("phi"), py::arg("a"), py::arg("phi_next"), py::arg("r"), py::arg("gamma"),
          py::kw_only(), py::arg("b") = py::none(), py::arg("pi") = py::none(),
          py::arg("pi_next") = py::none(), py::arg("a_next") = py::none(),
          py::arg("z") = py::none(), py::arg("lambda_") = py::none(),
          py::arg("gamma_t") = py::none(),
          R"(Learns from S_t, A_t -> S_{t+1}.

update(phi, a, phi_next, r, gamma, *, b=1, pi=1, pi_next=None, a_next=None, z=0,
       lambda_=None, gamma_t=None)

phi, phi_next: phi(S_t, .), phi(S_{t+1}, .), one vector per action (phi_next may
be None when gamma = 0). a: A_t. b: b(A_t|S_t). pi, pi_next: pi(A_t|S_t) and
pi(.|S_{t+1}) for gq. a_next: A_{t+1} for sarsa. gamma_t chains as in Learner.)")
      .def("action_values", &PyControlLearner::action_values, py::arg("phi"),
           "q(s, a) = w.phi(s, a) for every action, as an array.")
      .def("greedy_action", &PyControlLearner::greedy_action, py::arg("phi"),
           "The action of largest q (the lowest index among ties).")
      .def("reset_traces", &PyControlLearner::reset_traces)
      .def_property(
          "w", [](py::object self) { return self.cast<PyControlLearner&>().w(self); },
          [](py::object self, py::handle in) {
            assign_weights(self.cast<PyControlLearner&>().w(self), in, "w");
          },
          "The weights: a numpy view (no copy) of shape (n_features,); writable.")
      .def_property_readonly("h", &PyControlLearner::h, "The second weights h (a copy), or None.")
      .def("save", &PyControlLearner::save, py::arg("path"))
      .def("restore", &PyControlLearner::restore, py::arg("path"))
      .def_property_readonly("algorithm",
                             [](const PyControlLearner& l) { return std::string(l.info().name); })
      .def_property_readonly("info", [](const PyControlLearner& l) { return info_dict(l.info()); })
      .def_property_readonly(
          "params", [](const PyControlLearner& l) { return params_dict(l.info(), l.options()); })
      .def_property_readonly("n_features", &PyControlLearner::n_features)
      .def_property_readonly("n_actions", &PyControlLearner::n_actions)
      .def_property_readonly("updates", &PyControlLearner::updates)
      .def("__repr__", [](const PyControlLearner& l) {
        return describe(l, "ControlLearner", fmt::format("{}, {}", l.n_features(), l.n_actions()));
      });
}

}  // namespace horde::python
