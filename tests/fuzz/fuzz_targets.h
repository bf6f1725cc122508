// Mutation-based fuzzing of horde's parsers and loaders (docs/robustness.md,
// "Fuzzing and fault tests"): each target feeds one input to the real code
// in-process; a crash, an exception that escapes, or an input that runs past
// its deadline is a failure, reported with the seed and saved to a file.
//
//   horde::fuzz::Fuzzer f(horde::fuzz::target("transition_log", env), {.seconds = 2});
//   horde::fuzz::Report r = f.run(/*seed=*/1);
//   // r.cases inputs run, r.failures 0, r.message says what failed and where
//   // the input was saved.
#ifndef HORDE_TESTS_FUZZ_FUZZ_TARGETS_H_
#define HORDE_TESTS_FUZZ_FUZZ_TARGETS_H_

#include <cstdint>
#include <functional>
#include <memory>
#include <random>
#include <string>
#include <string_view>
#include <vector>

namespace horde::fuzz {

// Where a target finds its seeds and writes its scratch files.
struct Environment {
  std::string source_dir;  // the repository: examples/ and tests/fuzz/corpus/
  std::string work_dir;    // an existing directory for scratch files
};

struct Target {
  std::string name;
  std::vector<std::string> seeds;  // the starting inputs
  // Runs one input through the real code; true when it was accepted (an
  // accepted input joins the corpus that later mutations start from).
  std::function<bool(const std::string&)> run;
  // Applied to every mutated input before it runs (a checkpoint's CRCs).
  std::function<void(std::string&)> repair;
  std::shared_ptr<void> state;  // what `run` needs kept alive
};

// The targets: horde_file, transition_log, sensorimotor_log, live_lines,
// live_socket, checkpoint.
std::vector<std::string> target_names();
// REQUIRES: `name` is one of target_names().
Target make_target(const std::string& name, const Environment& env);

// The mutations: bit flips, byte insertion and deletion, chunk duplication,
// splicing with another input, numeric extremes, deep nesting, long runs.
class Mutator {
 public:
  explicit Mutator(std::uint64_t seed) : rng_(seed) {}
  // One to four mutations of `input`; `other` is for splicing. The result
  // is at most `max_size` bytes.
  std::string mutate(const std::string& input, const std::string& other, std::size_t max_size);
  std::uint64_t next() { return rng_(); }

 private:
  std::size_t below(std::size_t n) { return n == 0 ? 0 : static_cast<std::size_t>(rng_() % n); }
  void one(std::string& s, const std::string& other);
  std::mt19937_64 rng_;
  std::size_t max_size_ = 0;
};

struct Options {
  double seconds = 2.0;                         // the whole run
  double deadline_s = 10.0;                     // one input
  std::size_t max_size = std::size_t{4} << 20;  // of a mutated input
  std::string save_dir;                         // where failing inputs go ("" = work_dir)
};

struct Report {
  std::uint64_t cases = 0;
  std::uint64_t accepted = 0;
  std::uint64_t failures = 0;  // exceptions that escaped (crashes and hangs end the process)
  double seconds = 0.0;
  double slowest_s = 0.0;     // the longest one input took
  std::string slowest_input;  // that input
  std::string message;        // the first failure
};

// Runs `target` for options.seconds. A crash or a hang prints the target,
// the seed and the case, saves the input, and ends the process (a crash by
// its signal, a hang with exit status 3).
Report fuzz(const Target& target, std::uint64_t seed, const Options& options,
            const Environment& env);

// Runs one saved input (to reproduce a failure); the exception's text, or "".
std::string run_one(const Target& target, const std::string& input);

}  // namespace horde::fuzz

#endif  // HORDE_TESTS_FUZZ_FUZZ_TARGETS_H_
