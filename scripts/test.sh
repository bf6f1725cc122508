#!/usr/bin/env bash
# Installs what is needed, builds horde twice (Release, and with
# AddressSanitizer + UndefinedBehaviorSanitizer) and runs every test in both.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
jobs=$(nproc)

echo "== Release build and tests"
bash scripts/build.sh
ctest --test-dir build --output-on-failure -j "$jobs" --timeout 600

echo "== AddressSanitizer + UndefinedBehaviorSanitizer build and tests"
# -O0 -g: full line numbers in reports, and it compiles in about 60% of the
# time of -O1 (measured: 4 min 38 s for the whole build on 2 cores), which
# keeps the suite inside its time budget; the tests then take about 2.5 min.
cmake -S . -B build-asan -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O0 -g" -DHORDE_SANITIZE=ON -DHORDE_BUILD_BENCH=OFF \
  -DPython_EXECUTABLE=/usr/bin/python3 -DPYTHON_EXECUTABLE=/usr/bin/python3 >/dev/null
ninja -C build-asan
# The experiments' quick modes (tests named *Quick*) are whole experiments:
# minutes each at -O0 under the sanitizers. They run in the Release build
# above; here the experiments' code runs through their small unit tests.
#
# One process per shard, not ctest's one per test: a sanitized -O0 binary
# takes 0.7 s to start and exit (registering and leak-scanning its globals),
# which over ~750 tests was more than half of this phase (540 s against
# about 250 s in $jobs shards; docs/performance.md). Every test here is a
# GoogleTest of horde_tests (the Python module is not built under the
# sanitizers); a failing shard prints its log.
export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1
pids=()
for ((i = 0; i < jobs; i++)); do
  (cd build-asan && GTEST_TOTAL_SHARDS=$jobs GTEST_SHARD_INDEX=$i \
     ./horde_tests --gtest_filter='-*Quick*' --gtest_brief=1 >"shard-$i.log" 2>&1) &
  pids+=($!)
done
failed=0
for ((i = 0; i < jobs; i++)); do
  if ! wait "${pids[$i]}"; then
    echo "== sanitizer shard $i of $jobs failed:"
    cat "build-asan/shard-$i.log"
    failed=1
  else
    grep -h -E '^\[  (PASSED|SKIPPED) +\]' "build-asan/shard-$i.log" | sed "s/^/shard $i: /" | head -n 3
  fi
done
[ "$failed" -eq 0 ] || exit 1
in_ctest=$(ctest --test-dir build-asan -N | grep -c 'Test *#')
quick=$(ctest --test-dir build-asan -N -R 'Quick' | grep -c 'Test *#')
echo "Sanitizers: $((in_ctest - quick)) tests of horde_tests, all but the $quick quick-mode experiment tests (run in Release above)"
