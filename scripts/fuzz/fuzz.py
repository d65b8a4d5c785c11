#!/usr/bin/env python3
"""Adversarial test harness for the airgem binary (issue 19, "Hardening").

    python3 scripts/fuzz/fuzz.py --bin target/release/airgem [--seed S] [--work DIR] [--quick]

Runs five campaigns (manifests, signals, races, corruptions, arguments),
prints a table of counts per campaign and per oracle and one line per
distinct defect with its reproduction (a repro.sh and the input files kept
under WORK/defects/), and exits 0 only if no oracle failed. See README.md
beside this file.
"""

from __future__ import annotations

import argparse
import os
import shutil
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.dont_write_bytecode = True  # nothing written beside the sources: everything goes to --work
sys.path.insert(0, str(HERE))
REPO = HERE.parent.parent

import harness as H  # noqa: E402

CAMPAIGNS = ["manifests", "signals", "races", "corruptions", "arguments"]


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--bin", required=True, help="the airgem binary to attack")
    ap.add_argument("--seed", type=int, default=19, help="master seed of everything generated (default 19)")
    ap.add_argument("--work", default="/tmp/airgem-fuzz", help="scratch folder; the only place written (default /tmp/airgem-fuzz)")
    ap.add_argument("--quick", action="store_true", help="a small version of every campaign (about a minute)")
    ap.add_argument("--only", default=",".join(CAMPAIGNS), help="comma-separated campaigns to run (default: all)")
    ap.add_argument("--workers", type=int, default=2, help="cases run at once in the manifest, corruption and argument campaigns (default 2)")
    a = ap.parse_args()

    binary = Path(a.bin).resolve()
    if not (binary.is_file() and os.access(binary, os.X_OK)):
        print(f"fuzz: {a.bin}: not an executable file", file=sys.stderr)
        return 2
    try:
        import pyarrow  # noqa: F401
    except ImportError:
        print("fuzz: needs pyarrow (pip install -r scripts/requirements.txt)", file=sys.stderr)
        return 2
    work = Path(a.work).resolve()
    if work == Path("/") or work == Path.home() or REPO == work or REPO.is_relative_to(work):
        print(f"fuzz: refusing --work {work}: it would hold the repository or more", file=sys.stderr)
        return 2
    # Only our own previous work folder is wiped (it carries our marker).
    if work.exists():
        if not (work / ".airgem-fuzz").exists() and any(work.iterdir()):
            print(f"fuzz: {work} exists, is not empty and is not a fuzz work folder; choose another --work", file=sys.stderr)
            return 2
        for child in work.iterdir():
            H.rm_tree(child)
    work.mkdir(parents=True, exist_ok=True)
    (work / ".airgem-fuzz").write_text("work folder of scripts/fuzz/fuzz.py; wiped at each run\n")
    H.install_signal_cleanup()

    only = [c.strip() for c in a.only.split(",") if c.strip()]
    for c in only:
        if c not in CAMPAIGNS:
            print(f"fuzz: unknown campaign {c!r} (one of {', '.join(CAMPAIGNS)})", file=sys.stderr)
            return 2
    ctx = H.Ctx(binary, work, a.seed, a.quick, workers=max(1, a.workers))
    print(f"fuzz: {binary} seed {a.seed} work {work}{' (quick)' if a.quick else ''}", flush=True)
    times = {}
    t_all = time.monotonic()
    for c in only:
        t0 = time.monotonic()
        print(f"fuzz: campaign {c} ...", flush=True)
        mod = __import__(c)
        mod.campaign(ctx, REPO)
        times[c] = time.monotonic() - t0
        print(f"fuzz: campaign {c} done in {times[c]:.0f} s", flush=True)
    total = time.monotonic() - t_all
    H.kill_all_children()
    failed = print_report(ctx, only, times, total)
    return 1 if failed else 0


def print_report(ctx, only, times, total) -> bool:
    print()
    print(f"{'campaign':<12} {'oracle':<44} {'checks':>7} {'failed':>7}")
    print("-" * 73)
    failed_any = False
    for c in only:
        rows = sorted((o, v) for (cc, o), v in ctx.counts.items() if cc == c)
        for o, (n, f) in rows:
            failed_any |= f > 0
            print(f"{c:<12} {o:<44} {n:>7} {f:>7}{'  FAIL' if f else ''}")
        st = ctx.stats.get(c, {})
        if st:
            print(f"{'':<12} cases: " + ", ".join(f"{k} {v}" for k, v in sorted(st.items())))
        print(f"{'':<12} time: {times.get(c, 0):.0f} s")
    print("-" * 73)
    print(f"total time {total:.0f} s")
    for n in ctx.notes:
        print(f"note: {n}")
    print()
    ds = sorted(ctx.defects.values(), key=lambda d: d.repro)
    print(f"{len(ds)} distinct defects (signatures); reproductions under {ctx.defect_dir}")
    for d in ds:
        also = f" [variants: {'; '.join(d.tags[:6])}{' ...' if len(d.tags) > 6 else ''}]" if len(d.tags) > 1 else ""
        print(f"DEFECT {Path(d.repro).parent.name} [{d.campaign}/{d.oracle}] {d.detail} (x{d.count}){also} | repro: sh {d.repro}")
    with open(ctx.work / "defects.txt", "w") as f:
        for d in ds:
            f.write(f"{Path(d.repro).parent.name}\t{d.campaign}\t{d.oracle}\t{d.signature}\t{d.count}\t{d.detail}\t{d.repro}\n")
    return failed_any or bool(ds)


if __name__ == "__main__":
    sys.exit(main())
