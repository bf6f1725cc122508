// The simulated Kobuki of Rafiee's thesis (section 4.2, chapters 7 and 8) and
// Rafiee et al. 2019: a differential-drive base with two bumpers, a gyro whose
// integrated heading drifts, wheel encoders, three dock IR receivers and a
// forward RGB camera, in a wooden pen with coloured obstacles and a charging
// station (src/robots/models/kobuki.xml, docs/robots/kobuki.md).
//
//   auto k = Kobuki::make({.seed = 3, .settings = {{"camera", "20x15"}}}).value();
//   k->step(0);                  // forward for 100 ms
//   Kobuki::Pose p = k->pose();  // ground truth, which no sensor reports
//
// make_robot("kobuki", ...) builds the same robot behind the Robot interface;
// this header is for what the interface does not carry (the true pose).
#ifndef HORDE_SRC_ROBOTS_KOBUKI_H_
#define HORDE_SRC_ROBOTS_KOBUKI_H_

#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "horde/robots/robot.h"
#include "robots/mujoco_world.h"

namespace horde {

class Kobuki final : public Robot {
 public:
  // Where the robot truly is, in the pen frame (m, m, rad; yaw unwrapped).
  struct Pose {
    double x = 0.0;
    double y = 0.0;
    double yaw = 0.0;
  };

  // The action indices of the "drive" set.
  enum Action : std::size_t { kForward = 0, kTurnLeft = 1, kTurnRight = 2, kStop = 3 };

  // Builds, configures, applies options.settings and resets to options.seed.
  static Result<std::unique_ptr<Kobuki>> make(const RobotOptions& options);

  void reset(std::uint64_t seed) override;
  void observe(std::span<double> sensors) const override;
  void step(std::size_t action) override;
  Status set(std::string_view name, std::string_view value) override;
  std::vector<std::pair<std::string, std::uint64_t>> counters() const override;
  void picture(int width, int height, std::vector<std::uint8_t>& rgb) const override;

  // Ground truth for tests and diagnostics.
  Pose pose() const;
  // The camera's resolution (0 x 0 with "camera" = "off").
  int camera_width() const { return cam_w_; }
  int camera_height() const { return cam_h_; }

 private:
  static constexpr int kReceivers = 3;   // left, centre, right
  static constexpr int kIrHistory = 10;  // samples ORed into one reading (0.2 s at 50 Hz)

  Kobuki(RobotInfo info, std::unique_ptr<MujocoWorld> world, int cam_w, int cam_h);
  struct State;  // what snapshot() saves (kobuki.cc)
  std::shared_ptr<const RobotState> save() const override;
  void load(const RobotState& state) override;
  Status find_ids();

  void place_at_start();                  // the start pose, at rest
  void set_controls(double v, double w);  // velocity targets for one physics step
  void sample_bumpers();                  // ORs this instant's contacts into bump_
  void sample_receivers();                // pushes one 50 Hz sample per receiver
  std::uint8_t receiver_sample(int r);    // the regions receiver r sees now
  double gyro_bias() const;               // rad/s, this episode's
  void read_sensors();                    // fills readings_ for the state reached

  std::unique_ptr<MujocoWorld> world_;
  Noise noise_;
  const int cam_w_;
  const int cam_h_;

  // Model ids and addresses.
  int qx_ = 0, qy_ = 0, qyaw_ = 0;  // qpos addresses of the planar joints
  int vx_ = 0, vy_ = 0, vyaw_ = 0;  // their dof addresses
  int act_vx_ = 0, act_vy_ = 0, act_wz_ = 0;
  int chassis_ = 0;  // the geom that collides
  int body_ = 0;     // the robot's body
  int dock_body_ = 0;
  int emitter_ = 0;                                   // site: the station's IR window
  std::array<int, kReceivers> receiver_ = {0, 0, 0};  // sites
  int camera_ = -1;
  int overview_ = 0;

  // Settings.
  double start_x_ = 0.0;            // m
  double start_y_ = 0.0;            // m
  double start_heading_deg_ = 0.0;  // degrees, 0 = +x
  double slide_per_rev_ = 0.02;     // m of sideways slide per revolution turned
  double gyro_drift_ = 3.0;         // mean |gyro bias|, degrees per minute

  // This episode's draws (reset()).
  double drift_sign_ = 1.0;
  double drift_factor_ = 1.0;         // |bias| = factor * gyro_drift_, factor in [2/3, 4/3]
  double slide_dir_[2] = {1.0, 0.0};  // unit vector, pen frame

  // State the physics does not hold.
  double heading_error_ = 0.0;                 // integrated gyro bias, rad
  std::array<bool, 2> bump_ = {false, false};  // left, right: pressed during this step
  std::array<std::array<std::uint8_t, kIrHistory>, kReceivers> ir_ = {};
  int ir_next_ = 0;
  std::uint64_t physics_resets_ = 0;

  std::vector<std::uint8_t> image_;  // the camera's last frame (cam_h x cam_w x 3)
  std::vector<double> readings_;     // info().sensors order
};

}  // namespace horde

#endif  // HORDE_SRC_ROBOTS_KOBUKI_H_
