#include "robots/critterbot.h"

#include <fmt/format.h>

#include <algorithm>
#include <cassert>
#include <charconv>
#include <cmath>
#include <memory>

#include "robots/factories.h"

namespace horde {
namespace {

// ---- The drive: one DC motor per omni-wheel, referred to the wheel ---------
// Numbers of a small 12 V gear motor; chosen so that a +10 rad/s command
// reaches speed in about 0.1 s and stalls at 1.5 A against a wall.
constexpr double kKt = 0.3;             // N m / A, torque constant through the gearbox
constexpr double kKe = 0.3;             // V s / rad, back-EMF constant
constexpr double kRm = 4.0;             // ohm, winding resistance
constexpr double kKp = 0.3;             // V per rad/s, the speed controller's gain
constexpr double kVmax = 12.0;          // V, the battery
constexpr double kJw = 2e-4;            // kg m^2, wheel + gearbox inertia (also the MJCF armature)
constexpr double kGearCoulomb = 0.002;  // N m, gearbox friction ...
constexpr double kGearViscous = 1e-4;   // N m s / rad, ... and its viscous part
constexpr double kGearEps = 0.2;        // rad/s: Coulomb friction is linear below this
// The floor's rolling resistance at each wheel, along its rolling direction:
// a Coulomb part (a rolling coefficient times the wheel's load m g / 3) and
// a viscous part. Carpet grabs, wood lets the robot glide.
struct FloorDrag {
  double coulomb;  // N
  double viscous;  // N s / m
};
constexpr double kWheelLoad = 4.0 * 9.81 / 3.0;          // N: the MJCF's 4 kg on three wheels
constexpr FloorDrag kCarpet = {0.06 * kWheelLoad, 3.0};  // 0.78 N
constexpr FloorDrag kWood = {0.01 * kWheelLoad, 0.3};    // 0.13 N
constexpr double kFloorEps = 0.02;                       // m/s, as kGearEps
// The motor's first-order thermal model: C dT/dt = I^2 R - (T - T_amb) / R_th.
constexpr double kAmbient = 22.0;  // degC
constexpr double kHeatCap = 50.0;  // J / K
constexpr double kThermalR = 4.0;  // K / W: 200 s time constant, +36 K at stall

// ---- Sensors -----------------------------------------------------------------
// IR proximity: 255 exp(-(d / 0.35 m)^2) of the distance d from the sensor
// to what its ray hits; the ray starts kIrInset inside the shell so that a
// sensor pressed against a wall still starts outside it.
constexpr double kIrScale = 0.35;
constexpr double kIrInset = 0.06;
// Light: ambient + kLampPower cos(angle) / d^2 in sensor units, saturating
// at 1023 within about 0.35 m of the lamp.
constexpr double kLightAmbient = 40.0;
constexpr double kLampPower = 120.0;
// Thermal: T_amb + 30 K cos^4(angle) r0^2 / (r0^2 + d^2): a narrow, warm spot.
constexpr double kThermalRise = 30.0;
constexpr double kThermalR0 = 0.3;
// The charging station's beacon: on for kBeaconOn s of every kBeaconPeriod s
// from reset; the receiver sees it within +-30 degrees of its axis, full
// strength within 0.5 m.
constexpr double kBeaconPeriod = 2.0;
constexpr double kBeaconOn = 1.0;
constexpr double kBeaconFovCos = 0.8660254037844387;  // cos 30 degrees
constexpr double kBeaconNear = 0.5;
constexpr double kPenEscape = 1.6;    // m: beyond this the chassis went through a wall
constexpr double kStartLimit = 0.85;  // m: |start_x|, |start_y|

constexpr double kFull = 10.0;  // rad/s: the papers' "+10" command
constexpr double kDeg = M_PI / 180.0;

// The readings, in RobotInfo order.
enum Index : int {
  kIr0 = 0,
  kLight0 = 10,
  kMagX = 14,
  kRotVel = 17,
  kAccelX = 18,
  kWheelVel0 = 21,
  kCurrent0 = 24,
  kTemp0 = 27,
  kThermal = 30,
  kBeacon = 31,
  kBump = 32,
  kSensors = 33
};

RobotInfo make_info() {
  RobotInfo info;
  info.name = "critterbot";
  info.description =
      "Critterbot (Horde, section 5): three omni-wheels, 10 IR, 4 light, magnetometer, IMU, "
      "motor sensors, thermal, beacon, bump; in a 2.5 m pen with a lamp and a charging station";
  auto& s = info.sensors;
  const char* ir_where[Critterbot::kIr] = {"front, between the eyes",
                                           "front-left (36 deg)",
                                           "left (72 deg)",
                                           "left-back (108 deg)",
                                           "back-left (144 deg)",
                                           "front-right (-36 deg)",
                                           "right (-72 deg)",
                                           "right-back (-108 deg)",
                                           "tip of the tail, looking back",
                                           "side of the tail, looking right"};
  for (int k = 0; k < Critterbot::kIr; ++k)
    s.push_back({fmt::format("ir{}", k), "reading 0-255", 0, 255, 2.0,
                 fmt::format("IR proximity, {}: 255 exp(-(d/0.35 m)^2)", ir_where[k])});
  const char* light_where[Critterbot::kLight] = {"front", "right", "back", "left"};
  for (int k = 0; k < Critterbot::kLight; ++k)
    s.push_back({fmt::format("light{}", k), "reading 0-1023", 0, 1023, 3.0,
                 fmt::format("light facing {}: 40 + 120 cos(angle)/d^2 to the lamp, if unblocked",
                             light_where[k])});
  for (const char* axis : {"x", "y", "z"})
    s.push_back({fmt::format("mag_{}", axis), "uT", -100, 100, 0.5,
                 fmt::format("magnetometer, body {} (x forward, y left, z up)", axis)});
  s.push_back({"rot_vel", "rad/s", -10, 10, 0.02,
               "gyro: rotational velocity about the vertical, counter-clockwise positive"});
  for (const char* axis : {"x", "y", "z"})
    s.push_back({fmt::format("accel_{}", axis), "m/s^2", -40, 40, 0.05,
                 fmt::format("accelerometer, body {} (9.81 up at rest)", axis)});
  for (int k = 0; k < Critterbot::kWheels; ++k)
    s.push_back({fmt::format("wheel{}_velocity", k), "rad/s", -20, 20, 0.1,
                 fmt::format("wheel {} velocity, positive turns the robot counter-clockwise", k)});
  for (int k = 0; k < Critterbot::kWheels; ++k)
    s.push_back({fmt::format("motor{}_current", k), "A", 0, 5, 0.02,
                 fmt::format("motor {} current magnitude (DC motor model)", k)});
  for (int k = 0; k < Critterbot::kWheels; ++k)
    s.push_back({fmt::format("motor{}_temperature", k), "degC", 0, 120, 0.1,
                 fmt::format("motor {} temperature (first-order thermal model)", k)});
  s.push_back({"thermal0", "degC", 0, 100, 0.1,
               "forward thermal sensor: warmer facing the lamp, 22 + 30 cos^4 0.09/(0.09+d^2)"});
  s.push_back({"beacon", "reading 0-255", 0, 255, 2.0,
               "charging-station IR beacon (1 s on / 1 s off) seen by the front receiver, "
               "0 when off, out of its 30-degree field or blocked"});
  s.push_back({"bump", "0/1", 0, 1, 0.0, "1 while the shell or tail touches a wall or object"});

  info.action_sets = {
      {"move",
       {"forward", "reverse", "left", "right", "stop"},
       "drive straight (0.35 m/s on carpet), rotate in place (1.5 rad/s; left = "
       "counter-clockwise), or stop (motors off: coast)"},
      {"drive",
       {"forward", "reverse", "rest"},
       "time-to-obstacle (Horde 5.1): forward, reverse, rest (motors off)"},
      {"rotate",
       {"rotate_right", "rotate_left", "stop"},
       "the spinning experiment (Horde 5.2): rotate at full speed either way, or stop (coast)"},
      {"spin",
       {"spin", "stop"},
       "time-to-stop (Horde 5.1): spin counter-clockwise at full speed, or stop (coast)"},
      {"wheels27",
       {},
       "light seeking (Horde 5.3): each wheel's velocity set point in {+10, -10, 0}"},
  };
  const char* v[3] = {"+10", "-10", "0"};
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b)
      for (int c = 0; c < 3; ++c)
        info.action_sets.back().actions.push_back(fmt::format("{}/{}/{}", v[a], v[b], v[c]));
  info.time_steps = {0.1, 0.03, 0.5};
  info.settings = {
      {"floor",
       {"carpet", "wood", "air"},
       "carpet",
       "what the wheels run on: carpet stops fastest, wood glides; air lifts the robot (the "
       "chassis stays put, the wheels spin down on their own friction)"},
      {"start_x", {}, "0", "the start position's x in m, pen frame, |x| <= 0.85 (reset())"},
      {"start_y", {}, "0", "the start position's y in m, pen frame, |y| <= 0.85 (reset())"},
      {"start_heading", {}, "0", "the start heading in degrees, 0 = facing +x (reset())"},
  };
  return info;
}

// Coulomb friction made linear near zero speed, so the explicit step does
// not chatter at rest: sign(v) above eps, v / eps below.
double soft_sign(double v, double eps) { return std::clamp(v / eps, -1.0, 1.0); }

}  // namespace

