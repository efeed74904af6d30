#!/usr/bin/env bash
# Builds the parsers' libFuzzer harnesses in build-fuzz (clang-14, cmake/VircamFuzz.cmake) and runs
# each for SECONDS (default 60) on a copy of its seed corpus, after replaying its crash regressions
# (docs/reliability.md, Fuzzing). Prints per harness: executions, coverage (cov: ft:) and crashes;
# exits 1 if any harness crashed, leaked, timed out or allocated more than 2 GB (the crashing
# input is kept in build-fuzz/fuzz/<harness>/). First it runs vircam_sanitized_unit_tests, the unit
# tests of the same core and parser files under the same sanitizers, and exits 1 if one fails. Usage:
#   tools/fuzz.sh [SECONDS] [--merge] [--only NAME[,NAME...]] [--seed N] [--runs N] [--cpu SECONDS] [--timeout S]
#     --merge  merge the new inputs that add coverage back into tests/fuzz/corpus/<harness>/
#              (libFuzzer -merge=1: minimized; otherwise the repo's corpus is left untouched)
#     --only   run only these harnesses (camera_file pose pairs hloc_h5 gltf mesh image cli_spec)
#     --seed   libFuzzer's -seed (default 0: a new one each run); CI fixes it so that its short
#              smoke run tries the same inputs each time
#     --runs   stop each harness after N inputs (its corpus included), SECONDS still the cap: with
#              --seed, a run that does not depend on the machine's speed (CI's smoke)
#     --cpu    run each harness until it has used this much CPU time (user + sys), in rounds of at
#              most SECONDS wall time on the same corpus: on a shared machine a wall-time budget
#              says little about how much fuzzing was done
#     --timeout  an input that runs longer than S seconds of wall time is a hang (default 25); at
#              nice 19 on a loaded machine a slow input can pass 25 s while it waits for a core
# Environment: VIRCAM_FUZZ_BUILD_DIR (default build-fuzz), VIRCAM_FUZZ_JOBS (build jobs, default nproc).
set -euo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
BUILD=${VIRCAM_FUZZ_BUILD_DIR:-$ROOT/build-fuzz}
SECONDS_EACH=60
MERGE=0
ONLY=""
SEED=0
RUNS=-1
CPU_TARGET=0
TIMEOUT=25
while (($#)); do
  case "$1" in
    --merge) MERGE=1 ;;
    --only) ONLY=${2//,/ }; shift ;;
    --seed) SEED=$2; shift ;;
    --runs) RUNS=$2; shift ;;
    --cpu) CPU_TARGET=$2; shift ;;
    --timeout) TIMEOUT=$2; shift ;;
    -h|--help) sed -n '2,21p' "$0"; exit 0 ;;
    *) SECONDS_EACH=$1 ;;
  esac
  shift
done
HARNESSES=(camera_file pose pairs hloc_h5 gltf mesh image cli_spec lidar_ply)
[ -n "$ONLY" ] && read -r -a HARNESSES <<<"$ONLY"

cmake -S "$ROOT" -B "$BUILD" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_COMPILER=clang++-14 \
  -DVIRCAM_FUZZ=ON -DVIRCAM_BUILD_TESTS=OFF -DVIRCAM_BUILD_TOOLS=OFF -DVIRCAM_BUILD_BENCHMARKS=OFF \
  -DVIRCAM_INSTALL=OFF -DVIRCAM_WITH_PYTHON=OFF >/dev/null
cmake --build "$BUILD" -j "${VIRCAM_FUZZ_JOBS:-$(nproc)}" --target vircam_fuzzers vircam_sanitized_unit_tests

# The unit tests of the parsers and the core, sanitized (docs/reliability.md, Sanitizers).
(
  source "$ROOT/tests/sanitizers/env.sh"
  cd "$BUILD" && ./vircam_sanitized_unit_tests --gtest_brief=1 >sanitized_unit_tests.log 2>&1
) || { tail -40 "$BUILD/sanitized_unit_tests.log"; echo "sanitized unit tests failed (log: $BUILD/sanitized_unit_tests.log)"; exit 1; }
echo "sanitized unit tests: $(grep -E '^\[  PASSED  \]' "$BUILD/sanitized_unit_tests.log")"

