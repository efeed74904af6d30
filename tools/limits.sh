#!/usr/bin/env bash
# One-off runs of the CLI at its size limits (docs/reliability.md, "Limits"); not part of the test
# suite. Each run's wall time and peak RSS come from /usr/bin/time -v; the outputs are compared
# with an independent reference (oiiotool's resize of the same panorama) so that a silent clip
# would show.
#
#   tools/limits.sh [WORK_DIR] [pano|remap16k|mesh|poses]...   (default: pano mesh poses, in ./build-limits)
#
#   pano   a 16384 x 8192 RGB8 JPEG panorama (oiiotool's four-corner gradient) through
#          `vircam remap --to equirect:1024x512` and `vircam crop` (four pinhole crops, one toward
#          each edge); the same from oiiotool's 4096 x 2048 resize of it; oiiotool --diff compares
#          (the remap with oiiotool's 1024 x 512 resize of that 4k)
#   remap16k  the same panorama through `vircam remap` only, against oiiotool's 1024 x 512 gradient
#   mesh   a 20 M-triangle heightfield (binary PLY, numpy) through `vircam depth` (one pose); its
#          ranges at 4000 pixels against the analytic surface
#   poses  a 100 000-entry pose file through `vircam depth --shard 0/100000` (all read and
#          planned, one rendered)
#
# Needs the built vircam (VIRCAM, default build/tools/vircam), oiiotool, /usr/bin/python3 with
# numpy, and about 3 GB of disk and 8 GB of memory for the mesh. Runs under `nice -n 10`.
set -euo pipefail
cd "$(dirname "$0")/.."
VIRCAM=$(realpath "${VIRCAM:-build/tools/vircam}")
WORK=${1:-build-limits}
shift || true
WHAT=("$@")
((${#WHAT[@]})) || WHAT=(pano mesh poses)
mkdir -p "$WORK"
WORK=$(realpath "$WORK")

# timed NAME CMD...: runs CMD, prints "NAME: exit E, W s wall, R MiB peak RSS" and its output's tail.
timed() {
  local name=$1
  shift
  local rc=0
  nice -n 10 /usr/bin/time -v -o "$WORK/$name.time" "$@" >"$WORK/$name.log" 2>&1 || rc=$?
  local wall rss
  wall=$(awk -F': ' '/Elapsed \(wall clock\)/ {print $2}' "$WORK/$name.time")
  rss=$(awk -F': ' '/Maximum resident set size/ {printf "%.0f", $2 / 1024}' "$WORK/$name.time")
  echo "$name: exit $rc, $wall wall (h:mm:ss), $rss MiB peak RSS"
  tail -n 3 "$WORK/$name.log" | sed 's/^/    /'
}

# The crop scene: one frame (IMAGE) and four pinhole crops of 96 x 72 (60 px focal).
crop_scene() {
  local dir=$1 image=$2
  rm -rf "$dir"
  mkdir -p "$dir/query_360/daytime_360_1/image" "$dir/query_pinhole/daytime_pinhole_1" "$dir/camera_config"
  ln "$image" "$dir/query_360/daytime_360_1/image/00000.jpg"
  printf 'imgw: 96\nimgh: 72\nfx: 60\nfy: 60\ncx: 48\ncy: 36\n' >"$dir/camera_config/pinhole.yaml"
  /usr/bin/python3 - "$dir" <<'EOF'
import json, math, sys
def m(yaw, pitch):  # world_from_cam: a y-down, z-forward camera turned by yaw about -y, then pitch
    cy, sy, cp, sp = math.cos(math.radians(yaw)), math.sin(math.radians(yaw)), math.cos(math.radians(pitch)), math.sin(math.radians(pitch))
    ry = [[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]]
    rx = [[1, 0, 0], [0, cp, sp], [0, -sp, cp]]
    r = [[sum(ry[i][k] * rx[k][j] for k in range(3)) for j in range(3)] for i in range(3)]
    return [r[0] + [0], r[1] + [0], r[2] + [0], [0, 0, 0, 1]]
d = sys.argv[1]
json.dump({"00000.jpg": m(0, 0)}, open(d + "/query_360/daytime_360_1/camera_pose.json", "w"))
crops = {"00000_%d.jpg" % i: m(y, p) for i, (y, p) in enumerate([(179, 0), (-179, 0), (0, 80), (90, -80)])}
json.dump(crops, open(d + "/query_pinhole/daytime_pinhole_1/camera_pose.json", "w"))
EOF
}

for what in "${WHAT[@]}"; do
  case $what in
    pano)
      [[ -f $WORK/pano16k.jpg ]] || nice -n 10 oiiotool --pattern fill:topleft=1,0,0:topright=0,1,0:bottomleft=0,0,1:bottomright=1,1,1 \
        16384x8192 3 -d uint8 -o "$WORK/pano16k.jpg"
      [[ -f $WORK/pano4k.jpg ]] || nice -n 10 oiiotool "$WORK/pano16k.jpg" --resize 4096x2048 -o "$WORK/pano4k.jpg"
      # The reference from the 4k resize: resizing the 16k itself takes oiiotool many minutes.
      nice -n 10 oiiotool "$WORK/pano4k.jpg" --resize 1024x512 -o "$WORK/ref_1024.png"
      timed remap16k "$VIRCAM" remap "$WORK/pano16k.jpg" --to equirect:1024x512 --out "$WORK/remap16k_1024.png"
      echo "  remap 16k -> 1024x512 vs oiiotool's resize: $(oiiotool "$WORK/remap16k_1024.png" "$WORK/ref_1024.png" --diff 2>&1 | grep -E 'Peak SNR|Max error' | tr -s ' ')"
      crop_scene "$WORK/crop16k" "$WORK/pano16k.jpg"
      crop_scene "$WORK/crop4k" "$WORK/pano4k.jpg"
      timed crop16k "$VIRCAM" crop "$WORK/crop16k" --cameras pinhole --ext png
      timed crop4k "$VIRCAM" crop "$WORK/crop4k" --cameras pinhole --ext png
      for i in 0 1 2 3; do
        echo "  crop $i, 16k vs 4k frame: $(oiiotool "$WORK/crop16k/query_pinhole/daytime_pinhole_1/image/00000_$i.png" \
          "$WORK/crop4k/query_pinhole/daytime_pinhole_1/image/00000_$i.png" --diff 2>&1 | grep -E 'Peak SNR|Max error' | tr -s ' ')"
      done
      ;;
    remap16k)
      # The remap alone, checked against oiiotool's own rendering of the same four-corner gradient
      # at 1024 x 512 (a box average of a bilinear gradient is its value at the box's centre), away
      # from the seam, where the aa filter wraps and the gradient does not.
      [[ -f $WORK/pano16k.jpg ]] || nice -n 10 oiiotool --pattern fill:topleft=1,0,0:topright=0,1,0:bottomleft=0,0,1:bottomright=1,1,1 \
        16384x8192 3 -d uint8 -o "$WORK/pano16k.jpg"
      oiiotool --pattern fill:topleft=1,0,0:topright=0,1,0:bottomleft=0,0,1:bottomright=1,1,1 1024x512 3 -d uint8 \
        -o "$WORK/pattern_1024.png"
      timed remap16k "$VIRCAM" remap "$WORK/pano16k.jpg" --to equirect:1024x512 --out "$WORK/remap16k_1024.png"
      echo "  remap 16k -> 1024x512 (aa) vs oiiotool's 1024x512 gradient, columns 8..1015: $(oiiotool "$WORK/remap16k_1024.png" \
        --crop 1008x512+8+0 "$WORK/pattern_1024.png" --crop 1008x512+8+0 --diff 2>&1 | grep -E 'Mean error|Peak SNR|Max error' | tr -s ' ' | tr '\n' ' ')"
      ;;
    mesh)
      [[ -f $WORK/mesh20m.ply ]] || nice -n 10 /usr/bin/python3 - "$WORK/mesh20m.ply" <<'EOF'
