// thesis-dynamixel: one run of the servo under the behaviour policy,
// recorded for offline learning, and its evaluation set (thesis 6.4).
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <utility>

#include "experiments/common.h"
#include "experiments/dynamixel/dynamixel.h"
#include "experiments/robot_question.h"
#include "horde/features/feature_set.h"
#include "horde/questions/horde_spec.h"
#include "horde/robots/robot.h"
#include "horde/util/random.h"

namespace horde::experiments::dynamixel {
namespace {

// Independent streams (servos, behaviour draws) of one run's seed.
std::uint64_t mix_seed(std::uint64_t seed, std::uint64_t stream) {
  return splitmix64(seed + kGoldenGamma * (stream + 1));
}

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
      return Status::InvalidArgument(
          fmt::format("{}: the behaviour never takes \"{}\", which the target policy takes",
                      kHordeFile, q.spec.actions[a]));
  // The robot's action set whose actions the horde file names.
  Result<std::unique_ptr<Robot>> probe = make_robot("dynamixel");
  if (!probe.ok()) return probe.status();
  for (const ActionSet& set : probe.value()->info().action_sets) {
    Result<std::vector<std::size_t>> map = robot_actions(kHordeFile, q.spec, set);
    if (!map.ok()) continue;
    q.robot_action = std::move(map).value();
    q.action_set = set.name;
    return q;
  }
  return Status::InvalidArgument(
      fmt::format("{}: no action set of the dynamixel has the actions of [actions]", kHordeFile));
}

// Reads a servo's state through the horde file's question: x(S), C and gamma(S).
class Reader {
 public:
  Reader(const Robot& robot, RobotQuestion& question, FeatureSet& features)
      : question_(question),
        features_(features),
        readings_(robot.info().sensors.size()),
        x_(features.make_vector()) {}

  Status read(const Robot& robot) {
    robot.observe(readings_);
    if (Status s = question_.observe(readings_); !s.ok()) return s;
    features_.compute(question_.signals(), &x_);
    if (x_.size() != features_.max_active())
      return Status::InvalidArgument(fmt::format("{}: a state gave {} of {} features", kHordeFile,
                                                 x_.size(), features_.max_active()));
    return Status::Ok();
  }
  std::span<const FeatureIndex> x() const { return x_.indices(); }
  double cumulant() const { return question_.cumulant(); }
  double gamma() const { return question_.gamma(); }

 private:
  RobotQuestion& question_;
  FeatureSet& features_;  // one IHT for the samples and the stream
  std::vector<double> readings_;
  SparseVector x_;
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
Status collect_samples(const Question& q, const RunShape& shape, Robot& servo, Random& draws,
                       Reader& reader, RunData* data) {
  for (std::size_t i = 0; i < shape.samples; ++i) {
    const std::uint64_t gap = draws.integer(shape.gap_min, shape.gap_max);
    for (std::uint64_t k = 0; k < gap; ++k) servo.step(q.robot_action[draws.pick(q.mu)]);
    if (Status s = reader.read(servo); !s.ok()) return s;
    EvalSample e;
    e.x.assign(reader.x().begin(), reader.x().end());
    e.at_target = reader.cumulant() == 1.0;
    for (std::size_t k = 0; k < shape.horizon; ++k) {
      servo.step(q.robot_action[draws.pick(q.pi)]);
      if (Status s = reader.read(servo); !s.ok()) return s;
      e.cumulants.push_back(reader.cumulant());
      e.gammas.push_back(reader.gamma());
    }
    e.ret = truncated_return(e.cumulants, e.gammas);
    data->samples.push_back(std::move(e));
  }
  return Status::Ok();
}

// The learning stream: `steps` transitions of the behaviour policy.
Status record_stream(const Question& q, const RunShape& shape, Robot& servo, Random& draws,
                     Reader& reader, RunData* data) {
  auto keep_state = [&] {
    data->x.insert(data->x.end(), reader.x().begin(), reader.x().end());
    data->gamma.push_back(reader.gamma());
  };
  if (Status s = reader.read(servo); !s.ok()) return s;
  keep_state();
  for (std::size_t t = 0; t < shape.steps; ++t) {
    const std::size_t a = draws.pick(q.mu);
    data->action.push_back(static_cast<std::uint8_t>(a));
    data->pi.push_back(q.pi[a]);
    data->mu.push_back(q.mu[a]);
    data->rho.push_back(q.pi[a] / q.mu[a]);
    servo.step(q.robot_action[a]);
    if (Status s = reader.read(servo); !s.ok()) return s;
    data->cumulant.push_back(reader.cumulant());
    keep_state();
  }
  return Status::Ok();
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
  Result<std::unique_ptr<RobotQuestion>> asked =
      RobotQuestion::create(kHordeFile, spec, question.demon, sampler.value()->info());
  if (!asked.ok()) return asked.status();
  Reader reader(*sampler.value(), *asked.value(), features.value());

  auto data = std::make_shared<RunData>();
  data->n_features = features.value().size();
  data->n_active = features.value().max_active();
  data->steps = shape.steps;
  data->eval_every = shape.eval_every;
  data->sweep_eval_every = shape.sweep_eval_every;
  std::tie(data->psi0, data->psi_max) = abtd_psi(question.pi, question.mu);
  Random sample_draws(mix_seed(seed, 2));
  if (Status s =
          collect_samples(question, shape, *sampler.value(), sample_draws, reader, data.get());
      !s.ok())
    return s;
  Random behaviour_draws(mix_seed(seed, 3));
  if (Status s =
          record_stream(question, shape, *learner.value(), behaviour_draws, reader, data.get());
      !s.ok())
    return s;
  return std::shared_ptr<const RunData>(std::move(data));
}

}  // namespace horde::experiments::dynamixel
