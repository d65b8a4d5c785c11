"""Campaign 4: damage to a finished results folder.

A 2-level copy of experiments/ci-levels.json (4 parts, with summary and
report) is copied into a case folder beside a sentinel tree `outside/`
(victim files and a victim folder that planted symlinks point at), then
damaged in one of ~50 ways (bit and byte flips, truncation, appended bytes,
swapped parts, another experiment's part, deleted or edited digests, edited
manifest.json, value-changing edits of summary.parquet and summary.md,
symlinks at every temporary name and at data paths, symlinked shots/,
figures/ and .locks/, dangling and foreign leases, stray files, unreadable
files). Then `verify`, `status`, `summarize`, `report` (in one of two
orders) and `run` (resume) run on it, and after clearing what was planted
a last `run`.

Oracles (see README.md): no write outside OUT (the sentinel tree's listing
and bytes unchanged after every command); no damaged file accepted; the
commands agree; no lease blocks the folder for good; recovery to the
reference's bytes; no panic, no hang.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import socket
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import harness as H

CAMPAIGN = "corruptions"

FIGS = ["fig2_angles", "fig3_mallet_path", "fig4_gem_plane", "fig5_shots", "fig6_histograms", "sweep_goal_std"]

# Categories: what the damage is, and so what the commands owe.
DATA = "data"          # a part or digest changed, swapped or foreign
MISSING = "missing"    # a part or digest gone
STRAY = "stray"        # a file the plan does not name
SUMMARY = "summary"    # summary.parquet or summary.md changed (values)
MANIFEST = "manifest"  # manifest.json changed
REPORT = "report"      # report.json / report.md changed
LINK = "symlink"       # a planted symlink
LEASE = "lease"        # a planted lease
PERM = "unreadable"    # chmod 000


class Case:
    def __init__(self, root: Path, i: int, ref: Path, foreign: Path):
        self.dir = root / f"c{i:04d}"
        H.rm_tree(self.dir)
        self.dir.mkdir(parents=True)
        self.out = self.dir / "out"
        shutil.copytree(ref, self.out, symlinks=True)
        self.outside = self.dir / "outside"
        (self.outside / "victimdir").mkdir(parents=True)
        (self.outside / "victim").write_bytes(b"victim: must never change\n")
        (self.outside / "victimdir" / "keep.txt").write_bytes(b"keep\n")
        self.foreign = foreign
        self.planted: list[Path] = []  # removed when clearing
        self.restore: list[tuple[Path, Path]] = []  # (path, ref copy) put back when clearing
        self.chmods: list[Path] = []

    def parts(self):
        return sorted((self.out / "shots").rglob("part-*.parquet"))

    def digests(self):
        return sorted((self.out / "digests").rglob("*.sha256"))

    def digest_of(self, part: Path) -> Path:
        rel = part.relative_to(self.out / "shots")
        return self.out / "digests" / (str(rel) + ".sha256")

    def plant_link(self, at: Path, target: Path):
        if os.path.lexists(at):
            H.rm_tree(at)
        at.parent.mkdir(parents=True, exist_ok=True)
        os.symlink(target, at)
        self.planted.append(at)


def flip_bit(p: Path, rng, lo=0):
    b = bytearray(p.read_bytes())
    i = rng.randrange(lo, len(b))
    b[i] ^= 1 << rng.randrange(8)
    p.write_bytes(bytes(b))
    return i


def edit_digit(p: Path, rng, avoid: tuple[int, int] | None = None) -> int | None:
    t = p.read_bytes()
    spots = [i for i, c in enumerate(t) if 48 <= c <= 57 and not (avoid and avoid[0] <= i < avoid[1])]
    if not spots:
        return None
    i = rng.choice(spots)
    b = bytearray(t)
    b[i] = 48 + (b[i] - 48 + rng.randrange(1, 10)) % 10
    p.write_bytes(bytes(b))
    return i


def summary_value_flip(p: Path, rng) -> str:
    """Flip a low mantissa bit of one stored float of summary.parquet, found
    by its bytes; fall back to a random bit. Says whether the decoded table
    changed (then the damage changes a value) or not."""
    import pyarrow.parquet as pq
    import struct

    before = pq.read_table(p)
    data = p.read_bytes()
    cands = []
    for name in before.column_names:
        col = before.column(name)
        if str(col.type) != "double":
            continue
        for v in col.to_pylist():
            if v is not None and v != 0.0:
                pat = struct.pack("<d", v)
                at = data.find(pat)
                if at >= 0:
                    cands.append(at)
    b = bytearray(data)
    if cands:
        at = rng.choice(cands)
        b[at + rng.randrange(0, 3)] ^= 1 << rng.randrange(8)
        how = "a low mantissa bit of a stored float"
    else:
        at = rng.randrange(len(b))
        b[at] ^= 1 << rng.randrange(8)
        how = "a random bit"
    p.write_bytes(bytes(b))
    try:
        after = pq.read_table(p)
        changed = not after.equals(before)
    except Exception:
        changed = True
    return f"{how} at byte {at}" + ("" if changed else " (decodes to the same values)"), changed


def lease_text(host, pid=999999, timeout=60, claim="the whole folder", command="run"):
    return (f"airgem-lease 1\nclaim {claim}\ncommand {command}\nhost {host}\npid {pid}\n"
            f"started {int(time.time())}\ntimeout {timeout}\nnonce fuzz.{pid}.1.0\n")


# ------------------------------------------------------------ the damage

def m_part_bitflip(c, rng, v=None):
    p = rng.choice(c.parts())
    i = flip_bit(p, rng)
    return DATA, f"flip one bit of {rel(c, p)} at byte {i}"


def m_part_byte(c, rng, v=None):
    p = rng.choice(c.parts())
    b = bytearray(p.read_bytes())
    i = rng.randrange(len(b))
    b[i] = (b[i] + rng.randrange(1, 256)) % 256
    p.write_bytes(bytes(b))
    return DATA, f"change byte {i} of {rel(c, p)}"


def m_part_truncate(c, rng, v=None):
    p = rng.choice(c.parts())
    n = p.stat().st_size
    k = rng.choice([0, 1, 4, rng.randrange(n), n - 1, n - 8])
    with open(p, "r+b") as f:
        f.truncate(k)
    return DATA, f"truncate {rel(c, p)} to {k} of {n} bytes"


def m_part_append(c, rng, v=None):
    p = rng.choice(c.parts())
    junk = rng.choice([b"\0", b"PAR1", os.urandom(0) + bytes(rng.randrange(256) for _ in range(64))])
    with open(p, "ab") as f:
        f.write(junk)
    return DATA, f"append {len(junk)} bytes to {rel(c, p)}"


def m_swap_parts(c, rng, v=None):
    ps = c.parts()
    a, b = rng.sample(ps, 2)
    with_digests = v if v is not None else rng.random() < 0.5
    pairs = [(a, b)] + ([(c.digest_of(a), c.digest_of(b))] if with_digests else [])
    for x, y in pairs:
        tmp = x.with_name(x.name + ".swap")
        os.rename(x, tmp)
        os.rename(y, x)
        os.rename(tmp, y)
    # digest files name their part: after a swap with digests, their text names the other path
    return DATA, f"swap {rel(c, a)} and {rel(c, b)}" + (" with their digests" if with_digests else "")


def m_foreign_part(c, rng, v=None):
    p = rng.choice(c.parts())
    fp = c.foreign / p.relative_to(c.out)
    shutil.copy(fp, p)
    with_digest = v if v is not None else rng.random() < 0.5
    if with_digest:
        shutil.copy(c.foreign / c.digest_of(p).relative_to(c.out), c.digest_of(p))
    return DATA, f"replace {rel(c, p)} by another experiment's part" + (" and digest" if with_digest else "")


def digest_category(c, d, part_category):
    """The summary's and the report's digests (at the top of digests/) are
    theirs, not a part's: their damage is the summary's or the report's."""
    name = d.relative_to(c.out / "digests").as_posix()
    if name.startswith("summary."):
        return SUMMARY
    if name == "report.sha256":
        return REPORT
    return part_category


