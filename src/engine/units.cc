#include "engine/units.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "horde/learners/control_registry.h"
#include "horde/learners/registry.h"
#include "horde/traces/dense_trace.h"
#include "horde/traces/sparse_trace.h"
#include "horde/util/argmax.h"
#include "learners/kernels.h"

namespace horde {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Sums the stored entries of every trace a learner visits (and nothing else):
// what one update walks over. A trace shows itself as NAME/index (a sparse
// trace's entries) or NAME/dense (traces/*_trace.h).
class TraceSizeVisitor final : public StateVisitor {
 public:
  void visit(std::string_view, std::span<float>) override {}
  void visit(std::string_view, std::span<double>) override {}
  void visit(std::string_view, std::span<std::uint64_t>) override {}
  void visit(std::string_view, double&) override {}
  void visit(std::string_view, std::uint64_t&) override {}
  void visit(std::string_view name, std::vector<double>& values) override {
    if (name.ends_with("/dense")) entries += static_cast<double>(values.size());
  }
  void visit(std::string_view, std::vector<std::int64_t>&) override {}
  void visit(std::string_view, std::span<std::uint32_t>) override {}
  void visit(std::string_view, std::uint32_t&) override {}
  void visit(std::string_view, bool&) override {}
  void visit(std::string_view name, std::vector<std::uint32_t>& values) override {
    if (name.ends_with("/index")) entries += static_cast<double>(values.size());
  }
  bool loading() const override { return false; }
  bool ok() const override { return true; }
  void fail(std::string_view, std::string_view) override {}
  double entries = 0.0;
};

// max |w(i, k)| over the rows of x; +infinity for a NaN.
template <typename Real>
double max_abs_rows(const WeightMatrix<Real>& w, SparseView x) {
  double m = 0.0;
  for (FeatureIndex i : x.indices) m = std::max(m, kernels::max_abs_row(w.row(i), w.n_demons()));
  return m;
}

}  // namespace

DemonChecks Unit::demon_checks(std::size_t k) const {
  const UnitChecks& c = checks_;
  return DemonChecks{.states = c.states,
                     .valid_steps = c.valid,
                     .nonfinite_cumulant = c.nonfinite_cumulant[k],
                     .nonfinite_terminal = c.nonfinite_terminal[k],
                     .nonfinite_gamma = c.nonfinite_gamma,
                     .nonfinite_lambda = c.nonfinite_lambda,
                     .clamped_gamma = c.clamped_gamma,
                     .clamped_lambda = c.clamped_lambda};
}

void Unit::visit_checks(StateVisitor& v) {
  UnitChecks& c = checks_;
  v.visit("checks/states", c.states);
  v.visit("checks/valid", c.valid);
  v.visit("checks/nonfinite_gamma", c.nonfinite_gamma);
  v.visit("checks/nonfinite_lambda", c.nonfinite_lambda);
  v.visit("checks/clamped_gamma", c.clamped_gamma);
  v.visit("checks/clamped_lambda", c.clamped_lambda);
  v.visit("checks/nonfinite_cumulant", std::span<std::uint64_t>(c.nonfinite_cumulant));
  v.visit("checks/nonfinite_terminal", std::span<std::uint64_t>(c.nonfinite_terminal));
  if (v.loading()) {
    c.total_cumulant = c.total_terminal = 0;
    for (std::uint64_t n : c.nonfinite_cumulant) c.total_cumulant += n;
    for (std::uint64_t n : c.nonfinite_terminal) c.total_terminal += n;
  }
}

