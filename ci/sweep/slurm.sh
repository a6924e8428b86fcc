#!/usr/bin/env bash
# Runs a sweep as a Slurm array job, one shard per task, then merges the
# shards in a job that starts once every task has finished.
#
#   ci/sweep/slurm.sh sweeps/emergence-full.toml out/emergence-full 44
#
# Each task runs `rig sweep --shard $INDEX/$COUNT` into its own folder, so
# tasks share nothing but the file system; a task that is preempted and
# requeued resumes past the runs it finished, and appends to its log. Set
# SLURM_OPTS for the partition, account and time limit of your cluster,
# CPUS_PER_TASK for the runs each task makes at once (default 2).
#
# A shard that fails cancels the merge (its dependency can never be met);
# its log says why, and once it is re-run `rig merge OUT/shard-* --out
# OUT/report` merges by hand.
set -euo pipefail
usage="usage: slurm.sh SWEEP.toml OUT_DIR SHARDS"
sweep=${1:?$usage}
out=${2:?$usage}
shards=${3:?$usage}
rig=${RIG:-target/release/rig}
cpus=${CPUS_PER_TASK:-2}
mkdir -p "$out/logs"

# The commands as sbatch's wrapper shell reads them, paths quoted.
q() { printf '%q' "$1"; }
task="$(q "$rig") sweep $(q "$sweep") --out $(q "$out")/shard-\$SLURM_ARRAY_TASK_ID"
task+=" --shard \$SLURM_ARRAY_TASK_ID/$shards --jobs \$SLURM_CPUS_PER_TASK --quiet"
merge="$(q "$rig") merge $(q "$out")/shard-* --out $(q "$out")/report"

# SLURM_OPTS is a list of options, split on spaces on purpose.
# shellcheck disable=SC2086
array=$(sbatch --parsable ${SLURM_OPTS:-} \
  --job-name=rig-sweep --array="1-$shards" --cpus-per-task="$cpus" --requeue \
  --open-mode=append --output="$out/logs/shard-%a.log" \
  --wrap="$task")

# shellcheck disable=SC2086
sbatch ${SLURM_OPTS:-} --job-name=rig-merge --dependency="afterok:$array" \
  --kill-on-invalid-dep=yes --output="$out/logs/merge.log" \
  --wrap="$merge"
echo "submitted array $array ($shards shards); the merge writes $out/report"
