// thesis-dynamixel: the recordings shared by the sweep, each learner's best
// settings, their learning curves and the numbers the findings rest on.
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

#include "experiments/common.h"
#include "experiments/dynamixel/experiment.h"
#include "experiments/experiments.h"

namespace horde::experiments::dynamixel {

const char* title_of(std::string_view learner) {
  for (const LearnerName& l : kLearners)
    if (learner == l.name) return l.title;
  return "?";
}

double param_of(const SweepSetting& s, std::string_view name) {
  for (const auto& [n, v] : s.params)
    if (n == name) return v;
  return kNaN;
}

double trace_of(const SweepSetting& s) {
  return param_of(s, s.learner == "abtd" ? "zeta" : "lambda");
}

std::string lambda_key(double lambda) { return fmt::format("lambda{}", lambda); }

Status Recordings::record(const SweepSpec& spec, const ExperimentOptions& options) {
  const RunShape shape = run_shape(options.quick);
  runs_.assign(spec.runs, nullptr);
  return parallel_for(spec.runs, worker_threads(options), [&](std::size_t r) -> Status {
    Result<std::shared_ptr<const RunData>> made = record_run(spec.seed + r, shape);
    if (!made.ok()) return made.status();
    runs_[r] = std::move(made).value();
    return Status::Ok();
  });
}

SweepTask Recordings::task() const {
  SweepTask t = dynamixel_task();
  t.prepare = [this, prepare = t.prepare](
                  std::size_t run, std::uint64_t seed,
                  bool quick) -> Result<std::shared_ptr<const SweepRunData>> {
    if (run < runs_.size() && runs_[run] != nullptr)
      return std::shared_ptr<const SweepRunData>(runs_[run]);
    return prepare(run, seed, quick);
  };
  return t;
}

const Best* Analysis::find(std::string_view learner, double lambda) const {
  for (const Best& b : best)
    if (b.learner == learner && b.lambda == lambda) return &b;
  return nullptr;
}

double Analysis::asymptotic(std::string_view learner, double lambda) const {
  const Best* b = find(learner, lambda);
  return b == nullptr ? kNaN : settings[b->setting].asymptotic;
}

std::vector<double> Analysis::lambdas(std::string_view learner) const {
  std::vector<double> v;
  for (const Best& b : best)
    if (b.learner == learner) v.push_back(b.lambda);
  std::sort(v.begin(), v.end());
  return v;
}

std::vector<Best> choose_best(const std::vector<SweepSetting>& settings) {
  std::vector<Best> best;
  for (const LearnerName& l : kLearners) {
    std::vector<Best> mine;
    for (std::size_t s = 0; s < settings.size(); ++s) {
      const SweepSetting& st = settings[s];
      if (st.learner != l.name || st.diverged || !std::isfinite(st.asymptotic)) continue;
      const double lambda = trace_of(st);
      auto it =
          std::find_if(mine.begin(), mine.end(), [&](const Best& b) { return b.lambda == lambda; });
      if (it == mine.end())
        mine.push_back({.learner = l.name, .lambda = lambda, .setting = s});
      else if (st.asymptotic < settings[it->setting].asymptotic)
        it->setting = s;
    }
    std::sort(mine.begin(), mine.end(),
              [](const Best& a, const Best& b) { return a.lambda < b.lambda; });
    best.insert(best.end(), mine.begin(), mine.end());
  }
  return best;
}

namespace {

SweepCell cell_of(const SweepSetting& s, std::size_t run, std::uint64_t seed) {
  return SweepCell{.learner = s.learner, .params = s.params, .run = run, .seed = seed + run};
}

double median(std::vector<double> v) {
  if (v.empty()) return kNaN;
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 == 1 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

// The fraction of runs in which a's value is below b's (the runs share their
// data, so this pairs the learners run by run).
double fraction_below(const std::vector<double>& a, const std::vector<double>& b) {
  std::size_t below = 0;
  for (std::size_t r = 0; r < a.size(); ++r) below += a[r] < b[r] ? 1 : 0;
  return static_cast<double>(below) / static_cast<double>(a.size());
}

}  // namespace

Status learning_curves(const SweepSpec& spec, const ExperimentOptions& options,
                       const Recordings& recordings, Analysis* a) {
  std::vector<Best*> curves;
  for (Best& b : a->best)
    if (std::find(std::begin(kTraces), std::end(kTraces), b.lambda) != std::end(kTraces))
      curves.push_back(&b);
  const std::size_t runs = spec.runs;
  // rows[k][r]: curve k on run r.
  std::vector<std::vector<std::vector<SweepRow>>> rows(curves.size(),
                                                       std::vector<std::vector<SweepRow>>(runs));
  std::vector<double> initial(runs, kNaN);
  std::vector<char> flags(runs, 0);
  Status s = parallel_for(runs, worker_threads(options), [&](std::size_t r) -> Status {
    const RunData& data = recordings.run(r);
    initial[r] = msre(data.samples, [](SparseView) { return 0.0; });
    flags[r] = std::any_of(data.samples.begin(), data.samples.end(),
                           [](const EvalSample& e) { return e.at_target; });
    for (std::size_t k = 0; k < curves.size(); ++k) {
      Result<std::vector<SweepRow>> c =
          learn_cell(cell_of(a->settings[curves[k]->setting], r, spec.seed), data);
      if (!c.ok()) return c.status();
      rows[k][r] = std::move(c).value();
    }
    return Status::Ok();
  });
  if (!s.ok()) return s;
  a->initial = mean(initial);
  a->target_sample.assign(flags.begin(), flags.end());
  for (std::size_t k = 0; k < curves.size(); ++k) {
    Best& b = *curves[k];
    const std::size_t points = rows[k][0].size();
    for (std::size_t i = 0; i < points; ++i) {
      std::vector<double> v;
      for (std::size_t r = 0; r < runs; ++r) v.push_back(rows[k][r][i].metrics[0]);
      b.steps.push_back(rows[k][0][i].x);
      b.mean.push_back(mean(v));
      b.stderr_.push_back(standard_error(v));
    }
    for (std::size_t r = 0; r < runs; ++r) b.finals.push_back(rows[k][r].back().metrics[0]);
  }
  return Status::Ok();
}

ExperimentResult numbers(const Analysis& a) {
  ExperimentResult r;
  r.set("msre_initial", a.initial);
  for (double lambda : kTraces) {
    const std::string key = lambda_key(lambda);
    std::vector<std::pair<double, std::size_t>> order;
    for (std::size_t i = 0; i < std::size(kLearners); ++i) {
      const Best* b = a.find(kLearners[i].name, lambda);
      if (b == nullptr || b->mean.empty()) continue;
      const std::string name = kLearners[i].name;
      r.set(fmt::format("msre_first_{}_{}", name, key), b->mean.front());
      // A tenth of the way through training: how fast each learner gets there.
      r.set(fmt::format("msre_early_{}_{}", name, key), b->mean[(b->mean.size() - 1) / 10]);
      r.set(fmt::format("msre_final_{}_{}", name, key), a.settings[b->setting].asymptotic);
      r.set(fmt::format("msre_median_{}_{}", name, key), median(b->finals));
      order.push_back({a.settings[b->setting].asymptotic, i});
    }
    for (const char* l : {"etd", "etdb"}) {
      const Best* e = a.find(l, lambda);
      const Best* td = a.find("td", lambda);
      if (e != nullptr && td != nullptr && !e->finals.empty())
        r.set(fmt::format("runs_{}_below_td_{}", l, key), fraction_below(e->finals, td->finals));
    }
    std::sort(order.begin(), order.end());
    for (std::size_t k = 0; k < order.size(); ++k)
      r.set(fmt::format("rank_{}_{}", kLearners[order[k].second].name, key),
            static_cast<double>(k + 1));
    if (!order.empty()) {
      r.set("best_learner_" + key, static_cast<double>(order.front().second));
      r.set("spread_" + key, order.back().first / order.front().first);
    }
  }
  for (const LearnerName& l : kLearners) {
    double lo = std::numeric_limits<double>::infinity(), hi = 0.0;
    for (double lambda : a.lambdas(l.name)) {
      lo = std::min(lo, a.asymptotic(l.name, lambda));
      hi = std::max(hi, a.asymptotic(l.name, lambda));
    }
    if (hi > 0.0) r.set(fmt::format("lambda_ratio_{}", l.name), hi / lo);
    r.set(fmt::format("traces_gain_{}", l.name),
          a.asymptotic(l.name, 0.0) / a.asymptotic(l.name, 0.95));
  }
  // The floor every learner shares: runs whose evaluation set holds a sample
  // at the target angle, against the others (TD(0)'s best setting).
  std::size_t with = 0;
  std::vector<double> with_td, without_td;
  const Best* td0 = a.find("td", 0.0);
  for (std::size_t run = 0; run < a.target_sample.size(); ++run) {
    with += a.target_sample[run] ? 1 : 0;
    if (td0 != nullptr && run < td0->finals.size())
      (a.target_sample[run] ? with_td : without_td).push_back(td0->finals[run]);
  }
  if (!a.target_sample.empty())
    r.set("runs_with_sample_at_target",
          static_cast<double>(with) / static_cast<double>(a.target_sample.size()));
  r.set("msre_final_td_lambda0_runs_with_target_sample", mean(with_td));
  r.set("msre_final_td_lambda0_runs_without", mean(without_td));
  r.set("settings", static_cast<double>(a.settings.size()));
  r.set("cells", static_cast<double>(a.cells));
  return r;
}

}  // namespace horde::experiments::dynamixel
