#!/usr/bin/env bash
# One task of a Slurm job array indexes one part of the sessions into a database of its own:
# task I of an array 0..N-1 runs `bisector index SRC... --shard I/N -o PARTS/part-I-of-N.db`.
# `merge.sbatch` (after the whole array: --dependency=afterok:ARRAY_JOB_ID) joins the N parts;
# `submit-index.sh` submits both. docs/cluster.md explains it and has measured figures.
#
#   sbatch --array=0-$((N-1)) scripts/slurm/index-array.sbatch PARTS_DIR SRC...
#
# SRC: session files or directories, on a file system every node sees, given exactly as a
# single-machine `bisector index` would get them (the paths are stored in the clips). Run from
# the same directory (sbatch's default --chdir is the submitting one) if they are relative.
# Environment (sbatch exports the submitter's): BISECTOR, the binary (default: bisector on
# PATH); BISECTOR_INDEX_ARGS, more `index` options, the same for every task and for any index it
# is compared with (e.g. "--rate 10 --methods multi_pfh,pos").
#
# Resources per task (override on the sbatch command line): index uses every CPU it is given
# (--threads = SLURM_CPUS_PER_TASK) and about 200 MB plus 50 MB per thread; a part's time is its
# share of the sessions' frames (docs/cluster.md: about 1 s of CPU per indexed frame at the
# default rate, all methods). A session that fails (corrupt file) is recorded as failed in the
# part, as a single index records it, and does not fail the task (index exits 2; the merge runs).
#SBATCH --job-name=bisector-index
#SBATCH --cpus-per-task=4
#SBATCH --mem=2G
#SBATCH --time=02:00:00
#SBATCH --output=bisector-index-%A_%a.log
set -euo pipefail
: "${SLURM_ARRAY_TASK_ID:?submit this with sbatch --array=0-(N-1)}"
if [ "${SLURM_ARRAY_TASK_MIN:-0}" != 0 ]; then
  echo "index-array: the array must start at 0 (--array=0-(N-1)), not ${SLURM_ARRAY_TASK_MIN}" >&2
  exit 1
fi
if [ $# -lt 2 ]; then
  echo "usage: sbatch --array=0-(N-1) index-array.sbatch PARTS_DIR SRC..." >&2
  exit 1
fi
n=$((SLURM_ARRAY_TASK_MAX + 1))
i=$SLURM_ARRAY_TASK_ID
parts=$1
shift
mkdir -p "$parts"
part="$parts/part-$i-of-$n.db"
rm -f "$part" "$part-wal" "$part-shm"  # a rerun of the task starts its part afresh
start=$(date +%s.%N)
rc=0
# shellcheck disable=SC2086  # BISECTOR_INDEX_ARGS is a list of options
"${BISECTOR:-bisector}" index "$@" --shard "$i/$n" --threads "${SLURM_CPUS_PER_TASK:-0}" \
  -o "$part" ${BISECTOR_INDEX_ARGS:-} || rc=$?
end=$(date +%s.%N)
# One line the test and docs/cluster.md read: start, end (unix s) and seconds of the part.
echo "bisector-shard $i/$n start $start end $end seconds $(awk "BEGIN { printf \"%.1f\", $end - $start }") host $(hostname) cpus ${SLURM_CPUS_PER_TASK:-all}"
if [ $rc = 2 ]; then
  echo "index-array: some sessions of part $i/$n failed; they are recorded in $part (bisector db info)" >&2
elif [ $rc != 0 ]; then
  exit $rc
fi
