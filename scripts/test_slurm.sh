#!/usr/bin/env bash
# The Slurm scripts for real: installs Slurm and munge from Debian if they are missing
# (root), builds ocplab if needed, starts a one-node cluster on localhost (munged,
# slurmctld, slurmd; everything in a temporary directory, no systemd, no cgroups, no
# accounting), submits through scripts/slurm/submit.sh a 4-task sweep array with its merge
# job and a 4-task Monte Carlo array with its merge job, waits for the merges (bounded), and
# compares the merged outputs with the same sweep and campaign run directly, unsharded:
#   - sweep.csv: every row equal in the columns that do not depend on the clock (with
#     simulation.delay: zero the runs are deterministic; wall_time_s, the feedback-delay and
#     solve-time columns and dir are measured or local);
#   - runs.csv: every row equal but wall_time_s; montecarlo_summary.json: equal but
#     wall_time_s (and merged_from).
# On exit it stops exactly the daemons it started (by their pid files) and removes the
# temporary directory.  About 1-2 minutes here once ocplab is built (docs/scaling.md).
#
#   bash scripts/test_slurm.sh        (OCPLAB_SLURM_TIMEOUT: seconds to wait for the jobs, default 300)
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
start=$SECONDS
say() { echo "=== test_slurm: $*"; }
fail() { echo "=== test_slurm: FAILED: $*" >&2; exit 1; }

# 1. Slurm and munge.
if ! command -v slurmctld >/dev/null || ! command -v slurmd >/dev/null || ! command -v sbatch >/dev/null ||
  ! command -v munged >/dev/null; then
  [ "$(id -u)" -eq 0 ] || fail "Slurm or munge missing, and installing them needs root"
  say "installing slurm-wlm and munge"
  apt-get update -qq
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq slurmctld slurmd slurm-client munge >/dev/null
fi
[ "$(id -u)" -eq 0 ] || fail "the cluster runs its daemons as root (SlurmUser=root)"

# 2. ocplab.
build="${OCPLAB_BUILD_DIR:-$root/build}"
if [ ! -x "$build/bin/ocplab" ]; then
  say "building ocplab"
  bash "$root/scripts/build.sh"
fi
ocplab="$build/bin/ocplab"

