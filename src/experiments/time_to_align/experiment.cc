// thesis-time-to-align, the experiment: the thesis' selected settings run as
// a sweep, every cell's output kept, the baselines, and (full mode) the
// study of Greedy-GQ's second step size.
#include "experiments/time_to_align/experiment.h"

#include <fmt/format.h>

#include <algorithm>
#include <filesystem>
#include <limits>
#include <utility>

#include "experiments/common.h"
#include "experiments/experiments.h"

namespace horde::experiments {
namespace time_to_align {

void Collector::keep(std::uint64_t seed, std::shared_ptr<const SweepRunData> data) {
  std::lock_guard<std::mutex> lock(mu_);
  data_[seed] = std::move(data);
}

void Collector::put(const std::string& id, CellOutput out) {
  std::lock_guard<std::mutex> lock(mu_);
  cells_[id] = std::move(out);
}

std::shared_ptr<const SweepRunData> Collector::data(std::uint64_t seed) const {
  std::lock_guard<std::mutex> lock(mu_);
  auto it = data_.find(seed);
  return it == data_.end() ? nullptr : it->second;
}

const CellOutput* Collector::cell(const std::string& id) const {
  std::lock_guard<std::mutex> lock(mu_);
  auto it = cells_.find(id);
  return it == cells_.end() ? nullptr : &it->second;
}

double Baselines::mean(bool of_random) const {
  std::vector<double> all;
  for (const auto& v : of_random ? random : optimal) all.insert(all.end(), v.begin(), v.end());
  return experiments::mean(all);
}

double Baselines::optimal_from(std::size_t i) const { return experiments::mean(optimal[i]); }

std::vector<double> LearnerResult::at(std::size_t p, std::size_t metric) const {
  std::vector<double> v;
  for (const CellOutput* c : runs) v.push_back(c->rows[p].metrics[metric]);
  return v;
}

std::string learner_title(std::string_view learner) {
  if (learner == "q") return "Q-learning";
  if (learner == "greedy-gq") return "Greedy-GQ(lambda)";
  if (learner == "greedy-abq") return "Greedy-ABQ(zeta)";
  return std::string(learner);
}

double q_max(const ActionValueCurve& c) {
  double m = -std::numeric_limits<double>::infinity();
  for (const auto& q : c.q)
    for (double v : q) m = std::max(m, v);
  return m;
}

namespace {

Result<CellOutput> run_cell(const SweepCell& cell, const SweepRunData& data, bool quick) {
  const auto* run = dynamic_cast<const RunData*>(&data);
  if (run == nullptr) return Status::InvalidArgument("thesis-time-to-align: foreign run data");
  CellOutput out;
  auto rows = learn_and_test(cell, *run, quick, &out.curve);
  if (!rows.ok()) return rows.status();
  out.rows = std::move(rows).value();
  return out;
}

// Runs the sweep with a task that also keeps every cell's output, then
// computes the cells the sweep found on disk (an earlier, interrupted run of
// the experiment), so that every cell has its output.
Result<SweepResult> run_cells(const SweepSpec& spec, const ExperimentOptions& options,
                              std::size_t runs, Collector* collector) {
  SweepTask task = time_to_align_task();
  task.prepare = [collector](std::size_t, std::uint64_t seed,
                             bool quick) -> Result<std::shared_ptr<const SweepRunData>> {
    auto data = prepare(seed, quick);
    if (data.ok()) collector->keep(seed, data.value());
    return data;
  };
  task.evaluate = [collector](const SweepCell& cell, const SweepRunData& data,
                              bool quick) -> Result<std::vector<SweepRow>> {
    auto out = run_cell(cell, data, quick);
    if (!out.ok()) return out.status();
    std::vector<SweepRow> rows = out.value().rows;
    collector->put(cell.id(), std::move(out).value());
    return rows;
  };
  const SweepOptions so{.out_dir = (std::filesystem::path(options.out_dir) / "sweep").string(),
                        .threads = worker_threads(options),
                        .quick = options.quick,
                        .max_runs = runs,
                        .progress = options.progress,
                        .plots = options.plots};
  auto result = run_sweep(spec, task, so);
  if (!result.ok()) return result.status();
  for (const SweepCell& cell : spec.cells()) {
    if (cell.run >= runs || collector->cell(cell.id()) != nullptr) continue;
    std::shared_ptr<const SweepRunData> data = collector->data(cell.seed);
    if (data == nullptr) {
      auto d = prepare(cell.seed, options.quick);
      if (!d.ok()) return d.status();
      data = d.value();
      collector->keep(cell.seed, data);
    }
    auto out = run_cell(cell, *data, options.quick);
    if (!out.ok()) return out.status();
    collector->put(cell.id(), std::move(out).value());
  }
  return result;
}

Result<Baselines> run_baselines(const ExperimentOptions& options) {
  const std::size_t n = kStartHeadings.size();
  const std::size_t repeats = options.quick ? kQuickRandomRepeats : kRandomRepeats;
  Baselines b;
  b.random.assign(n, std::vector<double>{});
  b.optimal.assign(n, std::vector<double>{});
  Status s = parallel_for(2 * n, worker_threads(options), [&](std::size_t k) -> Status {
    const bool random = k < n;
    const std::size_t start = k % n;
    // The optimal policy barely depends on the noise: a few episodes do.
    auto r =
        baseline_returns_from(random, start, options.seed, random ? repeats : kQuickRandomRepeats);
    if (!r.ok()) return r.status();
    (random ? b.random : b.optimal)[start] = std::move(r).value();
    return Status::Ok();
  });
  if (!s.ok()) return s;
  return b;
}

// Rows eta, run, return (at the last point), q_max: one per eta and run.
Result<Table> run_eta_study(const SweepSpec& spec, std::size_t runs, const Collector& collector,
                            const ExperimentOptions& options) {
  std::vector<SweepCell> cells;
  for (const SweepCell& c : spec.cells())
    if (c.learner == "greedy-gq" && c.run < runs) cells.push_back(c);
  const std::size_t n = kEtaStudy.size() * cells.size();
  std::vector<double> returns(n, kNaN), maxima(n, kNaN);
  Status s = parallel_for(n, worker_threads(options), [&](std::size_t k) -> Status {
    SweepCell cell = cells[k % cells.size()];
    const double eta = kEtaStudy[k / cells.size()];
    bool found = false;
    for (auto& [name, value] : cell.params) {
      if (name != "eta") continue;
      value = eta;
      found = true;
    }
    if (!found) cell.params.emplace_back("eta", eta);
    std::shared_ptr<const SweepRunData> data = collector.data(cell.seed);
    if (data == nullptr)
      return Status::NotFound("eta study: no recording of run " + std::to_string(cell.run));
    auto out = run_cell(cell, *data, options.quick);
    if (!out.ok()) return out.status();
    returns[k] = out.value().rows.back().metrics[0];
    maxima[k] = q_max(out.value().curve);
    return Status::Ok();
  });
  if (!s.ok()) return s;
  Table t({"eta", "run", "return", "q_max"});
  for (std::size_t k = 0; k < n; ++k)
    t.add({kEtaStudy[k / cells.size()], static_cast<std::int64_t>(cells[k % cells.size()].run),
           returns[k], maxima[k]});
  return t;
}

}  // namespace
}  // namespace time_to_align

Result<ExperimentResult> run_thesis_time_to_align(const ExperimentOptions& options) {
  namespace tta = time_to_align;
  tta::Findings f{.start = tta::Clock::now()};
  auto loaded = shipped_sweep(tta::kSweepFile);
  if (!loaded.ok()) return loaded.status();
  SweepSpec spec = std::move(loaded).value();
  spec.seed = options.seed;
  for (const SweepLearner& l : spec.learners)
    for (const auto& [name, values] : l.grid)
      if (values.size() != 1)
        return Status::InvalidArgument(fmt::format(
            "{}: the experiment runs one setting per learner ({} has {} values of {}); run a grid "
            "with `horde sweep`",
            tta::kSweepFile, l.algorithm, values.size(), name));
  f.spec = &spec;
  f.runs = options.quick ? std::min<std::size_t>(2, spec.runs) : spec.runs;
  progress(options, tta::kName,
           fmt::format("{} runs of {} batches x {} steps, {} learners", f.runs,
                       options.quick ? tta::kQuickBatches : tta::kBatchesPerRun, tta::kBatchSteps,
                       spec.learners.size()));
  tta::Collector collector;
  f.collector = &collector;
  auto sweep = tta::run_cells(spec, options, f.runs, &collector);
  if (!sweep.ok()) return sweep.status();
  f.cells = sweep.value().cells;
  f.sweep_seconds = std::chrono::duration<double>(tta::Clock::now() - f.start).count();
  progress(options, tta::kName, "baselines: the behaviour and the optimal policy from the starts");
  auto baselines = tta::run_baselines(options);
  if (!baselines.ok()) return baselines.status();
  f.baselines = &baselines.value();

  // Each learner's cells, run by run.
  for (const SweepLearner& l : spec.learners) f.results.push_back({.learner = l.algorithm});
  for (const SweepCell& cell : spec.cells()) {
    if (cell.run >= f.runs) continue;
    for (tta::LearnerResult& r : f.results)
      if (r.learner == cell.learner) {
        r.setting = cell.setting();
        r.runs.push_back(collector.cell(cell.id()));
      }
  }
  if (!options.quick) {
    progress(options, tta::kName, "Greedy-GQ with other second step sizes");
    auto study = tta::run_eta_study(spec, f.runs, collector, options);
    if (!study.ok()) return study.status();
    f.eta_study = std::move(study).value();
  }
  return tta::write_report(options, f);
}

}  // namespace horde::experiments