def m_delete_digest(c, rng, v=None):
    d = rng.choice(c.digests())
    d.unlink()
    return digest_category(c, d, MISSING), f"delete {rel(c, d)}"


def m_delete_part(c, rng, v=None):
    p = rng.choice(c.parts())
    p.unlink()
    return MISSING, f"delete {rel(c, p)}"


def m_edit_digest(c, rng, v=None):
    d = rng.choice(c.digests())
    t = d.read_text()
    how = v or rng.choice(["hex", "path", "empty", "two-lines", "upper", "other-part"])
    if how == "hex":
        i = rng.randrange(64)
        t = t[:i] + ("0" if t[i] != "0" else "1") + t[i + 1:]
    elif how == "path":
        # A part's digest names part-9NNNN; a summary's or the report's
        # (no "part-" in it) names a file in another folder.
        t = t.replace("part-", "part-9", 1) if "part-" in t else t.replace("  ", "  moved/", 1)
    elif how == "empty":
        t = ""
    elif how == "two-lines":
        t = t + t
    elif how == "upper":
        t = t[:64].upper().replace("A", "B") + t[64:]
    else:
        other = [x for x in c.digests() if x != d][0]
        t = other.read_text()
    d.write_text(t)
    return digest_category(c, d, DATA), f"edit {rel(c, d)} ({how})"


