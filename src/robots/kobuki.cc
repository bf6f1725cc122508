// The simulated Kobuki (kobuki.h, docs/robots/kobuki.md). The physics is a
// planar chassis under velocity servos (models/kobuki.xml); everything the
// thesis reports about the real sensors that a rigid body does not produce —
// the gyro's drift, the slide when turning in place, the bitwise-OR summary
// of the 50 Hz bumper and IR streams (thesis section 4.2) — is added here.
#include "robots/kobuki.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <cassert>
#include <charconv>
#include <cmath>
#include <memory>
#include <optional>
#include <string>
#include <tuple>

#include "robots/factories.h"

namespace horde {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;

// The actions. Thesis 7.1: "about 100 steps for the robot to complete a
// cycle" at 0.1 s per step, so turning is 2 pi / 10 s; 0.2 m/s forward is a
// typical Kobuki wandering speed (its maximum is 0.7 m/s).
constexpr double kForwardSpeed = 0.2;           // m/s
constexpr double kTurnRate = 2.0 * kPi / 10.0;  // rad/s

// The Kobuki's drive geometry (its data sheet): 76 mm wheels, 230 mm apart.
constexpr double kWheelRadius = 0.038;  // m
constexpr double kWheelBase = 0.230;    // m

// The pen (models/kobuki.xml): inner faces at |x| = 1.5, |y| = 1.2.
constexpr double kPenHalfX = 1.5;
constexpr double kPenHalfY = 1.2;
constexpr double kRobotRadius = 0.177;

// Sensors are sampled at 50 Hz, as the real Kobuki streams them: every 4th
// physics step of 5 ms.
constexpr int kPhysicsPerSample = 4;

// Bumpers: a contact on the chassis at bearing b (robot frame, 0 = ahead,
// positive to the left) presses the left bumper for b in [-15, 100] degrees
// and the right one for b in [-100, 15]: a head-on push presses both, as the
// shell pushes both switches; nothing behind the wheels' axis presses either.
constexpr double kBumpOverlap = 15.0 * kDeg;
constexpr double kBumpSide = 100.0 * kDeg;

// Dock receivers (left, centre, right): half fields of view around the
// direction each site points (forward-left +60, forward, forward-right -60).
constexpr double kReceiverHalfFov[3] = {30.0 * kDeg, 15.0 * kDeg, 30.0 * kDeg};
// The station's regions, by the bearing phi of the receiver seen from the
// emitter (0 on the station's centre line, positive on the station's own
// left, as kobuki_dock_drive names them) and its distance.
constexpr double kEmitHalfAngle = 75.0 * kDeg;  // nothing is emitted beyond
constexpr double kCentreHalf = 10.0 * kDeg;     // centre: |phi| <= 10
constexpr double kSideInner = 6.0 * kDeg;       // left: phi > 6, right: phi < -6
constexpr double kNearMax = 0.9;                // near: d <= 0.9 m
constexpr double kFarMin = 0.75;                // far: 0.75 m <= d <= 3.5 m
constexpr double kFarMax = 3.5;
// Per-sample jitter of the boundaries (at noise 1), so that a receiver on a
// boundary flickers between regions as the real ones do.
constexpr double kIrAngleJitter = 1.0 * kDeg;
constexpr double kIrRangeJitter = 0.02;  // relative

// The real bits (kobuki_msgs/DockInfraRed).
constexpr std::uint8_t kNearLeft = 1, kNearCenter = 2, kNearRight = 4;
constexpr std::uint8_t kFarCenter = 8, kFarLeft = 16, kFarRight = 32;

// Noise standard deviations at noise 1.
constexpr double kHeadingNoise = 0.002;  // rad
constexpr double kRotVelNoise = 0.005;   // rad/s
constexpr double kWheelNoise = 0.05;     // rad/s (one encoder tick per 20 ms is 0.12 rad/s)
constexpr double kPixelNoise = 2.0;      // of 255

// Sensor indices.
enum : std::size_t {
  kBumpLeft,
  kBumpRight,
  kHeading,
  kRotVel,
  kWheelLeft,
  kWheelRight,
  kDockLeft,
  kDockCentre,
  kDockRight,
  kFirstPixel
};

// The camera resolutions there are; "off" drops the pixel sensors.
const std::vector<std::string>& camera_values() {
  static const std::vector<std::string> kValues = {"off", "20x15", "40x30", "80x60", "160x120"};
  return kValues;
}

std::optional<std::pair<int, int>> parse_camera(std::string_view v) {
  if (v == "off") return std::pair{0, 0};
  for (const std::string& c : camera_values()) {
    if (c != v) continue;
    const std::size_t x = c.find('x');
    return std::pair{std::stoi(c.substr(0, x)), std::stoi(c.substr(x + 1))};
  }
  return std::nullopt;
}

// To (-pi, pi].
double wrap(double a) {
  a = std::remainder(a, 2.0 * kPi);
  return a <= -kPi ? a + 2.0 * kPi : a;
}

RobotInfo make_info(int cam_w, int cam_h) {
  RobotInfo info;
  info.name = "kobuki";
  info.description =
      "Kobuki base with camera in a wooden pen with coloured obstacles and a charging station "
      "(Rafiee 2019, chapters 4.2, 7, 8)";
  info.sensors = {
      {"bump_left", "0/1", 0, 1, 0,
       "front-left bumper: a contact at bearing -15..100 deg pressed it during the step"},
      {"bump_right", "0/1", 0, 1, 0,
       "front-right bumper: a contact at bearing -100..15 deg pressed it during the step"},
      {"heading", "rad", -kPi, kPi, kHeadingNoise,
       "gyro orientation, integrated, 0 = +x at reset, counter-clockwise positive; drifts "
       "(a bias of 2-4 deg/min per episode)"},
      {"rot_vel", "rad/s", -5, 5, kRotVelNoise, "gyro rate about z, counter-clockwise positive"},
      {"wheel_left_velocity", "rad/s", -25, 25, kWheelNoise, "left wheel encoder velocity"},
      {"wheel_right_velocity", "rad/s", -25, 25, kWheelNoise, "right wheel encoder velocity"},
      {"dock_left", "bitmask 0-63", 0, 63, 0,
       "forward-left dock IR receiver: the station's regions it sees (near L/C/R = 1/2/4, far "
       "C/L/R = 8/16/32), ORed over 0.2 s"},
      {"dock_centre", "bitmask 0-63", 0, 63, 0,
       "forward dock IR receiver: the station's regions it sees, ORed over 0.2 s"},
      {"dock_right", "bitmask 0-63", 0, 63, 0,
       "forward-right dock IR receiver: the station's regions it sees, ORed over 0.2 s"},
  };
  static constexpr const char* kChannel[3] = {"r", "g", "b"};
  static constexpr const char* kChannelName[3] = {"red", "green", "blue"};
  for (int row = 0; row < cam_h; ++row)
    for (int col = 0; col < cam_w; ++col)
      for (int c = 0; c < 3; ++c)
        info.sensors.push_back({fmt::format("cam_{}_{}_{}", row, col, kChannel[c]), "reading 0-255",
                                0, 255, kPixelNoise,
                                fmt::format("forward camera, {} of pixel row {} (0 = top), "
                                            "column {} (0 = left)",
                                            kChannelName[c], row, col)});
  info.action_sets = {{"drive",
                       {"forward", "turn_left", "turn_right", "stop"},
                       "forward at 0.2 m/s, turn in place at 2 pi / 10 s (0.63 rad/s), stop"}};
  info.time_steps = {0.1};
  info.settings = {
      {"start_x", {}, "0", "reset() puts the robot here: x in m, pen frame (origin at its centre)"},
      {"start_y", {}, "0", "reset() puts the robot here: y in m"},
      {"start_heading", {}, "0", "reset() faces the robot this way: degrees, 0 = +x (the dock)"},
      {"camera", camera_values(), "40x30",
       "camera resolution (width x height), or off; fixed when the robot is made"},
      {"slide", {}, "0.02", "sideways slide when turning in place, m per revolution (0-0.2)"},
      {"gyro_drift", {}, "3", "mean |gyro bias| in degrees per minute (0-60); at noise 1"},
  };
  return info;
}

}  // namespace

