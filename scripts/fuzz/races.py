"""Campaign 3: two or three airgem processes at once on one OUT.

Kinds: run+run(+run), run+summarize, run+report, summarize+summarize,
summarize+report, report+report, shards of one N together, the same shard
twice, shards of different N, a shard and an unsharded run, a shard and
summarize, run+verify/status; each from a fresh OUT, a partial one (shard
0/2 done) or a finished one, with a seeded stagger of 0-30 ms between the
starts. A monitor thread polls OUT/.locks every 2 ms.

Oracles: no hang, no panic or death by signal; a writer exits 0, or 1 with
one error line that is a lease refusal (a writer that fails otherwise,
e.g. on a temporary file another one renamed away, collided); no two
conflicting writers both succeed having written (both say "wrote N files"
with N > 0, or two conflicting leases seen held at once); readers exit
0/1/2/3 with one error line when not 0/3; `status` exit 0 right after the
race implies the data are byte-identical to the reference; completed with
`airgem run`, the folder verifies and is byte-identical to the reference
(shots, digests, summary, report).
"""

from __future__ import annotations

import json
import os
import re
import shutil
import threading
import time
from pathlib import Path

import harness as H

CAMPAIGN = "races"

RUN, SUMM, REP, VER, STAT = "run", "summarize", "report", "verify", "status"


def S(k, n):
    return ("shard", k, n)


KINDS = [
    ("run+run", "fresh", [RUN, RUN]),
    ("run+run+run", "fresh", [RUN, RUN, RUN]),
    ("run+run on a partial folder", "partial", [RUN, RUN]),
    ("run+summarize", "partial", [RUN, SUMM]),
    ("run+report", "partial", [RUN, REP]),
    ("run+summarize on a finished folder", "done", [RUN, SUMM]),
    ("run+report on a finished folder", "done", [RUN, REP]),
    ("summarize+summarize", "done", [SUMM, SUMM]),
    ("summarize+report", "done", [SUMM, REP]),
    ("report+report", "done", [REP, REP]),
    ("shards 0/2+1/2", "fresh", [S(0, 2), S(1, 2)]),
    ("shards 0/3+1/3+2/3", "fresh", [S(0, 3), S(1, 3), S(2, 3)]),
    ("the same shard 0/2 twice", "fresh", [S(0, 2), S(0, 2)]),
    ("shards of different N 0/2+1/3", "fresh", [S(0, 2), S(1, 3)]),
    ("a shard and an unsharded run", "fresh", [S(0, 2), RUN]),
    ("a shard and summarize", "partial", [S(1, 2), SUMM]),
    ("run+report during the run's report phase", "fresh", [RUN, (REP, "late")]),
    ("run+summarize during the run's report phase", "fresh", [RUN, (SUMM, "late")]),
    ("run+verify", "partial", [RUN, VER]),
    ("run+status+verify", "fresh", [RUN, STAT, VER]),
]


def base(role):
    """A role without its timing mark."""
    return role[0] if isinstance(role, tuple) and role[0] != "shard" else role


def claim_of(role):
    role = base(role)
    if role == RUN or role == SUMM or role == REP:
        return ("all",)
    if isinstance(role, tuple):
        return ("shard", role[1], role[2])
    return None


def conflicts(a, b) -> bool:
    if a is None or b is None:
        return False
    if a[0] == "shard" and b[0] == "shard":
        return a[2] != b[2] or a[1] == b[1]
    return True


def lease_claim(name: str):
    if name == "all.lease":
        return ("all",)
    m = re.fullmatch(r"shard-(\d+)-of-(\d+)\.lease", name)
    return ("shard", int(m.group(1)), int(m.group(2))) if m else None


class Monitor(threading.Thread):
    """Polls OUT/.locks: conflicting leases of two pids seen held in two
    consecutive polls."""

    def __init__(self, out: Path):
        super().__init__(daemon=True)
        self.out = out
        self.stop = False
        self.seen = None
        self.polls = 0

    def run(self):
        prev = set()
        while not self.stop:
            self.polls += 1
            now = set()
            d = self.out / ".locks"
            try:
                names = os.listdir(d)
            except OSError:
                names = []
            held = []
            for n in names:
                c = lease_claim(n)
                if c is None:
                    continue
                try:
                    txt = (d / n).read_text()
                except OSError:
                    continue
                m = re.search(r"^pid (\d+)$", txt, re.M)
                if m:
                    held.append((n, c, int(m.group(1))))
            for i in range(len(held)):
                for j in range(i + 1, len(held)):
                    a, b = held[i], held[j]
                    if a[2] != b[2] and conflicts(a[1], b[1]):
                        now.add((a[0], a[2], b[0], b[2]))
            both = now & prev
            if both and self.seen is None:
                self.seen = sorted(both)[0]
            prev = now
            time.sleep(0.002)


