"""Campaign 1: mutated manifests fed to `airgem run`.

The four shipped CI manifests are first shrunk (a few shots, 1-3 levels),
then mutated: a systematic part (every numeric leaf times every extreme
number; every field deleted; every field given a string) and a random part
(deletions, duplicates, renames, wrong types, unknown components, empty
values, deep nesting, byte truncation, non-UTF-8 bytes, UTF-16/32 and BOMs,
syntax errors, combinations). Each manifest is run with
`airgem run M --out OUT --quiet --no-report` (one in eight without
--no-report), in its own case folder as the working directory.
"""

from __future__ import annotations

import copy
import json
import math
import os
import shutil
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import harness as H

CAMPAIGN = "manifests"

SHRINK = {
    "ci-small": {"shots": 20, "chunk": 10, "levels": [0.1, 1.0]},
    "ci-levels": {"shots": 12, "chunk": 6, "levels": {"logspace": [-2, 1, 3]}},
    "ci-trials": {"sequence.trials": 24, "sequence.sequences": 2, "chunk": 1},
    "thesis-fig5": {"shots": 20, "chunk": 10},
}


class Raw:
    """A JSON token written verbatim (NaN, Infinity, a 400-digit integer)."""

    def __init__(self, text: str):
        self.text = text

    def __repr__(self):
        return f"Raw({self.text!r})"


class Pairs:
    """A JSON object that may repeat a key."""

    def __init__(self, pairs):
        self.pairs = list(pairs)


def enc(v) -> str:
    if isinstance(v, Raw):
        return v.text
    if isinstance(v, Pairs):
        return "{" + ", ".join(f"{json.dumps(k)}: {enc(x)}" for k, x in v.pairs) + "}"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{json.dumps(k)}: {enc(x)}" for k, x in v.items()) + "}"
    if isinstance(v, list):
        return "[" + ", ".join(enc(x) for x in v) + "]"
    if isinstance(v, float):
        if v != v or v in (math.inf, -math.inf):
            raise ValueError("non-finite floats go through Raw")
        return repr(v)
    return json.dumps(v)


EXTREMES = [
    ("0", Raw("0")),
    ("-0.0", Raw("-0.0")),
    ("1e-308", Raw("1e-308")),
    ("-1e-308", Raw("-1e-308")),
    ("5e-324", Raw("5e-324")),
    ("1e50", Raw("1e50")),
    ("1e100", Raw("1e100")),
    ("1e200", Raw("1e200")),
    ("1.797e308", Raw("1.797e308")),
    ("-1.797e308", Raw("-1.797e308")),
    ("-1e100", Raw("-1e100")),
    ("1e400", Raw("1e400")),
    ("NaN-token", Raw("NaN")),
    ("Infinity-token", Raw("Infinity")),
    ("-Infinity-token", Raw("-Infinity")),
    ('"NaN"', "NaN"),
    ('"Infinity"', "Infinity"),
    ("2^64", Raw(str(2**64))),
    ("-2^63-1", Raw(str(-(2**63) - 1))),
    ("400-digit", Raw("9" * 400)),
    ("-1", Raw("-1")),
    ("0.5", Raw("0.5")),
]

UNKNOWN_NAMES = ["kappa_x", "KAPPA_O", "kappa_o ", "", "theta_o1", "y_p0\u0000", "k\u043e", "q", "__proto__"]

COMPONENT_HOLDERS = ("q_star", "noise.sigma", "execution_noise.sigma", "noise.correlation")


def paths(v, prefix=()):
    """Every (path, value) in a JSON tree, the root excluded; a path is a
    tuple of keys and indices."""
    out = []
    if isinstance(v, dict):
        for k, x in v.items():
            out.append((prefix + (k,), x))
            out += paths(x, prefix + (k,))
    elif isinstance(v, list):
        for i, x in enumerate(v):
            out.append((prefix + (i,), x))
            out += paths(x, prefix + (i,))
    return out


def pstr(path) -> str:
    s = ""
    for k in path:
        if isinstance(k, int):
            s += f"[{k}]"
        else:
            s += ("." if s else "") + str(k)
    return s


def get(tree, path):
    for k in path:
        tree = tree[k]
    return tree


def put(tree, path, value):
    get(tree, path[:-1])[path[-1]] = value


def delete(tree, path):
    parent = get(tree, path[:-1])
    del parent[path[-1]]