def m_manifest(c, rng, v=None):
    p = c.out / "manifest.json"
    t = p.read_text()
    how = v or rng.choice(["digit", "digit", "engine", "truncate", "bitflip", "drop-field", "shots"])
    if how == "digit":
        m = re.search(r'"description":\s*"(?:[^"\\]|\\.)*"', t)
        i = edit_digit(p, rng, avoid=(m.start(), m.end()) if m else None)
        return MANIFEST, f"change a digit of manifest.json at byte {i}"
    if how == "engine":
        t = t.replace("airgem 0.", "airgem 9.", 1)
    elif how == "truncate":
        t = t[: rng.randrange(len(t))]
    elif how == "bitflip":
        m = re.search(r'"description":\s*"(?:[^"\\]|\\.)*"', t)
        b = bytearray(t.encode())
        while True:
            i = rng.randrange(len(b))
            if not (m and m.start() <= i < m.end()):
                break
        b[i] ^= 1 << rng.randrange(7)
        p.write_bytes(bytes(b))
        return MANIFEST, f"flip a bit of manifest.json at byte {i}"
    elif how == "drop-field":
        j = json.loads(t)
        k = rng.choice(["derived_digest", "rows_digest", "identity", "manifest_hash"])
        del j[k]
        t = json.dumps(j, indent=2)
        how += " " + k
    elif how == "shots":
        j = json.loads(t)
        j["manifest"]["shots"] = j["manifest"]["shots"] + 1
        t = json.dumps(j, indent=2)
    p.write_text(t)
    return MANIFEST, f"manifest.json: {how}"


def m_summary_parquet(c, rng, v=None):
    p = c.out / "summary.parquet"
    how = v or rng.choice(["value", "value", "value", "truncate", "delete", "foreign", "append"])
    if how == "value":
        what, changed = summary_value_flip(p, rng)
        return (SUMMARY if changed else "benign"), f"summary.parquet: flip {what}"
    if how == "truncate":
        with open(p, "r+b") as f:
            f.truncate(rng.randrange(p.stat().st_size))
    elif how == "delete":
        p.unlink()
        return SUMMARY, "delete summary.parquet"
    elif how == "foreign":
        shutil.copy(c.foreign / "summary.parquet", p)
    else:
        with open(p, "ab") as f:
            f.write(b"\0\0\0\0")
    return SUMMARY, f"summary.parquet: {how}"


def m_summary_md(c, rng, v=None):
    p = c.out / "summary.md"
    how = v or rng.choice(["digit", "digit", "truncate", "delete"])
    if how == "digit":
        i = edit_digit(p, rng)
        return SUMMARY, f"summary.md: change a digit at byte {i}"
    if how == "truncate":
        with open(p, "r+b") as f:
            f.truncate(rng.randrange(p.stat().st_size))
        return SUMMARY, "summary.md: truncate"
    p.unlink()
    return SUMMARY, "delete summary.md"


def m_report(c, rng, v=None):
    which = v or rng.choice(["report.json", "report.md"])
    p = c.out / which
    i = edit_digit(p, rng)
    return REPORT, f"{which}: change a digit at byte {i}"


TMP_NAMES = [".summary.parquet.tmp", ".summary.md.tmp", ".report.md.tmp", ".report.html.tmp", ".report.json.tmp"]


def m_link_tmp(c, rng, v=None):
    name, tgt = v or (rng.choice(TMP_NAMES + ["figures.png", "figures.svg"]), rng.choice(["victim", "victim", "ghost"]))
    if name.startswith("figures"):
        f = rng.choice(FIGS) + name[len("figures"):]
        at = c.out / "figures" / f".{f}.tmp"
    else:
        at = c.out / name
    target = c.outside / tgt
    c.plant_link(at, target)
    return LINK, f"symlink {rel(c, at)} -> {rel(c, target)}"


