// The sensorimotor log (docs/sensorimotor-log.md): logs written here inline,
// read back row by row; the writer's output read back bit-exactly; every kind
// of malformed log refused with a message naming the file, line and column;
// missing readings kept as NaN and counted; a long log streamed in constant
// memory.
#include "horde/streams/sensorimotor_log.h"

#include <gtest/gtest.h>
#include <malloc.h>
#include <unistd.h>

#include <bit>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>
#include <system_error>
#include <vector>

namespace horde {
namespace {

// This process's directory for the files the tests write (ctest may run
// several test processes at once).
std::filesystem::path TempDir() {
  return std::filesystem::temp_directory_path() /
         ("horde_sensorimotor_log_test_" + std::to_string(getpid()));
}

// A path in TempDir().
std::string TempPath(const std::string& name) {
  std::filesystem::create_directories(TempDir());
  return (TempDir() / name).string();
}

// Removes what each test wrote.
class SensorimotorLogTest : public ::testing::Test {
 protected:
  void TearDown() override {
    std::error_code ignored;
    std::filesystem::remove_all(TempDir(), ignored);
  }
};

// Writes `content` to a file called `name` and returns its path.
std::string WriteFile(const std::string& name, const std::string& content) {
  const std::string path = TempPath(name);
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << content;
  return path;
}

// One row as the tests compare it, with its own storage.
struct OwnedRow {
  double time = 0.0;
  std::size_t action = 0;
  double b = 0.0;
  std::vector<double> sensors;
  std::vector<double> distribution;
  std::size_t line = 0;
  std::size_t n_missing = 0;
};

// Every row of an open log, or the first error's message.
struct ReadResult {
  std::vector<OwnedRow> rows;
  std::string error;  // empty when the whole log was read
};

ReadResult ReadAll(SensorimotorLogReader& log) {
  ReadResult out;
  std::vector<double> sensors(log.sensors().size());
  std::vector<double> distribution(log.has_distribution() ? log.n_actions() : 0);
  SensorimotorRow row{.sensors = sensors, .distribution = distribution};
  for (;;) {
    Result<bool> more = log.next(row);
    if (!more.ok()) {
      out.error = more.status().message();
      return out;
    }
    if (!more.value()) return out;
    out.rows.push_back({.time = row.time,
                        .action = row.action,
                        .b = row.b,
                        .sensors = sensors,
                        .distribution = distribution,
                        .line = row.line,
                        .n_missing = row.n_missing});
  }
}

// The message of the first error met opening or reading `content` as `name`,
// with the file's directory left out.
std::string FirstError(const std::string& name, const std::string& content,
                       SensorimotorLogOptions options = {}) {
  const std::string path = WriteFile(name, content);
  Result<SensorimotorLogReader> log = SensorimotorLogReader::open(path, std::move(options));
  std::string message = log.ok() ? ReadAll(log.value()).error : log.status().message();
  if (message.starts_with(path)) message.replace(0, path.size(), name);
  return message;
}

// Reads `content` as a log that must be valid.
ReadResult ReadValid(const std::string& content, SensorimotorLogOptions options = {},
                     std::vector<std::string>* sensors = nullptr) {
  Result<SensorimotorLogReader> log =
      SensorimotorLogReader::open(WriteFile("valid.csv", content), std::move(options));
  EXPECT_TRUE(log.ok()) << log.status().message();
  if (!log.ok()) return {};
  if (sensors != nullptr) *sensors = log.value().sensors();
  ReadResult r = ReadAll(log.value());
  EXPECT_EQ(r.error, "");
  return r;
}

std::uint64_t Bits(double v) { return std::bit_cast<std::uint64_t>(v); }

TEST_F(SensorimotorLogTest, ReadsTheSingleProbabilityForm) {
  std::vector<std::string> sensors;
  const ReadResult r = ReadValid(
      "time,action,b,ir_front,speed\n"
      "0,1,0.5,0.25,-3\n"
      "0.1,0,1,1e-3,2.5\n",
      {}, &sensors);
  EXPECT_EQ(sensors, (std::vector<std::string>{"ir_front", "speed"}));
  ASSERT_EQ(r.rows.size(), 2u);
  EXPECT_EQ(r.rows[0].time, 0.0);
  EXPECT_EQ(r.rows[0].action, 1u);
  EXPECT_EQ(r.rows[0].b, 0.5);
  EXPECT_EQ(r.rows[0].sensors, (std::vector<double>{0.25, -3.0}));
  EXPECT_EQ(r.rows[0].line, 2u);
  EXPECT_EQ(r.rows[1].time, 0.1);
  EXPECT_EQ(r.rows[1].action, 0u);
  EXPECT_EQ(r.rows[1].b, 1.0);
  EXPECT_EQ(r.rows[1].sensors, (std::vector<double>{1e-3, 2.5}));
  EXPECT_EQ(r.rows[1].line, 3u);
}

TEST_F(SensorimotorLogTest, RequiredColumnsMayComeInAnyOrder) {
  std::vector<std::string> sensors;
  const ReadResult r = ReadValid(
      "light,b,time,sonar,action\n"
      "7,0.25,1.5,8,2\n",
      {}, &sensors);
  EXPECT_EQ(sensors, (std::vector<std::string>{"light", "sonar"}));
  ASSERT_EQ(r.rows.size(), 1u);
  EXPECT_EQ(r.rows[0].time, 1.5);
  EXPECT_EQ(r.rows[0].action, 2u);
  EXPECT_EQ(r.rows[0].b, 0.25);
  EXPECT_EQ(r.rows[0].sensors, (std::vector<double>{7.0, 8.0}));
}

TEST_F(SensorimotorLogTest, ReadsTheDistributionFormWithIndices) {
  Result<SensorimotorLogReader> log =
      SensorimotorLogReader::open(WriteFile("dist.csv",
                                            "time,action,b_2,b_0,b_1,x\n"
                                            "0,2,0.5,0.25,0.25,1\n"
                                            "1,0,0,1,0,2\n"));
  ASSERT_TRUE(log.ok()) << log.status().message();
  EXPECT_TRUE(log.value().has_distribution());
  EXPECT_EQ(log.value().n_actions(), 3u);
  const ReadResult r = ReadAll(log.value());
  ASSERT_EQ(r.error, "");
  ASSERT_EQ(r.rows.size(), 2u);
  EXPECT_EQ(r.rows[0].action, 2u);
  EXPECT_EQ(r.rows[0].b, 0.5);
  EXPECT_EQ(r.rows[0].distribution, (std::vector<double>{0.25, 0.25, 0.5}));
  EXPECT_EQ(r.rows[1].action, 0u);
  EXPECT_EQ(r.rows[1].b, 1.0);
  EXPECT_EQ(r.rows[1].distribution, (std::vector<double>{1.0, 0.0, 0.0}));
}

TEST_F(SensorimotorLogTest, TheDistributionIsCheckedEvenWhenTheRowHasNoRoomForIt) {
  Result<SensorimotorLogReader> log = SensorimotorLogReader::open(
      WriteFile("dist_skip.csv", "time,action,b_0,b_1\n0,1,0.5,0.5\n1,1,0.5,0.6\n"));
  ASSERT_TRUE(log.ok()) << log.status().message();
  SensorimotorRow row;  // no sensors, no distribution
  Result<bool> more = log.value().next(row);
  ASSERT_TRUE(more.ok()) << more.status().message();
  EXPECT_TRUE(more.value());
  EXPECT_EQ(row.b, 0.5);
  more = log.value().next(row);
  ASSERT_FALSE(more.ok());
  EXPECT_NE(more.status().message().find("sums to 1.1"), std::string::npos);
}

TEST_F(SensorimotorLogTest, ActionsByNameOrByIndex) {
  const SensorimotorLogOptions names{.action_names = {"left", "right", "stop"}};
  const ReadResult r = ReadValid(
      "time,action,b_stop,b_left,b_right,speed\n"
      "0,right,0,0.5,0.5,1\n"
      "1,2,1,0,0,2\n"
      "2,left,0.1,0.8,0.1,3\n",
      names);
  ASSERT_EQ(r.rows.size(), 3u);
  EXPECT_EQ(r.rows[0].action, 1u);
  EXPECT_EQ(r.rows[0].b, 0.5);
  EXPECT_EQ(r.rows[0].distribution, (std::vector<double>{0.5, 0.5, 0.0}));
  EXPECT_EQ(r.rows[1].action, 2u);
  EXPECT_EQ(r.rows[1].b, 1.0);
  EXPECT_EQ(r.rows[2].action, 0u);
  EXPECT_EQ(r.rows[2].b, 0.8);

  // The single-probability form with names: the open() of the API sketch.
  Result<SensorimotorLogReader> log = SensorimotorLogReader::open(
      WriteFile("names_b.csv", "time,action,b\n0,stop,0.3\n1,0,1\n"), {"go", "stop"});
  ASSERT_TRUE(log.ok()) << log.status().message();
  EXPECT_EQ(log.value().n_actions(), 2u);
  EXPECT_FALSE(log.value().has_distribution());
  const ReadResult r2 = ReadAll(log.value());
  ASSERT_EQ(r2.error, "");
  ASSERT_EQ(r2.rows.size(), 2u);
  EXPECT_EQ(r2.rows[0].action, 1u);
  EXPECT_EQ(r2.rows[1].action, 0u);
}

TEST_F(SensorimotorLogTest, MissingValuesBecomeNaNAndAreCounted) {
  Result<SensorimotorLogReader> log = SensorimotorLogReader::open(WriteFile("missing.csv",
                                                                            "time,action,b,a,c,d\n"
                                                                            "0,0,1,,nan,1\n"
                                                                            "1,0,1,NaN,inf,-inf\n"
                                                                            "2,0,1,\"\",2, \n"
                                                                            "3,0,1,4,5,6\n"));
  ASSERT_TRUE(log.ok()) << log.status().message();
  const ReadResult r = ReadAll(log.value());
  ASSERT_EQ(r.error, "");
  ASSERT_EQ(r.rows.size(), 4u);
  const std::size_t expected_missing[] = {2, 3, 2, 0};
  const bool is_nan[4][3] = {
      {true, true, false}, {true, true, true}, {true, false, true}, {false, false, false}};
  for (std::size_t t = 0; t < 4; ++t) {
    EXPECT_EQ(r.rows[t].n_missing, expected_missing[t]) << "row " << t;
    for (std::size_t i = 0; i < 3; ++i)
      EXPECT_EQ(std::isnan(r.rows[t].sensors[i]), is_nan[t][i]) << "row " << t << " sensor " << i;
  }
  EXPECT_EQ(r.rows[2].sensors[1], 2.0);
  EXPECT_EQ(log.value().rows_read(), 4u);
  EXPECT_EQ(log.value().missing_total(), 7u);
  const std::vector<std::size_t> counts(log.value().missing_counts().begin(),
                                        log.value().missing_counts().end());
  EXPECT_EQ(counts, (std::vector<std::size_t>{3, 2, 2}));
}

TEST_F(SensorimotorLogTest, CrlfLineEndingsByteOrderMarkBlankLinesAndSpaces) {
  std::vector<std::string> sensors;
  const ReadResult r = ReadValid(
      "\xEF\xBB\xBFtime, action , b,  ir front \r\n"
      "0,1,0.5,0.25\r\n"
      "\r\n"
      "   \r\n"
      " 1 ,\t0\t, 1 ,+2\r\n",
      {}, &sensors);
  EXPECT_EQ(sensors, (std::vector<std::string>{"ir front"}));
  ASSERT_EQ(r.rows.size(), 2u);
  EXPECT_EQ(r.rows[0].sensors[0], 0.25);
  EXPECT_EQ(r.rows[1].time, 1.0);
  EXPECT_EQ(r.rows[1].action, 0u);
  EXPECT_EQ(r.rows[1].sensors[0], 2.0);
  EXPECT_EQ(r.rows[1].line, 5u);  // blank lines count
  // The last line may lack its line break.
  const ReadResult r2 = ReadValid("time,action,b\r\n0,0,1\r\n1,0,1");
  EXPECT_EQ(r2.rows.size(), 2u);
}

TEST_F(SensorimotorLogTest, QuotedFieldsPerRfc4180) {
  std::vector<std::string> sensors;
  const ReadResult r = ReadValid(
      "\"time\",action,b,\"ir, front\",\"say \"\"hi\"\"\"\n"
      "0,\"1\",0.5,\" 0.25\",\"-1\"\n",
      {}, &sensors);
  EXPECT_EQ(sensors, (std::vector<std::string>{"ir, front", "say \"hi\""}));
  ASSERT_EQ(r.rows.size(), 1u);
  EXPECT_EQ(r.rows[0].action, 1u);
  EXPECT_EQ(r.rows[0].sensors, (std::vector<double>{0.25, -1.0}));
}

TEST_F(SensorimotorLogTest, RoundTripIsBitExact) {
  const std::vector<double> values = {0.0,
                                      -0.0,
                                      0.1,
                                      1.0 / 3.0,
                                      -2.718281828459045,
                                      std::numeric_limits<double>::min(),
                                      std::numeric_limits<double>::denorm_min(),
                                      -std::numeric_limits<double>::denorm_min(),
                                      std::numeric_limits<double>::max(),
                                      std::numeric_limits<double>::lowest(),
                                      std::numeric_limits<double>::epsilon(),
                                      1e23,
                                      123456789.123456789,
                                      std::nextafter(1.0, 2.0),
                                      std::nextafter(0.1, 0.0)};
  for (bool distribution : {false, true}) {
    for (bool names : {false, true}) {
      SCOPED_TRACE(::testing::Message() << "distribution " << distribution << " names " << names);
      const std::string path = TempPath("roundtrip.csv");
      SensorimotorLogWriterOptions options{.n_actions = 3, .distribution = distribution};
      if (names) options.action_names = {"left", "a, b", "\"q\""};
      Result<SensorimotorLogWriter> w =
          SensorimotorLogWriter::create(path, {"s0", "s, 1", " s2"}, options);
      ASSERT_TRUE(w.ok()) << w.status().message();
      std::vector<OwnedRow> written;
      double time = -1e-300;
      for (std::size_t t = 0; t < values.size(); ++t) {
        OwnedRow o;
        o.time = time;
        time = std::nextafter(time, 1.0) * 1.5 + 1e-3;
        o.action = t % 3;
        o.sensors = {values[t], values[(t + 5) % values.size()], values[(t + 9) % values.size()]};
        const double p = 1.0 / (3.0 + static_cast<double>(t));
        o.distribution = {p, 1.0 - 2.0 * p, p};
        o.b = distribution ? o.distribution[o.action] : std::nextafter(p, 0.0);
        SensorimotorRow row{.time = o.time,
                            .action = o.action,
                            .b = o.b,
                            .sensors = o.sensors,
                            .distribution = o.distribution};
        ASSERT_TRUE(w.value().write(row).ok());
        written.push_back(o);
      }
      ASSERT_TRUE(w.value().close().ok());

      SensorimotorLogOptions read_options;
      if (names) read_options.action_names = options.action_names;
      Result<SensorimotorLogReader> log = SensorimotorLogReader::open(path, read_options);
      ASSERT_TRUE(log.ok()) << log.status().message();
      EXPECT_EQ(log.value().sensors(), (std::vector<std::string>{"s0", "s, 1", " s2"}));
      EXPECT_EQ(log.value().has_distribution(), distribution);
      const ReadResult r = ReadAll(log.value());
      ASSERT_EQ(r.error, "");
      ASSERT_EQ(r.rows.size(), written.size());
      for (std::size_t t = 0; t < written.size(); ++t) {
        EXPECT_EQ(Bits(r.rows[t].time), Bits(written[t].time)) << t;
        EXPECT_EQ(r.rows[t].action, written[t].action) << t;
        EXPECT_EQ(Bits(r.rows[t].b), Bits(written[t].b)) << t;
        for (std::size_t i = 0; i < 3; ++i)
          EXPECT_EQ(Bits(r.rows[t].sensors[i]), Bits(written[t].sensors[i])) << t << " " << i;
        if (distribution) {
          for (std::size_t a = 0; a < 3; ++a)
            EXPECT_EQ(Bits(r.rows[t].distribution[a]), Bits(written[t].distribution[a]));
        }
      }
    }
  }
}

TEST_F(SensorimotorLogTest, NonFiniteSensorsAreWrittenAndReadBackAsMissing) {
  const std::string path = TempPath("nonfinite.csv");
  Result<SensorimotorLogWriter> w = SensorimotorLogWriter::create(path, {"a", "b2", "c"});
  ASSERT_TRUE(w.ok()) << w.status().message();
  std::vector<double> s = {std::numeric_limits<double>::quiet_NaN(),
                           std::numeric_limits<double>::infinity(),
                           -std::numeric_limits<double>::infinity()};
  ASSERT_TRUE(w.value().write({.time = 0, .action = 0, .b = 1, .sensors = s}).ok());
  ASSERT_TRUE(w.value().close().ok());
  Result<SensorimotorLogReader> log = SensorimotorLogReader::open(path);
  ASSERT_TRUE(log.ok()) << log.status().message();
  const ReadResult r = ReadAll(log.value());
  ASSERT_EQ(r.rows.size(), 1u);
  EXPECT_EQ(r.rows[0].n_missing, 3u);
  EXPECT_TRUE(std::isnan(r.rows[0].sensors[0]));
  EXPECT_TRUE(std::isnan(r.rows[0].sensors[1]));
  EXPECT_TRUE(std::isnan(r.rows[0].sensors[2]));
}

TEST_F(SensorimotorLogTest, WriterRefusesRowsTheReaderWouldRefuse) {
  const std::string path = TempPath("refused.csv");
  EXPECT_EQ(SensorimotorLogWriter::create(path, {"time"}).status().code(),
            Status::Code::kInvalidArgument);
  EXPECT_EQ(SensorimotorLogWriter::create(path, {"b_x"}).status().code(),
            Status::Code::kInvalidArgument);
  EXPECT_EQ(SensorimotorLogWriter::create(path, {"x", "x"}).status().code(),
            Status::Code::kInvalidArgument);
  EXPECT_EQ(SensorimotorLogWriter::create(path, {"x\ny"}).status().code(),
            Status::Code::kInvalidArgument);
  EXPECT_EQ(SensorimotorLogWriter::create(path, {"x"}, {.distribution = true}).status().code(),
            Status::Code::kInvalidArgument);
  EXPECT_EQ(SensorimotorLogWriter::create(path, {"x"}, {.action_names = {"a"}, .n_actions = 2})
                .status()
                .code(),
            Status::Code::kInvalidArgument);

  Result<SensorimotorLogWriter> w =
      SensorimotorLogWriter::create(path, {"x"}, {.n_actions = 2, .distribution = true});
  ASSERT_TRUE(w.ok()) << w.status().message();
  std::vector<double> x = {1.0};
  std::vector<double> d = {0.5, 0.5};
  std::vector<double> bad_sum = {0.5, 0.6};
  std::vector<double> zero = {1.0, 0.0};
  EXPECT_TRUE(w.value().write({.time = 1, .action = 0, .sensors = x, .distribution = d}).ok());
  EXPECT_FALSE(w.value().write({.time = 1, .action = 0, .sensors = x, .distribution = d}).ok());
  EXPECT_FALSE(w.value().write({.time = 2, .action = 2, .sensors = x, .distribution = d}).ok());
  EXPECT_FALSE(
      w.value().write({.time = 2, .action = 0, .sensors = x, .distribution = bad_sum}).ok());
  EXPECT_FALSE(w.value().write({.time = 2, .action = 1, .sensors = x, .distribution = zero}).ok());
  EXPECT_FALSE(w.value().write({.time = 2, .action = 0, .sensors = {}, .distribution = d}).ok());
  EXPECT_TRUE(w.value().write({.time = 2, .action = 0, .sensors = x, .distribution = zero}).ok());
  ASSERT_TRUE(w.value().close().ok());
  EXPECT_FALSE(w.value().write({.time = 3, .action = 0, .sensors = x, .distribution = d}).ok());

  Result<SensorimotorLogWriter> wb = SensorimotorLogWriter::create(path, {"x"});
  ASSERT_TRUE(wb.ok());
  EXPECT_FALSE(wb.value().write({.time = 0, .action = 0, .b = 0.0, .sensors = x}).ok());
  EXPECT_FALSE(wb.value().write({.time = 0, .action = 0, .b = 1.5, .sensors = x}).ok());
  EXPECT_FALSE(wb.value()
                   .write({.time = std::numeric_limits<double>::quiet_NaN(), .b = 1, .sensors = x})
                   .ok());
  EXPECT_TRUE(wb.value().write({.time = 0, .action = 7, .b = 1.0, .sensors = x}).ok());
  ASSERT_TRUE(wb.value().close().ok());

  // What was written reads back: the refused rows left nothing behind.
  Result<SensorimotorLogReader> log = SensorimotorLogReader::open(path);
  ASSERT_TRUE(log.ok()) << log.status().message();
  const ReadResult r = ReadAll(log.value());
  ASSERT_EQ(r.error, "");
  ASSERT_EQ(r.rows.size(), 1u);
  EXPECT_EQ(r.rows[0].action, 7u);
}

TEST_F(SensorimotorLogTest, OpenReportsUnreadableFilesAndBadOptions) {
  Result<SensorimotorLogReader> log = SensorimotorLogReader::open(TempPath("no_such_file.csv"));
  ASSERT_FALSE(log.ok());
  EXPECT_EQ(log.status().code(), Status::Code::kIOError);
  EXPECT_NE(log.status().message().find("no_such_file.csv: cannot open"), std::string::npos);

  const std::string path = WriteFile("options.csv", "time,action,b\n0,0,1\n");
  EXPECT_EQ(SensorimotorLogReader::open(path, {"a", "a"}).status().code(),
            Status::Code::kInvalidArgument);
  EXPECT_EQ(SensorimotorLogReader::open(path, {"a", ""}).status().code(),
            Status::Code::kInvalidArgument);
  EXPECT_EQ(SensorimotorLogReader::open(
                path, SensorimotorLogOptions{.action_names = {"a"}, .n_actions = 2})
                .status()
                .code(),
            Status::Code::kInvalidArgument);
}

TEST_F(SensorimotorLogTest, NextChecksTheRowsStorage) {
  Result<SensorimotorLogReader> log =
      SensorimotorLogReader::open(WriteFile("storage.csv", "time,action,b,x,y\n0,0,1,1,2\n"));
  ASSERT_TRUE(log.ok()) << log.status().message();
  std::vector<double> one(1);
  SensorimotorRow row{.sensors = one};
  Result<bool> more = log.value().next(row);
  ASSERT_FALSE(more.ok());
  EXPECT_EQ(more.status().code(), Status::Code::kInvalidArgument);
  std::vector<double> two(2), distribution(2);
  row = SensorimotorRow{.sensors = two, .distribution = distribution};
  more = log.value().next(row);
  ASSERT_FALSE(more.ok());  // the log has no distribution to copy out
  EXPECT_EQ(more.status().code(), Status::Code::kInvalidArgument);
  row = SensorimotorRow{.sensors = two};
  more = log.value().next(row);  // nothing was consumed by the refused calls
  ASSERT_TRUE(more.ok()) << more.status().message();
  EXPECT_TRUE(more.value());
  EXPECT_EQ(row.sensors[1], 2.0);
  more = log.value().next(row);
  ASSERT_TRUE(more.ok());
  EXPECT_FALSE(more.value());
}

// One malformed log and the exact message it must produce.
struct BadLog {
  const char* what;
  std::string content;
  std::string message;
  SensorimotorLogOptions options = {};
};

TEST_F(SensorimotorLogTest, EveryErrorNamesTheFileLineAndColumn) {
  const std::vector<BadLog> cases = {
      {"empty file", "", "bad.csv:1: empty file: expected a header line"},
      {"blank lines only", "\n  \n", "bad.csv:1: empty file: expected a header line"},
      {"header only", "time,action,b,x\n", "bad.csv:1: a header but no rows"},
      {"header and blank lines", "time,action,b,x\n\n\n", "bad.csv:1: a header but no rows"},
      {"missing time", "action,b,x\n0,1,2\n", "bad.csv:1: missing column \"time\""},
      {"missing action", "time,b,x\n0,1,2\n", "bad.csv:1: missing column \"action\""},
      {"missing b", "time,action,x\n0,1,2\n",
       "bad.csv:1: missing column \"b\" (or one column b_<action> per action)"},
      {"missing b_1", "time,action,b_0,b_2\n0,0,0.5,0.5\n", "bad.csv:1: missing column \"b_1\""},
      {"b_ index far beyond the columns", "time,action,b_0,b_1000000000\n0,0,1,0\n",
       "bad.csv:1: missing column \"b_1\""},
      {"action index in quotes",
       "time,action,b\n0,\" 3 \",1\n",
       "bad.csv:2: column \"action\" (2): action index 3 out of range: there are 2 actions",
       {.n_actions = 2}},
      {"missing b_<name>",
       "time,action,b_up\n0,up,1\n",
       "bad.csv:1: missing column \"b_down\"",
       {.action_names = {"up", "down"}}},
      {"both b forms", "time,action,b,b_0\n0,0,1,1\n",
       "bad.csv:1: both a column \"b\" and b_<action> columns: give one form, not both"},
      {"duplicate column", "time,action,b,x,y,x\n0,0,1,1,2,3\n",
       "bad.csv:1: column \"x\" (6): duplicate column \"x\" (also column 4)"},
      {"duplicate time", "time,action,b,time\n0,0,1,1\n",
       "bad.csv:1: column \"time\" (4): duplicate column \"time\" (also column 1)"},
      {"empty column name", "time,action,b,,x\n0,0,1,1,2\n",
       "bad.csv:1: column 4: empty column name"},
      {"b_ suffix not an index", "time,action,b_left\n0,0,1\n",
       "bad.csv:1: column \"b_left\" (3): without action names, behaviour columns are b_0, b_1, "
       "..."},
      {"b_ suffix not canonical", "time,action,b_00\n0,0,1\n",
       "bad.csv:1: column \"b_00\" (3): without action names, behaviour columns are b_0, b_1, "
       "..."},
      {"b_ suffix unknown name",
       "time,action,b_up,b_left\n0,up,1,0\n",
       "bad.csv:1: column \"b_left\" (4): unknown action \"left\" (actions: up)",
       {.action_names = {"up"}}},
      {"b_ index beyond n_actions",
       "time,action,b_0,b_5\n0,0,1,0\n",
       "bad.csv:1: column \"b_5\" (4): action index 5 out of range: there are 2 actions",
       {.n_actions = 2}},
      {"too few columns", "time,action,b,x,y\n0,0,1,1,2\n1,0,1,1\n",
       "bad.csv:3: expected 5 columns (as in the header), got 4"},
      {"too many columns", "time,action,b,x\n0,0,1,1,2\n",
       "bad.csv:2: expected 4 columns (as in the header), got 5"},
      {"bad sensor number", "time,action,b,speed,ir_front\n0,0,1,1,1.2.3\n",
       "bad.csv:2: column \"ir_front\" (5): expected a number, got \"1.2.3\""},
      {"sensor text", "time,action,b,x\n0,0,1,NA\n",
       "bad.csv:2: column \"x\" (4): expected a number, got \"NA\""},
      {"hex is not decimal", "time,action,b,x\n0,0,1,0x10\n",
       "bad.csv:2: column \"x\" (4): expected a number, got \"0x10\""},
      {"sensor out of range", "time,action,b,x\n0,0,1,1e999\n",
       "bad.csv:2: column \"x\" (4): number out of range, got \"1e999\""},
      {"bad time", "time,action,b\n0,0,1\n1s,0,1\n",
       "bad.csv:3: column \"time\" (1): expected a number, got \"1s\""},
      {"missing time value", "time,action,b\n,0,1\n",
       "bad.csv:2: column \"time\" (1): missing value (required column)"},
      {"nan time", "time,action,b\nnan,0,1\n",
       "bad.csv:2: column \"time\" (1): expected a finite number, got \"nan\""},
      {"time repeated", "time,action,b\n0,0,1\n0.5,0,1\n0.5,0,1\n",
       "bad.csv:4: column \"time\" (1): expected a time after 0.5 (times strictly increase), "
       "got 0.5"},
      {"time decreasing", "time,action,b\n0,0,1\n\n-1,0,1\n",
       "bad.csv:4: column \"time\" (1): expected a time after 0 (times strictly increase), got -1"},
      {"b zero", "time,action,b\n0,0,0\n",
       "bad.csv:2: column \"b\" (3): expected a probability in (0, 1], got \"0\""},
      {"b above one", "time,action,b\n0,0,1.0000001\n",
       "bad.csv:2: column \"b\" (3): expected a probability in (0, 1], got \"1.0000001\""},
      {"b negative", "time,action,b\n0,0,-0.5\n",
       "bad.csv:2: column \"b\" (3): expected a probability in (0, 1], got \"-0.5\""},
      {"b missing", "time,action,b\n0,0,\n",
       "bad.csv:2: column \"b\" (3): missing value (required column)"},
      {"b inf", "time,action,b\n0,0,inf\n",
       "bad.csv:2: column \"b\" (3): expected a finite number, got \"inf\""},
      {"distribution sum", "time,action,b_0,b_1\n0,0,0.5,0.4999\n",
       "bad.csv:2: behaviour distribution (columns b_...) sums to 0.9999, expected 1 within "
       "1e-06"},
      {"distribution entry negative", "time,action,b_0,b_1\n0,1,-0.5,1.5\n",
       "bad.csv:2: column \"b_0\" (3): expected a probability in [0, 1], got \"-0.5\""},
      {"distribution zero for the action", "time,action,b_0,b_1\n0,1,1,0\n",
       "bad.csv:2: column \"b_1\" (4): the behaviour took action \"1\" with probability 0"},
      {"unknown action name",
       "time,action,b\n0,jump,1\n",
       "bad.csv:2: column \"action\" (2): unknown action \"jump\" (actions: left, right)",
       {.action_names = {"left", "right"}}},
      {"action name without names", "time,action,b\n0,left,1\n",
       "bad.csv:2: column \"action\" (2): expected an action index (a non-negative integer), got "
       "\"left\""},
      {"negative action", "time,action,b\n0,-1,1\n",
       "bad.csv:2: column \"action\" (2): expected an action index (a non-negative integer), got "
       "\"-1\""},
      {"fractional action", "time,action,b\n0,1.0,1\n",
       "bad.csv:2: column \"action\" (2): expected an action index (a non-negative integer), got "
       "\"1.0\""},
      {"missing action value", "time,action,b\n0,,1\n",
       "bad.csv:2: column \"action\" (2): missing value (required column)"},
      {"action index beyond names",
       "time,action,b\n0,2,1\n",
       "bad.csv:2: column \"action\" (2): action index 2 out of range: there are 2 actions",
       {.action_names = {"left", "right"}}},
      {"action index beyond b_ columns", "time,action,b_0,b_1\n0,0,1,0\n1,2,1,0\n",
       "bad.csv:3: column \"action\" (2): action index 2 out of range: there are 2 actions"},
      {"action index beyond n_actions",
       "time,action,b\n0,3,1\n",
       "bad.csv:2: column \"action\" (2): action index 3 out of range: there are 3 actions",
       {.n_actions = 3}},
      {"unterminated quote", "time,action,b,x\n0,0,1,\"1.5\n",
       "bad.csv:2: column \"x\" (4): unterminated quoted field (a quoted field may not span "
       "lines)"},
      {"text after quote", "time,action,b,x\n0,0,1,\"1\"5\n",
       "bad.csv:2: column \"x\" (4): unexpected text after a closing quote"},
      {"quote inside unquoted field", "time,action,b,x\n0,0,1,1\"5\"\n",
       "bad.csv:2: column \"x\" (4): a quote inside an unquoted field (quote the whole field, "
       "doubling the quotes inside)"},
      {"quote error in the header", "time,action,b,\"x\n0,0,1,1\n",
       "bad.csv:1: column 4: unterminated quoted field (a quoted field may not span lines)"},
  };
  for (const BadLog& c : cases) {
    EXPECT_EQ(FirstError("bad.csv", c.content, c.options), c.message) << c.what;
  }
}

TEST_F(SensorimotorLogTest, MessagesNameTheFileAsGiven) {
  const std::string path = WriteFile("run.csv",
                                     "time,action,b,speed,x,y,ir_front\n0,0,1,1,2,3,4\n"
                                     "1,0,1,1,2,3,4\n2,0,1,1,2,3,1.2.3\n");
  Result<SensorimotorLogReader> log = SensorimotorLogReader::open(path);
  ASSERT_TRUE(log.ok()) << log.status().message();
  const ReadResult r = ReadAll(log.value());
  EXPECT_EQ(r.rows.size(), 2u);
  EXPECT_EQ(r.error, path + ":4: column \"ir_front\" (7): expected a number, got \"1.2.3\"");
  // After an error the reader is at its end.
  std::vector<double> sensors(4);
  SensorimotorRow row{.sensors = sensors};
  Result<bool> more = log.value().next(row);
  ASSERT_TRUE(more.ok());
  EXPECT_FALSE(more.value());
}

// Bytes the allocator has handed out and not yet taken back.
std::size_t HeapInUse() {
  const struct mallinfo2 mi = mallinfo2();
  return mi.uordblks + mi.hblkhd;
}

TEST_F(SensorimotorLogTest, Streams100000RowsInConstantMemory) {
  constexpr std::size_t kRows = 100000;
  const std::string path = TempPath("long.csv");
  const std::vector<std::string> names = {"ir_front", "ir_left", "ir_right", "speed",
                                          "light",    "sonar",   "battery",  "heading"};
  {
    Result<SensorimotorLogWriter> w = SensorimotorLogWriter::create(
        path, names, {.action_names = {"forward", "left", "right"}, .distribution = true});
    ASSERT_TRUE(w.ok()) << w.status().message();
    std::vector<double> sensors(names.size());
    std::vector<double> distribution = {0.5, 0.25, 0.25};
    for (std::size_t t = 0; t < kRows; ++t) {
      for (std::size_t i = 0; i < sensors.size(); ++i)
        sensors[i] = std::sin(static_cast<double>(t * (i + 1))) * 100.0;
      if (t % 97 == 0) sensors[t % sensors.size()] = std::numeric_limits<double>::quiet_NaN();
      const Status s = w.value().write({.time = 0.01 * static_cast<double>(t),
                                        .action = t % 3,
                                        .sensors = sensors,
                                        .distribution = distribution});
      ASSERT_TRUE(s.ok()) << s.message();
    }
    ASSERT_TRUE(w.value().close().ok());
  }
  const auto file_size = std::filesystem::file_size(path);
  EXPECT_GT(file_size, 10u * 1000 * 1000);  // ~100 bytes a row

  Result<SensorimotorLogReader> log =
      SensorimotorLogReader::open(path, {"forward", "left", "right"});
  ASSERT_TRUE(log.ok()) << log.status().message();
  SensorimotorLogReader& reader = log.value();
  std::vector<double> sensors(reader.sensors().size());
  std::vector<double> distribution(reader.n_actions());
  SensorimotorRow row{.sensors = sensors, .distribution = distribution};
  Result<bool> more = reader.next(row);
  ASSERT_TRUE(more.ok() && more.value());
  const std::size_t heap_before = HeapInUse();
  std::size_t rows = 1;
  double checksum = 0.0;
  for (;;) {
    more = reader.next(row);
    if (!more.ok() || !more.value()) break;
    ++rows;
    checksum += row.b + (std::isnan(sensors[0]) ? 0.0 : sensors[0]);
  }
  const std::size_t heap_after = HeapInUse();
  ASSERT_TRUE(more.ok()) << more.status().message();
  EXPECT_EQ(rows, kRows);
  EXPECT_EQ(reader.rows_read(), kRows);
  EXPECT_EQ(reader.missing_total(), (kRows + 96) / 97);
  EXPECT_TRUE(std::isfinite(checksum));
  // Nothing accumulates per row: the heap may not grow by even one byte a row.
  EXPECT_LT(heap_after, heap_before + 16 * 1024)
      << "heap grew by " << (heap_after - heap_before) << " bytes over " << kRows << " rows";
}

}  // namespace
}  // namespace horde

namespace horde {
namespace {

// A line is held whole to be split, so one line may not be gigabytes.
TEST_F(SensorimotorLogTest, ALineLongerThan16MiBIsRefusedWithItsLength) {
  std::string text = "time,action,b,x\n0,0,1,";
  text.append(17u << 20, '1');
  text += "\n0.1,0,1,2\n";
  const std::string path = WriteFile("long.csv", text);
  // Opening reads the header and the first row.
  auto log = SensorimotorLogReader::open(path, SensorimotorLogOptions{.n_actions = 1});
  ASSERT_FALSE(log.ok());
  EXPECT_EQ(log.status().message(),
            path + ":2: the line is 17825798 bytes long, longer than the limit of 16777216 bytes");
}

}  // namespace
}  // namespace horde
