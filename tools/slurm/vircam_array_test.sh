#!/usr/bin/env bash
# ctest `slurm.vircam_array` (label slurm): tools/slurm/vircam_array.sh on a real, single-node Slurm
# that this test starts in a temp folder — munged, slurmctld and slurmd as root, loopback only, its
# own key, ports and slurm.conf (proctrack/linuxproc, task/none: no cgroups, which containers lack)
# — on a tiny synthetic hall: the array's crops, depth maps, VC2 views, localization results,
# hloc results file and eval report must be the bytes of `vircam_array.sh local` (one machine, no
# shards), with the localize logs' measured times masked. Exits 77 (ctest: skipped, with the
# reason) when Slurm cannot run here: not root, slurm-wlm / munge not installed, or the daemons do
# not come up.
#   vircam_array_test.sh VIRCAM_BINARY
set -uo pipefail
VIRCAM=$(realpath "$1")
HERE=$(dirname "$(realpath "$0")")
skip() {
  echo "SKIPPED: $*"
  exit 77
}
[ "$(id -u)" -eq 0 ] || skip "Slurm's daemons need root here (this user is $(id -un))"
for b in munged slurmctld slurmd sbatch scontrol sinfo; do
  command -v "$b" >/dev/null || [ -x "/usr/sbin/$b" ] || skip "$b not installed (Debian: apt-get install slurm-wlm munge)"
done
export PATH=$PATH:/usr/sbin

T=$(mktemp -d /tmp/vircam-slurm.XXXXXX)
pids=()
cleanup() {
  for p in "${pids[@]}"; do kill "$p" 2>/dev/null; done
  for f in "$T"/slurmd.pid "$T"/slurmctld.pid "$T"/munged.pid; do [ -f "$f" ] && kill "$(cat "$f")" 2>/dev/null; done
  sleep 0.5
  rm -rf "$T"
}
trap cleanup EXIT
fail() {
  echo "FAILED: $*"
  for f in "$T"/log/*.log "$T"/run/out/slurm/*.out; do [ -f "$f" ] && { echo "== $f"; tail -20 "$f"; }; done
  exit 1
}
mkdir -p "$T/state" "$T/spool" "$T/log"

# munge with a key of its own, on a socket in T.
head -c 1024 /dev/urandom >"$T/munge.key" && chmod 400 "$T/munge.key"
munged --force --socket="$T/munge.sock" --key-file="$T/munge.key" --pid-file="$T/munged.pid" \
  --log-file="$T/log/munged.log" --seed-file="$T/munge.seed" || skip "munged did not start: $(tail -3 "$T/log/munged.log")"

# Ports unlikely to be taken (two runs of this test at once get different ones).
port=$((20000 + ($$ % 20000) * 2))
host=$(hostname -s)
cat >"$T/slurm.conf" <<EOF
ClusterName=vircamtest
SlurmctldHost=$host(127.0.0.1)
SlurmctldPort=$port
SlurmdPort=$((port + 1))
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
AuthInfo=socket=$T/munge.sock
CredType=cred/munge
StateSaveLocation=$T/state
SlurmdSpoolDir=$T/spool
SlurmctldPidFile=$T/slurmctld.pid
SlurmdPidFile=$T/slurmd.pid
SlurmctldLogFile=$T/log/slurmctld.log
SlurmdLogFile=$T/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
SchedulerType=sched/backfill
MpiDefault=none
ReturnToService=2
NodeName=vircam0 NodeHostname=$host NodeAddr=127.0.0.1 CPUs=$(nproc) State=UNKNOWN
PartitionName=vircam Nodes=vircam0 Default=YES MaxTime=INFINITE State=UP
EOF
export SLURM_CONF=$T/slurm.conf
slurmctld -c || skip "slurmctld did not start: $(tail -3 "$T/log/slurmctld.log" 2>/dev/null)"
slurmd -N vircam0 || skip "slurmd did not start: $(tail -3 "$T/log/slurmd.log" 2>/dev/null)"
for _ in $(seq 1 40); do
  [ "$(sinfo -h -n vircam0 -o %t 2>/dev/null)" = idle ] && break
  sleep 0.5
done
[ "$(sinfo -h -n vircam0 -o %t 2>/dev/null)" = idle ] ||
  skip "the Slurm node did not come up: $(sinfo 2>&1 | tail -2); $(tail -3 "$T/log/slurmd.log" 2>/dev/null)"
echo "slurm: up ($(sinfo -h -o '%P %D %t'))"

# The scene: 4 references at 256 x 128, 2 + 2 360° queries, 4 pinhole crops, the glTF mesh; the crops
# and depth maps are removed, for the array to make them again.
"$VIRCAM" synth --scene hall --frames 4 --width 256 --cameras pinhole --gltf --out "$T/ds" >"$T/log/synth.txt" 2>&1 ||
  fail "synth: $(tail -3 "$T/log/synth.txt")"
rm -rf "$T"/ds/query_pinhole/*/image "$T"/ds/mapping/*/depth
export VIRCAM VIRCAM_DEPTH_ARGS="--camera equirect:256x128 --batch 2" VIRCAM_VC2_ARGS="--face-size 16 --faces 5"
export VIRCAM_LOCALIZE_ARGS="--reference-width 256 --retrieval-clusters 4 --threads 1" VIRCAM_CROP_ARGS="--ext png"

# One machine, no shards, in T/run (then moved to T/local, so that both runs see the same paths).
mkdir -p "$T/run" && cp -a "$T/ds" "$T/run/ds"
bash "$HERE/vircam_array.sh" local "$T/run/ds" "$T/run/ds/scene/hall.gltf" "$T/run/out" >"$T/log/local.txt" 2>&1 ||
  fail "local run: $(tail -5 "$T/log/local.txt")"
mv "$T/run" "$T/local"

# The array, 2 tasks per stage, in T/run again.
mkdir -p "$T/run" && cp -a "$T/ds" "$T/run/ds"
start=$(date +%s)
ids=$(bash "$HERE/vircam_array.sh" submit "$T/run/ds" "$T/run/ds/scene/hall.gltf" "$T/run/out" 2) || fail "submit: $ids"
merge_id=${ids##* }
echo "slurm: submitted jobs $ids"
state=
for _ in $(seq 1 240); do
  state=$(scontrol -o show job "$merge_id" 2>/dev/null | sed -n 's/.*JobState=\([A-Z_]*\).*/\1/p')
  case $state in COMPLETED | FAILED | CANCELLED | TIMEOUT | NODE_FAIL | OUT_OF_MEMORY) break ;; esac
  sleep 0.25
