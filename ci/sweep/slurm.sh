#!/usr/bin/env bash
# Runs a sweep as a Slurm array job, one shard per task, then merges the
# shards in a job that starts once every task has finished.
#
#   ci/sweep/slurm.sh sweeps/emergence-full.toml out/emergence-full 44
#
# Each task runs `rig sweep --shard $INDEX/$COUNT` into its own folder, so
# tasks share nothing but the file system; a task that is preempted and
# requeued resumes past the runs it finished. Set SLURM_OPTS for the
# partition, account and time limit of your cluster.
set -euo pipefail
sweep=${1:?usage: slurm.sh SWEEP.toml OUT_DIR SHARDS}
out=${2:?usage: slurm.sh SWEEP.toml OUT_DIR SHARDS}
shards=${3:?usage: slurm.sh SWEEP.toml OUT_DIR SHARDS}
rig=${RIG:-target/release/rig}
mkdir -p "$out/logs"

array=$(sbatch --parsable ${SLURM_OPTS:-} \
  --job-name=rig-sweep --array="1-$shards" --cpus-per-task=2 --requeue \
  --output="$out/logs/shard-%a.log" \
  --wrap="$rig sweep $sweep --out $out/shard-\$SLURM_ARRAY_TASK_ID --shard \$SLURM_ARRAY_TASK_ID/$shards --jobs \$SLURM_CPUS_PER_TASK --quiet")

sbatch ${SLURM_OPTS:-} --job-name=rig-merge --dependency="afterok:$array" \
  --output="$out/logs/merge.log" \
  --wrap="$rig merge $out/shard-* --out $out/report"
echo "submitted array $array ($shards shards); the merge writes $out/report"
