#include "horde/questions/question_frame.h"

#include <cmath>
#include <utility>

#include "horde/state/state_visitor.h"

namespace horde {
namespace {

// Brings x into [0, 1], counting a clamp.
double clamp_unit(double x, QuestionCounters* c) {
  if (x < 0.0) {
    ++c->clamped;
    return 0.0;
  }
  if (x > 1.0) {
    ++c->clamped;
    return 1.0;
  }
  return x;
}

}  // namespace

Result<std::unique_ptr<SignalFrame>> SignalFrame::create(const HordeSpec& spec,
                                                         std::span<double> demon_values) {
  std::unique_ptr<SignalFrame> f(new SignalFrame());
  const std::size_t n = spec.signals.size();
  f->spec_ = &spec;
  f->values_.assign(n, 0.0);
  f->held_.assign(n, 0.0);
  f->has_held_.assign(n, 0);
  f->sensor_of_signal_.assign(n, kNone);
  f->formula_.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const SignalSpec& s = spec.signals[i];
    if (!s.derived()) {
      f->sensor_of_signal_[i] = f->sensor_names_.size();
      f->sensor_names_.push_back(s.sensor);
      continue;
    }
    auto c = CompiledExpression::compile(s.formula, spec, f->values_, demon_values);
    if (!c.ok()) return c.status();
    f->formula_[i] = std::move(c).value();
  }
  return f;
}

bool SignalFrame::compute(std::span<const double> observation, SignalCounters* counters) {
  for (std::size_t i = 0; i < values_.size(); ++i) {
    const std::size_t s = sensor_of_signal_[i];
    double x = s != kNone ? observation[s] : formula_[i].eval();
    if (!std::isfinite(x)) {
      if (spec_->signals[i].missing == MissingPolicy::kHold && has_held_[i]) {
        x = held_[i];
        ++counters->held;
      } else {
        ++counters->skipped;
        return false;
      }
    } else {
      held_[i] = x;
      has_held_[i] = 1;
    }
    values_[i] = x;
  }
  return true;
}

void SignalFrame::visit_state(StateVisitor& v) {
  v.visit("engine/signals", std::span<double>(values_));
  v.visit("engine/held_values", std::span<double>(held_));
  v.visit("engine/has_held", std::span<std::uint64_t>(has_held_));
}

Result<QuestionFrame> QuestionFrame::create(const HordeSpec& spec,
                                            std::span<const std::size_t> demons,
                                            std::span<double> signals,
                                            std::span<double> demon_values) {
  QuestionFrame q;
  const DemonSpec& first = spec.demons[demons[0]];
  auto g = CompiledExpression::compile(first.gamma, spec, signals, demon_values);
  if (!g.ok()) return g.status();
  q.gamma_expr_ = std::move(g).value();
  auto l = CompiledExpression::compile(first.lambda, spec, signals, demon_values);
  if (!l.ok()) return l.status();
  q.lambda_expr_ = std::move(l).value();
  for (std::size_t d : demons) {
    auto c = CompiledExpression::compile(spec.demons[d].cumulant, spec, signals, demon_values);
    if (!c.ok()) return c.status();
    q.cumulant_.push_back(std::move(c).value());
    auto z = CompiledExpression::compile(spec.demons[d].terminal, spec, signals, demon_values);
    if (!z.ok()) return z.status();
    q.terminal_.push_back(std::move(z).value());
  }
  q.c_.assign(demons.size(), 0.0);
  q.z_.assign(demons.size(), 0.0);
  return q;
}

bool QuestionFrame::evaluate(std::span<const std::uint64_t> skip, QuestionCounters* counters) {
  gamma_ = gamma_expr_.eval();
  lambda_ = lambda_expr_.eval();
  bool ok = std::isfinite(gamma_) && std::isfinite(lambda_);
  if (ok) {
    const std::uint64_t before = counters->clamped;
    gamma_ = clamp_unit(gamma_, counters);
    counters->clamped_gamma += counters->clamped - before;
    const std::uint64_t between = counters->clamped;
    lambda_ = clamp_unit(lambda_, counters);
    counters->clamped_lambda += counters->clamped - between;
  }
  for (std::size_t k = 0; k < c_.size(); ++k) {
    if (!skip.empty() && skip[k]) {
      c_[k] = 0.0;
      z_[k] = 0.0;
      continue;
    }
    c_[k] = cumulant_[k].eval();
    z_[k] = terminal_[k].eval();
    ok = ok && std::isfinite(c_[k]) && std::isfinite(z_[k]);
  }
  return ok;
}

}  // namespace horde