import sys
import numpy as np
n = 3164  # vertices per side: 2 (n - 1)^2 = 20 009 138 triangles
xs = np.linspace(-50, 50, n, dtype=np.float32)
X, Z = np.meshgrid(xs, xs)
Y = (-1.6 + 0.3 * np.sin(X * 0.7) * np.cos(Z * 0.5)).astype(np.float32)
V = np.stack([X.ravel(), Y.ravel(), Z.ravel()], 1)
i = np.arange(n * n, dtype=np.int32).reshape(n, n)
a, b, c, d = i[:-1, :-1].ravel(), i[:-1, 1:].ravel(), i[1:, :-1].ravel(), i[1:, 1:].ravel()
F = np.empty((2 * a.size,), dtype=[("k", "u1"), ("i", "<i4", 3)])
F["k"] = 3
F["i"][0::2] = np.stack([a, c, b], 1)
F["i"][1::2] = np.stack([b, c, d], 1)
with open(sys.argv[1], "wb") as f:
    f.write(("ply\nformat binary_little_endian 1.0\nelement vertex %d\nproperty float x\nproperty float y\nproperty float z\n"
             "element face %d\nproperty list uchar int vertex_indices\nend_header\n" % (len(V), len(F))).encode())
    f.write(V.astype("<f4").tobytes())
    f.write(F.tobytes())