def rename(tree, path, new):
    parent = get(tree, path[:-1])
    items = [(new if k == path[-1] else k, v) for k, v in parent.items()]
    parent.clear()
    parent.update(items)


def base_manifests(repo: Path) -> dict[str, dict]:
    res = {}
    for name, shrink in SHRINK.items():
        m = json.loads((repo / "experiments" / f"{name}.json").read_text())
        for k, v in shrink.items():
            keys = k.split(".")
            put(m, tuple(keys), v)
        m["name"] = "fz-" + name
        res[name] = m
    return res


# ------------------------------------------------------------ the mutants


class Mutant:
    def __init__(self, base, op, data: bytes, fault_path=None, structural=True, no_report=True):
        self.base = base
        self.op = op  # e.g. "extreme 1e200"
        self.data = data
        self.fault_path = fault_path  # path string of the field at fault, if one is
        self.structural = structural  # valid JSON syntax (so a field path can be named)
        self.no_report = no_report


def text_of(tree) -> bytes:
    return enc(tree).encode("utf-8")


def numeric_paths(tree):
    return [p for p, v in paths(tree) if isinstance(v, (int, float)) and not isinstance(v, bool)]


def systematic(bases) -> list[Mutant]:
    res = []
    for bname, tree in bases.items():
        for p in numeric_paths(tree):
            for label, val in EXTREMES:
                t = copy.deepcopy(tree)
                put(t, p, val)
                res.append(Mutant(bname, f"extreme {label}", text_of(t), pstr(p)))
        for p, _v in paths(tree):
            t = copy.deepcopy(tree)
            delete(t, p)
            res.append(Mutant(bname, "delete", text_of(t), pstr(p)))
            t = copy.deepcopy(tree)
            put(t, p, "fuzz")
            res.append(Mutant(bname, "string", text_of(t), pstr(p)))
    return res


def deep(depth, kind):
    if kind == "array":
        return Raw("[" * depth + "1" + "]" * depth)
    return Raw('{"a": ' * depth + "1" + "}" * depth)


