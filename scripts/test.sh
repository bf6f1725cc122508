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

echo "== Release build"
bash scripts/build.sh
phase "Release build"

# The Release tests run while the sanitizer build compiles: both are bound by
# the CPU, and the tests' serial tails (one long test, the Python suites) leave
# cores the compiler takes. Their output waits in build/release-tests.log.
echo "== Release tests, and the AddressSanitizer + UndefinedBehaviorSanitizer build"
ctest --test-dir build --output-on-failure -j "$jobs" --timeout 600 >build/release-tests.log 2>&1 &
release_tests=$!
# -O0 -g1: line numbers in reports (-g1 keeps the line tables, not the
# variables), and it compiles in about 60% of the time of -O1 and 89% of the
# time of -O0 -g, which keeps the suite inside its time budget.
cmake -S . -B build-asan -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O0 -g1" -DHORDE_SANITIZE=ON -DHORDE_BUILD_BENCH=OFF \
  -DPython_EXECUTABLE=/usr/bin/python3 -DPYTHON_EXECUTABLE=/usr/bin/python3 >/dev/null
asan_build=0
ninja -C build-asan || asan_build=$?
release=0
wait "$release_tests" || release=$?
tail -n 25 build/release-tests.log
if [ "$release" -ne 0 ]; then
  echo "== Release tests failed:"
  grep -E -A 40 '(Failed|\*\*\*)' build/release-tests.log | head -n 400
  exit 1
fi
[ "$asan_build" -eq 0 ] || exit "$asan_build"
phase "Release tests and sanitizer build"

echo "== Sanitizer tests"
# Left out here and run in Release above: the experiments' quick modes (tests
# named *Quick*, whole experiments: minutes each at -O0 under the sanitizers;
# the experiments' code runs here through their small unit tests), and the two
# exhaustive flag-matrix tests of `horde learn` (hundreds of processes that
# only parse flags).
filter='-*Quick*:CliLearnTest.EveryFlagALearnerDoesNotUseIsRejected:CliLearnTest.EveryParameterWithoutADefaultIsRequired'
# Shards of every test binary, run by a pool of $jobs processes, longest
# binaries first, instead of ctest's one process per test: a sanitized -O0
# binary takes 0.7 s to start and exit (registering and leak-scanning its
# globals), which over ~800 tests would be most of this phase
# (docs/performance.md). Every test here is a GoogleTest (the Python module is
# not built under the sanitizers); a failing shard prints its log.
export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1
shards=4
mapfile -t binaries < build-asan/test-binaries.txt
# The binaries with the most work first, so that the pool ends evenly.
ordered=()
for bin in horde_cli_tests horde_learners_tests horde_robots_tests; do
  for b in "${binaries[@]}"; do [ "$b" = "$bin" ] && ordered+=("$b"); done
done
for b in "${binaries[@]}"; do
  case " ${ordered[*]} " in *" $b "*) ;; *) ordered+=("$b") ;; esac
done
run_shard() {  # BINARY SHARD: runs one shard, its log in build-asan/shard-BINARY-SHARD.log
  cd build-asan && GTEST_TOTAL_SHARDS=$shards GTEST_SHARD_INDEX=$2 \
    "./$1" --gtest_filter="$filter" --gtest_brief=1 >"shard-$1-$2.log" 2>&1
}
export -f run_shard
export shards filter
rm -f build-asan/failed-shards
for b in "${ordered[@]}"; do
  for ((i = 0; i < shards; i++)); do echo "$b $i"; done
done | xargs -P "$jobs" -n 2 bash -c 'run_shard "$0" "$1" || echo "$0 $1" >>build-asan/failed-shards'
failed=0
passed=0
if [ -s build-asan/failed-shards ]; then
  while read -r b i; do
    echo "== sanitizer shard $i of $shards of $b failed:"
    cat "build-asan/shard-$b-$i.log"
  done <build-asan/failed-shards
  failed=1
fi
rm -f build-asan/failed-shards
for b in "${ordered[@]}"; do
  for ((i = 0; i < shards; i++)); do
    n=$(grep -h -E '^\[  PASSED  \] [0-9]+ test' "build-asan/shard-$b-$i.log" | grep -o -E '[0-9]+' | head -1 || true)
    passed=$((passed + ${n:-0}))
  done
done
[ "$failed" -eq 0 ] || exit 1
phase "sanitizer tests"
echo "Sanitizers: $passed tests passed in ${#binaries[@]} test binaries (all but the quick-mode experiment tests and the flag-matrix tests, run in Release above)"
