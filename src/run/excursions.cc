#include "horde/run/excursions.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <iterator>
#include <limits>
#include <optional>

#include "horde/engine/probe.h"
#include "horde/run/evaluation.h"
#include "horde/run/observers.h"
#include "horde/run/rollout_returns.h"
#include "horde/util/random.h"

namespace horde {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// The demons an excursion following policy p evaluates: those whose target
// policy it is, and a control demon whose greedy policy it is.
std::vector<std::size_t> demons_of(const HordeSpec& spec, std::size_t p) {
  std::vector<std::size_t> out;
  const PolicySpec& policy = spec.policies[p];
  for (std::size_t k = 0; k < spec.demons.size(); ++k) {
    const DemonSpec& d = spec.demons[k];
    if (d.policy == p || (d.kind == DemonSpec::Kind::kControl &&
                          policy.kind == PolicySpec::Kind::kGreedy && policy.demon == k))
      out.push_back(k);
  }
  return out;
}

}  // namespace

struct Excursions::Impl {
  enum class Phase { kLearning, kExcursion, kRecovery };

  Status close_excursion();
  void add_to_curves(const EvaluationSample& s);
  void choose(std::size_t p, bool has_state, std::size_t& action, double& b);

  ExcursionOptions options;
  const Horde* horde = nullptr;
  std::size_t policy = kNone;     // the target policy
  std::size_t behaviour = kNone;  // followed in recoveries; kNone: uniform
  double epsilon = 1e-3;          // the horde's return epsilon
  std::vector<std::size_t> demons;
  std::unique_ptr<HordeProbe> probe;
  PolicyReturns returns;
  Random rng{1};
  std::vector<double> probs;
  std::vector<double> predictions;  // v(S_t) of each of `demons`, kept at the start

  Phase phase = Phase::kLearning;
  std::uint64_t t0 = 0;             // S_t of the excursion in progress
  std::uint64_t taken = 0;          // its steps so far
  std::uint64_t recovery_left = 0;  // recovery states still to come
  std::size_t last_action = 0;

  EvaluationCurves curves;
  std::vector<std::uint64_t> window_index;  // (W) t / window_len of each stored window
  std::uint64_t window_len = 1000;
  std::uint64_t n_excursions = 0, n_excursion_steps = 0, n_recovery_steps = 0, n_samples = 0;
  std::optional<BufferedFile> csv;
};

