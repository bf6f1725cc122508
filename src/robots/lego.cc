// The Lego Mindstorms light seeker of "Reinforcement Learning in a Noisy
// Environment: Light-seeking Robot" (section 4): a two-motor RCX
// robot with one forward light sensor, read in three directions after every
// action, two touch sensors, five 450 ms actions, a floor-level lamp, the
// goal at a reading of 80, and the experimenter's "manual reset" done by the
// simulation. The model is src/robots/models/lego.xml; docs/robots/lego.md
// documents the sensors, the light model and what is simplified.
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

constexpr double kTimeStep = 0.45;  // each action is a 450 ms motor command

// Motor commands, as wheel-surface speeds (m/s). The RIS motors start with a
// lag (kSpinUp) and brake fast (kBrake); the speeds are set so that the
// actions move as section 4 says: forward about 3 cm, one motor forward and
// the other stopped about 1 cm and 15 degrees, one forward and the other
// backward about 40 degrees on the spot (docs/robots/lego.md has the
// measured figures).
constexpr double kForwardSpeed = 0.104;
constexpr double kArcSpeed = 0.0906;
constexpr double kSpinSpeed = 0.121;
// A command takes effect after a dead time (the RCX's latency), then the
// motor speeds up with a first-order lag; both shorten short commands more
// than long ones, which is how a 250 ms turn gives about 15 degrees when a
// 450 ms one gives 40.
constexpr double kDeadTime = 0.05;  // s
constexpr double kSpinUp = 0.15;    // s, first-order time constant of a starting motor
constexpr double kBrake = 0.03;     // s, of a braking one
constexpr double kSettle = 0.05;    // s of braking after each command, before a reading
constexpr double kScanTurn = 0.25;  // s: the reading procedure's turns (section 4)
constexpr double kWheelRadius = 0.0216;
// Each motor command's speed is off by a factor 1 + N(0, kMotorNoise):
// "imprecise motor movements, battery charge" (section 4).
constexpr double kMotorNoise = 0.05;

// The light model (docs/robots/lego.md): a reading is the room's background
// plus the lamp's light through a saturating response,
//   reading = A + (100 - A) E / (E + 1),
//   E = kLampPower cos(beta) s(alpha) / (d^2 + kNearField^2),
// d the sensor's distance to the lamp, beta the angle off the lamp's axis
// (E = 0 behind the lamp: it lights a half-sphere), alpha the angle between
// the sensor's axis and the lamp, s(alpha) = exp(-alpha^2 / (2 kAcceptance^2))
// the sensor's directional sensitivity (alpha measured to the nearest edge of
// the lamp's face), A the background, which depends on the direction the
// sensor faces. Calibrated so that the start (1.1 m) reads about 32, the
// goal's 80 comes with the sensor 7 cm from the lamp (5 to 20 cm with the
// noise; the paper: 1 to 15), and Figure 2's two levels, 22.5 and 60.0, with
// it 1.62 m and 0.42 m away on the lamp's axis.
constexpr double kLampPower = 0.296;
constexpr double kNearField = 0.289;  // m
constexpr double kAcceptance = 15.0 * M_PI / 180.0;
constexpr double kLampRadius = 0.04;      // m: half the lamp's face
constexpr double kBackground = 11.0;      // the background's mean
constexpr double kBackgroundSwing = 3.0;  // brightest facing the lamp's wall
// Reading noise: sd = kNoiseBase + kNoisePerLevel * level, then rounded to a
// whole reading, as the RCX reports: 2.1 at 22.5 and 4.0 at 60. Figure 2
// gives the two levels' means; its spread is our choice (the figure's image
// is not in our copy of the paper).
constexpr double kNoiseBase = 1.0;
constexpr double kNoisePerLevel = 0.05;
constexpr double kGoal = 80.0;