OnlineReturnSpec return_spec_for(const HordeSpec& spec, const DemonSpec& d, std::size_t k) {
  OnlineReturnSpec r;
  r.n_demons = k;
  r.epsilon = spec.engine.return_epsilon;
  if (!spec.engine.online_returns) {
    r.n_demons = 0;
    return r;
  }
  if (d.gamma.kind == Expression::Kind::kConstant && d.gamma.value < 1.0) {
    // The horizon a constant gamma needs, capped at [engine] return_horizon:
    // gamma = 1 - 1e-8 would need 6.9e8 steps (22 GiB a demon); a return
    // longer than the cap is counted as dropped (docs/online-returns.md).
    // A return_horizon of 0 turns the check off for the demons below only,
    // and caps nothing here; the memory check in Horde::create then bounds it.
    r.horizon = OnlineReturnHorizon(d.gamma.value, spec.engine.return_epsilon);
    if (spec.engine.return_horizon > 0) r.horizon = std::min(r.horizon, spec.engine.return_horizon);
  } else {
    r.horizon = spec.engine.return_horizon;
  }
  if (r.horizon == 0) {
    r.n_demons = 0;
    return r;
  }
  const bool on_policy = d.kind == DemonSpec::Kind::kPrediction && d.policy == spec.behaviour;
  r.off_policy = on_policy ? OffPolicyReturn::kOnPolicy : d.returns;
  r.weight_cap = d.return_weight_cap;
  r.action_values = d.values == DemonSpec::Values::kAction;
  return r;
}

namespace {

// Fields every unit kind shares: the demons' expressions and online returns.
class UnitBase : public Unit {
 protected:
  Status init_common(const UnitBuild& b) {
    spec_ = b.spec;
    demons_ = b.demons;
    remap_.demons = &demons_;
    stage_ = b.stage;
    n_features_ = b.n_features;
    const std::size_t k = demons_.size();
    frozen_.assign(k, 0);
    frozen_at_.assign(k, 0);
    checks_.nonfinite_cumulant.assign(k, 0);
    checks_.nonfinite_terminal.assign(k, 0);
    const DemonSpec& first = spec_->demons[demons_[0]];
    fs_ = first.feature_set;
    policy_ = first.policy;
    on_policy_ = first.kind == DemonSpec::Kind::kPrediction && policy_ == spec_->behaviour;
    auto q = QuestionFrame::create(*spec_, demons_, b.signals, b.demon_values);
    if (!q.ok()) return q.status();
    question_ = std::move(q).value();
    y_prev_.assign(k, kNaN);
    y_cur_.assign(k, kNaN);
    const OnlineReturnSpec rs = return_spec_for(*spec_, first, k);
    if (rs.n_demons > 0) {
      if (Status s = ValidateOnlineReturnSpec(rs); !s.ok()) return s;
      returns_ = std::make_unique<OnlineReturns>(rs);
    }
    return Status::Ok();
  }

  // Evaluates gamma(S_t), lambda(S_t) and every demon's C_t, Z_t (0 for a
  // frozen demon); false if any is not finite. Counts the checks: O(1) on a
  // valid state, O(K) on one that is not.
  bool evaluate() {
    QuestionCounters qc;
    const bool ok = question_.evaluate(frozen_, &qc);
    counters_.clamped += qc.clamped;
    gamma_cur_ = question_.gamma();
    lambda_cur_ = question_.lambda();
    UnitChecks& c = checks_;
    ++c.states;
    c.clamped_gamma += qc.clamped_gamma;
    c.clamped_lambda += qc.clamped_lambda;
    if (ok) {
      ++c.valid;
      return true;
    }
    c.nonfinite_gamma += std::isfinite(gamma_cur_) ? 0 : 1;
    c.nonfinite_lambda += std::isfinite(lambda_cur_) ? 0 : 1;
    const auto cumulants = question_.cumulants();
    const auto terminals = question_.terminals();
    for (std::size_t k = 0; k < cumulants.size(); ++k) {
      if (!std::isfinite(cumulants[k])) {
        ++c.nonfinite_cumulant[k];
        ++c.total_cumulant;
      }
      if (!std::isfinite(terminals[k])) {
        ++c.nonfinite_terminal[k];
        ++c.total_terminal;
      }
    }
    return false;
  }

