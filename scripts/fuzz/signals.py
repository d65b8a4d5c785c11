"""Campaign 2: SIGINT and SIGTERM at random instants.

`airgem run` of a manifest that takes about a second (600,000 shots in two
levels, with its summary and report), and `airgem summarize` and `airgem
report` on a finished copy of it, get SIGINT or SIGTERM at an instant drawn
(seeded) as a fraction of the reference run's wall time, so that it lands in
the parts, the summary or the report phase; one case in eight sends a second
signal shortly after the first. Oracles: the exit code is 130 (SIGINT) or
143 (SIGTERM), or 0 if the command finished before the signal (exit within
0.1 s of it: counted apart); no death by the signal itself, no panic, no
hang; no lease file and no `.NAME.tmp` file left under OUT (after a double
signal: none left after the rerun); the same command rerun to completion
gives shot files, digests, summary.parquet and summary.md (and for run and
report the report files) byte-identical to an uninterrupted reference.
"""

from __future__ import annotations

import json
import re
import shutil
import signal
import time
from pathlib import Path

import harness as H

CAMPAIGN = "signals"
RACED = 0.1  # exit 0 within this many seconds of the signal: it had finished


def big_manifest(repo: Path, shots: int) -> dict:
    m = json.loads((repo / "experiments" / "ci-small.json").read_text())
    m["name"] = "fz-big"
    m["shots"] = shots
    m["chunk"] = 10000
    m["levels"] = [0.1, 1.0]
    return m


def leftover_class(rel: str) -> str:
    if rel.endswith(".lease"):
        return "a lease file (.locks/NAME.lease)"
    if rel.startswith(".locks/"):
        return "a lease temporary (.locks/.HOST.PID.NANOS.N.tmp)"
    return "a data temporary (.NAME.tmp)"


def leftover_checks(ctx, oracle, kind, left, detail, argv, keep):
    """One check per kind of leftover, so each is a defect of its own."""
    classes = sorted({leftover_class(x) for x in left})
    if not classes:
        ctx.check(CAMPAIGN, oracle, True)
    for cl in classes:
        files = [x for x in left if leftover_class(x) == cl]
        ctx.check(CAMPAIGN, oracle, False, f"{kind}: {cl}", f"{detail}: left {cl}: {files[:3]}", argv, keep)


