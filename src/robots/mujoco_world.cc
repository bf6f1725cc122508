#include "robots/mujoco_world.h"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cassert>
#include <cmath>
#include <cstring>
#include <mutex>

#include "robots/models.h"

namespace horde {
namespace {

// MuJoCo's default error handler exits the process; ours throws, so a bad
// model or a physics failure reaches `horde`'s top-level handler with a
// message instead of killing a run that holds learned state unsaved.
void on_mujoco_error(const char* msg) { throw std::runtime_error(fmt::format("MuJoCo: {}", msg)); }
// Warnings (e.g. a simulation instability MuJoCo recovered from) are counted
// in mjData::warning; printing them from inside a step would be I/O there.
void on_mujoco_warning(const char*) {}

void install_handlers() {
  static std::once_flag once;
  std::call_once(once, [] {
    mju_user_error = on_mujoco_error;
    mju_user_warning = on_mujoco_warning;
  });
}

// The mjData arrays of MujocoState, with their lengths. The solver's warm
// start and the sensor data are last: load() writes them again after
// mj_forward.
struct Field {
  mjtNum* data;
  int size;
};
std::array<Field, 12> state_fields(const mjModel* m, mjData* d) {
  return {{{&d->time, 1},
           {d->qpos, m->nq},
           {d->qvel, m->nv},
           {d->act, m->na},
           {d->ctrl, m->nu},
           {d->qfrc_applied, m->nv},
           {d->xfrc_applied, 6 * m->nbody},
           {d->mocap_pos, 3 * m->nmocap},
           {d->mocap_quat, 4 * m->nmocap},
           {d->userdata, m->nuserdata},
           {d->qacc_warmstart, m->nv},
           {d->sensordata, m->nsensordata}}};
}
constexpr std::size_t kAfterForward = 10;  // state_fields from here on: again after mj_forward

}  // namespace

Result<std::unique_ptr<MujocoWorld>> MujocoWorld::load(std::string_view file) {
  install_handlers();
  std::optional<std::string_view> xml = model_file(file);
  if (!xml) return Status::NotFound(fmt::format("no embedded robot model \"{}\"", file));
  // mjVFS is about 2 MB of fixed arrays: on the heap, not the stack.
  auto vfs = std::make_unique<mjVFS>();
  mj_defaultVFS(vfs.get());
  const std::string name(file);
  if (mj_makeEmptyFileVFS(vfs.get(), name.c_str(), static_cast<int>(xml->size())) != 0)
    return Status::Corruption(fmt::format("{}: cannot stage the model for MuJoCo", name));
  const int slot = mj_findFileVFS(vfs.get(), name.c_str());
  std::memcpy(vfs->filedata[slot], xml->data(), xml->size());
  char error[1024] = {0};
  mjModel* m = mj_loadXML(name.c_str(), vfs.get(), error, sizeof error);
  mj_deleteVFS(vfs.get());
  if (m == nullptr)
    return Status::Corruption(fmt::format("src/robots/models/{}: MuJoCo: {}", name, error));
  std::unique_ptr<MujocoWorld> w(new MujocoWorld());
  w->m_ = m;
  w->d_ = mj_makeData(m);
  w->file_ = name;
  w->reset();
  return w;
}

MujocoWorld::~MujocoWorld() {
  if (d_ != nullptr) mj_deleteData(d_);
  if (m_ != nullptr) mj_deleteModel(m_);
}

Result<int> MujocoWorld::id(mjtObj type, std::string_view name) const {
  const std::string n(name);
  const int i = mj_name2id(m_, type, n.c_str());
  if (i < 0)
    return Status::NotFound(
        fmt::format("src/robots/models/{}: no {} named \"{}\"", file_, mju_type2Str(type), n));
  return i;
}

void MujocoWorld::reset() {
  mj_resetData(m_, d_);
  mj_forward(m_, d_);
}

MujocoState MujocoWorld::save() const {
  MujocoState s;
  const std::array<Field, 12> fields = state_fields(m_, d_);
  std::size_t n = 0;
  for (const Field& f : fields) n += static_cast<std::size_t>(f.size);
  s.numbers.reserve(n);
  for (const Field& f : fields) s.numbers.insert(s.numbers.end(), f.data, f.data + f.size);
  std::copy_n(d_->warning, mjNWARNING, s.warning);
  return s;
}

void MujocoWorld::load(const MujocoState& s) {
  const std::array<Field, 12> fields = state_fields(m_, d_);
  assert(s.numbers.size() == save().numbers.size());
  auto put = [&](std::size_t from, std::size_t to) {
    const mjtNum* p = s.numbers.data();
    for (std::size_t i = 0; i < fields.size(); ++i) {
      if (i >= from && i < to) std::copy_n(p, fields[i].size, fields[i].data);
      p += fields[i].size;
    }
  };
  put(0, fields.size());
  mj_forward(m_, d_);
  put(kAfterForward, fields.size());
  std::copy_n(s.warning, mjNWARNING, d_->warning);
}

void MujocoWorld::step(int n) {
  for (int i = 0; i < n; ++i) mj_step(m_, d_);
}

int MujocoWorld::steps_in(double seconds) const {
  return std::max(1, static_cast<int>(std::lround(seconds / m_->opt.timestep)));
}

double MujocoWorld::ray(const mjtNum from[3], const mjtNum dir[3], int* geom) const {
  mjtByte groups[mjNGROUP];
  for (int g = 0; g < mjNGROUP; ++g) groups[g] = g == kRobotGroup ? 0 : 1;
  int hit = -1;
  const mjtNum dist = mj_ray(m_, d_, from, dir, groups, 1, -1, &hit);
  if (geom != nullptr) *geom = hit;
  return dist;
}

Result<RayCamera> model_camera(const MujocoWorld& world, std::string_view name) {
  Result<int> id = world.id(mjOBJ_CAMERA, name);
  if (!id.ok()) return id.status();
  RayCamera c;
  const int i = id.value();
  std::copy_n(world.d()->cam_xpos + 3 * i, 3, c.pos);
  std::copy_n(world.d()->cam_xmat + 9 * i, 9, c.xmat);
  c.fovy_degrees = world.m()->cam_fovy[i];
  return c;
}

void raycast_image(const MujocoWorld& world, const RayCamera& cam, int width, int height,
                   bool see_robot, std::span<std::uint8_t> rgb) {
  const mjModel* m = world.m();
  const mjData* d = world.d();
  mjtByte groups[mjNGROUP];
  for (int g = 0; g < mjNGROUP; ++g)
    groups[g] = (g == MujocoWorld::kRobotGroup && !see_robot) ? 0 : 1;
  const double tan_half = std::tan(cam.fovy_degrees * M_PI / 360.0);
  const double aspect = static_cast<double>(width) / height;
  // Columns of the camera frame: right (x), up (y), back (z).
  const mjtNum* R = cam.xmat;
  for (int row = 0; row < height; ++row) {
    for (int col = 0; col < width; ++col) {
      const double u = ((col + 0.5) / width * 2.0 - 1.0) * tan_half * aspect;
      const double v = (1.0 - (row + 0.5) / height * 2.0) * tan_half;
      mjtNum dir[3];
      for (int k = 0; k < 3; ++k) dir[k] = u * R[3 * k + 0] + v * R[3 * k + 1] - R[3 * k + 2];
      mju_normalize3(dir);
      int geom = -1;
      const mjtNum dist = mj_ray(m, d, cam.pos, dir, groups, 1, -1, &geom);
      std::uint8_t* px = &rgb[3 * (static_cast<std::size_t>(row) * width + col)];
      if (dist < 0 || geom < 0) {
        px[0] = 200, px[1] = 215, px[2] = 235;  // sky
        continue;
      }
      const float* c = m->geom_matid[geom] >= 0 ? m->mat_rgba + 4 * m->geom_matid[geom]
                                                : m->geom_rgba + 4 * geom;
      // Lambert-like shading from the surface normal, estimated from the
      // hit point's offset from the geom's centre (exact for spheres, and
      // for a box's faces close enough to read the picture).
      mjtNum hit[3], n[3];
      for (int k = 0; k < 3; ++k) hit[k] = cam.pos[k] + dist * dir[k];
      double shade = 0.75;
      if (m->geom_type[geom] == mjGEOM_PLANE) {
        shade = 0.85;
      } else {
        const mjtNum* gp = d->geom_xpos + 3 * geom;
        const mjtNum* gm = d->geom_xmat + 9 * geom;
        mjtNum local[3], off[3];
        for (int k = 0; k < 3; ++k) off[k] = hit[k] - gp[k];
        mju_mulMatTVec(local, gm, off, 3, 3);  // into the geom's frame
        if (m->geom_type[geom] == mjGEOM_BOX) {
          const mjtNum* sz = m->geom_size + 3 * geom;
          int axis = 0;
          double best = -1;
          for (int k = 0; k < 3; ++k) {
            const double f = std::abs(local[k]) / std::max(1e-9, sz[k]);
            if (f > best) best = f, axis = k;
          }
          mjtNum nl[3] = {0, 0, 0};
          nl[axis] = local[axis] > 0 ? 1 : -1;
          mju_mulMatVec(n, gm, nl, 3, 3);
        } else {
          for (int k = 0; k < 3; ++k) n[k] = off[k];
          mju_normalize3(n);
        }
        shade = 0.35 + 0.65 * std::abs(mju_dot3(n, dir));
      }
      for (int k = 0; k < 3; ++k)
        px[k] = static_cast<std::uint8_t>(std::clamp(255.0 * c[k] * shade, 0.0, 255.0));
    }
  }
}

}  // namespace horde
