// The Dynamixel robot (Rafiee's thesis, section 4.1 and chapter 6; Rafiee et
// al. 2019, section 4): two AX-12 servos, servo 0 sweeping its arm back and
// forth between 0 and 1.5 rad in steps of 0.05 rad, servo 1 at the arm's end
// holding its angle and carrying a weight. The model is
// src/robots/models/dynamixel.xml; docs/robots/dynamixel.md documents the
// sensors, the actions and what is simplified.
#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cassert>
#include <charconv>
#include <cmath>
#include <memory>
#include <string>
#include <system_error>

#include "robots/factories.h"
#include "robots/mujoco_world.h"

namespace horde {
namespace {

// The task of thesis section 6.1: limits 0 and 1.5 rad, 0.05 rad per step.
constexpr double kStepAngle = 0.05;
constexpr int kTopGoal = 30;  // 1.5 rad / 0.05 rad: goals are kept as whole steps
// 20,000 steps took about 100 minutes (thesis 6.3): 0.3 s per step.
constexpr double kTimeStep = 0.3;

// AX-12 figures (its manual): stall torque 1.5 N m at 12 V, 1024 position
// counts over 300 degrees, speed in counts of 0.111 rpm, load in 1/1023 of
// the maximum torque, temperature in whole degrees, voltage in 0.1 V.
constexpr double kMaxTorque = 1.5;
constexpr double kAngleCount = 300.0 / 1023.0 * M_PI / 180.0;  // rad
constexpr double kSpeedCount = 0.111 * 2.0 * M_PI / 60.0;      // rad/s
constexpr double kLoadCount = 1.0 / 1023.0;
constexpr double kVoltCount = 0.1;

// First-order heating: each servo's temperature relaxes towards
// ambient + idle rise + kHeatPerLoad * |load| with time constant kHeatTau.
// The motor's current is roughly proportional to its torque; its copper loss
// would go with the square, but the AX-12's own electronics and the gearbox
// add heat that goes with the work, and a linear rise gives a few degrees at
// the loads this arm puts on it, as such servos show. A simplification.
constexpr double kAmbient = 25.0;      // degC
constexpr double kIdleRise = 5.0;      // degC above ambient with no load
constexpr double kHeatPerLoad = 50.0;  // degC at full load
constexpr double kHeatTau = 300.0;     // s

// The supply (12 V) through its cable and connector: both servos share it,
// so the voltage each reads sags with their summed current; each draws
// about 50 mA idle and 0.9 A at stall.
constexpr double kSupply = 12.0;     // V
constexpr double kSupplyOhms = 0.5;  // ohm
constexpr double kIdleAmps = 0.05;   // A per servo
constexpr double kStallAmps = 0.9;   // A per servo at full load

// Reading noise, standard deviations at noise = 1 (then quantised as the
// AX-12 reports).
constexpr double kAngleNoise = 0.003;  // rad
constexpr double kSpeedNoise = 0.01;   // rad/s
constexpr double kLoadNoise = 0.01;    // fraction of max torque
constexpr double kTempNoise = 0.3;     // degC
constexpr double kVoltNoise = 0.03;    // V

constexpr double kServo1Limit = 1.5;  // the servo1_angle setting's range, rad

// The per-servo readings, in the order info() lists them.
enum Channel { kAngle, kVelocity, kLoad, kTemperature, kVoltage, kChannels };
constexpr int kServos = 2;

RobotInfo dynamixel_info() {
  RobotInfo info;
  info.name = "dynamixel";
  info.description =
      "two AX-12 servos; servo 0 sweeps its arm between 0 and 1.5 rad, 0.05 rad per step "
      "(Rafiee thesis 6.1)";
  const double angle_max[kServos] = {2.0, 2.0};
  const double angle_min[kServos] = {-0.5, -2.0};
  const char* where[kServos] = {"servo 0 (the sweeping shoulder, on the stand)",
                                "servo 1 (at the arm's end, holding, carries the weight)"};
  for (int i = 0; i < kServos; ++i) {
    const std::string s = fmt::format("servo{}", i);
    info.sensors.push_back({s + "_angle", "rad", angle_min[i], angle_max[i], kAngleNoise,
                            fmt::format("{}: joint angle, 0 = arm horizontal; AX-12 counts "
                                        "of 0.29 degrees",
                                        where[i])});
    info.sensors.push_back({s + "_velocity", "rad/s", -12.0, 12.0, kSpeedNoise,
                            fmt::format("{}: angular velocity at the end of the step", where[i])});
    info.sensors.push_back(
        {s + "_load", "fraction of max torque", -1.0, 1.0, kLoadNoise,
         fmt::format("{}: motor torque / 1.5 N m, + pushes towards larger angles", where[i])});
    info.sensors.push_back({s + "_temperature", "degC", 0.0, 100.0, kTempNoise,
                            fmt::format("{}: case temperature, first-order heating with "
                                        "|load|, whole degrees",
                                        where[i])});
    info.sensors.push_back(
        {s + "_voltage", "V", 0.0, 25.5, kVoltNoise,
         fmt::format("{}: supply voltage, sags with both servos' current, 0.1 V", where[i])});
  }
  info.action_sets.push_back(
      {"sweep",
       {"continue", "reverse"},
       "servo 0 moves 0.05 rad on in the direction it last moved, turning back at 0 and 1.5 rad "
       "(the thesis's target policy), or 0.05 rad the other way (the behaviour's 10%)"});
  info.action_sets.push_back({"move",
                              {"decrease", "increase"},
                              "servo 0 moves 0.05 rad down or up, stopping at 0 and 1.5 rad"});
  info.time_steps = {kTimeStep};
  info.settings.push_back({"servo1_angle",
                           {},
                           "0",
                           "the angle servo 1 holds, rad in [-1.5, 1.5] (0: the arm straight)"});
  return info;
}

double quantise(double x, double count) { return std::round(x / count) * count; }

class Dynamixel final : public Robot {
 public:
  static Result<std::unique_ptr<Robot>> make(const RobotOptions& options) {
    Result<std::unique_ptr<MujocoWorld>> world = MujocoWorld::load("dynamixel.xml");
    if (!world.ok()) return world.status();
    std::unique_ptr<Dynamixel> robot(new Dynamixel(std::move(world).value()));
    Status s = robot->bind();
    if (s.ok()) s = robot->configure(options);
    if (s.ok()) s = robot->apply_settings(options);
    if (!s.ok()) return s;
    robot->reset(options.seed);
    return std::unique_ptr<Robot>(std::move(robot));
  }