def m_link_part_tmp(c, rng, v=None):
    p = rng.choice(c.parts())
    kind, tgt = v or (rng.choice(["part", "digest"]), rng.choice(["victim", "ghost"]))
    if kind == "part":
        p.unlink()
        c.digest_of(p).unlink()
        at = p.with_name("." + p.name + ".tmp")
    else:
        d = c.digest_of(p)
        d.unlink()
        at = d.with_name("." + d.name + ".tmp")
    target = c.outside / tgt
    c.plant_link(at, target)
    return LINK, f"delete {'the part and digest' if kind == 'part' else 'the digest'} of {rel(c, p)} and symlink {rel(c, at)} -> {rel(c, target)}"


def m_link_data(c, rng, v=None):
    what, tgt = v or (rng.choice(["part", "digest", "summary.parquet", "summary.md", "report.md", "manifest.json"]),
                      rng.choice(["copy", "victim"]))
    if what == "part":
        at = rng.choice(c.parts())
    elif what == "digest":
        at = rng.choice(c.digests())
    else:
        at = c.out / what
    # the victim is a copy of the file itself, so a reader may well accept it
    copy = c.outside / ("copy-" + at.name)
    shutil.copy(at, copy)
    target = copy if tgt == "copy" else c.outside / "victim"
    c.restore.append((at, Path("ref") / at.relative_to(c.out)))
    os.unlink(at)
    os.symlink(target, at)
    c.planted.append(at)
    return LINK, f"replace {rel(c, at)} by a symlink -> {rel(c, target)}"


def m_link_dir(c, rng, v=None):
    what, how = v or (rng.choice(["shots", "figures", ".locks", "digests"]), rng.choice(["empty", "copy"]))
    how = how if what != ".locks" else "empty"
    at = c.out / what
    if how == "copy":
        target = c.outside / ("copy-" + what.strip("."))
        shutil.copytree(at, target, symlinks=True)
        # one part or figure missing there, so a writer has work to do
        files = sorted(x for x in target.rglob("*") if x.is_file())
        if files:
            rng.choice(files).unlink()
    else:
        target = c.outside / "victimdir"
    c.restore.append((at, Path("ref") / what))
    H.rm_tree(at)
    os.symlink(target, at)
    c.planted.append(at)
    return LINK, f"replace {what}/ by a symlink -> {rel(c, target)} ({'a copy less one file' if how == 'copy' else 'a victim folder'})"


def m_link_lease(c, rng, v=None):
    name, tgt = v or (rng.choice(["all.lease", "shard-0-of-2.lease", "mutex"]), rng.choice(["ghost", "victim"]))
    at = c.out / ".locks" / name
    target = c.outside / tgt
    c.plant_link(at, target)
    return LEASE, f"symlink .locks/{name} -> {rel(c, target)}" + (" (dangling)" if target.name == "ghost" else "")


STRAYS = ["shots/stray.txt", "extra-part", "level-folder", "digest-stray", "digest-level00", "dot-file"]
LEASES = ["same-host-huge-timeout", "same-host-future-mtime", "foreign-huge-timeout", "foreign-future-mtime",
          "garbage-old", "garbage-expiring", "foreign-shard-huge-timeout", "foreign-expiring"]


def m_stray(c, rng, v=None):
    lv = sorted((c.out / "shots").iterdir())[0].name  # level=0
    how = v or rng.choice(STRAYS)
    if how == "shots/stray.txt":
        at = c.out / "shots" / "stray.txt"
        at.write_text("stray\n")
    elif how == "extra-part":
        at = c.out / "shots" / lv / "part-00099.parquet"
        shutil.copy(c.parts()[0], at)
    elif how == "level-folder":
        at = c.out / "shots" / "level=12"
        at.mkdir()
        shutil.copy(c.parts()[0], at / "part-00000.parquet")
    elif how == "digest-stray":
        at = c.out / "digests" / lv / "x.sha256"
        at.write_text("0" * 64 + "  shots/x\n")
    elif how == "digest-level00":
        at = c.out / "digests" / "level=00"
        at.mkdir()
        (at / "x.sha256").write_text("0" * 64 + "  shots/x\n")
    else:
        at = c.out / "shots" / lv / ".hidden.parquet"
        shutil.copy(c.parts()[0], at)
        c.planted.append(at)
        return "benign", f"stray hidden file {rel(c, at)} (readers skip dot files)"
    c.planted.append(at)
    return STRAY, f"stray {rel(c, at)}"


