#include "cli/check.h"

#include <fmt/format.h>

#include <cstdint>
#include <iostream>
#include <memory>
#include <string>

#include "horde/engine/horde.h"
#include "horde/questions/horde_file.h"
#include "horde/run/sources.h"

namespace horde::cli {
namespace {

std::string bytes(std::size_t b) {
  const double x = static_cast<double>(b);
  if (x >= 1024.0 * 1024 * 1024) return fmt::format("{:.2f} GiB", x / (1024.0 * 1024 * 1024));
  if (x >= 1024.0 * 1024) return fmt::format("{:.2f} MiB", x / (1024.0 * 1024));
  if (x >= 1024.0) return fmt::format("{:.1f} KiB", x / 1024.0);
  return fmt::format("{} B", b);
}

const char* kind_name(const DemonSpec& d) {
  if (d.kind == DemonSpec::Kind::kControl) return "control";
  return d.values == DemonSpec::Values::kAction ? "prediction (q)" : "prediction (v)";
}

struct CheckFlags {
  std::string path;
  std::uint64_t memory_limit = 0;  // bytes; 0: the memory available
  std::string robot;               // a simulated robot the file must fit, or ""
};

int run_check(const CheckFlags& flags) {
  const std::string& path = flags.path;
  auto spec = load_horde_file(path);
  if (!spec.ok()) {
    print_error("check", spec.status().message());
    return exit_code_for(spec.status());
  }
  auto horde = Horde::create(spec.value(), {.memory_limit = flags.memory_limit});
  if (!horde.ok()) {
    print_error("check", horde.status().message());
    return exit_code_for(horde.status());
  }
  const HordeSpec& s = spec.value();
  const Horde& h = *horde.value();
  if (!flags.robot.empty()) {
    // The checks `horde run --robot` makes before its first step: the same
    // code, so that check and run cannot disagree.
    auto stream = open_source({.robot = flags.robot, .steps = 1}, s);
    if (!stream.ok()) {
      print_error("check", stream.status().message());
      return exit_code_for(stream.status());
    }
  }
  std::cout << fmt::format(
      "{}: {} demons, {} signals ({} sensors), {} actions, {} policies, "
      "time step {} s, {} weights\n",
      path, s.demons.size(), s.signals.size(), h.sensors().size(), s.actions.size(),
      s.policies.size(), s.time_step, s.engine.double_precision ? "double" : "float");
  if (!flags.robot.empty())
    std::cout << fmt::format(
        "fits the {}: it has every sensor the file reads, its actions and its time step\n",
        flags.robot);
  std::cout << "\nfeature sets\n";
  for (const FeatureSetSpec& f : s.feature_sets) {
    auto set = FeatureSet::create(f.config);
    if (!set.ok()) continue;  // Horde::create succeeded, so it cannot fail
    std::cout << fmt::format("  {:<24} {:>10} features, {:>6} active at most\n", f.name,
                             set.value().size(), set.value().max_active());
  }
  // Listing 10^6 demons one a line took an eighth of checking them; past
  // kMaxListed, the rest are counted.
  constexpr std::size_t kMaxListed = 10000;
  std::cout << "\ndemons\n";
  for (std::size_t k = 0; k < s.demons.size() && k < kMaxListed; ++k) {
    const DemonSpec& d = s.demons[k];
    const std::string policy = d.policy == kNone ? "greedy (own)" : s.policies[d.policy].name;
    std::cout << fmt::format("  {:<28} {:<15} {:<10} policy {:<16} features {}\n", d.name,
                             kind_name(d), d.learner.algorithm, policy,
                             s.feature_sets[d.feature_set].name);
  }
  if (s.demons.size() > kMaxListed)
    std::cout << fmt::format("  ... and {} more demons\n", s.demons.size() - kMaxListed);
  std::cout << "\nunits (demons in a unit share one trace and are updated together)\n";
  std::size_t w = 0, t = 0, r = 0;
  const auto units = h.units();
  for (std::size_t u = 0; u < units.size(); ++u) {
    const UnitInfo& i = units[u];
    w += i.weight_bytes;
    t += i.trace_bytes;
    r += i.return_bytes;
    if (u >= kMaxListed) continue;
    std::string names;
    for (std::size_t k = 0; k < i.demons.size() && k < 3; ++k)
      names += (k ? ", " : "") + s.demons[i.demons[k]].name;
    if (i.demons.size() > 3) names += fmt::format(", ... ({} more)", i.demons.size() - 3);
    std::cout << fmt::format(
        "  unit {:<4} stage {} {:<12} {:>5} demons x {:>9} features  "
        "weights {:>10}  trace {:>10}  returns {:>10}  [{}]\n",
        u, i.stage, i.learner, i.demons.size(), i.n_features, bytes(i.weight_bytes),
        bytes(i.trace_bytes), bytes(i.return_bytes), names);
  }
  if (units.size() > kMaxListed)
    std::cout << fmt::format("  ... and {} more units\n", units.size() - kMaxListed);
  std::cout << fmt::format(
      "\nmemory: weights {}, traces {} (at their bound), online returns {}; "
      "total {}\n",
      bytes(w), bytes(t), bytes(r), bytes(w + t + r));
  return kExitOk;
}

}  // namespace

Subcommand add_check_command(CLI::App& app) {
  auto flags = std::make_shared<CheckFlags>();
  CLI::App* cmd = app.add_subcommand("check",
                                     "validate a horde file and show its demons, "
                                     "units and memory");
  cmd->add_option("hordefile", flags->path, "the horde file (docs/horde-file.md)")->required();
  cmd->add_option("--memory-limit", flags->memory_limit,
                  "refuse a horde whose weights, traces and online returns need more than this "
                  "(bytes, or with a unit: 512MB, 64GB; default: the memory available now)")
      ->transform(CLI::AsSizeValue(false));
  cmd->add_option("--robot", flags->robot,
                  "also check the file against this simulated robot (`horde robots` lists them): "
                  "its sensors, actions and time step");
  return {cmd, [flags] { return run_check(*flags); }};
}

}  // namespace horde::cli
