#!/usr/bin/env bash
# Instructions the remap kernel executes per output pixel on lavapipe, counted by valgrind's
# callgrind in the JIT-compiled shader code (no symbols: the "???" entries). Unlike wall times on
# a shared VM, these counts repeat exactly, so they compare kernel variants (docs/performance.md).
# Case: a 1024x512 RGB8 equirect (the demo panorama, made RGB) -> a 480x300 pinhole, bilinear/bicubic/nearest, one remap each.
# Usage: tools/bench/kernel_instructions.sh BUILD_DIR [INTERP...]   (default: nearest bilinear bicubic)
# Needs valgrind and oiiotool; takes about a minute per interpolation (run in parallel).
set -euo pipefail
src=$(cd "$(dirname "$0")/../.." && pwd)
build=${1:?usage: kernel_instructions.sh BUILD_DIR [INTERP...]}
shift
interps=("$@")
((${#interps[@]})) || interps=(nearest bilinear bicubic)
vircam="$build/tools/vircam"
[ -x "$vircam" ] || { echo "no $vircam" >&2; exit 1; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
oiiotool "$src/assets/panoramas/apollo17_equirect.png" --ch R=Y,G=Y,B=Y --resize 1024x512 -o "$tmp/pano.png"
printf 'model: pinhole\nimgw: 480\nimgh: 300\nfx: 262\nfy: 262\ncx: 240\ncy: 150\n' > "$tmp/cam.yaml"
count() {  # interp -> JIT instructions per output pixel
  local out="$tmp/cg.$1"
  LP_NUM_THREADS=0 valgrind --tool=callgrind --smc-check=all --callgrind-out-file="$out" \
    "$vircam" remap "$tmp/pano.png" --to "$tmp/cam.yaml" --rotate 20,5,0 --interp "$1" --out "$tmp/$1.png" \
    >/dev/null 2>&1
  callgrind_annotate --inclusive=no "$out" 2>/dev/null |
    awk -v px=$((480 * 300)) '/\?\?\?:0x[0-9a-f]+ \[\?\?\?\]/ { gsub(",", "", $1); s += $1 } END { printf "%.0f", s / px }'
}
for i in "${interps[@]}"; do (echo "$i: $(count "$i") instructions per output pixel") & done
wait
