// The limits of every JSON input (json_line.h, docs/robustness.md): depth,
// control bytes, integers a double cannot hold, line length, and the
// excerpts messages quote.
#include "horde/streams/json_line.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

namespace horde {
namespace {

using nlohmann::json;

std::string Nested(std::size_t depth) {
  return std::string(depth, '[') + "1" + std::string(depth, ']');
}

TEST(JsonLine, NestingUpToTheLimitParsesAndOneDeeperIsRefusedAtItsColumn) {
  json j;
  EXPECT_TRUE(parse_json_line(Nested(64), kTransitionLogLimits, &j).ok());
  const Status s = parse_json_line(Nested(65), kTransitionLogLimits, &j);
  ASSERT_FALSE(s.ok());
  // The 65th '[' is byte 65.
  EXPECT_NE(s.message().find("nested deeper than 64 levels at column 65"), std::string::npos)
      << s.message();
}

TEST(JsonLine, SixtyThousandLevelsAreRefusedWithoutRecursion) {
  json j;
  const std::string deep = "{\"x\": " + Nested(60'000) + "}";
  std::string field;
  const Status s = parse_json_line(deep, kTransitionLogLimits, &j, &field);
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(field, "x");
  EXPECT_NE(s.message().find("nested deeper than 64"), std::string::npos) << s.message();
}

TEST(JsonLine, BracketsInsideStringsDoNotCountAsNesting) {
  json j;
  ASSERT_TRUE(
      parse_json_line("{\"a\": \"" + std::string(1000, '[') + "\\\"{\"}", kTransitionLogLimits, &j)
          .ok());
  EXPECT_EQ(j["a"].get<std::string>().size(), 1002u);
}

TEST(JsonLine, ANulByteRefusesTheLineAndNamesItsColumn) {
  json j;
  // nlohmann stops at a NUL: without the scan this line would parse as {"r": 1}.
  std::string line = "{\"r\": 1}";
  line += '\0';
  line += "{\"r\": 2}";
  const Status s = parse_json_line(line, kTransitionLogLimits, &j);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("control byte 0x00 (NUL) at column 9"), std::string::npos)
      << s.message();
}

TEST(JsonLine, ControlBytesAreRefusedTabsAndCarriageReturnsAreBlanks) {
  json j;
  EXPECT_TRUE(parse_json_line("{\t\"a\":\t1}\r", kTransitionLogLimits, &j).ok());
  const Status s = parse_json_line("{\"a\": 1\x01}", kTransitionLogLimits, &j);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("control byte 0x01 at column 8"), std::string::npos) << s.message();
}

TEST(JsonLine, IntegersBeyondTwoToThe53AreRefusedWithTheirKey) {
  json j;
  EXPECT_TRUE(parse_json_line("{\"r\": 9007199254740992}", kTransitionLogLimits, &j).ok());
  EXPECT_EQ(j["r"].get<double>(), 9007199254740992.0);
  EXPECT_TRUE(parse_json_line("{\"r\": -9007199254740992}", kTransitionLogLimits, &j).ok());
  // Floats round by definition: 1e300 and 123456789012345678.0 are floats.
  EXPECT_TRUE(parse_json_line("{\"r\": 123456789012345678.0}", kTransitionLogLimits, &j).ok());
  std::string field;
  Status s = parse_json_line("{\"x\": [1, 2], \"r\": 123456789012345678}", kTransitionLogLimits, &j,
                             &field);
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(field, "r");
  EXPECT_NE(s.message().find("the integer 123456789012345678 at column 20 is beyond 2^53"),
            std::string::npos)
      << s.message();
  // 2^53 + 1 is the first integer a double does not hold.
  s = parse_json_line("{\"sensors\": {\"ir0\": -9007199254740993}}", kLiveLineLimits, &j);
  ASSERT_FALSE(s.ok());
  EXPECT_TRUE(s.message().starts_with("field \"ir0\": the integer -9007199254740993"))
      << s.message();
  // Digits in strings are text.
  EXPECT_TRUE(parse_json_line("{\"n\": \"123456789012345678\"}", kTransitionLogLimits, &j).ok());
}

TEST(JsonLine, SidecarsKeepSixtyFourBitIntegers) {
  json j;
  ASSERT_TRUE(parse_json_line("{\"seed\": 18446744073709551615}", kSidecarLimits, &j).ok());
  EXPECT_EQ(j["seed"].get<std::uint64_t>(), 18446744073709551615u);
}

TEST(JsonLine, MalformedJsonNamesTheColumnAndTheField) {
  json j;
  std::string field;
  const Status s = parse_json_line("{\"x\": [1, 2,, 3]}", kTransitionLogLimits, &j, &field);
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(field, "x");
  EXPECT_TRUE(s.message().starts_with("malformed JSON at column 13: ")) << s.message();
}

TEST(JsonLine, ALineLongerThanTheLimitIsRefusedWithAShortQuote) {
  json j;
  const JsonLineLimits limits{.max_bytes = 1000};
  const std::string line = "\"" + std::string(5000, 'a') + "\"";
  const Status s = parse_json_line(line, limits, &j);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("the line is 5002 bytes long, longer than the limit of 1000 bytes"),
            std::string::npos)
      << s.message();
  EXPECT_NE(s.message().find("... (4802 more bytes)"), std::string::npos) << s.message();
  EXPECT_LT(s.message().size(), 400u);
}

