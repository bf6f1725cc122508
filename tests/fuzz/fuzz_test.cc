// The fuzz targets in the test suite: a short run of each (2 s by default;
// HORDE_FUZZ_SECONDS sets another length, HORDE_FUZZ_SEED another seed), in
// Release and under the sanitizers. A crash or a hang ends the binary with
// the seed and the saved input; an exception that escapes fails the test.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <string>

#include "fuzz/fuzz_targets.h"

namespace horde::fuzz {
namespace {

double seconds() {
  const char* s = std::getenv("HORDE_FUZZ_SECONDS");
  return s != nullptr ? std::atof(s) : 2.0;
}

std::uint64_t seed() {
  const char* s = std::getenv("HORDE_FUZZ_SEED");
  return s != nullptr ? std::strtoull(s, nullptr, 10) : 1;
}

class Fuzz : public ::testing::TestWithParam<std::string> {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("horde-fuzz-" + GetParam() + "-" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::filesystem::path dir_;
};

TEST_P(Fuzz, NoInputCrashesHangsOrThrows) {
  const Environment env{.source_dir = HORDE_SOURCE_DIR, .work_dir = dir_.string()};
  const Target target = make_target(GetParam(), env);
  // Every seed is accepted: a target that refused its seeds would test only
  // its first check.
  for (std::size_t i = 0; i < target.seeds.size(); ++i)
    EXPECT_TRUE(target.run(target.seeds[i])) << GetParam() << ": seed " << i << " is refused";
  const char* save = std::getenv("HORDE_FUZZ_SAVE_DIR");
  const Report r = fuzz(target, seed(),
                        {.seconds = seconds(), .save_dir = save != nullptr ? save : "/tmp"}, env);
  EXPECT_EQ(r.failures, 0u) << r.message;
  EXPECT_GE(r.cases, target.seeds.size());
  std::cout << GetParam() << ": " << r.cases << " cases (" << r.accepted << " accepted), "
            << r.failures << " failures in " << r.seconds << " s\n";
}

INSTANTIATE_TEST_SUITE_P(Targets, Fuzz, ::testing::ValuesIn(target_names()),
                         [](const auto& p) { return p.param; });

// A mutator is a function of its seed: a failure's seed reproduces it.
TEST(FuzzMutator, TheSameSeedGivesTheSameMutants) {
  Mutator a(7), b(7), c(8);
  const std::string in = "{\"x\": [1, 2], \"r\": 0.5}\n";
  bool differs = false;
  for (int k = 0; k < 100; ++k) {
    const std::string ma = a.mutate(in, in, 1 << 20);
    EXPECT_EQ(ma, b.mutate(in, in, 1 << 20));
    differs = differs || ma != c.mutate(in, in, 1 << 20);
  }
  EXPECT_TRUE(differs);
}

}  // namespace
}  // namespace horde::fuzz
