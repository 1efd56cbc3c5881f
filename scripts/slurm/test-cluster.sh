#!/usr/bin/env bash
# The Slurm scale-out end to end, on a real single-host Slurm (scripts/slurm/local-cluster.sh):
#
#  1. a 3-task job array of tests/cluster/tiny.toml, submitted with submit.sh, leaves three
#     complete run folders; task 1's folder equals `modevo run --array-index 1` run here
#     (array index → run folder and seed); `modevo status` (and `modevo report`, where this
#     tree has it) read them;
#  2. interruptions resume to the same result as an uninterrupted run:
#     - `scontrol requeue` of a running task (SIGTERM as for preemption or scancel, back to
#       the queue, started again by Slurm),
#     - the time-limit warning (SIGUSR1 to the batch script, as --signal=B:USR1@900 sends):
#       modevo checkpoints and stops, the script requeues the task itself;
#     both compared with runs made here: generations.csv without wall_time_s,
#     fronts.jsonl, final_front.json, final_population.json, checkpoint.json;
#  3. a study (docs/study.md) of 2 conditions × 2 runs submitted as one 4-task array: every
#     condition's run folders complete, task 3 equal to `modevo study --array-index 3` run here,
#     `modevo status` and `modevo compare` read the study folder.
#
# Installs Debian's slurmd, slurmctld, slurm-client and munge if missing (root needed, as
# for slurmd). Every wait has a deadline; the daemons are stopped on exit, whatever
# happens. About a minute once modevo is built. `make test-cluster` runs it.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/../.."
ROOT=$PWD
CARGO=${CARGO:-cargo}
TARGET=${CARGO_TARGET_DIR:-$ROOT/target}
CONFIG=$ROOT/tests/cluster/tiny.toml
LONG_CONFIG=$ROOT/tests/cluster/interrupt.toml # the interrupted runs: slower generations
LONG=40                                        # generations of the interrupted runs
START=$SECONDS

log() { echo "test-cluster [$((SECONDS - START))s]: $*"; }
fail() {
  echo "test-cluster: FAIL: $*" >&2
  exit 1
}

# --- packages -------------------------------------------------------------------------
[ "$(id -u)" -eq 0 ] || fail "needs root (slurmd runs jobs as their owner; packages are installed with apt)"
pkgs=(slurmd slurmctld slurm-client munge)
missing=()
for p in "${pkgs[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  log "installing ${missing[*]}"
  DEBIAN_FRONTEND=noninteractive apt-get update -qq
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi
bash scripts/install-deps.sh

# --- modevo ---------------------------------------------------------------------------
log "building modevo (release)"
"$CARGO" build --release --quiet
WORK=$(mktemp -d /tmp/modevo-cluster-test.XXXXXX)
mkdir -p "$WORK/bin"
# A private copy: a build in a shared target folder can't swap it under the running jobs.
cp "$TARGET/release/modevo" "$WORK/bin/modevo"
export MODEVO=$WORK/bin/modevo
"$MODEVO" status --help >/dev/null 2>&1 || fail "$TARGET/release/modevo has no status command (built from another tree?)"

# --- the cluster ----------------------------------------------------------------------
listening() { (: </dev/tcp/127.0.0.1/"$1") 2>/dev/null; }
port=${MODEVO_SLURMCTLD_PORT:-16817}
while listening "$port" || listening $((port + 1)); do
  port=$((port + 2))
  [ "$port" -lt 16917 ] || fail "no two free ports in 16817..16917 for slurmctld and slurmd"
done
export MODEVO_SLURM_DIR=$WORK/slurm MODEVO_SLURMCTLD_PORT=$port MODEVO_SLURMD_PORT=$((port + 1))
export SLURM_CONF=$MODEVO_SLURM_DIR/slurm.conf

ok=0
cleanup() {
  scripts/slurm/local-cluster.sh stop >/dev/null || true
  if [ "$ok" -eq 1 ]; then
    rm -rf "$WORK"
  else
    echo "test-cluster: kept $WORK (run folders, job logs in */slurm/, daemon logs in slurm/log/)" >&2
  fi
}
trap cleanup EXIT
trap 'exit 130' INT
trap 'exit 143' TERM
log "starting Slurm in $MODEVO_SLURM_DIR (ports $port, $((port + 1)))"
scripts/slurm/local-cluster.sh start

