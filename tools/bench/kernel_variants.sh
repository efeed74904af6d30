#!/usr/bin/env bash
# Where the remap kernel's time goes on a CPU Vulkan driver (docs/performance.md): builds
# diagnostic variants of shaders/remap.comp (the PIXEL_U8 build) into a temporary folder and runs
# `vircam_bench_remap --profile` with each, through VIRCAM_SHADER_DIR (engine/gpu/shaders.h).
# The variants compute wrong images on purpose; they only show what a part of the kernel costs:
#   base           the kernel as it is in this checkout
#   notrig         equirect_project without its two atan2 (a rational stand-in)
#   noload         the U8 load_pixel without memory reads (a value made from the pixel index)
#   notrig_noload  both
# Each variant runs `rounds` times, in turn, so that a change in the machine's load is spread over
# all of them. A patch that no longer applies (the kernel changed) stops the script.
# Usage: tools/bench/kernel_variants.sh BUILD_DIR [ROUNDS] [-- profile args]
#   e.g. tools/bench/kernel_variants.sh build-bench 2 -- --frames 5 --warmup 1
set -euo pipefail
src=$(cd "$(dirname "$0")/../.." && pwd)
build=${1:?usage: kernel_variants.sh BUILD_DIR [ROUNDS] [-- profile args]}
rounds=${2:-2}
shift $(( $# >= 2 ? 2 : 1 ))
[ "${1:-}" = "--" ] && shift
bench="$build/tools/bench/vircam_bench_remap"
[ -x "$bench" ] || { echo "no $bench: build the target vircam_bench_remap first" >&2; exit 1; }
glslang=$(command -v glslangValidator) || { echo "glslangValidator not found" >&2; exit 1; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

# patch FILE OLD NEW: replaces the one occurrence of OLD (exact text) in FILE, or fails.
patch_text() {
  python3 - "$1" "$2" "$3" <<'PY'
import sys
path, old, new = sys.argv[1], sys.argv[2], sys.argv[3]
text = open(path).read()
if text.count(old) < 1:
    sys.exit(f"kernel_variants.sh: {path} no longer contains {old!r}; update the script")
open(path, "w").write(text.replace(old, new, 1))
PY
}
notrig() {
  patch_text "$1/shared/camera_math.h" "  real lon = atan2_(p.x, p.z);" "  real lon = p.x / (abs(p.z) + real(1));"
  patch_text "$1/shared/camera_math.h" "  real lat = atan2_(-p.y, h);" "  real lat = -p.y / (h + real(1));"
}
noload() {  # the first load_pixel in remap.comp is the PIXEL_U8 one
  patch_text "$1/remap.comp" "vec4 load_pixel(uint i) {" \
    "vec4 load_pixel(uint i) {
  return vec4(float(i & 255u), float((i >> 8) & 255u), float((i >> 16) & 255u), 0.0);"
}

variants="base notrig noload notrig_noload"
for v in $variants; do
  mkdir -p "$tmp/src/$v" "$tmp/spv/$v"
  cp -r "$src/shaders/." "$tmp/src/$v/"
  case $v in
    notrig) notrig "$tmp/src/$v" ;;
    noload) noload "$tmp/src/$v" ;;
    notrig_noload) notrig "$tmp/src/$v"; noload "$tmp/src/$v" ;;
  esac
  "$glslang" -V --target-env vulkan1.2 -S comp -I"$tmp/src/$v" -DPIXEL_U8 \
    -o "$tmp/spv/$v/remap_u8.spv" "$tmp/src/$v/remap.comp" > /dev/null
done

for r in $(seq 1 "$rounds"); do
  for v in $variants; do
    echo "== variant $v, round $r"
    VIRCAM_SHADER_DIR="$tmp/spv/$v" "$bench" --profile "$@" | sed -n '/^vircam phases/,$p'
  done
done
