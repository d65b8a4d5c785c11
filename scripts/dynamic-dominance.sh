#!/usr/bin/env bash
# The dynamic-dominance experiment in one command: the impedance, predictive
# and hybrid schemes (experiments/dynamic-dominance-*.json) run to
# results/dynamic-dominance-<scheme>, then compared side by side into
# results/dynamic-dominance (compare.md, compare.parquet, figures/compare.*).
#
#   scripts/dynamic-dominance.sh [AIRGEM_BINARY] [RESULTS_DIR]
set -euo pipefail
cd "$(dirname "$0")/.."
bin="${1:-}"
results="${2:-results}"
if [ -z "$bin" ]; then
  cargo build --release --quiet -p airgem-runner
  bin=target/release/airgem
fi
dirs=()
for scheme in impedance predictive hybrid; do
  name="dynamic-dominance-$scheme"
  "$bin" run "experiments/$name.json" --out "$results/$name" --no-report --quiet
  dirs+=("$results/$name")
done
"$bin" compare "${dirs[@]}" --out "$results/dynamic-dominance"
