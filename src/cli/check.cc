#include "cli/check.h"

#include <fmt/format.h>

#include <iostream>
#include <memory>
#include <string>

#include "horde/engine/horde.h"
#include "horde/questions/horde_file.h"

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

int run_check(const std::string& path) {
  auto spec = load_horde_file(path);
  if (!spec.ok()) {
    print_error("check", spec.status().message());
    return exit_code_for(spec.status());
  }
  auto horde = Horde::create(spec.value());
  if (!horde.ok()) {
    print_error("check", horde.status().message());
    return exit_code_for(horde.status());
  }
  const HordeSpec& s = spec.value();
  const Horde& h = *horde.value();
  std::cout << fmt::format(
      "{}: {} demons, {} signals ({} sensors), {} actions, {} policies, "
      "time step {} s, {} weights\n",
      path, s.demons.size(), s.signals.size(), h.sensors().size(), s.actions.size(),
      s.policies.size(), s.time_step, s.engine.double_precision ? "double" : "float");
  std::cout << "\nfeature sets\n";
  for (const FeatureSetSpec& f : s.feature_sets) {
    auto set = FeatureSet::create(f.config);
    if (!set.ok()) continue;  // Horde::create succeeded, so it cannot fail
    std::cout << fmt::format("  {:<24} {:>10} features, {:>6} active at most\n", f.name,
                             set.value().size(), set.value().max_active());
  }
  std::cout << "\ndemons\n";
  for (const DemonSpec& d : s.demons) {
    const std::string policy = d.policy == kNone ? "greedy (own)" : s.policies[d.policy].name;
    std::cout << fmt::format("  {:<28} {:<15} {:<10} policy {:<16} features {}\n", d.name,
                             kind_name(d), d.learner.algorithm, policy,
                             s.feature_sets[d.feature_set].name);
  }
  std::cout << "\nunits (demons in a unit share one trace and are updated together)\n";
  std::size_t w = 0, t = 0, r = 0;
  const auto units = h.units();
  for (std::size_t u = 0; u < units.size(); ++u) {
    const UnitInfo& i = units[u];
    std::string names;
    for (std::size_t k = 0; k < i.demons.size() && k < 3; ++k)
      names += (k ? ", " : "") + s.demons[i.demons[k]].name;
    if (i.demons.size() > 3) names += fmt::format(", ... ({} more)", i.demons.size() - 3);
    std::cout << fmt::format(
        "  unit {:<4} stage {} {:<12} {:>5} demons x {:>9} features  "
        "weights {:>10}  trace {:>10}  returns {:>10}  [{}]\n",
        u, i.stage, i.learner, i.demons.size(), i.n_features, bytes(i.weight_bytes),
        bytes(i.trace_bytes), bytes(i.return_bytes), names);
    w += i.weight_bytes;
    t += i.trace_bytes;
    r += i.return_bytes;
  }
  std::cout << fmt::format(
      "\nmemory: weights {}, traces {} (at their bound), online returns {}; "
      "total {}\n",
      bytes(w), bytes(t), bytes(r), bytes(w + t + r));
  return kExitOk;
}

}  // namespace

Subcommand add_check_command(CLI::App& app) {
  auto path = std::make_shared<std::string>();
  CLI::App* cmd = app.add_subcommand("check",
                                     "validate a horde file and show its demons, "
                                     "units and memory");
  cmd->add_option("hordefile", *path, "the horde file (docs/horde-file.md)")->required();
  return {cmd, [path] { return run_check(*path); }};
}

}  // namespace horde::cli