// The default start: 1.1 m in front of the lamp, facing it (section 4).
constexpr double kStartX = 1.1;
constexpr double kStartY = 0.0;
constexpr double kStartHeading = M_PI;
// The random start: 0.9 to 1.3 m from the lamp, up to 30 degrees off its
// axis, heading at the lamp give or take 20 degrees.
constexpr double kRandomNear = 0.9, kRandomFar = 1.3;
constexpr double kRandomBearing = 30.0 * M_PI / 180.0;
constexpr double kRandomHeading = 20.0 * M_PI / 180.0;
constexpr double kRobotRadius = 0.11;  // m: a start must keep this clear of walls and boxes

enum Sensor {
  kLightForward,
  kLightLeft,
  kLightRight,
  kTouchLeft,
  kTouchRight,
  kAtGoal,
  kManualReset,
  kSensors
};

const char* const kActions[] = {"forward", "left_forward", "right_forward", "left", "right"};
// Wheel-surface speeds (left, right) of each action, m/s.
constexpr double kWheelSpeeds[][2] = {
    {kForwardSpeed, kForwardSpeed},  // both motors forward
    {0.0, kArcSpeed},                // right forward, left stopped: left and a little forward
    {kArcSpeed, 0.0},
    {-kSpinSpeed, kSpinSpeed},  // right forward, left backward: turn left on the spot
    {kSpinSpeed, -kSpinSpeed},
};

RobotInfo lego_info() {
  RobotInfo info;
  info.name = "lego";
  info.description =
      "Lego Mindstorms light seeker: one light sensor read in three directions, two touch "
      "sensors, five 450 ms actions, a floor-level lamp (the Lego light-seeker paper)";
  const std::string light = "reading 0-100";
  const std::string sd = "noise sd 1 + 0.05 x level (2.1 at 22.5, 4.0 at 60), whole readings";
  info.sensors = {
      {"light_forward", light, 0.0, 100.0, kNoiseBase + kNoisePerLevel * 60.0,
       "the light sensor straight ahead, read right after the action; " + sd},
      {"light_left", light, 0.0, 100.0, kNoiseBase + kNoisePerLevel * 60.0,
       "the light sensor after the robot turned about 15 degrees left; " + sd},
      {"light_right", light, 0.0, 100.0, kNoiseBase + kNoisePerLevel * 60.0,
       "the light sensor after the robot turned about 15 degrees right; " + sd},
      {"touch_left", "0/1", 0.0, 1.0, 0.0,
       "the front bumper's left half touched something during the step"},
      {"touch_right", "0/1", 0.0, 1.0, 0.0,
       "the front bumper's right half touched something during the step"},
      {"at_goal", "0/1", 0.0, 1.0, 0.0,
       "light_forward reached 80: the episode ends; the next step puts the robot at the start"},
      {"manual_reset", "0/1", 0.0, 1.0, 0.0,
       "the robot hit something or drove behind the lamp; the next step puts it at the start"},
  };
  info.action_sets.push_back(
      {"seek",
       {kActions[0], kActions[1], kActions[2], kActions[3], kActions[4]},
       "section 4's five 450 ms motor commands: both motors forward (about 3 cm); one forward, "
       "the other stopped (about 1 cm and 15 degrees); one forward, the other backward (about "
       "40 degrees on the spot)"});
  info.time_steps = {kTimeStep};
  info.settings = {
      {"start_x", {}, "1.1", "the start's x, m (the lamp is at 0 and shines along +x)"},
      {"start_y", {}, "0", "the start's y, m"},
      {"start_heading", {}, "180", "the start's heading, degrees (0: along +x; 180: at the lamp)"},
      {"start",
       {"fixed", "random"},
       "fixed",
       "fixed: every episode starts at start_x/y/heading; random: 0.9-1.3 m from the lamp, up to "
       "30 degrees off its axis, facing it +-20 degrees, drawn from the seed"},
  };
  return info;
}

class Lego final : public Robot {
 public:
  static Result<std::unique_ptr<Robot>> make(const RobotOptions& options) {
    Result<std::unique_ptr<MujocoWorld>> world = MujocoWorld::load("lego.xml");
    if (!world.ok()) return world.status();
    std::unique_ptr<Lego> robot(new Lego(std::move(world).value()));
    Status s = robot->bind();
    if (s.ok()) s = robot->configure(options);
    if (s.ok()) s = robot->apply_settings(options);
    if (!s.ok()) return s;
    robot->reset(options.seed);
    return std::unique_ptr<Robot>(std::move(robot));
  }

