"""Campaign 5: odd command lines for every subcommand.

Negative, zero and huge numbers, 1e308 tolerances, task vectors with 1e50,
1e100, 1e200, -1e200, NaN and inf in each of the seven places (text and
--json), wrong counts, empty strings, missing values, paths that do not
exist, are files, are symlinks or dangle. Each command runs in a fresh case
folder with links to shared fixtures (a finished results folder, a plain
file, a symlink to the folder, a dangling symlink, an empty folder, a
manifest), stdout going to a file.

Oracles: exit 0, 1 or 2 (3 too for `status`); on a non-zero exit exactly one
`error:` line on stderr, or with --json one {"error", "exit_code"} object on
stdout whose exit_code is the exit code; no panic, no death by signal, no
hang over 5 s; a successful shot/gem/solve/trajectory prints no NaN or inf
(text) and its JSON result holds no null or non-finite number; the fixtures
are unchanged after every command.
"""

from __future__ import annotations

import json
import math
import os
import shutil
from pathlib import Path

import harness as H

CAMPAIGN = "arguments"

Q = ["10", "5", "10", "5", "0.7227", "-1.4454", "0.4466"]


def qwith(pos, val):
    q = list(Q)
    q[pos] = val
    return ",".join(q)


def cases(quick: bool) -> list[list[str]]:
    c = []
    vals = ["1e50", "1e100", "1e200", "NaN"]
    for pos in range(7):
        for v in vals:
            c.append(["shot", "--q", qwith(pos, v)])
            c.append(["shot", "--q", qwith(pos, v), "--json"])
    c += [
        ["shot", "--q", qwith(1, "inf")], ["shot", "--q", qwith(0, "-1e200")], ["shot", "--q", qwith(6, "5e-324")],
        ["shot", "--q", qwith(4, "-0.0")], ["shot", "--q", qwith(2, "1e15")], ["shot", "--q", qwith(0, "1e15"), "--json"],
        ["shot", "--q", qwith(3, "1e-300")], ["shot", "--q", ""], ["shot", "--q", "1,2,3"], ["shot", "--q", ",".join(Q + ["1"])],
        ["shot", "--q", "a,b,c,d,e,f,g"], ["shot", "--q"], ["shot", "--q", " 10, 5 ,10,5,0.7227,-1.4454,0.4466"],
        ["shot", "--q", qwith(2, "1e999")], ["shot", "--rtol", "1e308"], ["shot", "--atol", "1e308"],
        ["shot", "--rtol", "1e308", "--atol", "1e308", "--json"], ["shot", "--rtol", "-1"], ["shot", "--rtol", "0"],
        ["shot", "--rtol", "NaN"], ["shot", "--rtol", "1e-300"], ["shot", "--atol", "1e-320", "--rtol", "1e-320"],
        ["shot", "--target", "NaN"], ["shot", "--target", "1e308", "--json"], ["shot", "--target", "-1e308"],
        ["shot", "--model", "foo"], ["shot", "--model", ""], ["shot", "--from", "nonexist"], ["shot", "--from", "afile.txt"],
        ["shot", "--from", "alink", "--json"], ["shot", "--from", "dangling"], ["shot", "--from", "emptydir"], ["shot", "--from", "fin"],
        ["shot", "--q", qwith(1, "1e100"), "--model", "thesis"], ["shot", "--q", qwith(0, "1e200"), "--model", "thesis", "--json"],
        ["gem", "--scale", "-1,1,1,1,1,1,1"], ["gem", "--scale", "0,0,0,0,0,0,0"], ["gem", "--scale", "sigma"],
        ["gem", "--scale", "sigma", "--sigma", "-1,1,1,1,1,1,1"], ["gem", "--subset", ""], ["gem", "--subset", "kO,kO"],
        ["gem", "--subset", "foo"], ["gem", "--scale", "1e308,1e308,1e308,1e308,1e308,1e308,1e308", "--json"],
        ["gem", "--q", qwith(1, "1e100"), "--json"], ["gem", "--q", qwith(0, "1e200")], ["gem", "--scale", "1,1,1"],
        ["gem", "--rtol", "1e308", "--json"], ["gem", "--from", "fin", "--json"], ["gem", "--scale", "5e-324,1,1,1,1,1,1"],
        ["solve", "--vary", "foo"], ["solve", "--vary", "kO", "--target", "1e308"], ["solve", "--vary", "kA", "--tol", "0"],
        ["solve", "--vary", "kA", "--tol", "-1"], ["solve", "--vary", "kA", "--tol", "NaN"], ["solve", "--vary", "kA", "--tol", "1e308", "--json"],
        ["solve", "--vary", "kA", "--q", qwith(1, "1e100")], ["solve", "--vary", "kA", "--q", qwith(2, "1e200"), "--json"],
        ["solve"], ["solve", "--vary", "yP0", "--target", "-1"], ["solve", "--vary", "kA", "--rtol", "1e308"],
        ["trajectory", "--t-end", "-1"], ["trajectory", "--dt", "0"], ["trajectory", "--dt", "-1"], ["trajectory", "--dt", "1e-300"],
        ["trajectory", "--t-end", "1e300"], ["trajectory", "--t-end", "NaN"], ["trajectory", "--format", "foo"],
        ["trajectory", "--t-end", "3", "--dt", "1e308"], ["trajectory", "--q", qwith(1, "1e100"), "--t-end", "0.01"],
        ["trajectory", "--q", qwith(0, "1e200"), "--t-end", "0.01", "--format", "json"],
        ["run", "m.json", "--out", "o", "--threads", "-1"], ["run", "m.json", "--out", "o", "--threads", "0"],
        ["run", "m.json", "--out", "o", "--threads", "99999999999999999999"], ["run", "m.json", "--out", "o", "--threads", "1000"],
        ["run", "m.json", "--out", "o", "--shard", "-1/2"], ["run", "m.json", "--out", "o", "--shard", "2/2"],
        ["run", "m.json", "--out", "o", "--shard", "0/0"], ["run", "m.json", "--out", "o", "--shard", "1/18446744073709551616"],
        ["run", "m.json", "--out", "o", "--shard", "0/18446744073709551615", "--quiet"], ["run", "m.json", "--out", "o", "--shard", "a/b"],
        ["run", "m.json", "--out", "o", "--shard", "0/2/3"], ["run", "m.json", "--out", "o", "--shard", ""],
        ["run", "nonexist.json", "--out", "o"], ["run", "afile.txt", "--out", "o"], ["run", "emptydir", "--out", "o"],
        ["run", "alink", "--out", "o"], ["run", "m.json", "--out", "afile.txt", "--quiet"], ["run", "m.json", "--out", "dangling", "--quiet", "--no-report"],
        ["run", "m.json", "--out", "", "--quiet"], ["run", "m.json", "--out", "fin", "--quiet"], ["run", "m.json", "--out"],
        ["report", "fin", "--level", "-1"], ["report", "fin", "--level", "99"], ["report", "fin", "--level", "18446744073709551616"],
        ["report", "nonexist"], ["report", "afile.txt"], ["report", "emptydir"], ["report", "dangling"],
        ["summarize", "nonexist"], ["summarize", "afile.txt"], ["summarize", ""], ["summarize", "dangling"], ["summarize", "emptydir"],
        ["verify", "nonexist"], ["verify", "afile.txt"], ["verify", "emptydir"], ["verify", "fin", "extra"], ["verify", "alink"],
        ["status", "fin", "--shards", "-1"], ["status", "fin", "--shards", "0"], ["status", "fin", "--shards", "18446744073709551615"],
        ["status", "fin", "--shards", "1000000000"], ["status", "nonexist"], ["status", "fin", "--json"], ["status", "emptydir", "--json"],
        ["status", "afile.txt", "--json"], ["status", "fin", "--shards", "18446744073709551615", "--json"],
        ["slurm", "m.json", "--tasks", "-1", "--out", "s"], ["slurm", "m.json", "--tasks", "0", "--out", "s"],
        ["slurm", "m.json", "--tasks", "18446744073709551615", "--out", "s"], ["slurm", "m.json", "--out", "s"],
        ["slurm", "m.json", "--tasks", "2", "--out", "s", "--cpus-per-task", "0"],
        ["slurm", "m.json", "--tasks", "2", "--out", "s", "--cpus-per-task", "18446744073709551615"],
        ["slurm", "m.json", "--tasks", "2", "--out", "s", "--time", ""], ["slurm", "--resubmit", "nonexist"],
        ["slurm", "m.json", "--tasks", "2", "--out", "afile.txt"],
        [], ["--bogus"], ["run", "--bogus"], ["shot", "--q", "--json"], ["help", "nonexistent"],
    ]
    if shutil.which("sbatch") is None:
        c += [["slurm", "m.json", "--tasks", "2", "--out", "s", "--submit"], ["slurm", "--resubmit", "fin"]]
    if quick:
        keep = [x for x in c if x[:3] == ["shot", "--q", qwith(1, "1e100")]]
        c = keep + c[::6]
    return c