Kobuki::Kobuki(RobotInfo info, std::unique_ptr<MujocoWorld> world, int cam_w, int cam_h)
    : Robot(std::move(info)), world_(std::move(world)), cam_w_(cam_w), cam_h_(cam_h) {
  image_.assign(3 * static_cast<std::size_t>(cam_w_) * cam_h_, 0);
  readings_.assign(this->info().sensors.size(), 0.0);
}

Result<std::unique_ptr<Kobuki>> Kobuki::make(const RobotOptions& options) {
  int w = 40, h = 30;
  for (const auto& [name, value] : options.settings) {
    if (name != "camera") continue;
    std::optional<std::pair<int, int>> r = parse_camera(value);
    if (!r)
      return Status::InvalidArgument(fmt::format("kobuki: camera must be one of {}, got \"{}\"",
                                                 fmt::join(camera_values(), ", "), value));
    std::tie(w, h) = *r;
  }
  Result<std::unique_ptr<MujocoWorld>> world = MujocoWorld::load("kobuki.xml");
  if (!world.ok()) return world.status();
  std::unique_ptr<Kobuki> k(new Kobuki(make_info(w, h), std::move(world).value(), w, h));
  if (Status s = k->find_ids(); !s.ok()) return s;
  if (Status s = k->configure(options); !s.ok()) return s;
  if (Status s = k->apply_settings(options); !s.ok()) return s;
  k->reset(options.seed);
  return k;
}

