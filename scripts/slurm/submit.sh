#!/usr/bin/env bash
# Submits a modevo experiment to Slurm as a job array, one task per run:
#
#     scripts/slurm/submit.sh CONFIG OUTDIR [sbatch options] [-- modevo run options]
#
# CONFIG may also be a study file ([study] and [conditions.<name>], docs/study.md): then
# there is one task per condition × run (task k: condition k / runs, run k mod runs), and
# OUTDIR is the study folder.
#
# e.g. scripts/slurm/submit.sh configs/paper.toml /scratch/$USER/paper --time=2-00:00:00 --partition=cpu
#
# --array=0-(runs-1) comes from experiment.runs in CONFIG (25, modevo's default, when the
# key is absent), unless the sbatch options give --array themselves (--array=3,7 reruns
# two runs). Run folders go to OUTDIR/run_NNN, the tasks' logs to OUTDIR/slurm/. The array's
# job id is printed on stdout. Submitting again with the same OUTDIR continues unfinished
# runs (finished ones exit at once).
#
# MODEVO is the binary the tasks run (default: this checkout's release build, else modevo
# on PATH); it must be reachable at the same path on the compute nodes, as must CONFIG and
# OUTDIR (a shared file system).
set -euo pipefail

die() {
  echo "submit: $*" >&2
  exit 1
}

[ $# -ge 2 ] || die "usage: $0 CONFIG OUTDIR [sbatch options] [-- modevo run options]"
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
root=$(cd "$here/../.." && pwd)
[ -f "$1" ] || die "config $1 not found"
config=$(realpath "$1")
mkdir -p "$2/slurm" || die "cannot create $2/slurm"
out=$(realpath "$2")
shift 2

sbatch_args=()
modevo_args=()
while [ $# -gt 0 ]; do
  if [ "$1" = "--" ]; then
    shift
    modevo_args=("$@")
    break
  fi
  sbatch_args+=("$1")
  shift
done

# experiment.runs from the [experiment] table (the config is TOML; comments allowed).
runs=$(awk '
  /^[[:space:]]*\[/ { t = $0; sub(/#.*/, "", t); gsub(/[[:space:]]/, "", t); next }
  t == "[experiment]" && /^[[:space:]]*runs[[:space:]]*=/ {
    v = $0; sub(/#.*/, "", v); sub(/^[^=]*=/, "", v); gsub(/[[:space:]]/, "", v); print v; exit
  }' "$config")
runs=${runs:-25}
if ! [[ $runs =~ ^[0-9]+$ ]] || [ "$runs" -lt 1 ]; then
  die "experiment.runs in $config is not a positive whole number: $runs"
fi
# A study: study.runs × the number of [conditions.<name>] tables.
if grep -Eq '^[[:space:]]*\[study\][[:space:]]*(#.*)?$' "$config"; then
  per=$(awk '
    /^[[:space:]]*\[/ { t = $0; sub(/#.*/, "", t); gsub(/[[:space:]]/, "", t); next }
    t == "[study]" && /^[[:space:]]*runs[[:space:]]*=/ {
      v = $0; sub(/#.*/, "", v); sub(/^[^=]*=/, "", v); gsub(/[[:space:]]/, "", v); print v; exit
    }' "$config")
  conditions=$(grep -Eo '^[[:space:]]*\[conditions\.[A-Za-z0-9_-]+' "$config" | sed 's/.*\[conditions\.//' | sort -u | wc -l)
  if ! [[ ${per:-} =~ ^[0-9]+$ ]] || [ "$per" -lt 1 ] || [ "$conditions" -lt 1 ]; then
    die "$config: a study needs study.runs ≥ 1 and at least one [conditions.<name>] table"
  fi
  runs=$((per * conditions))
fi

array=(--array="0-$((runs - 1))")
what="runs 0-$((runs - 1))"
for a in "${sbatch_args[@]}"; do
  case $a in
    --array | --array=* | -a | -a*)
      array=()
      what="the runs of your $a"
      ;;
  esac
done

if [ -z "${MODEVO:-}" ]; then
  built=${CARGO_TARGET_DIR:-$root/target}/release/modevo
  if [ -x "$built" ]; then
    MODEVO=$built
  else
    MODEVO=$(command -v modevo) || die "no modevo binary: build it (make build) or set MODEVO"
  fi
fi
MODEVO=$(realpath "$MODEVO")
[ -x "$MODEVO" ] || die "MODEVO=$MODEVO is not an executable"
command -v sbatch >/dev/null || die "sbatch not found: is this a Slurm login node?"

job=$(sbatch --parsable \
  "${array[@]}" \
  --job-name="modevo-$(basename "$out")" \
  --chdir="$out" \
  --output="$out/slurm/%x_%A_%a.out" \
  --export="ALL,MODEVO=$MODEVO" \
  "${sbatch_args[@]}" \
  "$here/experiment.sbatch" "$config" "$out" "${modevo_args[@]}")
job=${job%%;*}
echo "submit: job array $job: $what of $config into $out" >&2
echo "submit: follow it with: squeue -j $job; $MODEVO status $out" >&2
echo "$job"
