#!/usr/bin/env bash
# The error budget of a benchmark's ground truth (docs/ground_truth.md): a synthetic scene with a
# lidar rig -> registration (ICP) -> TSDF mesh -> reference depth from the mesh -> localization
# and evaluation with (a) the exact ground truth and depth and (b) the reconstructed ones -> the
# table. Every stage is a vircam command; tools/groundtruth/budget.py does the pose arithmetic.
#
#   tools/groundtruth/budget.sh [WORK]        (default /tmp/vircam_budget; VIRCAM=path/to/vircam)
#
# Sizes (environment): SCENE (atrium), FRAMES (16), WIDTH (512), QUERIES (4 per sequence),
# SPEED (the rig's walking speed, 6 m/s: a scan every 0.6 m), VOXEL (TSDF, 0.05 m), REG_VOXEL
# (registration, 0.2 m), SEED (0),
# EXTRINSIC_DEG (0.5), EXTRINSIC_M (0.02). The defaults took 342 s on 2 cores at load average 7
# (FRAMES=48 QUERIES=12: 301 s; docs/ground_truth.md).
set -euo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
VIRCAM=${VIRCAM:-$ROOT/build/tools/vircam}
W=${1:-/tmp/vircam_budget}
SCENE=${SCENE:-atrium} FRAMES=${FRAMES:-16} WIDTH=${WIDTH:-512} QUERIES=${QUERIES:-4}
SPEED=${SPEED:-6} VOXEL=${VOXEL:-0.05} REG_VOXEL=${REG_VOXEL:-0.2} SEED=${SEED:-0}
EXTRINSIC_DEG=${EXTRINSIC_DEG:-0.5} EXTRINSIC_M=${EXTRINSIC_M:-0.02}
PY=/usr/bin/python3
D=$W/data REC=$W/rec
mkdir -p "$W"
stage() { printf '\n== %s (%s)\n' "$1" "$(date -u +%T)" >&2; }
start=$(date +%s)

stage "synth: images, exact depth and the lidar rig's scans"
"$VIRCAM" synth --scene "$SCENE" --out "$D" --frames "$FRAMES" --width "$WIDTH" --queries "$QUERIES" \
  --cameras pinhole --lidar vlp16 --lidar-speed "$SPEED" --seed "$SEED" --gltf
REF=$(cd "$D/mapping" && ls | head -1)
EQ=equirect:${WIDTH}x$((WIDTH / 2))

stage "register: scan-to-map ICP from a drifting odometry guess"
"$VIRCAM" register --scans "$D/lidar" --out "$W/reg" --seed "$SEED" --voxel "$REG_VOXEL"

stage "register: the queries' scans (the rig standing at each query) aligned to the map"
$PY "$ROOT/tools/groundtruth/budget.py" query-trajectories "$D" "$W/qtraj"
for t in "$W"/qtraj/*.txt; do
  seq=$(basename "$t" .txt)
  "$VIRCAM" lidar --scene "$D/scene/$SCENE.gltf" --trajectory "$t" --format hloc --trajectory-frame lidar \
    --deskew --seed "$SEED" --out "$W/qlidar/$seq" >/dev/null
  "$VIRCAM" register --scans "$W/qlidar/$seq/lidar" --map "$W/reg" --out "$W/qreg/$seq" --seed "$SEED" --voxel "$REG_VOXEL"
done

stage "fuse: TSDF mesh of the registered mapping scans"
"$VIRCAM" fuse --scans "$D/lidar" --poses "$W/reg/poses.txt" --out "$W/mesh.ply" --voxel "$VOXEL"

stage "the reconstructed ground truth: poses from registration and a perturbed extrinsic"
$PY "$ROOT/tools/groundtruth/budget.py" reconstruct "$D" "$W" "$REC" --rotation-deg "$EXTRINSIC_DEG" \
  --translation-m "$EXTRINSIC_M" --seed "$SEED"

stage "depth: exact (the scene) and reconstructed (the fused mesh) for every reference"
"$VIRCAM" depth --scene "$D/scene/$SCENE.gltf" --camera "$EQ" --poses "$D/mapping/$REF/camera_pose.json" \
  --out "$W/depth_exact" >/dev/null
"$VIRCAM" depth --scene "$W/mesh.ply" --camera "$EQ" --poses "$D/mapping/$REF/camera_pose.json" \
  --out "$W/depth_mesh" >/dev/null
"$VIRCAM" depth --scene "$W/mesh.ply" --camera "$EQ" --poses "$REC/mapping/$REF/camera_pose.json" \
  --out "$REC/mapping/$REF/depth" >/dev/null
"$VIRCAM" depth-error --exact "$W/depth_exact" --test "$W/depth_mesh" --images "$D/mapping/$REF/image" \
  --maps "$W/error_maps_mesh" --json "$W/depth_error_mesh.json"
"$VIRCAM" depth-error --exact "$W/depth_exact" --test "$REC/mapping/$REF/depth" --images "$D/mapping/$REF/image" \
  --maps "$W/error_maps_rec" --json "$W/depth_error_rec.json"

stage "localize and eval: (a) exact, (b) reconstructed"
"$VIRCAM" localize "$D" --out "$W/loc_exact" --seed "$SEED" >/dev/null
"$VIRCAM" localize "$REC" --out "$W/loc_rec" --seed "$SEED" >/dev/null
"$VIRCAM" eval "$D" --results "$W/loc_exact" --out "$W/eval_exact" >/dev/null
"$VIRCAM" eval "$D" --results "$W/loc_rec" --out "$W/eval_rec_vs_exact" >/dev/null
"$VIRCAM" eval "$REC" --results "$W/loc_rec" --out "$W/eval_rec_vs_rec" >/dev/null

stage "the error budget"
$PY "$ROOT/tools/groundtruth/budget.py" table "$D" "$W" "$REC" | tee "$W/budget.md"
echo "budget.sh: $(($(date +%s) - start)) s; the table is $W/budget.md, the error maps $W/error_maps_*/" >&2