done
echo "slurm: merge job $merge_id $state after $(($(date +%s) - start)) s"
[ "$state" = COMPLETED ] || fail "the merge job ended $state"
for id in $ids; do
  scontrol -o show job "$id" | grep -q "ExitCode=0:0" || fail "job $id: $(scontrol -o show job "$id" | grep -o 'JobState=[A-Z]* .*ExitCode=[0-9:]*')"
done
[ "$(ls "$T"/run/out/slurm/prepare_*.out | wc -l)" -eq 2 ] || fail "not 2 prepare tasks"
for stage in prepare localize; do
  for i in 0 1; do
    grep -q "vircam_array.sh: $stage shard $i/2" "$T/run/out/slurm/${stage}_$i.out" || fail "$stage task $i did not run shard $i/2"
  done
done

# The same bytes: the scene's new crops and depth maps, and every output but the jobs' own logs.
masked() { awk '/^#/ || NF < 11 { print; next } { for (k = 6; k <= 10; ++k) $k = "<ms>"; print }' "$1"; }
compare() {
  local a=$1 b=$2 f n=0
  (cd "$a" && find . -type f ! -path '*/slurm/*' | sort) >"$T/files_a"
  (cd "$b" && find . -type f ! -path '*/slurm/*' | sort) >"$T/files_b"
  diff "$T/files_a" "$T/files_b" >/dev/null || fail "$a and $b have different files: $(diff "$T/files_a" "$T/files_b" | head -5)"
  while read -r f; do
    if [[ $f == *.log ]]; then
      cmp -s <(masked "$a/$f") <(masked "$b/$f") || fail "$f differs (times masked)"
    else
      cmp -s "$a/$f" "$b/$f" || fail "$f differs"
    fi
    n=$((n + 1))
  done <"$T/files_a"
  echo "same: $n files of $a and $b"
}
compare "$T/run" "$T/local"
grep -q . "$T/run/out/results.txt" || fail "no query localized: results.txt is empty"
echo "slurm: $(wc -l <"$T/run/out/results.txt") poses in results.txt, $(ls "$T"/run/out/report | wc -l) report files"
echo "PASSED in $(($(date +%s) - start)) s after Slurm started"