# Waits until job $1 has left the queue, at most $2 seconds.
wait_gone() {
  local job=$1 deadline=$((SECONDS + $2))
  while [ -n "$(squeue -h -j "$job" 2>/dev/null)" ]; do
    [ $SECONDS -lt $deadline ] || {
      squeue
      fail "job $job still queued after $2 s"
    }
    sleep 1
  done
}

# Every task of job $1 ended COMPLETED with exit code 0, and there are $2 tasks.
check_completed() {
  local job=$1 n=$2 lines
  lines=$(scontrol -o show job "$job")
  [ "$(grep -c . <<<"$lines")" -eq "$n" ] || fail "job $job: expected $n tasks: $lines"
  if grep -v 'JobState=COMPLETED' <<<"$lines" | grep -q . || grep -v 'ExitCode=0:0' <<<"$lines" | grep -q .; then
    fail "job $job did not complete cleanly: $(grep -o 'JobId=[^ ]*\|JobState=[^ ]*\|ExitCode=[^ ]*' <<<"$lines" | tr '\n' ' ')"
  fi
}

# The results of run folder $1 that must not depend on interruptions or machines.
same_results() {
  local a=$1 b=$2 f
  # Column 13 is wall_time_s; the run counts after it are deterministic.
  diff <(cut -d, -f1-12,14- "$a/generations.csv") <(cut -d, -f1-12,14- "$b/generations.csv") >/dev/null ||
    fail "generations.csv differs (wall_time_s aside): $a vs $b"
  for f in fronts.jsonl final_front.json final_population.json checkpoint.json; do
    cmp -s "$a/$f" "$b/$f" || fail "$f differs: $a vs $b"
  done
}

# --- 1. a job array -------------------------------------------------------------------
log "1. submitting a 3-task array of $CONFIG"
job=$(scripts/slurm/submit.sh "$CONFIG" "$WORK/array" --cpus-per-task=1)
"$MODEVO" run --config "$CONFIG" --out "$WORK/ref" --array-index 1 --quiet >/dev/null
wait_gone "$job" 180
check_completed "$job" 3
for i in 0 1 2; do
  d=$WORK/array/run_00$i
  for f in run.json config.toml generations.csv fronts.jsonl checkpoint.json final_front.json \
    final_population.json robots/front_00/robot.xml; do
    [ -s "$d/$f" ] || fail "$d/$f is missing or empty"
  done
  grep -q "\"run_index\": $i," "$d/run.json" || fail "$d/run.json is not run $i"
  [ "$(($(wc -l <"$d/generations.csv") - 1))" -eq 5 ] || fail "$d/generations.csv should have generations 0..4"
  log "   task $i: $(grep -c . "$WORK/array/slurm/"*_"$i".out) log lines, run folder complete"
done
same_results "$WORK/array/run_001" "$WORK/ref/run_001"
log "   task 1's folder equals a run of --array-index 1 made outside Slurm"
"$MODEVO" status "$WORK/array" | tee "$WORK/status.txt"
grep -q "^3 of 3 runs finished; 12/12 generations" "$WORK/status.txt" || fail "modevo status does not say 3 of 3 finished"
"$MODEVO" status --json "$WORK/array" >"$WORK/status.json"
grep -q '"finished": 3,' "$WORK/status.json" || fail "modevo status --json: $(cat "$WORK/status.json")"
if "$MODEVO" report --help >/dev/null 2>&1; then
  "$MODEVO" report "$WORK"/array/run_* --out "$WORK/report" >"$WORK/report.txt" || fail "modevo report over the array's folders failed"
  log "   modevo report over the three run folders: ok ($(wc -l <"$WORK/report.txt") lines)"
else
  log "   (this tree has no modevo report yet: checked modevo status only)"
fi

