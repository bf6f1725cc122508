// horde_fuzz TARGET [--seconds S] [--seed N] [--save DIR] [--input FILE]:
// one fuzz target for S seconds (docs/robustness.md, "Fuzzing and fault
// tests"), or one saved input to reproduce a failure. Prints the figures;
// exits 0 when nothing failed, 1 when an exception escaped; a crash ends it
// by its signal and a hang with status 3, after saving the input.
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>

#include "fuzz/fuzz_targets.h"

int main(int argc, char** argv) {
  using namespace horde::fuzz;
  if (argc < 2) {
    std::cerr << "usage: horde_fuzz TARGET [--seconds S] [--seed N] [--save DIR] [--input FILE]\n"
                 "targets:";
    for (const std::string& t : target_names()) std::cerr << " " << t;
    std::cerr << "\n";
    return 2;
  }
  const std::string name = argv[1];
  Options options;
  std::uint64_t seed = 1;
  std::string input;
  for (int i = 2; i + 1 < argc; i += 2) {
    const std::string flag = argv[i], value = argv[i + 1];
    if (flag == "--seconds") {
      options.seconds = std::atof(value.c_str());
    } else if (flag == "--seed") {
      seed = std::strtoull(value.c_str(), nullptr, 10);
    } else if (flag == "--save") {
      options.save_dir = value;
    } else if (flag == "--input") {
      input = value;
    } else {
      std::cerr << "horde_fuzz: unknown flag " << flag << "\n";
      return 2;
    }
  }
  bool known = false;
  for (const std::string& t : target_names()) known = known || t == name;
  if (!known) {
    std::cerr << "horde_fuzz: no target " << name << "\n";
    return 2;
  }
  const std::filesystem::path work = std::filesystem::temp_directory_path() /
                                     ("horde-fuzz-" + name + "-" + std::to_string(::getpid()));
  std::filesystem::create_directories(work);
  const Environment env{.source_dir = HORDE_SOURCE_DIR, .work_dir = work.string()};
  if (options.save_dir.empty()) options.save_dir = std::filesystem::current_path().string();
  const Target target = make_target(name, env);
  int rc = 0;
  if (!input.empty()) {
    std::ifstream in(input, std::ios::binary);
    std::ostringstream s;
    s << in.rdbuf();
    const std::string failure = run_one(target, s.str());
    std::cout << name << ": " << (failure.empty() ? "no failure" : failure) << "\n";
    rc = failure.empty() ? 0 : 1;
  } else {
    const Report r = fuzz(target, seed, options, env);
    std::cout << name << ": " << r.cases << " cases (" << r.accepted << " accepted), " << r.failures
              << " failures, 0 crashes, 0 hangs in " << r.seconds << " s (seed " << seed << ")\n";
    std::cout << "the slowest input took " << r.slowest_s << " s\n";
    if (r.slowest_s > 1.0) {
      const std::string path = options.save_dir + "/slowest-" + name + ".input";
      std::ofstream(path, std::ios::binary) << r.slowest_input;
      std::cout << "(saved in " << path << ")\n";
    }
    if (r.failures != 0) std::cout << r.message << "\n";
    rc = r.failures == 0 ? 0 : 1;
  }
  std::filesystem::remove_all(work);
  return rc;
}
