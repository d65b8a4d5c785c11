#!/usr/bin/env bash
# One-command benchmark of airgem against a SciPy peer (issue 13).
#
#   scripts/bench.sh [SHOTS]        # SHOTS for the in-memory runs (default 200000)
#
# 1. builds the release binary and the core benchmark example;
# 2. in memory (crates/core/examples/bench.rs): shots/s of the scalar path and of
#    every SIMD lane layout this CPU has, on 1 thread and on all threads, at
#    experiments/sweep.json's settings (lagrange, rtol = atol = 1e-10, all 7
#    components perturbed, relative sigma 1e-4); RHS evaluations per shot, ns per
#    RHS evaluation and the overhead ratio;
# 3. the SciPy peer (scripts/peers/scipy_shot.py: solve_ivp DOP853 with a terminal
#    event, one solve per shot) on the first PEER_SHOTS of the same sample, after
#    checking it against `airgem shot --json` on 5 task vectors (to 1e-8 m). Needs
#    python3; numpy and scipy are installed from PyPI into target/peer-venv if
#    missing. Without python3 the peer rows are skipped;
# 4. `airgem run` of sweep.json (110,000 shots, Parquet written) on 1 thread and on
#    all threads;
# 5. prints the table.
set -euo pipefail
cd "$(dirname "$0")/.."
SHOTS=${1:-200000}
PEER_SHOTS=${PEER_SHOTS:-300}
TARGET=${CARGO_TARGET_DIR:-target}
THREADS=$(nproc)
TMP=$(mktemp -d)
trap 'rm -rf "$TMP"' EXIT

echo "building (release)..." >&2
cargo build --release -q -p airgem-runner --bin airgem
cargo build --release -q -p airgem-core --example bench
AIRGEM="$TARGET/release/airgem"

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

echo "airgem run experiments/sweep.json (Parquet)..." >&2
sed 's/"name": "sweep"/"name": "bench-sweep"/' experiments/sweep.json > "$TMP/sweep.json"
run_rate() {
  local t0 t1
  t0=$(date +%s.%N)
  "$AIRGEM" run "$TMP/sweep.json" --out "$TMP/out-$1" --threads "$1" --quiet --no-report > /dev/null
  t1=$(date +%s.%N)
  awk -v a="$t0" -v b="$t1" 'BEGIN { printf "%.0f", 110000 / (b - a) }'
}
RUN1=$(run_rate 1)
RUNN=$(run_rate "$THREADS")

C="$TMP/core.txt"
BEST=$(get best_width "$C")
row() { printf '| %-58s | %14s |\n' "$1" "$2"; }
echo
echo "machine: $(lscpu | sed -n 's/^Model name: *//p'), $THREADS threads; $(date -u +%Y-%m-%d)"
echo
row "measurement" "value"
row "---" "---:"
if [ -n "$PY" ]; then
  PEER=$(get scipy_rate "$TMP/peer.txt")
  row "SciPy peer, 1 core (shots/s)" "$PEER"
  row "SciPy peer vs airgem, max abs y_final diff (m)" "$(get scipy_max_diff "$TMP/peer.txt")"
fi
row "airgem scalar, 1 thread, in memory (shots/s)" "$(get scalar_1t "$C")"
row "airgem scalar, $THREADS threads, in memory (shots/s)" "$(get scalar_all "$C")"
for w in avx2x4 avx2x8 avx512x8 avx512x16; do
  v1=$(get "${w}_1t" "$C")
  [ -n "$v1" ] || continue
  row "airgem SIMD $w, 1 thread, in memory (shots/s)" "$v1"
  row "airgem SIMD $w, $THREADS threads, in memory (shots/s)" "$(get "${w}_all" "$C")"
done
row "airgem run sweep.json, 1 thread, Parquet (shots/s)" "$RUN1"
row "airgem run sweep.json, $THREADS threads, Parquet (shots/s)" "$RUNN"
if [ -n "$PY" ]; then
  row "per-core ratio, airgem scalar / SciPy" "$(awk -v a="$(get scalar_1t "$C")" -v b="$PEER" 'BEGIN { printf "%.0f", a / b }')"
  row "per-core ratio, airgem SIMD $BEST / SciPy" "$(awk -v a="$(get "${BEST}_1t" "$C")" -v b="$PEER" 'BEGIN { printf "%.0f", a / b }')"
fi
row "RHS evaluations per shot" "$(get rhs_per_shot "$C")"
row "ns per RHS evaluation (scalar)" "$(get ns_per_rhs "$C")"
row "overhead ratio, scalar: time per shot / (RHS evals x ns per RHS)" "$(get overhead_scalar "$C")"
if [ -n "$PY" ]; then
  echo
  cat "$TMP/check.txt"
fi