Status Kobuki::find_ids() {
  const mjModel* m = world_->m();
  Status bad = Status::Ok();
  auto id = [&](mjtObj type, const char* name) {
    Result<int> r = world_->id(type, name);
    if (!r.ok()) {
      if (bad.ok()) bad = r.status();
      return 0;
    }
    return r.value();
  };
  const int jx = id(mjOBJ_JOINT, "x"), jy = id(mjOBJ_JOINT, "y"), jyaw = id(mjOBJ_JOINT, "yaw");
  act_vx_ = id(mjOBJ_ACTUATOR, "vx");
  act_vy_ = id(mjOBJ_ACTUATOR, "vy");
  act_wz_ = id(mjOBJ_ACTUATOR, "wz");
  chassis_ = id(mjOBJ_GEOM, "chassis");
  body_ = id(mjOBJ_BODY, "kobuki");
  dock_body_ = id(mjOBJ_BODY, "dock");
  emitter_ = id(mjOBJ_SITE, "dock_emitter");
  receiver_ = {id(mjOBJ_SITE, "ir_left"), id(mjOBJ_SITE, "ir_centre"), id(mjOBJ_SITE, "ir_right")};
  overview_ = id(mjOBJ_CAMERA, "overview");
  if (cam_w_ > 0) camera_ = id(mjOBJ_CAMERA, "camera");
  if (!bad.ok()) return bad;
  qx_ = m->jnt_qposadr[jx], qy_ = m->jnt_qposadr[jy], qyaw_ = m->jnt_qposadr[jyaw];
  vx_ = m->jnt_dofadr[jx], vy_ = m->jnt_dofadr[jy], vyaw_ = m->jnt_dofadr[jyaw];
  return Status::Ok();
}

void Kobuki::place_at_start() {
  const mjModel* m = world_->m();
  mjData* d = world_->d();
  mj_resetData(m, d);
  d->qpos[qx_] = start_x_;
  d->qpos[qy_] = start_y_;
  d->qpos[qyaw_] = wrap(start_heading_deg_ * kDeg);
  mj_forward(m, d);
}

void Kobuki::reset(std::uint64_t seed) {
  noise_.reseed(seed);
  // This episode's gyro bias and slide direction: fixed for the episode, as
  // the thesis found them stable within a batch and different across batches.
  drift_sign_ = noise_.uniform(0.0, 1.0) < 0.5 ? -1.0 : 1.0;
  drift_factor_ = noise_.uniform(2.0 / 3.0, 4.0 / 3.0);
  const double a = noise_.uniform(-kPi, kPi);
  slide_dir_[0] = std::cos(a);
  slide_dir_[1] = std::sin(a);
  place_at_start();
  time_ = 0.0;
  heading_error_ = 0.0;
  bump_ = {false, false};
  sample_bumpers();
  // As if the robot had stood here for the 0.2 s the IR summary covers.
  for (int r = 0; r < kReceivers; ++r) ir_[r].fill(receiver_sample(r));
  ir_next_ = 0;
  read_sensors();
}

void Kobuki::set_controls(double v, double w) {
  mjData* d = world_->d();
  const double yaw = d->qpos[qyaw_];
  // The slide: while the base turns, it creeps in this episode's direction,
  // in proportion to how fast it turns (slide_per_rev_ m per revolution).
  const double s = slide_per_rev_ / (2.0 * kPi) * std::abs(d->qvel[vyaw_]);
  d->ctrl[act_vx_] = v * std::cos(yaw) + s * slide_dir_[0];
  d->ctrl[act_vy_] = v * std::sin(yaw) + s * slide_dir_[1];
  d->ctrl[act_wz_] = w;
}