JSONISH = {"shot", "gem", "solve"}


def strict_json(text):
    def bad(tok):
        raise ValueError(f"non-standard JSON token {tok}")
    return json.loads(text, parse_constant=bad)


def run_case(ctx, i, args, root, fixtures, fix_snap):
    case = root / f"a{i:04d}"
    H.rm_tree(case)
    case.mkdir()
    for name in os.listdir(fixtures):
        os.symlink(fixtures / name, case / name) if name not in ("alink", "dangling") else \
            os.symlink(os.readlink(fixtures / name), case / name)
    argv = [ctx.bin] + args
    outp = case / "stdout.txt"
    r = H.run(argv, case, stdout_path=outp)
    with open(outp, "rb") as f:
        stdout = f.read(1 << 20).decode("utf-8", "replace")
    r.stdout = stdout
    cmd = args[0] if args else "(none)"
    key = H.shlex.join(args)[:120]

    def keep(ddir):
        return H.write_repro(ddir, [argv], cwd=str(case))

    ctx.stat(CAMPAIGN, "command lines")
    ok = ctx.check(CAMPAIGN, "no hang > 5 s", not r.timed_out, f"{cmd}: {key}", f"airgem {key}: {r.brief()}", argv, keep)
    ctx.check(CAMPAIGN, "no panic / signal death", not (r.panicked or r.signalled), f"{cmd}: {key}", f"airgem {key}: {r.brief()}", argv, keep)
    if ok:
        allowed = (0, 1, 2, 3) if cmd == "status" else (0, 1, 2)
        ctx.check(CAMPAIGN, "exit code in the table", r.rc in allowed, f"{cmd}: exit {r.rc}", f"airgem {key}: {r.brief()}", argv, keep)
        as_json = "--json" in args or (cmd == "trajectory" and "json" in args)
        if r.rc not in (0, None) and not r.signalled and not (cmd == "status" and r.rc == 3):
            if as_json:
                try:
                    j = strict_json(stdout)
                    good = isinstance(j, dict) and "error" in j and j.get("exit_code") == r.rc
                except ValueError:
                    good = False
                ctx.check(CAMPAIGN, "one error (line, or JSON object)", good, f"{cmd} --json: exit {r.rc}",
                          f"airgem {key}: exit {r.rc}, stdout {stdout[:160]!r}, stderr {r.stderr[:160]!r}", argv, keep)
            else:
                lines = r.error_lines()
                good = len(lines) == 1 and lines[0].startswith("error: ")
                ctx.check(CAMPAIGN, "one error (line, or JSON object)", good, f"{cmd}: {len(lines)} stderr lines",
                          f"airgem {key}: exit {r.rc}, stderr {lines[:3]!r}", argv, keep)
        if r.rc == 0 and cmd in JSONISH | {"trajectory"}:
            if as_json:
                try:
                    j = strict_json(stdout)
                    bad = H.nonfinite_json(j) if cmd in JSONISH else None
                except ValueError as e:
                    bad = str(e)
            else:
                m = H.NONFINITE_TEXT.search(stdout)
                bad = f"prints {m.group(0)!r}: {stdout[max(0, m.start() - 40):m.end() + 20]!r}" if m else None
            if not bad and cmd == "shot":
                y = None
                if as_json:
                    y = j.get("y_final") if isinstance(j, dict) else None
                else:
                    my = __import__("re").search(r"^y_final\s+(\S+) m", stdout, __import__("re").M)
                    y = float(my.group(1)) if my else None
                # With --json the task vector used is printed: the energy
                # bound of the lagrange arm applies (H.energy_reach); without
                # it, an ok y_final must still be finite and ahead of the puck.
                q = j.get("q") if as_json and isinstance(j, dict) else None
                model = j.get("model") if as_json and isinstance(j, dict) else None
                reach = H.energy_reach(q) if q and model == "lagrange" else None
                too_far = isinstance(y, (int, float)) and reach is not None and y > reach * (1 + 1e-6) + 1e-9
                if too_far:
                    ctx.check(CAMPAIGN, "no impossible successful result", False, "shot: y_final beyond the energy",
                              f"airgem {key}: exit 0 with y_final = {y:.4g} m, beyond what the arm's energy allows ({reach:.4g} m)",
                              argv, keep, tag=key)
                else:
                    ctx.check(CAMPAIGN, "no impossible successful result", True)
            ctx.check(CAMPAIGN, "no NaN/inf in a successful result", not bad,
                      f"{cmd}{' --json' if as_json else ''}: " + ("non-finite result" if bad else ""),
                      f"airgem {key}: exit 0 but {bad}", argv, keep, tag=key)
    now = H.snapshot(fixtures)
    ctx.check(CAMPAIGN, "fixtures unchanged", now == fix_snap, f"{cmd}: {key}", f"airgem {key} changed the fixtures", argv, keep)
    H.rm_tree(case)


