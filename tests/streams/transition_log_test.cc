// The transition log's reader against inputs that once crashed it or were
// read wrong (docs/transition-log.md, "Limits"): every one is refused with
// the line and the field.
#include "horde/streams/transition_log.h"

#include <gtest/gtest.h>

#include <sstream>
#include <string>

namespace horde::cli {
namespace {

Status Read(const std::string& text, TransitionLog* out = nullptr) {
  std::istringstream in(text);
  Result<TransitionLog> log = read_transition_log(in, "log.jsonl", {});
  if (log.ok() && out != nullptr) *out = std::move(log).value();
  return log.ok() ? Status::Ok() : log.status();
}

constexpr char kLine[] = "{\"x\": [0], \"xp\": [1], \"r\": 1, \"gamma\": 0.5, \"rho\": 1}\n";

TEST(TransitionLogLimits, ALineNested60000DeepIsRefusedNotACrash) {
  std::string text = kLine;
  text += "{\"x\": ";
  text.append(60'000, '[');
  text.append(60'000, ']');
  text += "}\n";
  const Status s = Read(text);
  ASSERT_FALSE(s.ok());
  EXPECT_TRUE(s.message().starts_with("log.jsonl:2: field \"x\": nested deeper than 64 levels"))
      << s.message();
}

TEST(TransitionLogLimits, TextAfterANulByteIsNotIgnored) {
  // Before the NUL a whole valid line; after it, a second object.
  std::string line(kLine);
  line.insert(line.size() - 1, std::string("\0 {\"r\": 2}", 10));
  const Status s = Read(line);
  ASSERT_FALSE(s.ok());
  EXPECT_TRUE(s.message().starts_with("log.jsonl:1: control byte 0x00 (NUL) at column 54"))
      << s.message();
}

TEST(TransitionLogLimits, AnIntegerADoubleCannotHoldIsRefusedWithItsField) {
  const Status s =
      Read("{\"x\": [0], \"xp\": [1], \"r\": 123456789012345678, \"gamma\": 0.5, \"rho\": 1}\n");
  ASSERT_FALSE(s.ok());
  EXPECT_TRUE(s.message().starts_with(
      "log.jsonl:1: field \"r\": the integer 123456789012345678 at column 28 is beyond 2^53"))
      << s.message();
  // The largest exact one is read exactly.
  TransitionLog log;
  ASSERT_TRUE(
      Read("{\"x\": [0], \"xp\": [1], \"r\": 9007199254740992, \"gamma\": 0.5, \"rho\": 1}\n", &log)
          .ok());
  EXPECT_EQ(log.step(0).r, 9007199254740992.0);
}

TEST(TransitionLogLimits, ALineLongerThan16MiBIsRefusedWithItsLength) {
  // A string field of 17 MiB: the reader holds at most 16 MiB of it.
  std::string text = kLine;
  text += "{\"x\": [0], \"pad\": \"";
  text.append(17u << 20, 'a');
  text += "\"}\n";
  text += kLine;
  const Status s = Read(text);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("log.jsonl:2: the line is 17825813 bytes long, longer than the "
                             "limit of 16777216 bytes"),
            std::string::npos)
      << s.message().substr(0, 300);
  EXPECT_LT(s.message().size(), 400u);
}

TEST(TransitionLogLimits, ValidLinesAroundTheLimitsStillRead) {
  TransitionLog log;
  // 64 levels is the limit; the features are at level 2 and 3.
  std::string text = kLine;
  text += "{\"x\": [[0, 1e308]], \"xp\": [], \"r\": -0, \"gamma\": 1, \"rho\": 0}\r\n";
  ASSERT_TRUE(Read(text, &log).ok());
  ASSERT_EQ(log.size(), 2u);
  EXPECT_EQ(log.step(1).r, 0.0);
}

}  // namespace
}  // namespace horde::cli
