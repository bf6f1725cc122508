// The probe: the engine's step without learning, over copies of the state
// that computing a state changes (held readings, tile tables), so that the
// horde itself is never touched. See probe.h.
#include "horde/engine/probe.h"

#include <algorithm>
#include <limits>
#include <optional>
#include <vector>

#include "engine/horde_impl.h"

namespace horde {

struct HordeProbe::Impl {
  const Horde::Impl* h = nullptr;
  std::vector<double> values;  // (n_demons), stable: formulas read it
  std::unique_ptr<SignalFrame> signals;
  std::vector<FeatureSet> sets;  // copies of the engine's, tables included
  std::vector<SparseVector> x;
  std::vector<std::optional<StateActionFeatures>> phi;  // (n_sets) where stacked
  std::vector<bool> stacked;
  std::vector<double> pi;  // (n_policies x n_actions)
  std::vector<std::vector<CompiledExpression>> policy_weights;
  std::vector<std::size_t> order;  // the units in stage order
  std::vector<double> q;           // each unit's probe() scratch, back to back
  std::vector<std::size_t> q_at;   // (n_units + 1) offsets into q
  std::vector<std::size_t> unit_of_demon;
  StepFrame frame;

  // Every unit's values (and its own policies' rows) at the frame's state,
  // stage by stage.
  void evaluate_units() {
    for (std::size_t u : order)
      h->units[u]->probe(frame, std::span<double>(q).subspan(q_at[u], q_at[u + 1] - q_at[u]));
  }
};

HordeProbe::HordeProbe(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
HordeProbe::~HordeProbe() = default;

Result<std::unique_ptr<HordeProbe>> HordeProbe::create(const Horde& horde) {
  const Horde::Impl& h = *horde.impl_;
  const HordeSpec& spec = h.spec;
  auto m = std::make_unique<Impl>();
  m->h = &h;
  m->values.assign(spec.demons.size(), std::numeric_limits<double>::quiet_NaN());
  auto sf = SignalFrame::create(spec, m->values);
  if (!sf.ok()) return sf.status();
  m->signals = std::move(sf).value();
  for (const FeatureSlot& slot : h.features) {
    m->sets.push_back(slot.set);
    m->x.push_back(slot.set.make_vector());
    m->stacked.push_back(slot.stacked());
  }
  for (std::size_t f = 0; f < h.features.size(); ++f) {
    const FeatureSlot& slot = h.features[f];
    if (slot.stacked()) {
      auto sa = StateActionFeatures::create(m->sets[f], spec.feature_sets[f].shared, h.n_actions);
      if (!sa.ok()) return sa.status();
      m->phi.emplace_back(std::move(sa).value());
    } else {
      m->phi.emplace_back(std::nullopt);
    }
  }
  m->pi = h.pi[static_cast<std::size_t>(h.cur)];  // fixed policies' rows, constant
  m->policy_weights.resize(spec.policies.size());
  for (std::size_t p = 0; p < spec.policies.size(); ++p) {
    if (spec.policies[p].kind != PolicySpec::Kind::kFormula) continue;
    for (const Expression& e : spec.policies[p].weights) {
      auto c = CompiledExpression::compile(e, spec, m->signals->values(), m->values);
      if (!c.ok()) return c.status();
      m->policy_weights[p].push_back(std::move(c).value());
    }
  }
  for (const auto& stage : h.plans)
    for (const auto& thread : stage)
      for (std::size_t u : thread) m->order.push_back(u);
  m->q_at.push_back(0);
  m->unit_of_demon.assign(spec.demons.size(), kNone);
  for (std::size_t u = 0; u < h.units.size(); ++u) {
    m->q_at.push_back(m->q_at.back() + h.units[u]->probe_size());
    for (std::size_t d : h.units[u]->demons()) m->unit_of_demon[d] = u;
  }
  m->q.assign(m->q_at.back(), 0.0);
  StepFrame& f = m->frame;
  f.n_actions = h.n_actions;
  f.x_cur.resize(m->sets.size());
  f.x_prev.resize(m->sets.size());
  f.phi_cur.resize(m->sets.size());
  f.phi_prev.resize(m->sets.size());
  f.pi_cur = m->pi;
  f.pi_prev = m->pi;
  f.values = m->values;
  f.predictions = m->values;
  return std::unique_ptr<HordeProbe>(new HordeProbe(std::move(m)));
}

void HordeProbe::reset(const Horde& horde) {
  Impl& m = *impl_;
  const Horde::Impl& h = *horde.impl_;
  m.signals->copy_state_from(*h.signals);
  const int cur = h.cur;
  for (std::size_t f = 0; f < m.sets.size(); ++f) {
    const FeatureSlot& slot = h.features[f];
    m.sets[f] = slot.set;
    m.x[f] = slot.x[cur];
    m.frame.x_cur[f] = m.x[f].view();
    if (m.stacked[f]) {
      m.phi[f]->stack(m.x[f].view());
      m.frame.phi_cur[f] = m.phi[f]->phis();
    }
  }
  // Same sizes: the copies keep the buffers the frame and formulas point at.
  m.pi = h.pi[static_cast<std::size_t>(cur)];
  std::copy(h.values.begin(), h.values.end(), m.values.begin());
  m.evaluate_units();
}

bool HordeProbe::observe(std::span<const double> sensors, int last_action, bool with_values) {
  Impl& m = *impl_;
  SignalCounters counted;  // the engine's counts are the stream's, not a probe's
  if (!m.signals->compute(sensors, &counted)) return false;
  for (std::size_t f = 0; f < m.sets.size(); ++f) {
    m.sets[f].compute(m.signals->values(), last_action, &m.x[f]);
    m.frame.x_cur[f] = m.x[f].view();
    if (m.stacked[f]) {
      m.phi[f]->stack(m.x[f].view());
      m.frame.phi_cur[f] = m.phi[f]->phis();
    }
  }
  const HordeSpec& spec = m.h->spec;
  const std::size_t n = m.h->n_actions;
  for (std::size_t p = 0; p < spec.policies.size(); ++p)
    if (spec.policies[p].kind == PolicySpec::Kind::kFormula)
      formula_policy(m.policy_weights[p], std::span<double>(m.pi).subspan(p * n, n), nullptr);
  if (with_values) m.evaluate_units();
  return true;
}

std::span<double> HordeProbe::signals() { return impl_->signals->values(); }
std::span<double> HordeProbe::values() { return impl_->values; }

void HordeProbe::policy(std::size_t p, std::span<double> probs) const {
  const Impl& m = *impl_;
  const std::size_t n = m.h->n_actions;
  std::copy(m.pi.begin() + static_cast<std::ptrdiff_t>(p * n),
            m.pi.begin() + static_cast<std::ptrdiff_t>((p + 1) * n), probs.begin());
}

std::span<const double> HordeProbe::action_values(std::size_t k) const {
  const Impl& m = *impl_;
  if (m.h->spec.demons[k].values != DemonSpec::Values::kAction) return {};
  const std::size_t u = m.unit_of_demon[k];
  return std::span<const double>(m.q).subspan(m.q_at[u], m.q_at[u + 1] - m.q_at[u]);
}

}  // namespace horde
