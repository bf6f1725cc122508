// Recording a stream to a sensorimotor log and its sidecar, and replaying the
// log as a stream: the same observations, actions and b, bit for bit.
#include "horde/streams/recording.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>

#include "horde/streams/log_stream.h"

namespace horde {
namespace {

// A source with awkward doubles (sub-normals, long mantissas, a missing
// reading) that takes any action.
class ScriptedStream final : public Stream {
 public:
  explicit ScriptedStream(std::size_t steps) : steps_(steps) {
    info_ = {.source = "scripted",
             .robot = "scripted",
             .sensors = {"x", "y", "z"},
             .actions = {"go", "halt", "back"},
             .time_step = 0.1,
             .seed = 42};
  }
  const StreamInfo& info() const override { return info_; }
  Result<bool> next(StreamStep& s) override {
    if (t_ >= steps_) return false;
    ++t_;
    s.time = 0.1 * static_cast<double>(t_);
    s.sensors[0] = std::sin(static_cast<double>(t_) * 0.37) / 3.0;
    s.sensors[1] = t_ % 7 == 3 ? std::numeric_limits<double>::quiet_NaN()
                               : std::ldexp(1.0 + 1e-15 * static_cast<double>(t_), -1040);
    s.sensors[2] = 1e300 / static_cast<double>(t_);
    s.has_action = false;
    return true;
  }
  Status act(std::size_t a, double b) override {
    acts_.emplace_back(a, b);
    return Status::Ok();
  }
  std::vector<std::pair<std::size_t, double>> acts_;

 private:
  StreamInfo info_;
  std::size_t steps_;
  std::size_t t_ = 0;
};

class RecordingTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("horde_rec_" +
            std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::string Path(const std::string& n) const { return (dir_ / n).string(); }
  std::filesystem::path dir_;
};

TEST_F(RecordingTest, SidecarPathReplacesTheExtension) {
  EXPECT_EQ(sidecar_path("a/run.csv"), "a/run.json");
  EXPECT_EQ(sidecar_path("a/run"), "a/run.json");
}

TEST_F(RecordingTest, ReplayGivesTheRecordedObservationsActionsAndBBitForBit) {
  ScriptedStream inner(200);
  std::vector<std::vector<double>> seen;
  std::vector<std::pair<std::size_t, double>> taken;
  {
    auto rec = RecordingStream::create(inner, Path("run.csv"), "h.toml");
    ASSERT_TRUE(rec.ok()) << rec.status().message();
    std::vector<double> s(3);
    StreamStep step{.sensors = s};
    std::mt19937 rng(5);
    while (rec.value()->next(step).value()) {
      seen.push_back(s);
      const std::size_t a = rng() % 3;
      const double b = 1.0 / (1.0 + static_cast<double>(rng() % 1000) / 7.0);
      taken.emplace_back(a, b);
      ASSERT_TRUE(rec.value()->act(a, b).ok());
    }
    ASSERT_TRUE(rec.value()->close().ok());
  }
  EXPECT_EQ(inner.acts_, taken);  // the inner stream was given every action

  auto sc = read_sidecar(Path("run.json"));
  ASSERT_TRUE(sc.ok()) << sc.status().message();
  ASSERT_TRUE(sc.value().has_value());
  EXPECT_EQ(sc.value()->robot, "scripted");
  EXPECT_EQ(sc.value()->actions, (std::vector<std::string>{"go", "halt", "back"}));
  EXPECT_EQ(sc.value()->sensors, (std::vector<std::string>{"x", "y", "z"}));
  EXPECT_EQ(sc.value()->seed, 42u);
  EXPECT_EQ(sc.value()->rows, 200u);
  EXPECT_DOUBLE_EQ(sc.value()->time_step, 0.1);
  EXPECT_EQ(sc.value()->horde_file, "h.toml");

  auto log = LogStream::open(Path("run.csv"), {"go", "halt", "back"});
  ASSERT_TRUE(log.ok()) << log.status().message();
  EXPECT_EQ(log.value()->info().robot, "scripted");
  EXPECT_EQ(log.value()->info().seed, 42u);
  std::vector<double> s(3);
  StreamStep step{.sensors = s};
  std::size_t t = 0;
  while (log.value()->next(step).value()) {
    ASSERT_LT(t, seen.size());
    ASSERT_TRUE(step.has_action);
    EXPECT_EQ(step.action, taken[t].first);
    EXPECT_EQ(step.b, taken[t].second);  // bit for bit
    for (std::size_t i = 0; i < 3; ++i) {
      if (std::isnan(seen[t][i]))
        EXPECT_TRUE(std::isnan(s[i]));
      else
        EXPECT_EQ(s[i], seen[t][i]) << "row " << t << " sensor " << i;
    }
    EXPECT_TRUE(log.value()->act(step.action, step.b).ok());
    ++t;
  }
  EXPECT_EQ(t, seen.size());
}

TEST_F(RecordingTest, ALogRefusesAnActionItDidNotRecord) {
  ScriptedStream inner(3);
  {
    auto rec = RecordingStream::create(inner, Path("run.csv"));
    ASSERT_TRUE(rec.ok());
    std::vector<double> s(3);
    StreamStep step{.sensors = s};
    while (rec.value()->next(step).value()) ASSERT_TRUE(rec.value()->act(1, 0.5).ok());
  }  // closed by the destructor
  auto log = LogStream::open(Path("run.csv"), {"go", "halt", "back"});
  ASSERT_TRUE(log.ok());
  std::vector<double> s(3);
  StreamStep step{.sensors = s};
  ASSERT_TRUE(log.value()->next(step).value());
  const Status st = log.value()->act(2, 0.5);
  ASSERT_FALSE(st.ok());
  EXPECT_NE(st.message().find("run.csv:2: the log recorded action 1"), std::string::npos)
      << st.message();
}

TEST_F(RecordingTest, ABrokenSidecarIsNamed) {
  ScriptedStream inner(2);
  {
    auto rec = RecordingStream::create(inner, Path("run.csv"));
    ASSERT_TRUE(rec.ok());
    std::vector<double> s(3);
    StreamStep step{.sensors = s};
    while (rec.value()->next(step).value()) ASSERT_TRUE(rec.value()->act(0, 1.0).ok());
  }
  std::ofstream(Path("run.json")) << "{\"robot\": 3}";
  auto log = LogStream::open(Path("run.csv"), {"go", "halt", "back"});
  ASSERT_FALSE(log.ok());
  EXPECT_NE(log.status().message().find("run.json: field \"robot\""), std::string::npos)
      << log.status().message();
  std::ofstream(Path("run.json")) << "{\"robot\": ";
  log = LogStream::open(Path("run.csv"), {"go", "halt", "back"});
  ASSERT_FALSE(log.ok());
  EXPECT_NE(log.status().message().find("run.json: not a log sidecar"), std::string::npos)
      << log.status().message();
}

}  // namespace
}  // namespace horde