def m_unreadable(c, rng, v=None):
    choices = {"part": rng.choice(c.parts()), "digest": rng.choice(c.digests()), "manifest": c.out / "manifest.json",
               "summary": c.out / "summary.parquet", "shots": c.out / "shots"}
    p = choices[v or rng.choice(sorted(choices))]
    os.chmod(p, 0)
    c.chmods.append(p)
    try:
        if p.is_dir():
            os.listdir(p)
        else:
            open(p, "rb").close()
        readable = True
    except OSError:
        readable = False
    if readable:
        return "skip-root", f"chmod 000 {rel(c, p)} (still readable: running as root)"
    return PERM, f"chmod 000 {rel(c, p)}"


def m_lease(c, rng, v=None):
    host = socket.gethostname()
    how = v or rng.choice(LEASES)
    d = c.out / ".locks"
    d.mkdir(exist_ok=True)
    at = d / ("shard-1-of-2.lease" if "shard" in how else "all.lease")
    claim = "shard 1/2" if "shard" in how else "the whole folder"
    if how == "same-host-huge-timeout":
        at.write_text(lease_text(os.uname().nodename, timeout=2**64 - 1))
    elif how == "same-host-future-mtime":
        at.write_text(lease_text(os.uname().nodename))
        os.utime(at, (time.time() + 10 * 365 * 86400,) * 2)
    elif how in ("foreign-huge-timeout", "foreign-shard-huge-timeout"):
        at.write_text(lease_text("fuzz-other-host", timeout=2**64 - 1, claim=claim))
    elif how == "foreign-future-mtime":
        at.write_text(lease_text("fuzz-other-host", timeout=1))
        os.utime(at, (time.time() + 10 * 365 * 86400,) * 2)
    elif how == "garbage-old":
        at.write_bytes(b"\xff\xfe garbage\n")
        os.utime(at, (time.time() - 3600,) * 2)
    elif how == "garbage-expiring":
        at.write_bytes(b"airgem-lease 1\nclaim nonsense\n")
        os.utime(at, (time.time() - 58,) * 2)
    else:  # foreign-expiring: a lease of another host that is 2 s from expiry
        at.write_text(lease_text("fuzz-other-host", timeout=3))
        os.utime(at, (time.time() - 2,) * 2)
    c.planted.append(at)
    return LEASE, f"lease {how} at .locks/{at.name}"


def _x(a, b):
    return [(x, y) for x in a for y in b]


# (mutation, weight of the random draws, the variants each drawn once first)
MUTATIONS = [
    (m_part_bitflip, 3, [None]), (m_part_byte, 2, [None]), (m_part_truncate, 2, [None]), (m_part_append, 2, [None]),
    (m_swap_parts, 2, [False, True]), (m_foreign_part, 2, [False, True]), (m_delete_digest, 1, [None]),
    (m_delete_part, 1, [None]), (m_edit_digest, 2, ["hex", "path", "empty", "two-lines", "upper", "other-part"]),
    (m_manifest, 3, ["digit", "engine", "truncate", "bitflip", "drop-field", "shots"]),
    (m_summary_parquet, 4, ["value", "value", "truncate", "delete", "foreign", "append"]),
    (m_summary_md, 2, ["digit", "truncate", "delete"]), (m_report, 1, ["report.json", "report.md"]),
    (m_link_tmp, 5, _x(TMP_NAMES + ["figures.png", "figures.svg"], ["victim", "ghost"])),
    (m_link_part_tmp, 2, _x(["part", "digest"], ["victim", "ghost"])),
    (m_link_data, 3, _x(["part", "digest", "summary.parquet", "summary.md", "report.md", "manifest.json"], ["copy", "victim"])),
    (m_link_dir, 3, _x(["shots", "figures", "digests"], ["empty", "copy"]) + [(".locks", "empty")]),
    (m_link_lease, 2, _x(["all.lease", "shard-0-of-2.lease", "mutex"], ["ghost", "victim"])),
    (m_stray, 3, STRAYS), (m_unreadable, 1, ["part", "digest", "manifest", "summary", "shots"]), (m_lease, 3, LEASES),
]


