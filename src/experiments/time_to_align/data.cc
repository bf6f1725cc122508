// thesis-time-to-align: the question on the robot and the recorded batches.
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <utility>

#include "experiments/common.h"
#include "experiments/time_to_align/time_to_align.h"
#include "horde/questions/question_frame.h"

namespace horde::experiments::time_to_align {

// ---- Seeds, the behaviour and the return ------------------------------------

// splitmix64 over seed x the golden gamma: decorrelates the seeds of batches,
// tests and baselines.
std::uint64_t mix_seed(std::uint64_t seed, std::uint64_t stream) {
  return splitmix64(seed * kGoldenGamma + stream + 0x632BE59BD9B4E019ULL);
}

double behaviour_probability(int previous, std::size_t action, std::size_t n_actions) {
  if (previous < 0) return 1.0 / static_cast<double>(n_actions);
  if (static_cast<std::size_t>(previous) == action) return kRepeat;
  return (1.0 - kRepeat) / static_cast<double>(n_actions - 1);
}

std::size_t behaviour_action(int previous, std::span<double> probs, Random& rng) {
  for (std::size_t a = 0; a < probs.size(); ++a)
    probs[a] = behaviour_probability(previous, a, probs.size());
  return rng.pick(probs);
}

double trajectory_return(std::span<const double> cumulants, std::span<const double> gammas) {
  ForwardReturn r;
  for (std::size_t k = 0; k < cumulants.size() && k < gammas.size() && r.open(); ++k)
    r.add(cumulants[k], 0.0, gammas[k]);
  return r.g;
}

std::vector<double> test_start_headings() { return {kStartHeadings.begin(), kStartHeadings.end()}; }

// ---- The question, evaluated on the robot's readings -------------------------

const Result<HordeSpec>& align_spec() {
  static const Result<HordeSpec> spec = shipped_horde(kHordeFile);
  return spec;
}

Result<std::unique_ptr<AlignQuestion>> AlignQuestion::create(const HordeSpec& spec,
                                                             const RobotInfo* robot,
                                                             const FeatureSet* features) {
  const std::size_t d = spec.find_demon(kDemon);
  if (d == kNone || spec.demons[d].kind != DemonSpec::Kind::kControl)
    return Status::InvalidArgument(
        fmt::format("{}: no [[control]] demon \"{}\"", spec.file, kDemon));
  std::unique_ptr<AlignQuestion> q(new AlignQuestion());
  q->n_signals_ = spec.signals.size();
  const FeatureSetSpec& fs = spec.feature_sets[spec.demons[d].feature_set];
  if (features != nullptr) {
    q->features_.emplace(*features);
  } else {
    Result<FeatureSet> set = FeatureSet::create(fs.config);
    if (!set.ok()) return set.status();
    q->features_.emplace(std::move(set).value());
  }
  q->x_ = q->features_->make_vector();
  Result<StateActionFeatures> phi =
      StateActionFeatures::create(*q->features_, fs.shared, spec.actions.size());
  if (!phi.ok()) return phi.status();
  q->phi_.emplace(std::move(phi).value());
  if (robot != nullptr) {
    Result<std::unique_ptr<RobotQuestion>> question = RobotQuestion::create(kName, spec, d, *robot);
    if (!question.ok()) return question.status();
    q->question_ = std::move(question).value();
    Result<std::vector<std::size_t>> actions =
        robot_actions(kName, spec, robot->action_sets.front());
    if (!actions.ok()) return actions.status();
    q->robot_action_ = std::move(actions).value();
  }
  return q;
}

Status AlignQuestion::observe(std::span<const double> readings) {
  if (Status s = question_->observe(readings); !s.ok()) return s;
  compute_at(question_->signals());
  return Status::Ok();
}

void AlignQuestion::compute_at(std::span<const double> signals) {
  features_->compute(signals, &x_);
  phi_->stack(x_.view());
}

// ---- The recording --------------------------------------------------------------

void PhiTable::add(std::span<const SparseView> phi) {
  for (const SparseView& v : phi) {
    if (!v.binary() && values_.empty()) values_.assign(indices_.size(), 1.0);
    for (std::size_t k = 0; k < v.size(); ++k) {
      indices_.push_back(v.indices[k]);
      if (!values_.empty()) values_.push_back(v.value(k));
    }
    begin_.push_back(indices_.size());
  }
}

void PhiTable::views(std::size_t t, std::span<SparseView> out) const {
  for (std::size_t a = 0; a < n_actions_; ++a) {
    const std::size_t b = begin_[t * n_actions_ + a], e = begin_[t * n_actions_ + a + 1];
    out[a].indices = std::span<const FeatureIndex>(indices_).subspan(b, e - b);
    out[a].values = values_.empty() ? std::span<const double>{}
                                    : std::span<const double>(values_).subspan(b, e - b);
  }
}

RobotOptions kobuki_options(std::uint64_t seed) {
  // The pen's centre, 1.355 m from the station: facing it (heading 0) the
  // front receiver is inside its centre region (docs/robots/kobuki.md).
  return {.seed = seed,
          .time_step = 0.1,
          .action_set = "drive",
          .settings = {{"camera", "off"}, {"start_x", "0"}, {"start_y", "0"}}};
}

Status start_at(Robot& robot, double heading, std::uint64_t seed, AlignQuestion& q,
                std::vector<double>& readings) {
  if (Status s = robot.set("start_heading", fmt::format("{:.6f}", heading)); !s.ok()) return s;
  robot.reset(seed);
  robot.observe(readings);
  return q.observe(readings);
}

Status step(Robot& robot, std::size_t a, AlignQuestion& q, std::vector<double>& readings) {
  robot.step(q.robot_action(a));
  robot.observe(readings);
  return q.observe(readings);
}

namespace {

Status record_batch(Robot& robot, AlignQuestion& q, std::uint64_t seed, bool aligned, Batch* out) {
  Random rng(mix_seed(seed, 1));
  const double jitter = aligned ? kAlignedJitter : kOppositeJitter;
  out->aligned_start = aligned;
  out->start_heading = (aligned ? 0.0 : 180.0) + jitter * (2.0 * rng.uniform() - 1.0);
  std::vector<double> readings(robot.info().sensors.size());
  if (Status s = start_at(robot, out->start_heading, seed, q, readings); !s.ok()) return s;
  auto record_state = [&] {
    out->phi.add(q.phi());
    out->cumulant.push_back(q.cumulant());
    out->gamma.push_back(q.gamma());
    out->terminal.push_back(q.terminal());
    out->lambda.push_back(q.lambda());
    if (q.gamma() == 0.0) ++out->aligned_states;
  };
  record_state();
  std::vector<double> probs(q.n_actions());
  int previous = -1;
  for (std::size_t t = 0; t < kBatchSteps; ++t) {
    const std::size_t a = behaviour_action(previous, probs, rng);
    out->action.push_back(a);
    out->b.push_back(behaviour_probability(previous, a, q.n_actions()));
    previous = static_cast<int>(a);
    if (Status s = step(robot, a, q, readings); !s.ok()) return s;
    record_state();
  }
  return Status::Ok();
}

}  // namespace

Result<std::shared_ptr<const SweepRunData>> prepare(std::uint64_t seed, bool quick) {
  const Result<HordeSpec>& spec = align_spec();
  if (!spec.ok()) return spec.status();
  auto robot = make_robot("kobuki", kobuki_options(seed));
  if (!robot.ok()) return robot.status();
  auto q = AlignQuestion::create(spec.value(), &robot.value()->info(), nullptr);
  if (!q.ok()) return q.status();
  auto data = std::make_shared<RunData>();
  data->seed = seed;
  const std::size_t n = quick ? kQuickBatches : kBatchesPerRun;
  for (std::size_t k = 0; k < n; ++k) {
    Batch batch(q.value()->n_actions());
    const bool aligned = (k + seed) % 2 == 0;
    if (Status s =
            record_batch(*robot.value(), *q.value(), mix_seed(seed, 100 + k), aligned, &batch);
        !s.ok())
      return s;
    for (double b : batch.b) data->min_b = std::min(data->min_b, b);
    data->batches.push_back(std::move(batch));
  }
  data->features.emplace(q.value()->features());
  return std::shared_ptr<const SweepRunData>(std::move(data));
}

// ---- Pieces the unit tests check ---------------------------------------------

Result<double> orientation_of_heading(double heading) {
  const Result<HordeSpec>& spec = align_spec();
  if (!spec.ok()) return spec.status();
  const HordeSpec& s = spec.value();
  const std::size_t o = s.find_signal("orientation");
  if (o == kNone) return Status::NotFound("no orientation signal");
  std::vector<double> demons(s.demons.size(), kNaN);
  Result<std::unique_ptr<SignalFrame>> frame = SignalFrame::create(s, demons);
  if (!frame.ok()) return frame.status();
  // Every other sensor reads 0.
  const std::vector<std::string>& sensors = frame.value()->sensors();
  std::vector<double> observation(sensors.size(), 0.0);
  const auto h = std::find(sensors.begin(), sensors.end(), "heading");
  if (h == sensors.end()) return Status::NotFound("no heading sensor");
  observation[static_cast<std::size_t>(h - sensors.begin())] = heading;
  SignalCounters counters;
  if (!frame.value()->compute(observation, &counters))
    return Status::InvalidArgument("the orientation is not finite");
  return frame.value()->values()[o];
}

Result<std::pair<std::vector<std::vector<FeatureIndex>>, std::size_t>> phi_of_orientation(
    std::span<const double> orientations) {
  const Result<HordeSpec>& spec = align_spec();
  if (!spec.ok()) return spec.status();
  auto q = AlignQuestion::create(spec.value(), nullptr, nullptr);
  if (!q.ok()) return q.status();
  const std::size_t o = spec.value().find_signal("orientation");
  std::vector<double> signals(q.value()->n_signals(), 0.0);
  std::vector<std::vector<FeatureIndex>> out;
  for (double v : orientations) {
    signals[o] = v;
    q.value()->compute_at(signals);
    for (const SparseView& p : q.value()->phi())
      out.emplace_back(p.indices.begin(), p.indices.end());
  }
  return std::make_pair(std::move(out), q.value()->n_features());
}

}  // namespace horde::experiments::time_to_align
