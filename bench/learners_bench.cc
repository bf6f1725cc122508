// Nanoseconds per update of every prediction learner, for 8, 128 and 1,024
// active binary features, at 10^4 and at 10^7 total features. The two sizes
// must cost about the same: an update is proportional to the non-zeros of
// x_t, x_tp1 and the trace, never to the number of features.
//
//   ./build/horde_bench --benchmark_filter=Prediction
//
// Two trace regimes:
//  - lambda = 0: the trace is rho x_t, so the work is fixed by the active count;
//  - lambda = 0.9 over a recurring pool of 16 feature vectors: the trace
//    holds the same bounded support at both sizes.
// The feature vectors have the same structure at both sizes (RandomPool), so
// the instruction counts are equal and any difference in time is the memory
// hierarchy (cache and TLB misses over a larger array).
// Weights in double precision, one demon, sparse bounded traces.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include "horde/learners/registry.h"

namespace horde {
namespace {

// A pool of random binary feature vectors with the same structure at every
// size: indices are drawn from [0, 10^4) and then spread by n / 10^4, so the
// traces hold the same number of entries at 10^4 and at 10^7 features and
// only the memory footprint differs.
std::vector<SparseVector> RandomPool(std::size_t pool, std::size_t n_features, std::size_t active,
                                     std::uint64_t seed) {
  constexpr std::size_t kBase = 10000;
  std::mt19937_64 rng(seed);
  std::uniform_int_distribution<FeatureIndex> pick(0, static_cast<FeatureIndex>(kBase - 1));
  const std::size_t spread = std::max<std::size_t>(1, n_features / kBase);
  std::vector<SparseVector> out(pool);
  for (auto& x : out) {
    x.reserve(active);
    std::vector<FeatureIndex> seen;
    while (x.size() < active) {
      const FeatureIndex i = pick(rng);
      if (std::find(seen.begin(), seen.end(), i) != seen.end()) continue;
      seen.push_back(i);
      x.push_back(static_cast<FeatureIndex>(i * spread + (i * 7919) % spread));
    }
  }
  return out;
}

std::unique_ptr<PredictionLearner<double>> MakeLearner(const std::string& algorithm,
                                                       std::size_t n_features, std::size_t active,
                                                       std::string* error) {
  LearnerSpec spec;
  spec.algorithm = algorithm;
  spec.params.alpha = 0.1 / static_cast<double>(active);
  spec.params.alpha_h = 0.01 / static_cast<double>(active);
  spec.params.beta = 0.9;
  spec.params.zeta = 0.5;
  spec.params.psi0 = 1.0;
  spec.params.psi_max = 2.0;
  auto made = make_prediction_learner<double>(spec, n_features, 1);
  if (!made.ok()) {
    *error = made.status().message();
    return nullptr;
  }
  return std::move(made).value();
}

// One benchmark step: the same transition pattern for every learner.
inline void Step(PredictionLearner<double>& learner, const std::vector<SparseVector>& xs,
                 std::size_t t, double lambda) {
  const std::size_t pool = xs.size();
  const SparseVector& x = xs[t % pool];
  const SparseVector& xp = xs[(t + 1) % pool];
  const double rho = (t % 3 == 0) ? 0.5 : 1.5;
  Transition tr{.x_t = x,
                .x_tp1 = xp,
                .gamma_t = t == 0 ? 0.0 : 0.9,
                .gamma_tp1 = 0.9,
                .lambda = lambda,
                .rho_t = rho,
                .pi_t = 0.5 * rho,
                .mu_t = 0.5};
  learner.update(tr, 1.0);
}

void BM_Update(benchmark::State& state, std::string algorithm, double lambda) {
  const auto n_features = static_cast<std::size_t>(state.range(0));
  const auto active = static_cast<std::size_t>(state.range(1));
  std::string error;
  auto learner = MakeLearner(algorithm, n_features, active, &error);
  if (!learner) {
    state.SkipWithError(error.c_str());
    return;
  }
  // lambda = 0: a fresh vector each step from a large pool; lambda > 0: a
  // small recurring pool so the trace support is the same at both sizes.
  const std::size_t pool = lambda == 0.0 ? 256 : 16;
  const auto xs = RandomPool(pool, n_features, active, 42);
  std::size_t t = 0;
  for (auto _ : state) Step(*learner, xs, t++, lambda);
  state.counters["trace_nnz_hint"] = static_cast<double>(active);
}

int RegisterAll() {
  for (const LearnerInfo& info : learners()) {
    if (info.control) continue;
    for (double lambda : {0.0, 0.9}) {
      const std::string name =
          "Prediction/" + std::string(info.name) + (lambda == 0.0 ? "/lambda0" : "/lambda0.9");
      auto* b =
          benchmark::RegisterBenchmark(name.c_str(), BM_Update, std::string(info.name), lambda);
      for (long n : {10000L, 10000000L})
        for (long active : {8L, 128L, 1024L}) b->Args({n, active});
      b->ArgNames({"features", "active"});
    }
  }
  return 0;
}

// `horde_bench --fixed ALGORITHM FEATURES ACTIVE LAMBDA STEPS` runs exactly
// STEPS updates and exits: a fixed workload for counting instructions with
// valgrind --tool=callgrind, which is repeatable where wall time is not.
int RunFixed(char** argv) {
  const std::string algorithm = argv[2];
  const auto n = static_cast<std::size_t>(std::stoull(argv[3]));
  const auto active = static_cast<std::size_t>(std::stoull(argv[4]));
  const double lambda = std::stod(argv[5]);
  const auto steps = static_cast<std::size_t>(std::stoull(argv[6]));
  std::string error;
  auto learner = MakeLearner(algorithm, n, active, &error);
  if (!learner) {
    std::fprintf(stderr, "%s\n", error.c_str());
    return 2;
  }
  const auto xs = RandomPool(lambda == 0.0 ? 256 : 16, n, active, 42);
  for (std::size_t t = 0; t < steps; ++t) Step(*learner, xs, t, lambda);
  std::printf("%zu updates of %s\n", steps, algorithm.c_str());
  return 0;
}

}  // namespace
}  // namespace horde

int main(int argc, char** argv) {
  if (argc == 7 && std::string(argv[1]) == "--fixed") return horde::RunFixed(argv);
  horde::RegisterAll();
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