EOF
      printf 'a.jpg 1 0 0 0 0 0 0\n' >"$WORK/one_pose.txt"
      timed depth20m "$VIRCAM" depth --scene "$WORK/mesh20m.ply" --camera equirect:1024x512 --poses "$WORK/one_pose.txt" \
        --format hloc --out "$WORK/depth20m" --force
      grep -E 'triangles|bvh:' "$WORK/depth20m.log" | sed 's/^/    /'
      # The ranges against the analytic surface the mesh samples (3.2 cm apart): 4000 seeded pixels,
      # each ray's first crossing found on a 1 mm grid and refined by bisection.
      oiiotool "$WORK/depth20m/a.exr" -d float -o "$WORK/depth20m.fits"
      nice -n 10 /usr/bin/python3 - "$WORK/depth20m.fits" 1024 512 <<'EOF'
import sys
import numpy as np
W, H = int(sys.argv[2]), int(sys.argv[3])
b = open(sys.argv[1], "rb").read()  # oiiotool's FITS: big-endian float32, bottom row first, at the end
d = np.frombuffer(b[len(b) - W * H * 4:], ">f4").reshape(H, W)[::-1]
rng = np.random.default_rng(0)
v, u = rng.integers(0, H, 4000), rng.integers(0, W, 4000)
lon = (u + 0.5 - W / 2) * 2 * np.pi / W
lat = (H / 2 - (v + 0.5)) * np.pi / H
ray = np.stack([np.cos(lat) * np.sin(lon), -np.sin(lat), np.cos(lat) * np.cos(lon)], 1)  # docs/conventions.md
surface = lambda x, z: -1.6 + 0.3 * np.sin(x * 0.7) * np.cos(z * 0.5)
t = np.linspace(1e-3, 200, 200001)
exact = np.zeros(len(u))
for k in range(len(u)):
    x, y, z = ray[k, 0] * t, ray[k, 1] * t, ray[k, 2] * t
    g = y - surface(x, z)
    s = np.nonzero((g[:-1] > 0) & (g[1:] <= 0) & (np.abs(x[1:]) <= 50) & (np.abs(z[1:]) <= 50))[0]
    if len(s) == 0:
        continue
    a, c = t[s[0]], t[s[0] + 1]
    for _ in range(40):
        m = 0.5 * (a + c)
        a, c = (m, c) if ray[k, 1] * m - surface(ray[k, 0] * m, ray[k, 2] * m) > 0 else (a, m)
    exact[k] = 0.5 * (a + c)
got = d[v, u]
both = (exact > 0) & (got > 0)
err = np.abs(got[both] - exact[both])
print("    vs the analytic surface, %d pixels: %d hit in both, %d only exact, %d only vircam; |range error| median %.1e m, "
      "p99 %.1e m, max %.1e m" % (len(u), both.sum(), ((exact > 0) & ~(got > 0)).sum(), (~(exact > 0) & (got > 0)).sum(),
                                  np.median(err), np.percentile(err, 99), err.max()))
EOF
      ;;
    poses)
      /usr/bin/python3 -c "
import sys
with open(sys.argv[1], 'w') as f:
    for i in range(100000): f.write('%06d.jpg 1 0 0 0 %.3f 0 0\n' % (i, (i % 100) * 0.01))" "$WORK/poses100k.txt"
      printf 'v -1 -1 3\nv 1 -1 3\nv 0 1 3\nf 1 2 3\n' >"$WORK/tri.obj"
      timed poses100k "$VIRCAM" depth --scene "$WORK/tri.obj" --camera equirect:64x32 --poses "$WORK/poses100k.txt" --format hloc \
        --out "$WORK/depth100k" --shard 0/100000 --force
      ;;
    *) echo "unknown: $what (pano, remap16k, mesh, poses)" >&2; exit 2 ;;
  esac
done
