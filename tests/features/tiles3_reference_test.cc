// Reproduces every case of tests/data/tiles3_reference.json, the
// outputs of Sutton's tiles3.py v3.0.
//
// The raw-coordinate cases (tiles(None, ...) and tileswrap(None, ...)) are read
// straight from the Python call string the file records; the IHT cases are
// sequences of calls on one table, written out here, with every expected value
// taken from the file.
#include <gtest/gtest.h>

#include <cstdint>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <vector>

#include "horde/features/tiles3.h"
#include "support/test_util.h"

namespace horde::tiles3 {
namespace {

using nlohmann::json;

json LoadReference() {
  std::ifstream in(horde::testing::TestDataPath("tiles3_reference.json"));
  EXPECT_TRUE(in.good()) << "cannot open the tiles3 reference";
  return json::parse(in);
}

void ReplaceWord(std::string* s, const std::string& from, const std::string& to) {
  for (std::size_t p = s->find(from); p != std::string::npos; p = s->find(from, p + to.size()))
    s->replace(p, from.size(), to);
}

// Turns the argument list of a Python call such as
// "tileswrap(None, 8, [9.99, 0.0], [10, None], [])" into a JSON array.
json PythonArgs(const std::string& call) {
  const std::size_t open = call.find('(');
  const std::size_t close = call.rfind(')');
  // Built with += : GCC 12 warns falsely (-Wrestrict) on "literal" + string.
  std::string args;
  args += '[';
  args += call.substr(open + 1, close - open - 1);
  args += ']';
  ReplaceWord(&args, "None", "null");
  ReplaceWord(&args, "False", "false");
  ReplaceWord(&args, "True", "true");
  return json::parse(args);
}

std::vector<double> Floats(const json& j) { return j.get<std::vector<double>>(); }
std::vector<std::int64_t> Ints(const json& j) { return j.get<std::vector<std::int64_t>>(); }

// A Python wrap width: None, False and 0 mean no wrap; True is 1.
std::vector<std::int64_t> Widths(const json& j) {
  std::vector<std::int64_t> w;
  for (const json& e : j) {
    if (e.is_null())
      w.push_back(0);
    else if (e.is_boolean())
      w.push_back(e.get<bool>() ? 1 : 0);
    else
      w.push_back(e.get<std::int64_t>());
  }
  return w;
}

std::vector<std::vector<std::int64_t>> Rows(const std::vector<std::int64_t>& flat, int rows) {
  std::vector<std::vector<std::int64_t>> out(static_cast<std::size_t>(rows));
  const std::size_t width = flat.size() / static_cast<std::size_t>(rows);
  for (std::size_t r = 0; r < out.size(); ++r)
    out[r].assign(flat.begin() + static_cast<std::ptrdiff_t>(r * width),
                  flat.begin() + static_cast<std::ptrdiff_t>((r + 1) * width));
  return out;
}

std::vector<FeatureIndex> Tiles(IHT& iht, int n, const std::vector<double>& f,
                                const std::vector<std::int64_t>& ints = {}, bool readonly = false) {
  std::vector<FeatureIndex> out(static_cast<std::size_t>(n));
  EXPECT_TRUE(tiles(iht, n, f, ints, out, readonly));
  return out;
}

std::vector<FeatureIndex> Wrap(IHT& iht, int n, const std::vector<double>& f,
                               const std::vector<std::int64_t>& widths) {
  std::vector<FeatureIndex> out(static_cast<std::size_t>(n));
  EXPECT_TRUE(tileswrap(iht, n, f, widths, {}, out));
  return out;
}

std::vector<FeatureIndex> Expected(const json& j) {
  std::vector<FeatureIndex> v;
  for (const json& e : j) v.push_back(e.is_null() ? kNoTile : e.get<FeatureIndex>());
  return v;
}

// tiles(None, n, floats, ints): args = [null, n, floats, ints].
void CheckCoords(const json& c) {
  const json a = PythonArgs(c["call"].get<std::string>());
  ASSERT_TRUE(a[0].is_null());
  const int n = a[1].get<int>();
  const std::vector<double> f = Floats(a[2]);
  const std::vector<std::int64_t> ints = a.size() > 3 ? Ints(a[3]) : std::vector<std::int64_t>{};
  std::vector<std::int64_t> flat(static_cast<std::size_t>(n) * (1 + f.size() + ints.size()));
  ASSERT_TRUE(tile_coords(n, f, ints, flat));
  EXPECT_EQ(Rows(flat, n), c["result"].get<std::vector<std::vector<std::int64_t>>>());
}

// tileswrap(None, n, floats, widths, ints): args = [null, n, floats, widths, ints].
void CheckWrapCoords(const json& c) {
  const json a = PythonArgs(c["call"].get<std::string>());
  ASSERT_TRUE(a[0].is_null());
  const int n = a[1].get<int>();
  const std::vector<double> f = Floats(a[2]);
  const std::vector<std::int64_t> widths = Widths(a[3]);
  const std::vector<std::int64_t> ints = a.size() > 4 ? Ints(a[4]) : std::vector<std::int64_t>{};
  std::vector<std::int64_t> flat(static_cast<std::size_t>(n) * (1 + f.size() + ints.size()));
  ASSERT_TRUE(tileswrap_coords(n, f, widths, ints, flat));
  EXPECT_EQ(Rows(flat, n), c["result"].get<std::vector<std::vector<std::int64_t>>>());
}

TEST(Tiles3ReferenceTest, ReproducesEveryCase) {
  const json ref = LoadReference();
  const json& cases = ref["cases"];
  ASSERT_EQ(cases.size(), 26u);

  std::set<std::string> checked;
  std::size_t reproduced = 0;
  IHT shared4096(4096);  // "fresh_IHT4096_8tilings", then "same_IHT4096_then_ints"
  for (const json& c : cases) {
    const std::string name = c["name"].get<std::string>();
    SCOPED_TRACE(name);
    const json& r = c["result"];
    const ::testing::TestResult* result =
        ::testing::UnitTest::GetInstance()->current_test_info()->result();
    const int failures_before = result->total_part_count();

    if (name.rfind("coords_", 0) == 0) {
      CheckCoords(c);
    } else if (name.rfind("wrapcoords_", 0) == 0) {
      CheckWrapCoords(c);
    } else if (name == "manual_example_sequence_IHT1024") {
      IHT iht(1024);
      for (const json& step : r)
        EXPECT_EQ(Tiles(iht, 8, Floats(step["floats"])), Expected(step["result"]));
      EXPECT_EQ(iht.count(), c["iht_count_after"].get<std::size_t>());
    } else if (name == "fresh_IHT4096_8tilings") {
      EXPECT_EQ(Tiles(shared4096, 8, {3.6, 7.21}), Expected(r));
    } else if (name == "same_IHT4096_then_ints") {
      EXPECT_EQ(Tiles(shared4096, 8, {3.6, 7.21}, {1}), Expected(r["ints_[1]"]));
      EXPECT_EQ(Tiles(shared4096, 8, {3.6, 7.21}, {2}), Expected(r["ints_[2]"]));
      EXPECT_EQ(Tiles(shared4096, 8, {3.6, 7.21}), Expected(r["no_ints_again"]));
      EXPECT_EQ(shared4096.count(), c["iht_count_after"].get<std::size_t>());
    } else if (name == "tileswrap_IHT4096") {
      IHT iht(4096);
      EXPECT_EQ(Wrap(iht, 8, {3.6, 7.21}, {10, 0}), Expected(r["first"]));
      EXPECT_EQ(Wrap(iht, 8, {13.6, 7.21}, {10, 0}), Expected(r["second_wrapped_equiv"]));
    } else if (name == "IHT_overflow_size4_8tilings") {
      IHT iht(4);
      std::string stdout_text;  // what tiles3.py prints, collected from the callback
      iht.set_full_callback([&] {
        stdout_text += kIHTFullMessage;
        stdout_text += '\n';
      });
      EXPECT_EQ(Tiles(iht, 8, {0.0, 0.0}), Expected(r["first"]));
      EXPECT_EQ(Tiles(iht, 8, {0.0, 0.0}), Expected(r["second"]));
      EXPECT_EQ(iht.overfull_count(), r["overfullCount"].get<std::uint64_t>());
      EXPECT_EQ(iht.count(), r["count"].get<std::size_t>());
      EXPECT_EQ(iht.full(), r["fullp"].get<bool>());
      EXPECT_EQ(stdout_text, r["stdout"].get<std::string>());
    } else if (name == "readonly_unseen") {
      IHT iht(64);
      EXPECT_EQ(Tiles(iht, 4, {1.0}), Expected(r["seen"]));
      EXPECT_EQ(Tiles(iht, 4, {1.0}, {}, /*readonly=*/true), Expected(r["seen"]));
      EXPECT_EQ(Tiles(iht, 4, {5.0}, {}, /*readonly=*/true), Expected(r["unseen"]));
      EXPECT_EQ(iht.count(), r["count"].get<std::size_t>());
    } else {
      ADD_FAILURE() << "no check written for reference case " << name;
      continue;
    }
    checked.insert(name);
    if (result->total_part_count() == failures_before) ++reproduced;
  }
  EXPECT_EQ(checked.size(), cases.size()) << "every reference case must be checked";
  EXPECT_EQ(reproduced, cases.size());
  std::cout << "[ tiles3   ] " << reproduced << " of " << cases.size()
            << " reference cases reproduced exactly\n";
}

}  // namespace
}  // namespace horde::tiles3