Critterbot::Critterbot(std::unique_ptr<MujocoWorld> world)
    : Robot(make_info()), world_(std::move(world)), readings_(kSensors, 0.0) {}

Result<std::unique_ptr<Critterbot>> Critterbot::create(const RobotOptions& options) {
  Result<std::unique_ptr<MujocoWorld>> world = MujocoWorld::load("critterbot.xml");
  if (!world.ok()) return world.status();
  std::unique_ptr<Critterbot> robot(new Critterbot(std::move(world).value()));
  if (Status s = robot->bind(); !s.ok()) return s;
  if (Status s = robot->configure(options); !s.ok()) return s;
  robot->build_commands();
  robot->physics_steps_ = robot->world_->steps_in(robot->time_step());
  if (Status s = robot->apply_settings(options); !s.ok()) return s;
  robot->reset(options.seed);
  return robot;
}

Status Critterbot::bind() {
  const mjModel* m = world_->m();
  auto site = [&](std::string_view name, Site& out) -> Status {
    Result<int> id = world_->id(mjOBJ_SITE, name);
    if (!id.ok()) return id.status();
    const int i = id.value();
    std::copy_n(m->site_pos + 3 * i, 3, out.pos);
    const mjtNum z[3] = {0, 0, 1};
    mju_rotVecQuat(out.axis, z, m->site_quat + 4 * i);
    return Status::Ok();
  };
  for (int k = 0; k < kIr; ++k)
    if (Status s = site(fmt::format("ir{}", k), ir_[k]); !s.ok()) return s;
  for (int k = 0; k < kLight; ++k)
    if (Status s = site(fmt::format("light{}", k), light_[k]); !s.ok()) return s;
  if (Status s = site("thermal0", thermal_); !s.ok()) return s;
  if (Status s = site("beacon_rx", beacon_rx_); !s.ok()) return s;
  for (int k = 0; k < kWheels; ++k) {
    Site w;
    if (Status s = site(fmt::format("wheel{}", k), w); !s.ok()) return s;
    wheel_ux_[k] = w.axis[0];
    wheel_uy_[k] = w.axis[1];
    wheel_arm_[k] = w.pos[0] * w.axis[1] - w.pos[1] * w.axis[0];
  }
  Site beacon;
  if (Status s = site("beacon", beacon); !s.ok()) return s;  // a world site: already global
  std::copy_n(beacon.pos, 3, beacon_pos_);
  std::copy_n(beacon.axis, 3, beacon_axis_);

  auto geom = [&](std::string_view name, int& out) -> Status {
    Result<int> id = world_->id(mjOBJ_GEOM, name);
    if (!id.ok()) return id.status();
    out = id.value();
    return Status::Ok();
  };
  int wheel_geom = -1;
  if (Status s = geom("wheel0", wheel_geom); !s.ok()) return s;
  wheel_radius_ = m->geom_size[3 * wheel_geom];
  if (Status s = geom("lamp", lamp_geom_); !s.ok()) return s;
  if (Status s = geom("station", station_geom_); !s.ok()) return s;
  if (Status s = geom("beacon", beacon_geom_); !s.ok()) return s;
  std::copy_n(m->geom_pos + 3 * lamp_geom_, 3, lamp_pos_);  // a world geom: global

  Result<int> body = world_->id(mjOBJ_BODY, "chassis");
  if (!body.ok()) return body.status();
  chassis_body_ = body.value();
  Result<int> accel = world_->id(mjOBJ_SENSOR, "accel");
  if (!accel.ok()) return accel.status();
  accel_adr_ = m->sensor_adr[accel.value()];
  // The chassis must be the planar x, y, yaw joints in that order: qpos and
  // qvel below are indexed as (x, y, heading).
  if (m->nq != 3 || m->nv != 3 || m->jnt_type[0] != mjJNT_SLIDE || m->jnt_type[1] != mjJNT_SLIDE ||
      m->jnt_type[2] != mjJNT_HINGE)
    return Status::Corruption(
        "src/robots/models/critterbot.xml: the chassis must have exactly "
        "the joints slide x, slide y, hinge z");
  return Status::Ok();
}

