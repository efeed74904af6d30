#!/usr/bin/env bash
# tools/fuzz_stop.sh H [--at SECONDS]: stops a running `tools/fuzz.sh --only H` mid-round (SIGINT to
# libFuzzer, which prints its final stats) and merges its work corpus into tests/fuzz/corpus/H
# (libFuzzer -merge=1); prints the executions (all rounds), cov and ft (last line) and the CPU s
# (rounds done + the interrupted one), as tools/fuzz.sh would have at the end (docs/reliability.md,
# Fuzzing). With --at, it first waits (checking every 20 s) until the run has used SECONDS of CPU,
# rather than the end of the round in which tools/fuzz.sh's --cpu would stop it; if the run ends
# first (a find), it says so and leaves it.
set -euo pipefail
h=$1
at=${3:-0}
[ "${2:-}" = "--at" ] || at=0
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd); B=${VIRCAM_FUZZ_BUILD_DIR:-$ROOT/build-fuzz}; W=$B/fuzz/$h
tick=$(getconf CLK_TCK)
# CPU s of the live fuzzer process (0 between rounds) and of the rounds done.
live_cpu() {
  local p
  p=$(pgrep -f "^$B/vircam_fuzz_$h " | head -1 || true)
  if [ -n "$p" ]; then awk -v t=$tick '{printf "%.1f", ($14 + $15) / t}' /proc/$p/stat 2>/dev/null || echo 0; else echo 0; fi
}
done_cpu() { awk -v a="$(cat $W/cpu_now 2>/dev/null || cat $W/cpu_start)" -v b="$(cat $W/cpu_start)" 'BEGIN{printf "%.1f", a-b}'; }
while awk -v a="$(done_cpu)" -v b="$(live_cpu)" -v t=$at 'BEGIN { exit !(a + b < t) }'; do
  pgrep -f "tools/fuzz.sh .*--only $h\$" >/dev/null || { echo "$h: tools/fuzz.sh ended before $at CPU s (see its output)"; exit 1; }
  sleep 20
done
fz=$(pgrep -f "^$B/vircam_fuzz_$h " | head -1 || true)
sh=$(pgrep -f "tools/fuzz.sh .*--only $h\$" | head -1 || true)
cpu_live=0
if [ -n "$fz" ]; then
  read -r ut st < <(awk '{print $14, $15}' /proc/$fz/stat)
  cpu_live=$(awk -v u=$ut -v s=$st -v t=$tick 'BEGIN{printf "%.1f", (u+s)/t}')
fi
[ -n "$sh" ] && kill -9 $(pgrep -f "tools/fuzz.sh .*--only $h\$") 2>/dev/null || true
if [ -n "$fz" ]; then kill -INT $fz; while kill -0 $fz 2>/dev/null; do sleep 0.5; done; cat $W/round.log >>$W/fuzz.log; fi
done_cpu=$(awk -v a="$(cat $W/cpu_now 2>/dev/null || cat $W/cpu_start)" -v b="$(cat $W/cpu_start)" 'BEGIN{printf "%.1f", a-b}')
execs=$(sed -n 's/^stat::number_of_executed_units: *//p' $W/fuzz.log | awk '{s+=$1} END{print s}')
last=$(grep -E '^#[0-9]+' $W/fuzz.log | grep 'cov: ' | tail -1)
echo "$h execs=$execs cov=$(sed -n 's/.* cov: \([0-9]*\).*/\1/p' <<<"$last") ft=$(sed -n 's/.* ft: \([0-9]*\).*/\1/p' <<<"$last") cpu_s=$(awk -v a=$done_cpu -v b=$cpu_live 'BEGIN{printf "%.0f", a+b}') (rounds done $done_cpu + live $cpu_live) artifacts=$(ls $W/artifacts | tr '\n' ' ')"
before=$(ls $ROOT/tests/fuzz/corpus/$h | wc -l)
$B/vircam_fuzz_$h -merge=1 -rss_limit_mb=2048 -malloc_limit_mb=2048 -timeout=60 $ROOT/tests/fuzz/corpus/$h $W/corpus >$W/merge.log 2>&1 || echo "merge failed: $W/merge.log"
echo "$h corpus: $before -> $(ls $ROOT/tests/fuzz/corpus/$h | wc -l) files"