# --- 2. interruptions -----------------------------------------------------------------
# Waits until run folder $1 has generation $2 done, at most 120 s, and gives the task's
# job id ($3: the array); fails if the task ended before (or just after) it got there,
# since then there is nothing left to interrupt.
wait_generation() {
  local csv=$1/generations.csv deadline=$((SECONDS + 120))
  until [ -f "$csv" ] && [ "$(($(wc -l <"$csv") - 1))" -gt "$2" ]; do
    [ $SECONDS -lt $deadline ] || fail "$1 did not reach generation $2 in 120 s"
    [ -n "$(squeue -h -j "$3" 2>/dev/null)" ] || fail "job $3 ended before generation $2 of $1"
    sleep 0.1
  done
  task=$(squeue -h -j "$3" -o %A 2>/dev/null)
  [ -n "$task" ] || fail "job $3 finished all of $1 before it could be interrupted: $(tail -3 "$1/generations.csv")"
}
# One run at a time, each signalled as soon as it has 3 generations: two runs side by side
# on the two cores let the second finish while the test waited on the first.
log "2. interrupting two runs of $LONG generations mid-run"
out=$WORK/interrupt
jr=$(scripts/slurm/submit.sh "$LONG_CONFIG" "$out" --cpus-per-task=1 --array=1 -- --generations "$LONG")
wait_generation "$out/run_001" 3 "$jr"
scontrol requeue "$task"
log "   run 1: scontrol requeue after generation 3 (SIGTERM, back to the queue)"
jt=$(scripts/slurm/submit.sh "$LONG_CONFIG" "$out" --cpus-per-task=1 --array=2 -- --generations "$LONG")
wait_generation "$out/run_002" 3 "$jt"
scancel --batch --signal=USR1 "$task"
log "   run 2: time-limit warning (SIGUSR1 to the batch script) after generation 3"
for i in 1 2; do
  "$MODEVO" run --config "$LONG_CONFIG" --out "$WORK/ref-long" --array-index "$i" --generations "$LONG" --quiet >/dev/null
done
wait_gone "$jr" 240
wait_gone "$jt" 240
for j in "$jr" "$jt"; do
  check_completed "$j" 1
  scontrol -o show job "$j" | grep -q 'Restarts=1 ' || fail "job $j was not restarted once: $(scontrol -o show job "$j")"
done
for i in 1 2; do
  logf=$(ls "$out"/slurm/*_"$i".out)
  g=$(sed -n 's/.*: continuing from generation \([0-9]*\)$/\1/p' "$logf" | head -1)
  if [ -z "$g" ] || [ "$g" -ge "$LONG" ]; then
    fail "run $i did not continue from a mid-run checkpoint: $(cat "$logf")"
  fi
  same_results "$out/run_00$i" "$WORK/ref-long/run_00$i"
  log "   run $i: continued from generation $g after $(grep -c '^modevo task' "$logf") starts; results identical to an uninterrupted run"
done
grep -q "time limit near" "$out"/slurm/*_2.out || fail "run 2's log has no time-limit message"
grep -q "checkpointed and requeued" "$out"/slurm/*_2.out || fail "run 2 did not requeue itself"
"$MODEVO" status "$out" | tail -1

# --- 3. a study ------------------------------------------------------------------------
log "3. a study of 2 conditions × 2 runs as one array"
study=$WORK/study.toml
cat >"$study" <<EOS
[study]
name = "cluster"
base = "$CONFIG"
runs = 2

[conditions.paper]

[conditions.blind.task]
kind = "damage_blind"
EOS
js=$(scripts/slurm/submit.sh "$study" "$WORK/study" --cpus-per-task=1)
"$MODEVO" study "$study" --out "$WORK/study-ref" --array-index 3 --quiet >/dev/null
wait_gone "$js" 180
check_completed "$js" 4
for d in blind/run_000 blind/run_001 paper/run_000 paper/run_001; do
  [ -s "$WORK/study/$d/final_front.json" ] || fail "study task for $d left no final front"
done
same_results "$WORK/study/paper/run_001" "$WORK/study-ref/paper/run_001"
"$MODEVO" status "$WORK/study" | tee "$WORK/study-status.txt" | tail -1
grep -q "^4 of 4 runs finished" "$WORK/study-status.txt" || fail "modevo status of the study: $(cat "$WORK/study-status.txt")"
"$MODEVO" compare "$WORK/study" --no-held-out >/dev/null || fail "modevo compare of the study failed"
log "   4 tasks, one per condition × run; task 3 equals the study's task 3 made outside Slurm; compare ok"

ok=1
log "PASS"