void Critterbot::build_commands() {
  auto driven = [](double w0, double w1, double w2) {
    return Command{{w0, w1, w2}, {true, true, true}};
  };
  const Command coast{{0, 0, 0}, {false, false, false}};
  // Straight ahead needs the front wheels (0 at 60 degrees, 2 at 300) to
  // turn opposite ways and the back wheel to hold still; all three the
  // same way turn the robot in place.
  const Command forward = driven(-kFull, 0, kFull), reverse = driven(kFull, 0, -kFull);
  const Command left = driven(kFull, kFull, kFull), right = driven(-kFull, -kFull, -kFull);
  const std::string& set = action_set().name;
  commands_.clear();
  if (set == "move") {
    commands_ = {forward, reverse, left, right, coast};
  } else if (set == "drive") {
    commands_ = {forward, reverse, coast};
  } else if (set == "rotate") {
    commands_ = {right, left, coast};
  } else if (set == "spin") {
    commands_ = {left, coast};
  } else {  // wheels27: every wheel under speed control, 0 included (it holds the wheel)
    const double v[3] = {kFull, -kFull, 0.0};
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b)
        for (int c = 0; c < 3; ++c) commands_.push_back(driven(v[a], v[b], v[c]));
  }
}

Status Critterbot::set(std::string_view name, std::string_view value) {
  if (name == "floor") {
    Floor f;
    if (value == "carpet") {
      f = Floor::kCarpet;
    } else if (value == "wood") {
      f = Floor::kWood;
    } else if (value == "air") {
      f = Floor::kAir;
    } else {
      return Status::InvalidArgument(fmt::format(
          "critterbot: setting \"floor\" must be one of carpet, wood, air; got \"{}\"", value));
    }
    mjData* d = world_->d();
    if (f == Floor::kAir && floor_ != Floor::kAir) {
      // Lifted: the wheels keep the speed they had on the floor and the
      // chassis stops where it is.
      const double c = std::cos(d->qpos[2]), s = std::sin(d->qpos[2]);
      const double bx = c * d->qvel[0] + s * d->qvel[1], by = -s * d->qvel[0] + c * d->qvel[1];
      for (int i = 0; i < kWheels; ++i)
        wheel_vel_[i] =
            (wheel_ux_[i] * bx + wheel_uy_[i] * by + wheel_arm_[i] * d->qvel[2]) / wheel_radius_;
      mju_zero(d->qvel, world_->m()->nv);
      mju_zero(d->qfrc_applied, world_->m()->nv);
    }
    // Set down: the wheels take the chassis's speed (zero) at once.
    floor_ = f;
    return Status::Ok();
  }
  if (name == "start_x" || name == "start_y" || name == "start_heading") {
    Result<double> x = number_setting(name, value);
    if (!x.ok()) return x.status();
    if (name != "start_heading" && std::abs(x.value()) > kStartLimit)
      return Status::InvalidArgument(fmt::format(
          "critterbot: setting \"{}\" must be within [-{}, {}] m (the pen is 2.5 m across), got {}",
          name, kStartLimit, kStartLimit, value));
    (name == "start_x" ? start_x_ : name == "start_y" ? start_y_ : start_heading_deg_) = x.value();
    return Status::Ok();
  }
  return Robot::set(name, value);
}

