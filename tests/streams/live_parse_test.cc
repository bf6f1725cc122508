// The live protocol's lines go through the same limits as every JSON input
// (json_line.h): a line that breaks one is skipped as malformed, with what
// it broke, and the session goes on.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>

#include "horde/streams/live_stream.h"

namespace horde {
namespace {

constexpr char kHello[] =
    "{\"type\":\"hello\",\"sensors\":[\"a\",\"b\"],\"actions\":[\"go\",\"stop\"],"
    "\"time_step\":0.1}\n";

// Plays `lines` as the robot's side of a session; the observations seen and
// the warnings printed.
struct Played {
  std::vector<std::vector<double>> observations;
  std::string warnings;
  std::uint64_t malformed = 0;
  std::string error;
};

Played Play(const std::string& lines) {
  char path[] = "/tmp/horde-live-parse-XXXXXX";
  const int fd = ::mkstemp(path);
  EXPECT_GE(fd, 0);
  std::ofstream(path, std::ios::binary) << lines;
  const int out = ::open("/dev/null", O_WRONLY);
  std::ostringstream warnings;
  LiveStreamOptions options;
  options.stop = nullptr;
  options.warnings = &warnings;
  Played p;
  {
    auto live = LiveStream::open_fds(fd, out, "robot", options);
    if (!live.ok()) {
      p.error = live.status().message();
    } else {
      std::vector<double> s(2);
      StreamStep step{.sensors = s};
      while (live.value()->next(step).value()) {
        p.observations.push_back(s);
        EXPECT_TRUE(live.value()->act(0, 1.0).ok());
      }
      p.malformed = live.value()->counters().malformed;
    }
  }
  p.warnings = warnings.str();
  ::close(fd);
  ::close(out);
  ::unlink(path);
  return p;
}

TEST(LiveParse, AnObservationWithANulByteIsMalformedNotCutShort) {
  // Before the NUL: a whole valid observation.
  std::string lines = kHello;
  lines.append("{\"type\":\"observation\",\"sensors\":[1,2]}\0junk\n", 44);
  lines += "{\"type\":\"observation\",\"sensors\":[3,4]}\n";
  const Played p = Play(lines);
  ASSERT_EQ(p.observations.size(), 1u) << p.warnings;
  EXPECT_EQ(p.observations[0], (std::vector<double>{3, 4}));
  EXPECT_EQ(p.malformed, 1u);
  EXPECT_NE(p.warnings.find("robot: line 2: control byte 0x00 (NUL) at column 39"),
            std::string::npos)
      << p.warnings;
}

TEST(LiveParse, DeepNestingAndInexactIntegersAreMalformed) {
  std::string lines = kHello;
  lines += "{\"type\":\"observation\",\"sensors\":";
  lines.append(10'000, '[');
  lines += "\n{\"type\":\"observation\",\"sensors\":[9007199254740993,1]}\n";
  lines += "{\"type\":\"observation\",\"sensors\":[9007199254740992,1]}\n";
  const Played p = Play(lines);
  ASSERT_EQ(p.observations.size(), 1u) << p.warnings;
  EXPECT_EQ(p.observations[0][0], 9007199254740992.0);
  EXPECT_EQ(p.malformed, 2u);
  EXPECT_NE(p.warnings.find("line 2: field \"sensors\": nested deeper than 64 levels"),
            std::string::npos)
      << p.warnings;
  EXPECT_NE(p.warnings.find("line 3: field \"sensors\": the integer 9007199254740993"),
            std::string::npos)
      << p.warnings;
}

TEST(LiveParse, AHelloWithANulIsRefused) {
  std::string hello = kHello;
  hello.insert(hello.size() - 1, 1, '\0');
  const Played p = Play(hello);
  EXPECT_NE(p.error.find("line 1: bad hello: control byte 0x00 (NUL) at column"), std::string::npos)
      << p.error;
}

TEST(LiveParse, MessagesQuoteAtMost200BytesOfAValue) {
  std::string lines = kHello;
  lines += "{\"type\":\"";
  lines.append(100'000, 't');
  lines += "\"}\n";
  const Played p = Play(lines);
  EXPECT_EQ(p.malformed, 1u);
  EXPECT_NE(p.warnings.find("more bytes)"), std::string::npos) << p.warnings.substr(0, 300);
  EXPECT_LT(p.warnings.size(), 400u) << p.warnings.substr(0, 300);
}

}  // namespace
}  // namespace horde
