"""Shared machinery of the fuzz harness: running the binary under a timeout in
its own process group, oracles and their counts, defects with reproductions,
tree snapshots, and the shot-file sanity check.

Nothing here writes outside the work folder given to `Ctx`.
"""

from __future__ import annotations

import atexit
import hashlib
import json
import math
import os
import random
import re
import shlex
import shutil
import signal
import stat
import subprocess
import tarfile
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path

# The wall-clock limit of one tiny command: longer is a hang.
HANG_SECONDS = 5.0

# Live child process groups, killed on exit (normal, exception or signal).
_LIVE: set[int] = set()
_LIVE_LOCK = threading.Lock()


def _kill_group(pgid: int, sig: int = signal.SIGKILL) -> None:
    try:
        os.killpg(pgid, sig)
    except (ProcessLookupError, PermissionError):
        pass


def kill_all_children() -> None:
    with _LIVE_LOCK:
        groups = list(_LIVE)
        _LIVE.clear()
    for g in groups:
        _kill_group(g)


atexit.register(kill_all_children)


def _on_signal(signum, _frame):
    kill_all_children()
    raise SystemExit(128 + signum)


def install_signal_cleanup() -> None:
    for s in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP):
        signal.signal(s, _on_signal)


@dataclass
class Result:
    argv: list[str]
    cwd: str
    rc: int | None  # None: killed by the harness after the timeout
    stdout: str
    stderr: str
    wall: float
    timed_out: bool

    @property
    def signalled(self) -> bool:
        return self.rc is not None and self.rc < 0

    @property
    def panicked(self) -> bool:
        return "panicked" in self.stderr or "panicked" in self.stdout

    def error_lines(self) -> list[str]:
        return [l for l in self.stderr.splitlines() if l.strip()]

    def brief(self) -> str:
        if self.timed_out:
            return f"timed out after {self.wall:.1f} s (killed)"
        if self.signalled:
            return f"killed by signal {-self.rc} ({signal.Signals(-self.rc).name})"
        last = self.error_lines()[-1:] or [""]
        return f"exit {self.rc} in {self.wall:.2f} s; stderr: {last[0][:200]!r}"


class Proc:
    """A started child in its own session (process group)."""

    def __init__(self, argv, cwd, env=None, stdout_path=None):
        self.argv = [str(a) for a in argv]
        self.cwd = str(cwd)
        self._out_f = open(stdout_path, "wb") if stdout_path else None
        self.t0 = time.monotonic()
        self.p = subprocess.Popen(
            self.argv,
            cwd=self.cwd,
            env=env,
            stdin=subprocess.DEVNULL,
            stdout=self._out_f or subprocess.PIPE,
            stderr=subprocess.PIPE,
            start_new_session=True,
        )
        with _LIVE_LOCK:
            _LIVE.add(self.p.pid)
        self.t_exit = None

    @property
    def pid(self):
        return self.p.pid

    def poll(self):
        rc = self.p.poll()
        if rc is not None and self.t_exit is None:
            self.t_exit = time.monotonic()
        return rc

    def send(self, sig):
        try:
            os.kill(self.p.pid, sig)
        except ProcessLookupError:
            pass

    def wait(self, timeout: float) -> Result:
        timed_out = False
        try:
            out, err = self.p.communicate(timeout=max(0.0, timeout - (time.monotonic() - self.t0)))
        except subprocess.TimeoutExpired:
            timed_out = True
            _kill_group(self.p.pid)
            out, err = self.p.communicate()
        if self.t_exit is None:
            self.t_exit = time.monotonic()
        _kill_group(self.p.pid)  # leftovers of the group, if any
        with _LIVE_LOCK:
            _LIVE.discard(self.p.pid)
        if self._out_f:
            self._out_f.close()
            out = b""
        return Result(
            self.argv,
            self.cwd,
            None if timed_out else self.p.returncode,
            (out or b"").decode("utf-8", "replace"),
            (err or b"").decode("utf-8", "replace"),
            self.t_exit - self.t0,
            timed_out,
        )


