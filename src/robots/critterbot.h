// The simulated Critterbot (Horde, section 5): a comma-shaped robot on three
// omni-wheels in a walled pen with a lamp and a charging station. The model
// is src/robots/models/critterbot.xml; the sensors, actions and what is
// simplified are in docs/robots/critterbot.md.
//
// Private to src/: callers build it with make_robot("critterbot", options).
// Tests reach the ground truth (the pose) through this header.
#ifndef HORDE_SRC_ROBOTS_CRITTERBOT_H_
#define HORDE_SRC_ROBOTS_CRITTERBOT_H_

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

class Critterbot final : public Robot {
 public:
  static constexpr int kWheels = 3;
  static constexpr int kIr = 10;
  static constexpr int kLight = 4;

  enum class Floor { kCarpet, kWood, kAir };

  // Ground truth, for tests: the chassis in the pen frame (metres, and
  // radians counter-clockwise from +x, in (-pi, pi]).
  struct Pose {
    double x = 0.0, y = 0.0, heading = 0.0;
  };

  // Builds the robot, configured by `options` and reset to options.seed.
  static Result<std::unique_ptr<Critterbot>> create(const RobotOptions& options);

  void reset(std::uint64_t seed) override;
  void observe(std::span<double> sensors) const override;
  void step(std::size_t action) override;
  Status set(std::string_view name, std::string_view value) override;
  std::vector<std::pair<std::string, std::uint64_t>> counters() const override;
  void picture(int width, int height, std::vector<std::uint8_t>& rgb) const override;

  Pose pose() const;

 private:
  // What one action does to each wheel: a velocity set point (rad/s) for a
  // driven wheel, or a coasting one (motor off) when `driven` is false.
  struct Command {
    std::array<double, kWheels> set_point{};
    std::array<bool, kWheels> driven{};
  };
  // A sensor's mounting in the chassis frame.
  struct Site {
    double pos[3] = {0, 0, 0};
    double axis[3] = {0, 0, 1};  // unit: where it looks
  };

  explicit Critterbot(std::unique_ptr<MujocoWorld> world);
  struct State;  // what snapshot() saves (critterbot.cc)
  std::shared_ptr<const RobotState> save() const override;
  void load(const RobotState& state) override;
  Status bind();          // reads sites and ids from the model
  void build_commands();  // for the configured action set
  void physics_step(const Command& c);
  void reset_state();  // start pose, wheels at rest, motors cool
  void sense();        // every reading of the state, noise included
  void world_point(const Site& s, double out[3]) const;
  void world_axis(const Site& s, double out[3]) const;

  // Immutable after create().
  std::unique_ptr<MujocoWorld> world_;
  std::array<Site, kIr> ir_{};
  std::array<Site, kLight> light_{};
  Site thermal_{}, beacon_rx_{};
  std::array<double, kWheels> wheel_ux_{}, wheel_uy_{};  // rolling directions (chassis frame)
  std::array<double, kWheels> wheel_arm_{};  // (p x u)_z: m of rim speed per rad/s of yaw
  double wheel_radius_ = 0.0;                // m
  double lamp_pos_[3] = {0, 0, 0};
  double beacon_pos_[3] = {0, 0, 0};
  double beacon_axis_[3] = {0, 0, 1};
  int lamp_geom_ = -1, station_geom_ = -1, beacon_geom_ = -1;
  int chassis_body_ = -1;
  int accel_adr_ = 0;              // into mjData::sensordata
  int physics_steps_ = 1;          // per action
  std::vector<Command> commands_;  // n_actions()

  // Settings.
  Floor floor_ = Floor::kCarpet;
  double start_x_ = 0.0, start_y_ = 0.0, start_heading_deg_ = 0.0;

  // Mutable state besides mjData.
  std::array<double, kWheels> wheel_vel_{};   // rad/s; integrated in air, else from the chassis
  std::array<double, kWheels> motor_i_{};     // A, signed
  std::array<double, kWheels> motor_temp_{};  // degC
  std::uint64_t steps_ = 0;                   // since reset
  std::uint64_t physics_resets_ = 0;
  int warnings_seen_ = 0;
  Noise noise_;
  std::vector<double> readings_;  // info().sensors order
};

}  // namespace horde

#endif  // HORDE_SRC_ROBOTS_CRITTERBOT_H_