  // The online-return step of the transition just learned. Completed returns
  // reach `sink` with the engine's demon index and observation indices.
  void step_returns(const StepFrame& f, ReturnSink* sink) {
    if (!returns_ || !returns_pending_) return;
    returns_pending_ = false;
    // Returns never span a gap (gap() abandons the open ones), so one offset
    // maps every return that closes now from the local count to S_t's index.
    remap_.offset = f.obs - 1 - returns_->t();
    remap_.out = sink;
    const double g = gamma_cur_;
    const double r = rho_;
    returns_->step({.prediction = y_prev_,
                    .cumulant = question_.cumulants(),
                    .terminal = question_.terminals(),
                    .gamma_tp1 = std::span<const double>(&g, 1),
                    .rho_t = std::span<const double>(&r, 1)},
                   sink != nullptr ? &remap_ : nullptr);
  }

  struct RemapSink final : ReturnSink {
    void on_return(const CompletedReturn& r) override {
      CompletedReturn c = r;
      c.demon = (*demons)[r.demon];
      c.t += offset;
      c.closed_at += offset;
      out->on_return(c);
    }
    ReturnSink* out = nullptr;
    const std::vector<std::size_t>* demons = nullptr;
    std::uint64_t offset = 0;
  };

  // End of a step: S_t becomes S_{t-1}.
  void commit() {
    std::swap(y_prev_, y_cur_);
    gamma_prev_ = gamma_cur_;
    lambda_prev_ = lambda_cur_;
  }

  void visit_common(StateVisitor& v) {
    v.visit("frozen", std::span<std::uint64_t>(frozen_));
    v.visit("frozen_at", std::span<std::uint64_t>(frozen_at_));
    v.visit("n_frozen", n_frozen_);
    v.visit("nonfinite", counters_.nonfinite);
    v.visit("clamped", counters_.clamped);
    v.visit("y_prev", std::span<double>(y_prev_));
    v.visit("gamma_prev", gamma_prev_);
    v.visit("lambda_prev", lambda_prev_);
    v.visit("fresh", fresh_);
    if (returns_) {
      PrefixedVisitor rv("returns/", v);
      returns_->visit_state(rv);
    }
  }

  UnitInfo common_info(std::string learner) const {
    UnitInfo u;
    u.learner = std::move(learner);
    u.demons = demons_;
    u.feature_set = fs_;
    u.n_features = n_features_;
    u.stage = stage_;
    u.return_bytes = returns_ ? returns_->memory_bytes() : 0;
    return u;
  }

  const ReturnStats* return_stats(std::size_t k) const override {
    return returns_ ? &returns_->stats(k) : nullptr;
  }
  std::string return_summary(std::size_t k) const override {
    return returns_ ? returns_->summary(k) : std::string("online check off");
  }

  // The break of the stream, for both kinds.
  void gap_common() {
    fresh_ = 1;
    returns_pending_ = false;
    if (returns_) returns_->abandon_open();
  }

