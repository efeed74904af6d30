#!/usr/bin/env bash
# One short look at vircam on a machine's Vulkan device (a GPU, where there is one): prints
# `vircam devices`, runs the remap, crop, depth and render benchmarks on the device with short
# settings, and writes one table of the figures against the CPU baselines of the same run:
#   remap   Gpix/s, against OpenCV's cv::remap (vircam_bench_remap: new rotation per frame, and a
#           fixed rotation with OpenCV's cached CV_16SC2 map)
#   depth   Mrays/s, against Embree (vircam_bench_depth)
#   crop    frames/s of the decode -> remap -> encode pipeline (vircam_bench_crop), and `vircam
#           crop` against FFmpeg's v360 filter (tools/bench/v360_bench.sh; "n/a" without ffmpeg)
#   render  frames/s of `vircam render` on a synthetic scene, against its CPU reference (--cpu)
# Sized to take under 5 minutes on a GPU machine once built (docs/performance.md, "GPU check");
# --quick is the CI-sized run (ctest bench_gpu_check_smoke), which on lavapipe checks only that
# every step runs and the table is filled.
#
#   tools/bench/gpu_check.sh [--quick] [--device N|NAME] [--build DIR] [--out FILE]
#
# --build: a configured build folder (default ./build; built here with `cmake --build` when a
# target is missing; no packages are installed, the machine may be offline). --out: the table
# as markdown (default: printed only). Exit 1 if a benchmark fails or its check does.
set -euo pipefail

quick=0 device="" build="" out=""
while [[ $# -gt 0 ]]; do
  case "$1" in
    --quick) quick=1; shift ;;
    --device) device="$2"; shift 2 ;;
    --build) build="$2"; shift 2 ;;
    --out) out="$2"; shift 2 ;;
    -h|--help) sed -n '2,21p' "$0"; exit 0 ;;
    *) echo "gpu_check: unknown option $1" >&2; exit 2 ;;
  esac
done
root="$(cd "$(dirname "$0")/../.." && pwd)"
build="$(cd "${build:-$root/build}" 2>/dev/null && pwd)" ||
  { echo "gpu_check: no build folder (configure one as README.md says, or --build DIR)" >&2; exit 2; }
targets=(vircam vircam_bench_remap vircam_bench_crop vircam_bench_depth)
for t in "${targets[@]}"; do
  [[ -x "$build/tools/bench/$t" || -x "$build/tools/$t" ]] && continue
  cmake --build "$build" -j "$(nproc)" --target "${targets[@]}" >&2
  break
done
vircam="$build/tools/vircam"
bench="$build/tools/bench"
dev=()
[[ -n "$device" ]] && dev=(--device "$device")

work="$(mktemp -d /tmp/gpu_check.XXXXXX)"
trap 'rm -rf "$work"' EXIT

# The settings: --quick for CI, otherwise enough work for a GPU to show its rate.
if ((quick)); then
  remap_args=(--frames 1 --warmup 0) crop_args=(--quick) depth_args=(--quick) v360_args=(--quick)
  render_width=256 render_frames=2
else
  remap_args=(--frames 10 --warmup 2) crop_args=(--frames 24) depth_args=(--width 2048 --height 1024 --poses 16 --reps 3)
  v360_args=(--frames 8 --reps 2) render_width=2048 render_frames=16
fi

step() { echo; echo "== $*"; }
field() { # FILE LABEL INDEX: the INDEX-th decimal number (1-based) on the first line starting with LABEL
  awk -v label="$2" -v n="$3" 'index($0, label) == 1 {
      rest = substr($0, length(label) + 1); k = 0
      while (match(rest, /[0-9]+\.[0-9]+/)) { k++; if (k == n) { print substr(rest, RSTART, RLENGTH); exit }
        rest = substr(rest, RSTART + RLENGTH) } }' "$1"
}

step "vircam devices"
"$vircam" devices

step "remap: vircam_bench_remap ${remap_args[*]}"
"$bench/vircam_bench_remap" "${remap_args[@]}" "${dev[@]}" | tee "$work/remap.txt"
grep -q '^vulkan:' "$work/remap.txt"
device_name=$(sed -n 's/^vulkan: *\(.*\) (\([a-z-]*\);.*/\1 (\2)/p' "$work/remap.txt")

step "crop: vircam_bench_crop ${crop_args[*]}"
"$bench/vircam_bench_crop" "${crop_args[@]}" "${dev[@]}" | tee "$work/crop.txt"

step "depth: vircam_bench_depth ${depth_args[*]}"
"$bench/vircam_bench_depth" "${depth_args[@]}" "${dev[@]}" | tee "$work/depth.txt"
grep -q -- '-> ok' "$work/depth.txt"

step "crop vs FFmpeg v360: tools/bench/v360_bench.sh ${v360_args[*]}"
v360_status=0
env ${device:+VIRCAM_DEVICE="$device"} bash "$root/tools/bench/v360_bench.sh" "${v360_args[@]}" --vircam "$vircam" | tee "$work/v360.txt" ||
  v360_status=$?
