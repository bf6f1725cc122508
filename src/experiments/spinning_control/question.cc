// horde-spinning-control: the question (the file's, with normalised rewards
// and step sizes per active feature), the paper's behaviour and the plan.
#include <fmt/format.h>

#include <cmath>
#include <memory>
#include <utility>

#include "experiments/spinning_control/spinning_control.h"

namespace horde::experiments::spinning_control {

void biased_random_probabilities(int previous, double repeat, std::span<double> probs) {
  const double n = static_cast<double>(probs.size());
  const bool has_previous = previous >= 0 && static_cast<std::size_t>(previous) < probs.size();
  for (std::size_t a = 0; a < probs.size(); ++a) {
    probs[a] = has_previous ? (1.0 - repeat) / n : 1.0 / n;
    if (has_previous && a == static_cast<std::size_t>(previous)) probs[a] += repeat;
  }
}

double steps_to_reach(std::span<const double> steps, std::span<const double> scores,
                      double target) {
  for (std::size_t i = 0; i < scores.size(); ++i)
    if (scores[i] >= target) return steps[i];
  return std::nan("");
}

namespace {

// The paper's rewards were "the value of one of eight sensors approximately
// normalized to a 0 to 1 range" (section 5.2). These are the simulated
// sensors' physical ranges (docs/robots/critterbot.md); the demons learn from
// and are scored on (reading - lo) / (hi - lo).
struct Normalisation {
  std::string_view prefix;
  double lo, hi;
};
constexpr Normalisation kNormalisations[] = {
    {"ir", 0.0, 255.0},       // reading 0-255
    {"beacon", 0.0, 255.0},   // reading 0-255, flashing: its best average is ~0.5 of its peak
    {"mag_", -13.0, 13.0},    // the 13 uT horizontal field
    {"wheel", -10.0, 10.0},   // the commanded +-10 rad/s
    {"thermal", 22.0, 52.0},  // 22 degC ambient + at most 30 near the lamp
    {"light", 0.0, 1023.0},
};

const Normalisation* find_normalisation(std::string_view sensor) {
  for (const Normalisation& n : kNormalisations)
    if (sensor.substr(0, n.prefix.size()) == n.prefix) return &n;
  return nullptr;
}

}  // namespace

double normalise(std::string_view sensor, double reading) {
  const Normalisation* n = find_normalisation(sensor);
  return n ? (reading - n->lo) / (n->hi - n->lo) : reading;
}

Result<HordeSpec> spinning_question(HordeSpec spec) {
  for (DemonSpec& d : spec.demons) {
    if (d.cumulant.kind != Expression::Kind::kSignal)
      return Status::InvalidArgument(
          fmt::format("demon \"{}\": the cumulant must be a sensor", d.name));
    const std::string& sensor = spec.signals[d.cumulant.index].name;
    const Normalisation* n = find_normalisation(sensor);
    if (!n)
      return Status::InvalidArgument(
          fmt::format("demon \"{}\": no range known for \"{}\"", d.name, sensor));
    Expression r;
    r.kind = Expression::Kind::kFormula;
    r.text = fmt::format("({} - ({})) / {}", sensor, n->lo, n->hi - n->lo);
    r.signals = {d.cumulant.index};
    r.where = d.cumulant.where;
    d.cumulant = std::move(r);
    Result<FeatureSetLayout> layout = feature_set_layout(spec.feature_sets[d.feature_set]);
    if (!layout.ok()) return layout.status();
    const auto active =
        static_cast<double>(layout.value().stacked_max_active + layout.value().shared_max_active);
    d.learner.params.alpha /= active;
    d.learner.params.alpha_h /= active;
  }
  if (Status st = validate(spec); !st.ok()) return st;
  return spec;
}

Plan make_plan(bool quick) {
  Plan p;
  if (!quick) return p;
  p.offpolicy_steps = 10'000;
  p.offpolicy_every = 10'000;
  p.onpolicy_steps = 3'000;
  p.onpolicy_every = 1'500;
  p.onpolicy_demons = {5};  // the wheel velocity: the quickest to learn
  p.repetitions = 1;
  p.oracle_headings = 8;
  return p;
}

Result<Setup> make_setup(std::uint64_t seed) {
  Setup s;
  Result<HordeSpec> spec = shipped_horde("spinning_control.toml");
  if (!spec.ok()) return spec.status();
  s.spec = std::move(spec).value();
  s.robot = {.seed = seed,
             .time_step = s.spec.time_step,
             .action_set = "rotate",
             .settings = {{"start_x", fmt::format("{}", kStartX)},
                          {"start_y", fmt::format("{}", kStartY)}}};
  Result<std::unique_ptr<Robot>> robot = make_robot("critterbot", s.robot);
  if (!robot.ok()) return robot.status();
  const RobotInfo& info = robot.value()->info();
  if (robot.value()->action_set().actions != s.spec.actions)
    return Status::InvalidArgument(
        std::string(kName) + ": the horde file's actions are not the Critterbot's rotate set");
  auto sensor_index = [&](const std::string& name) {
    for (std::size_t i = 0; i < info.sensors.size(); ++i)
      if (info.sensors[i].name == name) return i;
    return kNone;
  };
  Result<SensorWiring> wiring = wire_sensors(kName, s.spec, info);
  if (!wiring.ok()) return wiring.status();
  static_cast<SensorWiring&>(s) = std::move(wiring).value();
  for (const DemonSpec& d : s.spec.demons) {
    if (d.kind != DemonSpec::Kind::kControl || d.cumulant.kind != Expression::Kind::kSignal ||
        s.signal_sensor[d.cumulant.index] == kNone || d.feature_set != s.spec.demons[0].feature_set)
      return Status::InvalidArgument(fmt::format(
          "{}: demon \"{}\" must be a control demon whose cumulant is a sensor, over the first "
          "demon's features",
          kName, d.name));
    s.cumulant_sensor.push_back(s.robot_sensor[s.signal_sensor[d.cumulant.index]]);
    s.cumulant_name.push_back(s.spec.signals[d.cumulant.index].name);
  }
  s.feature_set = s.spec.demons.at(0).feature_set;
  s.file_alpha = s.spec.demons[0].learner.params.alpha;
  s.file_alpha_h = s.spec.demons[0].learner.params.alpha_h;
  Result<HordeSpec> question = spinning_question(std::move(s.spec));
  if (!question.ok()) return question.status();
  s.spec = std::move(question).value();
  if (Status st = check_features_read_sensors(kName, s.spec, s, s.feature_set); !st.ok()) return st;
  s.mag_x = sensor_index("mag_x");
  s.mag_y = sensor_index("mag_y");
  return s;
}

}  // namespace horde::experiments::spinning_control
