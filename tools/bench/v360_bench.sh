#!/usr/bin/env bash
# vircam crop vs FFmpeg's v360 filter on the same job, in one run: N 360° JPEG frames in, per frame
# one 85° pinhole crop (360Loc's pinhole preset, 1920x1200) and one 195° equidistant fisheye
# (1024x1024) out as JPEG, bilinear, the same rotations. FFmpeg runs as a user would run it on a
# folder: one process, the frames as an image sequence, both crops from one decode (split), 2
# threads for the codecs and 2 for the filter. vircam runs `vircam crop` on the same frames laid
# out as a 360Loc scene. The two outputs are compared (PSNR, must be >= 30 dB: the same views), and
# the wall times alternate over --reps runs (best of each); case (a) runs vircam with and without
# remap plans (--plan-cache 0). docs/performance.md has the results.
#
#   tools/bench/v360_bench.sh [--frames 8] [--width 4096] [--reps 3] [--quick] [--vircam PATH] [--keep DIR]
#
# Needs Debian's ffmpeg (`sudo apt-get install --no-install-recommends ffmpeg`; not a test
# dependency): exits 77 (ctest's skip) without it.
set -euo pipefail

frames=8 width=4096 reps=3 vircam="" keep=""
while [[ $# -gt 0 ]]; do
  case "$1" in
    --frames) frames="$2"; shift 2 ;;
    --width) width="$2"; shift 2 ;;
    --reps) reps="$2"; shift 2 ;;
    --quick) frames=2 width=512 reps=1; shift ;;
    --vircam) vircam="$2"; shift 2 ;;
    --keep) keep="$2"; shift 2 ;;
    *) echo "v360_bench: unknown option $1" >&2; exit 2 ;;
  esac
done
here="$(cd "$(dirname "$0")/../.." && pwd)"
[[ -n "$vircam" ]] || vircam="$here/build/tools/vircam"
[[ -x "$vircam" ]] || { echo "v360_bench: no vircam binary at $vircam (build first, or --vircam PATH)" >&2; exit 2; }
command -v ffmpeg >/dev/null || { echo "v360_bench: ffmpeg not installed (apt-get install --no-install-recommends ffmpeg); skipped" >&2; exit 77; }

work="${keep:-$(mktemp -d /tmp/v360_bench.XXXXXX)}"
[[ -n "$keep" ]] || trap 'rm -rf "$work"' EXIT
mkdir -p "$work"
# A kept folder from an earlier run: start from nothing (other --frames / --width would mix in).
rm -rf "$work/synth" "$work/template" "$work/fixed" "$work/turning" "$work/ff_fixed" "$work/ff_turning"

# The job, scaled with --width (the presets are for 4096-wide panoramas).
scale=$(awk -v w="$width" 'BEGIN { print w / 4096 }')
pw=$(awk -v s="$scale" 'BEGIN { printf "%d", 1920 * s + 0.5 }'); ph=$(awk -v s="$scale" 'BEGIN { printf "%d", 1200 * s + 0.5 }')
pf=$(awk -v s="$scale" 'BEGIN { printf "%.6f", 1047.7 * s }')
fw=$(awk -v s="$scale" 'BEGIN { printf "%d", 1024 * s + 0.5 }')
ff=$(awk -v w="$fw" 'BEGIN { printf "%.6f", (w / 2) / (97.5 * atan2(0, -1) / 180) }')  # r = f theta, 97.5 deg at the edge
hfov=$(awk -v w="$pw" -v f="$pf" 'BEGIN { printf "%.6f", 2 * atan2(w / 2, f) * 180 / atan2(0, -1) }')
vfov=$(awk -v h="$ph" -v f="$pf" 'BEGIN { printf "%.6f", 2 * atan2(h / 2, f) * 180 / atan2(0, -1) }')
p_rot="30,10,0" f_rot="-60,-20,10"  # yaw,pitch,roll (docs/conventions.md; v360 uses the same)

