#!/usr/bin/env bash
# `vircam localize` at scale (docs/localization.md, "At scale"): queries per second at 1 and 2
# threads on one synthetic scene, and the resident memory over a run of many queries with the
# reference cache bounded (--memory) and unbounded (a budget above every reference). Resident
# memory is sampled from /proc every 0.5 s; printed at each tenth of the run and at its peak.
# The outputs of the 1- and 2-thread runs are compared (the same bytes but the logs' times).
#
#   tools/bench/localize_bench.sh [--frames 48] [--width 256] [--queries 50] [--copies 10] [--memory 4M] [--vircam PATH] [--keep DIR]
#
# The scene: --frames references and --queries day and night 360° queries (no virtual-camera
# crops), each query sequence then copied into --copies sequences (rendering 1000 queries would
# take longer than localizing them): 2 x queries x copies queries in all.
set -euo pipefail

frames=48 width=256 queries=50 copies=10 memory=4M vircam="" keep=""
while [[ $# -gt 0 ]]; do
  case "$1" in
    --frames) frames="$2"; shift 2 ;;
    --width) width="$2"; shift 2 ;;
    --queries) queries="$2"; shift 2 ;;
    --memory) memory="$2"; shift 2 ;;
    --copies) copies="$2"; shift 2 ;;
    --vircam) vircam="$2"; shift 2 ;;
    --keep) keep="$2"; shift 2 ;;
    *) echo "localize_bench: unknown option $1" >&2; exit 2 ;;
  esac
done
here="$(cd "$(dirname "$0")/../.." && pwd)"
[[ -n "$vircam" ]] || vircam="$here/build/tools/vircam"
[[ -x "$vircam" ]] || { echo "localize_bench: no vircam binary at $vircam (build first, or --vircam PATH)" >&2; exit 2; }
dir=${keep:-$(mktemp -d)}
[[ -n "$keep" ]] || trap 'rm -rf "$dir"' EXIT
mkdir -p "$dir"

if [[ ! -d "$dir/ds/mapping" ]]; then
  t0=$(date +%s.%N)
  "$vircam" synth --scene hall --frames "$frames" --width "$width" --queries "$queries" --cameras '' --out "$dir/ds" >"$dir/synth.txt" 2>&1
  echo "synth: $frames references, $((2 * queries)) queries at ${width}x$((width / 2)) in $(echo "$(date +%s.%N) - $t0" | bc) s"
  for time in daytime nighttime; do
    for k in $(seq 2 "$copies"); do cp -r "$dir/ds/query_360/${time}_360_1" "$dir/ds/query_360/${time}_360_$k"; done
  done
  echo "scene: $(find "$dir/ds/query_360" -path '*/image/*' -type f | wc -l) queries in $(ls "$dir/ds/query_360" | wc -l) sequences"
fi
# The pairs once (the same for every run below), so that the runs time localization only.
[[ -f "$dir/pairs.txt" ]] || "$vircam" retrieve "$dir/ds" --top-k 5 --width "$width" --out "$dir/pairs.txt" >/dev/null 2>&1

# run NAME ARGS...: one localize run, its wall time, rate and resident memory.
run() {
  local name=$1
  shift
  rm -rf "$dir/$name"
  local t0 t1 pid
  t0=$(date +%s.%N)
  "$vircam" localize "$dir/ds" --pairs "$dir/pairs.txt" --reference-width "$width" --out "$dir/$name" \
    --summary "$dir/$name.json" "$@" >"$dir/$name.txt" 2>&1 &
  pid=$!
  : >"$dir/$name.rss"
  while kill -0 "$pid" 2>/dev/null; do
    awk '/VmRSS/ { print $2 }' "/proc/$pid/status" 2>/dev/null >>"$dir/$name.rss" || true
    sleep 0.5
  done
  wait "$pid"
  t1=$(date +%s.%N)
  local n
  n=$(python3 -c "import json; print(json.load(open('$dir/$name.json'))['written'])")
  python3 - "$dir/$name.rss" "$name" "$n" "$(echo "$t1 - $t0" | bc)" "$dir/$name.json" <<'EOF'
import json, sys
rss = [int(x) for x in open(sys.argv[1]).read().split()]
name, n, seconds, summary = sys.argv[2], int(sys.argv[3]), float(sys.argv[4]), json.load(open(sys.argv[5]))
cache = summary["details"]["reference_cache"]
tenths = [rss[min(len(rss) - 1, len(rss) * k // 10)] // 1024 for k in range(1, 11)] if rss else []
print(f"{name}: {n} queries in {seconds:.1f} s = {n / seconds:.2f} queries/s; "
      f"RSS MiB at each tenth {tenths}, peak {max(rss) // 1024 if rss else 0}; cache: budget {cache['budget_bytes'] / 2**20:.1f} MiB, "
      f"peak {cache['peak_bytes'] / 2**20:.1f} MiB, {cache['misses']} loads, {cache['evictions']} evictions")
for cam, c in summary["details"]["cameras"].items():
    m = c["mean_ms"]
    print(f"  {cam}: {c['localized']}/{c['queries']} localized; ms per query {m['query']:.1f} (features {m['features']:.1f}, "
          f"references {m['references']:.1f}, matching {m['matching']:.1f}, pose {m['pose']:.1f})")
EOF
}

run t1 --threads 1 --memory 64G
run t2 --threads 2 --memory 64G
run t2_bounded --threads 2 --memory "$memory"
same=yes
for f in $(cd "$dir/t1" && find . -name '*.txt'); do cmp -s "$dir/t1/$f" "$dir/t2/$f" && cmp -s "$dir/t1/$f" "$dir/t2_bounded/$f" || same=no; done
echo "results of t1, t2 and t2_bounded identical: $same"
echo "machine: $(nproc) cores, load $(cut -d' ' -f1-3 /proc/loadavg)"