def run(argv, cwd, timeout=HANG_SECONDS, env=None, stdout_path=None) -> Result:
    return Proc(argv, cwd, env=env, stdout_path=stdout_path).wait(timeout)


# ---------------------------------------------------------------- oracles


@dataclass
class Defect:
    campaign: str
    oracle: str
    signature: str
    detail: str
    argv: list[str]
    repro: str  # path of repro.sh (or a folder)
    count: int = 1
    tags: list = field(default_factory=list)  # variants seen under this signature


class Ctx:
    def __init__(self, binary: Path, work: Path, seed: int, quick: bool, workers: int = 2):
        self.bin = str(binary)
        self.work = work
        self.seed = seed
        self.quick = quick
        self.workers = workers
        self.lock = threading.Lock()
        # (campaign, oracle) -> [checks, failures]
        self.counts: dict[tuple[str, str], list[int]] = {}
        # campaign -> {"cases": n, other stats...}
        self.stats: dict[str, dict[str, int]] = {}
        self.defects: dict[tuple[str, str, str], Defect] = {}
        self.defect_dir = work / "defects"
        self.defect_dir.mkdir(parents=True, exist_ok=True)
        self._n_defect = 0
        self.notes: list[str] = []
        self.log = open(work / "fuzz.log", "a", encoding="utf-8")

    def rng(self, *key) -> random.Random:
        """A generator seeded by the master seed and a key: what a case
        generates depends only on (seed, key), not on timing or order."""
        h = hashlib.sha256(repr((self.seed,) + key).encode()).digest()
        return random.Random(int.from_bytes(h[:8], "little"))

    def stat(self, campaign: str, name: str, n: int = 1) -> None:
        with self.lock:
            d = self.stats.setdefault(campaign, {})
            d[name] = d.get(name, 0) + n

    def note(self, text: str) -> None:
        with self.lock:
            if text not in self.notes:
                self.notes.append(text)

    def logline(self, text: str) -> None:
        with self.lock:
            self.log.write(text + "\n")
            self.log.flush()

    def check(self, campaign, oracle, ok, signature="", detail="", argv=None, keep=None, tag=None) -> bool:
        """Count one application of an oracle; on failure record a defect.

        `keep` is a callable(dirpath) that saves the reproduction into
        dirpath and returns the path of its repro.sh; it is called only for
        the first occurrence of a signature."""
        with self.lock:
            c = self.counts.setdefault((campaign, oracle), [0, 0])
            c[0] += 1
            if ok:
                return True
            c[1] += 1
            key = (campaign, oracle, signature)
            d = self.defects.get(key)
            if d is not None:
                d.count += 1
                if tag and tag not in d.tags:
                    d.tags.append(tag)
                self.log.write(f"again {campaign}/{oracle} {signature}: {detail}\n")
                return False
            self._n_defect += 1
            ddir = self.defect_dir / f"D{self._n_defect:04d}"
            d = Defect(campaign, oracle, signature, detail, [str(a) for a in (argv or [])], str(ddir))
            if tag:
                d.tags.append(tag)
            self.defects[key] = d
        ddir.mkdir(parents=True, exist_ok=True)
        repro = None
        if keep is not None:
            try:
                repro = keep(ddir)
            except Exception as e:  # a failing keep must not hide the defect
                repro = None
                (ddir / "keep-error.txt").write_text(repr(e))
        if repro is None:
            repro = write_repro(ddir, [argv] if argv else [], cwd=None)
        d.repro = str(repro)
        (ddir / "defect.txt").write_text(
            f"{campaign}/{oracle} {signature}\n{detail}\nargv: {shlex.join(d.argv)}\n"
        )
        self.logline(f"DEFECT {campaign}/{oracle} {signature}: {detail}")
        return False