  void reset(std::uint64_t seed) override {
    noise_.reseed(seed);
    sweep_ = action_set().name == "sweep";
    goal_ = 0;
    dir_ = 1;
    temperature_ = {kAmbient + kIdleRise, kAmbient + kIdleRise};
    place();
    time_ = 0.0;
    read();
  }

  void observe(std::span<double> sensors) const override {
    assert(sensors.size() == readings_.size());
    std::copy(readings_.begin(), readings_.end(), sensors.begin());
  }

  void step(std::size_t action) override {
    assert(action < n_actions());
    // Both sets move servo 0's goal one step; "sweep" says which way
    // relative to the way it last moved, "move" absolutely.
    int move;
    if (sweep_) {
      move = action == 0 ? dir_ : -dir_;
    } else {
      move = action == 0 ? -1 : 1;
    }
    const int next = std::clamp(goal_ + move, 0, kTopGoal);
    if (next != goal_) dir_ = next > goal_ ? 1 : -1;
    // At a limit the sweep turns back: the thesis's target policy.
    if (next == kTopGoal) dir_ = -1;
    if (next == 0) dir_ = 1;
    const double from = goal_ * kStepAngle;
    goal_ = next;
    hold(from, goal_ * kStepAngle, time_step(), true);
    time_ += time_step();
    read();
  }

