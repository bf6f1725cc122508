// A simulated robot: a MuJoCo model of one of the papers' robots, with named
// sensors, discrete actions and the papers' time steps (docs/robots.md).
//
//   auto robot = horde::make_robot("critterbot", {.seed = 7}).value();
//   std::vector<double> s(robot->info().sensors.size());
//   robot->reset(7);
//   for (;;) {
//     robot->observe(s);            // the readings of S_t, noise included
//     robot->step(action);          // A_t held for one time step -> S_{t+1}
//   }
//
// A robot is deterministic: the same seed, options and actions give the same
// readings, bit for bit, on the same build. Noise is drawn when a state is
// reached (in reset() and step()), so observe() may be called any number of
// times. Everything runs headless; nothing needs a display.
//
// One virtual call per time step is the whole dispatch cost; inside, each
// robot is plain code over its mjModel / mjData.
#ifndef HORDE_ROBOTS_ROBOT_H_
#define HORDE_ROBOTS_ROBOT_H_

#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "horde/robots/robot_snapshot.h"
#include "horde/util/status.h"

namespace horde {

// One sensor channel, as docs/robots.md lists it.
struct SensorInfo {
  std::string name;  // as horde files name it: "ir0", "light2", "rot_vel"
  std::string unit;  // "reading 0-255", "rad/s", "m/s^2", "degC", ...
  double min = 0.0;  // the range the reading is clipped to
  double max = 0.0;
  double noise = 0.0;       // standard deviation of its noise at noise = 1, in `unit`
  std::string description;  // one line: where it is, what it senses
};

// A named set of discrete actions (the Critterbot has one per experiment).
struct ActionSet {
  std::string name;                  // "drive", "rotate", "wheels27"
  std::vector<std::string> actions;  // in index order
  std::string description;
};

// A setting that can be changed at run time with Robot::set().
struct RobotSetting {
  std::string name;                 // "floor"
  std::vector<std::string> values;  // the allowed values; empty: a number
  std::string initial;              // the value after construction
  std::string description;
};

// What a robot is: everything `horde robots` prints.
struct RobotInfo {
  std::string name;         // "critterbot"
  std::string description;  // one line
  std::vector<SensorInfo> sensors;
  std::vector<ActionSet> action_sets;  // the first is the default
  std::vector<double> time_steps;      // seconds; the first is the default
  std::vector<RobotSetting> settings;
};

struct RobotOptions {
  std::uint64_t seed = 1;
  // Seconds per action; 0 = the robot's default. Must be one of
  // info().time_steps (InvalidArgument otherwise, naming the allowed ones).
  double time_step = 0.0;
  // The action set by name; empty = the default.
  std::string action_set = {};
  // Scales every sensor's noise: 0 = noiseless, 1 = as documented.
  double noise = 1.0;
  // Initial settings, name -> value, checked like Robot::set().
  std::vector<std::pair<std::string, std::string>> settings = {};
};

class Robot {
 public:
  virtual ~Robot() = default;
  Robot(const Robot&) = delete;
  Robot& operator=(const Robot&) = delete;

  const RobotInfo& info() const { return info_; }
  // The chosen action set and time step.
  const ActionSet& action_set() const { return info_.action_sets[action_set_]; }
  std::size_t n_actions() const { return action_set().actions.size(); }
  double time_step() const { return time_step_; }
  // Simulated seconds since the last reset().
  double time() const { return time_; }
  // RobotOptions::noise as constructed: with the name, action set and time
  // step, what a replica of this robot needs (restore() gives it the rest).
  double noise() const { return noise_; }

  // Puts the robot at its start state and reseeds its noise: the same seed
  // gives the same episode. Settings keep their current values.
  virtual void reset(std::uint64_t seed) = 0;

  // Copies the readings of the current state, in info().sensors order.
  // REQUIRES: sensors.size() == info().sensors.size().
  virtual void observe(std::span<double> sensors) const = 0;

  // Holds `action` (an index into action_set()) for one time step.
  // REQUIRES: action < n_actions().
  virtual void step(std::size_t action) = 0;

  // Changes a setting at run time ("floor" = "wood"). InvalidArgument names
  // the setting and its allowed values; NotFound for an unknown setting.
  virtual Status set(std::string_view name, std::string_view value);

  // Event counts since construction: e.g. the Lego robot's manual resets.
  virtual std::vector<std::pair<std::string, std::uint64_t>> counters() const { return {}; }

  // The whole state, to come back to with restore() (robot_snapshot.h).
  // Costs a copy of the state; stepping costs nothing more for it.
  RobotSnapshot snapshot() const;
  // Puts the robot back in the state of `snapshot`: stepping from here gives
  // the observations, bit for bit, that stepping from where it was taken
  // gave. InvalidArgument, the robot unchanged, for an empty snapshot or one
  // of another robot kind or configuration (both named).
  Status restore(const RobotSnapshot& snapshot);
  // What restore() requires of a snapshot: the robot kind, its sensors, action
  // set, time step and noise, in words.
  std::string configuration() const;

  // An RGB picture (row-major, top row first, 3 bytes per pixel) of the
  // robot in its arena from an overhead-oblique camera, for docs/robots.md.
  virtual void picture(int width, int height, std::vector<std::uint8_t>& rgb) const = 0;

 protected:
  // Checks options against info (action set, time step, noise) and stores
  // them; a subclass constructor calls it and returns its status from its
  // factory. Settings are applied by the subclass with set().
  Robot(RobotInfo info);
  Status configure(const RobotOptions& options);
  // Applies options.settings in order with set(); the first error.
  Status apply_settings(const RobotOptions& options);
  // A numeric setting's value: a finite number written in full, else
  // InvalidArgument "<robot>: setting "<name>" must be a number, got ...".
  Result<double> number_setting(std::string_view name, std::string_view value) const;

  // The robot's own part of snapshot() and restore(). load() is given only a
  // state that save() of a robot of the same configuration() made.
  virtual std::shared_ptr<const RobotState> save() const = 0;
  virtual void load(const RobotState& state) = 0;

  // The noise scale of the options (0 = noiseless): multiply SensorInfo::noise.
  double noise_scale() const { return noise_; }

  double time_ = 0.0;  // the subclass advances it in step() and zeroes it in reset()

 private:
  RobotInfo info_;
  std::size_t action_set_ = 0;
  double time_step_ = 0.0;
  double noise_ = 1.0;
};

// The robots there are: "critterbot", "kobuki", "dynamixel", "lego".
const std::vector<std::string>& robot_names();

// Builds a robot by name, reset to `options.seed`. NotFound lists the names;
// InvalidArgument names the option that is wrong.
Result<std::unique_ptr<Robot>> make_robot(std::string_view name, const RobotOptions& options = {});

}  // namespace horde

#endif  // HORDE_ROBOTS_ROBOT_H_
