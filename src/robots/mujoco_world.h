// What every simulated robot shares: its MuJoCo model loaded from the MJCF
// embedded in the binary (src/robots/models/), the mutable mjData, named
// lookups that fail with a message instead of -1, ray casts, a ray-cast
// camera, and the seeded noise source.
//
// MuJoCo's split is kept: the mjModel is the immutable arena and robot, the
// mjData the state one step changes.
#ifndef HORDE_SRC_ROBOTS_MUJOCO_WORLD_H_
#define HORDE_SRC_ROBOTS_MUJOCO_WORLD_H_

#include <mujoco/mujoco.h>

#include <cstddef>
#include <cstdint>
#include <memory>
#include <random>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "horde/util/status.h"

namespace horde {

// The part of mjData that the next mj_step depends on, or that a robot reads
// between steps: MuJoCo's state (time, qpos, qvel, act), the controls and
// applied forces, the solver's warm start, mocap and user data, the sensor
// data and the warning counts (a robot's health check compares them). The
// rest of mjData is computed from these by the next step.
struct MujocoState {
  std::vector<mjtNum> numbers;  // the fields, concatenated in MujocoWorld's order
  mjWarningStat warning[mjNWARNING] = {};
};

class MujocoWorld {
 public:
  // Loads the embedded model `file` ("critterbot.xml"). Corruption carries
  // MuJoCo's own message (with the XML line) when the model does not compile.
  static Result<std::unique_ptr<MujocoWorld>> load(std::string_view file);
  ~MujocoWorld();
  MujocoWorld(const MujocoWorld&) = delete;
  MujocoWorld& operator=(const MujocoWorld&) = delete;

  mjModel* m() const { return m_; }
  mjData* d() const { return d_; }

  // The id of a named object, or NotFound naming the model and the object.
  Result<int> id(mjtObj type, std::string_view name) const;

  // mj_resetData, then mj_forward: positions, sensors and contacts are current.
  void reset();
  // Advances `n` physics steps.
  void step(int n);
  // A copy of the state (MujocoState).
  MujocoState save() const;
  // Puts the state back, then mj_forward brings the positions, frames and
  // contacts in line with it (picture() and ray casts see the restored
  // robot); the warm start, sensor data and warnings are as saved.
  // REQUIRES: `s` was saved from a world of the same model.
  void load(const MujocoState& s);
  // Physics steps in `seconds` (at least 1).
  int steps_in(double seconds) const;

  // Distance along the unit vector `dir` from `from` to the nearest visible
  // geom of the arena, or -1 when nothing is hit. The robots' own geoms are
  // in geom group kRobotGroup, which these rays never see, so a sensor on the
  // body does not hit its own chassis or wheels. `geom`, when given,
  // receives the geom hit (-1 for none).
  double ray(const mjtNum from[3], const mjtNum dir[3], int* geom = nullptr) const;

  // The geom group of a robot's own geoms (group="3" in the MJCF).
  static constexpr int kRobotGroup = 3;

 private:
  MujocoWorld() = default;
  mjModel* m_ = nullptr;
  mjData* d_ = nullptr;
  std::string file_;
};

// A pinhole camera for ray casting: position, and a frame whose columns are
// right, up and back (the camera looks along -z, as MuJoCo's cameras do).
struct RayCamera {
  mjtNum pos[3] = {0, 0, 0};
  mjtNum xmat[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};  // row-major, as mjData::cam_xmat
  double fovy_degrees = 45.0;
};

// Renders width x height RGB pixels (row-major, top row first) by casting one
// ray per pixel: the colour of the geom hit (its material's, else its rgba),
// shaded by the angle between the ray and the surface; a sky colour where
// nothing is hit. Deterministic and needs no OpenGL. With `see_robot` false
// the robot's own geoms (kRobotGroup) are invisible, as for an on-board camera.
// REQUIRES: rgb.size() == 3 * width * height.
void raycast_image(const MujocoWorld& world, const RayCamera& camera, int width, int height,
                   bool see_robot, std::span<std::uint8_t> rgb);

// The camera `name` of the model, placed as mjData has it now.
Result<RayCamera> model_camera(const MujocoWorld& world, std::string_view name);

// Seeded Gaussian and uniform noise. The same seed gives the same draws.
class Noise {
 public:
  explicit Noise(std::uint64_t seed = 1) : rng_(seed) {}
  void reseed(std::uint64_t seed) {
    rng_.seed(seed);
    normal_.reset();  // it may hold the second draw of a pair
  }
  // A normal draw with standard deviation `sd` (0: exactly 0, no draw).
  double normal(double sd) { return sd > 0.0 ? sd * normal_(rng_) : 0.0; }
  // Uniform in [lo, hi).
  double uniform(double lo, double hi) {
    return lo + (hi - lo) * std::uniform_real_distribution<double>(0.0, 1.0)(rng_);
  }
  std::mt19937_64& rng() { return rng_; }

 private:
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
};

}  // namespace horde

#endif  // HORDE_SRC_ROBOTS_MUJOCO_WORLD_H_