def argv_of(ctx, role, mpath, out):
    role = base(role)
    if role == RUN:
        return [ctx.bin, "run", str(mpath), "--out", str(out), "--quiet", "--threads", "1"]
    if isinstance(role, tuple):
        return [ctx.bin, "run", str(mpath), "--out", str(out), "--quiet", "--threads", "1", "--shard", f"{role[1]}/{role[2]}"]
    return [ctx.bin, role, str(out)]


def wrote(stdout: str) -> int:
    m = re.search(r"wrote (\d+) files", stdout)
    return int(m.group(1)) if m else 0


def campaign(ctx, repo: Path) -> None:
    root = ctx.work / "races"
    H.rm_tree(root)
    root.mkdir(parents=True)
    m = json.loads((repo / "experiments" / "ci-small.json").read_text())
    m.update(name="fz-race", shots=40000 if not ctx.quick else 20000, chunk=2500, levels=[0.1, 1.0])
    mpath = root / "race.json"
    mpath.write_text(json.dumps(m))
    ref = root / "ref"
    r = H.run(argv_of(ctx, RUN, mpath, ref), root, timeout=120)
    if r.rc != 0:
        raise SystemExit(f"races: the reference run failed: {r.brief()}")
    ref_hash = H.data_hashes(ref, with_report=True)
    mt = re.search(r"in ([0-9.]+) s .*summary in .*\(([0-9.]+) s\)", r.stdout)
    t_parts = float(mt.group(1)) + float(mt.group(2)) if mt else r.wall / 2
    t_ref = r.wall
    ref_data = {k: v for k, v in ref_hash.items() if not k.startswith(("report", "figures"))}
    partial = root / "partial"
    r = H.run(argv_of(ctx, S(0, 2), mpath, partial), root, timeout=120)
    if r.rc != 0:
        raise SystemExit(f"races: the partial run failed: {r.brief()}")
    ctx.note(f"races: reference run {t_ref:.2f} s alone (1 thread, {2 * m['shots']} shots; parts and summary {t_parts:.2f} s)")
    limit = H.HANG_SECONDS + 4 * t_ref

    reps = 1 if ctx.quick else 6
    i = 0
    for rep in range(reps):
        for name, start, roles in KINDS:
            i += 1
            rng = ctx.rng(CAMPAIGN, name, rep)
            out = root / "case"
            H.rm_tree(out)
            if start == "partial":
                shutil.copytree(partial, out, symlinks=True)
            elif start == "done":
                shutil.copytree(ref, out, symlinks=True)
            staggers = [0.0] + [rng.uniform(0.7, 1.3) * t_parts if isinstance(ro, tuple) and ro[-1] == "late"
                                else rng.uniform(0, 0.03) for ro in roles[1:]]
            argvs = [argv_of(ctx, ro, mpath, out) for ro in roles]
            setup = {"fresh": "rm -rf out",
                     "partial": f"rm -rf out && {ctx.bin} run race.json --out out --quiet --threads 1 --shard 0/2",
                     "done": f"rm -rf out && {ctx.bin} run race.json --out out --quiet --threads 1"}[start]

            def keep(ddir, argvs=argvs, staggers=staggers, setup=setup):
                shutil.copy(mpath, ddir / "race.json")
                lines = ["#!/bin/sh", "# Reproduction written by scripts/fuzz/fuzz.py (a race: may need a few tries)",
                         f"cd {H.shlex.quote(str(ddir))} && {setup}"]
                for k, (a, st) in enumerate(zip(argvs, staggers)):
                    a = ["race.json" if x == str(mpath) else ("out" if x == str(out) else x) for x in a]
                    if st:
                        lines.append(f"sleep {st:.3f}")
                    lines.append(f"{H.shlex.join(a)} > p{k}.out 2> p{k}.err & P{k}=$!")
                for k in range(len(argvs)):
                    lines.append(f"wait $P{k}; echo \"process {k}: exit $?\"; cat p{k}.err")
                p = ddir / "repro.sh"
                p.write_text("\n".join(lines) + "\n")
                p.chmod(0o755)
                return p

            mon = Monitor(out)
            mon.start()
            procs = []
            for a, st in zip(argvs, staggers):
                if st:
                    time.sleep(st)
                procs.append(H.Proc(a, root))
            results = [p.wait(limit) for p in procs]
            mon.stop = True
            mon.join()
            ctx.stat(CAMPAIGN, "races")
            first = argvs[0]
            hung = [r for r in results if r.timed_out]
            if not ctx.check(CAMPAIGN, "no hang", not hung, name, f"{name}: {hung[0].brief() if hung else ''}", first, keep):
                continue
            for ro, r in zip(roles, results):
                rname = base(ro) if isinstance(base(ro), str) else f"shard {ro[1]}/{ro[2]}"
                ctx.check(CAMPAIGN, "no panic / signal death", not (r.panicked or r.signalled), f"{name}: {rname}",
                          f"{name}: {rname} {r.brief()}", r.argv, keep)
                lines = r.error_lines()
                if claim_of(ro) is not None:  # a writer
                    if r.rc == 0:
                        continue
                    ctx.stat(CAMPAIGN, "refusals")
                    one = r.rc == 1 and len(lines) == 1 and lines[0].startswith("error: ")
                    ctx.check(CAMPAIGN, "a refused writer exits 1, one error line", one, f"{name}: {rname} exit {r.rc}",
                              f"{name}: {rname} {r.brief()} ({len(lines)} stderr lines)", r.argv, keep)
                    if one:
                        lease = re.search(r"is held by|keeps changing hands", lines[0]) is not None
                        what = re.sub(r"/tmp\S*", "PATH", lines[0])[:140]
                        ctx.check(CAMPAIGN, "a writer fails only by a lease refusal", lease, f"{name}: {rname}: {re.sub(r'[0-9]+', 'N', what)}",
                                  f"{name}: {rname} failed other than by a lease refusal: {lines[0][:300]!r}", r.argv, keep)
                else:
                    ok = r.rc in (0, 1, 2, 3) and (r.rc in (0, 3) or (len(lines) == 1 and lines[0].startswith("error: ")))
                    ctx.check(CAMPAIGN, "a reader exits 0-3, one error line", ok, f"{name}: {rname} exit {r.rc}",
                              f"{name}: {rname} {r.brief()}", r.argv, keep)
            # two conflicting writers that both wrote
            both = None
            for a in range(len(roles)):
                for b in range(a + 1, len(roles)):
                    ra, rb = results[a], results[b]
                    if conflicts(claim_of(roles[a]), claim_of(roles[b])) and ra.rc == 0 and rb.rc == 0 \
                            and wrote(ra.stdout) > 0 and wrote(rb.stdout) > 0:
                        both = (a, b, wrote(ra.stdout), wrote(rb.stdout))
            ctx.check(CAMPAIGN, "no two conflicting writers both succeed", both is None and mon.seen is None, name,
                      f"{name}: " + (f"processes {both[0]} and {both[1]} both exited 0 having written {both[2]} and {both[3]} files"
                                     if both else f"conflicting leases held at once: {mon.seen}"), first, keep)
            # status 0 right after the race: the data must be the reference's
            st = H.run([ctx.bin, "status", str(out)], root)
            if st.rc == 0:
                got = {k: v for k, v in H.data_hashes(out).items()}
                d = H.diff_hashes(got, ref_data)
                ctx.check(CAMPAIGN, "status 0 => byte-identical", not d, name, f"{name}: status says complete but {d}", first, keep)
            # complete it and compare
            fin = H.run(argv_of(ctx, RUN, mpath, out), root, timeout=limit)
            ok = ctx.check(CAMPAIGN, "completes, verifies, byte-identical", fin.rc == 0, f"{name}: completing run",
                           f"{name}: completing `run` {fin.brief()}", first, keep)
            if ok:
                v = H.run([ctx.bin, "verify", str(out)], root)
                d = H.diff_hashes(H.data_hashes(out, with_report=True), ref_hash)
                if v.rc != 0:
                    d = f"verify {v.brief()}; " + d
                ctx.check(CAMPAIGN, "completes, verifies, byte-identical", not d, name, f"{name}: after completing: {d}", first, keep)
                left = H.leftovers(out)
                ctx.check(CAMPAIGN, "no lease / tmp file left", not left, name, f"{name}: left {left[:4]}", first, keep)
    H.rm_tree(root / "case")