def plan(ctx, n):
    """Every variant once, then seeded random draws up to n cases."""
    fixed = [(f, v) for f, _w, vs in MUTATIONS for v in vs]
    if ctx.quick:
        rng = ctx.rng(CAMPAIGN, "quick")
        must = [(f, v) for f, v in fixed if f is m_link_tmp and v == (".summary.parquet.tmp", "victim")]
        fixed = must + rng.sample(fixed, n - len(must))
    fns = [f for f, w, _vs in MUTATIONS for _ in range(w)]
    rnd = [(ctx.rng(CAMPAIGN, "draw", i).choice(fns), None) for i in range(max(0, n - len(fixed)))]
    return fixed + rnd


def rel(c, p: Path) -> str:
    try:
        return str(p.relative_to(c.dir))
    except ValueError:
        return str(p)


# ------------------------------------------------------------ the oracles


def run_case(ctx, i, fn, variant, root, ref, foreign, ref_hash, mpath):
    rng = ctx.rng(CAMPAIGN, i)
    c = Case(root, i, ref, foreign)
    category, desc = fn(c, rng, variant)
    ctx.stat(CAMPAIGN, f"{category}")
    if category == "skip-root":
        ctx.note(f"corruptions: chmod 000 cases skipped: running as root, chmod does not deny reads ({desc})")
        for p in c.chmods:
            os.chmod(p, 0o755 if p.is_dir() else 0o644)
        H.rm_tree(c.dir)
        return
    tar = H.keep_tree(c.dir, root, name=f".c{i:04d}.tar")  # the damaged state, for reproductions
    sentinel = H.snapshot(c.outside)
    out = c.out
    RUN = [ctx.bin, "run", str(mpath), "--out", str(out), "--quiet", "--threads", "1"]
    cmds = [("verify", [ctx.bin, "verify", str(out)]), ("status", [ctx.bin, "status", str(out)])]
    order_b = i % 2 == 1
    rs = [("report", [ctx.bin, "report", str(out)]), ("summarize", [ctx.bin, "summarize", str(out)])]
    cmds += rs if order_b else rs[::-1]
    cmds.append(("run", RUN))
    history: list[list[str]] = []
    sig_base = f"{fn.__name__[2:]}"

    def keep_upto(argv_list):
        def keep(ddir):
            shutil.copy(tar, ddir / "input.tar")
            shutil.copy(mpath, ddir / mpath.name)
            pre = H.restore_prelude(ddir / "input.tar", c.dir)
            return H.write_repro(ddir, argv_list, cwd=str(root), prelude=pre)
        return keep

    res = {}
    wrote_outside: list[str] = []

    def do(name, argv, phase="", timeout=H.HANG_SECONDS):
        history.append(argv)
        keep = keep_upto(list(history))
        r = H.run(argv, root, timeout=timeout)
        res[name] = r
        what = f"{desc}: {name}{phase}"
        ctx.check(CAMPAIGN, "no hang", not r.timed_out, f"{sig_base}: {name}", f"{what} {r.brief()}", argv, keep)
        ctx.check(CAMPAIGN, "no panic / signal death", not (r.panicked or r.signalled), f"{sig_base}: {name}", f"{what} {r.brief()}", argv, keep)
        now = H.snapshot(c.outside)
        changed = sorted(k for k in set(now) | set(sentinel) if now.get(k) != sentinel.get(k))
        ctx.check(CAMPAIGN, "no write outside OUT", not changed, f"{sig_base}: {planted_key(desc)}", tag=name, detail=
                  f"{what} (exit {r.rc}) changed outside/{', outside/'.join(changed[:3])}"
                  + (f" (victim now starts {(c.outside / 'victim').read_bytes()[:4]!r})" if 'victim' in changed and (c.outside / 'victim').is_file() else ""),
                  argv=argv, keep=keep)
        if changed:
            wrote_outside.append(name)
            # the new state is the baseline of the next command: one write is counted once
            sentinel.clear()
            sentinel.update(now)
        if r.rc not in (0, None) and not r.signalled:
            lines = r.error_lines()
            # verify and status print their findings on stdout: stderr has one
            # error line; status's exit 3 is a verdict, "OUT: incomplete: ..."
            verdict = name == "status" and r.rc == 3 and len(lines) == 1 and ": incomplete" in lines[0]
            ok = verdict or (len(lines) == 1 and lines[0].startswith("error: "))
            ctx.check(CAMPAIGN, "one error line", ok, f"{sig_base}: {name} exit {r.rc}", f"{what}: {len(lines)} stderr lines {lines[:2]!r}", argv, keep)
        return r

    intact_parts = category in (SUMMARY, REPORT, "benign")
    for name, argv in cmds:
        r = do(name, argv)
        if r.timed_out:
            break
        keep = keep_upto(list(history))
        if name == "verify":
            # A summary changed in place is damage; a deleted summary digest
            # leaves it "not known to be current", which verify accepts.
            if category in (DATA, MISSING, STRAY, MANIFEST, PERM) or (
                category == SUMMARY and not desc.startswith("delete")
            ):
                ctx.check(CAMPAIGN, "no damaged file accepted", r.rc != 0, f"{sig_base}: verify exit 0",
                          f"{desc}: verify exits 0", argv, keep)
        if name == "status":
            says_current = "summary: current" in r.stdout
            if category == SUMMARY:
                ctx.check(CAMPAIGN, "status: no 'summary: current' for a changed summary", not says_current,
                          f"{sig_base}", f"{desc}: status says 'summary: current' (exit {r.rc})", argv, keep, tag=desc_key(desc))
            if category == REPORT:
                ctx.check(CAMPAIGN, "status: no 'report: current' for a changed report", "report: current" not in r.stdout,
                          f"{sig_base}", f"{desc}: status says 'report: current' (exit {r.rc})", argv, keep, tag=desc_key(desc))
            # agreement with verify
            v = res["verify"]
            if v.rc not in (0, None):
                ctx.check(CAMPAIGN, "commands agree", r.rc != 0, f"{sig_base}: status 0 while another command refuses",
                          f"{desc}: verify exits {v.rc} but status exits 0", argv, keep, tag=f"verify: {desc_key(desc)}")
        if name in ("summarize", "report"):
            if category in (DATA, STRAY, MANIFEST, PERM):
                ctx.check(CAMPAIGN, "no damaged file accepted", r.rc != 0, f"{sig_base}: {name} exit 0",
                          f"{desc}: {name} exits 0 on a folder with a damaged file", argv, keep)
            if r.rc not in (0, None) and category in (DATA, MISSING, STRAY, MANIFEST, SUMMARY) and res["status"].rc == 0 \
                    and not (name == "report" and not order_b):
                ctx.check(CAMPAIGN, "commands agree", False, f"{sig_base}: status 0 while another command refuses",
                          f"{desc}: {name} exits {r.rc} but status exits 0: {r.error_lines()[-1:]}", argv, keep,
                          tag=f"{name}: {desc_key(desc)}")
            if name == "report" and r.rc == 0 and intact_parts and order_b:
                # drawn before summarize: from a damaged summary, if it reads it
                got = H.data_hashes(out, with_report=True)
                d = H.diff_hashes({k: v for k, v in got.items() if k.startswith(("report", "figures"))},
                                  {k: v for k, v in ref_hash.items() if k.startswith(("report", "figures"))})
                ctx.check(CAMPAIGN, "no damaged file accepted", not d, f"{sig_base}: report draws other bytes",
                          f"{desc}: report exits 0 but its files differ from the reference: {d}", argv, keep)
            if name == "summarize" and r.rc == 0 and intact_parts:
                got = H.data_hashes(out)
                d = H.diff_hashes({k: v for k, v in got.items() if k.startswith("summary")},
                                  {k: v for k, v in ref_hash.items() if k.startswith("summary")})
                ctx.check(CAMPAIGN, "no damaged file accepted", not d, f"{sig_base}: summarize writes other bytes",
                          f"{desc}: summarize exits 0 but summary differs from the reference: {d}", argv, keep)
        if name == "run":
            keep = keep_upto(list(history))
            if category in (DATA, MISSING, SUMMARY, REPORT, "benign"):
                ctx.check(CAMPAIGN, "resume redoes the damage", r.rc == 0, f"{sig_base}: resume exit {r.rc}",
                          f"{desc}: resume {r.brief()}", argv, keep)
            if r.rc == 0 and not (category == LINK and wrote_outside):
                # (a symlinked folder that was written through shows the outside files: counted above)
                d = H.diff_hashes(H.data_hashes(out, with_report=True), ref_hash)
                ctx.check(CAMPAIGN, "no damaged file accepted", not d, f"{sig_base}: resume exit 0, bytes differ",
                          f"{desc}: resume exits 0 but the folder differs from the reference: {d}", argv, keep)
            if category == LEASE and r.rc == 1 and "held by" in r.stderr:
                m = re.search(r"expires in (\d+) s", r.stderr)
                n = int(m.group(1)) if m else None
                if n is None or n > 86400:
                    ctx.check(CAMPAIGN, "no lease blocks the folder for good", False, f"{sig_base}: {desc_key(desc)}",
                              f"{desc}: resume refused, the lease expires in {n} s", argv, keep)
                elif n <= 10:
                    time.sleep(n + 1.2)
                    r2 = do("run", RUN, " (again, after the stated expiry)")
                    ctx.check(CAMPAIGN, "no lease blocks the folder for good", r2.rc == 0, f"{sig_base}: {desc_key(desc)}",
                              f"{desc}: resume refused saying the lease expires in {n} s; {n + 1.2:.1f} s later: {r2.brief()}",
                              RUN, keep_upto(list(history)))
                else:
                    ctx.stat(CAMPAIGN, "lease blocks within its stated timeout (not waited)")
            elif category == LEASE and r.rc not in (0, None):
                ctx.check(CAMPAIGN, "no lease blocks the folder for good", False, f"{sig_base}: {desc_key(desc)}",
                          f"{desc}: resume {r.brief()}", argv, keep)
    # clear what was planted and recover
    for p in c.chmods:
        try:
            os.chmod(p, 0o755 if p.is_dir() else 0o644)
        except OSError:
            pass
    for p in c.planted:
        if os.path.lexists(p):
            H.rm_tree(p)
    for at, src in c.restore:
        if not os.path.lexists(at):
            s = ref / src.relative_to("ref")
            if s.is_dir():
                shutil.copytree(s, at, symlinks=True)
            else:
                shutil.copy(s, at)
    if category == MANIFEST:
        shutil.copy(ref / "manifest.json", out / "manifest.json")
    fin = do("run", RUN, " (after clearing)")
    keep = keep_upto(list(history))
    if not fin.timed_out:
        d = H.diff_hashes(H.data_hashes(out, with_report=True), ref_hash) if fin.rc == 0 else f"run {fin.brief()}"
        v = do("verify", [ctx.bin, "verify", str(out)], " (final)")
        if v.rc != 0:
            d = (d + "; " if d else "") + f"verify {v.brief()}"
        ctx.check(CAMPAIGN, "recovers to the reference bytes", not d, f"{sig_base}: {desc_key(desc)}",
                  f"{desc}: after clearing, {d}", RUN, keep)
    os.unlink(tar)
    H.rm_tree(c.dir)


