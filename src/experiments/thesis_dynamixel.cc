// thesis-dynamixel: Rafiee's thesis, chapter 6 (figures 6.2-6.8), and Rafiee,
// Ghiassian, White & Sutton 2019 (AAMAS), section 4 (figures 2-4): ten
// off-policy prediction learners on "how soon does the servo reach the target
// angle", compared by the MSRE over 40 evaluation samples.
//
// As in the thesis, data comes first and learning happens offline: a run
// simulates the servo under the behaviour policy once, records what every
// learner needs (x_t, rho_t, pi and b of A_t, C_{t+1}, gamma), and every cell
// of the sweep replays that record with its learner (thesis_dynamixel.h).
#include "experiments/thesis_dynamixel.h"

#include <algorithm>
#include <chrono>
#include <map>
#include <mutex>
#include <cmath>
#include <limits>
#include <random>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <fmt/format.h>

#include "experiments/common.h"
#include "experiments/experiments.h"
#include "horde/questions/compiled_expression.h"
#include "horde/report/report.h"
#include "horde/features/feature_set.h"
#include "horde/learners/registry.h"
#include "horde/questions/horde_spec.h"
#include "horde/robots/robot.h"

namespace horde::experiments {
namespace dynamixel {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr std::string_view kTask = "thesis-dynamixel";

// splitmix64: independent streams (servos, behaviour draws) from one seed.
std::uint64_t mix_seed(std::uint64_t seed, std::uint64_t stream) {
  std::uint64_t z = seed + 0x9E3779B97F4A7C15ull * (stream + 1);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

// Draws from fixed distributions with plain arithmetic on the generator's
// bits, so the runs are the same with every standard library.
class Draws {
 public:
  explicit Draws(std::uint64_t seed) : rng_(seed) {}
  double uniform() { return static_cast<double>(rng_() >> 11) * 0x1.0p-53; }
  // An integer in [lo, hi], both included.
  std::size_t integer(std::size_t lo, std::size_t hi) {
    return lo + static_cast<std::size_t>(rng_() % (hi - lo + 1));
  }
  // An index drawn with the given probabilities (summing to 1).
  std::size_t pick(std::span<const double> p) {
    const double u = uniform();
    double c = 0.0;
    for (std::size_t a = 0; a + 1 < p.size(); ++a) {
      c += p[a];
      if (u < c) return a;
    }
    return p.size() - 1;
  }

 private:
  std::mt19937_64 rng_;
};

// The question of the shipped horde file: its one demon, its policies and the
// robot's actions they map onto.
struct Question {
  HordeSpec spec;
  std::size_t demon = 0;
  std::vector<double> pi, mu;             // per action of the horde file
  std::vector<std::size_t> robot_action;  // per action: index in the robot's set
  std::string action_set;                 // the robot's set with these actions
};

Result<std::vector<double>> fixed_policy(const HordeSpec& spec, std::size_t p,
                                         std::string_view role) {
  if (p == kNone || p >= spec.policies.size())
    return Status::InvalidArgument(fmt::format("{}: the {} policy is missing", kHordeFile, role));
  const PolicySpec& policy = spec.policies[p];
  if (policy.kind != PolicySpec::Kind::kFixed)
    return Status::InvalidArgument(fmt::format(
        "{}: the {} policy \"{}\" must have fixed probabilities", kHordeFile, role, policy.name));
  return policy.probabilities;
}

Result<Question> load_question() {
  Result<HordeSpec> spec = shipped_horde(kHordeFile);
  if (!spec.ok()) return spec.status();
  Question q{.spec = std::move(spec).value()};
  if (q.spec.demons.size() != 1 || q.spec.demons[0].values != DemonSpec::Values::kState)
    return Status::InvalidArgument(
        fmt::format("{}: expected exactly one state-value [[demon]]", kHordeFile));
  Result<std::vector<double>> pi = fixed_policy(q.spec, q.spec.demons[0].policy, "target");
  if (!pi.ok()) return pi.status();
  Result<std::vector<double>> mu = fixed_policy(q.spec, q.spec.behaviour, "behaviour");
  if (!mu.ok()) return mu.status();
  q.pi = std::move(pi).value();
  q.mu = std::move(mu).value();
  for (std::size_t a = 0; a < q.pi.size(); ++a)
    if (q.pi[a] > 0.0 && q.mu[a] <= 0.0)
      return Status::InvalidArgument(fmt::format(
          "{}: the behaviour never takes \"{}\", which the target policy takes", kHordeFile,
          q.spec.actions[a]));
  // The robot's action set whose actions the horde file names.
  Result<std::unique_ptr<Robot>> probe = make_robot("dynamixel");
  if (!probe.ok()) return probe.status();
  for (const ActionSet& set : probe.value()->info().action_sets) {
    std::vector<std::size_t> map;
    for (const std::string& name : q.spec.actions) {
      const auto it = std::find(set.actions.begin(), set.actions.end(), name);
      if (it == set.actions.end()) break;
      map.push_back(static_cast<std::size_t>(it - set.actions.begin()));
    }
    if (map.size() == q.spec.actions.size()) {
      q.robot_action = std::move(map);
      q.action_set = set.name;
      return q;
    }
  }
  return Status::InvalidArgument(
      fmt::format("{}: no action set of the dynamixel has the actions of [actions]", kHordeFile));
}

// Reads a servo's state through the horde file: its sensors, then the derived
// signals in order, then x(S), C and gamma(S). The formulas are bound to
// `signals_` by address, so a reader is never moved.
class Reader {
 public:
  static Result<std::unique_ptr<Reader>> create(const Question& q, const Robot& robot) {
    std::unique_ptr<Reader> r(new Reader());
    const HordeSpec& spec = q.spec;
    const std::vector<SensorInfo>& sensors = robot.info().sensors;
    r->sensors_.assign(sensors.size(), 0.0);
    r->signals_.assign(spec.signals.size(), 0.0);
    for (const SignalSpec& s : spec.signals) {
      std::size_t channel = kNone;
      if (!s.derived()) {
        for (std::size_t i = 0; i < sensors.size(); ++i)
          if (sensors[i].name == s.sensor) channel = i;
        if (channel == kNone)
          return Status::InvalidArgument(fmt::format(
              "{}: signal \"{}\": the dynamixel has no sensor \"{}\"", kHordeFile, s.name, s.sensor));
      }
      r->channel_.push_back(channel);
      Result<CompiledExpression> f =
          s.derived() ? CompiledExpression::compile(s.formula, spec, r->signals_, {})
                      : Result<CompiledExpression>(CompiledExpression());
      if (!f.ok()) return f.status();
      r->formula_.push_back(std::move(f).value());
    }
    const DemonSpec& demon = spec.demons[q.demon];
    Result<CompiledExpression> c = CompiledExpression::compile(demon.cumulant, spec, r->signals_, {});
    if (!c.ok()) return c.status();
    Result<CompiledExpression> g = CompiledExpression::compile(demon.gamma, spec, r->signals_, {});
    if (!g.ok()) return g.status();
    r->cumulant_ = std::move(c).value();
    r->gamma_ = std::move(g).value();
    return r;
  }

  // Reads the robot's current state into x, C and gamma.
  Status read(const Robot& robot, FeatureSet* features, SparseVector* x) {
    robot.observe(sensors_);
    for (std::size_t i = 0; i < signals_.size(); ++i)
      signals_[i] = channel_[i] == kNone ? formula_[i].eval() : sensors_[channel_[i]];
    cumulant_now_ = cumulant_.eval();
    gamma_now_ = gamma_.eval();
    features->compute(signals_, x);
    if (x->size() != features->max_active() || !std::isfinite(cumulant_now_) ||
        !std::isfinite(gamma_now_))
      return Status::InvalidArgument(fmt::format(
          "{}: a state gave {} of {} features, C = {}, gamma = {} (a reading was not finite?)",
          kHordeFile, x->size(), features->max_active(), cumulant_now_, gamma_now_));
    return Status::Ok();
  }
  double cumulant() const { return cumulant_now_; }
  double gamma() const { return gamma_now_; }

 private:
  Reader() = default;
  std::vector<double> sensors_;
  std::vector<double> signals_;
  std::vector<std::size_t> channel_;  // per signal: robot sensor, or kNone if derived
  std::vector<CompiledExpression> formula_;
  CompiledExpression cumulant_, gamma_;
  double cumulant_now_ = 0.0, gamma_now_ = 0.0;
};

Result<std::unique_ptr<Robot>> make_servo(const Question& q, std::uint64_t seed) {
  return make_robot("dynamixel",
                    {.seed = seed, .time_step = q.spec.time_step, .action_set = q.action_set});
}

// The evaluation set of section 6.4: "we followed the behavior policy for a
// random number of time steps coming from the uniform distribution of
// U(70, 140). After sampling a specific time step, we followed the target
// policy for 70 time steps to compute the return ... Following this
// procedure multiple times, we collected 40 sample states". The samples are
// taken one after another on their own servo, "prior to learning" (AAMAS),
// so the learning stream is a separate, undisturbed behaviour run.
Status collect_samples(const Question& q, const RunShape& shape, Robot& servo, Draws& draws,
                       Reader& reader, FeatureSet* features, RunData* data) {
  SparseVector x = features->make_vector();
  for (std::size_t i = 0; i < shape.samples; ++i) {
    const std::size_t gap = draws.integer(shape.gap_min, shape.gap_max);
    for (std::size_t k = 0; k < gap; ++k) servo.step(q.robot_action[draws.pick(q.mu)]);
    if (Status s = reader.read(servo, features, &x); !s.ok()) return s;
    EvalSample e;
    e.x.assign(x.indices().begin(), x.indices().end());
    e.at_target = reader.cumulant() == 1.0;
    for (std::size_t k = 0; k < shape.horizon; ++k) {
      servo.step(q.robot_action[draws.pick(q.pi)]);
      if (Status s = reader.read(servo, features, &x); !s.ok()) return s;
      e.cumulants.push_back(reader.cumulant());
      e.gammas.push_back(reader.gamma());
    }
    e.ret = truncated_return(e.cumulants, e.gammas);
    data->samples.push_back(std::move(e));
  }
  return Status::Ok();
}

// The learning stream: `steps` transitions of the behaviour policy.
Status record_stream(const Question& q, const RunShape& shape, Robot& servo, Draws& draws,
                     Reader& reader, FeatureSet* features, RunData* data) {
  SparseVector x = features->make_vector();
  auto keep_state = [&] {
    data->x.insert(data->x.end(), x.indices().begin(), x.indices().end());
    data->gamma.push_back(reader.gamma());
  };
  if (Status s = reader.read(servo, features, &x); !s.ok()) return s;
  keep_state();
  for (std::size_t t = 0; t < shape.steps; ++t) {
    const std::size_t a = draws.pick(q.mu);
    data->action.push_back(static_cast<std::uint8_t>(a));
    data->pi.push_back(q.pi[a]);
    data->mu.push_back(q.mu[a]);
    data->rho.push_back(q.pi[a] / q.mu[a]);
    servo.step(q.robot_action[a]);
    if (Status s = reader.read(servo, features, &x); !s.ok()) return s;
    data->cumulant.push_back(reader.cumulant());
    keep_state();
  }
  return Status::Ok();
}

// ABTD's psi0 = 1 / max_{s,a} max(pi, b) and psi_max = 1 / min_{s,a}
// max(pi, b) (docs/learners.md); the policies here do not depend on the state.
void abtd_constants(const Question& q, RunData* data) {
  double hi = 0.0, lo = 1.0;
  for (std::size_t a = 0; a < q.pi.size(); ++a) {
    const double m = std::max(q.pi[a], q.mu[a]);
    if (m <= 0.0) continue;  // an action neither policy takes
    hi = std::max(hi, m);
    lo = std::min(lo, m);
  }
  data->psi0 = 1.0 / hi;
  data->psi_max = 1.0 / lo;
}

}  // namespace

RunShape run_shape(bool quick) {
  if (!quick) return RunShape{};
  // Quick: 3,000 steps and 20 samples keep a run's simulation near a second;
  // the samples still come U(70, 140) steps apart with 70-step returns.
  return RunShape{.steps = 3000, .samples = 20, .eval_every = 30, .sweep_eval_every = 600};
}

double truncated_return(std::span<const double> cumulants, std::span<const double> gammas) {
  double g = 0.0, discount = 1.0;
  for (std::size_t k = 0; k < cumulants.size(); ++k) {
    g += discount * cumulants[k];
    discount *= gammas[k];
  }
  return g;
}

Result<std::shared_ptr<const RunData>> record_run(std::uint64_t seed, const RunShape& shape) {
  if (shape.gap_min > shape.gap_max || shape.eval_every == 0 || shape.sweep_eval_every == 0)
    return Status::InvalidArgument("thesis-dynamixel: bad run shape");
  Result<Question> q = load_question();
  if (!q.ok()) return q.status();
  const Question& question = q.value();
  const HordeSpec& spec = question.spec;
  // One feature set for the samples and the stream: its IHT numbers the tiles
  // in the order it first sees them, so both must share it.
  Result<FeatureSet> features =
      FeatureSet::create(spec.feature_sets[spec.demons[question.demon].feature_set].config);
  if (!features.ok()) return features.status();
  Result<std::unique_ptr<Robot>> sampler = make_servo(question, mix_seed(seed, 0));
  if (!sampler.ok()) return sampler.status();
  Result<std::unique_ptr<Robot>> learner = make_servo(question, mix_seed(seed, 1));
  if (!learner.ok()) return learner.status();
  Result<std::unique_ptr<Reader>> reader = Reader::create(question, *sampler.value());
  if (!reader.ok()) return reader.status();

  auto data = std::make_shared<RunData>();
  data->n_features = features.value().size();
  data->n_active = features.value().max_active();
  data->steps = shape.steps;
  data->eval_every = shape.eval_every;
  data->sweep_eval_every = shape.sweep_eval_every;
  abtd_constants(question, data.get());
  Draws sample_draws(mix_seed(seed, 2));
  if (Status s = collect_samples(question, shape, *sampler.value(), sample_draws, *reader.value(),
                                 &features.value(), data.get());
      !s.ok())
    return s;
  Draws behaviour_draws(mix_seed(seed, 3));
  if (Status s = record_stream(question, shape, *learner.value(), behaviour_draws, *reader.value(),
                               &features.value(), data.get());
      !s.ok())
    return s;
  return std::shared_ptr<const RunData>(std::move(data));
}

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
      .description = "thesis chapter 6: how soon the Dynamixel reaches 1.5 rad; MSRE over 40 "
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

// ---- the experiment --------------------------------------------------------

namespace {

namespace dx = dynamixel;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

struct LearnerName {
  const char* name;   // canonical, as the sweep files name it
  const char* title;  // as the thesis writes it
};
// The thesis' ten prediction learners, in its order (section 5.1); the
// index is what best_learner_* reports.
constexpr LearnerName kLearners[] = {
    {"td", "TD(λ)"},     {"gtd", "GTD(λ)"},    {"gtd2", "GTD2(λ)"},     {"htd", "HTD(λ)"},
    {"pgtd", "PGTD(λ)"}, {"pgtd2", "PGTD2(λ)"}, {"etd", "ETD(λ)"},      {"etdb", "ETD(λ, β)"},
    {"abtd", "ABTD(ζ)"}, {"ptd", "PTD(λ)"}};
constexpr double kTraces[] = {0.0, 0.95};  // the lambdas of figures 6.2-6.5
constexpr std::string_view kName = "thesis-dynamixel";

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

// The trace parameter: lambda, or zeta for ABTD (the thesis plots them as one).
double trace_of(const SweepSetting& s) {
  return param_of(s, s.learner == "abtd" ? "zeta" : "lambda");
}

// "0.95" -> "lambda0.95": the suffix of the numbers' names.
std::string lambda_key(double lambda) { return fmt::format("lambda{}", lambda); }

// Every run's recording, made once before the sweep (in parallel over the
// runs) and shared by the sweep's cells and the learning curves.
class Recordings {
 public:
  Status record(const SweepSpec& spec, const ExperimentOptions& options) {
    const dx::RunShape shape = dx::run_shape(options.quick);
    runs_.assign(spec.runs, nullptr);
    return parallel_for(spec.runs, worker_threads(options), [&](std::size_t r) -> Status {
      Result<std::shared_ptr<const dx::RunData>> made = dx::record_run(spec.seed + r, shape);
      if (!made.ok()) return made.status();
      runs_[r] = std::move(made).value();
      return Status::Ok();
    });
  }
  const dx::RunData& run(std::size_t r) const { return *runs_[r]; }