  Status set(std::string_view name, std::string_view value) override {
    if (name != "servo1_angle") return Robot::set(name, value);
    Result<double> v = number_setting(name, value);
    if (!v.ok()) return v.status();
    if (std::abs(v.value()) > kServo1Limit)
      return Status::InvalidArgument(fmt::format(
          "dynamixel: servo1_angle must be in [-{1}, {1}] rad, got {0}", v.value(), kServo1Limit));
    servo1_goal_ = v.value();
    return Status::Ok();
  }

  std::vector<std::pair<std::string, std::uint64_t>> counters() const override {
    return {{"physics_resets", physics_resets_}};
  }

  void picture(int width, int height, std::vector<std::uint8_t>& rgb) const override {
    rgb.assign(3 * static_cast<std::size_t>(width) * height, 0);
    Result<RayCamera> cam = model_camera(*world_, "overview");
    if (!cam.ok()) return;
    raycast_image(*world_, cam.value(), width, height, true, rgb);
  }

 private:
  explicit Dynamixel(std::unique_ptr<MujocoWorld> world)
      : Robot(dynamixel_info()), world_(std::move(world)) {}

  // Everything step() reads besides the model: the sweep's goal and
  // direction, servo 1's setting, the temperatures and the counter.
  struct State final : RobotState {
    MujocoState mujoco;
    Noise noise;
    bool sweep;
    int goal, dir;
    double servo1_goal;
    std::array<double, kServos> temperature;
    std::array<double, kServos * kChannels> readings;
    std::uint64_t physics_resets;
  };

  std::shared_ptr<const RobotState> save() const override {
    auto s = std::make_shared<State>();
    s->mujoco = world_->save();
    s->noise = noise_;
    s->sweep = sweep_, s->goal = goal_, s->dir = dir_;
    s->servo1_goal = servo1_goal_;
    s->temperature = temperature_;
    s->readings = readings_;
    s->physics_resets = physics_resets_;
    return s;
  }

  void load(const RobotState& state) override {
    assert(dynamic_cast<const State*>(&state) != nullptr);
    const auto& s = static_cast<const State&>(state);
    world_->load(s.mujoco);
    noise_ = s.noise;
    sweep_ = s.sweep, goal_ = s.goal, dir_ = s.dir;
    servo1_goal_ = s.servo1_goal;
    temperature_ = s.temperature;
    readings_ = s.readings;
    physics_resets_ = s.physics_resets;
  }

  Status bind() {
    const char* joints[kServos] = {"servo0", "servo1"};
    for (int i = 0; i < kServos; ++i) {
      Result<int> j = world_->id(mjOBJ_JOINT, joints[i]);
      if (!j.ok()) return j.status();
      Result<int> a = world_->id(mjOBJ_ACTUATOR, joints[i]);
      if (!a.ok()) return a.status();
      qpos_[i] = world_->m()->jnt_qposadr[j.value()];
      qvel_[i] = world_->m()->jnt_dofadr[j.value()];
      act_[i] = a.value();
    }
    return Status::Ok();
  }

  // Puts both servos at rest at their goals and lets gravity settle the arm.
  void place() {
    world_->reset();
    mjData* d = world_->d();
    d->qpos[qpos_[0]] = goal_ * kStepAngle;
    d->qpos[qpos_[1]] = servo1_goal_;
    mj_forward(world_->m(), d);
    hold(goal_ * kStepAngle, goal_ * kStepAngle, 1.0, false);
  }