def random_mutant(bases, rng) -> Mutant:
    bname = rng.choice(sorted(bases))
    tree = copy.deepcopy(bases[bname])
    all_paths = paths(tree)
    op = rng.choice(
        [
            "delete", "duplicate", "rename", "wrong-type", "extreme", "unknown-component",
            "empty", "deep", "unknown-field", "big-string", "truncate", "non-utf8",
            "encoding", "syntax", "combo", "name", "levels", "subset", "correlation",
        ]
    )
    p, v = rng.choice(all_paths)
    ps = pstr(p)
    if op == "delete":
        delete(tree, p)
        return Mutant(bname, op, text_of(tree), ps)
    if op == "duplicate":
        parent = get(tree, p[:-1])
        if isinstance(parent, dict):
            pairs = list(parent.items())
            i = [k for k, _ in pairs].index(p[-1])
            pairs.insert(i + 1, (p[-1], rng.choice([copy.deepcopy(v), "dup", 0, None])))
            if p[:-1]:
                put(tree, p[:-1], Pairs(pairs))
                return Mutant(bname, op, text_of(tree), ps)
            return Mutant(bname, op, enc(Pairs(pairs)).encode(), ps)
        parent.insert(p[-1], copy.deepcopy(v))
        return Mutant(bname, "duplicate-element", text_of(tree), pstr(p[:-1]))
    if op == "rename":
        parent = get(tree, p[:-1])
        if isinstance(parent, dict):
            new = rng.choice([p[-1] + "_x", p[-1].upper(), p[-1] + " ", " " + p[-1], p[-1] + "\u200b", p[-1][:-1]])
            rename(tree, p, new)
            return Mutant(bname, op, text_of(tree), pstr(p[:-1] + (new,)))
        op = "wrong-type"
    if op == "wrong-type":
        choices = ["str", 1, 1.5, True, False, None, [], {}, [copy.deepcopy(v)], {"value": copy.deepcopy(v)}]
        put(tree, p, copy.deepcopy(rng.choice(choices)))
        return Mutant(bname, op, text_of(tree), ps)
    if op == "extreme":
        nps = numeric_paths(tree)
        p = rng.choice(nps)
        label, val = rng.choice(EXTREMES)
        put(tree, p, val)
        return Mutant(bname, f"extreme {label}", text_of(tree), pstr(p))
    if op == "unknown-component":
        holders = [h for h in COMPONENT_HOLDERS if isinstance(_get_s(tree, h), dict)]
        name = rng.choice(UNKNOWN_NAMES)
        if holders and rng.random() < 0.6:
            h = rng.choice(holders)
            hp = tuple(h.split("."))
            obj = get(tree, hp)
            obj[name] = rng.choice([1.0, 0.001, obj[next(iter(obj))] if obj else 1.0])
            return Mutant(bname, op, text_of(tree), h + "." + name)
        where = rng.choice(["subset", "solve.vary", "report.gem_view"])
        if where == "subset":
            tree["subset"] = ["kappa_o", name, "y_p0"]
        elif where == "solve.vary":
            tree["solve"] = {"target": 7.0, "vary": name}
        else:
            tree["report"] = {"gem_view": ["kappa_o", "kappa_a", name]}
        return Mutant(bname, op, text_of(tree), where)
    if op == "empty":
        if isinstance(v, str):
            put(tree, p, "")
        elif isinstance(v, list):
            put(tree, p, [])
        elif isinstance(v, dict):
            put(tree, p, {})
        else:
            put(tree, p, rng.choice(["", [], {}]))
        return Mutant(bname, op, text_of(tree), ps)
    if op == "deep":
        put(tree, p, deep(rng.choice([64, 127, 128, 129, 300, 20000]), rng.choice(["array", "object"])))
        return Mutant(bname, op, text_of(tree), ps)
    if op == "unknown-field":
        objs = [q for q, x in all_paths if isinstance(x, dict)] + [()]
        q = rng.choice(objs)
        get(tree, q)["zz_unknown"] = 1
        return Mutant(bname, op, text_of(tree), pstr(q + ("zz_unknown",)))
    if op == "big-string":
        key = rng.choice(["name", "description"])
        tree[key] = "a" * rng.choice([256, 4096, 1 << 20])
        return Mutant(bname, op + " " + key, text_of(tree), key if key == "name" else None)
    if op == "name":
        tree["name"] = rng.choice(["..", ".", "../escape", "/abs", "a/b", "", " ", "a\nb", "\u00e9", "-", "a" * 300, "con", "nul\u0000"])
        return Mutant(bname, op + " " + repr(tree["name"][:12]), text_of(tree), "name")
    if op == "levels":
        tree["levels"] = rng.choice(
            [[], [0], [0.0, 0.0], [1e308], [1e-308], [-0.0], {"logspace": [0, 0, 1]}, {"logspace": [-400, 400, 3]},
             {"logspace": [300, 310, 2]}, {"logspace": [1, -2, 3]}, {"logspace": [0, 1, 0]}, {"logspace": [0, 1]},
             {"logspace": [0, 1, 2.5]}, {"linspace": [0, 1, 2]}, [1, "2"], [[1]], Raw("[1e999]"), [1e20]]
        )
        return Mutant(bname, op, text_of(tree), "levels")
    if op == "subset":
        tree["subset"] = rng.choice([[], ["kappa_o"], ["kappa_o", "kappa_o"], ["y_p0", "kappa_o"], ["kO", "kappa_o"], "kappa_o", [1]])
        return Mutant(bname, op, text_of(tree), "subset")
    if op == "correlation":
        n = rng.choice([1, 2, 3, 4])
        val = rng.choice(
            [
                [[1.0] * n for _ in range(n)],
                [[1.0 if i == j else 0.99999999999 for j in range(n)] for i in range(n)],
                [[1.0 if i == j else -0.5 for j in range(n)] for i in range(n)],
                {"kappa_o": {"kappa_a": 1.0}},
                {"kappa_o": {"kappa_o": 0.5}},
                {"kappa_o": {"c_o": 0.5}},
                {"kappa_o": {"kappa_a": Raw("NaN")}},
                [[Raw("1e308")] * n for _ in range(n)],
            ]
        )
        tree.setdefault("noise", {})["correlation"] = val
        return Mutant(bname, op, text_of(tree), "noise.correlation")
    if op == "truncate":
        data = text_of(tree)
        cut = rng.randrange(0, len(data))
        return Mutant(bname, f"truncate", data[:cut], None, structural=False)
    if op == "non-utf8":
        data = bytearray(text_of(tree))
        junk = rng.choice([b"\xff", b"\xc3\x28", b"\xed\xa0\x80", b"\x00", b"\xc0\xaf", b"\xf8\x88\x80\x80\x80"])
        at = rng.randrange(0, len(data))
        return Mutant(bname, f"non-utf8 {junk!r}", bytes(data[:at]) + junk + bytes(data[at:]), None, structural=False)
    if op == "encoding":
        s = enc(tree)
        enc_name, data = rng.choice(
            [
                ("utf-16-le+bom", b"\xff\xfe" + s.encode("utf-16-le")),
                ("utf-16-be+bom", b"\xfe\xff" + s.encode("utf-16-be")),
                ("utf-16-le", s.encode("utf-16-le")),
                ("utf-16-be", s.encode("utf-16-be")),
                ("utf-8+bom", b"\xef\xbb\xbf" + s.encode()),
                ("utf-32", s.encode("utf-32")),
                ("latin-1 description", s.replace('"description": "', '"description": "\u00e9', 1).encode("latin-1", "replace")),
            ]
        )
        return Mutant(bname, f"encoding {enc_name}", data, None, structural=False)
    if op == "syntax":
        data = bytearray(text_of(tree))
        at = rng.randrange(0, len(data))
        how = rng.choice(["insert", "delete", "replace"])
        ch = rng.choice(b'{}[],:"\\ x0')
        if how == "insert":
            data.insert(at, ch)
        elif how == "delete":
            del data[at]
        else:
            data[at] = ch
        return Mutant(bname, f"syntax {how}", bytes(data), None, structural=False)
    # combo: two or three structural mutations in a row
    ops = []
    for _ in range(rng.choice([2, 3])):
        p, v = rng.choice(paths(tree) or [((), None)])
        if not p:
            break
        k = rng.choice(["delete", "extreme", "string", "null"])
        if k == "delete":
            delete(tree, p)
        elif k == "extreme" and isinstance(v, (int, float)) and not isinstance(v, bool):
            put(tree, p, rng.choice(EXTREMES)[1])
        elif k == "string":
            put(tree, p, "fuzz")
        else:
            put(tree, p, None)
        ops.append(f"{k}@{pstr(p)}")
    return Mutant(bname, "combo", text_of(tree), None)


