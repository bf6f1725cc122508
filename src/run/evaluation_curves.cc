// EvaluationCurves::normaliser (run/evaluation.h): the fixed normaliser of a
// demon's rollout errors, by the rule the online check's NRMSE uses
// (run/run_report.h, nrmse()).
#include <algorithm>
#include <cmath>
#include <limits>

#include "horde/run/evaluation.h"

namespace horde {

double EvaluationCurves::normaliser(std::size_t k) const {
  constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  if (k >= total_n.size() || k >= total_ret.size() || k >= total_ret2.size()) return kNaN;
  const double count = total_n[k];
  if (!(count >= 2.0)) return kNaN;
  const double mean = total_ret[k] / count, mean_sq = total_ret2[k] / count;
  const double var = mean_sq - mean * mean;
  // Constant returns up to rounding: no deviation to divide by.
  if (!(var > 1e-12 * std::max(1.0, mean_sq))) return kNaN;
  return std::sqrt(var);
}

double EvaluationCurves::floor(std::size_t k) const {
  const double sd = normaliser(k);
  if (!std::isfinite(sd)) return std::numeric_limits<double>::quiet_NaN();
  if (k >= floor_n.size() || floor_n[k] == 0) return 0.0;
  return std::sqrt(floor_sum[k] / floor_n[k]) / sd;
}

double EvaluationCurves::rmse(std::size_t k) const {
  double count = 0.0, sum = 0.0;
  for (std::size_t w = 0; w < window_end.size(); ++w) {
    count += n[w * n_demons + k];
    sum += sse[w * n_demons + k];
  }
  return count > 0 ? std::sqrt(sum / count) : std::numeric_limits<double>::quiet_NaN();
}

double EvaluationCurves::nrmse(std::size_t k) const { return rmse(k) / normaliser(k); }

double EvaluationCurves::final_nrmse(std::size_t k) const {
  constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  const std::size_t nw = window_end.size();
  if (nw == 0) return kNaN;
  const std::uint64_t last = window_end.back(), from = last - last / 10;
  double count = 0.0, sum = 0.0;
  for (std::size_t w = 0; w < nw; ++w)
    if (window_end[w] > from || w + 1 == nw) {
      count += n[w * n_demons + k];
      sum += sse[w * n_demons + k];
    }
  const double scale = normaliser(k);
  return count >= 1.0 && std::isfinite(scale) ? std::sqrt(sum / count) / scale : kNaN;
}

}  // namespace horde