def write_repro(ddir: Path, commands: list[list[str]], cwd: str | None, prelude: str = "") -> Path:
    """A repro.sh that runs `commands` (argv lists) in `cwd`, each with a
    10 s timeout, printing the exit code of each."""
    lines = ["#!/bin/sh", "# Reproduction written by scripts/fuzz/fuzz.py", "set -u"]
    if prelude:
        lines.append(prelude.rstrip("\n"))
    if cwd:
        lines.append(f"cd {shlex.quote(str(cwd))} || exit 1")
    for argv in commands:
        lines.append(f"timeout -s KILL 10 {shlex.join([str(a) for a in argv])}; echo \"exit $?\"")
    p = ddir / "repro.sh"
    p.write_text("\n".join(lines) + "\n")
    p.chmod(0o755)
    return p


def keep_tree(src: Path, ddir: Path, name="input.tar") -> Path:
    """Save a folder (symlinks, modes and all) as a tar in ddir, to be
    extracted back at its original absolute place."""
    t = ddir / name
    with tarfile.open(t, "w") as tf:
        tf.add(str(src), arcname=src.name)
    return t


def restore_prelude(tar: Path, dest: Path) -> str:
    """Shell lines that put a kept tree back where it was."""
    return (
        f"rm -rf {shlex.quote(str(dest))} && mkdir -p {shlex.quote(str(dest.parent))} && "
        f"tar -xf {shlex.quote(str(tar))} -C {shlex.quote(str(dest.parent))} || exit 1"
    )


# ---------------------------------------------------------------- trees


def snapshot(root: Path) -> dict[str, tuple]:
    """Every entry under root (root included): type, mode, target or sha256.
    Used for the sentinel trees outside OUT and for byte comparisons."""
    snap = {}
    if not os.path.lexists(root):
        return snap
    for dirpath, dirnames, filenames in os.walk(root, followlinks=False):
        for name in sorted(dirnames + filenames):
            p = Path(dirpath) / name
            rel = str(p.relative_to(root))
            st = os.lstat(p)
            if stat.S_ISLNK(st.st_mode):
                snap[rel] = ("link", os.readlink(p))
            elif stat.S_ISDIR(st.st_mode):
                snap[rel] = ("dir", stat.S_IMODE(st.st_mode))
            elif stat.S_ISREG(st.st_mode):
                snap[rel] = ("file", stat.S_IMODE(st.st_mode), file_sha(p))
            else:
                snap[rel] = ("other", st.st_mode)
    return snap


def file_sha(p: Path) -> str:
    h = hashlib.sha256()
    try:
        with open(p, "rb") as f:
            for b in iter(lambda: f.read(1 << 20), b""):
                h.update(b)
    except OSError as e:
        return f"unreadable:{e.errno}"
    return h.hexdigest()


def data_hashes(out: Path, with_report=False) -> dict[str, str]:
    """sha256 of every file under shots/ (or trials/) and digests/, of
    summary.parquet and summary.md, and with_report of the report files."""
    res = {}
    for top in ("shots", "trials", "digests"):
        base = out / top
        if not base.exists():
            continue
        for dirpath, _dirs, files in os.walk(base):
            for f in files:
                if f.startswith("."):
                    continue  # temporary names: see leftovers()
                p = Path(dirpath) / f
                res[str(p.relative_to(out))] = file_sha(p)
    names = ["manifest.json", "summary.parquet", "summary.md"]
    if with_report:
        names += ["report.md", "report.html", "report.json"]
        fig = out / "figures"
        if fig.is_dir():
            names += ["figures/" + n for n in sorted(os.listdir(fig)) if not n.startswith(".")]
    for n in names:
        p = out / n
        if os.path.lexists(p):
            res[n] = file_sha(p)  # through a symlink: its content is what readers see
    return res


def diff_hashes(got: dict, want: dict, limit=4) -> str:
    bad = []
    for k in sorted(set(got) | set(want)):
        if got.get(k) != want.get(k):
            what = "missing" if k not in got else ("extra" if k not in want else "differs")
            bad.append(f"{k} {what}")
    if not bad:
        return ""
    more = f" (+{len(bad) - limit} more)" if len(bad) > limit else ""
    return ", ".join(bad[:limit]) + more


