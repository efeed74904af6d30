#!/usr/bin/env bash
# A 360Loc scene through vircam on a Slurm cluster, as job arrays over `--shard I/N`
# (docs/localization.md, "Across machines"):
#
#   tools/slurm/vircam_array.sh submit SCENE MESH OUT [TASKS]   submit the three jobs below
#   tools/slurm/vircam_array.sh local  SCENE MESH OUT           the same commands on this machine
#
#   1. prepare   array of TASKS: vircam crop, vc2 and depth (every mapping sequence), each with
#                --shard $SLURM_ARRAY_TASK_ID/$SLURM_ARRAY_TASK_COUNT
#   2. localize  array of TASKS, after every prepare task succeeded: vircam localize --shard ...
#   3. merge     one job, after every localize task succeeded: vircam localize --merge (writes the
#                sequences and OUT/results.txt, hloc's single results file), then vircam eval
#
# SCENE is the 360Loc folder (mapping/, query_360/, query_<camera>/ with their camera_pose.json,
# camera_config/); crops and depth maps are written into it, as 360Loc's own tools do. MESH is the
# scene's mesh in the poses' frame (for the references' depth). OUT gets vc2/ (the references'
# virtual views, for hloc's global extractor), results/, results.txt, report/ and the jobs' logs
# (slurm/). SCENE and OUT must be on a file system every node sees. Each vircam command resumes, so
# a task that failed or was preempted is rerun as it is (`scontrol requeue`, or submit again).
#
# Settings (environment; the jobs get them through sbatch's default --export=ALL):
#   VIRCAM                the vircam binary (default: vircam on PATH)
#   VIRCAM_SBATCH_ARGS    for every sbatch, e.g. "--partition=gpu --gres=gpu:1 --time=2:00:00"
#   VIRCAM_CROP_ARGS      e.g. "--cameras pinhole,fisheye2"
#   VIRCAM_VC2_ARGS       e.g. "--face-size 512 --cameras fisheye2"
#   VIRCAM_DEPTH_ARGS     default "--camera equirect" (2048x1024; the references' size)
#   VIRCAM_LOCALIZE_ARGS  e.g. "--pairs pairs.txt --threads 8" (default: built-in retrieval)
#   VIRCAM_EVAL_ARGS      e.g. "--pairs pairs.txt"
#   VIRCAM_STAGES         the stages of prepare, default "crop vc2 depth"
# `submit` prints the three job ids, the merge job's last: `scontrol show job ID` follows it.
set -euo pipefail

VIRCAM=${VIRCAM:-vircam}
VIRCAM_DEPTH_ARGS=${VIRCAM_DEPTH_ARGS:---camera equirect}
VIRCAM_STAGES=${VIRCAM_STAGES:-crop vc2 depth}

usage() {
  sed -n '2,8p' "$0" >&2
  exit 2
}

# prepare SHARD: crop, vc2 and depth of this shard.
prepare() {
  local shard=$1 seq
  for stage in $VIRCAM_STAGES; do
    case $stage in
      crop) "$VIRCAM" crop "$SCENE" --shard "$shard" ${VIRCAM_CROP_ARGS:-} ;;
      vc2) "$VIRCAM" vc2 "$SCENE" --out "$OUT/vc2" --shard "$shard" ${VIRCAM_VC2_ARGS:-} ;;
      depth)
        for seq in "$SCENE"/mapping/*/; do
          seq=${seq%/}
          [ -f "$seq/camera_pose.json" ] || continue
          "$VIRCAM" depth --scene "$MESH" --poses "$seq/camera_pose.json" --out "$seq/depth" --shard "$shard" $VIRCAM_DEPTH_ARGS
        done ;;
      *) echo "vircam_array.sh: unknown stage $stage in VIRCAM_STAGES" >&2; exit 2 ;;
    esac
  done
}

localize() { "$VIRCAM" localize "$SCENE" --out "$OUT/results" --shard "$1" ${VIRCAM_LOCALIZE_ARGS:-}; }

merge() {
  "$VIRCAM" localize "$SCENE" --out "$OUT/results" --merge --hloc-results "$OUT/results.txt" ${VIRCAM_LOCALIZE_ARGS:-}
  "$VIRCAM" eval "$SCENE" --results "$OUT/results" --out "$OUT/report" ${VIRCAM_EVAL_ARGS:-}
}

array_shard() {
  echo "vircam_array.sh: $1 shard $SLURM_ARRAY_TASK_ID/$SLURM_ARRAY_TASK_COUNT" >&2
  echo "$SLURM_ARRAY_TASK_ID/$SLURM_ARRAY_TASK_COUNT"
}

mode=${1:-}
case $mode in
  submit | local)
    [ $# -ge 4 ] || usage
    SCENE=$(realpath "$2") MESH=$(realpath "$3") OUT=$(realpath -m "$4")
    export SCENE MESH OUT VIRCAM
    mkdir -p "$OUT/slurm"
    if [ "$mode" = local ]; then
      prepare 0/1
      localize 0/1
      merge
      exit 0
    fi
    tasks=${5:-4}
    script=$(realpath "$0")
    common=(--parsable --chdir "$OUT" ${VIRCAM_SBATCH_ARGS:-})
    prep=$(sbatch "${common[@]}" --job-name vircam-prepare --array "0-$((tasks - 1))" \
      --output "$OUT/slurm/prepare_%a.out" "$script" job prepare)
    loc=$(sbatch "${common[@]}" --job-name vircam-localize --array "0-$((tasks - 1))" --dependency "afterok:${prep%%;*}" \
      --output "$OUT/slurm/localize_%a.out" "$script" job localize)
    mrg=$(sbatch "${common[@]}" --job-name vircam-merge --dependency "afterok:${loc%%;*}" \
      --output "$OUT/slurm/merge.out" "$script" job merge)
    echo "${prep%%;*} ${loc%%;*} ${mrg%%;*}"
    ;;
  job)
    # Inside a Slurm job (sbatch runs a copy of this script; SCENE, MESH, OUT come from submit).
    case ${2:-} in
      prepare) prepare "$(array_shard prepare)" ;;
      localize) localize "$(array_shard localize)" ;;
      merge) merge ;;
      *) usage ;;
    esac
    ;;
  *) usage ;;
esac
