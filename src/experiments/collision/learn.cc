// thesis-collision: one sweep cell learns its run's learning streams and is
// evaluated by the MSRE over the run's excursions; the sweep task.
#include <fmt/format.h>

#include <cmath>
#include <limits>

#include "experiments/collision/collision.h"
#include "experiments/experiments.h"
#include "horde/learners/registry.h"

namespace horde::experiments {
namespace collision {
namespace {

template <typename Real>
double msre(const PredictionLearner<Real>& learner, const RunData& d) {
  double sum = 0.0;
  for (const RunData::Sample& s : d.samples) {
    const double e = learner.value(d.x(s.state)) - s.ret;
    sum += e * e;
  }
  return d.samples.empty() ? 0.0 : sum / static_cast<double>(d.samples.size());
}

// Learns the run's stream in order with `spec` and lambda, measuring the
// MSRE before learning and after every eval_every steps.
template <typename Real>
Result<std::vector<SweepRow>> learn(const LearnerSpec& spec, double lambda, const RunData& d) {
  Result<std::unique_ptr<PredictionLearner<Real>>> made =
      make_prediction_learner<Real>(spec, d.n_features, 1);
  if (!made.ok()) return made.status();
  PredictionLearner<Real>& learner = *made.value();
  std::vector<SweepRow> rows;
  rows.push_back({.x = 0.0, .metrics = {msre(learner, d)}});
  const std::size_t points = d.steps.size() / d.eval_every;
  double gamma_t = 0.0;
  for (std::size_t t = 0; t < points * d.eval_every; ++t) {
    const RunData::Step& s = d.steps[t];
    const double pi = d.pi[s.action], mu = d.b[s.action];
    const Transition tr{.x_t = d.x(s.state),
                        .x_tp1 = d.x(s.state + 1),
                        .gamma_t = s.first ? 0.0 : gamma_t,
                        .gamma_tp1 = s.gamma_tp1,
                        .lambda = lambda,
                        .rho_t = pi / mu,
                        .pi_t = pi,
                        .mu_t = mu,
                        .interest = 1.0};
    learner.update(tr, s.cumulant, s.terminal);
    gamma_t = s.gamma_tp1;
    if ((t + 1) % d.eval_every != 0) continue;
    const double m = msre(learner, d);
    if (!std::isfinite(m) || m > kDivergedMsre) {
      // Diverged: the rest of the rows are +inf, and learning stops.
      for (std::size_t k = (t + 1) / d.eval_every; k <= points; ++k)
        rows.push_back({.x = static_cast<double>(k * d.eval_every),
                        .metrics = {std::numeric_limits<double>::infinity()}});
      break;
    }
    rows.push_back({.x = static_cast<double>(t + 1), .metrics = {m}});
  }
  return rows;
}

}  // namespace

Result<std::vector<SweepRow>> evaluate_cell(const SweepCell& cell, const SweepRunData& data,
                                            bool /*quick*/) {
  const RunData* d = dynamic_cast<const RunData*>(&data);
  if (d == nullptr) return Status::InvalidArgument("thesis-collision: not this task's run data");
  LearnerSpec spec = to_learner_spec(cell);
  const LearnerInfo* info = find_learner(spec.algorithm);
  if (info == nullptr || info->control)
    return Status::InvalidArgument(
        fmt::format("thesis-collision: \"{}\" is not a prediction learner", cell.learner));
  const double lambda = cell.param("lambda", d->lambda);
  // ABTD has zeta where the others have lambda; a sweep may give either.
  if (std::isnan(cell.param("zeta"))) spec.params.zeta = lambda;
  spec.params.psi0 = d->psi0;
  spec.params.psi_max = d->psi_max;
  return d->double_precision ? learn<double>(spec, lambda, *d) : learn<float>(spec, lambda, *d);
}

}  // namespace collision

SweepTask collision_task() {
  SweepTask t;
  t.name = std::string(collision::kName);
  t.description =
      "Kobuki collision prediction from 50 camera pixels, MSRE over 150 excursions "
      "(Rafiee 2018, chapter 8)";
  t.x_name = "step";
  t.metrics = {"msre"};
  t.lower_is_better = true;
  // "we computed the average of the error for the last 100 time steps of
  // each run": about the last 1 % of ~15,000 steps, one evaluation point.
  t.tail_fraction = 0.01;
  t.prepare = collision::prepare_run;
  t.evaluate = collision::evaluate_cell;
  return t;
}

Result<ExperimentResult> run_thesis_collision(const ExperimentOptions& options) {
  return collision::run_experiment(options);
}

}  // namespace horde::experiments