def campaign(ctx, repo: Path) -> None:
    root = ctx.work / "signals"
    H.rm_tree(root)
    root.mkdir(parents=True)
    shots = 60000 if ctx.quick else 200000
    mpath = root / "big.json"
    mpath.write_text(json.dumps(big_manifest(repo, shots)))
    run_argv = lambda out: [ctx.bin, "run", str(mpath), "--out", str(out), "--quiet", "--threads", "2"]

    ref = root / "ref"
    r = H.run(run_argv(ref), root, timeout=120)
    if r.rc != 0:
        raise SystemExit(f"signals: the reference run failed: {r.brief()}")
    t_run = r.wall
    m = re.search(r"in ([0-9.]+) s .*summary in .*\(([0-9.]+) s\)", r.stdout)
    t_parts, t_summary = (float(m.group(1)), float(m.group(2))) if m else (t_run / 2, 0.0)
    ref_hash = H.data_hashes(ref, with_report=True)
    n_parts = sum(1 for _ in (ref / "shots").rglob("part-*.parquet"))
    fin = root / "fin"
    shutil.copytree(ref, fin, symlinks=True)
    t_sum = min(H.run([ctx.bin, "summarize", str(fin)], root, timeout=60).wall for _ in range(2))
    t_rep = min(H.run([ctx.bin, "report", str(fin)], root, timeout=60).wall for _ in range(2))
    if H.data_hashes(fin, with_report=True) != ref_hash:
        ctx.check(CAMPAIGN, "rerun byte-identical", False, "summarize/report of a finished folder",
                  "summarize + report of a copy of a finished folder changed its bytes: " +
                  H.diff_hashes(H.data_hashes(fin, with_report=True), ref_hash), [ctx.bin, "summarize", str(fin)])
        shutil.rmtree(fin)
        shutil.copytree(ref, fin, symlinks=True)
    ctx.note(f"signals: reference run {t_run:.2f} s (parts {t_parts:.2f} s, summary {t_summary:.2f} s, report the rest), "
             f"summarize {t_sum:.2f} s, report {t_rep:.2f} s on {2 * shots} shots")
    limit = H.HANG_SECONDS + 2 * max(t_run, t_sum, t_rep)

    n = 8 if ctx.quick else 60
    for i in range(n):
        rng = ctx.rng(CAMPAIGN, i)
        kind = ["run", "run", "run", "summarize", "report"][i % 5]
        sig = rng.choice([signal.SIGINT, signal.SIGTERM])
        double = rng.random() < 0.125
        if kind == "run":
            out = root / "case"
            H.rm_tree(out)
            argv = run_argv(out)
            t_ref = t_run
            want = ref_hash
        else:
            out = fin
            argv = [ctx.bin, kind, str(fin)]
            t_ref = t_sum if kind == "summarize" else t_rep
            want = ref_hash
        frac = rng.uniform(0.0, 1.1)
        delay = frac * t_ref
        if kind != "run" and i % 2 == 0:
            delay = rng.uniform(0.0005, 0.008)  # while it opens the folder and takes its lease
        phase = kind
        signame = signal.Signals(sig).name
        label = f"{kind} {signame}{' twice' if double else ''}"
        what = f"{kind}{' (two signals)' if double else ''}"  # signatures: the signal's name does not matter

        def keep(ddir, argv=argv, delay=delay, sig=sig, double=double, kind=kind):
            shutil.copy(mpath, ddir / "big.json")
            o = ddir / "out"
            pre = f"cd {H.shlex.quote(str(ddir))} && rm -rf out"
            if kind != "run":
                pre += f" && {ctx.bin} run big.json --out out --quiet --threads 2 > /dev/null"
            a = [x if x != str(mpath) else "big.json" for x in argv]
            a = [x if x not in (str(out),) else "out" for x in a]
            lines = [
                "#!/bin/sh", "# Reproduction written by scripts/fuzz/fuzz.py", pre,
                f"{H.shlex.join(a)} & P=$!",
                f"sleep {delay:.3f}; kill -{signal.Signals(sig).name[3:]} $P",
            ]
            if double:
                lines.append(f"sleep 0.02; kill -{signal.Signals(sig).name[3:]} $P")
            lines += ["wait $P; echo \"exit $?\"", "ls -la out/.locks; find out -name '.*.tmp'"]
            p = ddir / "repro.sh"
            p.write_text("\n".join(lines) + "\n")
            p.chmod(0o755)
            return p

        where = ""
        proc = H.Proc(argv, root)
        time.sleep(delay)
        sent_at = None
        if proc.poll() is None:
            proc.send(sig)
            sent_at = time.monotonic()
            if kind == "run":
                # the phase, from what is on disk when the signal is sent
                done = sum(1 for x in (out / "shots").rglob("part-*.parquet")) if (out / "shots").is_dir() else 0
                # with 2 threads, the last 2 parts may already be in flight: no new one starts after them
                phase = "run/parts" if done < n_parts - 2 else "run/last parts in flight, summary or report"
                where = f"{done} of {n_parts} parts on disk"
            if double:
                time.sleep(rng.uniform(0.005, 0.05))
                proc.send(sig)
        res = proc.wait(limit)
        ctx.stat(CAMPAIGN, f"{phase} cases")
        ok = ctx.check(CAMPAIGN, "no hang", not res.timed_out, what, f"{label} at {delay:.2f} s ({phase}): {res.brief()}", argv, keep)
        if not ok:
            continue
        ctx.check(CAMPAIGN, "no panic", not res.panicked, what, f"{label} ({phase}): {res.brief()}", argv, keep)
        expect = 128 + int(sig)
        if sent_at is None:
            ctx.stat(CAMPAIGN, "finished before the signal")
        elif res.rc == 0 and proc.t_exit - sent_at <= RACED:
            ctx.stat(CAMPAIGN, "finished before the signal")
        elif res.signalled:
            ctx.check(CAMPAIGN, "exit 130/143 (not killed by it)", False, f"{kind}: killed by the signal",
                      f"{kind} {signame} at {delay:.2f} s ({phase}): the process died of the signal itself "
                      f"(no handler), {res.brief()}", argv, keep)
        elif res.rc == 0:
            ctx.check(CAMPAIGN, "exit 130/143 (not killed by it)", False, f"{kind}: ignored in {phase}", tag=phase, detail=
                      f"{kind} {signame} at {delay:.2f} s ({phase}; {where}): ignored, exit 0 {proc.t_exit - sent_at:.2f} s after the signal",
                      argv=argv, keep=keep)
        else:
            ctx.check(CAMPAIGN, "exit 130/143 (not killed by it)", res.rc == expect, f"{what}: exit {res.rc}",
                      f"{kind} {signame} at {delay:.2f} s ({phase}): {res.brief()} (want {expect})", argv, keep)
        if sent_at is not None and res.rc != 0:
            ctx.stat(CAMPAIGN, "interrupted")
        left = H.leftovers(out)
        if not double:
            leftover_checks(ctx, "no lease / tmp file left", kind, left,
                            f"{kind} {signame} at {delay:.2f} s ({phase}), {res.brief()}", argv, keep)
        # rerun the same command to completion
        r2 = H.run(argv, root, timeout=limit)
        ok = ctx.check(CAMPAIGN, "rerun completes", r2.rc == 0, f"{what}: rerun", f"{label} at {delay:.2f} s ({phase}) then rerun: {r2.brief()}", argv, keep)
        left = H.leftovers(out)
        leftover_checks(ctx, "no lease / tmp file after rerun", what, left,
                        f"{label} at {delay:.2f} s ({phase}), then the rerun ({r2.brief()})", argv, keep)
        for x in left:  # reported: do not let them count again in the next case on the shared folder
            H.rm_tree(out / x)
        got = H.data_hashes(out, with_report=True)
        if kind == "summarize":
            # report files are not rewritten by summarize: compare what it writes
            got = {k: v for k, v in got.items() if not k.startswith(("report", "figures"))}
            want = {k: v for k, v in ref_hash.items() if not k.startswith(("report", "figures"))}
        d = H.diff_hashes(got, want)
        ctx.check(CAMPAIGN, "rerun byte-identical", not d, f"{what}: {phase}",
                  f"{label} at {delay:.2f} s ({phase}) then rerun: differs from the reference: {d}", argv, keep)
        if d and kind != "run":
            shutil.rmtree(fin, ignore_errors=True)
            shutil.copytree(ref, fin, symlinks=True)
    H.rm_tree(root / "case")
