// A log's sidecar is checked against its specification
// (docs/sensorimotor-log.md, "The sidecar") and against the log it
// describes.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "horde/streams/log_stream.h"
#include "horde/streams/recording.h"

namespace horde {
namespace {

class SidecarTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("horde-sidecar-test-" + std::to_string(::getpid()) + "-" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
    std::ofstream(Path("run.csv")) << "time,action,b,ir0,light\n0,go,1,0.5,1\n0.1,halt,0.5,,2\n";
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::string Path(const std::string& n) const { return (dir_ / n).string(); }
  void Sidecar(const std::string& text) const { std::ofstream(Path("run.json")) << text; }
  // The message of opening run.csv with the horde's actions go and halt, or "".
  std::string Open(std::vector<std::string> actions = {"go", "halt"}) const {
    auto log = LogStream::open(Path("run.csv"), std::move(actions));
    return log.ok() ? "" : log.status().message();
  }
  std::filesystem::path dir_;
};

constexpr char kGood[] =
    R"({"format": "horde sensorimotor log sidecar", "version": 1, "log": "run.csv",
        "robot": "r", "source": "s", "sensors": ["ir0", "light"],
        "actions": ["go", "halt", "back"], "time_step": 0.1, "seed": 18446744073709551615,
        "rows": 2, "horde_file": "h.toml"})";

TEST_F(SidecarTest, AWholeSidecarIsRead) {
  Sidecar(kGood);
  EXPECT_EQ(Open(), "");
  auto sc = read_sidecar(Path("run.json"));
  ASSERT_TRUE(sc.ok()) << sc.status().message();
  EXPECT_EQ(sc.value()->seed, 18446744073709551615u);  // a 64-bit seed, exactly
  EXPECT_EQ(sc.value()->actions.size(), 3u);
}

TEST_F(SidecarTest, AnEmptyObjectIsRefusedNamingTheFirstMissingKey) {
  Sidecar("{}");
  EXPECT_EQ(Open(), Path("run.json") +
                        ": not a log sidecar: the required field \"format\" is missing "
                        "(docs/sensorimotor-log.md)");
}

TEST_F(SidecarTest, EveryRequiredKeyIsNeeded) {
  for (const char* key : {"format", "version", "sensors", "actions", "time_step"}) {
    std::string text = kGood;
    const std::string quoted = std::string("\"") + key + "\":";
    const std::size_t at = text.find(quoted);
    ASSERT_NE(at, std::string::npos) << key;
    text.replace(at, quoted.size(), "\"other_" + std::string(key) + "\":");
    Sidecar(text);
    EXPECT_NE(Open().find(std::string("the required field \"") + key + "\" is missing"),
              std::string::npos)
        << key << ": " << Open();
  }
}

TEST_F(SidecarTest, AnotherFormatOrVersionIsRefused) {
  std::string text = kGood;
  text.replace(text.find("horde sensorimotor log sidecar"), 5, "other");
  Sidecar(text);
  EXPECT_NE(Open().find("field \"format\" is \"other sensorimotor log sidecar\""),
            std::string::npos)
      << Open();
  text = kGood;
  text.replace(text.find("\"version\": 1"), 12, "\"version\": 2");
  Sidecar(text);
  EXPECT_NE(Open().find("field \"version\" is 2"), std::string::npos) << Open();
}

TEST_F(SidecarTest, SensorsThatAreNotTheHeadersAreRefusedNamingBoth) {
  std::string text = kGood;
  text.replace(text.find("[\"ir0\", \"light\"]"), 16, "[\"light\", \"ir0\"]");
  Sidecar(text);
  EXPECT_EQ(Open(), Path("run.json") +
                        ": the sidecar's sensors are not the log's: the sidecar names [light, "
                        "ir0], the header of " +
                        Path("run.csv") + " [ir0, light]");
}

TEST_F(SidecarTest, AnActionTheSidecarDoesNotNameIsRefusedNamingBoth) {
  Sidecar(kGood);
  EXPECT_EQ(Open({"go", "jump"}),
            Path("run.json") +
                ": action \"jump\" is not among the sidecar's actions [go, halt, back], but the "
                "log " +
                Path("run.csv") + " is read with the actions [go, jump]");
}

TEST_F(SidecarTest, WrongTypesAreRefusedWithAShortQuote) {
  std::string text = kGood;
  text.replace(text.find("\"robot\": \"r\""), 12,
               "\"robot\": [\"" + std::string(100'000, 'r') + "\"]");
  Sidecar(text);
  const std::string m = Open();
  EXPECT_NE(m.find("field \"robot\" has the wrong type: expected a string, got [\"rrr"),
            std::string::npos)
      << m.substr(0, 300);
  EXPECT_LT(m.size(), 400u);
  text = kGood;
  text.replace(text.find("0.1"), 3, "-1");
  Sidecar(text);
  EXPECT_NE(Open().find("field \"time_step\" has the wrong type: expected a number of seconds > 0"),
            std::string::npos)
      << Open();
}

TEST_F(SidecarTest, ASidecarLargerThan16MiBIsRefusedUnread) {
  std::string text = kGood;
  text.insert(text.size() - 1, ", \"pad\": \"" + std::string(16u << 20, ' ') + "\"");
  Sidecar(text);
  EXPECT_EQ(Open(), Path("run.json") + ": not a log sidecar: larger than 16777216 bytes");
}

TEST_F(SidecarTest, ASidecarNestedTooDeepOrWithANulIsRefused) {
  Sidecar("{\"robot\": " + std::string(100, '[') + std::string(100, ']') + "}");
  EXPECT_NE(Open().find("not a log sidecar: field \"robot\": nested deeper than 64 levels"),
            std::string::npos)
      << Open();
  Sidecar(std::string(kGood) + std::string("\0{}", 3));
  EXPECT_NE(Open().find("not a log sidecar: control byte 0x00 (NUL)"), std::string::npos) << Open();
}

}  // namespace
}  // namespace horde