void Kobuki::step(std::size_t action) {
  assert(action < n_actions());
  const double v = action == kForward ? kForwardSpeed : 0.0;
  const double w = action == kTurnLeft ? kTurnRate : action == kTurnRight ? -kTurnRate : 0.0;
  const mjModel* m = world_->m();
  mjData* d = world_->d();
  bump_ = {false, false};
  const int n = world_->steps_in(time_step());
  for (int i = 1; i <= n; ++i) {
    set_controls(v, w);
    const double t = d->time;
    mj_step(m, d);
    // MuJoCo resets mjData itself on a bad qacc (time back to 0); a NaN may
    // also slip through. Either way: back to the start pose, counted.
    const bool finite = std::isfinite(d->qpos[qx_]) && std::isfinite(d->qpos[qy_]) &&
                        std::isfinite(d->qpos[qyaw_]) && std::isfinite(d->qvel[vx_]) &&
                        std::isfinite(d->qvel[vy_]) && std::isfinite(d->qvel[vyaw_]);
    if (!finite || d->time < t + 0.5 * m->opt.timestep) {
      ++physics_resets_;
      place_at_start();
    }
    if (i % kPhysicsPerSample == 0) {
      sample_bumpers();
      sample_receivers();
    }
  }
  // mj_step leaves positions integrated past the kinematics it computed:
  // bring the frames (camera, sites) to the state reached.
  mj_kinematics(m, d);
  mj_camlight(m, d);
  time_ += time_step();
  heading_error_ += gyro_bias() * time_step();
  read_sensors();
}

void Kobuki::sample_bumpers() {
  const mjData* d = world_->d();
  const mjtNum* p = d->xpos + 3 * body_;
  const mjtNum* R = d->xmat + 9 * body_;
  for (int i = 0; i < d->ncon; ++i) {
    const mjContact& c = d->contact[i];
    if ((c.geom1 != chassis_ && c.geom2 != chassis_) || c.dist > 0) continue;
    const double dx = c.pos[0] - p[0], dy = c.pos[1] - p[1];
    // Into the robot's frame: R^T (pos - p), R row-major.
    const double lx = R[0] * dx + R[3] * dy;
    const double ly = R[1] * dx + R[4] * dy;
    const double b = std::atan2(ly, lx);
    if (b >= -kBumpOverlap && b <= kBumpSide) bump_[0] = true;
    if (b <= kBumpOverlap && b >= -kBumpSide) bump_[1] = true;
  }
}

void Kobuki::sample_receivers() {
  for (int r = 0; r < kReceivers; ++r) ir_[r][ir_next_] = receiver_sample(r);
  ir_next_ = (ir_next_ + 1) % kIrHistory;
}

std::uint8_t Kobuki::receiver_sample(int r) {
  // Always three draws, so the noise stream does not depend on the geometry.
  const double s = noise_scale();
  const double fov_jitter = noise_.normal(kIrAngleJitter * s);
  const double bearing_jitter = noise_.normal(kIrAngleJitter * s);
  const double range_jitter = noise_.normal(kIrRangeJitter * s);
  const mjModel* m = world_->m();
  const mjData* d = world_->d();
  const mjtNum* p = d->site_xpos + 3 * receiver_[r];
  const mjtNum* R = d->site_xmat + 9 * receiver_[r];
  const mjtNum* e = d->site_xpos + 3 * emitter_;
  const mjtNum* E = d->site_xmat + 9 * emitter_;
  // Does the receiver face the station? Its x axis against the direction to it.
  const double tx = e[0] - p[0], ty = e[1] - p[1];
  const double off = std::atan2(R[0] * ty - R[3] * tx, R[0] * tx + R[3] * ty);
  if (std::abs(off) > kReceiverHalfFov[r] + fov_jitter) return 0;
  // Which regions is it in? The bearing from the station's normal.
  const double phi =
      std::atan2(-(E[0] * ty - E[3] * tx), -(E[0] * tx + E[3] * ty)) + bearing_jitter;
  const double range = std::hypot(tx, ty) * (1.0 + range_jitter);
  if (std::abs(phi) > kEmitHalfAngle || range > kFarMax) return 0;
  // Line of sight: the first arena geom on the way must be the station's.
  mjtNum dir[3] = {e[0] - p[0], e[1] - p[1], e[2] - p[2]};
  mju_normalize3(dir);
  int geom = -1;
  world_->ray(p, dir, &geom);
  if (geom < 0 || m->geom_bodyid[geom] != dock_body_) return 0;
  const bool left = phi > kSideInner, right = phi < -kSideInner;
  const bool centre = std::abs(phi) <= kCentreHalf;
  std::uint8_t bits = 0;
  if (range <= kNearMax)
    bits |= (left ? kNearLeft : 0) | (centre ? kNearCenter : 0) | (right ? kNearRight : 0);
  if (range >= kFarMin)
    bits |= (left ? kFarLeft : 0) | (centre ? kFarCenter : 0) | (right ? kFarRight : 0);
  return bits;
}

