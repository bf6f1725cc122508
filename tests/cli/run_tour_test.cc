// The README's tour as a new user follows it, each command run as a process:
// the time-to-obstacle example reaches the wall on the simulated robot and its
// returns are counted, the live example's fake robot turns where the demon's
// question ends, and running `horde run` twice keeps the first run's report.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "horde/questions/horde_file.h"
#include "support/test_util.h"

namespace horde {
namespace {

using testing::HordeBinary;
using testing::RunCommand;

const std::string kSource = HORDE_SOURCE_DIR;
const std::string kTimeToObstacle = kSource + "/examples/hordes/time_to_obstacle.toml";

class HordeRunTour : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("horde_runtour_" +
            std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::string Path(const std::string& n) const { return (dir_ / n).string(); }
  // Runs `horde ARGS` inside the test's folder, as a user in a fresh folder would.
  int Run(const std::string& args, std::string* out, std::string* err) {
    return RunCommand("cd " + dir_.string() + " && " + HordeBinary() + " " + args, out, err);
  }
  static std::string Slurp(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
  }
  // The cells of each row of a CSV file with a header, by the header's names.
  static std::vector<std::vector<std::string>> Rows(const std::string& path,
                                                    std::vector<std::string>* header) {
    std::ifstream in(path);
    std::vector<std::vector<std::string>> rows;
    for (std::string line; std::getline(in, line);) {
      std::vector<std::string> cells;
      std::stringstream ss(line);
      for (std::string c; std::getline(ss, c, ',');) cells.push_back(c);
      if (header->empty())
        *header = cells;
      else
        rows.push_back(cells);
    }
    return rows;
  }
  static std::size_t Column(const std::vector<std::string>& header, const std::string& name) {
    return static_cast<std::size_t>(std::find(header.begin(), header.end(), name) - header.begin());
  }
  std::filesystem::path dir_;
};

// The demon's end: gamma = "ir0 <= N".
int DemonThreshold() {
  const Result<HordeSpec> spec = load_horde_file(kTimeToObstacle);
  EXPECT_TRUE(spec.ok()) << spec.status().message();
  if (!spec.ok()) return -1;
  std::smatch m;
  const std::string gamma = spec.value().demons.at(0).gamma.text;
  EXPECT_TRUE(std::regex_search(gamma, m, std::regex(R"(^ir0 <= (\d+)$)"))) << gamma;
  return m.empty() ? -1 : std::stoi(m[1]);
}

TEST_F(HordeRunTour, TimeToObstacleReachesTheWallAndItsReturnsAreCounted) {
  std::string out, err;
  ASSERT_EQ(Run("run " + kTimeToObstacle + " --robot critterbot --steps 3000 --quiet --record " +
                    Path("run.csv") + " --out " + Path("pred.csv"),
                &out, &err),
            0)
      << err;
  const int threshold = DemonThreshold();
  // The behaviour drives the front IR reading past the demon's threshold.
  std::vector<std::string> header;
  const auto log = Rows(Path("run.csv"), &header);
  ASSERT_EQ(log.size(), 3000u);
  const std::size_t ir0 = Column(header, "ir0");
  ASSERT_LT(ir0, header.size());
  std::size_t at_wall = 0;
  for (const auto& row : log) at_wall += std::stod(row.at(ir0)) > threshold;
  EXPECT_GT(at_wall, 20u);
  // The summary counts returns: the behaviour drove forward all the way to
  // the wall again and again.
  const std::size_t line = out.find("\ntime_to_obstacle,");
  ASSERT_NE(line, std::string::npos) << out;
  const std::size_t counted = std::stoul(out.substr(line + 18));
  EXPECT_GT(counted, 500u) << out;
  // The prediction tracks the return: its error over the last quarter of
  // the counted returns is well below that over the first.
  header.clear();
  const auto returns = Rows(Path("pred.csv.returns.csv"), &header);
  std::vector<double> errors;
  for (const auto& row : returns)
    if (std::stod(row.at(Column(header, "weight"))) > 0)
      errors.push_back(std::stod(row.at(Column(header, "prediction"))) -
                       std::stod(row.at(Column(header, "return"))));
  ASSERT_EQ(errors.size(), counted);
  auto rmse = [&](std::size_t from, std::size_t to) {
    double s = 0;
    for (std::size_t i = from; i < to; ++i) s += errors[i] * errors[i];
    return std::sqrt(s / static_cast<double>(to - from));
  };
  const std::size_t q = errors.size() / 4;
  EXPECT_LT(rmse(3 * q, errors.size()), 0.6 * rmse(0, q));
}

TEST_F(HordeRunTour, TheFakeRobotTurnsWhereTheDemonsQuestionEnds) {
  const std::string robot = Slurp(kSource + "/examples/live/fake_robot.py");
  std::smatch m;
  ASSERT_TRUE(std::regex_search(robot, m, std::regex(R"(\nNEAR_WALL = (\d+)\n)")));
  const int threshold = DemonThreshold();
  EXPECT_EQ(std::stoi(m[1]), threshold);
  // The file's own behaviour backs away at the same reading.
  const Result<HordeSpec> spec = load_horde_file(kTimeToObstacle);
  ASSERT_TRUE(spec.ok()) << spec.status().message();
  const std::size_t backing = spec.value().find_signal("backing");
  ASSERT_NE(backing, kNone);
  EXPECT_NE(spec.value().signals[backing].formula.text.find("ir0 > " + std::to_string(threshold)),
            std::string::npos)
      << spec.value().signals[backing].formula.text;
}

TEST_F(HordeRunTour, RunningTheDefaultRunTwiceKeepsTheFirstReport) {
  std::string out, err;
  ASSERT_EQ(Run("run --steps 100 --quiet", &out, &err), 0) << err;
  EXPECT_NE(out.find("report: horde-run/report.md"), std::string::npos) << out;
  const std::string first = Slurp(Path("horde-run/predictions.csv"));
  ASSERT_FALSE(first.empty());
  // The second run says where its report goes, and leaves the first alone.
  ASSERT_EQ(Run("run --steps 50 --quiet", &out, &err), 0) << err;
  EXPECT_NE(err.find("horde-run holds an earlier run's report"), std::string::npos) << err;
  EXPECT_NE(out.find("report: horde-run-2/report.md"), std::string::npos) << out;
  EXPECT_EQ(Slurp(Path("horde-run/predictions.csv")), first);
  EXPECT_TRUE(std::filesystem::exists(Path("horde-run-2/report.md")));
  EXPECT_NE(Slurp(Path("horde-run-2/predictions.csv")), first);
  // A given --report folder is kept the same way.
  ASSERT_EQ(Run("run --steps 50 --quiet --report mine/", &out, &err), 0) << err;
  ASSERT_EQ(Run("run --steps 50 --quiet --report mine/", &out, &err), 0) << err;
  EXPECT_NE(out.find("report: mine-2/report.md"), std::string::npos) << out;
}

}  // namespace
}  // namespace horde