  void reset(std::uint64_t seed) override {
    noise_.reseed(seed);
    time_ = 0.0;
    restart();
  }

  void observe(std::span<double> sensors) const override {
    assert(sensors.size() == readings_.size());
    std::copy(readings_.begin(), readings_.end(), sensors.begin());
  }

  void step(std::size_t action) override {
    assert(action < n_actions());
    time_ += time_step();
    if (restart_pending_) {
      // The step after a goal or a manual reset is the experimenter's: the
      // robot is put at the start and reads; the action is not carried out.
      restart();
      return;
    }
    touched_ = {false, false};
    hit_ = false;
    drive(kWheelSpeeds[action][0], kWheelSpeeds[action][1], kTimeStep);
    scan();
    const mjtNum* p = world_->d()->xpos + 3 * robot_body_;
    const bool behind = p[0] < lamp_pos_[0];  // the lamp's front plane is x = 0
    if (!physics_ok()) {
      ++physics_resets_;
      restart();
      return;
    }
    readings_[kTouchLeft] = touched_[0] ? 1.0 : 0.0;
    readings_[kTouchRight] = touched_[1] ? 1.0 : 0.0;
    if (readings_[kLightForward] >= kGoal) {
      readings_[kAtGoal] = 1.0;
      ++goals_;
      restart_pending_ = true;
    } else if (hit_ || behind) {
      readings_[kManualReset] = 1.0;
      ++manual_resets_;
      restart_pending_ = true;
    }
  }

  Status set(std::string_view name, std::string_view value) override {
    if (name == "start") {
      if (value != "fixed" && value != "random")
        return Status::InvalidArgument(
            fmt::format("lego: start must be \"fixed\" or \"random\", got \"{}\"", value));
      random_start_ = value == "random";
      return Status::Ok();
    }
    if (name != "start_x" && name != "start_y" && name != "start_heading")
      return Robot::set(name, value);
    Result<double> v = number_setting(name, value);
    if (!v.ok()) return v.status();
    double x = start_[0], y = start_[1], h = start_[2];
    if (name == "start_x") x = v.value();
    if (name == "start_y") y = v.value();
    if (name == "start_heading") h = v.value() * M_PI / 180.0;  // degrees, as every robot
    if (name != "start_heading") {
      if (x < lamp_pos_[0] + 0.1)
        return Status::InvalidArgument(fmt::format(
            "lego: the start ({}, {}) is not in front of the lamp (x must be > 0.1)", x, y));
      if (!clear(x, y))
        return Status::InvalidArgument(fmt::format(
            "lego: the start ({}, {}) is outside the room or within {} m of a wall, a box or "
            "the lamp",
            x, y, kRobotRadius));
    }
    start_ = {x, y, h};
    return Status::Ok();
  }

  std::vector<std::pair<std::string, std::uint64_t>> counters() const override {
    return {
        {"manual_resets", manual_resets_}, {"goals", goals_}, {"physics_resets", physics_resets_}};
  }

  void picture(int width, int height, std::vector<std::uint8_t>& rgb) const override {
    rgb.assign(3 * static_cast<std::size_t>(width) * height, 0);
    Result<RayCamera> cam = model_camera(*world_, "overview");
    if (!cam.ok()) return;
    raycast_image(*world_, cam.value(), width, height, true, rgb);
  }

 private:
  explicit Lego(std::unique_ptr<MujocoWorld> world)
      : Robot(lego_info()), world_(std::move(world)) {}

  // Everything step() reads besides the model: the start settings, the
  // motors' speeds, the contacts noted, the experimenter's pending reset and
  // the counters.
  struct State final : RobotState {
    MujocoState mujoco;
    Noise noise;
    std::array<double, 3> start;
    bool random_start;
    std::array<double, 2> speed;
    std::array<bool, 2> touched;
    bool hit, restart_pending;
    std::array<double, kSensors> readings;
    std::uint64_t manual_resets, goals, physics_resets;
  };