void Critterbot::reset_state() {
  world_->reset();
  mjData* d = world_->d();
  d->qpos[0] = start_x_;
  d->qpos[1] = start_y_;
  d->qpos[2] = start_heading_deg_ * kDeg;
  mj_forward(world_->m(), d);
  warnings_seen_ = 0;
  wheel_vel_.fill(0.0);
  motor_i_.fill(0.0);
  motor_temp_.fill(kAmbient);
}

void Critterbot::reset(std::uint64_t seed) {
  noise_.reseed(seed);
  reset_state();
  steps_ = 0;
  time_ = 0.0;
  sense();
}

void Critterbot::observe(std::span<double> sensors) const {
  assert(sensors.size() == readings_.size());
  std::copy(readings_.begin(), readings_.end(), sensors.begin());
}

// One physics step. On the floor the wheels roll without slipping, so their
// speeds follow from the chassis's velocity (J v, J the omni-wheel
// kinematics); each wheel's motor torque minus gearbox friction, less the
// floor's rolling resistance, pushes the chassis along the wheel's rolling
// direction (J^T f). In the air the chassis is held and each wheel is its
// own first-order system, integrated exactly over the step because the
// lifted wheel's time constant (about 4 ms) is shorter than the step.
void Critterbot::physics_step(const Command& c) {
  const mjModel* m = world_->m();
  mjData* d = world_->d();
  const double h = m->opt.timestep;
  if (floor_ != Floor::kAir) {
    const FloorDrag drag = floor_ == Floor::kCarpet ? kCarpet : kWood;
    mj_step1(m, d);
    const double cth = std::cos(d->qpos[2]), sth = std::sin(d->qpos[2]);
    const double bx = cth * d->qvel[0] + sth * d->qvel[1];
    const double by = -sth * d->qvel[0] + cth * d->qvel[1];
    double fx = 0.0, fy = 0.0, tz = 0.0;  // chassis frame
    for (int i = 0; i < kWheels; ++i) {
      const double rim = wheel_ux_[i] * bx + wheel_uy_[i] * by + wheel_arm_[i] * d->qvel[2];
      const double w = rim / wheel_radius_;
      double current = 0.0;
      if (c.driven[i]) {
        const double volts =
            std::clamp(kKe * c.set_point[i] + kKp * (c.set_point[i] - w), -kVmax, kVmax);
        current = (volts - kKe * w) / kRm;
      }
      const double torque =
          kKt * current - kGearCoulomb * soft_sign(w, kGearEps) - kGearViscous * w;
      const double f =
          torque / wheel_radius_ - drag.coulomb * soft_sign(rim, kFloorEps) - drag.viscous * rim;
      fx += f * wheel_ux_[i];
      fy += f * wheel_uy_[i];
      tz += f * wheel_arm_[i];
      motor_i_[i] = current;
    }
    d->qfrc_applied[0] = cth * fx - sth * fy;
    d->qfrc_applied[1] = sth * fx + cth * fy;
    d->qfrc_applied[2] = tz;
    mj_step2(m, d);
  } else {
    for (int i = 0; i < kWheels; ++i) {
      double& w = wheel_vel_[i];
      // J_w dw/dt = a - lambda w over this step.
      double a = 0.0, lambda = kGearViscous;
      if (c.driven[i]) {
        const double volts = kKe * c.set_point[i] + kKp * (c.set_point[i] - w);
        if (std::abs(volts) <= kVmax) {
          a += kKt * (kKe + kKp) * c.set_point[i] / kRm;
          lambda += kKt * (kKe + kKp) / kRm;
        } else {
          a += kKt * std::copysign(kVmax, volts) / kRm;
          lambda += kKt * kKe / kRm;
        }
      }
      if (std::abs(w) > kGearEps) {
        a -= std::copysign(kGearCoulomb, w);
      } else {
        lambda += kGearCoulomb / kGearEps;
      }
      const double target = a / lambda;
      const double next = target + (w - target) * std::exp(-lambda * h / kJw);
      // Friction alone stops a coasting wheel; it does not turn it back.
      w = (!c.driven[i] && next * w < 0.0) ? 0.0 : next;
      motor_i_[i] = 0.0;
      if (c.driven[i]) {
        const double volts =
            std::clamp(kKe * c.set_point[i] + kKp * (c.set_point[i] - w), -kVmax, kVmax);
        motor_i_[i] = (volts - kKe * w) / kRm;
      }
    }
  }
  for (int i = 0; i < kWheels; ++i)
    motor_temp_[i] +=
        h * (motor_i_[i] * motor_i_[i] * kRm - (motor_temp_[i] - kAmbient) / kThermalR) / kHeatCap;
}