def _get_s(tree, dotted):
    cur = tree
    for k in dotted.split("."):
        if not isinstance(cur, dict) or k not in cur:
            return None
        cur = cur[k]
    return cur


def generate(ctx, bases) -> list[Mutant]:
    sys_m = systematic(bases)
    rng = ctx.rng(CAMPAIGN, "generate")
    if ctx.quick:
        # a sample of the systematic ones, always with the known hang
        keep = [m for m in sys_m if m.base == "ci-small" and m.fault_path == "q_star.c_o" and m.op == "extreme 1e200"]
        sys_m = keep + rng.sample(sys_m, 60)
        n_random = 60
    else:
        n_random = max(600, 2100 - len(sys_m))
    rnd = [random_mutant(bases, ctx.rng(CAMPAIGN, "random", i)) for i in range(n_random)]
    res = sys_m + rnd
    for i, m in enumerate(res):
        if ctx.rng(CAMPAIGN, "report", i).random() < 0.125:
            m.no_report = False
    return res


# ------------------------------------------------------------ the oracles


def field_named(err: str) -> str | None:
    i = err.find("field '")
    if i < 0:
        return None
    j = err.find("'", i + 7)
    return err[i + 7 : j] if j > 0 else None


def related(named: str, fault: str) -> bool:
    norm = lambda s: s.replace("[", ".[").strip(".")
    a, b = norm(named), norm(fault)
    return a == b or a.startswith(b + ".") or b.startswith(a + ".") or a.startswith(b + "[") or b.startswith(a + "[")