((v360_status == 0 || v360_status == 77)) || { echo "gpu_check: v360_bench.sh failed ($v360_status)" >&2; exit 1; }

step "render: vircam render, device and CPU reference, ${render_frames} x equirect ${render_width}x$((render_width / 2))"
"$vircam" synth --scene atrium --gltf --out "$work/scene" --frames "$render_frames" --width 128 --queries 1 --crops 0 \
  --cameras pinhole "${dev[@]}" >/dev/null
render() { # NAME EXTRA-ARGS...: prints the frames/s from the command's own summary line
  local name=$1; shift
  "$vircam" render --scene "$work/scene/scene/atrium.gltf" --camera "equirect:${render_width}x$((render_width / 2))" \
    --poses "$work/scene/mapping/daytime_360_0/camera_pose.json" --out "$work/render_$name" "$@" 2>&1 |
    tee "$work/render_$name.txt" >&2
  awk -v n="$render_frames" 'match($0, /poses: .* in [0-9.]+ s/) { s = $0; sub(/.* in /, "", s); sub(/ s.*/, "", s); printf "%.2f", n / s }' \
    "$work/render_$name.txt"
}
render_gpu=$(render device "${dev[@]}")
render_cpu=$(render cpu --cpu)

# The table.
num() { [[ -n "$1" ]] && echo "$1" || echo "n/a"; }
ratio() { awk -v a="$1" -v b="$2" 'BEGIN { if (a == "" || b == "" || b + 0 == 0) print "n/a"; else printf "%.2fx", a / b }'; }
gpix() { awk -v m="$1" 'BEGIN { if (m == "") print "n/a"; else printf "%.3f", m / 1000 }'; }
{
  echo "| what | vircam | CPU baseline (same run) | vircam / baseline |"
  echo "|---|---|---|---|"
  for cam in pinhole fisheye3; do
    a_line=$(grep -m1 "^(a) $cam .*new rotation" "$work/remap.txt" | cut -d' ' -f1-3)
    b_line=$(grep -m1 "^(b) $cam .*CV_16SC2" "$work/remap.txt" | sed 's/ \{2,\}.*//')
    echo "| remap $a_line new rotation per frame: Gpix/s | $(gpix "$(field "$work/remap.txt" "$a_line" 4)") | OpenCV map build + cv::remap $(gpix "$(field "$work/remap.txt" "$a_line" 2)") | $(field "$work/remap.txt" "$a_line" 5)x |"
    echo "| remap $b_line: Gpix/s | $(gpix "$(field "$work/remap.txt" "$b_line" 4)") | OpenCV cached CV_16SC2 map $(gpix "$(field "$work/remap.txt" "$b_line" 2)") | $(field "$work/remap.txt" "$b_line" 5)x |"
  done
  d_vircam=$(field "$work/depth.txt" "Mrays/s" 2)
  d_embree=$(field "$work/depth.txt" "Mrays/s" 1)
  echo "| depth ray cast: Mrays/s ($(sed -n 's/^scene: *//p' "$work/depth.txt" | cut -d: -f1)) | $(num "$d_vircam") | Embree $(num "$d_embree") | $(ratio "$d_vircam" "$d_embree") |"
  crop_fps=$(sed -n 's/^pipeline: \([0-9.]*\) frames\/s.*/\1/p' "$work/crop.txt")
  crop_bound=$(sed -n 's/^ratio: pipeline \/ CPU-shared bound = \([0-9.]*\).*/\1/p' "$work/crop.txt")
  echo "| crop pipeline ($(head -1 "$work/crop.txt" | sed 's/^vircam_bench_crop: //')): frames/s | $(num "$crop_fps") | its stage bound (the stages alone, sharing the machine) | $(num "$crop_bound") of the bound |"
  for c in "(a) same rotations, all frames" "(b) rotations per frame"; do
    if ((v360_status == 0)); then
      echo "| vircam crop, $c: frames/s | $(field "$work/v360.txt" "$c" 4) | FFmpeg v360 $(field "$work/v360.txt" "$c" 3) | $(field "$work/v360.txt" "$c" 5)x |"
    else
      echo "| vircam crop, $c: frames/s | | FFmpeg v360: n/a (no ffmpeg on this machine) | |"
    fi
  done
  echo "| render ${render_frames} x equirect ${render_width}x$((render_width / 2)), atrium: frames/s | $render_gpu | vircam's CPU reference (--cpu, 1 thread) $render_cpu | $(ratio "$render_gpu" "$render_cpu") |"
} >"$work/table.md"

step "table: $device_name"
cat "$work/table.md"
[[ -z "$out" ]] || { { echo "Device: $device_name"; echo; cat "$work/table.md"; } >"$out.tmp" && mv "$out.tmp" "$out"; }