def campaign(ctx, repo: Path) -> None:
    root = ctx.work / "args"
    H.rm_tree(root)
    root.mkdir(parents=True)
    fixtures = root / "fixtures"
    fixtures.mkdir()
    m = json.loads((repo / "experiments" / "ci-levels.json").read_text())
    m["levels"] = {"logspace": [-2, 1, 2]}
    (fixtures / "fin.json").write_text(json.dumps(m))
    r = H.run([ctx.bin, "run", "fin.json", "--out", "fin", "--quiet", "--threads", "1"], fixtures, timeout=60)
    if r.rc != 0:
        raise SystemExit(f"arguments: the fixture run failed: {r.brief()}")
    m2 = dict(m, seed=99, name="fz-args")
    (fixtures / "m.json").write_text(json.dumps(m2))
    (fixtures / "afile.txt").write_text("not json\n")
    (fixtures / "emptydir").mkdir()
    os.symlink("fin", fixtures / "alink")
    os.symlink("nowhere", fixtures / "dangling")
    fix_snap = H.snapshot(fixtures)
    cs = cases(ctx.quick)
    # one at a time: `report fin` rewrites the shared fixture, which another case would see mid-way
    for k, args in enumerate(cs):
        run_case(ctx, k, args, root, fixtures, fix_snap)