# The issue counts an allocation over 2 GB as a bug; a run stops at the first crash.
LIMITS=(-rss_limit_mb=2048 -malloc_limit_mb=2048 -timeout="$TIMEOUT")
# Leaks inside libraries that are not vircam's, each with its reason.
export LSAN_OPTIONS="suppressions=$ROOT/tests/fuzz/lsan.supp${LSAN_OPTIONS:+:$LSAN_OPTIONS}"
# CPU seconds (user + sys) used so far by this shell's finished children, from bash's `times`
# (run in this shell: a $(...) subshell would count only its own children).
children_cpu() {
  # One file per run ($$), so that two runs of different harnesses can share build-fuzz.
  times >"$BUILD/fuzz/times.$$"
  awk 'NR == 2 { t = 0; for (i = 1; i <= 2; i++) { split($i, a, /m|s/); t += a[1] * 60 + a[2] } printf "%.1f", t }' "$BUILD/fuzz/times.$$"
}
failed=0
printf '%-12s %10s %8s %8s %8s %8s %s\n' harness execs cov ft cpu_s crashes note
for h in "${HARNESSES[@]}"; do
  bin=$BUILD/vircam_fuzz_$h
  work=$BUILD/fuzz/$h
  rm -rf "$work" && mkdir -p "$work/corpus" "$work/artifacts"
  cp -r "$ROOT/tests/fuzz/corpus/$h/." "$work/corpus/" 2>/dev/null || true
  dict=()
  [ -f "$ROOT/tests/fuzz/dict/$h.dict" ] && dict=(-dict="$ROOT/tests/fuzz/dict/$h.dict")
  note=""
  crashes=0
  # The regressions: every input that once crashed must now go through.
  if [ -d "$ROOT/tests/fuzz/regressions/$h" ] && [ -n "$(ls -A "$ROOT/tests/fuzz/regressions/$h")" ]; then
    if ! "$bin" "${LIMITS[@]}" "$ROOT/tests/fuzz/regressions/$h"/* >"$work/regressions.log" 2>&1; then
      note="regression crashed (see $work/regressions.log)"
      crashes=1
    fi
  fi
  mkdir -p "$BUILD/fuzz"
  children_cpu >"$work/cpu_start"
  cpu_start=$(cat "$work/cpu_start")
  execs=0
  : >"$work/fuzz.log"
  round=0
  while :; do
    "$bin" "${LIMITS[@]}" "${dict[@]}" -seed="$((SEED ? SEED + round : 0))" -runs="$RUNS" -max_total_time="$SECONDS_EACH" \
      -print_final_stats=1 -artifact_prefix="$work/artifacts/" "$work/corpus" >"$work/round.log" 2>&1 || true
    cat "$work/round.log" >>"$work/fuzz.log"
    n=$(sed -n 's/^stat::number_of_executed_units: *//p' "$work/round.log" | tail -1)
    execs=$((execs + ${n:-0}))
    round=$((round + 1))
    children_cpu >"$work/cpu_now"
    cpu=$(awk -v a="$(cat "$work/cpu_now")" -v b="$cpu_start" 'BEGIN { printf "%.0f", a - b }')
    # One round unless --cpu asks for more; stop at the first crash or a round that did not run.
    [ -z "$n" ] && break
    [ -n "$(find "$work/artifacts" -type f ! -name 'slow-unit-*')" ] && break
    awk -v c="$cpu" -v t="$CPU_TARGET" 'BEGIN { exit !(c < t) }' || break
  done
  ((execs)) || execs=""
  last=$(grep -E '^#[0-9]+' "$work/fuzz.log" | grep -E 'cov: ' | tail -1 || true)
  cov=$(sed -n 's/.* cov: \([0-9]*\).*/\1/p' <<<"$last")
  ft=$(sed -n 's/.* ft: \([0-9]*\).*/\1/p' <<<"$last")
  # crash-, leak-, timeout-, oom-: bugs; slow-unit- (an input over 10 s): noted, not a failure.
  found=$(find "$work/artifacts" -type f ! -name 'slow-unit-*' | wc -l)
  slow=$(find "$work/artifacts" -type f -name 'slow-unit-*' | wc -l)
  ((slow)) && note="$note $slow slow input(s) kept in $work/artifacts"
  if ((found)); then
    crashes=$((crashes + found))
    note="$note $(ls "$work/artifacts" | grep -v '^slow-unit-' | tr '\n' ' ')(log: $work/fuzz.log)"
  elif [ -z "$execs" ]; then
    crashes=$((crashes + 1))
    note="$note did not run (log: $work/fuzz.log)"
  fi
  ((crashes)) && failed=1
  printf '%-12s %10s %8s %8s %8s %8s %s\n' "$h" "${execs:-0}" "${cov:-?}" "${ft:-?}" "$cpu" "$crashes" "$note"
  if ((MERGE)); then
    "$bin" -merge=1 "${LIMITS[@]}" "$ROOT/tests/fuzz/corpus/$h" "$work/corpus" >"$work/merge.log" 2>&1 ||
      { echo "$h: merge failed (see $work/merge.log)"; failed=1; }
  fi
done
exit "$failed"