void Critterbot::step(std::size_t action) {
  assert(action < commands_.size());
  const Command& c = commands_[action];
  for (int k = 0; k < physics_steps_; ++k) physics_step(c);

  // Numerical health, once per action: MuJoCo resets mjData itself when it
  // finds a bad qacc (and warns); a NaN or a chassis outside the pen is ours
  // to catch. Either way the robot restarts at its start pose, counted.
  const mjData* d = world_->d();
  int warnings = 0;
  for (int w : {mjWARN_BADQPOS, mjWARN_BADQVEL, mjWARN_BADQACC}) warnings += d->warning[w].number;
  bool bad = warnings != warnings_seen_;
  for (int i = 0; i < 3; ++i) bad = bad || !std::isfinite(d->qpos[i]) || !std::isfinite(d->qvel[i]);
  bad = bad || std::abs(d->qpos[0]) > kPenEscape || std::abs(d->qpos[1]) > kPenEscape;
  for (int i = 0; i < kWheels; ++i) bad = bad || !std::isfinite(wheel_vel_[i]);
  if (bad) {
    const auto temps = motor_temp_;  // the motors stay as warm as they were
    reset_state();
    motor_temp_ = temps;
    ++physics_resets_;
  }
  ++steps_;
  time_ = static_cast<double>(steps_) * time_step();
  sense();
}