# 1. The frames: a synthetic atrium's references (vircam synth: shaded, textured, JPEG q95).
echo "uptime: $(uptime)"
"$vircam" synth --out "$work/synth" --frames "$frames" --width "$width" --queries 1 --cameras '' >/dev/null
src="$work/synth/mapping/daytime_360_0/image"

# 2. The same frames as a 360Loc scene for vircam crop: identity frame poses, one crop pose per frame
#    and camera (world_from_crop = the rotation).
scene="$work/template"
mkdir -p "$scene/camera_config" "$scene/query_360/daytime_360_1"
cat > "$scene/camera_config/pinhole.yaml" <<EOF
model: pinhole
imgw: $pw
imgh: $ph
fx: $pf
fy: $pf
cx: $(awk -v w="$pw" 'BEGIN { print w / 2 }')
cy: $(awk -v h="$ph" 'BEGIN { print h / 2 }')
EOF
cat > "$scene/camera_config/equidistant.yaml" <<EOF
model: kannala_brandt
imgw: $fw
imgh: $fw
fx: $ff
fy: $ff
cx: $(awk -v w="$fw" 'BEGIN { print w / 2 }')
cy: $(awk -v w="$fw" 'BEGIN { print w / 2 }')
k1: 0
k2: 0
k3: 0
k4: 0
EOF
yaw_of() {  # yaw_of YAW STEP INDEX: the yaw of frame INDEX (0-based), in [-180, 180)
  awk -v y="$1" -v d="$2" -v i="$3" 'BEGIN { v = y + d * i; v = v - 360 * int((v + 180) / 360); if (v < -180) v += 360; print v }'
}
poses() {  # poses ROT SUFFIX STEP: camera_pose.json, frame i at ROT with yaw + i * STEP
  awk -v rot="$1" -v suffix="$2" -v step="${3:-0}" -v list="$(cd "$src" && ls *.jpg | tr '\n' ' ')" '
  function rotation(yaw_deg,   y, p, r, cy, sy, cp, sp, cr, sr, i, j, k) {
    y = yaw_deg * pi / 180; p = a[2] * pi / 180; r = a[3] * pi / 180
    # Ry(yaw) Rx(pitch) Rz(roll), right-handed about y (down), x (right), z (forward)
    cy = cos(y); sy = sin(y); cp = cos(p); sp = sin(p); cr = cos(r); sr = sin(r)
    Y[1,1]=cy; Y[1,2]=0; Y[1,3]=sy; Y[2,1]=0; Y[2,2]=1; Y[2,3]=0; Y[3,1]=-sy; Y[3,2]=0; Y[3,3]=cy
    X[1,1]=1; X[1,2]=0; X[1,3]=0; X[2,1]=0; X[2,2]=cp; X[2,3]=-sp; X[3,1]=0; X[3,2]=sp; X[3,3]=cp
    Z[1,1]=cr; Z[1,2]=-sr; Z[1,3]=0; Z[2,1]=sr; Z[2,2]=cr; Z[2,3]=0; Z[3,1]=0; Z[3,2]=0; Z[3,3]=1
    for (i = 1; i <= 3; i++) for (j = 1; j <= 3; j++) { T[i,j] = 0; for (k = 1; k <= 3; k++) T[i,j] += Y[i,k] * X[k,j] }
    for (i = 1; i <= 3; i++) for (j = 1; j <= 3; j++) { R[i,j] = 0; for (k = 1; k <= 3; k++) R[i,j] += T[i,k] * Z[k,j] }
  }
  BEGIN {
    pi = atan2(0, -1); split(rot, a, ",")
    n = split(list, names, " "); printf "{\n"
    for (f = 1; f <= n; f++) {
      v = a[1] + step * (f - 1); v = v - 360 * int((v + 180) / 360); if (v < -180) v += 360
      rotation(v)
      stem = names[f]; sub(/\.jpg$/, "", stem); name = suffix == "" ? names[f] : stem "_" suffix ".jpg"
      printf "  \"%s\": [", name
      for (i = 1; i <= 3; i++) {
        printf "[%.17g, %.17g, %.17g, 0], ", suffix == "" ? (i == 1) : R[i,1], suffix == "" ? (i == 2) : R[i,2], suffix == "" ? (i == 3) : R[i,3]
      }
      printf "[0, 0, 0, 1]]%s\n", f < n ? "," : ""
    }
    printf "}\n" }'
}
poses 0,0,0 "" > "$scene/query_360/daytime_360_1/camera_pose.json"
# Two scenes: (a) every frame at the same two rotations; (b) each frame at its own (yaw + 41 deg
# per frame), as 360Loc's crops are. Same frames (hard links).
fixed="$work/fixed" turning="$work/turning"
for d in "$fixed" "$turning"; do
  mkdir -p "$d" && cp -r "$scene/camera_config" "$d/" && mkdir -p "$d/query_360/daytime_360_1/image"
  ln "$src"/*.jpg "$d/query_360/daytime_360_1/image/"
  cp "$scene/query_360/daytime_360_1/camera_pose.json" "$d/query_360/daytime_360_1/"
  mkdir -p "$d/query_pinhole/daytime_pinhole_1" "$d/query_equidistant/daytime_equidistant_1"
done
step=41
poses "$p_rot" 0 0 > "$fixed/query_pinhole/daytime_pinhole_1/camera_pose.json"
poses "$f_rot" 0 0 > "$fixed/query_equidistant/daytime_equidistant_1/camera_pose.json"
poses "$p_rot" 0 $step > "$turning/query_pinhole/daytime_pinhole_1/camera_pose.json"
poses "$f_rot" 0 $step > "$turning/query_equidistant/daytime_equidistant_1/camera_pose.json"

IFS=, read -r py pp pr <<< "$p_rot"
IFS=, read -r fy fp fr <<< "$f_rot"
filter() {  # filter PINHOLE_YAW FISHEYE_YAW: one decode, both crops
  echo "[0:v]split=2[a][b];[a]v360=input=e:output=flat:h_fov=$hfov:v_fov=$vfov:w=$pw:h=$ph:yaw=$1:pitch=$pp:roll=$pr:interp=line[p];[b]v360=input=e:output=fisheye:h_fov=195:v_fov=195:w=$fw:h=$fw:yaw=$2:pitch=$fp:roll=$fr:interp=line[f]"
}
ffmpeg_fixed() {  # one process over the image sequence
  rm -rf "$work/ff_fixed" && mkdir -p "$work/ff_fixed"
  ffmpeg -hide_banner -loglevel error -y -threads 2 -filter_threads 2 -start_number 0 -i "$src/%05d.jpg" \
    -filter_complex "$(filter "$py" "$fy")" -map "[p]" -q:v 2 -start_number 0 "$work/ff_fixed/p_%05d.jpg" \
    -map "[f]" -q:v 2 -start_number 0 "$work/ff_fixed/f_%05d.jpg"
}
ffmpeg_turning() {  # one process per frame, each with its rotations
  rm -rf "$work/ff_turning" && mkdir -p "$work/ff_turning"
  for ((i = 0; i < frames; i++)); do
    local n; n=$(printf "%05d" "$i")
    ffmpeg -hide_banner -loglevel error -y -threads 2 -filter_threads 2 -i "$src/$n.jpg" \
      -filter_complex "$(filter "$(yaw_of "$py" $step "$i")" "$(yaw_of "$fy" $step "$i")")" \
      -map "[p]" -q:v 2 "$work/ff_turning/p_$n.jpg" -map "[f]" -q:v 2 "$work/ff_turning/f_$n.jpg"
  done
}
vircam_crop() { "$vircam" crop "$@" --cameras pinhole,equidistant --interp bilinear --quality 95 --force >/dev/null 2>&1; }
now() { date +%s.%N; }
elapsed() { awk -v x="$1" -v y="$2" 'BEGIN { print y - x }'; }
min() { awk -v a="$1" -v b="$2" 'BEGIN { print (b < a) ? b : a }'; }
# (a) also without remap plans (--plan-cache 0: the camera math of every view on every frame).
ff_a=1e9 vc_a=1e9 vc_a0=1e9 ff_b=1e9 vc_b=1e9
for ((r = 0; r < reps; r++)); do
  t0=$(now); ffmpeg_fixed; t1=$(now); vircam_crop "$fixed"; t2=$(now)
  ffmpeg_turning; t3=$(now); vircam_crop "$turning"; t4=$(now)
  vircam_crop "$fixed" --plan-cache 0; t5=$(now)
  ff_a=$(min "$ff_a" "$(elapsed "$t0" "$t1")"); vc_a=$(min "$vc_a" "$(elapsed "$t1" "$t2")")
  ff_b=$(min "$ff_b" "$(elapsed "$t2" "$t3")"); vc_b=$(min "$vc_b" "$(elapsed "$t3" "$t4")")
  vc_a0=$(min "$vc_a0" "$(elapsed "$t4" "$t5")")
done

# The same views? PSNR of vircam's crops against FFmpeg's (first and last frame, both cameras).
psnr() { ffmpeg -hide_banner -i "$1" -i "$2" -lavfi psnr -f null - 2>&1 | sed -n 's/.*average:\([0-9.inf]*\).*/\1/p' | tail -1; }
worst=1e9 report=""
last=$(printf "%05d" $((frames - 1)))
for m in fixed turning; do
  d="$work/$m"
  for n in 00000 "$last"; do
    a=$(psnr "$d/query_pinhole/daytime_pinhole_1/image/${n}_0.jpg" "$work/ff_$m/p_$n.jpg")
    b=$(psnr "$d/query_equidistant/daytime_equidistant_1/image/${n}_0.jpg" "$work/ff_$m/f_$n.jpg")
    report+=" $m/$n: $a / $b;"
    worst=$(min "$worst" "$(min "$a" "$b")")
  done