  std::shared_ptr<const RobotState> save() const override {
    auto s = std::make_shared<State>();
    s->mujoco = world_->save();
    s->noise = noise_;
    s->start = start_, s->random_start = random_start_;
    s->speed = speed_, s->touched = touched_;
    s->hit = hit_, s->restart_pending = restart_pending_;
    s->readings = readings_;
    s->manual_resets = manual_resets_, s->goals = goals_, s->physics_resets = physics_resets_;
    return s;
  }

  void load(const RobotState& state) override {
    assert(dynamic_cast<const State*>(&state) != nullptr);
    const auto& s = static_cast<const State&>(state);
    world_->load(s.mujoco);
    noise_ = s.noise;
    start_ = s.start, random_start_ = s.random_start;
    speed_ = s.speed, touched_ = s.touched;
    hit_ = s.hit, restart_pending_ = s.restart_pending;
    readings_ = s.readings;
    manual_resets_ = s.manual_resets, goals_ = s.goals, physics_resets_ = s.physics_resets;
  }

  Status bind() {
    const mjModel* m = world_->m();
    Result<int> body = world_->id(mjOBJ_BODY, "robot");
    Result<int> joint = world_->id(mjOBJ_JOINT, "robot");
    Result<int> floor = world_->id(mjOBJ_GEOM, "floor");
    Result<int> sensor = world_->id(mjOBJ_SITE, "light_sensor");
    Result<int> lamp = world_->id(mjOBJ_SITE, "lamp_light");
    Result<int> lamp_body = world_->id(mjOBJ_BODY, "lamp");
    for (const Result<int>* r : {&body, &joint, &floor, &sensor, &lamp, &lamp_body})
      if (!r->ok()) return r->status();
    const char* names[] = {"bumper_left", "bumper_right", "wheel_left", "wheel_right"};
    int ids[4];
    for (int i = 0; i < 4; ++i) {
      const mjtObj type = i < 2 ? mjOBJ_GEOM : mjOBJ_ACTUATOR;
      Result<int> id = world_->id(type, names[i]);
      if (!id.ok()) return id.status();
      ids[i] = id.value();
    }
    robot_body_ = body.value();
    qpos_ = m->jnt_qposadr[joint.value()];
    floor_ = floor.value();
    sensor_site_ = sensor.value();
    bumper_[0] = ids[0];
    bumper_[1] = ids[1];
    motor_[0] = ids[2];
    motor_[1] = ids[3];
    lamp_body_ = lamp_body.value();
    // The lamp and its site are fixed: their world positions never change.
    mj_forward(m, world_->d());
    std::copy_n(world_->d()->site_xpos + 3 * lamp.value(), 3, lamp_pos_.begin());
    robot_geom_.assign(static_cast<std::size_t>(m->ngeom), false);
    for (int g = 0; g < m->ngeom; ++g)
      robot_geom_[static_cast<std::size_t>(g)] = m->body_rootid[m->geom_bodyid[g]] == robot_body_;
    return Status::Ok();
  }

  // Whether a robot-sized disc at (x, y) is clear of every wall, box and the
  // lamp: the geoms that are not the robot's nor the floor, taken as their
  // axis-aligned boxes.
  bool clear(double x, double y) const {
    const mjModel* m = world_->m();
    const mjData* d = world_->d();
    if (x < -0.5 + kRobotRadius || x > 2.5 - kRobotRadius || std::abs(y) > 1.0 - kRobotRadius)
      return false;
    for (int g = 0; g < m->ngeom; ++g) {
      if (robot_geom_[static_cast<std::size_t>(g)] || g == floor_ || m->geom_type[g] != mjGEOM_BOX)
        continue;
      const mjtNum* c = d->geom_xpos + 3 * g;
      const mjtNum* s = m->geom_size + 3 * g;  // the walls and boxes are axis-aligned
      const double dx = std::max(0.0, std::abs(x - c[0]) - s[0]);
      const double dy = std::max(0.0, std::abs(y - c[1]) - s[1]);
      if (dx * dx + dy * dy < kRobotRadius * kRobotRadius) return false;
    }
    return true;
  }