double Kobuki::gyro_bias() const {
  return drift_sign_ * drift_factor_ * gyro_drift_ * kDeg / 60.0 * noise_scale();
}

void Kobuki::read_sensors() {
  const RobotInfo& in = info();
  const double s = noise_scale();
  const mjData* d = world_->d();
  auto clip = [&](std::size_t i, double x) {
    return std::clamp(x, in.sensors[i].min, in.sensors[i].max);
  };
  readings_[kBumpLeft] = bump_[0] ? 1.0 : 0.0;
  readings_[kBumpRight] = bump_[1] ? 1.0 : 0.0;
  // The gyro integrates the true rate plus its bias; the integral of the
  // bias is heading_error_.
  const double yaw = d->qpos[qyaw_];
  const double wz = d->qvel[vyaw_];
  readings_[kHeading] = wrap(yaw + heading_error_ + noise_.normal(kHeadingNoise * s));
  readings_[kRotVel] = clip(kRotVel, wz + gyro_bias() + noise_.normal(kRotVelNoise * s));
  // Encoders see the rolling motion only: forward speed and turn rate, not
  // the sideways slide.
  const double forward = d->qvel[vx_] * std::cos(yaw) + d->qvel[vy_] * std::sin(yaw);
  readings_[kWheelLeft] = clip(kWheelLeft, (forward - 0.5 * kWheelBase * wz) / kWheelRadius +
                                               noise_.normal(kWheelNoise * s));
  readings_[kWheelRight] = clip(kWheelRight, (forward + 0.5 * kWheelBase * wz) / kWheelRadius +
                                                 noise_.normal(kWheelNoise * s));
  for (int r = 0; r < kReceivers; ++r) {
    std::uint8_t bits = 0;
    for (std::uint8_t b : ir_[r]) bits |= b;
    readings_[kDockLeft + r] = bits;
  }
  if (cam_w_ == 0) return;
  RayCamera cam;
  std::copy_n(d->cam_xpos + 3 * camera_, 3, cam.pos);
  std::copy_n(d->cam_xmat + 9 * camera_, 9, cam.xmat);
  cam.fovy_degrees = world_->m()->cam_fovy[camera_];
  raycast_image(*world_, cam, cam_w_, cam_h_, /*see_robot=*/false, image_);
  const double sd = kPixelNoise * s;
  for (std::size_t k = 0; k < image_.size(); ++k)
    readings_[kFirstPixel + k] = std::clamp(std::round(image_[k] + noise_.normal(sd)), 0.0, 255.0);
}

void Kobuki::observe(std::span<double> sensors) const {
  assert(sensors.size() == readings_.size());
  std::copy(readings_.begin(), readings_.end(), sensors.begin());
}

Status Kobuki::set(std::string_view name, std::string_view value) {
  if (name == "camera") {
    std::optional<std::pair<int, int>> r = parse_camera(value);
    if (!r)
      return Status::InvalidArgument(fmt::format("kobuki: camera must be one of {}, got \"{}\"",
                                                 fmt::join(camera_values(), ", "), value));
    if (r->first != cam_w_ || r->second != cam_h_)
      return Status::InvalidArgument(fmt::format(
          "kobuki: camera is fixed when the robot is made (it decides the sensors); give it in "
          "RobotOptions::settings, not to set() (it is {})",
          cam_w_ == 0 ? std::string("off") : fmt::format("{}x{}", cam_w_, cam_h_)));
    return Status::Ok();
  }
  const bool known = name == "start_x" || name == "start_y" || name == "start_heading" ||
                     name == "slide" || name == "gyro_drift";
  if (!known)
    return Status::NotFound(fmt::format(
        "kobuki: no setting \"{}\" (the settings: start_x, start_y, start_heading, camera, "
        "slide, gyro_drift)",
        name));
  const Result<double> parsed = number_setting(name, value);
  if (!parsed.ok()) return parsed.status();
  const double* x = &parsed.value();
  auto in_range = [&](double lo, double hi, const char* unit, const char* why) {
    if (*x >= lo && *x <= hi) return Status::Ok();
    return Status::InvalidArgument(fmt::format("kobuki: {} must be in [{:g}, {:g}] {}{}, got {:g}",
                                               name, lo, hi, unit, why, *x));
  };
  Status s = Status::Ok();
  if (name == "start_x") {
    const double lim = kPenHalfX - kRobotRadius;
    if (s = in_range(-lim, lim, "m", " (inside the pen, clear of its walls)"); s.ok())
      start_x_ = *x;
  } else if (name == "start_y") {
    const double lim = kPenHalfY - kRobotRadius;
    if (s = in_range(-lim, lim, "m", " (inside the pen, clear of its walls)"); s.ok())
      start_y_ = *x;
  } else if (name == "start_heading") {
    start_heading_deg_ = *x;
  } else if (name == "slide") {
    if (s = in_range(0.0, 0.2, "m per revolution", ""); s.ok()) slide_per_rev_ = *x;
  } else {
    if (s = in_range(0.0, 60.0, "degrees per minute", ""); s.ok()) gyro_drift_ = *x;
  }
  return s;
}

