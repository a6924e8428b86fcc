#!/usr/bin/env bash
# Proves ci/sweep/slurm.sh on a real Slurm: brings up a one-node cluster on
# this machine, submits a small sweep through it as a 2-shard array and its
# dependent merge, requeues shard 1 while it runs (so the requeued task
# resumes past the runs it had finished), and checks that the merged tables
# are byte for byte those of the same sweep run locally.
#
#   ci/sweep/slurm-test.sh                 # RIG defaults to target/release/rig
#
# Without Slurm and munge (apt-get install slurm-wlm munge, as ci/install.sh
# does) it skips with a loud message and exits 0; RIG_REQUIRE_TOOLS=1 makes
# that an error. Needs root, as slurmd does. RIG_KEEP_TMP=1 keeps the
# temporary folder (config, daemon logs, both sweeps) for a look afterwards.
set -euo pipefail

root=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
start=$SECONDS
say() { echo "slurm-test: $*" >&2; }
die() {
  say "FAIL: $*"
  exit 1
}

# --- the tools -------------------------------------------------------------
missing=()
for tool in sbatch squeue scontrol sinfo scancel slurmctld slurmd munged munge unmunge; do
  command -v "$tool" >/dev/null || missing+=("$tool")
done
[ "$(id -u)" -eq 0 ] || missing+=("root (slurmd runs jobs as root here)")
if [ ${#missing[@]} -gt 0 ]; then
  msg="missing ${missing[*]} (apt-get install slurm-wlm munge, see ci/install.sh)"
  if [ "${RIG_REQUIRE_TOOLS:-}" = 1 ]; then
    die "RIG_REQUIRE_TOOLS=1 and $msg"
  fi
  {
    echo "!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!"
    echo "!!! the Slurm sweep test is SKIPPED: $msg"
    echo "!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!"
  } >&2
  exit 0
fi

rig=${RIG:-$root/target/release/rig}
[[ $rig == */* ]] || rig=$(command -v "$rig") || die "RIG=$RIG is not on PATH"
[ -x "$rig" ] || die "no rig binary at $rig (build it: cargo build --release -p emergent-hil --bin rig)"
rig=$(cd "$(dirname "$rig")" && pwd)/$(basename "$rig")

# --- the temporary folder and the cleanup ----------------------------------
tmp=$(mktemp -d "${TMPDIR:-/tmp}/rig-slurm-test.XXXXXX")
ctld_pid='' slurmd_pid='' started_munged=''
stop_pid() { # PID NAME: TERM, then KILL after 10 s
  local pid=$1 i
  [ -n "$pid" ] && kill -0 "$pid" 2>/dev/null || return 0
  kill -TERM "$pid" 2>/dev/null
  for i in $(seq 100); do
    kill -0 "$pid" 2>/dev/null || break
    sleep 0.1
  done
  if kill -0 "$pid" 2>/dev/null; then
    say "$2 ($pid) ignored SIGTERM; killing it"
    kill -KILL "$pid" 2>/dev/null
  fi
  wait "$pid" 2>/dev/null
  return 0
}
cleanup() {
  local rc=$? i
  set +e
  if [ -n "$ctld_pid" ] && kill -0 "$ctld_pid" 2>/dev/null; then
    # Jobs run under slurmstepd, which outlives slurmd: cancel them first.
    scancel --quiet --user=root 2>/dev/null
    for i in $(seq 100); do
      [ -z "$(squeue -h -o %i 2>/dev/null)" ] && break
      sleep 0.1
    done
  fi
  stop_pid "$slurmd_pid" slurmd
  stop_pid "$ctld_pid" slurmctld
  [ -n "$started_munged" ] && munged --stop >/dev/null 2>&1
  if [ "$rc" -ne 0 ]; then
    for f in "$tmp"/log/slurmctld.log "$tmp"/log/slurmd.log "$tmp"/log/local-sweep.log "$tmp"/slurm/logs/*.log; do
      [ -s "$f" ] || continue
      echo "----- ${f#"$tmp"/} (last lines)" >&2
      tail -n 20 "$f" >&2
    done
  fi
  if [ "${RIG_KEEP_TMP:-}" = 1 ]; then say "kept $tmp"; else rm -rf "$tmp"; fi
  exit "$rc"
}
trap cleanup EXIT
trap 'exit 130' INT
trap 'exit 143' TERM
mkdir -p "$tmp/log" "$tmp/state" "$tmp/spool"

# --- the sweep ---------------------------------------------------------------
# hil/tests/sweep.rs's, less its broken condition and its history probe
# (which doubles the time): 8 runs of 10 simulated minutes, a few seconds
# each on an idle 2-core machine, so that shard 1 is still running when it
# is requeued (at 20 s a shard is over in a fifth of a second).
sweep=$tmp/sweep.toml
cat >"$sweep" <<EOF
[sweep]
name = "slurm-test"
scenario = "$root/scenarios/dock-approach.toml"
seeds = [1, 2]
duration_s = 600
conditions = ["full", "random-walk"]

[sweep.set]
"run.physics_hz" = 120

[[axes]]
key = "world.robot.start.x_m"
values = [-0.4, -0.2]
EOF
runs=8 shards=2
per_shard=$((runs / shards))

# --- the same sweep locally: the reference table ---------------------------
t=$SECONDS
"$rig" sweep "$sweep" --out "$tmp/local" --jobs 2 --quiet >"$tmp/log/local-sweep.log" 2>&1 ||
  die "local sweep failed: $(tail -n 5 "$tmp/log/local-sweep.log")"
"$rig" merge "$tmp/local" --out "$tmp/local/report" >"$tmp/log/local-merge.log" 2>&1 ||
  die "local merge failed: $(tail -n 5 "$tmp/log/local-merge.log")"
local_s=$((SECONDS - t))

# --- a one-node cluster on localhost ----------------------------------------
t=$SECONDS
# munge: the system's key and daemon; both made here only if absent.
key=/etc/munge/munge.key
if [ ! -s "$key" ]; then
  say "creating the munge key $key"
  install -d -o munge -g munge -m 0700 /etc/munge
  mungekey --create --keyfile="$key"
  chown munge:munge "$key"
  chmod 0400 "$key"
fi
if ! munge -n 2>/dev/null | unmunge >/dev/null 2>&1; then
  install -d -o munge -g munge -m 0755 /run/munge
  runuser -u munge -- munged || die "munged does not start (see /var/log/munge/munged.log)"
  started_munged=1
  for i in $(seq 50); do
    munge -n 2>/dev/null | unmunge >/dev/null 2>&1 && break
    [ "$i" -lt 50 ] || die "munged started but munge -n | unmunge fails"
    sleep 0.1
  done
fi

host=$(hostname -s)
cpus=$(nproc)
export SLURM_CONF=$tmp/slurm.conf
cat >"$SLURM_CONF" <<EOF
ClusterName=rigtest
SlurmctldHost=$host(127.0.0.1)
SlurmctldPort=16817
SlurmdPort=16818
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
# A requeued job waits cred_expire seconds (default 120) before it may start
# again; the task logs are appended to, so a requeued shard's log holds both
# of its runs.
AuthInfo=cred_expire=10
JobFileAppend=1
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
MpiDefault=none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
ReturnToService=2
NodeName=$host NodeAddr=127.0.0.1 CPUs=$cpus RealMemory=512 State=UNKNOWN
PartitionName=rigtest Nodes=$host Default=YES MaxTime=INFINITE State=UP
EOF
slurmctld -D -f "$SLURM_CONF" >"$tmp/log/slurmctld.out" 2>&1 &
ctld_pid=$!
slurmd -D -f "$SLURM_CONF" >"$tmp/log/slurmd.out" 2>&1 &
slurmd_pid=$!
deadline=$((SECONDS + 30))
until [ "$(sinfo -h -n "$host" -o %t 2>/dev/null)" = idle ]; do
  kill -0 "$ctld_pid" 2>/dev/null || die "slurmctld exited"
  kill -0 "$slurmd_pid" 2>/dev/null || die "slurmd exited"
  [ "$SECONDS" -lt "$deadline" ] ||
    die "node $host not idle after 30 s: $(sinfo -h -N -o '%N %t %E' 2>&1)"
  sleep 0.2
done
cluster_s=$((SECONDS - t))

# --- the sweep through slurm.sh ---------------------------------------------
t=$SECONDS
out=$tmp/slurm
submitted=$(cd "$root" && RIG=$rig ci/sweep/slurm.sh "$sweep" "$out" "$shards") ||
  die "ci/sweep/slurm.sh failed: $submitted"
array=$(sed -n 's/^submitted array \([0-9][0-9]*\) .*/\1/p' <<<"$submitted")
merge=$(sed -n 's/^Submitted batch job \([0-9][0-9]*\)$/\1/p' <<<"$submitted")
if [ -z "$array" ] || [ -z "$merge" ]; then
  die "cannot read the job ids from: $submitted"
fi

job_field() { # JOB FIELD: one field of `scontrol show job`, '' once the job is gone
  scontrol show job -o "$1" 2>/dev/null | head -n 1 | tr ' ' '\n' | sed -n "s/^$2=//p"
}
row_count() { # DIR: rows written so far (each is renamed into place whole)
  local files=("$1"/rows/*.json)
  if [ -e "${files[0]}" ]; then echo "${#files[@]}"; else echo 0; fi
}

# Requeue shard 1 once it has written a row but not all of them: Slurm kills
# the task and starts it again, and the new `rig sweep` must skip the rows
# the killed one left.
task=${array}_1
deadline=$((SECONDS + 60))
while :; do
  state=$(job_field "$task" JobState)
  rows=$(row_count "$out/shard-1")
  if [ "$state" = RUNNING ] && [ "$rows" -ge 1 ] && [ "$rows" -lt "$per_shard" ]; then
    scontrol requeue "$task" || die "scontrol requeue $task failed"
    break
  fi
  if [ "$rows" -ge "$per_shard" ] || [[ $state =~ ^(COMPLETED|FAILED|CANCELLED|TIMEOUT|NODE_FAIL|OUT_OF_MEMORY)$ ]]; then
    die "shard 1 ended ($state, $rows of $per_shard rows) before it could be requeued mid-run; make its runs longer"
  fi
  [ "$SECONDS" -lt "$deadline" ] || die "shard 1 did not get going in 60 s (state ${state:-gone}, $rows rows)"
  sleep 0.1
done
rows_at_requeue=$rows

# The merge job waits on the whole array (afterok), requeued task included.
deadline=$((SECONDS + 600))
while :; do
  state=$(job_field "$merge" JobState)
  reason=$(job_field "$merge" Reason)
  case $state in
    COMPLETED) break ;;
    FAILED | CANCELLED | TIMEOUT | NODE_FAIL | OUT_OF_MEMORY | BOOT_FAIL | DEADLINE)
      die "merge job $merge ended $state; logs: $(tail -n 5 "$out"/logs/*.log 2>&1)" ;;
    '') die "merge job $merge is gone from the controller without completing" ;;
  esac
  [ "$reason" != DependencyNeverSatisfied ] ||
    die "merge job $merge will never run: a shard failed; logs: $(tail -n 5 "$out"/logs/*.log 2>&1)"
  [ "$SECONDS" -lt "$deadline" ] ||
    die "merge job $merge not done after 600 s ($state, $reason): $(squeue 2>&1)"
  sleep 0.2
done
[ -s "$out/report/table.csv" ] || die "the merge job completed but wrote no $out/report/table.csv"
slurm_s=$((SECONDS - t))

# Did the requeue take? The task restarted once, and its second `rig sweep`
# found the rows of the first (it prints how many were already done).
restarts=$(job_field "$task" Restarts)
[ "${restarts:-0}" -ge 1 ] || die "task $task shows Restarts=${restarts:-?}: the requeue did not happen"
resumed=$(sed -n "s/.* runs in shard 1\/$shards, \([0-9][0-9]*\) already done.*/\1/p" "$out/logs/shard-1.log" | tail -n 1)
if [ -z "$resumed" ] || [ "$resumed" -lt "$rows_at_requeue" ] || [ "$resumed" -ge "$per_shard" ]; then
  die "the requeued shard 1 did not resume mid-way (already done: ${resumed:-none}, rows at requeue: $rows_at_requeue); its log: $(cat "$out/logs/shard-1.log")"
fi

# --- the comparison ---------------------------------------------------------
# The tables leave wall-clock figures out (rows keep wall_s, the tables
# do not), so Slurm's shards must merge to exactly the local sweep's.
for f in table.csv table.json table.md; do
  if ! cmp -s "$tmp/local/report/$f" "$out/report/$f"; then
    diff -u "$tmp/local/report/$f" "$out/report/$f" >&2 || true
    die "$f of the Slurm sweep differs from the local one"
  fi
done
held="$(row_count "$out/shard-1") + $(row_count "$out/shard-2")"
[ "$held" = "$per_shard + $per_shard" ] || die "the shards hold $held rows, not $per_shard + $per_shard"

echo "PASS slurm-test: $runs runs as $shards Slurm array tasks (task 1 requeued after $rows_at_requeue of $per_shard rows, resumed with $resumed done) merge to the local sweep's table.csv, table.json, table.md byte for byte; local ${local_s}s, cluster up ${cluster_s}s, Slurm sweep+merge ${slurm_s}s, total $((SECONDS - start))s"
