#include "cli/run_excursions.h"

#include <charconv>
#include <filesystem>
#include <system_error>

namespace horde::cli {
namespace {

// "100:200" -> 100, 200; false for anything else.
bool parse_range(const std::string& text, std::uint64_t& lo, std::uint64_t& hi) {
  const std::size_t colon = text.find(':');
  if (colon == std::string::npos) return false;
  const char* end = text.data() + text.size();
  const auto a = std::from_chars(text.data(), text.data() + colon, lo);
  const auto b = std::from_chars(text.data() + colon + 1, end, hi);
  return a.ec == std::errc() && a.ptr == text.data() + colon && b.ec == std::errc() &&
         b.ptr == end && lo <= hi;
}

}  // namespace

void add_excursion_flags(CLI::App* cmd, ExcursionFlags* flags) {
  cmd->add_option("--excursions", flags->policy,
                  "a simulated or live robot: now and then leave the behaviour to follow this "
                  "policy of the horde file and judge its demons by the true return "
                  "(docs/run.md, Excursions); these steps are not learned from");
  cmd->add_option("--excursion-probability", flags->probability,
                  "with --excursions: the chance per learned step that one starts (default 0.01)")
      ->check(CLI::Range(0.0, 1.0));
  cmd->add_option("--excursion-steps", flags->steps,
                  "with --excursions: the longest excursion, in steps (default 100; it ends "
                  "sooner once every return of its demons has converged)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--recovery", flags->recovery,
                  "with --excursions: MIN:MAX, the steps of behaviour after an excursion before "
                  "learning resumes, drawn uniformly (default 100:200)")
      ->check(CLI::Validator(
          [](const std::string& text) {
            std::uint64_t lo = 0, hi = 0;
            return parse_range(text, lo, hi)
                       ? std::string()
                       : "expected MIN:MAX steps with MIN <= MAX (e.g. 100:200), not " + text;
          },
          "MIN:MAX"));
  cmd->add_option("--excursion-csv", flags->csv,
                  "with --excursions: write every sample here (CSV; default with a report: "
                  "REPORT/excursions.csv)");
}

ExcursionOptions excursion_options(const ExcursionFlags& flags, const std::string& report) {
  ExcursionOptions o{
      .policy = flags.policy, .probability = flags.probability, .steps = flags.steps};
  parse_range(flags.recovery, o.recovery_min, o.recovery_max);
  o.csv = flags.csv;
  if (o.csv.empty() && !report.empty() && !o.policy.empty())
    o.csv = (std::filesystem::path(report) / "excursions.csv").string();
  return o;
}

}  // namespace horde::cli