std::vector<std::pair<std::string, std::uint64_t>> Kobuki::counters() const {
  return {{"physics_resets", physics_resets_}};
}

void Kobuki::picture(int width, int height, std::vector<std::uint8_t>& rgb) const {
  rgb.assign(3 * static_cast<std::size_t>(width) * height, 0);
  const mjData* d = world_->d();
  RayCamera cam;
  std::copy_n(d->cam_xpos + 3 * overview_, 3, cam.pos);
  std::copy_n(d->cam_xmat + 9 * overview_, 9, cam.xmat);
  cam.fovy_degrees = world_->m()->cam_fovy[overview_];
  raycast_image(*world_, cam, width, height, /*see_robot=*/true, rgb);
}

Kobuki::Pose Kobuki::pose() const {
  const mjData* d = world_->d();
  return {d->qpos[qx_], d->qpos[qy_], d->qpos[qyaw_]};
}

// Everything Kobuki::step() reads besides the model: the settings, this
// episode's draws and the filters' histories.
struct Kobuki::State final : RobotState {
  MujocoState mujoco;
  Noise noise;
  double start_x, start_y, start_heading_deg, slide_per_rev, gyro_drift;
  double drift_sign, drift_factor, slide_dir[2];
  double heading_error;
  std::array<bool, 2> bump;
  std::array<std::array<std::uint8_t, kIrHistory>, kReceivers> ir;
  int ir_next;
  std::uint64_t physics_resets;
  std::vector<double> readings;
};

std::shared_ptr<const RobotState> Kobuki::save() const {
  auto s = std::make_shared<State>();
  s->mujoco = world_->save();
  s->noise = noise_;
  s->start_x = start_x_, s->start_y = start_y_, s->start_heading_deg = start_heading_deg_;
  s->slide_per_rev = slide_per_rev_, s->gyro_drift = gyro_drift_;
  s->drift_sign = drift_sign_, s->drift_factor = drift_factor_;
  s->slide_dir[0] = slide_dir_[0], s->slide_dir[1] = slide_dir_[1];
  s->heading_error = heading_error_;
  s->bump = bump_;
  s->ir = ir_;
  s->ir_next = ir_next_;
  s->physics_resets = physics_resets_;
  s->readings = readings_;
  return s;
}

void Kobuki::load(const RobotState& state) {
  assert(dynamic_cast<const State*>(&state) != nullptr);
  const auto& s = static_cast<const State&>(state);
  world_->load(s.mujoco);
  noise_ = s.noise;
  start_x_ = s.start_x, start_y_ = s.start_y, start_heading_deg_ = s.start_heading_deg;
  slide_per_rev_ = s.slide_per_rev, gyro_drift_ = s.gyro_drift;
  drift_sign_ = s.drift_sign, drift_factor_ = s.drift_factor;
  slide_dir_[0] = s.slide_dir[0], slide_dir_[1] = s.slide_dir[1];
  heading_error_ = s.heading_error;
  bump_ = s.bump;
  ir_ = s.ir;
  ir_next_ = s.ir_next;
  physics_resets_ = s.physics_resets;
  readings_ = s.readings;
}

Result<std::unique_ptr<Robot>> make_kobuki(const RobotOptions& options) {
  Result<std::unique_ptr<Kobuki>> k = Kobuki::make(options);
  if (!k.ok()) return k.status();
  return std::unique_ptr<Robot>(std::move(k).value());
}

}  // namespace horde