  const HordeSpec* spec_ = nullptr;
  std::size_t stage_ = 0;
  std::size_t n_features_ = 0;
  std::size_t fs_ = 0;
  std::size_t policy_ = kNone;
  bool on_policy_ = false;
  QuestionFrame question_;                       // gamma, lambda, and each demon's C_t, Z_t at S_t
  std::vector<double> y_prev_, y_cur_;           // (K) predictions at S_{t-1}, S_t
  double gamma_prev_ = 0.0, lambda_prev_ = 0.0;  // gamma(S_{t-1}), lambda(S_{t-1})
  double gamma_cur_ = 0.0, lambda_cur_ = 0.0;
  double rho_ = 1.0;              // rho_{t-1} of this step
  std::uint64_t fresh_ = 1;       // no S_{t-1} to learn from (start, or after a gap)
  bool returns_pending_ = false;  // step_returns has a transition to take
  std::unique_ptr<OnlineReturns> returns_;
  RemapSink remap_;
};

// A group of state-value demons sharing one prediction learner.
template <typename Real>
class PredictionUnit final : public UnitBase {
 public:
  static Result<std::unique_ptr<Unit>> create(const UnitBuild& b) {
    auto u = std::unique_ptr<PredictionUnit>(new PredictionUnit());
    if (Status s = u->init_common(b); !s.ok()) return s;
    const DemonSpec& d = b.spec->demons[b.demons[0]];
    auto l = make_prediction_learner<Real>(d.learner, b.n_features, b.demons.size());
    if (!l.ok())
      return Status::InvalidArgument(d.where.str() + ": demon \"" + d.name +
                                     "\": " + l.status().message());
    u->learner_ = std::move(l).value();
    u->v_.assign(b.demons.size(), 0.0);
    return std::unique_ptr<Unit>(std::move(u));
  }

  void step(const StepFrame& f) override {
    const SparseView x_t = f.x_prev[fs_];
    const SparseView x_tp1 = f.x_cur[fs_];
    const bool ok = evaluate();
    if (f.learn && !fresh_) {
      if (!ok) {
        ++counters_.nonfinite;
        gap();
      } else {
        const double pi_t = on_policy_ ? f.b : f.pi_prev[policy_ * f.n_actions + f.action];
        rho_ = on_policy_ ? 1.0 : pi_t / f.b;
        const Transition t{.x_t = x_t,
                           .x_tp1 = x_tp1,
                           .gamma_t = gamma_prev_,
                           .gamma_tp1 = gamma_cur_,
                           .lambda = lambda_prev_,
                           .rho_t = rho_,
                           .pi_t = pi_t,
                           .mu_t = f.b};
        learner_->update(t, question_.cumulants(), question_.terminals());
        // Every step: the rows of x_t and x_tp1, whose weights make this
        // step's values, so no reported value comes from an unchecked weight
        // (O(active K)). Every 64th step also every row the update can have
        // changed, h included (O(trace K), as much traffic as the update
        // itself, so not every step).
        double m = std::max(max_abs_rows(learner_->w(), x_t), max_abs_rows(learner_->w(), x_tp1));
        if ((f.step & 63) == 63) m = std::max(m, learner_->max_abs_touched(t));
        if (!(m <= f.divergence_threshold)) freeze_diverged(f);
        returns_pending_ = true;
      }
    }
    fresh_ = ok ? 0 : 1;  // S_t can start the next transition only if all was finite
    learner_->predict(x_tp1, v_);
    for (std::size_t k = 0; k < demons_.size(); ++k) {
      const double y = frozen_[k] ? kNaN : v_[k];
      y_cur_[k] = y;
      f.values[demons_[k]] = y;
      f.predictions[demons_[k]] = y;
    }
    if (f.parallel_returns) {
      step_returns(f, nullptr);
      commit();
    }
  }

  void probe(const StepFrame& f, std::span<double> q) const override {
    learner_->predict(f.x_cur[fs_], q);
    for (std::size_t k = 0; k < demons_.size(); ++k)
      f.values[demons_[k]] = frozen_[k] ? kNaN : q[k];
  }
  std::size_t probe_size() const override { return demons_.size(); }

  void returns_step(const StepFrame& f, ReturnSink* sink) override {
    step_returns(f, sink);
    commit();
  }

  void gap() override {
    learner_->reset_traces();
    gap_common();
  }

  void visit_state(StateVisitor& v) override {
    PrefixedVisitor lv("learner/", v);
    learner_->visit_state(lv);
    visit_common(v);
  }

