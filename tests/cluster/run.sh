#!/usr/bin/env bash
# The cluster test: a real single-node Slurm (munged, slurmctld, slurmd from Debian's munge and
# slurm-wlm, all with their key, sockets, state and logs in a temporary directory, on their own
# ports) runs the sharded index of a few generated sessions as a job array over N parts and the
# dependent merge (scripts/slurm/submit-index.sh --wait), and the merged database must be the
# one a single-machine `bisector index` of the same sessions makes (`bisector db diff`).
# Prints the timings: per part, the whole array, the merge, the single machine.
#
#   tests/cluster/run.sh [BUILD_DIR]      (default: build/; needs build/apps/bisector)
#
# Environment: BISECTOR_CLUSTER_CLIPS (sessions to generate, default 9), BISECTOR_CLUSTER_SHARDS
# (N, default 3), BISECTOR_CLUSTER_INDEX_ARGS (index options for both runs, default "--rate 5":
# fewer frames, the test is about the plumbing), BISECTOR_CLUSTER_KEEP=1 (keep the directory).
# Skips (exit 0, "skipped: ...") without munged/slurmctld/slurmd or when not root (slurmd runs
# jobs as their user; here SlurmUser=root). Every wait is bounded, and every daemon this script
# started is stopped on exit, whatever happens.
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
build=$(cd "${1:-$root/build}" && pwd)
say() { echo "cluster test: $*"; }
skip() { say "skipped: $*"; exit 0; }
for b in munged munge unmunge slurmctld slurmd sbatch sinfo squeue scancel scontrol; do
  command -v "$b" >/dev/null || skip "$b is not installed (scripts/install-deps.sh installs munge and slurm-wlm)"
done
[ "$(id -u)" = 0 ] || skip "needs root (slurmd and SlurmUser=root)"
bisector=$build/apps/bisector
[ -x "$bisector" ] || { echo "cluster test: FAILED: no $bisector (build first)" >&2; exit 1; }
clips=${BISECTOR_CLUSTER_CLIPS:-9}
n=${BISECTOR_CLUSTER_SHARDS:-3}
index_args=${BISECTOR_CLUSTER_INDEX_ARGS-"--rate 5"}