def leftovers(out: Path) -> list[str]:
    """Lease files and dot-temporary files left under OUT."""
    found = []
    if not out.exists():
        return found
    for dirpath, dirs, files in os.walk(out):
        for f in files + dirs:
            p = Path(dirpath) / f
            rel = str(p.relative_to(out))
            if f.startswith(".") and f.endswith(".tmp"):
                found.append(rel)
            elif rel.startswith(".locks/") and f.endswith(".lease"):
                found.append(rel)
    return sorted(found)


def rm_tree(p: Path) -> None:
    if not os.path.lexists(p):
        return
    if p.is_symlink() or p.is_file():
        p.unlink()
        return
    # make unreadable things removable again
    for dirpath, dirs, files in os.walk(p):
        for d in dirs:
            try:
                os.chmod(Path(dirpath) / d, 0o755, follow_symlinks=False)
            except (OSError, NotImplementedError):
                pass
    shutil.rmtree(p, ignore_errors=True)


# ---------------------------------------------------------------- results


TASK = ["kappa_o", "c_o", "kappa_a", "c_a", "theta_o0", "theta_a0", "y_p0"]
STATUSES = {"ok", "invalid_input", "no_strike", "diverged", "solver_failure"}
OUTCOME = ["y_final", "goal_error", "strike_time", "puck_speed"]
HORIZON = 100.0


def _gain_max() -> float:
    """max over the elbow angle d of the largest ratio |v_B|^2 / (2 KE) of the
    two identical rods (m = L = 1): the largest generalized eigenvalue of
    J^T J = [[1, cos d], [cos d, 1]] against M = [[4/3, cos d/2], [cos d/2, 1/3]]."""
    best = 0.0
    for k in range(3601):
        d = 2 * math.pi * k / 3600
        c = math.cos(d)
        a, b, e_ = 4 / 3, c / 2, 1 / 3          # M
        p, q, r_ = 1.0, c, 1.0                    # J^T J
        # det(JtJ - lam M) = 0: (p - lam a)(r - lam e) - (q - lam b)^2 = 0
        A = a * e_ - b * b
        B = -(p * e_ + r_ * a - 2 * q * b)
        C = p * r_ - q * q
        disc = max(B * B - 4 * A * C, 0.0)
        best = max(best, (-B + math.sqrt(disc)) / (2 * A))
    return best


GAIN_MAX = None


def energy_reach(r) -> float:
    """The farthest the puck can stop for this row's task vector in the
    lagrange model: the passive arm's kinetic energy never exceeds its
    initial spring energy E0, so |v_B|^2 <= 2 E0 GAIN_MAX, the puck leaves at
    most (1 + e)|v_B| and slides V0^2 / (2 mu_k g) (e = 0.8, mu_k = 0.2,
    g = 9.81: the defaults)."""
    global GAIN_MAX
    if GAIN_MAX is None:
        GAIN_MAX = _gain_max()
    e0 = 0.5 * r["kappa_o"] * (math.pi / 2 - r["theta_o0"]) ** 2 + 0.5 * r["kappa_a"] * (-math.pi - r["theta_a0"]) ** 2
    v0_sq = (1.8 ** 2) * 2 * e0 * GAIN_MAX
    return r["y_p0"] + v0_sq / (2 * 0.2 * 9.81)


