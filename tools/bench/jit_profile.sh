#!/usr/bin/env bash
# Where a lavapipe kernel spends its time, instruction by instruction (docs/performance.md, "Fourth
# round"): runs COMMAND under `perf record` (software clock, no hardware counters needed) with
# tools/bench/jit_dump.c preloaded, which saves the shader machine code lavapipe generated; then
# matches the samples to that code and prints the loops (backward jumps) and functions (ret) that
# hold the most samples, with their instruction counts. OUT/annotated.txt has every instruction
# with its sample count.
# Usage: tools/bench/jit_profile.sh OUT -- COMMAND [ARGS...]
#   e.g. tools/bench/jit_profile.sh /tmp/prof -- build/tools/bench/vircam_bench_depth --width 1024 --height 512 --poses 2 --reps 2
# Needs perf (Debian: linux-perf), gcc and objdump; kernel.perf_event_paranoid <= 2.
set -euo pipefail
src=$(cd "$(dirname "$0")" && pwd)
out=${1:?usage: jit_profile.sh OUT -- COMMAND [ARGS...]}
shift
[ "${1:-}" = "--" ] && shift
(($#)) || { echo "usage: jit_profile.sh OUT -- COMMAND [ARGS...]" >&2; exit 2; }
for tool in perf gcc objdump; do command -v $tool >/dev/null || { echo "jit_profile.sh: needs $tool" >&2; exit 1; }; done
rm -rf "$out" && mkdir -p "$out/dump"
gcc -shared -fPIC -O1 -o "$out/jit_dump.so" "$src/jit_dump.c" -ldl
VIRCAM_JIT_DUMP_DIR="$out/dump" LD_PRELOAD="$out/jit_dump.so" \
  perf record -q -e cpu-clock -F 4000 -o "$out/perf.data" "$@" > "$out/command.log" 2>&1 ||
  { echo "jit_profile.sh: the command failed (see $out/command.log)" >&2; exit 1; }
perf script -i "$out/perf.data" -F ip 2>/dev/null > "$out/samples.txt"
ls "$out"/dump/*.bin >/dev/null 2>&1 || { echo "jit_profile.sh: no JIT code was dumped (no vkDestroyPipeline call?)" >&2; exit 1; }
python3 - "$out" <<'PY'
import glob, os, re, subprocess, sys
from collections import Counter
out = sys.argv[1]
ips = Counter(int(l.split()[0], 16) for l in open(f"{out}/samples.txt") if l.strip())
total = sum(ips.values())
# The dumped region holding the most samples.
best = None
for f in glob.glob(f"{out}/dump/*.bin"):
    _, a, b = os.path.basename(f)[:-4].split("_")
    a, b = int(a, 16), int(b, 16)
    n = sum(c for x, c in ips.items() if a <= x < b)
    if best is None or n > best[0]:
        best = (n, f, a, b)
n, f, a, b = best
asm = subprocess.run(["objdump", "-D", "-b", "binary", "-m", "i386:x86-64", f"--adjust-vma={a:#x}", f],
                     capture_output=True, text=True, check=True).stdout
rows = []
for line in asm.splitlines():
    m = re.match(r"\s*([0-9a-f]+):\t[0-9a-f ]+\t(.*)", line)
    if m:
        rows.append((int(m.group(1), 16), m.group(2).strip()))
with open(f"{out}/annotated.txt", "w") as o:
    for x, ins in rows:
        o.write(f"{x:x} {ips.get(x, 0):6d} {ins}\n")
print(f"samples: {total} in all, {n} ({100 * n / max(total, 1):.1f} %) in the JIT code at {a:#x}")
def span(lo, hi):
    sel = [(x, ins) for x, ins in rows if lo <= x <= hi]
    return len(sel), sum(ips.get(x, 0) for x, _ in sel)
# Functions: code between ret instructions; loops: a backward jump and its target.
starts, funcs = rows[0][0], []
for x, ins in rows:
    if ins.startswith("ret"):
        funcs.append((starts, x))
        starts = x + 1
loops = []
for x, ins in rows:
    m = re.match(r"j\w+\s+0x([0-9a-f]+)", ins)
    if m and int(m.group(1), 16) < x:
        loops.append((int(m.group(1), 16), x))
print("\nfunctions (ret to ret) with >= 1 % of the JIT samples: start..end, instructions, share")
for lo, hi in funcs:
    k, s = span(lo, hi)
    if s >= 0.01 * n:
        print(f"  {lo:x}..{hi:x} {k:5d} instr {100 * s / n:5.1f} %")
print("\nloops (backward jumps) with >= 2 % of the JIT samples, innermost last when nested")
for lo, hi in sorted(loops, key=lambda l: (l[0], -l[1])):
    k, s = span(lo, hi)
    if s >= 0.02 * n:
        calls = sum(1 for x, ins in rows if lo <= x <= hi and ins.startswith("call"))
        print(f"  {lo:x}..{hi:x} {k:5d} instr {calls:2d} calls {100 * s / n:5.1f} %")
PY