work=$(mktemp -d /tmp/bisector-cluster.XXXXXX)
pids=()
conf=$work/slurm.conf
export SLURM_CONF=$conf
logs() {
  for f in "$work"/*.out "$work"/*.log "$work"/jobs/*.log; do
    [ -f "$f" ] && { echo "---- $f (last 40 lines)"; tail -40 "$f"; }
  done
  return 0
}
fail() { echo "cluster test: FAILED: $*" >&2; logs >&2; exit 1; }
# Stops what we started: our jobs, the daemons (TERM, then KILL after 10 s), and any job step
# our slurmd left (found by our SLURM_CONF in its environment), then removes the directory.
cleanup() {
  local rc=$?
  set +e
  if [ -f "$conf" ] && [ ${#pids[@]} -gt 0 ]; then
    timeout 10 scancel --quiet --full --user=root >/dev/null 2>&1
    for _ in $(seq 20); do
      [ -z "$(timeout 5 squeue -h 2>/dev/null)" ] && break
      sleep 0.5
    done
  fi
  for ((k = ${#pids[@]} - 1; k >= 0; --k)); do kill "${pids[k]}" 2>/dev/null; done
  for ((k = ${#pids[@]} - 1; k >= 0; --k)); do
    for _ in $(seq 20); do kill -0 "${pids[k]}" 2>/dev/null || break; sleep 0.5; done
    kill -9 "${pids[k]}" 2>/dev/null
  done
  for p in $(pgrep -x slurmstepd); do
    grep -qzx "SLURM_CONF=$conf" "/proc/$p/environ" 2>/dev/null && kill -9 "$p" 2>/dev/null
  done
  if [ "${BISECTOR_CLUSTER_KEEP:-0}" = 1 ]; then say "kept $work"; else rm -rf "$work"; fi
  exit $rc
}
trap cleanup EXIT
trap 'exit 130' INT TERM

# --- munge: our own key, socket, pid, seed and log ---
mkdir -p "$work/munge" "$work/run" "$work/state" "$work/spool" "$work/jobs"
# munged wants its socket's directory (and those above) searchable by all, its key private.
chmod 711 "$work"
chmod 755 "$work/run"
chmod 700 "$work/munge"
dd if=/dev/urandom of="$work/munge/munge.key" bs=1024 count=1 status=none
chmod 400 "$work/munge/munge.key"
sock=$work/run/munge.socket
munged -F --key-file="$work/munge/munge.key" --socket="$sock" --pid-file="$work/munge/munged.pid" \
  --seed-file="$work/munge/munged.seed" --log-file="$work/munged.log" >"$work/munged.out" 2>&1 &
pids+=($!)
for _ in $(seq 50); do [ -S "$sock" ] && break; sleep 0.2; done
timeout 10 munge -n -S "$sock" | timeout 10 unmunge -S "$sock" >/dev/null || fail "munged does not answer on $sock"

# --- slurm.conf: one node (this machine's CPUs and memory), one partition ---
cpus=$(nproc)
mem=$(slurmd -C | sed -n 's/.*RealMemory=\([0-9]*\).*/\1/p')
port=$((20000 + $$ % 20000))
cat >"$conf" <<CONF
ClusterName=bisectortest
SlurmctldHost=localhost
SlurmctldPort=$port
SlurmdPort=$((port + 1))
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$sock
StateSaveLocation=$work/state
SlurmdSpoolDir=$work/spool
SlurmctldPidFile=$work/slurmctld.pid
SlurmdPidFile=$work/slurmd.pid
SlurmctldLogFile=$work/slurmctld.log
SlurmdLogFile=$work/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
SchedulerType=sched/backfill
MpiDefault=none
ReturnToService=2
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
MinJobAge=300
NodeName=localhost CPUs=$cpus RealMemory=$mem State=UNKNOWN
PartitionName=test Nodes=localhost Default=YES MaxTime=INFINITE State=UP
CONF
say "Slurm $(slurmctld -V | awk '{print $2}'), node localhost with $cpus CPUs and $mem MB, ports $port-$((port + 1))"
slurmctld -D -i >"$work/slurmctld.out" 2>&1 &
pids+=($!)
slurmd -D -N localhost >"$work/slurmd.out" 2>&1 &
pids+=($!)
state=""
for _ in $(seq 60); do
  state=$(timeout 5 sinfo -h -N -o %T 2>/dev/null || true)
  [ "$state" = idle ] && break
  sleep 1
done
[ "$state" = idle ] || fail "the node is not idle after 60 s (sinfo says '${state:-nothing}')"
say "the node is idle"

# --- sessions ---
"$bisector" synth --out "$work/sessions" --clips "$clips" --rate 30 --seed 17 >"$work/synth.log" 2>&1 ||
  { cat "$work/synth.log"; fail "bisector synth"; }
# A corrupt one too: recorded as failed by whichever part gets it, as by the single index.
echo "not a session" >"$work/sessions/corrupt.bsn"
nsess=$(find "$work/sessions" -name '*.bsn' | wc -l)
say "$nsess sessions (bisector synth --clips $clips --rate 30 --seed 17, and a corrupt one), index options: $index_args"

# --- the sharded index on the cluster: the array, then the dependent merge ---
t0=$(date +%s.%N)
BISECTOR=$bisector BISECTOR_INDEX_ARGS=$index_args timeout 900 bash "$root/scripts/slurm/submit-index.sh" \
  -n "$n" -o "$work/merged.db" --parts "$work/parts" --logs "$work/jobs" --wait \
  --index-sbatch "--cpus-per-task=1 --mem=1G --time=00:15:00" --merge-sbatch "--mem=1G --time=00:05:00" \
  "$work/sessions" || fail "the array or the merge failed (or took over 900 s)"
t1=$(date +%s.%N)
for ((i = 0; i < n; ++i)) do
  [ -f "$work/parts/part-$i-of-$n.db" ] || fail "part $i of $n was not written"
done

# --- one machine: the same sessions, the same options, all cores ---
rc=0
# shellcheck disable=SC2086  # index_args is a list of options
"$bisector" index "$work/sessions" -o "$work/single.db" $index_args >"$work/single.log" 2>&1 || rc=$?
[ $rc = 2 ] || { cat "$work/single.log"; fail "the single-machine index exited $rc, not 2 (one failed session)"; }
single=$(sed -n 's/.* in \([0-9.]*\) s (.*/\1/p' "$work/single.log")
"$bisector" db diff "$work/single.db" "$work/merged.db" || fail "the merged database differs from the single-machine one"
"$bisector" db info --db "$work/merged.db"

# --- timings (from the jobs' lines; see scripts/slurm/*.sbatch) ---
shards=$(cat "$work"/jobs/index-*.log | grep -h '^bisector-shard ' || true)
[ "$(wc -l <<<"$shards")" = "$n" ] || fail "expected $n bisector-shard lines in the job logs"
mline=$(cat "$work"/jobs/merge-*.log | grep -h '^bisector-merge ' || true)
[ -n "$mline" ] || fail "no bisector-merge line in the merge log"
# sbatch --wait polls with a growing interval: the merge's own end time says when it was done.
awk -v single="$single" -v t0="$t0" -v t1="$t1" -v mstart="$(awk '{print $3}' <<<"$mline")" \
    -v mend="$(awk '{print $5}' <<<"$mline")" -v merge="$(awk '{print $7}' <<<"$mline")" '
  { s = $8; sum += s; if (s > max) max = s; if (min == "" || $4 < min) min = $4; if ($6 > end) end = $6
    printf "cluster test: part %s: %.1f s\n", $2, s }
  END {
    printf "cluster test: parts: sum %.1f s, longest %.1f s; the array took %.1f s (first start to last end), the merge %.1f s (started %.1f s after the last part); submit to merged %.1f s (sbatch --wait returned %.1f s later)\n", sum, max, end - min, merge, mstart - end, mend - t0, t1 - mend
    printf "cluster test: single machine (all cores): %s s\n", single
    printf "cluster test: speed-up here %.2fx (single / (submit to merged)); on %d nodes, one part each: %.2fx (sum of parts / (longest part + merge))\n", single / (mend - t0), NR, sum / (max + merge)
  }' <<<"$shards"
say "passed: the merged database of $n parts equals the single-machine index"