def run_case(ctx, i: int, m: Mutant, root: Path) -> None:
    case = root / f"c{i:05d}"
    H.rm_tree(case)
    case.mkdir(parents=True)
    mpath = case / "m.json"
    mpath.write_bytes(m.data)
    out = case / "out"
    argv = [ctx.bin, "run", "m.json", "--out", "out", "--quiet", "--threads", "1"]
    if m.no_report:
        argv.append("--no-report")
    sig_base = f"{m.base}: {m.op}" + (f" at {m.fault_path}" if m.fault_path else "")

    def keep(ddir):
        shutil.copy(mpath, ddir / "m.json")
        return H.write_repro(ddir, [argv], cwd=str(ddir), prelude=f"cd {H.shlex.quote(str(ddir))} && rm -rf out")

    r = H.run(argv, case)
    ctx.stat(CAMPAIGN, "manifests")
    if r.timed_out:
        # confirm: alone, once more, before calling it a hang
        H.rm_tree(out)
        r2 = H.run(argv, case)
        if r2.timed_out:
            ctx.check(CAMPAIGN, "no hang > 5 s", False, f"at {m.fault_path}", f"{sig_base}: run {r2.brief()} (twice)", argv, keep,
                      tag=f"{m.base}: {m.op}")
            ctx.stat(CAMPAIGN, "hangs")
            H.rm_tree(case)
            return
        r = r2
    ctx.check(CAMPAIGN, "no hang > 5 s", True)
    ok = ctx.check(CAMPAIGN, "no panic / signal death", not (r.panicked or r.signalled), f"{m.op} at {m.fault_path}",
                   f"{sig_base}: {r.brief()}", argv, keep)
    # Exit code 0 or 2
    ctx.check(CAMPAIGN, "exit 0 or 2", r.rc in (0, 2), f"exit {r.rc}: {m.op} at {m.fault_path}", f"{sig_base}: {r.brief()}", argv, keep)
    names = sorted(os.listdir(case))
    if r.rc == 0:
        ctx.stat(CAMPAIGN, "accepted (exit 0)")
        ctx.check(CAMPAIGN, "no writes outside OUT", names == ["m.json", "out"], f"{m.op}",
                  f"{sig_base}: the case folder holds {names}", argv, keep)
        v = H.run([ctx.bin, "verify", "out"], case)
        ctx.check(CAMPAIGN, "exit 0 => verify 0", v.rc == 0, f"{m.op} at {m.fault_path}", f"{sig_base}: verify {v.brief()}", argv, keep)
        s = H.run([ctx.bin, "status", "out"], case)
        ctx.check(CAMPAIGN, "exit 0 => status 0", s.rc == 0, f"{m.op} at {m.fault_path}", f"{sig_base}: status {s.brief()}", argv, keep)
        for x in (v, s):
            ctx.check(CAMPAIGN, "no panic / signal death", not (x.panicked or x.signalled), f"{x.argv[1]} after {m.op}",
                      f"{sig_base}: {x.argv[1]} {x.brief()}", argv, keep)
        bad = H.impossible_rows(out)
        ctx.check(CAMPAIGN, "no NaN/impossible ok rows", not bad, f"{m.base} at {m.fault_path}", f"{sig_base}: {bad[:1]}", argv, keep,
                  tag=m.op)
    elif r.rc == 2:
        ctx.stat(CAMPAIGN, "refused (exit 2)")
        lines = r.error_lines()
        one = len(lines) == 1 and lines[0].startswith("error: ")
        ctx.check(CAMPAIGN, "one error line", one, f"{m.op}", f"{sig_base}: stderr has {len(lines)} lines: {lines[:2]!r}", argv, keep)
        ctx.check(CAMPAIGN, "no OUT on exit 2", names == ["m.json"], f"{m.op} at {m.fault_path}",
                  f"{sig_base}: after exit 2 the case folder holds {names}", argv, keep)
        if m.structural and m.fault_path and one:
            named = field_named(lines[0])
            ok_path = named is not None and named != "?"
            ctx.check(CAMPAIGN, "error names the field", ok_path, f"{m.op} at {m.fault_path}",
                      f"{sig_base}: {lines[0][:240]!r}", argv, keep)
            if ok_path and not related(named, m.fault_path):
                ctx.stat(CAMPAIGN, "error names another field (cross-field rule)")
    H.rm_tree(case)


def campaign(ctx, repo: Path) -> None:
    root = ctx.work / "manifests"
    H.rm_tree(root)
    root.mkdir(parents=True)
    bases = base_manifests(repo)
    # the shrunk bases must run: otherwise every oracle below is moot
    for name, tree in bases.items():
        d = root / f"base-{name}"
        d.mkdir()
        (d / "m.json").write_bytes(text_of(tree))
        r = H.run([ctx.bin, "run", "m.json", "--out", "out", "--quiet", "--no-report"], d)
        if r.rc != 0:
            raise SystemExit(f"the shrunk base manifest {name} does not run: {r.brief()}")
        H.rm_tree(d)
    mutants = generate(ctx, bases)
    with ThreadPoolExecutor(ctx.workers) as ex:
        list(ex.map(lambda a: run_case(ctx, a[0], a[1], root), enumerate(mutants)))
