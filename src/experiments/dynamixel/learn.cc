// thesis-dynamixel: one sweep cell learns the recorded run offline and is
// evaluated by the MSRE over the run's evaluation samples; the sweep task.
#include <fmt/format.h>

#include <cmath>
#include <limits>

#include "experiments/dynamixel/dynamixel.h"
#include "experiments/experiments.h"
#include "horde/learners/registry.h"

namespace horde::experiments {
namespace dynamixel {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr std::string_view kTask = "thesis-dynamixel";

}  // namespace

Result<std::vector<SweepRow>> learn_cell(const SweepCell& cell, const RunData& data,
                                         std::size_t every) {
  if (every == 0) every = data.eval_every;
  LearnerSpec spec = to_learner_spec(cell);
  const LearnerInfo* info = find_learner(spec.algorithm);
  if (info == nullptr || info->control)
    return Status::InvalidArgument(
        fmt::format("{}: \"{}\" is not a prediction learner", kTask, cell.learner));
  if (info->name == "abtd") {
    spec.params.psi0 = data.psi0;
    spec.params.psi_max = data.psi_max;
  }
  // ABTD's trace parameter is zeta; every other learner's is lambda.
  double lambda = cell.param("lambda");
  if (std::isnan(lambda)) {
    if (info->name != "abtd")
      return Status::InvalidArgument(
          fmt::format("{}: learner \"{}\" needs a lambda in the sweep", kTask, info->name));
    lambda = 0.0;
  }
  if (!(lambda >= 0.0 && lambda <= 1.0))
    return Status::InvalidArgument(fmt::format("{}: lambda = {} is not in [0, 1]", kTask, lambda));
  Result<std::unique_ptr<PredictionLearner<double>>> made =
      make_prediction_learner<double>(spec, data.n_features, 1);
  if (!made.ok()) return made.status();
  PredictionLearner<double>& learner = *made.value();

  std::vector<SweepRow> rows;
  rows.reserve(data.steps / every + 2);
  bool finite = true;
  auto evaluate = [&](std::size_t step) {
    const double m =
        finite ? msre(data.samples, [&](SparseView x) { return learner.value(x); }) : kNaN;
    finite = std::isfinite(m);
    rows.push_back({.x = static_cast<double>(step), .metrics = {finite ? m : kNaN}});
  };
  evaluate(0);
  for (std::size_t t = 0; t < data.steps; ++t) {
    if (finite) {
      const Transition tr{.x_t = data.features(t),
                          .x_tp1 = data.features(t + 1),
                          .gamma_t = data.gamma[t],
                          .gamma_tp1 = data.gamma[t + 1],
                          .lambda = lambda,
                          .rho_t = data.rho[t],
                          .pi_t = data.pi[t],
                          .mu_t = data.mu[t]};
      learner.update(tr, data.cumulant[t]);
    }
    if ((t + 1) % every == 0 || t + 1 == data.steps) evaluate(t + 1);
  }
  return rows;
}

}  // namespace dynamixel

SweepTask dynamixel_task() {
  return SweepTask{
      .name = std::string(dynamixel::kTask),
      .description =
          "thesis chapter 6: how soon the Dynamixel reaches 1.5 rad; MSRE over 40 "
          "evaluation samples (examples/experiments/thesis_dynamixel.toml)",
      .x_name = "step",
      .metrics = {"msre"},
      .lower_is_better = true,
      // "we computed the average of error over the last 0.25 percent of each
      // run" (AAMAS; the thesis' "0.0025 percent" is the same fraction): the
      // last 50 of 20,000 steps, which holds only the final evaluation point.
      .tail_fraction = 0.0025,
      .prepare = [](std::size_t, std::uint64_t seed,
                    bool quick) -> Result<std::shared_ptr<const SweepRunData>> {
        Result<std::shared_ptr<const dynamixel::RunData>> r =
            dynamixel::record_run(seed, dynamixel::run_shape(quick));
        if (!r.ok()) return r.status();
        return std::shared_ptr<const SweepRunData>(std::move(r).value());
      },
      .evaluate = [](const SweepCell& cell, const SweepRunData& data,
                     bool) -> Result<std::vector<SweepRow>> {
        const auto* d = dynamic_cast<const dynamixel::RunData*>(&data);
        if (d == nullptr)
          return Status::InvalidArgument("thesis-dynamixel: the run data is of another task");
        return dynamixel::learn_cell(cell, *d, d->sweep_eval_every);
      },
  };
}

}  // namespace horde::experiments