  // dynamixel_task() whose prepare hands out these recordings.
  SweepTask task() const {
    SweepTask t = dynamixel_task();
    t.prepare = [this, prepare = t.prepare](std::size_t run, std::uint64_t seed, bool quick)
        -> Result<std::shared_ptr<const SweepRunData>> {
      if (run < runs_.size() && runs_[run] != nullptr) return std::shared_ptr<const SweepRunData>(runs_[run]);
      return prepare(run, seed, quick);
    };
    return t;
  }

 private:
  std::vector<std::shared_ptr<const dx::RunData>> runs_;
};

// A learner's best setting at one trace value, and its learning curve.
struct Best {
  std::string learner;
  double lambda = kNaN;
  std::size_t setting = 0;     // index into the sweep's settings
  std::vector<double> mean;    // learning curve (the best settings at kTraces only)
  std::vector<double> stderr_;
  std::vector<double> steps;
  std::vector<double> finals;  // the last MSRE of each run
};

// What the sweep found, arranged as the thesis' figures need it.
struct Analysis {
  std::vector<SweepSetting> settings;
  std::vector<Best> best;   // per learner and trace value, learners in kLearners order
  double initial = kNaN;    // MSRE of w = 0, mean over runs
  std::vector<bool> target_sample;  // per run: an evaluation sample at the target
  std::size_t runs = 0;
  std::size_t cells = 0;
  double record_seconds = 0.0;
  double sweep_seconds = 0.0;

