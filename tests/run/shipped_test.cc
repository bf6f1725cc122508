// The shipped horde, experiment and sweep files are built into the library,
// so that `horde run` and the experiments work from any directory.
#include "horde/run/shipped.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <string>

namespace horde {
namespace {

TEST(ShippedFiles, HoldTheDefaultHordeAndTheExperimentsFiles) {
  const auto names = shipped_file_names();
  for (const char* name :
       {"critterbot.toml", "nexting.toml", "thesis_collision.toml", "thesis-collision.toml"})
    EXPECT_NE(std::find(names.begin(), names.end(), name), names.end()) << name;
  const auto text = shipped_file("critterbot.toml");
  ASSERT_TRUE(text.has_value());
  EXPECT_NE(text->find("[clock]"), std::string::npos);
  EXPECT_FALSE(shipped_file("no-such-file.toml").has_value());
}

}  // namespace
}  // namespace horde
