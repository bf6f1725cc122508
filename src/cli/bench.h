// `horde bench`: the engine's benchmarks, measured in one run and printed
// against the project's goals.
//
//   horde bench                          # both workloads, a few minutes
//   horde bench --workload nexting --threads 2 --json nexting.json
//   horde bench --quick                  # scaled down: a few seconds, for CI
//
// The workloads (bench/workloads.h) are built in code and fed a seeded
// synthetic sensorimotor stream:
//  - nexting: 6,000 TD(lambda) demons over 6,065 binary features, 457 active;
//  - scaling: 8,000 GTD(lambda) demons about 300 single-action policies over
//    2^16 hashed features, 500 active, behaviour uniform over 5 actions.
// For each it measures, in this process:
//  - the engine's steps per second (full size);
//  - the same demons as one independent learner object per demon, each with
//    its own trace (the RLPark design), and the engine's speedup over it;
//  - the bytes of weights and traces the engine touches per step
//    (Horde::bytes_touched_per_step) against this machine's memory bandwidth,
//    measured here with a large memcpy;
//  - constant cost: the time per step over steps 1,000-2,000 and over a late
//    window, and the peak and current resident memory at both. The goal's
//    late window is steps 1,000,000-1,001,000; full size that takes hours on
//    a 2-core machine, so the check runs on the same workloads with the
//    demons divided by 50 (--full-length: full size), and by default its late
//    window is steps 100,000-101,000 (--constant-cost-steps 1000000: the
//    goal's).
// Every goal is printed as measured value, goal, met / NOT met. The exit
// code is 0 whether or not goals are met (it is a measurement), 2 on a bad
// flag, 1 on an internal error. Details: docs/performance.md.
#ifndef HORDE_SRC_CLI_BENCH_H_
#define HORDE_SRC_CLI_BENCH_H_

#include <CLI/CLI.hpp>

#include "cli/common.h"

namespace horde::cli {

// Registers `bench` on `app`. REQUIRES: app outlives the returned Subcommand.
Subcommand add_bench_command(CLI::App& app);

}  // namespace horde::cli

#endif  // HORDE_SRC_CLI_BENCH_H_