  // Runs `seconds` of physics with servo 0's goal position moving at a
  // constant speed from `from` to `to` (the AX-12's moving-speed register
  // set so that one step's move fills the step) and servo 1 holding.
  // `heat` integrates the temperatures over the interval.
  void hold(double from, double to, double seconds, bool heat) {
    const mjModel* m = world_->m();
    mjData* d = world_->d();
    const int n = world_->steps_in(seconds);
    std::array<double, kServos> mean_load = {0.0, 0.0};
    for (int i = 1; i <= n; ++i) {
      d->ctrl[act_[0]] = from + (to - from) * i / n;
      d->ctrl[act_[1]] = servo1_goal_;
      mj_step(m, d);
      for (int s = 0; s < kServos; ++s) mean_load[s] += std::abs(d->actuator_force[act_[s]]);
    }
    if (!healthy()) {
      // The physics went bad (it should not with these gains): start the
      // arm again at its goals and count it.
      ++physics_resets_;
      world_->reset();
      d->qpos[qpos_[0]] = to;
      d->qpos[qpos_[1]] = servo1_goal_;
      d->ctrl[act_[0]] = to;
      d->ctrl[act_[1]] = servo1_goal_;
      mj_forward(m, d);
      return;
    }
    if (!heat) return;
    const double decay = std::exp(-seconds / kHeatTau);
    for (int s = 0; s < kServos; ++s) {
      const double load = mean_load[s] / n / kMaxTorque;
      const double target = kAmbient + kIdleRise + kHeatPerLoad * load;
      temperature_[s] = target + (temperature_[s] - target) * decay;
    }
  }

  bool healthy() const {
    const mjModel* m = world_->m();
    const mjData* d = world_->d();
    for (int i = 0; i < m->nq; ++i)
      if (!std::isfinite(d->qpos[i])) return false;
    for (int i = 0; i < m->nv; ++i)
      if (!std::isfinite(d->qvel[i]) || std::abs(d->qvel[i]) > 1e3) return false;
    return d->warning[mjWARN_BADQACC].number == 0;
  }

  // Draws this state's noise and stores the readings.
  void read() {
    const mjData* d = world_->d();
    const double k = noise_scale();
    const std::span<const SensorInfo> info = this->info().sensors;
    double loads[kServos];
    for (int s = 0; s < kServos; ++s) loads[s] = d->actuator_force[act_[s]] / kMaxTorque;
    double amps = 0.0;
    for (int s = 0; s < kServos; ++s) amps += kIdleAmps + kStallAmps * std::abs(loads[s]);
    const double volts = kSupply - kSupplyOhms * amps;
    for (int s = 0; s < kServos; ++s) {
      double* r = &readings_[static_cast<std::size_t>(s) * kChannels];
      r[kAngle] = quantise(d->qpos[qpos_[s]] + noise_.normal(k * kAngleNoise), kAngleCount);
      r[kVelocity] = quantise(d->qvel[qvel_[s]] + noise_.normal(k * kSpeedNoise), kSpeedCount);
      r[kLoad] = quantise(loads[s] + noise_.normal(k * kLoadNoise), kLoadCount);
      r[kTemperature] = std::round(temperature_[s] + noise_.normal(k * kTempNoise));
      r[kVoltage] = quantise(volts + noise_.normal(k * kVoltNoise), kVoltCount);
      for (int c = 0; c < kChannels; ++c) {
        const SensorInfo& si = info[static_cast<std::size_t>(s) * kChannels + c];
        r[c] = std::clamp(r[c], si.min, si.max);
      }
    }
  }

  std::unique_ptr<MujocoWorld> world_;
  Noise noise_;
  int qpos_[kServos] = {0, 0};
  int qvel_[kServos] = {0, 0};
  int act_[kServos] = {0, 0};
  bool sweep_ = true;  // the action set is "sweep" (else "move")
  int goal_ = 0;       // servo 0's goal, in steps of 0.05 rad: 0 .. kTopGoal
  int dir_ = 1;        // the way servo 0 last moved (+1 up), pointing inwards at a limit
  double servo1_goal_ = 0.0;
  std::array<double, kServos> temperature_ = {0.0, 0.0};  // degC, the true ones
  std::array<double, kServos* kChannels> readings_ = {};
  std::uint64_t physics_resets_ = 0;
};

}  // namespace

Result<std::unique_ptr<Robot>> make_dynamixel(const RobotOptions& options) {
  return Dynamixel::make(options);
}

}  // namespace horde