def impossible_rows(out: Path, limit=3) -> list[str]:
    """Rows with status ok whose numbers are non-finite or impossible, and
    failed rows with an outcome. Reads every part under shots/ or trials/
    with pyarrow; returns descriptions of the first problems."""
    import pyarrow.parquet as pq

    problems = []
    try:
        target = float(json.loads((out / "manifest.json").read_text())["manifest"].get("target", 7.0))
    except Exception:
        target = None
    try:
        model = json.loads((out / "manifest.json").read_text())["manifest"].get("model", "lagrange")
    except Exception:
        model = None
    parts = []
    for top in ("shots", "trials"):
        base = out / top
        if base.is_dir():
            parts += sorted(base.rglob("*.parquet"))
    for p in parts:
        if p.name.startswith("."):
            continue
        try:
            t = pq.read_table(p)
        except Exception as e:
            problems.append(f"{p.relative_to(out)}: unreadable by pyarrow: {e}")
            continue
        cols = {n: t.column(n).to_pylist() for n in t.column_names}
        status = cols.get("status")
        if status is None:
            problems.append(f"{p.relative_to(out)}: no status column")
            continue
        floats = [n for n in t.column_names if str(t.schema.field(n).type) == "double"]
        for i, s in enumerate(status):
            where = f"{p.relative_to(out)} row {i}"
            if s not in STATUSES:
                problems.append(f"{where}: status {s!r}")
                continue
            if s != "ok":
                for n in OUTCOME:
                    if n in cols and cols[n][i] is not None:
                        problems.append(f"{where}: status {s} but {n} = {cols[n][i]!r}")
                        break
                continue
            r = {n: cols[n][i] for n in floats}
            bad = [n for n, v in r.items() if v is None or not math.isfinite(v)]
            if bad:
                problems.append(f"{where}: status ok but {bad[0]} = {r[bad[0]]!r}")
            elif r.get("puck_speed", 0) < 0:
                problems.append(f"{where}: status ok but puck_speed = {r['puck_speed']!r} < 0")
            elif "y_final" in r and model == "lagrange" and r["y_final"] > energy_reach(r) * (1 + 1e-6) + 1e-9:
                q = ", ".join(f"{n}={r[n]:.4g}" for n in TASK if n in r)
                problems.append(f"{where}: status ok but y_final = {r['y_final']:.3g} m beyond what the arm's energy allows "
                                f"({energy_reach(r):.3g} m) (q: {q})")
            elif "strike_time" in r and not (0 < r["strike_time"] <= HORIZON):
                problems.append(f"{where}: status ok but strike_time = {r['strike_time']!r} outside (0, {HORIZON}]")
            elif "y_final" in r and "y_p0" in r and r["y_final"] < r["y_p0"] - 1e-9:
                problems.append(f"{where}: status ok but y_final {r['y_final']!r} < y_p0 {r['y_p0']!r}")
            elif target is not None and "goal_error" in r and "y_final" in r and abs(
                r["goal_error"] - (r["y_final"] - target)
            ) > 1e-9 * max(1.0, abs(r["y_final"])):
                problems.append(f"{where}: status ok but goal_error != y_final - target")
            elif any(r.get(n, 0) < 0 for n in ("kappa_o", "c_o", "kappa_a", "c_a")):
                problems.append(f"{where}: status ok with a negative stiffness or damping")
            elif any(abs(r.get(n, 0)) > 2 * math.pi for n in ("theta_o0", "theta_a0")):
                problems.append(f"{where}: status ok with a rest angle beyond one turn")
            elif "y_p0" in r and not (0 < r["y_p0"] < 2):
                problems.append(f"{where}: status ok with y_p0 = {r['y_p0']!r} outside (0, 2L)")
            elif r.get("tangent", 0) < 0 or r.get("correction", 0) < 0:
                problems.append(f"{where}: status ok with a negative magnitude")
            if len(problems) >= limit:
                return problems
    return problems


NONFINITE_TEXT = re.compile(r"(?<![A-Za-z_])(NaN|nan|-?inf|-?Infinity)(?![A-Za-z_])")


def nonfinite_json(obj, path="") -> str | None:
    """The first null or non-finite number in a result object (not in
    keys named like errors)."""
    if isinstance(obj, dict):
        for k, v in obj.items():
            r = nonfinite_json(v, f"{path}.{k}" if path else k)
            if r:
                return r
    elif isinstance(obj, list):
        for i, v in enumerate(obj):
            r = nonfinite_json(v, f"{path}[{i}]")
            if r:
                return r
    elif obj is None:
        return f"{path} = null"
    elif isinstance(obj, float) and not math.isfinite(obj):
        return f"{path} = {obj}"
    return None