Excursions::Excursions(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
Excursions::~Excursions() = default;

Result<std::unique_ptr<Excursions>> Excursions::create(const Horde& horde, ExcursionOptions options,
                                                       std::size_t behaviour_policy) {
  const HordeSpec& spec = horde.spec();
  const std::size_t p = spec.find_policy(options.policy);
  if (p == kNone) {
    std::string names;
    for (const PolicySpec& ps : spec.policies) names += (names.empty() ? "" : ", ") + ps.name;
    return Status::InvalidArgument(
        fmt::format("excursions: \"{}\" is not a policy of {} (its policies: {})", options.policy,
                    spec.file, names.empty() ? "none" : names));
  }
  if (!(options.probability >= 0.0 && options.probability <= 1.0))
    return Status::InvalidArgument(
        fmt::format("excursions: probability {} is not a probability (expected 0 <= p <= 1)",
                    options.probability));
  if (options.steps == 0) return Status::InvalidArgument("excursions: steps must be at least 1");
  if (options.recovery_min > options.recovery_max)
    return Status::InvalidArgument(
        fmt::format("excursions: recovery {}:{}: expected MIN:MAX with MIN <= MAX",
                    options.recovery_min, options.recovery_max));
  auto impl = std::make_unique<Impl>();
  impl->demons = demons_of(spec, p);
  if (impl->demons.empty())
    return Status::InvalidArgument(
        fmt::format("excursions: no demon of {} follows policy \"{}\": its excursions would "
                    "evaluate nothing",
                    spec.file, options.policy));
  auto probe = HordeProbe::create(horde);
  if (!probe.ok()) return probe.status();
  impl->probe = std::move(probe).value();
  auto returns =
      PolicyReturns::create(spec, impl->demons, impl->probe->signals(), impl->probe->values());
  if (!returns.ok()) return returns.status();
  impl->returns = std::move(returns).value();
  impl->options = std::move(options);
  impl->horde = &horde;
  impl->policy = p;
  impl->behaviour = behaviour_policy;
  impl->epsilon = spec.engine.return_epsilon;
  impl->probs.assign(spec.actions.size(), 0.0);
  impl->predictions.assign(impl->demons.size(), kNaN);
  const std::size_t n = spec.demons.size();
  EvaluationCurves& c = impl->curves;
  c.n_demons = n;
  c.total_n.assign(n, 0.0);
  c.total_ret.assign(n, 0.0);
  c.total_ret2.assign(n, 0.0);
  c.cut.assign(n, 0);
  return std::unique_ptr<Excursions>(new Excursions(std::move(impl)));
}

Status Excursions::start(const Horde& horde, std::uint64_t run_steps, std::uint64_t seed,
                         std::uint64_t resumed_at, bool appending) {
  Impl& m = *impl_;
  m.horde = &horde;
  m.phase = Impl::Phase::kLearning;
  m.returns.stop();
  // A generator of its own: the behaviour's draws, and so the learning
  // stream of a run without excursions, stay as they were.
  m.rng = Random(derive_seed(seed, {resumed_at, 0x657863}));
  if (m.curves.window_end.empty())
    m.window_len = m.options.window > 0 ? m.options.window
                   : run_steps > 0      ? std::max<std::uint64_t>(100, run_steps / 100)
                                        : 1000;
  if (!m.options.csv.empty() && !m.csv) {
    m.csv.emplace(m.options.csv);
    auto appended = m.csv->open(appending);
    if (!appended.ok()) return appended.status();
    if (!appended.value()) m.csv->buffer() += "demon,step,prediction,return,length,converged\n";
  }
  return Status::Ok();
}

bool Excursions::active() const { return impl_->phase != Impl::Phase::kLearning; }

void Excursions::Impl::choose(std::size_t p, bool has_state, std::size_t& action, double& b) {
  if (has_state && p != kNone)
    probe->policy(p, probs);
  else
    std::fill(probs.begin(), probs.end(), 1.0 / static_cast<double>(probs.size()));
  action = rng.pick(probs);
  b = probs[action];
}

bool Excursions::begin(const Horde& horde, std::uint64_t t, std::size_t& action, double& b) {
  Impl& m = *impl_;
  if (!(m.rng.uniform() < m.options.probability)) return false;
  const std::span<const double> v = horde.values();
  for (std::size_t i = 0; i < m.demons.size(); ++i) m.predictions[i] = v[m.demons[i]];
  horde.policy(m.policy, m.probs);
  action = m.rng.pick(m.probs);
  b = m.probs[action];
  // The probe starts from the horde's held readings and tile tables at S_t.
  m.probe->reset(horde);
  m.returns.start();
  m.phase = Impl::Phase::kExcursion;
  m.t0 = t;
  m.taken = 0;
  m.last_action = action;
  return true;
}

Status Excursions::off_step(std::span<const double> sensors, std::size_t& action, double& b) {
  Impl& m = *impl_;
  const bool has_state = m.probe->observe(sensors, static_cast<int>(m.last_action));
  if (m.phase == Impl::Phase::kExcursion) {
    ++m.taken;
    ++m.n_excursion_steps;
    // A state with a missing signal ends the returns that read it: not converged.
    if (!has_state)
      m.returns.stop();
    else
      m.returns.step(m.epsilon);
    if (m.returns.open() && m.taken < m.options.steps) {
      m.choose(m.policy, has_state, action, b);
      m.last_action = action;
      return Status::Ok();
    }
    if (Status s = m.close_excursion(); !s.ok()) return s;
    m.phase = Impl::Phase::kRecovery;
    m.recovery_left = m.rng.integer(m.options.recovery_min, m.options.recovery_max);
  } else {
    --m.recovery_left;
    ++m.n_recovery_steps;
  }
  // The behaviour's action, from the excursion's last state and from each
  // recovery state; the state it reaches after the last is learned from.
  m.choose(m.behaviour, has_state, action, b);
  m.last_action = action;
  if (m.recovery_left == 0) m.phase = Impl::Phase::kLearning;
  return Status::Ok();
}

Status Excursions::Impl::close_excursion() {
  if (returns.open()) returns.stop();  // cut at `steps`: not converged
  ++n_excursions;
  const HordeSpec& spec = horde->spec();
  for (std::size_t i = 0; i < demons.size(); ++i) {
    const EvaluationSample s{.step = t0,
                             .demon = demons[i],
                             .prediction = predictions[i],
                             .ret = returns.ret(i),
                             .length = returns.length(i),
                             .converged = returns.converged(i)};
    add_to_curves(s);
    ++n_samples;
    if (csv)
      fmt::format_to(std::back_inserter(csv->buffer()), "{},{},{:.17g},{:.17g},{},{}\n",
                     spec.demons[s.demon].name, s.step, s.prediction, s.ret, s.length,
                     s.converged ? 1 : 0);
  }
  return csv ? csv->maybe_flush() : Status::Ok();
}

void Excursions::Impl::add_to_curves(const EvaluationSample& s) {
  EvaluationCurves& c = curves;
  const std::size_t n = c.n_demons, k = s.demon;
  // A sample cut short, or of a frozen demon (no prediction), is not counted.
  if (!s.converged) {
    ++c.cut[k];
    return;
  }
  if (!std::isfinite(s.prediction)) return;
  const std::uint64_t w = s.step / window_len;
  if (window_index.empty() || window_index.back() != w) {
    window_index.push_back(w);
    c.window_end.push_back((w + 1) * window_len - 1);
    for (std::vector<double>* v : {&c.n, &c.sse, &c.sum_ret, &c.sum_ret2}) v->resize(v->size() + n);
  }
  const std::size_t at = (window_index.size() - 1) * n + k;
  const double e = s.prediction - s.ret;
  c.n[at] += 1.0;
  c.sse[at] += e * e;
  c.sum_ret[at] += s.ret;
  c.sum_ret2[at] += s.ret * s.ret;
  c.total_n[k] += 1.0;
  c.total_ret[k] += s.ret;
  c.total_ret2[k] += s.ret * s.ret;
  if (window_index.size() <= EvaluationCurves::kMaxWindows) return;
  // Windows twice as long: those that fall in one are merged, so memory stays
  // bounded on a run of any length.
  window_len *= 2;
  std::size_t out = 0;
  for (std::size_t i = 0; i < window_index.size(); ++i) {
    const std::uint64_t merged = window_index[i] / 2;
    const bool same = out > 0 && window_index[out - 1] == merged;
    const std::size_t to = same ? out - 1 : out;
    if (!same) {
      window_index[to] = merged;
      c.window_end[to] = (merged + 1) * window_len - 1;
      ++out;
    }
    for (std::vector<double>* v : {&c.n, &c.sse, &c.sum_ret, &c.sum_ret2})
      for (std::size_t d = 0; d < n; ++d) {
        const double x = (*v)[i * n + d];
        (*v)[to * n + d] = (same ? (*v)[to * n + d] : 0.0) + x;
      }
  }
  window_index.resize(out);
  c.window_end.resize(out);
  for (std::vector<double>* v : {&c.n, &c.sse, &c.sum_ret, &c.sum_ret2}) v->resize(out * n);
}

Status Excursions::finish() {
  Impl& m = *impl_;
  // An excursion the stream or a stop cut off gives no samples; the next
  // run starts learning.
  m.phase = Impl::Phase::kLearning;
  m.returns.stop();
  return m.csv ? m.csv->flush() : Status::Ok();
}

const ExcursionOptions& Excursions::options() const { return impl_->options; }
const std::vector<std::size_t>& Excursions::demons() const { return impl_->demons; }
const EvaluationCurves& Excursions::curves() const { return impl_->curves; }
std::uint64_t Excursions::excursions() const { return impl_->n_excursions; }
std::uint64_t Excursions::excursion_steps() const { return impl_->n_excursion_steps; }
std::uint64_t Excursions::recovery_steps() const { return impl_->n_recovery_steps; }
std::uint64_t Excursions::samples() const { return impl_->n_samples; }

std::string Excursions::summary_text(const Horde& horde) const {
  const Impl& m = *impl_;
  const EvaluationCurves& c = m.curves;
  std::string out = fmt::format(
      "excursions: {} following \"{}\" (p = {:g} per learned step, at most {} steps, recovery "
      "{}..{}): {} excursion steps, {} recovery steps, not learned from\n",
      m.n_excursions, m.options.policy, m.options.probability, m.options.steps,
      m.options.recovery_min, m.options.recovery_max, m.n_excursion_steps, m.n_recovery_steps);
  if (!m.options.csv.empty()) out += fmt::format("  every sample: {}\n", m.options.csv);
  // A policy may have hundreds of demons: the first few, then a count.
  constexpr std::size_t kShown = 10;
  for (std::size_t i = 0; i < m.demons.size(); ++i) {
    const std::size_t k = m.demons[i];
    if (i == kShown) {
      out += fmt::format("  and {} more demons\n", m.demons.size() - kShown);
      break;
    }
    const double cnt = c.total_n[k];
    const std::string name = horde.spec().demons[k].name;
    if (cnt < 1.0) {
      out += fmt::format("  {}: no counted excursion return ({} cut at {} steps)\n", name, c.cut[k],
                         m.options.steps);
      continue;
    }
    out += fmt::format("  {}: {} excursion returns, RMSE {:.4g}", name, cnt, c.rmse(k));
    if (const double nr = c.nrmse(k); std::isfinite(nr)) out += fmt::format(" (NRMSE {:.3g})", nr);
    out += fmt::format(", {} cut at {} steps\n", c.cut[k], m.options.steps);
  }
  return out;
}

}  // namespace horde
