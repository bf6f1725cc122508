// The simulated Kobuki: its sensors answer its physics (bumpers at walls, the
// gyro's sign and drift, the slide when turning in place, the dock receivers'
// geometry, the camera's colours), and it is deterministic and robust.
#include "robots/kobuki.h"

#include <fmt/format.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <memory>
#include <random>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include "horde/robots/robot.h"

namespace horde {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;

// Sensor indices, as the brief fixes their order.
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
constexpr int kNearBits = 1 | 2 | 4;
constexpr int kFarCentre = 8, kFarLeft = 16, kFarRight = 32;
constexpr int kFarBits = kFarCentre | kFarLeft | kFarRight;

using Settings = std::vector<std::pair<std::string, std::string>>;

std::unique_ptr<Kobuki> MakeKobuki(Settings settings, std::uint64_t seed = 1, double noise = 1.0) {
  Result<std::unique_ptr<Kobuki>> r =
      Kobuki::make({.seed = seed, .noise = noise, .settings = std::move(settings)});
  EXPECT_TRUE(r.ok()) << r.status().message();
  return r.ok() ? std::move(r).value() : nullptr;
}

// A Kobuki reset at (x, y) facing heading_deg, camera off unless asked.
std::unique_ptr<Kobuki> KobukiAt(double x, double y, double heading_deg,
                                 const std::string& camera = "off", Settings more = {}) {
  Settings s = {{"camera", camera},
                {"start_x", fmt::format("{}", x)},
                {"start_y", fmt::format("{}", y)},
                {"start_heading", fmt::format("{}", heading_deg)}};
  for (auto& kv : more) s.push_back(std::move(kv));
  return MakeKobuki(std::move(s));
}

std::vector<double> Observe(const Robot& robot) {
  std::vector<double> s(robot.info().sensors.size());
  robot.observe(s);
  return s;
}

double Wrap(double a) { return std::remainder(a, 2.0 * kPi); }

TEST(KobukiRobot, NamesItsSensorsActionsAndTimeStepAsTheExperimentsUseThem) {
  Result<std::unique_ptr<Robot>> r = make_robot("kobuki");
  ASSERT_TRUE(r.ok()) << r.status().message();
  const RobotInfo& info = r.value()->info();
  const std::vector<std::string> first = {
      "bump_left", "bump_right",          "heading",
      "rot_vel",   "wheel_left_velocity", "wheel_right_velocity",
      "dock_left", "dock_centre",         "dock_right"};
  ASSERT_EQ(info.sensors.size(), first.size() + 40 * 30 * 3);
  for (std::size_t i = 0; i < first.size(); ++i) EXPECT_EQ(info.sensors[i].name, first[i]);
  EXPECT_EQ(info.sensors[kFirstPixel].name, "cam_0_0_r");
  EXPECT_EQ(info.sensors[kFirstPixel + 1].name, "cam_0_0_g");
  EXPECT_EQ(info.sensors[kFirstPixel + 2].name, "cam_0_0_b");
  EXPECT_EQ(info.sensors[kFirstPixel + 3].name, "cam_0_1_r");
  EXPECT_EQ(info.sensors[kFirstPixel + 3 * 40].name, "cam_1_0_r");
  EXPECT_EQ(info.sensors.back().name, "cam_29_39_b");
  ASSERT_EQ(info.action_sets.size(), 1u);
  EXPECT_EQ(info.action_sets[0].name, "drive");
  EXPECT_EQ(info.action_sets[0].actions,
            (std::vector<std::string>{"forward", "turn_left", "turn_right", "stop"}));
  EXPECT_EQ(info.time_steps, std::vector<double>{0.1});
  EXPECT_DOUBLE_EQ(r.value()->time_step(), 0.1);
  // Without the camera only the nine low-dimensional sensors remain.
  std::unique_ptr<Kobuki> k = MakeKobuki({{"camera", "off"}});
  EXPECT_EQ(k->info().sensors.size(), first.size());
}

TEST(KobukiDrive, ForwardMovesAtTwentyCentimetresPerSecondWithBothWheelsTurning) {
  std::unique_ptr<Kobuki> k = KobukiAt(-0.5, 0.0, 0.0);
  for (int i = 0; i < 20; ++i) k->step(Kobuki::kForward);
  const Kobuki::Pose p = k->pose();
  // 2 s at 0.2 m/s, less the 0.1 s time constant of the servo.
  EXPECT_NEAR(p.x - (-0.5), 0.38, 0.02);
  EXPECT_NEAR(p.y, 0.0, 1e-3);
  const std::vector<double> s = Observe(*k);
  EXPECT_NEAR(s[kWheelLeft], 0.2 / 0.038, 0.3);
  EXPECT_NEAR(s[kWheelRight], 0.2 / 0.038, 0.3);
  EXPECT_EQ(s[kBumpLeft] + s[kBumpRight], 0.0);
}

TEST(KobukiBumpers, DrivingForwardIntoAWallFiresBothBumpersAndStopsTheRobot) {
  // 0.52 m from the north wall, facing it head-on.
  std::unique_ptr<Kobuki> k = KobukiAt(0.0, 0.5, 90.0);
  int first_bump = -1;
  for (int t = 1; t <= 40 && first_bump < 0; ++t) {
    k->step(Kobuki::kForward);
    const std::vector<double> s = Observe(*k);
    if (s[kBumpLeft] + s[kBumpRight] > 0) {
      first_bump = t;
      EXPECT_EQ(s[kBumpLeft], 1.0);
      EXPECT_EQ(s[kBumpRight], 1.0);
    }
  }
  // 0.52 m at 0.2 m/s: about 2.7 s.
  EXPECT_GE(first_bump, 24);
  EXPECT_LE(first_bump, 30);
  const double y = k->pose().y;
  EXPECT_NEAR(y, 1.2 - 0.176, 0.01);  // the chassis touches the wall
  for (int t = 0; t < 10; ++t) k->step(Kobuki::kForward);
  EXPECT_NEAR(k->pose().y, y, 0.005);  // and the wall holds it
  const std::vector<double> s = Observe(*k);
  EXPECT_EQ(s[kBumpLeft], 1.0);
  EXPECT_EQ(s[kBumpRight], 1.0);
  EXPECT_LT(std::abs(s[kWheelLeft]), 0.5);  // stalled
}

TEST(KobukiBumpers, AnObliqueApproachFiresOnlyTheBumperOnTheWallsSide) {
  // Heading 45 degrees towards the north wall: it is on the robot's left.
  // Heading 135 degrees: on its right.
  for (const auto& [x, heading, wall_on_left] :
       {std::tuple{0.0, 45.0, true}, std::tuple{0.3, 135.0, false}}) {
    std::unique_ptr<Kobuki> k = KobukiAt(x, 0.5, heading);
    bool bumped = false;
    for (int t = 0; t < 60 && !bumped; ++t) {
      k->step(Kobuki::kForward);
      const std::vector<double> s = Observe(*k);
      if (s[kBumpLeft] + s[kBumpRight] == 0) continue;
      bumped = true;
      EXPECT_EQ(s[kBumpLeft], wall_on_left ? 1.0 : 0.0) << "heading " << heading;
      EXPECT_EQ(s[kBumpRight], wall_on_left ? 0.0 : 1.0) << "heading " << heading;
      EXPECT_GT(k->pose().y, 1.0);  // at the north wall, not at an obstacle
    }
    EXPECT_TRUE(bumped) << "heading " << heading;
  }
}

TEST(KobukiGyro, TurningLeftGivesPositiveRotVelAndIncreasingHeading) {
  std::unique_ptr<Kobuki> k = KobukiAt(0.0, 0.0, 0.0);
  double last = Observe(*k)[kHeading];
  for (int t = 1; t <= 10; ++t) {
    k->step(Kobuki::kTurnLeft);
    const std::vector<double> s = Observe(*k);
    EXPECT_GT(s[kHeading] - last, 0.01) << "step " << t;
    last = s[kHeading];
    if (t >= 4) {
      EXPECT_NEAR(s[kRotVel], 2 * kPi / 10, 0.05) << "step " << t;
      EXPECT_LT(s[kWheelLeft], -1.5);  // the left wheel backwards,
      EXPECT_GT(s[kWheelRight], 1.5);  // the right one forwards
    }
  }
  EXPECT_NEAR(last, k->pose().yaw, 0.02);  // the heading tracks the true yaw
  for (int t = 0; t < 5; ++t) k->step(Kobuki::kTurnRight);
  EXPECT_LT(Observe(*k)[kRotVel], -0.5);
  // The thesis's "about 100 steps to complete a cycle".
  std::unique_ptr<Kobuki> spin = KobukiAt(0.0, 0.0, 0.0);
  for (int t = 0; t < 100; ++t) spin->step(Kobuki::kTurnLeft);
  EXPECT_NEAR(spin->pose().yaw / (2 * kPi), 1.0, 0.05);
}

TEST(KobukiGyro, HeadingDriftsSlowlyWhileTheRobotStandsStill) {
  // 60 s at rest: the true yaw stays, the heading moves by this episode's
  // bias, 2-4 degrees per minute.
  double drift[2] = {0, 0};
  for (std::uint64_t seed : {1u, 2u}) {
    std::unique_ptr<Kobuki> k = MakeKobuki({{"camera", "off"}}, seed);
    auto mean_heading = [&](int steps) {
      double sum = 0;
      for (int t = 0; t < steps; ++t) {
        k->step(Kobuki::kStop);
        sum += Observe(*k)[kHeading];
      }
      return sum / steps;
    };
    const double before = mean_heading(20);  // t = 0.1 .. 2.0 s
    for (int t = 0; t < 560; ++t) k->step(Kobuki::kStop);
    const double after = mean_heading(20);  // t = 58.1 .. 60.0 s
    EXPECT_NEAR(k->pose().yaw, 0.0, 1e-9);
    const double per_minute = (after - before) / kDeg * (60.0 / 58.0);
    EXPECT_GE(std::abs(per_minute), 1.5) << "seed " << seed;
    EXPECT_LE(std::abs(per_minute), 4.5) << "seed " << seed;
    drift[seed - 1] = per_minute;
  }
  EXPECT_NE(drift[0], drift[1]);
  // Noiseless, the gyro is exact.
  std::unique_ptr<Kobuki> exact = MakeKobuki({{"camera", "off"}}, 1, /*noise=*/0.0);
  for (int t = 0; t < 600; ++t) exact->step(Kobuki::kStop);
  EXPECT_EQ(Observe(*exact)[kHeading], 0.0);
}

TEST(KobukiDrive, TurningInPlaceSlidesTheBaseSlightlySideways) {
  // Left for half a turn, then right: the time-to-align behaviour.
  auto displacement = [](Settings more) {
    std::unique_ptr<Kobuki> k = KobukiAt(0.0, 0.0, 0.0, "off", std::move(more));
    for (int t = 0; t < 50; ++t) k->step(Kobuki::kTurnLeft);
    for (int t = 0; t < 50; ++t) k->step(Kobuki::kTurnRight);
    return std::hypot(k->pose().x, k->pose().y);
  };
  const double slid = displacement({});
  EXPECT_GT(slid, 0.01);  // one revolution in all: about 2 cm
  EXPECT_LT(slid, 0.03);
  EXPECT_LT(displacement({{"slide", "0"}}), 1e-3);  // the slide, not numerics
}

TEST(KobukiDock, ReceiversSeeTheStationOnlyWhenFacingIt) {
  {  // Facing the station from 1.2 m on its centre line: far centre.
    const std::vector<double> s = Observe(*KobukiAt(0.0, 0.0, 0.0));
    EXPECT_TRUE(static_cast<int>(s[kDockCentre]) & kFarCentre) << s[kDockCentre];
    EXPECT_EQ(static_cast<int>(s[kDockCentre]) & kNearBits, 0);
    EXPECT_EQ(s[kDockLeft], 0.0);
    EXPECT_EQ(s[kDockRight], 0.0);
  }
  {  // Facing away: nothing, once the 0.2 s summary has passed.
    std::unique_ptr<Kobuki> k = KobukiAt(0.0, 0.0, 180.0);
    k->step(Kobuki::kStop);
    k->step(Kobuki::kStop);
    const std::vector<double> s = Observe(*k);
    EXPECT_EQ(s[kDockLeft] + s[kDockCentre] + s[kDockRight], 0.0);
  }
  {  // 0.3 m from it: near, not far.
    const std::vector<double> s = Observe(*KobukiAt(0.9, 0.0, 0.0));
    EXPECT_TRUE(static_cast<int>(s[kDockCentre]) & 2) << s[kDockCentre];
    EXPECT_EQ(static_cast<int>(s[kDockCentre]) & kFarBits, 0);
  }
  {  // On the station's own left (-y: it faces -x), facing it: far left only.
    const std::vector<double> s = Observe(*KobukiAt(0.3, -0.6, std::atan2(0.6, 1.055) / kDeg));
    EXPECT_EQ(s[kDockCentre], kFarLeft);
  }
  {  // Facing it with the red box in between: blocked; from a clear spot: seen.
    EXPECT_EQ(Observe(*KobukiAt(0.2, 1.0, std::atan2(-1.0, 1.155) / kDeg))[kDockCentre], 0.0);
    EXPECT_NE(Observe(*KobukiAt(0.2, 0.3, std::atan2(-0.3, 1.155) / kDeg))[kDockCentre], 0.0);
  }
  // One slow revolution from the centre: each receiver sees the station only
  // while it points at it (centre within its 15 degrees, the side ones
  // around +-60), give or take the 0.2 s OR and the jitter.
  std::unique_ptr<Kobuki> k = KobukiAt(0.0, 0.0, 0.0);
  int seen[3] = {0, 0, 0};
  for (int t = 0; t < 100; ++t) {
    k->step(Kobuki::kTurnLeft);
    const std::vector<double> s = Observe(*k);
    const double bearing = Wrap(-k->pose().yaw) / kDeg;  // of the station, robot frame
    if (s[kDockCentre] != 0) {
      ++seen[1];
      EXPECT_LE(std::abs(bearing), 27.0) << "t " << t;
    }
    if (s[kDockLeft] != 0) {
      ++seen[0];
      EXPECT_TRUE(bearing > 15 && bearing < 105) << bearing;
    }
    if (s[kDockRight] != 0) {
      ++seen[2];
      EXPECT_TRUE(bearing < -15 && bearing > -105) << bearing;
    }
  }
  EXPECT_GE(seen[1], 4);
  EXPECT_GE(seen[0], 10);
  EXPECT_GE(seen[2], 10);
  EXPECT_LE(seen[0] + seen[1] + seen[2], 60);  // and not from behind
}

TEST(KobukiCamera, ARedObstacleAheadFillsTheCentreWithRedAndTheWoodenWallDoesNot) {
  auto centre_colour = [](double x, double y, double heading) {
    std::unique_ptr<Kobuki> k = KobukiAt(x, y, heading, "40x30");
    EXPECT_EQ(k->camera_width(), 40);
    const std::vector<double> s = Observe(*k);
    double rgb[3] = {0, 0, 0};
    int n = 0;
    for (int row = 11; row < 19; ++row)
      for (int col = 16; col < 24; ++col, ++n)
        for (int c = 0; c < 3; ++c) rgb[c] += s[kFirstPixel + 3 * (row * 40 + col) + c];
    for (double& v : rgb) v /= n;
    return std::vector<double>{rgb[0], rgb[1], rgb[2]};
  };
  // 0.4 m from the red box's face.
  const std::vector<double> red = centre_colour(0.7, 0.05, 90.0);
  EXPECT_GT(red[0], 150);
  EXPECT_GT(red[0], 3 * red[1]);
  EXPECT_GT(red[0], 3 * red[2]);
  // 0.4 m from the south wall.
  const std::vector<double> wood = centre_colour(0.0, -0.6, -90.0);
  EXPECT_GT(wood[1], 0.6 * wood[0]);
  EXPECT_GT(wood[0], wood[2] + 40);
  EXPECT_GT(std::abs(wood[1] - red[1]), 60);
}

TEST(KobukiRobot, TheSameSeedGivesTheSameReadingsAndAnotherSeedDiffers) {
  auto run = [](std::uint64_t seed) {
    Result<std::unique_ptr<Robot>> r = make_robot("kobuki", {.seed = seed});
    EXPECT_TRUE(r.ok()) << r.status().message();
    Robot& robot = *r.value();
    std::mt19937 actions(7);
    std::vector<double> all = Observe(robot);
    for (int t = 0; t < 30; ++t) {
      robot.step(actions() % 4);
      const std::vector<double> s = Observe(robot);
      all.insert(all.end(), s.begin(), s.end());
    }
    return all;
  };
  const std::vector<double> a = run(5), b = run(5), c = run(6);
  EXPECT_TRUE(a == b);  // bit for bit
  ASSERT_EQ(a.size(), c.size());
  std::size_t differ = 0;
  for (std::size_t i = 0; i < a.size(); ++i) differ += a[i] != c[i];
  EXPECT_GT(differ, a.size() / 4);  // the noise is the seed's
}

TEST(KobukiRobot, BadOptionsAreRefusedWithMessagesThatNameThem) {
  auto error = [](RobotOptions o) {
    Result<std::unique_ptr<Robot>> r = make_robot("kobuki", o);
    EXPECT_FALSE(r.ok());
    return r.ok() ? std::string() : r.status().message();
  };
  EXPECT_NE(error({.settings = {{"start_x", "2"}}}).find("start_x"), std::string::npos);
  EXPECT_NE(error({.settings = {{"start_y", "abc"}}}).find("\"abc\""), std::string::npos);
  EXPECT_NE(error({.settings = {{"start_heading", "nan"}}}).find("start_heading"),
            std::string::npos);
  EXPECT_NE(error({.settings = {{"camera", "13x7"}}}).find("40x30"), std::string::npos);
  EXPECT_NE(error({.settings = {{"slide", "-1"}}}).find("slide"), std::string::npos);
  EXPECT_NE(error({.settings = {{"colour", "red"}}}).find("\"colour\""), std::string::npos);
  EXPECT_NE(error({.time_step = 0.03}).find("0.1 s"), std::string::npos);
  EXPECT_NE(error({.action_set = "wheels27"}).find("drive"), std::string::npos);
  EXPECT_NE(error({.noise = -1}).find("noise"), std::string::npos);
  // At run time: the camera is fixed, a start takes effect at the next reset.
  std::unique_ptr<Kobuki> k = MakeKobuki({});
  EXPECT_FALSE(k->set("camera", "20x15").ok());
  EXPECT_TRUE(k->set("camera", "40x30").ok());
  EXPECT_EQ(k->set("nothing", "1").code(), Status::Code::kNotFound);
  ASSERT_TRUE(k->set("start_x", "-0.5").ok());
  ASSERT_TRUE(k->set("start_heading", "90").ok());
  k->reset(1);
  EXPECT_DOUBLE_EQ(k->pose().x, -0.5);
  EXPECT_NEAR(k->pose().yaw, kPi / 2, 1e-12);
}

TEST(KobukiRobot, ALongRandomRunStaysFiniteInRangeAndInsideThePen) {
  std::unique_ptr<Kobuki> k = MakeKobuki({{"camera", "20x15"}}, 11);
  const std::vector<SensorInfo>& sensors = k->info().sensors;
  std::vector<double> s(sensors.size());
  std::mt19937 rng(3);
  int bumps = 0;
  int a = Kobuki::kForward;
  for (int t = 0; t < 2000; ++t) {
    // The collision behaviour, with spells of turning and stopping.
    if (rng() % 10 == 0) a = static_cast<int>(rng() % 4);
    k->step(static_cast<std::size_t>(a));
    k->observe(s);
    for (std::size_t i = 0; i < s.size(); ++i) {
      ASSERT_TRUE(std::isfinite(s[i])) << sensors[i].name << " at step " << t;
      ASSERT_GE(s[i], sensors[i].min) << sensors[i].name;
      ASSERT_LE(s[i], sensors[i].max) << sensors[i].name;
      if (i < kHeading || (i >= kDockLeft && i <= kDockRight) || i >= kFirstPixel) {
        ASSERT_EQ(s[i], std::round(s[i])) << sensors[i].name;  // integral readings
      }
    }
    bumps += s[kBumpLeft] + s[kBumpRight] > 0;
    const Kobuki::Pose p = k->pose();
    ASSERT_LT(std::abs(p.x), 1.5 - 0.17);
    ASSERT_LT(std::abs(p.y), 1.2 - 0.17);
  }
  EXPECT_GT(bumps, 0);
  EXPECT_EQ(k->counters().at(0), (std::pair<std::string, std::uint64_t>{"physics_resets", 0}));
  EXPECT_NEAR(k->time(), 200.0, 1e-6);
}

TEST(KobukiRobot, PictureShowsTheRobotWhereItIs) {
  std::vector<std::uint8_t> here, there;
  KobukiAt(0.0, 0.0, 0.0)->picture(160, 120, here);
  KobukiAt(-1.0, 0.8, 0.0)->picture(160, 120, there);
  ASSERT_EQ(here.size(), 3u * 160 * 120);
  ASSERT_EQ(there.size(), here.size());
  int differ = 0;
  for (std::size_t i = 0; i < here.size(); i += 3)
    differ += here[i] != there[i] || here[i + 1] != there[i + 1] || here[i + 2] != there[i + 2];
  EXPECT_GT(differ, 100);  // the robot moved in the picture
}

}  // namespace
}  // namespace horde