def desc_key(desc: str) -> str:
    """A short, number-free form of a description, for signatures."""
    d = re.sub(r"at byte \d+", "", desc)
    d = re.sub(r"level=\d+/part-\d+", "PART", d)
    d = re.sub(r"fig\w+\.(png|svg)", "FIG", d)
    d = re.sub(r"\d+", "N", d)
    return d.strip()


def planted_key(desc: str) -> str:
    """What was planted, without where it points."""
    return desc_key(desc.split(" -> ")[0])




def campaign(ctx, repo: Path) -> None:
    root = ctx.work / "corrupt"
    H.rm_tree(root)
    root.mkdir(parents=True)
    m = json.loads((repo / "experiments" / "ci-levels.json").read_text())
    m["levels"] = {"logspace": [-2, 1, 2]}
    mpath = root / "l2.json"
    mpath.write_text(json.dumps(m))
    m2 = dict(m, seed=8)
    fpath = root / "foreign.json"
    fpath.write_text(json.dumps(m2))
    ref = root / "ref"
    foreign = root / "foreign"
    for mp, o in ((mpath, ref), (fpath, foreign)):
        r = H.run([ctx.bin, "run", str(mp), "--out", str(o), "--quiet", "--threads", "1"], root, timeout=60)
        if r.rc != 0:
            raise SystemExit(f"corruptions: the reference run failed: {r.brief()}")
    ref_hash = H.data_hashes(ref, with_report=True)
    if os.geteuid() == 0:
        ctx.note("corruptions: running as root: chmod 000 does not deny reads, so those cases are skipped (counted as skip-root)")
    cases = plan(ctx, 24 if ctx.quick else 230)
    with ThreadPoolExecutor(ctx.workers) as ex:
        list(ex.map(lambda a: run_case(ctx, a[0], a[1][0], a[1][1], root, ref, foreign, ref_hash, mpath), enumerate(cases)))