  // A new episode: the robot at the start, at rest, and its first readings.
  void restart() {
    double x = start_[0], y = start_[1], h = start_[2];
    if (random_start_) {
      for (int tries = 0; tries < 100; ++tries) {
        const double r = noise_.uniform(kRandomNear, kRandomFar);
        const double bearing = noise_.uniform(-kRandomBearing, kRandomBearing);
        x = lamp_pos_[0] + r * std::cos(bearing);
        y = lamp_pos_[1] + r * std::sin(bearing);
        h = bearing + M_PI + noise_.uniform(-kRandomHeading, kRandomHeading);
        if (clear(x, y)) break;
      }
    }
    world_->reset();
    mjData* d = world_->d();
    d->qpos[qpos_ + 0] = x;
    d->qpos[qpos_ + 1] = y;
    d->qpos[qpos_ + 2] = 0.0;
    d->qpos[qpos_ + 3] = std::cos(h / 2);
    d->qpos[qpos_ + 4] = 0.0;
    d->qpos[qpos_ + 5] = 0.0;
    d->qpos[qpos_ + 6] = std::sin(h / 2);
    mj_forward(world_->m(), d);
    speed_ = {0.0, 0.0};
    touched_ = {false, false};
    hit_ = false;
    run(0.0, 0.0, 0.1, kBrake);  // settle on the wheels and the skid
    restart_pending_ = false;
    scan();
    readings_[kTouchLeft] = readings_[kTouchRight] = 0.0;
    readings_[kAtGoal] = readings_[kManualReset] = 0.0;
  }

  // The reading procedure of section 4: read straight ahead; turn left
  // (one motor forward, the other backward, 250 ms) and read; turn back;
  // turn right and read; turn back.
  void scan() {
    readings_[kLightForward] = light();
    drive(-kSpinSpeed, kSpinSpeed, kScanTurn);
    readings_[kLightLeft] = light();
    drive(kSpinSpeed, -kSpinSpeed, kScanTurn);
    drive(kSpinSpeed, -kSpinSpeed, kScanTurn);
    readings_[kLightRight] = light();
    drive(-kSpinSpeed, kSpinSpeed, kScanTurn);
  }

  // One motor command: wheel-surface speeds (m/s) for `seconds`, each off
  // by its own motor noise, then the brake.
  void drive(double left, double right, double seconds) {
    const double k = noise_scale() * kMotorNoise;
    left *= 1.0 + noise_.normal(k);
    right *= 1.0 + noise_.normal(k);
    run(0.0, 0.0, kDeadTime, kBrake);
    run(left, right, seconds - kDeadTime, kSpinUp);
    run(0.0, 0.0, kSettle, kBrake);
  }

  // Physics for `seconds` with the motors' speeds relaxing towards the
  // targets with time constant `tau`, noting contacts as they happen.
  void run(double left, double right, double seconds, double tau) {
    const mjModel* m = world_->m();
    mjData* d = world_->d();
    const int n = world_->steps_in(seconds);
    const double a = 1.0 - std::exp(-m->opt.timestep / tau);
    const double target[2] = {left / kWheelRadius, right / kWheelRadius};
    for (int i = 0; i < n; ++i) {
      for (int w = 0; w < 2; ++w) {
        speed_[w] += (target[w] - speed_[w]) * a;
        d->ctrl[motor_[w]] = speed_[w];
      }
      mj_step(m, d);
      contacts();
    }
  }

  void contacts() {
    const mjData* d = world_->d();
    for (int c = 0; c < d->ncon; ++c) {
      const int g1 = d->contact[c].geom1, g2 = d->contact[c].geom2;
      const bool r1 = robot_geom_[static_cast<std::size_t>(g1)];
      const bool r2 = robot_geom_[static_cast<std::size_t>(g2)];
      if (r1 == r2) continue;  // not the robot against the world
      const int mine = r1 ? g1 : g2, other = r1 ? g2 : g1;
      if (other == floor_) continue;
      hit_ = true;
      if (mine == bumper_[0]) touched_[0] = true;
      if (mine == bumper_[1]) touched_[1] = true;
    }
  }

