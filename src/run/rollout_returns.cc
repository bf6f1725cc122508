#include "horde/run/rollout_returns.h"

#include <algorithm>
#include <cmath>
#include <utility>

namespace horde {
namespace {

// Whether two demons' continuations and lambdas are the same expressions, so
// that one QuestionFrame evaluates both (constants by value, formulas by text).
bool same_expression(const Expression& a, const Expression& b) {
  if (a.kind != b.kind) return false;
  if (a.kind == Expression::Kind::kConstant) return a.value == b.value;
  if (a.kind == Expression::Kind::kSignal || a.kind == Expression::Kind::kDemon)
    return a.index == b.index;
  return a.text == b.text;
}

}  // namespace

Result<PolicyReturns> PolicyReturns::create(const HordeSpec& spec, std::vector<std::size_t> demons,
                                            std::span<double> signals,
                                            std::span<double> demon_values) {
  PolicyReturns r;
  r.demons_ = std::move(demons);
  const std::size_t n = r.demons_.size();
  r.ret_.assign(n, 0.0);
  r.length_.assign(n, 0);
  r.converged_.assign(n, 0);
  std::vector<std::vector<std::size_t>> members;  // per group: positions in demons_
  for (std::size_t k = 0; k < n; ++k) {
    const DemonSpec& d = spec.demons[r.demons_[k]];
    std::size_t g = 0;
    for (; g < members.size(); ++g) {
      const DemonSpec& first = spec.demons[r.demons_[members[g][0]]];
      if (same_expression(first.gamma, d.gamma) && same_expression(first.lambda, d.lambda)) break;
    }
    if (g == members.size()) members.emplace_back();
    members[g].push_back(k);
  }
  for (std::vector<std::size_t>& ks : members) {
    std::vector<std::size_t> ds;
    for (std::size_t k : ks) ds.push_back(r.demons_[k]);
    auto q = QuestionFrame::create(spec, ds, signals, demon_values);
    if (!q.ok()) return q.status();
    r.groups_.push_back(Group{.question = std::move(q).value(), .ks = std::move(ks)});
  }
  return r;
}

void PolicyReturns::start() {
  for (Group& g : groups_) {
    g.product = 1.0;
    g.alive = g.ks.size();
  }
  std::fill(ret_.begin(), ret_.end(), 0.0);
  std::fill(length_.begin(), length_.end(), 0u);
  std::fill(converged_.begin(), converged_.end(), std::uint8_t{0});
  alive_.assign(demons_.size(), 1);
  n_open_ = groups_.size();
}

bool PolicyReturns::step(double epsilon) {
  for (Group& g : groups_) {
    if (g.alive == 0) continue;
    QuestionCounters counted;  // the engine's counts are the stream's
    const bool all_finite = g.question.evaluate({}, &counted);
    double gamma = g.question.gamma();
    if (!all_finite) {
      // Not every quantity is finite. Without a finite gamma none of these
      // returns can be completed; otherwise only the demons whose C or Z is
      // not finite lose theirs (lambda does not enter a return). gamma is
      // then unclamped: clamp it as the engine would.
      if (!std::isfinite(gamma)) {
        for (std::size_t k : g.ks) alive_[k] = 0;
        g.alive = 0;
        --n_open_;
        continue;
      }
      gamma = std::clamp(gamma, 0.0, 1.0);
    }
    const auto c = g.question.cumulants();
    const auto z = g.question.terminals();
    for (std::size_t i = 0; i < g.ks.size(); ++i) {
      const std::size_t k = g.ks[i];
      if (alive_[k] == 0) continue;
      if (!all_finite && !(std::isfinite(c[i]) && std::isfinite(z[i]))) {
        alive_[k] = 0;
        --g.alive;
        continue;
      }
      ret_[k] += g.product * (c[i] + (1.0 - gamma) * z[i]);
      ++length_[k];
    }
    g.product *= gamma;
    if (g.alive > 0 && g.product < epsilon) {
      for (std::size_t k : g.ks)
        if (alive_[k] != 0) converged_[k] = 1;
      g.alive = 0;
    }
    if (g.alive == 0) --n_open_;
  }
  return n_open_ > 0;
}

}  // namespace horde
