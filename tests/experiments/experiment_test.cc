#include "horde/experiments/experiment.h"

#include <gtest/gtest.h>

#include <cmath>
#include <set>
#include <string>

#include "support/test_util.h"

namespace horde {
namespace {

TEST(Experiments, ListsTheEightExperimentsInThePapersOrder) {
  std::vector<std::string> names;
  for (const ExperimentInfo& e : all_experiments()) {
    names.emplace_back(e.name);
    EXPECT_FALSE(e.title.empty()) << e.name;
    EXPECT_FALSE(e.source.empty()) << e.name;
    EXPECT_NE(e.run, nullptr) << e.name;
    EXPECT_EQ(find_experiment(e.name), &e);
  }
  EXPECT_EQ(names, (std::vector<std::string>{"horde-time-to-obstacle", "horde-time-to-stop",
                                             "horde-spinning-control", "horde-light-seeking",
                                             "thesis-dynamixel", "thesis-collision",
                                             "thesis-time-to-align", "lego-light-seeker"}));
  EXPECT_EQ(find_experiment("nexting"), nullptr);
}

TEST(ExperimentResult, NumbersAreSetOnceByNameAndMissingOnesAreNaN) {
  ExperimentResult r;
  r.set("a", 1.0);
  r.set("b", 2.0);
  r.set("a", 3.0);
  EXPECT_EQ(r.numbers.size(), 2u);
  EXPECT_EQ(r.number("a"), 3.0);
  EXPECT_TRUE(std::isnan(r.number("c")));
}

TEST(HordeExperimentCli, ListPrintsOneLinePerExperiment) {
  std::string out, err;
  ASSERT_EQ(testing::RunCommand(testing::HordeBinary() + " experiment --list", &out, &err), 0)
      << err;
  std::size_t lines = 0;
  for (char c : out) lines += c == '\n';
  EXPECT_EQ(lines, all_experiments().size());
  EXPECT_NE(out.find("thesis-collision"), std::string::npos);
}

TEST(HordeExperimentCli, AnUnknownNameIsAUsageErrorListingTheExperiments) {
  std::string out, err;
  EXPECT_EQ(testing::RunCommand(testing::HordeBinary() + " experiment time-to-stop", &out, &err),
            2);
  EXPECT_NE(err.find("no experiment named \"time-to-stop\""), std::string::npos) << err;
  EXPECT_NE(err.find("horde-time-to-stop"), std::string::npos) << err;
}

}  // namespace
}  // namespace horde
