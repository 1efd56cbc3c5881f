#!/usr/bin/env bash
# One run of a modevo experiment per task of a Slurm job array: task i runs run i of
# CONFIG into OUTDIR/run_00i (modevo reads SLURM_ARRAY_TASK_ID), with one worker thread
# per CPU of --cpus-per-task. Submit it with
#     scripts/slurm/submit.sh CONFIG OUTDIR [sbatch options] [-- modevo run options]
# which sets --array=0-(runs-1) from the config; docs/cluster.md has the whole story.
#
# Usage (what submit.sh calls): sbatch --array=0-24 experiment.sbatch CONFIG OUTDIR [modevo run options]
# $MODEVO is the modevo binary (default: modevo on PATH); it must exist on the nodes.
#
# An interrupted task resumes, it never starts over: `modevo run` continues a run folder
# from its last checkpoint (written after every generation), and the results are the
# same as those of an uninterrupted run.
#  - scancel, preemption, `scontrol requeue`: Slurm sends SIGTERM to every process of the
#    job; modevo then finishes its generation if it can before Slurm's SIGKILL (KillWait)
#    and checkpoints. --requeue lets Slurm put a preempted task back in the queue, and
#    the new start continues the folder.
#  - time limit: --signal=B:USR1@900 warns this script 15 minutes before --time runs out.
#    It asks modevo to checkpoint and stop (SIGINT), then requeues the task, so a run
#    longer than the partition's time limit goes on in pieces. Choose the warning longer
#    than one generation (see docs/cluster.md); override it with sbatch --signal=B:USR1@S.
#
#SBATCH --job-name=modevo
#SBATCH --cpus-per-task=2
#SBATCH --requeue
#SBATCH --open-mode=append
#SBATCH --signal=B:USR1@900
set -uo pipefail

if [ $# -lt 2 ]; then
  echo "usage: sbatch --array=0-N experiment.sbatch CONFIG OUTDIR [modevo run options]" >&2
  exit 1
fi
config=$1
out=$2
shift 2
MODEVO=${MODEVO:-modevo}
if ! command -v "$MODEVO" >/dev/null 2>&1; then
  echo "experiment.sbatch: modevo binary not found: $MODEVO (set MODEVO to its path on the nodes)" >&2
  exit 1
fi
threads=${SLURM_CPUS_PER_TASK:-1}

echo "modevo task ${SLURM_ARRAY_TASK_ID:-(no array)} of job ${SLURM_ARRAY_JOB_ID:-${SLURM_JOB_ID:-?}}" \
  "(job ${SLURM_JOB_ID:-?}, start $((${SLURM_RESTART_COUNT:-0} + 1))) on $(hostname) at $(date -u +%FT%TZ):" \
  "$MODEVO run --config $config --out $out --threads $threads $*"

child=
requeue=0
# shellcheck disable=SC2317 # (called by the traps below)
on_time_limit() {
  echo "experiment.sbatch: time limit near: asking modevo to checkpoint and stop, then requeueing"
  requeue=1
  if [ -n "$child" ]; then
    kill -INT "$child" 2>/dev/null
  fi
}
# scancel and preemption signal every process of the job, modevo included: it already
# has its SIGTERM, and a second one would make it quit without checkpointing. So the
# script only notes it and keeps waiting.
# shellcheck disable=SC2317
on_term() {
  echo "experiment.sbatch: SIGTERM: modevo checkpoints after its current generation"
}
trap on_time_limit USR1
trap on_term TERM

"$MODEVO" run --config "$config" --out "$out" --threads "$threads" "$@" &
child=$!
# A trapped signal interrupts `wait` (status > 128) while modevo still runs: wait again.
while :; do
  wait "$child"
  rc=$?
  if [ "$rc" -gt 128 ] && kill -0 "$child" 2>/dev/null; then
    continue
  fi
  break
done

case $rc in
  0) echo "experiment.sbatch: run finished at $(date -u +%FT%TZ)" ;;
  2)
    # modevo stopped after checkpointing (its exit code 2 = interrupted).
    if [ "$requeue" -eq 1 ]; then
      if scontrol requeue "${SLURM_JOB_ID}"; then
        echo "experiment.sbatch: checkpointed and requeued; the next start continues the run"
        exit 0
      fi
      echo "experiment.sbatch: checkpointed, but scontrol requeue failed: resubmit to continue" >&2
    else
      echo "experiment.sbatch: checkpointed and stopped; requeue or resubmit to continue"
    fi
    ;;
  *) echo "experiment.sbatch: modevo exited with status $rc" >&2 ;;
esac
exit "$rc"