// Everything Critterbot::step() reads besides the model: the settings (the
// floor among them), the wheels and motors, the counters and the health
// check's warning count.
struct Critterbot::State final : RobotState {
  MujocoState mujoco;
  Noise noise;
  Floor floor;
  double start_x, start_y, start_heading_deg;
  std::array<double, kWheels> wheel_vel, motor_i, motor_temp;
  std::uint64_t steps, physics_resets;
  int warnings_seen;
  std::vector<double> readings;
};

std::shared_ptr<const RobotState> Critterbot::save() const {
  auto s = std::make_shared<State>();
  s->mujoco = world_->save();
  s->noise = noise_;
  s->floor = floor_;
  s->start_x = start_x_, s->start_y = start_y_, s->start_heading_deg = start_heading_deg_;
  s->wheel_vel = wheel_vel_, s->motor_i = motor_i_, s->motor_temp = motor_temp_;
  s->steps = steps_, s->physics_resets = physics_resets_;
  s->warnings_seen = warnings_seen_;
  s->readings = readings_;
  return s;
}

void Critterbot::load(const RobotState& state) {
  assert(dynamic_cast<const State*>(&state) != nullptr);
  const auto& s = static_cast<const State&>(state);
  world_->load(s.mujoco);
  noise_ = s.noise;
  floor_ = s.floor;
  start_x_ = s.start_x, start_y_ = s.start_y, start_heading_deg_ = s.start_heading_deg;
  wheel_vel_ = s.wheel_vel, motor_i_ = s.motor_i, motor_temp_ = s.motor_temp;
  steps_ = s.steps, physics_resets_ = s.physics_resets;
  warnings_seen_ = s.warnings_seen;
  readings_ = s.readings;
}

