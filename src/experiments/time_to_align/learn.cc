// thesis-time-to-align: one sweep cell learns over its run's batches and is
// tested at the evaluation points; the sweep task.
#include <fmt/format.h>

#include <cmath>
#include <cstdlib>
#include <utility>

#include "experiments/experiments.h"
#include "experiments/time_to_align/time_to_align.h"
#include "horde/learners/control_registry.h"

namespace horde::experiments {
namespace time_to_align {
namespace {

// The learner a cell names, with the task's Greedy-ABQ bounds: psi0 = 1 for
// a greedy target (max(pi, b) = 1 at the greedy action) and psi_max = 1 /
// min b, the smallest max(pi, b) being a non-greedy action's b.
LearnerSpec cell_learner(const SweepCell& cell, const RunData& data) {
  LearnerSpec spec = to_learner_spec(cell);
  spec.params.psi0 = 1.0;
  spec.params.psi_max = 1.0 / data.min_b;
  return spec;
}

}  // namespace

std::vector<std::size_t> evaluation_points(std::size_t steps, bool quick) {
  if (quick) return {steps};
  std::vector<std::size_t> points;
  for (std::size_t p : kEvaluationPoints)
    if (p <= steps) points.push_back(p);
  if (points.empty() || points.back() != steps) points.push_back(steps);
  return points;
}

Result<std::vector<SweepRow>> learn_and_test(const SweepCell& cell, const RunData& data, bool quick,
                                             ActionValueCurve* curve) {
  const Result<HordeSpec>& spec = align_spec();
  if (!spec.ok()) return spec.status();
  auto robot = make_robot("kobuki", kobuki_options(data.seed));
  if (!robot.ok()) return robot.status();
  auto made = AlignQuestion::create(spec.value(), &robot.value()->info(), &*data.features);
  if (!made.ok()) return made.status();
  AlignQuestion& q = *made.value();
  auto l = make_control_learner<double>(cell_learner(cell, data), q.n_features(), q.n_actions());
  if (!l.ok()) return l.status();
  ControlLearner<double>& learner = *l.value();
  // The cell's lambda (Greedy-GQ's trace parameter); without one, the horde
  // file's lambda(S_t).
  const double cell_lambda = cell.param("lambda");

  const std::vector<std::size_t> points = evaluation_points(data.steps(), quick);
  std::vector<SweepRow> rows;
  std::vector<SparseView> phi_t(q.n_actions()), phi_tp1(q.n_actions());
  std::size_t learned = 0, next = 0;
  auto test = [&]() -> Status {
    SweepRow row{.x = static_cast<double>(learned), .metrics = {0.0}};
    for (std::size_t i = 0; i < kStartHeadings.size(); ++i) {
      auto g = greedy_return(*robot.value(), q, learner, kStartHeadings[i],
                             test_seed(data.seed, next, i));
      if (!g.ok()) return g.status();
      row.metrics.push_back(g.value());
      row.metrics[0] += g.value() / static_cast<double>(kStartHeadings.size());
    }
    rows.push_back(std::move(row));
    ++next;
    return Status::Ok();
  };
  for (const Batch& batch : data.batches) {
    // Each batch is an episode of its own: traces start afresh.
    learner.reset_traces();
    for (std::size_t t = 0; t < batch.action.size(); ++t) {
      batch.phi.views(t, phi_t);
      batch.phi.views(t + 1, phi_tp1);
      const ActionTransition tr{.phi_t = phi_t,
                                .a_t = batch.action[t],
                                .b_t = batch.b[t],
                                .phi_tp1 = phi_tp1,
                                .gamma_t = t == 0 ? 0.0 : batch.gamma[t],
                                .gamma_tp1 = batch.gamma[t + 1],
                                .lambda = std::isnan(cell_lambda) ? batch.lambda[t] : cell_lambda};
      learner.update(tr, batch.cumulant[t + 1], batch.terminal[t + 1]);
      ++learned;
      if (next < points.size() && learned == points[next])
        if (Status s = test(); !s.ok()) return s;
    }
  }
  if (curve != nullptr) {
    const std::size_t o = spec.value().find_signal("orientation");
    if (o == kNone) return Status::InvalidArgument("the horde file has no signal \"orientation\"");
    std::vector<double> signals(q.n_signals(), 0.0), values(q.n_actions());
    curve->orientation.clear();
    curve->q.assign(q.n_actions(), std::vector<double>{});
    for (std::size_t k = 0; k < kCurvePoints; ++k) {
      signals[o] = -1.0 + 2.0 * static_cast<double>(k) / static_cast<double>(kCurvePoints - 1);
      q.compute_at(signals);
      learner.action_values(q.phi(), values);
      curve->orientation.push_back(signals[o]);
      for (std::size_t a = 0; a < q.n_actions(); ++a) curve->q[a].push_back(values[a]);
    }
  }
  return rows;
}

std::vector<std::string> metric_names() {
  std::vector<std::string> m = {"return"};
  for (double h : kStartHeadings)
    m.push_back(fmt::format("return_from_{}{}", h < 0 ? "m" : "", std::abs(h)));
  return m;
}

}  // namespace time_to_align

SweepTask time_to_align_task() {
  namespace tta = time_to_align;
  SweepTask task;
  task.name = std::string(tta::kName);
  task.description =
      "Kobuki turns to face its dock: greedy-policy return from 4 starts after offline learning "
      "(Rafiee 2018, ch. 7)";
  task.x_name = "step";
  task.metrics = tta::metric_names();
  task.lower_is_better = false;
  task.prepare = [](std::size_t, std::uint64_t seed, bool quick) {
    return tta::prepare(seed, quick);
  };
  task.evaluate = [](const SweepCell& cell, const SweepRunData& data,
                     bool quick) -> Result<std::vector<SweepRow>> {
    const auto* run = dynamic_cast<const tta::RunData*>(&data);
    if (run == nullptr) return Status::InvalidArgument("thesis-time-to-align: foreign run data");
    return tta::learn_and_test(cell, *run, quick, nullptr);
  };
  return task;
}

}  // namespace horde::experiments
