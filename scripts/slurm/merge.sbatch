#!/usr/bin/env bash
# The job after an index array (index-array.sbatch): joins its N parts into one database,
# exactly the one a single `bisector index` of all the sessions makes.
#
#   sbatch --dependency=afterok:ARRAY_JOB_ID --kill-on-invalid-dep=yes \
#          scripts/slurm/merge.sbatch PARTS_DIR N OUTPUT
#
# OUTPUT: a new SQLite file, or a PostgreSQL URI (postgresql://user@host/dbname, where bisector
# is built with PostgreSQL) with the password in ~/.pgpass or the file PGPASSFILE names, never
# on the command line. Every part 0..N-1 must be there (a missing one is an error naming it).
# Resources: one CPU; memory a little over the parts' total size (the merge reads every part's
# clips before it writes the first, so a refused merge writes nothing; 82 MB of parts: 91 MB).
#SBATCH --job-name=bisector-merge
#SBATCH --cpus-per-task=1
#SBATCH --mem=2G
#SBATCH --time=00:30:00
#SBATCH --output=bisector-merge-%j.log
set -euo pipefail
if [ $# -ne 3 ]; then
  echo "usage: sbatch merge.sbatch PARTS_DIR N OUTPUT" >&2
  exit 1
fi
parts=()
for ((i = 0; i < $2; ++i)); do parts+=("$1/part-$i-of-$2.db"); done
start=$(date +%s.%N)
"${BISECTOR:-bisector}" db merge "${parts[@]}" -o "$3"
end=$(date +%s.%N)
echo "bisector-merge start $start end $end seconds $(awk "BEGIN { printf \"%.1f\", $end - $start }") host $(hostname)"