  UnitInfo info() const override {
    UnitInfo u = common_info(std::string(learner_->name()));
    const std::size_t k = demons_.size();
    u.weight_bytes = n_features_ * k * sizeof(Real) * (learner_->has_h() ? 2 : 1);
    const TraceOptions& tr = spec_->demons[demons_[0]].learner.trace;
    u.trace_bytes = tr.kind == TraceOptions::Kind::kDense
                        ? n_features_ * sizeof(double)
                        : n_features_ * sizeof(std::int32_t) +
                              std::min(tr.max_entries, n_features_) * sizeof(SparseTrace::Entry);
    return u;
  }

  std::vector<double> weights(std::size_t k) const override {
    std::vector<double> out(n_features_);
    learner_->w().copy_demon(k, std::span<double>(out));
    return out;
  }

  double bytes_touched(const StepFrame& f) override {
    TraceSizeVisitor tv;
    learner_->visit_state(tv);
    const double row =
        static_cast<double>(demons_.size() * sizeof(Real)) * (learner_->has_h() ? 2.0 : 1.0);
    const double x = static_cast<double>(f.x_prev[fs_].size() + f.x_cur[fs_].size());
    // Each trace entry: its weight rows read and written, the entry itself
    // read and written; each feature of x_t, x_tp1: its rows read (the dots).
    return tv.entries * (2.0 * row + 2.0 * sizeof(SparseTrace::Entry)) + x * row;
  }

 private:
  PredictionUnit() = default;

  // Finds the demons whose weights left the bound and freezes them: their
  // weights are zeroed, their cumulants held at 0 and the group's trace
  // restarts, so the column stays exactly 0 and cannot disturb the others.
  void freeze_diverged(const StepFrame& f) {
    const std::size_t k_n = demons_.size();
    const std::size_t n = n_features_;
    auto& w = learner_->w();
    std::vector<double> h;  // rare path: freezing allocates once
    if (learner_->has_h()) {
      h.resize(n * k_n);
      learner_->copy_h(h);
    }
    bool any = false;
    for (std::size_t k = 0; k < k_n; ++k) {
      if (frozen_[k]) continue;
      bool bad = false;
      for (std::size_t i = 0; i < n && !bad; ++i) {
        const double wi = static_cast<double>(w(i, k));
        if (!(std::fabs(wi) <= f.divergence_threshold)) bad = true;
        if (!h.empty() && !(std::fabs(h[i * k_n + k]) <= f.divergence_threshold)) bad = true;
      }
      if (!bad) continue;
      any = true;
      frozen_[k] = 1;
      frozen_at_[k] = f.step;
      ++n_frozen_;
      for (std::size_t i = 0; i < n; ++i) {
        w(i, k) = Real(0);
        if (!h.empty()) h[i * k_n + k] = 0.0;
      }
    }
    if (!any) return;
    if (!h.empty()) learner_->set_h(h);
    learner_->reset_traces();
  }

  std::unique_ptr<PredictionLearner<Real>> learner_;
  std::vector<double> v_;  // (K) scratch: w.x(S_t)
};

// One action-value demon: GQ(lambda) with a given target policy, or a
// control demon (greedy target) with its control learner.
template <typename Real>
class ActionUnit final : public UnitBase {
 public:
  static Result<std::unique_ptr<Unit>> create(const UnitBuild& b) {
    auto u = std::unique_ptr<ActionUnit>(new ActionUnit());
    if (Status s = u->init_common(b); !s.ok()) return s;
    const DemonSpec& d = b.spec->demons[b.demons[0]];
    const std::size_t n_actions = b.spec->actions.size();
    auto l = make_control_learner<Real>(d.learner, b.n_features, n_actions);
    if (!l.ok())
      return Status::InvalidArgument(d.where.str() + ": demon \"" + d.name +
                                     "\": " + l.status().message());
    u->learner_ = std::move(l).value();
    u->control_ = d.kind == DemonSpec::Kind::kControl;
    u->q_cur_.assign(n_actions, 0.0);
    u->own_policies_ = b.own_policies;
    return std::unique_ptr<Unit>(std::move(u));
  }

