#!/usr/bin/env python3
"""Validate every shipped manifest (experiments/*.json) against the JSON
Schema that `airgem schema` prints, with the `jsonschema` package (an
implementation independent of the Rust code that generated the schema).

Usage: check_manifests.py AIRGEM_BINARY [MANIFEST ...]

Prints one line per manifest ("ok" or the first error with its path) and
exits 1 if any manifest is invalid, the schema is not a valid 2020-12
schema, or there is no manifest to check. The parser (`airgem run`) stays
the authority: it also enforces rules the schema cannot state.
"""

import glob
import json
import os
import subprocess
import sys

import jsonschema
from jsonschema.exceptions import best_match


def main(argv):
    if len(argv) < 2:
        print("usage: check_manifests.py AIRGEM_BINARY [MANIFEST ...]", file=sys.stderr)
        return 2
    binary = argv[1]
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    manifests = argv[2:] or sorted(glob.glob(os.path.join(root, "experiments", "*.json")))
    if not manifests:
        print("check_manifests: no manifests found", file=sys.stderr)
        return 1
    out = subprocess.run([binary, "schema"], check=True, capture_output=True, text=True)
    schema = json.loads(out.stdout)
    jsonschema.Draft202012Validator.check_schema(schema)
    validator = jsonschema.Draft202012Validator(schema)
    failed = 0
    for path in manifests:
        full = os.path.abspath(path)
        name = os.path.relpath(full, root) if full.startswith(root + os.sep) else path
        try:
            with open(path, encoding="utf-8") as f:
                manifest = json.load(f)
        except (OSError, ValueError) as e:
            print(f"FAIL {name}: cannot read it: {e}")
            failed += 1
            continue
        error = best_match(validator.iter_errors(manifest))
        if error is None:
            print(f"ok   {name}")
        else:
            where = "".join(f"[{p}]" if isinstance(p, int) else f".{p}" for p in error.absolute_path)
            print(f"FAIL {name}: (root){where}: {error.message}")
            failed += 1
    print(f"check_manifests: {len(manifests) - failed} of {len(manifests)} manifests valid")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
