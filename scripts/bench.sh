#!/usr/bin/env bash
# One-command benchmark of airgem against a SciPy peer (issue 13).
#
#   scripts/bench.sh [SHOTS]        # SHOTS for the in-memory runs (default 200000)
#
# Environment: PEER_SHOTS (SciPy shots, default 300), RUNS (repetitions of each
# `airgem run`, default 5), RUN_SHOTS (shots per level of the `airgem run`
# manifest, default 10000 as in experiments/sweep.json).
#
# 1. builds the release binary and the core benchmark example;
# 2. in memory (crates/core/examples/bench.rs): shots/s of the scalar path and of
#    every other lane layout this CPU has (the portable ones and the x86-64 SIMD
#    ones), on 1 thread and on all threads, at experiments/sweep.json's settings
#    (lagrange, rtol = atol = 1e-10, all 7 components perturbed, relative sigma
#    1e-4); RHS evaluations per shot, ns per RHS evaluation and the overhead
#    ratio;
# 3. the SciPy peer (scripts/peers/scipy_shot.py: solve_ivp DOP853 with a terminal
#    event, one solve per shot) on the first PEER_SHOTS of the same sample, after
#    checking it against `airgem shot --json` on 5 task vectors (to 1e-8 m). Needs
#    python3; numpy and scipy are installed from PyPI into the target folder's
#    peer-venv if missing. Without python3 the peer rows are skipped;
# 4. `airgem run` of sweep.json (11 levels x RUN_SHOTS shots, Parquet and digests
#    written, --quiet --no-report) RUNS times on 1 thread and RUNS times on all
#    threads, each into a fresh folder; the rate is the one `airgem run` prints
#    (shots over the wall time of computing and writing the part files); in the
#    same rotation, `airgem run` of experiments/inter-trial.json on all threads
#    (200,000 closed-loop trials; issue 11's throughput check: trials/s over the
#    sweep's shots/s);
# 5. prints the table, with the machine and how busy it was.
set -euo pipefail
cd "$(dirname "$0")/.."
SHOTS=${1:-200000}
PEER_SHOTS=${PEER_SHOTS:-300}
RUNS=${RUNS:-5}
RUN_SHOTS=${RUN_SHOTS:-10000}
TARGET=${CARGO_TARGET_DIR:-target}
THREADS=$(nproc)
TMP=$(mktemp -d)
trap 'rm -rf "$TMP"' EXIT
busy() { echo "load average $(cut -d' ' -f1-3 /proc/loadavg), $(ps -e -o comm= | grep -c '^rustc$' || true) rustc processes"; }

echo "building (release)..." >&2
cargo build --release -q -p airgem-runner --bin airgem
cargo build --release -q -p airgem-core --example bench
AIRGEM="$TARGET/release/airgem"
BUSY_START=$(busy)

echo "in-memory runs ($SHOTS shots)..." >&2
"$TARGET/release/examples/bench" --shots "$SHOTS" --sample "$TMP/sample.csv" "$PEER_SHOTS" > "$TMP/core.txt"
get() { awk -v k="$1" '$1 == k { print $2 }' "$2"; }

PY=""
if command -v python3 > /dev/null; then
  if python3 -c 'import numpy, scipy' 2> /dev/null; then
    PY=python3
  else
    VENV="$TARGET/peer-venv"
    if [ ! -x "$VENV/bin/python" ] || ! "$VENV/bin/python" -c 'import numpy, scipy' 2> /dev/null; then
      echo "installing numpy and scipy into $VENV..." >&2
      python3 -m venv "$VENV" && "$VENV/bin/pip" install -q -r scripts/peers/requirements.txt >&2 || true
    fi
    "$VENV/bin/python" -c 'import numpy, scipy' 2> /dev/null && PY="$VENV/bin/python"
  fi
fi
if [ -n "$PY" ]; then
  echo "SciPy peer ($PEER_SHOTS shots)..." >&2
  "$PY" scripts/peers/scipy_shot.py check "$AIRGEM" > "$TMP/check.txt"
  "$PY" scripts/peers/scipy_shot.py bench "$TMP/sample.csv" "$PEER_SHOTS" > "$TMP/peer.txt"
fi

echo "airgem run experiments/sweep.json (Parquet), $RUNS x 1 thread and $RUNS x $THREADS threads..." >&2
sed -e 's/"name": "sweep"/"name": "bench-sweep"/' -e "s/\"shots\": 10000/\"shots\": $RUN_SHOTS/" \
  experiments/sweep.json > "$TMP/sweep.json"
RUN_TOTAL=$((11 * RUN_SHOTS))
# The shots/s that `airgem run` prints, once per run, into $TMP/run-THREADS.txt.
# Runs of 1 and of all threads alternate, so a change in load hits both alike.
# experiments/inter-trial.json (5 controllers x 40 sequences x 1000 trials,
# closed-loop, Parquet) runs in the same rotation on all threads.
# Each run's CPU time (user + system, summary included) goes into
# $TMP/cpu-THREADS.txt as microseconds per shot. The same rotation runs two
# 1-thread runs at once, in two processes: their summed shots/s is what the
# machine gives two jobs that share nothing, the yardstick for the scaling of
# one run over its threads.
TIMEFORMAT='%U %S'
rate_of() { sed -n 's/.* s (\([0-9]*\) shots\/s).*/\1/p'; }
for i in $(seq "$RUNS"); do
  for t in 1 "$THREADS"; do
    { time "$AIRGEM" run "$TMP/sweep.json" --out "$TMP/out-$t-$i" --threads "$t" --quiet --no-report \
      | rate_of >> "$TMP/run-$t.txt"; } 2> "$TMP/time.txt"
    tail -n 1 "$TMP/time.txt" | awk -v n="$RUN_TOTAL" '{ printf "%.3f\n", ($1 + $2) * 1e6 / n }' >> "$TMP/cpu-$t.txt"
  done
  "$AIRGEM" run "$TMP/sweep.json" --out "$TMP/pair-a-$i" --threads 1 --quiet --no-report | rate_of > "$TMP/pair-a.txt" &
  "$AIRGEM" run "$TMP/sweep.json" --out "$TMP/pair-b-$i" --threads 1 --quiet --no-report | rate_of > "$TMP/pair-b.txt"
  wait
  echo $(($(cat "$TMP/pair-a.txt") + $(cat "$TMP/pair-b.txt"))) >> "$TMP/pair.txt"
  rm -rf "$TMP/out-1-$i" "$TMP/out-$THREADS-$i" "$TMP/pair-a-$i" "$TMP/pair-b-$i"
  "$AIRGEM" run experiments/inter-trial.json --out "$TMP/trials-$i" --threads "$THREADS" --quiet --no-report \
    | sed -n 's/.* s (\([0-9]*\) trials\/s).*/\1/p' >> "$TMP/trials.txt"