  const Best* find(std::string_view learner, double lambda) const {
    for (const Best& b : best)
      if (b.learner == learner && b.lambda == lambda) return &b;
    return nullptr;
  }
  double asymptotic(std::string_view learner, double lambda) const {
    const Best* b = find(learner, lambda);
    return b == nullptr ? kNaN : settings[b->setting].asymptotic;
  }
  // The trace values swept for a learner, ascending.
  std::vector<double> lambdas(std::string_view learner) const {
    std::vector<double> v;
    for (const Best& b : best)
      if (b.learner == learner) v.push_back(b.lambda);
    std::sort(v.begin(), v.end());
    return v;
  }
};

// Each learner's lowest asymptotic MSRE at each trace value, over the other
// parameters; settings that diverged in any run never count.
std::vector<Best> choose_best(const std::vector<SweepSetting>& settings) {
  std::vector<Best> best;
  for (const LearnerName& l : kLearners) {
    std::vector<Best> mine;
    for (std::size_t s = 0; s < settings.size(); ++s) {
      const SweepSetting& st = settings[s];
      if (st.learner != l.name || st.diverged || !std::isfinite(st.asymptotic)) continue;
      const double lambda = trace_of(st);
      auto it = std::find_if(mine.begin(), mine.end(), [&](const Best& b) { return b.lambda == lambda; });
      if (it == mine.end())
        mine.push_back({.learner = l.name, .lambda = lambda, .setting = s});
      else if (st.asymptotic < settings[it->setting].asymptotic)
        it->setting = s;
    }
    std::sort(mine.begin(), mine.end(), [](const Best& a, const Best& b) { return a.lambda < b.lambda; });
    best.insert(best.end(), mine.begin(), mine.end());
  }
  return best;
}

SweepCell cell_of(const SweepSetting& s, std::size_t run, std::uint64_t seed) {
  return SweepCell{.learner = s.learner, .params = s.params, .run = run, .seed = seed + run};
}

// Replays the best settings at lambda 0 and 0.95 on every run for their mean
// learning curves (the sweep keeps only per-cell files), and measures the
// MSRE of w = 0.
Status learning_curves(const SweepSpec& spec, const ExperimentOptions& options,
                       const Recordings& recordings, Analysis* a) {
  std::vector<Best*> curves;
  for (Best& b : a->best)
    if (std::find(std::begin(kTraces), std::end(kTraces), b.lambda) != std::end(kTraces))
      curves.push_back(&b);
  const std::size_t runs = spec.runs;
  // rows[k][r]: curve k on run r.
  std::vector<std::vector<std::vector<SweepRow>>> rows(
      curves.size(), std::vector<std::vector<SweepRow>>(runs));
  std::vector<double> initial(runs, kNaN);
  std::vector<char> flags(runs, 0);
  Status s = parallel_for(runs, worker_threads(options), [&](std::size_t r) -> Status {
    const dx::RunData& data = recordings.run(r);
    initial[r] = dx::msre(data.samples, [](SparseView) { return 0.0; });
    flags[r] = std::any_of(data.samples.begin(), data.samples.end(),
                           [](const dx::EvalSample& e) { return e.at_target; });
    for (std::size_t k = 0; k < curves.size(); ++k) {
      Result<std::vector<SweepRow>> c =
          dx::learn_cell(cell_of(a->settings[curves[k]->setting], r, spec.seed), data);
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

// The numbers the findings rest on (docs/experiments/thesis-dynamixel.md).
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

// ---- the report's tables -----------------------------------------------------

Table best_table(const Analysis& a) {
  Table t({"learner", "title", "lambda", "alpha", "eta", "beta", "asymptotic_msre", "stderr",
           "asymptotic_rmsre", "runs"});
  for (const Best& b : a.best) {
    const SweepSetting& s = a.settings[b.setting];
    t.add({b.learner, std::string(title_of(b.learner)), b.lambda, param_of(s, "alpha"),
           param_of(s, "eta"), param_of(s, "beta"), s.asymptotic, s.asymptotic_stderr,
           std::sqrt(s.asymptotic), static_cast<std::int64_t>(s.runs)});
  }
  return t;
}

Table curves_table(const Analysis& a) {
  Table t({"learner", "title", "lambda", "step", "msre", "stderr"});
  for (const Best& b : a.best)
    for (std::size_t i = 0; i < b.mean.size(); ++i)
      t.add({b.learner, std::string(title_of(b.learner)), b.lambda, b.steps[i], b.mean[i],
             b.stderr_[i]});
  return t;
}

// A value the plots leave out: a setting that diverged, or ended worse than
// predicting 0 everywhere (w = 0).
double plotted(const SweepSetting& s, double initial) {
  return s.diverged || !(s.asymptotic < initial) ? kNaN : s.asymptotic;
}

// Per learner, trace value and alpha, the best asymptotic MSRE over the
// other parameters (eta, beta): figures 6.3, 6.5 and 6.6.
Table step_size_table(const Analysis& a) {
  Table t({"learner", "title", "lambda", "alpha", "asymptotic", "stderr"});
  struct Key {
    std::string learner;
    double lambda, alpha;
    std::size_t best;
  };
  std::vector<Key> keys;
  for (std::size_t s = 0; s < a.settings.size(); ++s) {
    const SweepSetting& st = a.settings[s];
    const double lambda = trace_of(st), alpha = param_of(st, "alpha");
    auto it = std::find_if(keys.begin(), keys.end(), [&](const Key& k) {
      return k.learner == st.learner && k.lambda == lambda && k.alpha == alpha;
    });
    if (it == keys.end()) {
      keys.push_back({st.learner, lambda, alpha, s});
    } else if (std::isnan(plotted(a.settings[it->best], a.initial)) ||
               (!std::isnan(plotted(st, a.initial)) &&
                st.asymptotic < a.settings[it->best].asymptotic)) {
      it->best = s;
    }
  }
  for (const Key& k : keys) {
    const SweepSetting& st = a.settings[k.best];
    const double v = plotted(st, a.initial);
    t.add({k.learner, std::string(title_of(k.learner)), k.lambda, k.alpha, v,
           std::isnan(v) ? kNaN : st.asymptotic_stderr});
  }
  return t;
}

// Every setting of one learner with the parameter `by`: figures 6.7 (eta)
// and 6.8 (beta).
Table by_param_table(const Analysis& a, std::string_view learner, std::string_view by) {
  Table t({"learner", "lambda", std::string(by), "alpha", "asymptotic", "stderr"});
  for (const SweepSetting& s : a.settings) {
    if (s.learner != learner) continue;
    const double v = plotted(s, a.initial);
    t.add({s.learner, trace_of(s), param_of(s, by), param_of(s, "alpha"), v,
           std::isnan(v) ? kNaN : s.asymptotic_stderr});
  }
  return t;
}

// Figure "lambda": each learner's best asymptotic MSRE at each trace value.
Table lambda_table(const Analysis& a) {
  Table t({"learner", "title", "lambda", "asymptotic", "stderr"});
  for (const Best& b : a.best) {
    const SweepSetting& s = a.settings[b.setting];
    t.add({b.learner, std::string(title_of(b.learner)), b.lambda, s.asymptotic,
           s.asymptotic_stderr});
  }
  return t;
}

Table numbers_table(const ExperimentResult& r) {
  Table t({"name", "value"});
  for (const auto& [name, value] : r.numbers) t.add({name, value});
  return t;
}

// ---- the report's text -----------------------------------------------------------

std::string fmt_msre(double v) { return std::isfinite(v) ? fmt::format("{:.3g}", v) : "-"; }

// The learners sorted by their asymptotic MSRE at `lambda`, as text.
std::string ranking(const Analysis& a, double lambda) {
  std::vector<std::pair<double, std::string>> v;
  for (const LearnerName& l : kLearners)
    if (std::isfinite(a.asymptotic(l.name, lambda)))
      v.push_back({a.asymptotic(l.name, lambda), l.title});
  std::sort(v.begin(), v.end());
  std::string out;
  for (const auto& [m, title] : v)
    out += fmt::format("{}{} {}", out.empty() ? "" : ", ", title, fmt_msre(m));
  return out;
}

std::string findings_text(const Analysis& a, const ExperimentResult& r) {
  const std::string l0 = lambda_key(0.0), l95 = lambda_key(0.95);
  auto n = [&](const std::string& name) { return r.number(name); };
  auto others_median = [&](double lambda) {
    std::vector<double> v;
    for (const LearnerName& l : kLearners)
      if (std::string_view(l.name) != "etd" && std::string_view(l.name) != "etdb")
        v.push_back(a.asymptotic(l.name, lambda));
    std::sort(v.begin(), v.end());
    return v.empty() ? kNaN : v[v.size() / 2];
  };
  std::string t =
      "| finding | thesis (chapter 6) / AAMAS (section 4) | ours |\n|---|---|---|\n";
  t += fmt::format(
      "| ETD(0) and ETD(0, β) reach the lowest asymptotic MSRE at λ = 0 | \"ETD(λ) and ETD(λ, β) "
      "reached a significantly lower level of asymptotic error compared to the other "
      "algorithms\" (figure 6.2, AAMAS figure 2) | ranks {:g} (ETD) and {:g} (ETD(λ, β)) of "
      "10; {} |\n",
      n("rank_etd_" + l0), n("rank_etdb_" + l0), ranking(a, 0.0));
  t += fmt::format(
      "| (the same, run by run) | | median over runs of the final MSRE at λ = 0: ETD(λ, β) {}, "
      "ETD {}, TD {}, GTD {}, PGTD {}; ETD(0) ends below TD(0) in {:.0f} % of the runs, "
      "ETD(0, β) in {:.0f} % |\n",
      fmt_msre(n("msre_median_etdb_" + l0)), fmt_msre(n("msre_median_etd_" + l0)),
      fmt_msre(n("msre_median_td_" + l0)), fmt_msre(n("msre_median_gtd_" + l0)),
      fmt_msre(n("msre_median_pgtd_" + l0)), 100.0 * n("runs_etd_below_td_" + l0),
      100.0 * n("runs_etdb_below_td_" + l0));
  t += fmt::format(
      "| ETD(λ, β) the fastest at λ = 0 | \"they converged faster than the other algorithms with "
      "ETD(λ, β) being the fastest\" | MSRE after 10 % of training: ETD(λ, β) {}, ETD {}, TD {}, "
      "GTD {} |\n",
      fmt_msre(n("msre_early_etdb_" + l0)), fmt_msre(n("msre_early_etd_" + l0)),
      fmt_msre(n("msre_early_td_" + l0)), fmt_msre(n("msre_early_gtd_" + l0)));
  t += fmt::format(
      "| All learners close at λ = 0.95 | \"the algorithms performed similarly for λ = 0.95 with "
      "PTD(λ) being slower\" (figures 6.4, 6.5) | largest / smallest asymptotic MSRE: {:.2f} at "
      "λ = 0.95 against {:.2f} at λ = 0; {} |\n",
      n("spread_" + l95), n("spread_" + l0), ranking(a, 0.95));
  t += fmt::format(
      "| ETD(0) as good as the others with λ = 0.95 | \"ETD(λ) and ETD(λ, β) in the case of full "
      "bootstrapping are as good as all the other algorithms with λ = 0.95\" | ETD(0) {}, "
      "ETD(0, β) {}; median of the others at λ = 0.95: {} |\n",
      fmt_msre(n("msre_final_etd_" + l0)), fmt_msre(n("msre_final_etdb_" + l0)),
      fmt_msre(others_median(0.95)));
  t += fmt::format(
      "| ETD is insensitive to λ | \"ETD(λ), unlike TD(λ), was not sensitive to the trace "
      "parameter\" (figure 6.6, AAMAS figure 3) | best over λ / worst over λ of the asymptotic "
      "MSRE: ETD {:.2f}, TD {:.2f}, GTD {:.2f}, ABTD {:.2f} |\n",
      n("lambda_ratio_etd"), n("lambda_ratio_td"), n("lambda_ratio_gtd"),
      n("lambda_ratio_abtd"));
  t += fmt::format(
      "| Traces help the other learners | \"using higher values of λ improves the performance of "
      "all the other algorithms except for ETD(λ) and ETD(λ, β)\" | asymptotic MSRE at λ = 0 / "
      "at λ = 0.95: TD {:.2f}, GTD {:.2f}, GTD2 {:.2f}, HTD {:.2f}, PGTD {:.2f}, PGTD2 {:.2f}, "
      "ABTD {:.2f}, PTD {:.2f}; ETD {:.2f}, ETD(λ, β) {:.2f} |\n",
      n("traces_gain_td"), n("traces_gain_gtd"), n("traces_gain_gtd2"), n("traces_gain_htd"),
      n("traces_gain_pgtd"), n("traces_gain_pgtd2"), n("traces_gain_abtd"), n("traces_gain_ptd"),
      n("traces_gain_etd"), n("traces_gain_etdb"));
  t += fmt::format(
      "| TD, PTD and ABTD alike | \"the asymptotic performance of TD(λ), PTD(λ), and ABTD(ζ) "
      "were very similar\" | at λ = 0: {}, {}, {} (all three are TD(0) there); at 0.95: {}, {}, "
      "{} |\n",
      fmt_msre(n("msre_final_td_" + l0)), fmt_msre(n("msre_final_ptd_" + l0)),
      fmt_msre(n("msre_final_abtd_" + l0)), fmt_msre(n("msre_final_td_" + l95)),
      fmt_msre(n("msre_final_ptd_" + l95)), fmt_msre(n("msre_final_abtd_" + l95)));
  return t;
}

void declare_plots(Report& report, const Analysis& a) {
  for (double lambda : kTraces) {
    const std::string where = fmt::format("lambda={}", lambda);
    report.plot({.file = fmt::format("curves-lambda{}.png", lambda),
                 .title = fmt::format("Learning curves, λ = {} (figure {})", lambda,
                                      lambda == 0.0 ? "6.2" : "6.4"),
                 .xlabel = "time step",
                 .ylabel = "MSRE",
                 .series = {{.csv = "curves.csv", .x = "step", .y = "msre", .yerr = "stderr",
                             .where = {where}, .split_by = "title"}},
                 .logy = true,
                 .caption = fmt::format(
                     "The MSRE over the evaluation samples of each learner's best setting at "
                     "λ = {} (ζ for ABTD), mean over {} runs with a standard-error band "
                     "(curves.csv).",
                     lambda, a.runs)});
    report.plot({.file = fmt::format("step-size-lambda{}.png", lambda),
                 .title = fmt::format("Step-size sensitivity, λ = {} (figure {})", lambda,
                                      lambda == 0.0 ? "6.3" : "6.5"),
                 .xlabel = "step size (0.1 x 2^x / 8)",
                 .ylabel = "asymptotic MSRE",
                 .series = {{.csv = "step_size.csv", .x = "alpha", .y = "asymptotic",
                             .yerr = "stderr", .where = {where}, .split_by = "title"}},
                 .logx = true,
                 .logy = true,
                 .caption = "The asymptotic MSRE at each step size, best over η and β; gaps "
                            "are step sizes at which every setting diverged or ended above the "
                            "MSRE of w = 0 (step_size.csv)."});
  }
  report.plot({.file = "lambda.png",
               .title = "Trace-parameter sensitivity",
               .xlabel = "λ (ζ for ABTD)",
               .ylabel = "best asymptotic MSRE",
               .series = {{.csv = "lambda.csv", .x = "lambda", .y = "asymptotic",
                           .split_by = "title"}},
               .logy = true,
               .caption = "Each learner's lowest asymptotic MSRE at each λ, over α and the other "
                          "parameters (lambda.csv; the standard errors, there, are about 0.0013 "
                          "for every learner: they come mostly from the evaluation sets, which "
                          "all learners share run by run)."});
  report.plot({.file = "td-etd-by-lambda.png",
               .title = "TD(λ) and ETD(λ) over the step size (figure 6.6, AAMAS figure 3)",
               .xlabel = "step size (0.1 x 2^x / 8)",
               .ylabel = "asymptotic MSRE",
               .series = {{.csv = "step_size.csv", .x = "alpha", .y = "asymptotic",
                           .label = "TD, λ =", .where = {"learner=td"}, .split_by = "lambda"},
                          {.csv = "step_size.csv", .x = "alpha", .y = "asymptotic",
                           .label = "ETD, λ =", .where = {"learner=etd"}, .split_by = "lambda",
                           .style = "dashed"}},
               .logx = true,
               .logy = true,
               .caption = "One line per λ: TD(λ) solid, ETD(λ) dashed (step_size.csv)."});
  report.plot({.file = "gtd-by-eta.png",
               .title = "GTD(λ) over the step size, per η (figure 6.7)",
               .xlabel = "step size (0.1 x 2^x / 8)",
               .ylabel = "asymptotic MSRE",
               .series = {{.csv = "gtd_eta.csv", .x = "alpha", .y = "asymptotic",
                           .label = "λ = 0, η =", .where = {"lambda=0"}, .split_by = "eta"},
                          {.csv = "gtd_eta.csv", .x = "alpha", .y = "asymptotic",
                           .label = "λ = 0.95, η =", .where = {"lambda=0.95"},
                           .split_by = "eta", .style = "dashed"}},
               .logx = true,
               .logy = true,
               .caption = "GTD(λ) at every η, λ = 0 solid and λ = 0.95 dashed (gtd_eta.csv)."});
  report.plot({.file = "etdb-by-beta.png",
               .title = "ETD(λ, β) over the step size, per β (figure 6.8)",
               .xlabel = "step size (0.1 x 2^x / 8)",
               .ylabel = "asymptotic MSRE",
               .series = {{.csv = "etdb_beta.csv", .x = "alpha", .y = "asymptotic",
                           .label = "λ = 0, β =", .where = {"lambda=0"}, .split_by = "beta"},
                          {.csv = "etdb_beta.csv", .x = "alpha", .y = "asymptotic",
                           .label = "λ = 0.95, β =", .where = {"lambda=0.95"},
                           .split_by = "beta", .style = "dashed"}},
               .logx = true,
               .logy = true,
               .caption = "ETD(λ, β) at every β, λ = 0 solid and λ = 0.95 dashed "
                          "(etdb_beta.csv)."});
}

std::string setup_text(const ExperimentOptions& options, const SweepSpec& spec,
                       const std::string& sweep_file, const Analysis& a) {
  const dx::RunShape shape = dx::run_shape(options.quick);
  std::string t = fmt::format(
      "**The thesis** (Rafiee 2018, chapter 6; Rafiee, Ghiassian, White & Sutton 2019, section "
      "4). A Dynamixel AX-12 servo sweeps back and forth between 0 and 1.5 rad, 0.05 rad a step; "
      "the question is \"how soon does the motor reach the target angle\": target policy back and "
      "forth, γ = 0.9 except 0 within 0.05 of the target, cumulant 1 there (6.2). Features: the "
      "angle tile coded with 8 tilings of 4 tiles, once per direction of motion, 2 x 8 x 4 = 64 "
      "(6.3). Behaviour: the target's direction with probability 0.9, the opposite with 0.1, so "
      "ρ is 0 or 1.11. 30 runs of 20,000 steps, learned offline. Ten learners over α = 0.1 x 2^x "
      "/ 8, η = 2^x, λ (ζ) in {{0, 0.2, 0.4, 0.6, 0.8, 0.9, 0.95, 1}}, β. The measure: the MSRE "
      "over 40 evaluation samples, each taken after U(70, 140) behaviour steps, its return "
      "computed by following the target policy for 70 steps, collected before learning (6.4); "
      "the asymptotic MSRE is the mean over the last 0.25 % of each run, over 30 runs.\n\n"
      "**What we did.** The simulated servo (docs/robots/dynamixel.md, 0.3 s steps, the `sweep` "
      "action set: `continue` is the target policy, `reverse` the 10 %; servo 1 holds "
      "servo1_angle = 0), read through the shipped horde file "
      "`examples/experiments/thesis_dynamixel.toml` (the signals, the 64 features, the question "
      "and both policies; the target angle is 1.5 rad, which the papers do not name). Each run "
      "records {} behaviour steps for offline learning, and {} evaluation samples (U({}, {}) "
      "behaviour steps, then {} target steps) on a second simulated servo with its own seed, "
      "one after another, so the learning stream is an undisturbed behaviour run. The sweep "
      "`{}` ({} runs, {} settings, {} cells) replays each run with every setting and evaluates "
      "the MSRE every {} steps; a setting's asymptotic MSRE is its MSRE at the last evaluation "
      "point (the last 0.25 % of 20,000 steps is 50 steps, inside one evaluation interval), "
      "mean over runs. A setting that diverged in any run is never the best. The MSRE of w = 0 "
      "(predicting 0 everywhere) is {}.\n",
      shape.steps, shape.samples, shape.gap_min, shape.gap_max, shape.horizon, sweep_file,
      spec.runs, a.settings.size(), a.cells, shape.eval_every, fmt_msre(a.initial));
  if (options.quick)
    t += "\n**Quick mode**: 2 runs of 3,000 steps with 20 evaluation samples and a few settings "
         "per learner (examples/sweeps/thesis-dynamixel-quick.toml); the numbers are not the "
         "thesis' scale.\n";
  else
    t += "\n**Reduced grid.** The thesis' complete grid (examples/sweeps/"
         "thesis-dynamixel-full.toml, 9,968 settings, 299,040 cells) does not fit 15 minutes and "
         "the memory of a 2-core machine; the default sweep keeps the complete α, λ, ζ and β "
         "grids, and gives the gradient-TD learners η = 2^-12, 2^-10, ..., 2^2 at λ = 0, 0.6 "
         "and 0.95 and η in {2^-8, 2^-4, 2^0} at the other λ (see the sweep file).\n";
  return t;
}

constexpr std::string_view kSimplifications =
    "- The servo is a MuJoCo model of an AX-12 (docs/robots/dynamixel.md), not the thesis' robot: "
    "its angle moves 0.05 ± 0.02 rad a step with 0.003 rad of sensor noise, and it is perfectly "
    "repeatable apart from that noise.\n"
    "- The target angle is 1.5 rad (the papers do not say which angle).\n"
    "- Velocity is the sign of the servo's velocity reading, not of the difference of two angle "
    "readings (the same except in a step where the servo stands still at a limit).\n"
    "- tiles3 offsets the 8 tilings by up to 7/8 of a tile, so 4 tiles per tiling cover the "
    "angle's range [-0.1, 1.6] only if a tile is 0.55 rad wide (the thesis does not say how its "
    "tiles were laid out); with these 64 features some of tiling 0's top tiles are never "
    "reached (the arm reads at most 1.53 rad).\n"
    "- Each run has its own evaluation set, from a second simulated servo (the thesis collected "
    "its samples on the robot before learning).\n"
    "- The asymptotic MSRE is the MSRE at the last evaluation point: the thesis' last 0.25 % of "
    "20,000 steps is 50 steps.\n";

Status write_report(const ExperimentOptions& options, const SweepSpec& spec,
                    const std::string& sweep_file, const Analysis& a, ExperimentResult& r,
                    double wall) {
  Result<Report> made = Report::create(options.out_dir, "thesis-dynamixel: ten off-policy "
                                                        "learners on the Dynamixel prediction task");
  if (!made.ok()) return made.status();
  Report& report = made.value();
  report.text(setup_text(options, spec, sweep_file, a));
  report.heading("Findings: the thesis and ours");
  report.text(findings_text(a, r));
  report.text(fmt::format(
      "**Why the learners end so close.** In {:.0f} % of the runs the evaluation set holds a "
      "sample taken at the target angle itself: its return is the next arrival's, a cycle away "
      "(0.9^59 = 0.002), but its features (angle 1.49, moving up) are those of the state a step "
      "before, whose return is 1. No learner can fit both, and that one sample adds about "
      "0.5 / {} to the run's MSRE: TD(0)'s best setting ends at {} in those runs and {} in the "
      "others. This floor is the same for every learner, so it dominates the mean over runs and "
      "narrows the differences; the medians and the run-by-run counts above show them. The "
      "thesis' robot has the same ambiguity (its velocity feature is positive on arrival too).",
      100.0 * r.number("runs_with_sample_at_target"), dx::run_shape(options.quick).samples,
      fmt_msre(r.number("msre_final_td_lambda0_runs_with_target_sample")),
      fmt_msre(r.number("msre_final_td_lambda0_runs_without"))));
  report.heading("Best settings at λ = 0 and λ = 0.95");
  Table best = best_table(a);
  Table shown(best.columns());
  for (const auto& row : best.rows())
    if (std::get<double>(row[2]) == 0.0 || std::get<double>(row[2]) == 0.95) shown.add(row);
  report.table(shown, 40);
  report.text("`alpha` is the step size, 0.1 x 2^x / 8 tilings (the thesis' α is 8 x alpha); "
              "`eta` and `beta` where the learner has them (nan: it has none); every trace "
              "value is in best.csv.");
  report.heading("Figures");
  declare_plots(report, a);
  report.heading("Simplifications");
  report.text(kSimplifications);
  report.heading("Files and time");
  r.set("wall_seconds", wall);
  for (const auto& [name, table] :
       {std::pair<const char*, Table>{"best.csv", best}, {"curves.csv", curves_table(a)},
        {"step_size.csv", step_size_table(a)}, {"lambda.csv", lambda_table(a)},
        {"gtd_eta.csv", by_param_table(a, "gtd", "eta")},
        {"etdb_beta.csv", by_param_table(a, "etdb", "beta")}, {"numbers.csv", numbers_table(r)}})
    if (Status s = report.write_csv(name, table); !s.ok()) return s;
  report.text(fmt::format(
      "`sweep/` holds the sweep (results.csv: every cell's MSRE at every evaluation point; "
      "settings.csv; its own report). Here: best.csv, curves.csv, step_size.csv, lambda.csv, "
      "gtd_eta.csv, etdb_beta.csv, numbers.csv (every number of the findings). Wall time {:.0f} s "
      "({:.0f} s simulating the runs, {:.0f} s in the sweep) with {} threads. Reproduce: "
      "`horde experiment thesis-dynamixel{} --out DIR`.",
      wall, a.record_seconds, a.sweep_seconds, worker_threads(options),
      options.quick ? " --quick" : ""));
  return report.finish(options.plots);
}

}  // namespace

Result<ExperimentResult> run_thesis_dynamixel(const ExperimentOptions& options) {
  const auto t0 = std::chrono::steady_clock::now();
  if (options.out_dir.empty())
    return Status::InvalidArgument("thesis-dynamixel: the experiment needs an output directory");
  const std::string sweep_file =
      options.quick ? "thesis-dynamixel-quick.toml" : "thesis-dynamixel.toml";
  Result<SweepSpec> loaded = shipped_sweep(sweep_file);
  if (!loaded.ok()) return loaded.status();
  SweepSpec spec = std::move(loaded).value();
  spec.seed = options.seed;  // run r uses seed + r

  const auto since = [](std::chrono::steady_clock::time_point t) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
  };
  progress(options, kName,
           fmt::format("simulating {} runs of {} steps and their evaluation samples", spec.runs,
                       dx::run_shape(options.quick).steps));
  Recordings recordings;
  if (Status s = recordings.record(spec, options); !s.ok()) return s;
  const double record_seconds = since(t0);
  progress(options, kName,
           fmt::format("recorded in {:.0f} s; sweeping {} cells", record_seconds,
                       spec.cells().size()));
  const SweepTask task = recordings.task();
  Result<SweepResult> swept = run_sweep(spec, task,
                                        {.out_dir = options.out_dir + "/sweep",
                                         .threads = worker_threads(options),
                                         .quick = options.quick,
                                         .progress = options.progress,
                                         .plots = options.plots});
  if (!swept.ok()) return swept.status();

  Analysis a{.settings = swept.value().settings,
             .runs = spec.runs,
             .cells = swept.value().cells,
             .record_seconds = record_seconds,
             .sweep_seconds = swept.value().wall_seconds};
  a.best = choose_best(a.settings);
  progress(options, kName, "learning curves of the best settings at lambda 0 and 0.95");
  if (Status s = learning_curves(spec, options, recordings, &a); !s.ok()) return s;
  ExperimentResult r = numbers(a);
  if (Status s = write_report(options, spec, sweep_file, a, r, since(t0)); !s.ok()) return s;
  r.wall_seconds = since(t0);
  return r;
}

}  // namespace horde::experiments