# 3. The cluster, in a temporary directory.
tmp="$(mktemp -d /tmp/ocplab_slurm.XXXXXX)"
chmod 755 "$tmp"
stop_daemons() {
  local pidfile pid
  for pidfile in "$tmp/slurmd.pid" "$tmp/slurmctld.pid" "$tmp/munge/munged.pid"; do
    [ -s "$pidfile" ] || continue
    pid="$(cat "$pidfile")"
    kill "$pid" 2>/dev/null || continue
    for _ in $(seq 50); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
    kill -9 "$pid" 2>/dev/null || true
  done
}
submitted=()  # the job ids this script submitted
on_exit() {
  local code=$?
  # A failure or an interrupt may leave jobs running: cancel ours before the daemons stop.
  if [ "${#submitted[@]}" -gt 0 ] && [ -s "$tmp/slurmctld.pid" ]; then
    scancel "${submitted[@]}" 2>/dev/null || true
    for _ in $(seq 50); do
      [ -z "$(squeue -h -j "$(IFS=,; echo "${submitted[*]}")" 2>/dev/null)" ] && break
      sleep 0.2
    done
  fi
  stop_daemons
  if [ "$code" -ne 0 ] && [ -d "$tmp" ]; then
    for log in "$tmp"/log/*.log "$tmp"/work/*/logs/*; do
      [ -f "$log" ] && { echo "--- $log (last lines)"; tail -n 15 "$log"; }
    done
  fi
  rm -rf "$tmp"
  echo "=== test_slurm: $([ "$code" -eq 0 ] && echo ok || echo "FAILED (exit $code)") after $((SECONDS - start)) s"
  exit "$code"
}
trap on_exit EXIT
trap 'exit 130' INT TERM

mkdir -p "$tmp/munge" "$tmp/log" "$tmp/state" "$tmp/spool" "$tmp/work"
chmod 700 "$tmp/munge"
dd if=/dev/urandom of="$tmp/munge/munge.key" bs=1024 count=1 status=none
chmod 400 "$tmp/munge/munge.key"
socket="$tmp/munge/munge.socket.2"
munged --key-file="$tmp/munge/munge.key" --socket="$socket" --pid-file="$tmp/munge/munged.pid" \
  --log-file="$tmp/log/munged.log" --seed-file="$tmp/munge/munged.seed" --force
for _ in $(seq 50); do [ -S "$socket" ] && break; sleep 0.1; done
[ -S "$socket" ] || fail "munged did not create $socket"
munge --socket="$socket" -n </dev/null | unmunge --socket="$socket" >/dev/null || fail "munge credential round trip"

cpus="$(nproc)"
mem_mb=$(($(awk '/MemTotal/ { print $2 }' /proc/meminfo) / 1024 * 9 / 10))
# Ports off the defaults (6817/6818), so that the test does not meet a real cluster's daemons.
ctld_port="${OCPLAB_SLURMCTLD_PORT:-16817}"
slurmd_port="${OCPLAB_SLURMD_PORT:-16818}"
export SLURM_CONF="$tmp/slurm.conf"
cat >"$SLURM_CONF" <<CONF
ClusterName=ocplabtest
SlurmctldHost=localhost
SlurmctldPort=$ctld_port
SlurmdPort=$slurmd_port
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$socket
StateSaveLocation=$tmp/state
SlurmdSpoolDir=$tmp/spool
SlurmctldPidFile=$tmp/slurmctld.pid
SlurmdPidFile=$tmp/slurmd.pid
SlurmctldLogFile=$tmp/log/slurmctld.log
SlurmdLogFile=$tmp/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
MpiDefault=none
ReturnToService=2
MailProg=/bin/true
NodeName=localhost NodeAddr=127.0.0.1 CPUs=$cpus RealMemory=$mem_mb State=UNKNOWN
PartitionName=test Nodes=localhost Default=YES MaxTime=INFINITE State=UP
CONF
say "starting slurmctld and slurmd ($cpus CPUs, ${mem_mb} MB)"
slurmctld -f "$SLURM_CONF" -c
for _ in $(seq 100); do scontrol ping >/dev/null 2>&1 && break; sleep 0.2; done
scontrol ping | grep -q UP || fail "slurmctld does not answer"
slurmd -f "$SLURM_CONF" -N localhost
state=""
for _ in $(seq 100); do
  state="$(sinfo -h -n localhost -o %T 2>/dev/null || true)"
  [ "$state" = "idle" ] && break
  sleep 0.2
done
[ "$state" = "idle" ] || fail "node localhost is '$state', not idle"

# 4. A small sweep and a small campaign: a 2 s set-point step, zero delay.
work="$tmp/work"
scenario="$work/tiny.yaml"
cat >"$scenario" <<'YAML'
name: tiny
model: {family: freeflyer, configuration: single}
horizon: {knots: 21, dt: 0.1}
initial: {p: [0, 0, 5]}
goal: {p: [0, 0.2, 5]}
cost: {weights: {p: 1, u: 1}}
controller: {N: 10}
simulation: {reference: setpoint, duration: 2, delay: zero}
YAML
sweep_sets=(--set controller.N=5,10 --set controller.W_p=1,3,9,27)  # 8 points, 2 per shard
mc_args=(--runs 10 --seed 7 --fault-probability 0.5)                 # 10 runs: 3, 3, 2, 2 per shard
export OCPLAB_BIN="$ocplab" OCPLAB_CPUS=1 OCPLAB_MEM=500M OCPLAB_TIME=00:10:00
say "submitting through scripts/slurm/submit.sh"
sweep_ids="$(bash "$root/scripts/slurm/submit.sh" sweep "$scenario" "$work/sweep" 4 "${sweep_sets[@]}")"
submitted+=($(awk '{ print $2 }' <<<"$sweep_ids"))
mc_ids="$(bash "$root/scripts/slurm/submit.sh" montecarlo "$scenario" "$work/mc" 4 "${mc_args[@]}")"
submitted+=($(awk '{ print $2 }' <<<"$mc_ids"))
echo "sweep:      $(echo $sweep_ids)"
echo "montecarlo: $(echo $mc_ids)"
sweep_merge="$(awk '$1 == "merge" { print $2 }' <<<"$sweep_ids")"
mc_merge="$(awk '$1 == "merge" { print $2 }' <<<"$mc_ids")"

# JobState of a job ("" once slurmctld forgot it).
job_state() { scontrol show job "$1" 2>/dev/null | grep -o 'JobState=[A-Z_]*' | head -1 | cut -d= -f2; }
timeout_s="${OCPLAB_SLURM_TIMEOUT:-300}"
deadline=$((SECONDS + timeout_s))
for job in "$sweep_merge" "$mc_merge"; do
  while :; do
    st="$(job_state "$job")"
    case "$st" in
      COMPLETED) break ;;
      PENDING | RUNNING | CONFIGURING | COMPLETING | "") ;;
      *) squeue -a || true; fail "merge job $job ended $st" ;;
    esac
    [ $SECONDS -lt $deadline ] || { squeue -a || true; fail "merge job $job not done after ${timeout_s} s (state $st)"; }
    sleep 1
  done
  say "merge job $job COMPLETED"
done
# Every array task completed too.
for ids in "$sweep_ids" "$mc_ids"; do
  array="$(awk '$1 == "array" { print $2 }' <<<"$ids")"
  bad="$(scontrol show job "$array" 2>/dev/null | grep -o 'JobState=[A-Z_]*' | grep -v COMPLETED || true)"
  [ -z "$bad" ] || fail "array $array: $bad"
done
[ -f "$work/sweep/merged/sweep.csv" ] || fail "no merged sweep.csv"
[ -f "$work/mc/merged/montecarlo_summary.json" ] || fail "no merged montecarlo_summary.json"
say "cluster done after $((SECONDS - start)) s"

# A failing array (bad input: every task exits 2): its merge must never run (afterok) and is
# cancelled (--kill-on-invalid-dep=yes).
bad_ids="$(bash "$root/scripts/slurm/submit.sh" montecarlo "$scenario" "$work/bad" 2 --runs 0)"
submitted+=($(awk '{ print $2 }' <<<"$bad_ids"))
bad_merge="$(awk '$1 == "merge" { print $2 }' <<<"$bad_ids")"
while :; do
  st="$(job_state "$bad_merge")"
  case "$st" in
    CANCELLED) break ;;
    COMPLETED | RUNNING | FAILED) fail "the merge $bad_merge of a failed array ran ($st)" ;;
  esac
  [ $SECONDS -lt $deadline ] || fail "the merge $bad_merge of a failed array is still $st after ${timeout_s} s"
  sleep 1
done
[ ! -e "$work/bad/merged" ] || fail "the merge of a failed array wrote $work/bad/merged"
grep -q -- "--shard\|runs: must be >= 1" "$work"/bad/logs/montecarlo_*_1.out || fail "no error in the failed task's log"
say "a failed array: its merge job $bad_merge was cancelled, nothing merged"

# 5. The same sweep and campaign, unsharded, directly.
"$ocplab" sweep "$scenario" "${sweep_sets[@]}" --jobs "$cpus" --plan-cache "$work/plan_cache" --out "$work/sweep_direct" >/dev/null
"$ocplab" montecarlo "$scenario" "${mc_args[@]}" --jobs "$cpus" --plan-cache "$work/plan_cache" --out "$work/mc_direct" >/dev/null

# 6. Equal.
python3 - "$work" <<'PY'
import csv, json, sys
work = sys.argv[1]
def rows(path, drop):
    with open(path, newline="") as f:
        return [{k: v for k, v in r.items() if k not in drop} for r in csv.DictReader(f)]
clock = {"wall_time_s", "fd_mean_s", "fd_p50_s", "fd_p99_s", "fd_max_s", "feedback_mean_s", "preparation_mean_s", "dir"}
a, b = rows(f"{work}/sweep/merged/sweep.csv", clock), rows(f"{work}/sweep_direct/sweep.csv", clock)
assert len(a) == 8, f"merged sweep.csv has {len(a)} rows, expected 8"
assert a == b, f"sweep.csv differs:\n{a}\n{b}"
assert all(r["status"] == "success" for r in a), a
print(f"sweep.csv: {len(a)} rows equal ({len(a[0])} columns compared)")
a, b = rows(f"{work}/mc/merged/runs.csv", {"wall_time_s"}), rows(f"{work}/mc_direct/runs.csv", {"wall_time_s"})
assert len(a) == 10, f"merged runs.csv has {len(a)} rows, expected 10"
assert a == b, f"runs.csv differs:\n{a}\n{b}"
def summary(d):
    with open(f"{work}/{d}/montecarlo_summary.json") as f:
        j = json.load(f)
    for k in ("wall_time_s", "merged_from"):
        j.pop(k, None)
    return j
sa, sb = summary("mc/merged"), summary("mc_direct")
assert sa == sb, f"montecarlo_summary.json differs:\n{json.dumps(sa, sort_keys=True)}\n{json.dumps(sb, sort_keys=True)}"
print(f"runs.csv: {len(a)} rows equal; montecarlo_summary.json: {len(sa)} keys equal "
      f"(status {sa['status_counts']}, {sum(f['runs'] for f in sa['faults'].values())} faults)")
PY
say "merged outputs equal the unsharded runs"
