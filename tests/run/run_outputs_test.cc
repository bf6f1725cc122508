// Where `horde run` puts its outputs: an earlier run's report is never
// written over, and the CSVs go inside the report's folder.
#include "horde/run/run_outputs.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

namespace horde {
namespace {

class RunOutputPaths : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("horde_run_outputs_" +
            std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::string Path(const std::string& n) const { return (dir_ / n).string(); }
  void Touch(const std::string& n) const {
    std::filesystem::create_directories(std::filesystem::path(Path(n)).parent_path());
    std::ofstream(Path(n)) << "x\n";
  }
  std::filesystem::path dir_;
};

TEST_F(RunOutputPaths, AFreeFolderIsUsedAsGiven) {
  EXPECT_EQ(unused_report_dir(Path("rep")), Path("rep"));
  // A folder that exists but holds no report (made by hand, or holding
  // other files) is free too.
  Touch("rep/notes.txt");
  RunOutputOptions o{.report = Path("rep")};
  EXPECT_EQ(default_output_paths(o), "");
  EXPECT_EQ(o.report, Path("rep"));
  EXPECT_EQ(o.predictions, Path("rep/predictions.csv"));
  EXPECT_EQ(o.returns, Path("rep/returns.csv"));
}

TEST_F(RunOutputPaths, AnEarlierReportMovesTheNextOneOn) {
  for (const char* earlier : {"report.md", "predictions.csv", "returns.csv"}) {
    SCOPED_TRACE(earlier);
    std::filesystem::remove_all(Path("rep"));
    std::filesystem::remove_all(Path("rep-2"));
    Touch(std::string("rep/") + earlier);
    EXPECT_EQ(unused_report_dir(Path("rep")), Path("rep-2"));
  }
  Touch("rep-2/report.md");
  Touch("rep-4/report.md");
  EXPECT_EQ(unused_report_dir(Path("rep")), Path("rep-3"));
  // A trailing slash names the same folder.
  EXPECT_EQ(unused_report_dir(Path("rep/")), Path("rep-3"));
  RunOutputOptions o{.report = Path("rep"), .demons = {0}};
  const std::string note = default_output_paths(o);
  EXPECT_EQ(o.report, Path("rep-3"));
  EXPECT_EQ(o.predictions, Path("rep-3/predictions.csv"));
  EXPECT_EQ(o.returns, Path("rep-3/returns.csv"));
  EXPECT_NE(note.find(Path("rep") + " holds an earlier run's report"), std::string::npos) << note;
  EXPECT_NE(note.find("goes to " + Path("rep-3")), std::string::npos) << note;
}

TEST_F(RunOutputPaths, GivenCsvsStayWhereTheyWereAskedFor) {
  Touch("rep/report.md");
  RunOutputOptions o{.predictions = Path("p.csv"), .report = Path("rep")};
  default_output_paths(o);
  EXPECT_EQ(o.report, Path("rep-2"));
  EXPECT_EQ(o.predictions, Path("p.csv"));
  EXPECT_EQ(o.returns, Path("rep-2/returns.csv"));
  RunOutputOptions none{.predictions = Path("p.csv")};
  EXPECT_EQ(default_output_paths(none), "");
  EXPECT_EQ(none.returns, Path("p.csv.returns.csv"));
}

}  // namespace
}  // namespace horde