done

echo "frames:  $frames x ${width}x$((width / 2)) JPEG q95 (vircam synth atrium) -> per frame pinhole ${pw}x$ph (85 deg) + equidistant fisheye ${fw}x$fw (195 deg), JPEG, bilinear"
echo "ffmpeg:  $(ffmpeg -hide_banner -version | head -1 | cut -d' ' -f1-3); split + 2 x v360, -threads 2 -filter_threads 2, mjpeg -q:v 2"
echo "         (a) the same rotations for every frame: one process over the image sequence"
echo "         (b) each frame its own rotations (yaw + $step deg per frame): one process per frame"
echo "vircam:  vircam crop (decode / remap / encode pipeline) on $("$vircam" devices 2>/dev/null | awk -F "  +" '$1 == "0" { print $2 }')"
echo "best of $reps, alternating"
awk -v n="$frames" -v a="$ff_a" -v b="$vc_a" -v c="$ff_b" -v d="$vc_b" -v e="$vc_a0" 'BEGIN {
  printf "                                ffmpeg v360 s  vircam s   ffmpeg f/s  vircam f/s  vircam / ffmpeg\n"
  printf "(a) same rotations, all frames  %13.3f  %8.3f  %11.2f  %10.2f  %14.2fx   (remap plans)\n", a, b, n / a, n / b, a / b
  printf "(a) same, --plan-cache 0        %13.3f  %8.3f  %11.2f  %10.2f  %14.2fx   (no plans)\n", a, e, n / a, n / e, a / e
  printf "(b) rotations per frame         %13.3f  %8.3f  %11.2f  %10.2f  %14.2fx\n", c, d, n / c, n / d, c / d }'
echo "same views: PSNR (dB) vircam vs ffmpeg, pinhole / fisheye:$report worst $worst (must be >= 30)"
echo "uptime: $(uptime)"
awk -v w="$worst" 'BEGIN { exit !(w >= 30) }' || { echo "v360_bench: the outputs differ: not the same job" >&2; exit 1; }