done
# median and (min-max) of a file of numbers
stats() { sort -n "$1" | awk '{ v[NR] = $1 } END { m = (NR % 2) ? v[(NR + 1) / 2] : (v[NR / 2] + v[NR / 2 + 1]) / 2; printf "%.0f (%.0f-%.0f)", m, v[1], v[NR] }'; }
median() { stats "$1" | cut -d' ' -f1; }
BUSY_END=$(busy)

C="$TMP/core.txt"
BEST=$(get best_width "$C")
row() { printf '| %-66s | %20s |\n' "$1" "$2"; }
echo
echo "machine: $(lscpu | sed -n 's/^Model name: *//p'), $THREADS cores; $(date -u +%Y-%m-%d); commit $(git rev-parse --short HEAD 2> /dev/null || echo '?')"
echo "busy: at start $BUSY_START; at end $BUSY_END"
echo
row "measurement" "value"
row "---" "---:"
if [ -n "$PY" ]; then
  PEER=$(get scipy_rate "$TMP/peer.txt")
  row "SciPy peer, 1 core (shots/s)" "$PEER"
  row "SciPy peer vs airgem, max abs y_final diff (m)" "$(get scipy_max_diff "$TMP/peer.txt")"
fi
for w in $(get widths "$C" | tr ',' ' '); do
  row "airgem $w, 1 thread, in memory (shots/s)" "$(get "${w}_1t" "$C")"
  row "airgem $w, $THREADS threads, in memory (shots/s)" "$(get "${w}_all" "$C")"
done
row "airgem run sweep.json ($RUN_TOTAL shots), 1 thread, Parquet (shots/s, median (min-max) of $RUNS)" "$(stats "$TMP/run-1.txt")"
row "airgem run sweep.json ($RUN_TOTAL shots), $THREADS threads, Parquet (shots/s, median (min-max) of $RUNS)" "$(stats "$TMP/run-$THREADS.txt")"
row "two airgem runs of sweep.json at once, 1 thread each, summed (shots/s, median (min-max) of $RUNS)" "$(stats "$TMP/pair.txt")"
row "CPU time per shot, airgem run 1 thread (us, user + system, summary included, median)" "$(sort -n "$TMP/cpu-1.txt" | awk '{ v[NR] = $1 } END { print v[int((NR + 1) / 2)] }')"
row "CPU time per shot, airgem run $THREADS threads (us, user + system, summary included, median)" "$(sort -n "$TMP/cpu-$THREADS.txt" | awk '{ v[NR] = $1 } END { print v[int((NR + 1) / 2)] }')"
row "airgem run inter-trial.json (200000 trials), $THREADS threads, Parquet (trials/s, median (min-max) of $RUNS)" "$(stats "$TMP/trials.txt")"
row "trials/s over the sweep's shots/s, $THREADS threads (medians)" "$(awk -v a="$(median "$TMP/trials.txt")" -v b="$(median "$TMP/run-$THREADS.txt")" 'BEGIN { printf "%.2f", a / b }')"
row "airgem run, $THREADS threads / 1 thread (medians)" "$(awk -v a="$(median "$TMP/run-$THREADS.txt")" -v b="$(median "$TMP/run-1.txt")" 'BEGIN { printf "%.2f", a / b }')"
row "airgem run, two 1-thread runs at once / one 1-thread run (medians)" "$(awk -v a="$(median "$TMP/pair.txt")" -v b="$(median "$TMP/run-1.txt")" 'BEGIN { printf "%.2f", a / b }')"
if [ -n "$PY" ]; then
  row "per-core ratio, airgem scalar / SciPy" "$(awk -v a="$(get scalar_1t "$C")" -v b="$PEER" 'BEGIN { printf "%.0f", a / b }')"
  row "per-core ratio, airgem $BEST (the layout picked at run time) / SciPy" "$(awk -v a="$(get "${BEST}_1t" "$C")" -v b="$PEER" 'BEGIN { printf "%.0f", a / b }')"
  row "per-core ratio, airgem run 1 thread (Parquet) / SciPy" "$(awk -v a="$(median "$TMP/run-1.txt")" -v b="$PEER" 'BEGIN { printf "%.0f", a / b }')"
fi
row "RHS evaluations per shot" "$(get rhs_per_shot "$C")"
row "ns per RHS evaluation (scalar)" "$(get ns_per_rhs "$C")"
row "overhead ratio, scalar: time per shot / (RHS evals x ns per RHS)" "$(get overhead_scalar "$C")"
if [ -n "$PY" ]; then
  echo
  cat "$TMP/check.txt"
fi
