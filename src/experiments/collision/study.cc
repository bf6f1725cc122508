// thesis-collision: the sweep's cells arranged as the thesis' figures need
// them (each setting over its runs, each learner's best setting per lambda)
// and the numbers its findings rest on.
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <set>

#include "experiments/collision/collision.h"
#include "experiments/common.h"

namespace horde::experiments::collision {

SweepSpec quick_spec(SweepSpec s) {
  s.runs = std::min<std::size_t>(s.runs, 2);
  std::vector<SweepLearner> kept;
  std::set<std::string> seen;
  for (SweepLearner l : s.learners) {
    if (!seen.insert(l.algorithm).second) continue;
    for (auto& [name, values] : l.grid) {
      const std::size_t mid = (values.size() - 1) / 2;
      if (name == "lambda")
        values = values.size() > 1 ? std::vector<double>{values.front(), values.back()} : values;
      else if (name == "alpha")
        values = values.size() > 1 ? std::vector<double>{values[mid], values[mid + 1]} : values;
      else
        values = {values[values.size() / 2]};
    }
    kept.push_back(std::move(l));
  }
  s.learners = std::move(kept);
  return s;
}

double Setting::param(std::string_view name) const {
  for (const auto& [n, v] : params)
    if (n == name) return v;
  return kNaN;
}

Result<std::vector<Setting>> collect(const SweepSpec& spec,
                                     const std::map<std::string, std::vector<SweepRow>>& rows) {
  std::vector<Setting> out;
  std::map<std::string, std::size_t> index;
  for (const SweepCell& c : spec.cells()) {
    auto it = rows.find(c.id());
    if (it == rows.end() || it->second.empty())
      return Status::InvalidArgument(
          fmt::format("thesis-collision: cell \"{}\" has no rows", c.id()));
    auto [at, added] = index.emplace(c.setting(), out.size());
    if (added) out.push_back({.learner = c.learner, .params = c.params, .text = c.setting()});
    Setting& st = out[at->second];
    st.runs.push_back(&it->second);
    st.per_run.push_back(it->second.back().metrics[0]);
    for (const SweepRow& r : it->second)
      if (!std::isfinite(r.metrics[0])) st.diverged = true;
  }
  for (Setting& st : out) {
    st.asymptotic = mean(st.per_run);
    st.stderr_ = standard_error(st.per_run);
  }
  return out;
}

Curve mean_curve(const Setting& st) {
  Curve c;
  std::size_t n = st.runs.front()->size();
  for (const auto* r : st.runs) n = std::min(n, r->size());
  for (std::size_t i = 0; i < n; ++i) {
    std::vector<double> v;
    for (const auto* r : st.runs) v.push_back((*r)[i].metrics[0]);
    c.x.push_back((*st.runs.front())[i].x);
    c.mean.push_back(mean(v));
    c.stderr_.push_back(standard_error(v));
  }
  return c;
}

std::string key(std::string_view learner, double lambda) {
  return fmt::format("{}_lambda{}", learner, lambda);
}

const Setting* Study::best_at(const std::string& l, std::size_t k) const {
  const auto& b = best.at(l)[k];
  return b ? &settings[*b] : nullptr;
}

std::size_t Study::lambda_index(double lambda) const {
  return static_cast<std::size_t>(std::find(lambdas.begin(), lambdas.end(), lambda) -
                                  lambdas.begin());
}

Study make_study(std::vector<Setting> settings) {
  Study s;
  s.settings = std::move(settings);
  for (const Setting& st : s.settings) {
    if (std::find(s.learners.begin(), s.learners.end(), st.learner) == s.learners.end())
      s.learners.push_back(st.learner);
    const double l = st.param("lambda");
    if (std::find(s.lambdas.begin(), s.lambdas.end(), l) == s.lambdas.end()) s.lambdas.push_back(l);
  }
  std::sort(s.lambdas.begin(), s.lambdas.end());
  for (const std::string& l : s.learners) s.best[l].assign(s.lambdas.size(), std::nullopt);
  for (std::size_t i = 0; i < s.settings.size(); ++i) {
    const Setting& st = s.settings[i];
    if (st.diverged) continue;
    auto& b = s.best[st.learner][s.lambda_index(st.param("lambda"))];
    if (!b || st.asymptotic < s.settings[*b].asymptotic) b = i;
  }
  std::vector<double> zero;
  for (const auto* r : s.settings.front().runs) zero.push_back(r->front().metrics[0]);
  s.zero_msre = mean(zero);
  return s;
}

// A learner's best asymptotic MSRE at each step size (over its other
// parameters) at lambda index k, and those rows' settings.
std::vector<std::pair<double, const Setting*>> step_sizes(const Study& s, const std::string& l,
                                                          std::size_t k,
                                                          std::string_view fixed_name,
                                                          double fixed) {
  std::map<double, const Setting*> by_alpha;
  for (const Setting& st : s.settings) {
    if (st.learner != l || s.lambda_index(st.param("lambda")) != k) continue;
    if (!fixed_name.empty() && st.param(fixed_name) != fixed) continue;
    auto [it, added] = by_alpha.emplace(st.param("alpha"), nullptr);
    if (st.diverged) continue;
    if (it->second == nullptr || st.asymptotic < it->second->asymptotic) it->second = &st;
  }
  return {by_alpha.begin(), by_alpha.end()};
}

// The step sizes at which the learner "converged": not diverged and better
// than predicting 0 everywhere (w = 0).
std::size_t converging(const std::vector<std::pair<double, const Setting*>>& alphas,
                       double zero_msre) {
  std::size_t n = 0;
  for (const auto& [a, st] : alphas) n += st != nullptr && st->asymptotic < zero_msre ? 1 : 0;
  return n;
}

// The values a parameter takes among a learner's settings.
std::vector<double> values_of(const Study& s, const std::string& l, std::string_view name) {
  std::vector<double> v;
  for (const Setting& st : s.settings) {
    const double x = st.param(name);
    if (st.learner == l && !std::isnan(x) && std::find(v.begin(), v.end(), x) == v.end())
      v.push_back(x);
  }
  std::sort(v.begin(), v.end());
  return v;
}

void set_numbers(const Study& s, ExperimentResult* r) {
  r->set("zero_weight_msre", s.zero_msre);
  r->set("settings", static_cast<double>(s.settings.size()));
  std::size_t diverged = 0;
  for (const Setting& st : s.settings) diverged += st.diverged ? 1 : 0;
  r->set("diverged_settings", static_cast<double>(diverged));
  for (std::size_t k = 0; k < s.lambdas.size(); ++k) {
    const double lam = s.lambdas[k];
    // Rank the learners by their best asymptotic MSRE at this lambda.
    std::vector<std::pair<double, std::string>> ranked;
    for (const std::string& l : s.learners)
      if (const Setting* b = s.best_at(l, k)) ranked.emplace_back(b->asymptotic, l);
    std::sort(ranked.begin(), ranked.end());
    for (std::size_t i = 0; i < ranked.size(); ++i)
      r->set(key(ranked[i].second, lam) + "_rank", static_cast<double>(i + 1));
    if (!ranked.empty()) {
      r->set(fmt::format("lambda{}_best_msre", lam), ranked.front().first);
      r->set(fmt::format("lambda{}_spread", lam),
             (ranked.back().first - ranked.front().first) / ranked.front().first);
    }
    for (const std::string& l : s.learners) {
      const std::string p = key(l, lam);
      const auto alphas = step_sizes(s, l, k);
      if (alphas.empty()) continue;
      r->set(p + "_converging_alphas", static_cast<double>(converging(alphas, s.zero_msre)));
      const Setting* b = s.best_at(l, k);
      if (b == nullptr) continue;
      const Curve c = mean_curve(*b);
      r->set(p + "_asymptotic_msre", b->asymptotic);
      r->set(p + "_asymptotic_stderr", b->stderr_);
      r->set(p + "_initial_msre", c.mean.front());
      r->set(p + "_final_msre", c.mean.back());
      r->set(p + "_best_alpha", b->param("alpha"));
      // GTD, HTD, GTD2...: how much the second step size matters: the spread
      // of the best MSRE over eta at each eta's best step size.
      const std::vector<double> etas = values_of(s, l, "eta");
      if (etas.size() > 1) {
        std::vector<double> by_eta;
        for (double eta : etas) {
          double m = std::numeric_limits<double>::infinity();
          for (const auto& [a, st] : step_sizes(s, l, k, "eta", eta))
            if (st) m = std::min(m, st->asymptotic);
          by_eta.push_back(m);
        }
        const auto [lo, hi] = std::minmax_element(by_eta.begin(), by_eta.end());
        r->set(p + "_eta_spread", (*hi - *lo) / *lo);
      }
      for (double beta : values_of(s, l, "beta"))
        r->set(fmt::format("{}_beta{}_converging_alphas", p, beta),
               static_cast<double>(converging(step_sizes(s, l, k, "beta", beta), s.zero_msre)));
    }
  }
  // How much each learner's best MSRE changes with lambda.
  for (const std::string& l : s.learners) {
    std::vector<double> v;
    for (std::size_t k = 0; k < s.lambdas.size(); ++k)
      if (const Setting* b = s.best_at(l, k)) v.push_back(b->asymptotic);
    if (v.size() > 1) {
      const auto [lo, hi] = std::minmax_element(v.begin(), v.end());
      r->set(l + "_lambda_range", *hi - *lo);
    }
  }
}

}  // namespace horde::experiments::collision
