#!/usr/bin/env bash
# Peak resident memory of `airgem run` (2 threads), `airgem summarize` and
# `airgem report` against the number of shots in one level.
#
#   scripts/bench_memory.sh [SHOTS ...]      (default: 100000 1000000 10000000)
#
# Uses the release binary (built if missing) and GNU time's "Maximum resident
# set size". The manifest has experiments/sweep.json's settings (lagrange,
# kappa_a solved for y_T = 7 m, all seven components perturbed, relative
# sigma 1e-4, rtol 1e-10) with one level. Prints a Markdown table. This is a
# benchmark, not a test: nothing is asserted.
set -euo pipefail
cd "$(dirname "$0")/.."
bin="${CARGO_TARGET_DIR:-target}/release/airgem"
[ -x "$bin" ] || cargo build --release -p airgem-runner --bin airgem
[ -x /usr/bin/time ] || { echo "needs GNU time (/usr/bin/time; Debian package 'time')" >&2; exit 2; }
sizes=("$@")
[ ${#sizes[@]} -gt 0 ] || sizes=(100000 1000000 10000000)
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT

peak_mb() { # command... -> peak RSS in MB (and the wall time in s) on stdout
  local log="$work/time.log" t0 t1
  t0=$(date +%s.%N)
  /usr/bin/time -v "$@" >/dev/null 2>"$log" || { cat "$log" >&2; return 1; }
  t1=$(date +%s.%N)
  awk -v t0="$t0" -v t1="$t1" '/Maximum resident set size/ {printf "%.0f MB | %.1f s", $6/1024, t1-t0}' "$log"
}

echo "| shots | run (2 threads): peak RSS | wall | summarize: peak RSS | wall | report: peak RSS | wall |"
echo "|---|---|---|---|---|---|---|"
for n in "${sizes[@]}"; do
  m="$work/m$n.json"
  cat >"$m" <<JSON
{"name": "mem$n", "model": "lagrange", "solve": {"target": 7.0, "vary": "kappa_a"},
 "noise": {"sigma": {"kappa_o": 1e-4, "c_o": 1e-4, "kappa_a": 1e-4, "c_a": 1e-4, "theta_o0": 1e-4, "theta_a0": 1e-4, "y_p0": 1e-4}, "relative": true},
 "levels": [1.0], "shots": $n, "seed": 1, "rtol": 1e-10, "atol": 1e-10}
JSON
  out="$work/out$n"
  r=$(peak_mb "$bin" run "$m" --out "$out" --threads 2 --quiet --no-report)
  s=$(peak_mb "$bin" summarize "$out")
  p=$(peak_mb "$bin" report "$out")
  echo "| $n | $r | $s | $p |"
  rm -rf "$out"
done
