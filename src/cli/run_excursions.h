// The excursion flags of `horde run` (run/excursions.h).
#ifndef HORDE_CLI_RUN_EXCURSIONS_H_
#define HORDE_CLI_RUN_EXCURSIONS_H_

#include <CLI/CLI.hpp>
#include <cstdint>
#include <string>

#include "horde/run/excursions.h"

namespace horde::cli {

struct ExcursionFlags {
  std::string policy;  // "": no excursions
  double probability = 0.01;
  std::uint64_t steps = 100;
  std::string recovery = "100:200";  // MIN:MAX, checked by the flag
  std::string csv;
};

// --excursions, --excursion-probability, --excursion-steps, --recovery, --excursion-csv.
void add_excursion_flags(CLI::App* cmd, ExcursionFlags* flags);

// The options the flags ask for; the samples go to --excursion-csv, else to
// REPORT/excursions.csv with a report (`report` "": none).
ExcursionOptions excursion_options(const ExcursionFlags& flags, const std::string& report);

}  // namespace horde::cli

#endif  // HORDE_CLI_RUN_EXCURSIONS_H_
