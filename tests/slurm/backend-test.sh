#!/usr/bin/env bash
# The Slurm backend against a real single-node Slurm on this machine (tests/slurm/local-cluster.sh):
#  1. a reduced paper_lab (6 trials a cell, 8 array tasks a wave) on --backend slurm gives every
#     result file byte for byte as the local backend does (manifest.json, the run's log of
#     command and wall time, aside);
#  2. an array task cancelled mid-run (scancel) is resubmitted, and the results are unchanged;
#  3. a coordinator killed mid-run (SIGKILL) is completed by --resume without resubmitting a
#     batch whose result was already written, and the results are unchanged.
# Starts the cluster and stops it on exit. Needs root. Runs the rover-opt that `cargo test` builds
# (opt-level 2, see Cargo.toml): CI has just built it, and a release build would add minutes.
set -euo pipefail
cd "$(dirname "$0")/../.."
repo=$(pwd)
cluster=tests/slurm/local-cluster.sh

fail() { echo "slurm backend test: FAILED: $*" >&2; exit 1; }

$cluster start
tmp=$(mktemp -d)
trap '$cluster stop; rm -rf "$tmp"' EXIT

# A no-op after `cargo test`; the binary it leaves is the one the tests ran.
cargo test --locked --no-run --quiet
bin=${CARGO_TARGET_DIR:-$repo/target}/debug/rover-opt

# The reduced study: absolute paths to its calibration and field cells, 6 trials a cell, and
# batches of 12 trials (8 array tasks a case table). The fault tests run a copy on the gravel
# cells alone (4 tasks a case table) whose tasks run one at a time, so that a wave lasts long
# enough to be interfered with.
study=$tmp/paper_lab_ci.toml
sed -e "s|\"\.\./results/|\"$repo/results/|" -e "s|\"field/|\"$repo/studies/field/|" \
    -e 's|^trials = 30|trials = 6|' -e 's|^dir = .*|dir = "results"|' \
    studies/paper_lab.toml > "$study"
printf '\n[backend]\ntrials_per_task = 12\n' >> "$study"
serial=$tmp/paper_lab_ci_serial.toml
{ sed 's|^terrains = \["gravel", "brick"\]|terrains = ["gravel"]|' "$study"; echo "tasks_per_array = 1"; } > "$serial"
grep -q '^terrains = \["gravel"\]$' "$serial" || fail "the serial study kept both terrains"

same() { # local dir, slurm dir
    local n=0
    for f in "$1"/*; do
        b=$(basename "$f")
        [ "$b" = manifest.json ] && continue
        cmp -s "$f" "$2/$b" || fail "$2/$b differs from the local run's"
        n=$((n + 1))
    done
    [ "$n" -ge 5 ] || fail "only $n result files in $1"
    [ -z "$(ls "$2"/.slurm 2>/dev/null)" ] || fail "$2/.slurm left behind"
}

t0=$(date +%s.%N)
"$bin" study "$study" --out "$tmp/local" >/dev/null 2>&1
"$bin" robustness --study "$study" --out "$tmp/local" >/dev/null 2>&1
t1=$(date +%s.%N)
"$bin" study "$study" --out "$tmp/slurm" --backend slurm >/dev/null 2>"$tmp/slurm.err"
"$bin" robustness --study "$study" --out "$tmp/slurm" --backend slurm >/dev/null 2>>"$tmp/slurm.err"
t2=$(date +%s.%N)
same "$tmp/local" "$tmp/slurm"
"$bin" study "$serial" --out "$tmp/local-serial" >/dev/null 2>&1
grep -q "submitted batches 0-7 as job" "$tmp/slurm.err" || fail "no 8-task array: $(cat "$tmp/slurm.err")"
echo "slurm backend: byte-identical to local; wall $(awk "BEGIN {printf \"%.1f\", $t2 - $t1}") s on Slurm, $(awk "BEGIN {printf \"%.1f\", $t1 - $t0}") s local"

# 2. Cancel a running task: it is resubmitted.
"$bin" study "$serial" --out "$tmp/cancel" --backend slurm >/dev/null 2>"$tmp/cancel.err" &
coord=$!
task=""
for _ in $(seq 300); do
    task=$(squeue -h -n rover-opt -t R -o %i | head -1)
    [ -n "$task" ] && break
    sleep 0.1
done
[ -n "$task" ] || fail "no running array task to cancel"
scancel "$task"
wait $coord || fail "the run with a cancelled task failed: $(cat "$tmp/cancel.err")"
grep -q "attempt 2 of" "$tmp/cancel.err" || fail "cancelled task $task not resubmitted: $(cat "$tmp/cancel.err")"
same "$tmp/local-serial" "$tmp/cancel"
echo "slurm backend: task $task cancelled, resubmitted, results byte-identical"

# 3. Kill the coordinator once two batches are done; --resume finishes without redoing them.
"$bin" study "$serial" --out "$tmp/killed" --backend slurm >/dev/null 2>"$tmp/killed.err" &
coord=$!
for _ in $(seq 600); do
    [ "$(ls "$tmp"/killed/.slurm/wave-*/result-*.json 2>/dev/null | wc -l)" -ge 2 ] && break
    sleep 0.1
done
kill -9 $coord
wait $coord 2>/dev/null || true
done_before=$(ls "$tmp"/killed/.slurm/wave-*/result-*.json | sed 's/.*result-0*\([0-9]\)/\1/; s/\.json//' | sort -n)
[ "$(echo "$done_before" | wc -l)" -ge 2 ] || fail "coordinator killed before two batches were done"
# Let the orphaned job run on a little, as it would while a coordinator is restarted.
"$bin" study "$serial" --out "$tmp/killed" --backend slurm --resume >/dev/null 2>"$tmp/resume.err" \
    || fail "--resume failed: $(cat "$tmp/resume.err")"
grep -q "resumed, " "$tmp/resume.err" || fail "the resumed run found nothing: $(cat "$tmp/resume.err")"
for line in $(grep -o "submitted batches [0-9,-]*" "$tmp/resume.err" | awk '{print $3}'); do
    for part in ${line//,/ }; do
        lo=${part%-*}; hi=${part#*-}
        for i in $(seq "$lo" "$hi"); do
            if echo "$done_before" | grep -qx "$i"; then
                fail "--resume resubmitted batch $i, done before the kill"
            fi
        done
    done
done
same "$tmp/local-serial" "$tmp/killed"
echo "slurm backend: coordinator killed after $(echo "$done_before" | wc -l) batches; --resume redid none, results byte-identical"