  void step(const StepFrame& f) override {
    const std::size_t n_actions = f.n_actions;
    const bool ok = evaluate();
    if (f.learn && !fresh_ && !frozen_[0]) {
      if (!ok) {
        ++counters_.nonfinite;
        gap();
      } else {
        const std::size_t a = f.action;
        double pi_t = 1.0;
        std::span<const double> pi_tp1;
        if (control_) {
          pi_t = a == greedy_prev_ ? 1.0 : 0.0;  // the greedy target at S_{t-1}
        } else {
          pi_t = on_policy_ ? f.b : f.pi_prev[policy_ * n_actions + a];
          pi_tp1 = std::span<const double>(f.pi_cur).subspan(policy_ * n_actions, n_actions);
        }
        rho_ = on_policy_ ? 1.0 : pi_t / f.b;
        y_prev_[0] = q_cur_[a];  // q(S_{t-1}, A_{t-1}) before this update
        const ActionTransition t{.phi_t = f.phi_prev[fs_],
                                 .a_t = a,
                                 .b_t = f.b,
                                 .pi_t = pi_t,
                                 .phi_tp1 = f.phi_cur[fs_],
                                 .pi_tp1 = pi_tp1,
                                 .gamma_t = gamma_prev_,
                                 .gamma_tp1 = gamma_cur_,
                                 .lambda = lambda_prev_};
        learner_->update(t, question_.cumulants()[0], question_.terminals()[0]);
        const double m = learner_->max_abs_touched(t);
        if (!(m <= f.divergence_threshold)) {
          frozen_[0] = 1;
          frozen_at_[0] = f.step;
          ++n_frozen_;
        }
        returns_pending_ = true;
      }
    }
    fresh_ = ok ? 0 : 1;
    // q(S_t, .) with the weights after the update.
    learner_->action_values(f.phi_cur[fs_], q_cur_);
    greedy_cur_ = argmax(q_cur_);
    double value = 0.0;
    if (control_) {
      value = q_cur_[greedy_cur_];
    } else {
      const double* pi = f.pi_cur.data() + policy_ * n_actions;
      for (std::size_t a = 0; a < n_actions; ++a) value += pi[a] * q_cur_[a];
    }
    if (frozen_[0]) value = kNaN;
    for (std::size_t p : own_policies_) fill_policy(p, f, q_cur_, greedy_cur_);
    f.values[demons_[0]] = value;
    f.predictions[demons_[0]] = value;
    y_cur_[0] = value;
    if (f.parallel_returns) {
      step_returns(f, nullptr);
      commit_action();
    }
  }

  void probe(const StepFrame& f, std::span<double> q) const override {
    learner_->action_values(f.phi_cur[fs_], q);
    const std::size_t greedy = argmax(q);
    double value = 0.0;
    if (control_) {
      value = q[greedy];
    } else {
      const double* pi = f.pi_cur.data() + policy_ * f.n_actions;
      for (std::size_t a = 0; a < f.n_actions; ++a) value += pi[a] * q[a];
    }
    f.values[demons_[0]] = frozen_[0] ? kNaN : value;
    for (std::size_t p : own_policies_) fill_policy(p, f, q, greedy);
  }
  std::size_t probe_size() const override { return q_cur_.size(); }

  void returns_step(const StepFrame& f, ReturnSink* sink) override {
    step_returns(f, sink);
    commit_action();
  }

  void act(std::size_t action, std::span<double> predictions) override {
    predictions[demons_[0]] = frozen_[0] ? kNaN : q_cur_[action];
  }

  void gap() override {
    learner_->reset_traces();
    gap_common();
  }

  void visit_state(StateVisitor& v) override {
    PrefixedVisitor lv("learner/", v);
    learner_->visit_state(lv);
    visit_common(v);
    v.visit("q_cur", std::span<double>(q_cur_));
    v.visit("greedy_cur", greedy_cur_);
    v.visit("greedy_prev", greedy_prev_);
  }

