#!/usr/bin/env bash
# A harder retrieval benchmark (issue 17, "Retrieval that is actually tested";
# docs/localization.md): plain, VC1 and VC2 with the built-in VLAD and with imported global
# descriptors (tools/bench/global_descriptors.py, written in hloc's layout), on `vircam synth
# --scene concourse` (ten identical bays: a repetitive layout) with many references, pinhole and
# fisheye queries by day and by night, for several seeds; then tools/bench/retrieval_table.py
# applies the decision rule written there and prints the table.
# Usage: tools/bench/retrieval_bench.sh BUILD_DIR OUT [SEED...]   (default seeds 0 1 2)
#   env: FRAMES (40), WIDTH (512), QUERIES (8 per sequence), CROPS (2 per 360° query and camera)
# Needs /usr/bin/python3 with numpy and h5py, and the Python module (BUILD_DIR/tools/python).
set -euo pipefail
src=$(cd "$(dirname "$0")/../.." && pwd)
build=$(cd "${1:?usage: retrieval_bench.sh BUILD_DIR OUT [SEED...]}" && pwd)
out=${2:?usage: retrieval_bench.sh BUILD_DIR OUT [SEED...]}
shift 2
seeds=("$@")
((${#seeds[@]})) || seeds=(0 1 2)
frames=${FRAMES:-40} width=${WIDTH:-512} queries=${QUERIES:-8} crops=${CROPS:-2}
cams=pinhole,fisheye1,fisheye2,fisheye3
vircam="$build/tools/vircam"
py() { PYTHONPATH="$build/tools/python" /usr/bin/python3 "$src/tools/bench/global_descriptors.py" "$@"; }
mkdir -p "$out"
for seed in "${seeds[@]}"; do
  d="$out/seed$seed"
  ds="$d/concourse"
  mkdir -p "$d"
  "$vircam" synth --scene concourse --seed "$seed" --frames "$frames" --width "$width" --queries "$queries" \
    --crops "$crops" --out "$ds" > "$d/synth.log"
  # The built-in VLAD, three modes (VC2's cube faces a quarter of the sphere width, as vircam vc2's below).
  for mode in plain vc1 vc2; do
    "$vircam" retrieve "$ds" --mode "$mode" --cameras "$cams" --top-k 10 --width "$width" \
      --sphere-width "$width" --out "$d/pairs-vlad-$mode.txt" > "$d/retrieve-vlad-$mode.log"
  done
  # Imported: the images hloc would run on (the scene root, vircam vc1's and vc2's folders), described.
  "$vircam" vc1 "$ds" --out "$d/vc1" --to "equirect:${width}x$((width / 2))" --cameras "$cams" > "$d/vc1.log"
  "$vircam" vc2 "$ds" --out "$d/vc2" --cameras "$cams" --face-size $((width / 4)) --yaws 4 > "$d/vc2.log"
  (cd "$ds" && find mapping -path '*/image/*.jpg' | sort) > "$d/refs.txt"
  (cd "$ds" && find query_pinhole query_fisheye1 query_fisheye2 query_fisheye3 -path '*/image/*.jpg' | sort) > "$d/queries.txt"
  (cd "$d/vc1" && find . -path '*/image/*.jpg' | sed 's|^\./||' | sort) > "$d/vc1.txt"
  (cd "$d/vc2" && find mapping -name '*.jpg' | sort) > "$d/vc2.txt"
  py codebook "$d/codebook.npy" "$ds" "@$d/refs.txt" --seed "$seed"
  py describe "$d/codebook.npy" "$ds" "$d/g-refs.h5" "@$d/refs.txt"
  py describe "$d/codebook.npy" "$ds" "$d/g-queries.h5" "@$d/queries.txt"
  py describe "$d/codebook.npy" "$d/vc1" "$d/g-vc1.h5" "@$d/vc1.txt"
  py describe "$d/codebook.npy" "$d/vc2" "$d/g-vc2.h5" "@$d/vc2.txt"
  "$vircam" retrieve "$ds" --mode plain --cameras "$cams" --top-k 10 --out "$d/pairs-imported-plain.txt" \
    --global-descriptors "$d/g-refs.h5" "$d/g-queries.h5" > /dev/null
  "$vircam" retrieve "$ds" --mode vc1 --cameras "$cams" --top-k 10 --out "$d/pairs-imported-vc1.txt" \
    --global-descriptors "$d/g-refs.h5" "$d/g-vc1.h5" > /dev/null
  "$vircam" retrieve "$ds" --mode vc2 --cameras "$cams" --top-k 10 --out "$d/pairs-imported-vc2.txt" \
    --global-descriptors "$d/g-refs.h5" "$d/g-queries.h5" "$d/g-vc2.h5" --vc2-index "$d/vc2/vc2_index.json" > /dev/null
  mkdir -p "$d/none"
  for p in "$d"/pairs-*.txt; do
    name=$(basename "$p" .txt)
    "$vircam" eval "$ds" --results "$d/none" --pairs "$p" --retrieval-distance 5 --out "$d/report-${name#pairs-}" \
      --force > /dev/null 2>&1
  done
  echo "seed $seed done: $d"
done
/usr/bin/python3 "$src/tools/bench/retrieval_table.py" "$out"/seed*
