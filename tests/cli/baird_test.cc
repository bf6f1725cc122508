// `horde baird`: the log it prints is Baird's counterexample as the library
// defines it (horde/experiments/baird.h), in the transition-log format, and
// it demonstrates divergence when piped into `horde learn`.
#include "horde/experiments/baird.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "cli/cli_test_util.h"

namespace horde::testing {
namespace {

using nlohmann::json;

std::vector<json> Lines(const std::string& text) {
  std::vector<json> out;
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) out.push_back(json::parse(line));
  return out;
}

// The state whose features the line's vector lists.
int StateOf(const json& features) {
  const json upper_or_lower = features;
  if (upper_or_lower == json::parse("[[6,1],[7,2]]")) return 6;
  for (int i = 0; i < 6; ++i)
    if (upper_or_lower == json::array({json::array({i, 2}), json::array({7, 1})})) return i;
  return -1;
}

TEST(CliBaird, PrintsBairdsCounterexampleAsTheLibraryDefinesIt) {
  const CommandResult r = RunHorde("baird --steps 700 --seed 5");
  ASSERT_EQ(r.rc, 0) << r.err;
  EXPECT_TRUE(r.err.empty());
  const std::vector<json> lines = Lines(r.out);
  ASSERT_EQ(lines.size(), 700u);
  BairdCounterexample baird(5);
  int solid = 0;
  for (std::size_t t = 0; t < lines.size(); ++t) {
    const json& l = lines[t];
    std::vector<std::string> keys;
    for (const auto& [k, v] : l.items()) keys.push_back(k);
    std::sort(keys.begin(), keys.end());
    EXPECT_EQ(keys, (std::vector<std::string>{"gamma", "mu", "pi", "r", "x", "xp"}));
    const BairdCounterexample::Step st = baird.step();
    EXPECT_EQ(StateOf(l["x"]), st.s) << t;
    EXPECT_EQ(StateOf(l["xp"]), st.sp) << t;
    EXPECT_EQ(l["r"].get<double>(), 0.0);
    EXPECT_EQ(l["gamma"].get<double>(), 0.99);
    EXPECT_EQ(l["pi"].get<double>(), st.pi);
    EXPECT_EQ(l["mu"].get<double>(), st.mu);
    // Solid goes to the lower state; dashed to an upper one.
    EXPECT_EQ(st.sp == 6, l["pi"].get<double>() == 1.0) << t;
    EXPECT_DOUBLE_EQ(l["mu"].get<double>(), st.sp == 6 ? 1.0 / 7.0 : 6.0 / 7.0);
    if (t + 1 < lines.size()) {
      EXPECT_EQ(lines[t + 1]["x"], l["xp"]) << t;
    }
    solid += st.sp == 6;
  }
  EXPECT_NEAR(solid / 700.0, 1.0 / 7.0, 0.05);
}

TEST(CliBaird, SeedDeterminesTheLog) {
  const CommandResult a = RunHorde("baird --steps 200 --seed 3");
  const CommandResult b = RunHorde("baird --steps 200 --seed 3");
  const CommandResult c = RunHorde("baird --steps 200 --seed 4");
  EXPECT_EQ(a.out, b.out);
  EXPECT_NE(a.out, c.out);
  const CommandResult dflt = RunHorde("baird");
  EXPECT_EQ(dflt.rc, 0);
  EXPECT_EQ(Lines(dflt.out).size(), 20000u);
  EXPECT_EQ(dflt.out, RunHorde("baird --seed 0 --steps 20000").out);
}

TEST(CliBaird, ZeroStepsAndBadFlags) {
  const CommandResult zero = RunHorde("baird --steps 0");
  EXPECT_EQ(zero.rc, 0);
  EXPECT_TRUE(zero.out.empty());
  const CommandResult negative = RunHorde("baird --steps -1");
  EXPECT_EQ(negative.rc, 2);
  EXPECT_NE(negative.err.find("--steps"), std::string::npos) << negative.err;
  EXPECT_EQ(RunHorde("baird --steps many").rc, 2);
  EXPECT_EQ(RunHorde("baird --bogus").rc, 2);
}

TEST(CliBaird, DemoTDDivergesAndGTDStaysBounded) {
  const std::string baird = HordeBinary() + " baird --steps 20000 | " + HordeBinary();
  const std::string w0 = std::string(" --w0 ") + kBairdW0;
  CommandResult td;
  td.rc = RunCommand(baird + " learn - --algorithm td --alpha 0.01" + w0, &td.out, &td.err);
  EXPECT_EQ(td.rc, 3) << td.err;
  EXPECT_TRUE(td.out.empty());
  EXPECT_NE(td.err.find("horde learn: stdin:"), std::string::npos) << td.err;
  EXPECT_NE(td.err.find("diverged at step"), std::string::npos) << td.err;

  CommandResult gtd;
  gtd.rc = RunCommand(baird + " learn - --algorithm gtd --alpha 0.005 --eta 10" + w0, &gtd.out,
                      &gtd.err);
  ASSERT_EQ(gtd.rc, 0) << gtd.err;
  const json out = json::parse(gtd.out);
  EXPECT_EQ(out["steps"], 20000);
  double max_abs = 0.0;
  for (double w : out["w"].get<std::vector<double>>()) max_abs = std::max(max_abs, std::abs(w));
  EXPECT_LT(max_abs, 100.0);
}

}  // namespace
}  // namespace horde::testing
