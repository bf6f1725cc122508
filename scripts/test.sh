#!/usr/bin/env bash
# Installs what is needed, builds horde twice (Release, and with
# AddressSanitizer + UndefinedBehaviorSanitizer) and runs every test in both.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
jobs=$(nproc)
phase_start=$SECONDS
phase() {  # prints how long the phase that just ended took
  echo "== $1: $((SECONDS - phase_start)) s"
  phase_start=$SECONDS
}

echo "== Release build and tests"
bash scripts/build.sh
phase "Release build"
ctest --test-dir build --output-on-failure -j "$jobs" --timeout 600
phase "Release tests"

echo "== AddressSanitizer + UndefinedBehaviorSanitizer build and tests"
# -O0 -g1: line numbers in reports (-g1 keeps the line tables, not the
# variables), and it compiles in about 60% of the time of -O1 and 89% of the
# time of -O0 -g, which keeps the suite inside its time budget.
cmake -S . -B build-asan -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O0 -g1" -DHORDE_SANITIZE=ON -DHORDE_BUILD_BENCH=OFF \
  -DPython_EXECUTABLE=/usr/bin/python3 -DPYTHON_EXECUTABLE=/usr/bin/python3 >/dev/null
ninja -C build-asan
phase "sanitizer build"
# The experiments' quick modes (tests named *Quick*) are whole experiments:
# minutes each at -O0 under the sanitizers. They run in the Release build
# above; here the experiments' code runs through their small unit tests.
#
# One process per shard of each test binary, not ctest's one per test: a
# sanitized -O0 binary takes 0.7 s to start and exit (registering and
# leak-scanning its globals), which over ~750 tests was more than half of this
# phase (docs/performance.md). Every test here is a GoogleTest (the Python
# module is not built under the sanitizers); a failing shard prints its log.
export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1
mapfile -t binaries < build-asan/test-binaries.txt
failed=0
passed=0
for bin in "${binaries[@]}"; do
  pids=()
  for ((i = 0; i < jobs; i++)); do
    (cd build-asan && GTEST_TOTAL_SHARDS=$jobs GTEST_SHARD_INDEX=$i \
       "./$bin" --gtest_filter='-*Quick*' --gtest_brief=1 >"shard-$bin-$i.log" 2>&1) &
    pids+=($!)
  done
  for ((i = 0; i < jobs; i++)); do
    if ! wait "${pids[$i]}"; then
      echo "== sanitizer shard $i of $jobs of $bin failed:"
      cat "build-asan/shard-$bin-$i.log"
      failed=1
    fi
    n=$(grep -h -E '^\[  PASSED  \] [0-9]+ test' "build-asan/shard-$bin-$i.log" | grep -o -E '[0-9]+' | head -1)
    passed=$((passed + ${n:-0}))
  done
done
[ "$failed" -eq 0 ] || exit 1
phase "sanitizer tests"
echo "Sanitizers: $passed tests passed in ${#binaries[@]} test binaries (all but the quick-mode experiment tests, run in Release above)"
