#include "horde/learners/registry.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "learners/learner_table.h"

namespace horde {
namespace {

// The catalogue rows of learner_table(), contiguous for learners().
const std::vector<LearnerInfo>& all_learners() {
  static const std::vector<LearnerInfo> infos = [] {
    std::vector<LearnerInfo> out;
    for (const LearnerRow& r : learner_table()) out.push_back(r.info);
    return out;
  }();
  return infos;
}

bool list_contains(std::string_view list, std::string_view item) {
  while (!list.empty()) {
    const std::size_t comma = list.find(',');
    if (list.substr(0, comma) == item) return true;
    if (comma == std::string_view::npos) break;
    list.remove_prefix(comma + 1);
  }
  return false;
}

// Checks one parameter against [lo, hi] (bounds open where the flag says).
Status check_range(std::string_view field, double v, double lo, bool lo_open, double hi,
                   bool hi_open) {
  const bool ok = std::isfinite(v) && (lo_open ? v > lo : v >= lo) && (hi_open ? v < hi : v <= hi);
  if (ok) return Status::Ok();
  std::string range =
      fmt::format("{}{}, {}{}", lo_open ? "(" : "[", lo,
                  std::isinf(hi) ? "inf" : fmt::format("{}", hi), hi_open ? ")" : "]");
  return Status::InvalidArgument(
      fmt::format("parameter {} = {} is out of range: expected a number in {}", field, v, range));
}

}  // namespace

std::span<const LearnerInfo> learners() { return all_learners(); }

const LearnerInfo* find_learner(std::string_view name) {
  for (const LearnerInfo& info : all_learners())
    if (info.name == name || list_contains(info.aliases, name)) return &info;
  return nullptr;
}

bool uses_param(const LearnerInfo& info, std::string_view field) {
  return std::find(info.uses.begin(), info.uses.end(), field) != info.uses.end();
}

Status validate(const LearnerSpec& spec) {
  const LearnerInfo* info = find_learner(spec.algorithm);
  if (info == nullptr) {
    std::string names;
    for (const LearnerInfo& i : all_learners())
      names += fmt::format("{}{}", names.empty() ? "" : ", ", i.name);
    return Status::InvalidArgument(
        fmt::format("unknown algorithm '{}': expected one of {}", spec.algorithm, names));
  }
  const LearnerParams& p = spec.params;
  const double inf = INFINITY;
  struct Check {
    std::string_view field;
    double v, lo;
    bool lo_open;
    double hi;
    bool hi_open;
  };
  const Check checks[] = {
      {"alpha", p.alpha, 0, true, inf, true},
      {"alpha_h", p.alpha_h, 0, false, inf, true},
      {"beta", p.beta, 0, false, 1, false},
      {"zeta", p.zeta, 0, false, 1, false},
      {"psi0", p.psi0, 0, true, inf, true},
      {"psi_max", p.psi_max, 0, true, inf, true},
      {"rho_bar", p.rho_bar, 0, true, inf, false},
      {"c_bar", p.c_bar, 0, true, inf, false},
      {"tdrc_beta", p.tdrc_beta, 0, false, inf, true},
      {"epsilon", p.epsilon, 0, false, 1, false},
  };
  for (const Check& c : checks) {
    if (!uses_param(*info, c.field)) continue;
    if (Status s = check_range(c.field, c.v, c.lo, c.lo_open, c.hi, c.hi_open); !s.ok()) return s;
  }
  if (uses_param(*info, "psi_max") && p.psi_max < p.psi0)
    return Status::InvalidArgument(
        fmt::format("parameter psi_max = {} is out of range: expected psi_max >= psi0 = {}",
                    p.psi_max, p.psi0));
  // TDRC's decay h *= (1 - alpha_h beta) must shrink h, or it is not a regulariser.
  if (uses_param(*info, "tdrc_beta") && p.alpha_h * p.tdrc_beta >= 1.0)
    return Status::InvalidArgument(fmt::format(
        "parameters alpha_h = {} and tdrc_beta = {} are out of range: expected alpha_h * "
        "tdrc_beta < 1",
        p.alpha_h, p.tdrc_beta));
  if (std::string t = validate(spec.trace); !t.empty()) return Status::InvalidArgument(t);
  return Status::Ok();
}

template <typename Real>
Result<std::unique_ptr<PredictionLearner<Real>>> make_prediction_learner(const LearnerSpec& spec,
                                                                         std::size_t n_features,
                                                                         std::size_t n_demons) {
  if (Status s = validate(spec); !s.ok()) return s;
  const LearnerInfo* info = find_learner(spec.algorithm);
  if (info->control)
    return Status::InvalidArgument(fmt::format(
        "algorithm '{}' learns action values: it is a control learner, not a prediction learner",
        info->name));
  if (n_features == 0 || n_demons == 0)
    return Status::InvalidArgument("a learner needs at least one feature and one demon");
  const LearnerRow* row = learner_row(info->name);
  if (row == nullptr)
    return Status::InvalidArgument(fmt::format("no factory for '{}'", info->name));
  return row->make.prediction<Real>()(spec, n_features, n_demons);
}

template Result<std::unique_ptr<PredictionLearner<float>>> make_prediction_learner<float>(
    const LearnerSpec&, std::size_t, std::size_t);
template Result<std::unique_ptr<PredictionLearner<double>>> make_prediction_learner<double>(
    const LearnerSpec&, std::size_t, std::size_t);

}  // namespace horde