  // The light sensor's reading where the robot is now, noise included.
  double light() {
    const mjData* d = world_->d();
    const mjtNum* p = d->site_xpos + 3 * sensor_site_;
    const mjtNum* r = d->xmat + 9 * robot_body_;
    const double axis[3] = {r[0], r[3], r[6]};  // the body's x: where the sensor looks
    mjtNum to_lamp[3] = {lamp_pos_[0] - p[0], lamp_pos_[1] - p[1], lamp_pos_[2] - p[2]};
    const double dist = std::max(1e-6, mju_norm3(to_lamp));
    const double heading = std::atan2(axis[1], axis[0]);
    // The background: brighter towards the lamp's end of the room.
    const double background = kBackground + kBackgroundSwing * std::cos(heading - M_PI);
    double e = 0.0;
    const double cos_beta = -to_lamp[0] / dist;  // the lamp shines along +x
    if (cos_beta > 0.0 && !occluded(p, to_lamp, dist)) {
      const double cos_alpha = std::clamp(
          (axis[0] * to_lamp[0] + axis[1] * to_lamp[1] + axis[2] * to_lamp[2]) / dist, -1.0, 1.0);
      // The lamp's face is 8 cm across, not a point: the angle that counts is
      // the one to its nearest edge, which matters only close up.
      const double alpha = std::max(0.0, std::acos(cos_alpha) - std::atan(kLampRadius / dist));
      const double s = std::exp(-alpha * alpha / (2.0 * kAcceptance * kAcceptance));
      e = kLampPower * cos_beta * s / (dist * dist + kNearField * kNearField);
    }
    const double level = background + (100.0 - background) * e / (e + 1.0);
    const double sd = noise_scale() * (kNoiseBase + kNoisePerLevel * level);
    return std::clamp(std::round(level + noise_.normal(sd)), 0.0, 100.0);
  }

  // Whether something other than the lamp stands between the sensor and it.
  bool occluded(const mjtNum* p, const mjtNum* to_lamp, double dist) const {
    mjtNum dir[3] = {to_lamp[0] / dist, to_lamp[1] / dist, to_lamp[2] / dist};
    int geom = -1;
    const double hit = world_->ray(p, dir, &geom);
    if (hit < 0 || geom < 0) return false;
    return world_->m()->geom_bodyid[geom] != lamp_body_ && hit < dist;
  }

  bool physics_ok() const {
    const mjModel* m = world_->m();
    const mjData* d = world_->d();
    for (int i = 0; i < m->nq; ++i)
      if (!std::isfinite(d->qpos[i])) return false;
    for (int i = 0; i < m->nv; ++i)
      if (!std::isfinite(d->qvel[i])) return false;
    // The robot stays on the floor: out of the room or flipped is bad too.
    const mjtNum* p = d->qpos + qpos_;
    return d->warning[mjWARN_BADQACC].number == 0 && std::abs(p[2]) < 0.2 &&
           std::abs(p[0] - 1.0) < 1.6 && std::abs(p[1]) < 1.1;
  }

  std::unique_ptr<MujocoWorld> world_;
  Noise noise_;
  int robot_body_ = 0, qpos_ = 0, floor_ = 0, sensor_site_ = 0, lamp_body_ = 0;
  int bumper_[2] = {0, 0};
  int motor_[2] = {0, 0};
  std::vector<bool> robot_geom_;                // (ngeom): the geom is part of the robot
  std::array<double, 3> lamp_pos_ = {0, 0, 0};  // where the light comes from
  std::array<double, 3> start_ = {kStartX, kStartY, kStartHeading};  // x, y, heading
  bool random_start_ = false;
  std::array<double, 2> speed_ = {0.0, 0.0};  // the motors' speeds now, rad/s
  std::array<bool, 2> touched_ = {false, false};
  bool hit_ = false;
  bool restart_pending_ = false;
  std::array<double, kSensors> readings_ = {};
  std::uint64_t manual_resets_ = 0, goals_ = 0, physics_resets_ = 0;
};

}  // namespace

Result<std::unique_ptr<Robot>> make_lego(const RobotOptions& options) {
  return Lego::make(options);
}

}  // namespace horde
