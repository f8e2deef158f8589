#!/usr/bin/env bash
# Submits a sharded index: a job array of N tasks (index-array.sbatch), then the merge
# (merge.sbatch) that runs when every task has succeeded (and is cancelled if one fails).
#
#   scripts/slurm/submit-index.sh -n N -o OUTPUT [--parts DIR] [--logs DIR] [--wait]
#       [--index-sbatch "OPTS"] [--merge-sbatch "OPTS"] SRC...
#
# -n N: the number of parts (tasks); -o OUTPUT: the merged database (file or postgresql:// URI);
# --parts DIR: where the parts go (default OUTPUT.parts/; a shared file system); --logs DIR:
# the jobs' logs (default: the parts' directory); --wait: return when the merge has finished,
# with its exit code; --index-sbatch / --merge-sbatch: more sbatch options for the array or the
# merge (e.g. "--cpus-per-task=8 --mem=4G --partition=short"). BISECTOR and BISECTOR_INDEX_ARGS
# are passed on to the jobs (index-array.sbatch). Prints the two job ids.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
n="" out="" parts="" logs="" wait=0 isb="" msb=""
while [ $# -gt 0 ]; do
  case $1 in
    -n) n=$2; shift 2 ;;
    -o) out=$2; shift 2 ;;
    --parts) parts=$2; shift 2 ;;
    --logs) logs=$2; shift 2 ;;
    --wait) wait=1; shift ;;
    --index-sbatch) isb=$2; shift 2 ;;
    --merge-sbatch) msb=$2; shift 2 ;;
    --) shift; break ;;
    -*) echo "submit-index: unknown option $1" >&2; exit 1 ;;
    *) break ;;
  esac
done
if ! [[ $n =~ ^[1-9][0-9]*$ ]] || [ -z "$out" ] || [ $# -eq 0 ]; then
  echo "usage: submit-index.sh -n N -o OUTPUT [--parts DIR] [--logs DIR] [--wait] SRC..." >&2
  exit 1
fi
[ -n "$parts" ] || parts="${out##*/}.parts"
[ -n "$logs" ] || logs=$parts
mkdir -p "$parts" "$logs"
# shellcheck disable=SC2086  # the extra sbatch options are lists
array=$(sbatch --parsable --array=0-$((n - 1)) --output="$logs/index-%A_%a.log" $isb \
  "$here/index-array.sbatch" "$parts" "$@")
array=${array%%;*}
echo "index array: job $array ($n tasks) -> $parts/part-I-of-$n.db"
wait_opt=()
[ $wait = 1 ] && wait_opt=(--wait)
# shellcheck disable=SC2086
merge=$(sbatch --parsable "${wait_opt[@]}" --dependency=afterok:"$array" --kill-on-invalid-dep=yes \
  --output="$logs/merge-%j.log" $msb "$here/merge.sbatch" "$parts" "$n" "$out") || {
  rc=$?
  echo "merge: job ${merge%%;*} failed (exit $rc): see $logs/" >&2
  exit $rc
}
merge=${merge%%;*}
if [ $wait = 1 ]; then
  # A merge cancelled because a task failed never ran, and sbatch --wait says 0 for it.
  state=$(scontrol show job -o "$merge" 2>/dev/null | grep -o 'JobState=[A-Z_]*' || true)
  if [ -n "$state" ] && [ "$state" != JobState=COMPLETED ]; then
    echo "merge: job $merge ended ${state#JobState=} (a task of array $array failed?): see $logs/" >&2
    exit 1
  fi
fi
echo "merge: job $merge -> $out"
