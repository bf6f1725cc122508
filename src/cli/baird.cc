#include "cli/baird.h"

#include <fmt/format.h>

#include <cstdint>
#include <cstdio>
#include <memory>
#include <string>

#include "horde/experiments/baird.h"

namespace horde::cli {
namespace {

constexpr std::string_view kCommand = "baird";
struct BairdFlags {
  std::int64_t steps = 20000;
  std::uint64_t seed = 0;
};

// x(s) in the [index, value] form of docs/transition-log.md.
std::string features(const BairdCounterexample& baird, int s) {
  const SparseView x = baird.features(s);
  std::string out = "[";
  for (std::size_t k = 0; k < x.size(); ++k)
    out += fmt::format("{}[{},{}]", k == 0 ? "" : ",", x.indices[k], x.value(k));
  return out + "]";
}

int run_baird(const BairdFlags& f) {
  if (f.steps < 0) {
    print_error(kCommand,
                fmt::format("--steps = {} is out of range: expected an integer >= 0", f.steps));
    return kExitUsage;
  }
  // The behaviour and features are the library's (horde/experiments/baird.h),
  // so a seed gives the same trajectory here as in the library's experiments.
  BairdCounterexample baird(f.seed);
  std::string x[BairdCounterexample::kStates];
  for (int s = 0; s < BairdCounterexample::kStates; ++s) x[s] = features(baird, s);
  std::string buffer;
  for (std::int64_t t = 0; t < f.steps; ++t) {
    const BairdCounterexample::Step st = baird.step();
    buffer += fmt::format("{{\"x\":{},\"xp\":{},\"r\":0,\"gamma\":{},\"pi\":{},\"mu\":{}}}\n",
                          x[st.s], x[st.sp], BairdCounterexample::kGamma, st.pi, st.mu);
    if (buffer.size() > (1 << 16)) {
      std::fwrite(buffer.data(), 1, buffer.size(), stdout);
      buffer.clear();
    }
  }
  std::fwrite(buffer.data(), 1, buffer.size(), stdout);
  if (std::fflush(stdout) != 0 || std::ferror(stdout)) {
    print_error(kCommand, "cannot write the log to stdout");
    return kExitInternal;
  }
  return kExitOk;
}

}  // namespace

Subcommand add_baird_command(CLI::App& app) {
  auto flags = std::make_shared<BairdFlags>();
  CLI::App* cmd = app.add_subcommand(
      "baird", "Print a transition log of Baird's counterexample (JSON Lines) on stdout");
  cmd->add_option("--steps", flags->steps, "number of transitions (default 20000)");
  cmd->add_option("--seed", flags->seed, "seed of the mt19937_64 behaviour (default 0)");
  cmd->footer(
      "Learn from it with, e.g.:\n"
      "  horde baird --steps 20000 | horde learn - --algorithm td --alpha 0.01 "
      "--w0 1,1,1,1,1,1,10,1");
  return Subcommand{cmd, [flags] { return run_baird(*flags); }};
}

}  // namespace horde::cli