void Critterbot::world_point(const Site& s, double out[3]) const {
  const mjData* d = world_->d();
  const double c = std::cos(d->qpos[2]), sn = std::sin(d->qpos[2]);
  out[0] = d->qpos[0] + c * s.pos[0] - sn * s.pos[1];
  out[1] = d->qpos[1] + sn * s.pos[0] + c * s.pos[1];
  out[2] = s.pos[2];
}

void Critterbot::world_axis(const Site& s, double out[3]) const {
  const mjData* d = world_->d();
  const double c = std::cos(d->qpos[2]), sn = std::sin(d->qpos[2]);
  out[0] = c * s.axis[0] - sn * s.axis[1];
  out[1] = sn * s.axis[0] + c * s.axis[1];
  out[2] = s.axis[2];
}

void Critterbot::sense() {
  const mjModel* m = world_->m();
  const mjData* d = world_->d();
  const bool air = floor_ == Floor::kAir;
  double* r = readings_.data();
  const double x = d->qpos[0], y = d->qpos[1], th = d->qpos[2];
  const double c = std::cos(th), sn = std::sin(th);

  for (int k = 0; k < kIr; ++k) {
    double p[3], a[3], from[3];
    world_point(ir_[k], p);
    world_axis(ir_[k], a);
    for (int j = 0; j < 3; ++j) from[j] = p[j] - kIrInset * a[j];
    const double hit = world_->ray(from, a);
    const double dist = std::max(0.0, hit - kIrInset);
    r[kIr0 + k] = hit < 0 ? 0.0 : 255.0 * std::exp(-(dist / kIrScale) * (dist / kIrScale));
  }

  // Whether the lamp is in sight: one ray from the top of the robot, shared
  // by the four light sensors and the thermal sensor (they sit within 0.17 m
  // of it).
  {
    const double top[3] = {x, y, light_[0].pos[2]};
    double to_lamp[3];
    mju_sub3(to_lamp, lamp_pos_, top);
    mju_normalize3(to_lamp);
    int geom = -1;
    world_->ray(top, to_lamp, &geom);
    const bool lit = geom == lamp_geom_;
    for (int k = 0; k < kLight; ++k) {
      double p[3], a[3], v[3];
      world_point(light_[k], p);
      world_axis(light_[k], a);
      mju_sub3(v, lamp_pos_, p);
      const double dist2 = mju_dot3(v, v);
      const double cosine = mju_dot3(a, v) / std::sqrt(dist2);
      r[kLight0 + k] = kLightAmbient + (lit ? kLampPower * std::max(0.0, cosine) / dist2 : 0.0);
    }
    double p[3], a[3], v[3];
    world_point(thermal_, p);
    world_axis(thermal_, a);
    mju_sub3(v, lamp_pos_, p);
    const double dist2 = mju_dot3(v, v);
    const double cosine = std::max(0.0, mju_dot3(a, v) / std::sqrt(dist2));
    r[kThermal] = kAmbient + (lit ? kThermalRise * cosine * cosine * cosine * cosine * kThermalR0 *
                                        kThermalR0 / (kThermalR0 * kThermalR0 + dist2)
                                  : 0.0);
  }

  const double* b = m->opt.magnetic;
  r[kMagX + 0] = c * b[0] + sn * b[1];
  r[kMagX + 1] = -sn * b[0] + c * b[1];
  r[kMagX + 2] = b[2];

  r[kRotVel] = air ? 0.0 : d->qvel[2];
  for (int j = 0; j < 3; ++j)
    r[kAccelX + j] = air ? -m->opt.gravity[j] : d->sensordata[accel_adr_ + j];

  const double bx = c * d->qvel[0] + sn * d->qvel[1], by = -sn * d->qvel[0] + c * d->qvel[1];
  for (int i = 0; i < kWheels; ++i) {
    r[kWheelVel0 + i] =
        air ? wheel_vel_[i]
            : (wheel_ux_[i] * bx + wheel_uy_[i] * by + wheel_arm_[i] * d->qvel[2]) / wheel_radius_;
    r[kCurrent0 + i] = std::abs(motor_i_[i]);
    r[kTemp0 + i] = motor_temp_[i];
  }

  // The beacon: on, in front of the station, within the receiver's field
  // and in its line of sight.
  r[kBeacon] = 0.0;
  const double phase = std::fmod(time_ + 1e-9, kBeaconPeriod);
  if (phase < kBeaconOn) {
    double p[3], a[3], v[3];
    world_point(beacon_rx_, p);
    world_axis(beacon_rx_, a);
    mju_sub3(v, beacon_pos_, p);
    const double dist = mju_normalize3(v);
    const double cosine = mju_dot3(a, v);
    if (cosine > kBeaconFovCos && -mju_dot3(beacon_axis_, v) > 0.0) {
      int geom = -1;
      world_->ray(p, v, &geom);
      if (geom == station_geom_ || geom == beacon_geom_) {
        const double near = std::min(1.0, (kBeaconNear / dist) * (kBeaconNear / dist));
        r[kBeacon] = 255.0 * (cosine - kBeaconFovCos) / (1.0 - kBeaconFovCos) * near;
      }
    }
  }

  r[kBump] = 0.0;
  if (!air)
    for (int i = 0; i < d->ncon; ++i) {
      const mjContact& con = d->contact[i];
      if (m->geom_bodyid[con.geom1] == chassis_body_ || m->geom_bodyid[con.geom2] == chassis_body_)
        r[kBump] = 1.0;
    }

  // Noise, then the ranges. A visible beacon stays visible (>= 1).
  const double scale = noise_scale();
  const std::vector<SensorInfo>& sensors = info().sensors;
  for (int k = 0; k < kSensors; ++k) {
    const SensorInfo& s = sensors[k];
    if (k == kBeacon && r[k] == 0.0) continue;
    double v = r[k] + noise_.normal(s.noise * scale);
    r[k] = std::clamp(v, k == kBeacon ? 1.0 : s.min, s.max);
  }
}

std::vector<std::pair<std::string, std::uint64_t>> Critterbot::counters() const {
  return {{"physics_resets", physics_resets_}};
}

Critterbot::Pose Critterbot::pose() const {
  const mjData* d = world_->d();
  return {d->qpos[0], d->qpos[1], std::remainder(d->qpos[2], 2.0 * M_PI)};
}

void Critterbot::picture(int width, int height, std::vector<std::uint8_t>& rgb) const {
  rgb.assign(3 * static_cast<std::size_t>(width) * height, 0);
  Result<RayCamera> cam = model_camera(*world_, "overview");
  if (!cam.ok()) return;  // bind() found the model whole; a missing camera is a model bug
  raycast_image(*world_, cam.value(), width, height, /*see_robot=*/true, rgb);
}

Result<std::unique_ptr<Robot>> make_critterbot(const RobotOptions& options) {
  Result<std::unique_ptr<Critterbot>> r = Critterbot::create(options);
  if (!r.ok()) return r.status();
  return std::unique_ptr<Robot>(std::move(r).value());
}

}  // namespace horde
