#!/usr/bin/env bash
# Run two airgem binaries on every shipped manifest and compare every output
# file byte for byte (parts, digests, manifest.json, summary, report,
# figures). Files that only the newer binary writes are listed, not failed;
# a manifest the older binary refuses (a field it does not know) is skipped.
#
#   scripts/compare_outputs.sh OLD_BIN NEW_BIN [WORK_DIR]
#
# Exit 0 when every file both wrote is identical.
set -euo pipefail
old="$1"; new="$2"; work="${3:-$(mktemp -d)}"
mkdir -p "$work/old" "$work/new"
cd "$(dirname "$0")/.."
rc=0
for m in experiments/*.json; do
  name=$(basename "$m" .json)
  rm -rf "$work/old/$name" "$work/new/$name"
  # A manifest the old binary refuses (a field it does not know) has
  # nothing to compare with: say so and go on.
  if ! "$old" run "$m" --out "$work/old/$name" --quiet > /dev/null 2> "$work/old.err"; then
    if [ ! -e "$work/old/$name" ]; then
      echo "$name: skipped (the old binary refuses it: $(head -c 120 "$work/old.err"))"
      continue
    fi
    cat "$work/old.err" >&2; exit 1
  fi
  "$new" run "$m" --out "$work/new/$name" --quiet > /dev/null
  (cd "$work/old/$name" && find . -type f ! -path './.locks/*' | sort) > "$work/old.list"
  (cd "$work/new/$name" && find . -type f ! -path './.locks/*' | sort) > "$work/new.list"
  same=0; diff=0
  while read -r f; do
    if [ -f "$work/new/$name/$f" ]; then
      if cmp -s "$work/old/$name/$f" "$work/new/$name/$f"; then
        same=$((same + 1))
      else
        echo "$name: $f differs"; diff=$((diff + 1)); rc=1
      fi
    else
      echo "$name: $f missing in the new output"; rc=1
    fi
  done < "$work/old.list"
  extra=$(comm -13 "$work/old.list" "$work/new.list" | tr '\n' ' ')
  echo "$name: $same files identical, $diff differ${extra:+; new files: $extra}"
done
exit $rc