  UnitInfo info() const override {
    UnitInfo u = common_info(std::string(learner_->name()));
    u.action_values = true;
    u.weight_bytes = n_features_ * sizeof(Real) * (learner_->has_h() ? 2 : 1);
    const TraceOptions& tr = spec_->demons[demons_[0]].learner.trace;
    u.trace_bytes = tr.kind == TraceOptions::Kind::kDense
                        ? n_features_ * sizeof(double)
                        : n_features_ * sizeof(std::int32_t) +
                              std::min(tr.max_entries, n_features_) * sizeof(SparseTrace::Entry);
    return u;
  }

  std::vector<double> weights(std::size_t) const override {
    std::vector<double> out(n_features_);
    learner_->w().copy_demon(0, std::span<double>(out));
    return out;
  }

  double bytes_touched(const StepFrame& f) override {
    TraceSizeVisitor tv;
    learner_->visit_state(tv);
    const double row = static_cast<double>(sizeof(Real)) * (learner_->has_h() ? 2.0 : 1.0);
    double x = 0.0;
    for (const SparseView& p : f.phi_prev[fs_]) x += static_cast<double>(p.size());
    for (const SparseView& p : f.phi_cur[fs_]) x += static_cast<double>(p.size());
    return tv.entries * (2.0 * row + 2.0 * sizeof(SparseTrace::Entry)) + x * row;
  }

 private:
  ActionUnit() = default;

  // Policy p's row of f.pi_cur at the state whose action values are `q`.
  void fill_policy(std::size_t p, const StepFrame& f, std::span<const double> q,
                   std::size_t greedy) const {
    const PolicySpec& ps = spec_->policies[p];
    const std::size_t n = f.n_actions;
    double* pi = f.pi_cur.data() + p * n;
    switch (ps.kind) {
      case PolicySpec::Kind::kGreedy:
        for (std::size_t a = 0; a < n; ++a) pi[a] = a == greedy ? 1.0 : 0.0;
        break;
      case PolicySpec::Kind::kEpsilonGreedy:
        for (std::size_t a = 0; a < n; ++a)
          pi[a] = ps.epsilon / static_cast<double>(n) + (a == greedy ? 1.0 - ps.epsilon : 0.0);
        break;
      case PolicySpec::Kind::kSoftmax: {
        const double qmax = q[greedy];
        double sum = 0.0;
        for (std::size_t a = 0; a < n; ++a) {
          pi[a] = std::exp((q[a] - qmax) / ps.temperature);
          sum += pi[a];
        }
        for (std::size_t a = 0; a < n; ++a) pi[a] /= sum;
        if (!std::isfinite(sum) || sum <= 0.0)
          for (std::size_t a = 0; a < n; ++a) pi[a] = a == greedy ? 1.0 : 0.0;
        break;
      }
      case PolicySpec::Kind::kFixed:
      case PolicySpec::Kind::kFormula:
        break;
    }
  }

  void commit_action() {
    commit();
    greedy_prev_ = greedy_cur_;
  }

  std::unique_ptr<ControlLearner<Real>> learner_;
  bool control_ = false;
  std::vector<double> q_cur_;                       // (n_actions) q(S_t, .)
  std::uint64_t greedy_cur_ = 0, greedy_prev_ = 0;  // greedy actions at S_t, S_{t-1}
  std::vector<std::size_t> own_policies_;
};

}  // namespace

Result<std::unique_ptr<Unit>> make_unit(const UnitBuild& b) {
  const DemonSpec& d = b.spec->demons[b.demons.at(0)];
  if (d.values == DemonSpec::Values::kState) {
    return b.double_precision ? PredictionUnit<double>::create(b)
                              : PredictionUnit<float>::create(b);
  }
  return b.double_precision ? ActionUnit<double>::create(b) : ActionUnit<float>::create(b);
}

}  // namespace horde