TEST(JsonLine, ExcerptsAreCutAt200BytesAndSayHowMuchIsLeft) {
  EXPECT_EQ(quote_excerpt("abc"), "\"abc\"");
  const std::string q = quote_excerpt(std::string(12'345'678, 'x'));
  EXPECT_EQ(q, "\"" + std::string(200, 'x') + "\"... (12345478 more bytes)");
  // Never inside a UTF-8 sequence: "é" is two bytes.
  std::string e;
  for (int i = 0; i < 150; ++i) e += "\xC3\xA9";
  const std::string qe = quote_excerpt(e);
  EXPECT_EQ(qe, "\"" + e.substr(0, 200) + "\"... (100 more bytes)");
  EXPECT_EQ(dump_excerpt(json(std::string(300, 'y'))),
            "\"" + std::string(199, 'y') + "... (102 more bytes)");
}

TEST(JsonLine, ReadBoundedLineHoldsAtMostTheLimitAndCountsTheRest) {
  std::istringstream in("short\n" + std::string(200'000, 'z') + "\n\nlast");
  std::string line;
  std::size_t length = 0;
  ASSERT_EQ(read_bounded_line(in, 1000, &line, &length), LineRead::kLine);
  EXPECT_EQ(line, "short");
  ASSERT_EQ(read_bounded_line(in, 1000, &line, &length), LineRead::kTooLong);
  EXPECT_EQ(line.size(), 1000u);
  EXPECT_EQ(length, 200'000u);
  ASSERT_EQ(read_bounded_line(in, 1000, &line, &length), LineRead::kLine);
  EXPECT_EQ(line, "");
  ASSERT_EQ(read_bounded_line(in, 1000, &line, &length), LineRead::kLine);
  EXPECT_EQ(line, "last");
  EXPECT_EQ(read_bounded_line(in, 1000, &line, &length), LineRead::kEnd);
}

TEST(JsonLine, ReadBoundedLineKeepsALineOfExactlyTheBufferSize) {
  // 65,535 bytes fill getline's buffer to the byte; the '\n' after them ends the line.
  const std::string a(65'535, 'a'), b(65'536, 'b');
  std::istringstream in(a + "\n" + b + "\n");
  std::string line;
  std::size_t length = 0;
  ASSERT_EQ(read_bounded_line(in, 1 << 20, &line, &length), LineRead::kLine);
  EXPECT_EQ(line, a);
  ASSERT_EQ(read_bounded_line(in, 1 << 20, &line, &length), LineRead::kLine);
  EXPECT_EQ(line, b);
  EXPECT_EQ(read_bounded_line(in, 1 << 20, &line, &length), LineRead::kEnd);
}

}  // namespace
}  // namespace horde
