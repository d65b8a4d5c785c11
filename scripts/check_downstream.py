#!/usr/bin/env python3
"""Read an airgem results folder the way researchers would, and cross-check it.

    python scripts/check_downstream.py OUT

Reads OUT/shots (a Hive-partitioned Parquet dataset, partition key `level`)
with pandas, DuckDB and polars; with each, checks the columns are exactly the
documented ones (plus `level` from the path) with the documented types (`shot`
an unsigned 64-bit integer, `status` a string, the rest 64-bit floats), that the
tangent coordinates t1..t{k-1} are the scaled deviation in manifest.json's
tangent_basis (with pandas), that every planned shot is a
row, and recomputes per level the number of `ok` shots and the sample std
(ddof=1) of goal_error over them, comparing with OUT/summary.parquet
(`ok`, `std_goal_error`) to 1e-9 relative. Prints one line per check and
finishes with `N passed, M failed`; exits 1 if any check failed.

A plane-task folder ("goal": "plane" in manifest.json) has the plane's
columns (the rest point x_final, y_final, its errors goal_error_x,
goal_error_y and distance goal_error, the normal coordinates n1, n2, the
linear errors linear_error_x, linear_error_y, and stick and bounces as
unsigned 32-bit integers); pandas then also recomputes per level the mean
and std of x_final and y_final, the covariance of the goal error and V_UCM,
V_ORT, dV from the rows' n and t columns, against summary.parquet, to
1e-10 relative.

A sequence experiment's folder (OUT/trials, partition keys `controller` and
`level`) gets the same checks for its trial columns, per (controller, level)
against summary.parquet's `ok` and `std_goal_error`, and a recomputation with
pandas of the pooled lag-1 autocorrelation of `normal` (each sequence centred
on its own mean) against `normal_lag1`.

Requirements: scripts/requirements.txt.
"""

import json
import math
import sys
import traceback
from pathlib import Path

# The shot-file columns of docs/output-format.md, in file order; the signed
# tangent coordinates t1..t{k-1} of a k-component subset follow "tangent"
# (see columns_for).
BASE_COLUMNS = [
    "noise",
    "shot",
    "kappa_o",
    "c_o",
    "kappa_a",
    "c_a",
    "theta_o0",
    "theta_a0",
    "y_p0",
    "y_final",
    "goal_error",
    "normal",
    "tangent",
    "linear_error",
    "strike_time",
    "puck_speed",
    "status",
]
COLUMNS = list(BASE_COLUMNS)


# The plane task's shot-file columns (t1..t{k-2} follow "tangent").
PLANE_COLUMNS = [
    "noise", "shot", "kappa_o", "c_o", "kappa_a", "c_a", "theta_o0", "theta_a0", "x_p0", "y_p0",
    "x_final", "y_final", "goal_error_x", "goal_error_y", "goal_error", "n1", "n2", "normal",
    "tangent", "linear_error_x", "linear_error_y", "strike_time", "puck_speed", "stick", "bounces",
    "status",
]
U32_COLUMNS = {"stick", "bounces"}


def columns_for(tangent_dims, plane=False):
    """The shot-file columns for a subset with tangent_dims = k - m."""
    base = PLANE_COLUMNS if plane else BASE_COLUMNS
    i = base.index("tangent") + 1
    return base[:i] + [f"t{j + 1}" for j in range(tangent_dims)] + base[i:]


STATUSES = {"ok", "invalid_input", "no_strike", "diverged", "solver_failure"}
OUTCOMES = ["y_final", "goal_error", "strike_time", "puck_speed"]
PLANE_OUTCOMES = OUTCOMES + ["x_final", "goal_error_x", "goal_error_y", "stick", "bounces"]
RTOL = 1e-9


class Checks:
    def __init__(self):
        self.passed = 0
        self.failed = 0

    def record(self, name, ok, detail=""):
        if ok:
            self.passed += 1
        else:
            self.failed += 1
        print(f"{'PASS' if ok else 'FAIL'} {name}{': ' + detail if detail else ''}", flush=True)

    def run(self, name, fn):
        """Run fn() -> (ok, detail); an exception is a failure."""
        try:
            ok, detail = fn()
        except Exception as e:  # noqa: BLE001 - any reader error is a failed check
            tb = traceback.format_exception_only(type(e), e)[-1].strip()
            ok, detail = False, f"raised {tb}"
        self.record(name, ok, detail)


def close(a, b):
    """Both undefined, or equal to RTOL relative."""
    a_none = a is None or (isinstance(a, float) and math.isnan(a))
    b_none = b is None or (isinstance(b, float) and math.isnan(b))
    if a_none or b_none:
        return a_none and b_none
    return abs(a - b) <= RTOL * max(abs(a), abs(b))


def compare_stats(reader, stats, summary, shots_per_level):
    """stats: {level: (rows, ok, std)} from a reader; summary likewise from summary.parquet."""
    problems = []
    if sorted(stats) != sorted(summary):
        problems.append(f"levels {sorted(stats)} vs summary {sorted(summary)}")
    worst = 0.0
    for level in sorted(summary):
        if level not in stats:
            continue
        rows, ok, std = stats[level]
        s_ok, s_std = summary[level]
        if rows != shots_per_level:
            problems.append(f"level {level}: {rows} rows, planned {shots_per_level}")
        if ok != s_ok:
            problems.append(f"level {level}: ok {ok} vs summary {s_ok}")
        if not close(std, s_std):
            problems.append(f"level {level}: std_goal_error {std!r} vs summary {s_std!r}")
        elif std is not None and s_std is not None and s_std != 0:
            worst = max(worst, abs(std - s_std) / abs(s_std))
    if problems:
        return False, "; ".join(problems)
    return True, (
        f"{len(stats)} levels x {shots_per_level} rows, ok counts equal, "
        f"std_goal_error max rel diff {worst:.1e}"
    )


def check_columns(names):
    want = COLUMNS + ["level"]
    if list(names) == want:
        return True, f"{len(COLUMNS)} documented columns + level"
    extra = [n for n in names if n not in want]
    missing = [n for n in want if n not in names]
    return False, f"got {list(names)} (extra {extra}, missing {missing})"


def check_types(reader, types, want_u64, want_str, want_f64, want_u32=None):
    """types: {column: type name as the reader reports it}; `shot` must read
    as the reader's unsigned 64-bit integer, `status` as its string type,
    the plane's `stick` and `bounces` as its unsigned 32-bit integer and
    every other documented column as its 64-bit float."""

    def kind(c):
        if c == "shot":
            return want_u64
        if c == "status":
            return want_str
        if c in U32_COLUMNS:
            return want_u32
        return want_f64

    want = {c: kind(c) for c in COLUMNS}
    bad = {c: types.get(c) for c in COLUMNS if types.get(c) != want[c]}
    if bad:
        return False, f"{reader}: {bad} (expected shot {want_u64}, status {want_str}, others {want_f64})"
    n_u32 = sum(1 for c in COLUMNS if c in U32_COLUMNS)
    return True, f"shot {want_u64}, status {want_str}, {n_u32} columns {want_u32}, {len(COLUMNS) - 2 - n_u32} columns {want_f64}"


def main(argv):
    if len(argv) == 2 and argv[1] in ("-h", "--help"):
        print(__doc__.strip())
        return 0
    if len(argv) != 2:
        print("usage: check_downstream.py OUT", file=sys.stderr)
        return 2
    out = Path(argv[1])
    if (out / "trials").is_dir():
        return main_trials(out)
    shots = out / "shots"
    checks = Checks()

    import duckdb
    import pandas as pd
    import polars as pl
    import pyarrow as pa
    import pyarrow.parquet as pq

    print(
        f"reading {out} with pandas {pd.__version__}, pyarrow {pa.__version__}, "
        f"duckdb {duckdb.__version__}, polars {pl.__version__}",
        flush=True,
    )

    record = json.loads((out / "manifest.json").read_text())
    derived = record["derived"]
    basis = derived["tangent_basis"]
    plane = record["manifest"].get("goal") == "plane"
    COLUMNS[:] = columns_for(len(basis), plane)
    outcomes = PLANE_OUTCOMES if plane else OUTCOMES
    shots_per_level = derived["shots_per_level"]
    n_levels = len(derived["levels"])

    # Layout: only part files (no leftovers) under shots/level=<i>/.
    def layout():
        files = sorted(p.relative_to(shots).as_posix() for p in shots.rglob("*") if p.is_file())
        bad = [
            f
            for f in files
            if not (f.startswith("level=") and f.split("/")[-1].startswith("part-") and f.endswith(".parquet"))
        ]
        want = n_levels * derived["chunks_per_level"]
        ok = not bad and len(files) == want
        return ok, f"{len(files)} part files (expected {want}){', unexpected ' + str(bad) if bad else ''}"

    checks.run("layout OUT/shots/level=<i>/part-<k>.parquet", layout)

    # Digests: every part has OUT/digests/<same path>.sha256 in sha256sum format,
    # and hashlib agrees with it (the route `sha256sum -c` takes).
    def digests():
        import hashlib

        parts = sorted(shots.rglob("part-*.parquet"))
        bad = []
        for f in parts:
            rel = f.relative_to(out).as_posix()
            d = out / "digests" / f.relative_to(shots)
            d = d.with_name(d.name + ".sha256")
            want = f"{hashlib.sha256(f.read_bytes()).hexdigest()}  {rel}\n"
            if not d.is_file() or d.read_text() != want:
                bad.append(rel)
        return not bad and bool(parts), f"{len(parts)} digests checked{', bad ' + str(bad) if bad else ''}"

    checks.run("digests/ match the part files (hashlib, sha256sum format)", digests)

    # Partition names sort in level order as strings (pandas reads them as a category).
    def partition_order():
        names = sorted(p.name for p in shots.iterdir() if p.is_dir())
        levels = [int(n.split("=", 1)[1]) for n in names]
        return levels == list(range(n_levels)), f"{names}"

    checks.run("partition names sort in level order", partition_order)

    summary = {}

    def read_summary():
        df = pd.read_parquet(out / "summary.parquet")
        for row in df.itertuples(index=False):
            std = row.std_goal_error
            summary[int(row.level)] = (int(row.ok), None if pd.isna(std) else float(std))
        return len(summary) == n_levels, f"{len(summary)} levels, columns ok/std_goal_error present"

    checks.run("summary.parquet (pandas)", read_summary)

    # pyarrow: the key-value metadata ties every file to manifest.json.
    def metadata():
        files = sorted(shots.rglob("part-*.parquet"))
        keys = [b"airgem.engine", b"airgem.identity", b"airgem.rows_digest"]
        want = (record["engine"], record["identity"], record["rows_digest"])
        seen = set()
        for f in files:
            kv = pq.read_metadata(f).metadata or {}
            seen.add(tuple(kv.get(k, b"").decode() for k in keys))
        ok = seen == {want}
        return ok, f"airgem.engine/identity/rows_digest of {len(files)} files = {sorted(seen)}"

    checks.run("pyarrow file metadata", metadata)

    # pandas: pd.read_parquet on the folder (pyarrow dataset, Hive partitions).
    def pandas_read():
        df = pd.read_parquet(shots)
        ok_cols, detail = check_columns(df.columns)
        if not ok_cols:
            return False, detail
        df["level"] = df["level"].astype(int)
        stats = {}
        for level, g in df.groupby("level"):
            okr = g[g["status"] == "ok"]
            std = okr["goal_error"].std(ddof=1) if len(okr) > 1 else None
            stats[int(level)] = (len(g), len(okr), None if std is None or pd.isna(std) else float(std))
        return compare_stats("pandas", stats, summary, shots_per_level)

    def pandas_columns():
        return check_columns(pd.read_parquet(shots).columns)

    def pandas_types():
        df = pd.read_parquet(shots)
        types = {c: "string" if pd.api.types.is_string_dtype(t) else str(t) for c, t in df.dtypes.items()}
        return check_types("pandas", types, "uint64", "string", "float64", "uint32")

    def pandas_rows():
        df = pd.read_parquet(shots)
        statuses = set(df["status"].unique())
        failed = df[df["status"] != "ok"]
        okr = df[df["status"] == "ok"]
        problems = []
        if not statuses <= STATUSES:
            problems.append(f"unknown statuses {statuses - STATUSES}")
        if failed[outcomes].notna().any().any():
            problems.append("failed rows with outcomes")
        if okr[outcomes].isna().any().any():
            problems.append("ok rows with null outcomes")
        dup = df.duplicated(["level", "shot"]).sum()
        if dup:
            problems.append(f"{dup} duplicate (level, shot)")
        return not problems, "; ".join(problems) or (
            f"{len(df)} rows, statuses {sorted(statuses)}, {len(failed)} failed rows with null outcomes"
        )

    def pandas_tangent_coordinates():
        # t_i = b_i . u with u the scaled deviation over the subset: the t's
        # hold the whole tangent part (sum t_i^2 = tangent^2).
        df = pd.read_parquet(shots)
        subset = derived["subset"]
        u = {c: (df[c] - derived["q_star"][c]) / derived["scales"][c] for c in subset}
        uu = sum(u[c] ** 2 for c in subset)
        uu = uu.where(uu > 0, 1)
        worst_t, worst_sq = 0.0, 0.0
        for i, b in enumerate(basis):
            if sorted(b) != sorted(subset):
                return False, f"tangent_basis[{i}] is keyed by {sorted(b)}, not the subset {subset}"
            want = sum(b[c] * u[c] for c in subset)
            worst_t = max(worst_t, float(((df[f"t{i + 1}"] - want).abs() / uu**0.5).max()))
        if basis:
            tt = sum(df[f"t{i + 1}"] ** 2 for i in range(len(basis)))
            worst_sq = float(((tt - df["tangent"] ** 2).abs() / uu).max())
        ok = worst_t <= 1e-9 and worst_sq <= 1e-9
        return ok, (
            f"{len(basis)} columns t1..t{len(basis)}: t_i = b_i . u to {worst_t:.1e} |u|, "
            f"sum t_i^2 = tangent^2 to {worst_sq:.1e} |u|^2"
        )

    checks.run("pandas columns", pandas_columns)
    checks.run("pandas column types", pandas_types)
    checks.run("pandas rows (statuses, nulls, unique shots)", pandas_rows)
    checks.run("pandas tangent coordinates vs manifest.json tangent_basis", pandas_tangent_coordinates)
    checks.run("pandas per-level ok count and std(goal_error) vs summary", pandas_read)

    def pandas_plane_summary():
        # The plane's summary from the raw rows: each component's mean and
        # std, the goal error's covariance (ddof=1), and the UCM split from
        # the n and t columns (an orthonormal basis of the scaled space).
        df = pd.read_parquet(shots)
        df["level"] = df["level"].astype(int)
        sp = pd.read_parquet(out / "summary.parquet").set_index("level")
        k = len(derived["subset"])
        worst, problems = 0.0, []
        for level, g in df.groupby("level"):
            okr = g[g["status"] == "ok"]
            row = sp.loc[int(level)]
            ts = [f"t{j + 1}" for j in range(len(basis))]
            s_ort = g["n1"].var(ddof=1) + g["n2"].var(ddof=1)
            s_ucm = sum(g[t].var(ddof=1) for t in ts)
            vo, vu = s_ort / 2, s_ucm / (k - 2)
            want = {
                "mean_x_final": okr["x_final"].mean(),
                "std_y_final": okr["y_final"].std(ddof=1),
                "mean_goal_error_x": okr["goal_error_x"].mean(),
                "cov_xx": okr["goal_error_x"].var(ddof=1),
                "cov_xy": okr["goal_error_x"].cov(okr["goal_error_y"]),
                "cov_yy": okr["goal_error_y"].var(ddof=1),
                "mean_goal_error": okr["goal_error"].mean(),
                "v_ort": vo,
                "v_ucm": vu,
                "dv": (vu - vo) / ((s_ort + s_ucm) / k),
            }
            for col, w in want.items():
                got = float(row[col])
                rel = abs(got - w) / max(abs(w), 1e-300)
                worst = max(worst, rel)
                if rel > 1e-10:
                    problems.append(f"level {level} {col}: summary {got!r}, rows {w!r}")
        return not problems, "; ".join(problems) or (
            f"{len(want)} statistics x {df['level'].nunique()} levels equal to {worst:.1e} relative"
        )

    if plane:
        checks.run("pandas plane summary (means, covariance, UCM) vs summary.parquet", pandas_plane_summary)

    # DuckDB: read_parquet with a glob and hive_partitioning.
    glob = str(shots / "**" / "*.parquet").replace("'", "''")

    def duckdb_columns():
        con = duckdb.connect()
        names = [r[0] for r in con.execute(
            f"DESCRIBE SELECT * FROM read_parquet('{glob}', hive_partitioning = true)"
        ).fetchall()]
        return check_columns(names)

    def duckdb_types():
        con = duckdb.connect()
        rows = con.execute(
            f"DESCRIBE SELECT * FROM read_parquet('{glob}', hive_partitioning = true)"
        ).fetchall()
        return check_types("duckdb", {r[0]: r[1] for r in rows}, "UBIGINT", "VARCHAR", "DOUBLE", "UINTEGER")

    def duckdb_stats():
        con = duckdb.connect()
        rows = con.execute(
            f"""
            SELECT CAST(level AS INTEGER) AS level,
                   count(*) AS n,
                   count(*) FILTER (WHERE status = 'ok') AS ok,
                   stddev_samp(goal_error) FILTER (WHERE status = 'ok') AS std
            FROM read_parquet('{glob}', hive_partitioning = true)
            GROUP BY level ORDER BY level
            """
        ).fetchall()
        stats = {int(l): (int(n), int(k), None if s is None else float(s)) for l, n, k, s in rows}
        return compare_stats("duckdb", stats, summary, shots_per_level)

    checks.run("duckdb columns", duckdb_columns)
    checks.run("duckdb column types", duckdb_types)
    checks.run("duckdb per-level ok count and stddev_samp(goal_error) vs summary", duckdb_stats)

    # polars: read_parquet with a glob and hive_partitioning.
    def polars_frame():
        return pl.read_parquet(str(shots / "**" / "*.parquet"), hive_partitioning=True)

    def polars_columns():
        return check_columns(polars_frame().columns)

    def polars_types():
        schema = polars_frame().schema
        return check_types("polars", {c: str(t) for c, t in schema.items()}, "UInt64", "String", "Float64", "UInt32")

    def polars_stats():
        df = polars_frame()
        agg = (
            df.with_columns(pl.col("level").cast(pl.Int64))
            .group_by("level")
            .agg(
                pl.len().alias("n"),
                (pl.col("status") == "ok").sum().alias("ok"),
                pl.col("goal_error").filter(pl.col("status") == "ok").std(ddof=1).alias("std"),
            )
            .sort("level")
        )
        stats = {
            int(r["level"]): (int(r["n"]), int(r["ok"]), None if r["std"] is None else float(r["std"]))
            for r in agg.iter_rows(named=True)
        }
        return compare_stats("polars", stats, summary, shots_per_level)

    def polars_lazy():
        lf = pl.scan_parquet(str(shots / "**" / "*.parquet"), hive_partitioning=True)
        n = lf.select(pl.len()).collect().item()
        want = n_levels * shots_per_level
        return n == want, f"scan_parquet sees {n} rows (expected {want})"

    checks.run("polars columns", polars_columns)
    checks.run("polars column types", polars_types)
    checks.run("polars per-level ok count and std(goal_error) vs summary", polars_stats)
    checks.run("polars scan_parquet row count", polars_lazy)

    # The README's one-liners, verbatim, with OUT replaced by this folder.
    readme = (Path(__file__).resolve().parent.parent / "README.md").read_text()
    prefixes = ('pd.read_parquet("OUT/shots")', 'pl.scan_parquet("OUT/shots', 'duckdb.sql("SELECT level')
    lines = [l.strip() for l in readme.splitlines() if l.strip().startswith(prefixes)]

    def readme_lines():
        if len(lines) != 3:
            return False, f"found {len(lines)} one-liners in README.md, expected 3"
        want = [summary[k][1] for k in sorted(summary)]
        results = []
        for line in lines:
            code = line.replace("OUT/shots", str(shots).replace("\\", "/"))
            value = eval(code, {"pd": pd, "pl": pl, "duckdb": duckdb})  # noqa: S307 - the README's own text
            if line.startswith("pd."):
                got = [float(v) for v in value.tolist()]
                order = [int(x) for x in value.index.tolist()]
            elif line.startswith("pl."):
                got = [float(v) for v in value["goal_error"].to_list()]
                order = [int(x) for x in value["level"].to_list()]
            else:
                got = [float(r[1]) for r in value]
                order = [int(r[0]) for r in value]
            if order != sorted(order) or order != list(range(n_levels)):
                return False, f"{line[:20]}… gives levels in order {order}"
            if not all(close(a, b) for a, b in zip(got, want)) or len(got) != len(want):
                return False, f"{line[:20]}… gives {got}, summary {want}"
            results.append(line[:14])
        return True, f"{', '.join(results)}: levels in order, std(goal_error) equals summary.parquet"

    checks.run("README one-liners (pandas, polars, DuckDB) verbatim", readme_lines)

    print(f"{checks.passed} passed, {checks.failed} failed")
    return 1 if checks.failed else 0


# The trial-file columns of docs/output-format.md; t1..t{k-1} follow "tangent".
TRIAL_BASE = [
    "sequence",
    "trial",
    "kappa_o",
    "c_o",
    "kappa_a",
    "c_a",
    "theta_o0",
    "theta_a0",
    "y_p0",
    "y_final",
    "goal_error",
    "normal",
    "tangent",
    "linear_error",
    "correction",
    "status",
]


def trial_columns(tangent_dims):
    i = TRIAL_BASE.index("tangent") + 1
    return TRIAL_BASE[:i] + [f"t{j + 1}" for j in range(tangent_dims)] + TRIAL_BASE[i:]


def main_trials(out):
    """The checks of a sequence experiment's folder."""
    import hashlib

    import duckdb
    import pandas as pd
    import polars as pl

    checks = Checks()
    trials_dir = out / "trials"
    record = json.loads((out / "manifest.json").read_text())
    derived = record["derived"]
    spec = record["manifest"]["sequence"]
    names = [c["name"] for c in spec["controllers"]]
    n_levels = len(derived["levels"])
    n_trials, n_seq = spec["trials"], spec["sequences"]
    cols = trial_columns(len(derived["tangent_basis"]))
    want_cols = cols + ["controller", "level"]
    print(f"reading trials of {out} with pandas {pd.__version__}, duckdb {duckdb.__version__}, polars {pl.__version__}", flush=True)

    def layout():
        files = sorted(p.relative_to(trials_dir).as_posix() for p in trials_dir.rglob("*") if p.is_file())
        bad = [
            f
            for f in files
            if not (
                f.split("/")[0].removeprefix("controller=") in names
                and f.split("/")[1].startswith("level=")
                and f.split("/")[-1].startswith("part-")
                and f.endswith(".parquet")
            )
        ]
        want = len(names) * n_levels * derived["chunks_per_level"]
        return not bad and len(files) == want, f"{len(files)} part files (expected {want}){', unexpected ' + str(bad) if bad else ''}"

    checks.run("layout OUT/trials/controller=<name>/level=<i>/part-<k>.parquet", layout)

    def digests():
        parts = sorted(trials_dir.rglob("part-*.parquet"))
        bad = []
        for f in parts:
            rel = f.relative_to(out).as_posix()
            d = out / "digests" / f.relative_to(trials_dir)
            d = d.with_name(d.name + ".sha256")
            if not d.is_file() or d.read_text() != f"{hashlib.sha256(f.read_bytes()).hexdigest()}  {rel}\n":
                bad.append(rel)
        return not bad and bool(parts), f"{len(parts)} digests checked{', bad ' + str(bad) if bad else ''}"

    checks.run("digests/ match the trial part files (hashlib, sha256sum format)", digests)

    summary = {}

    def read_summary():
        df = pd.read_parquet(out / "summary.parquet")
        for r in df.itertuples(index=False):
            std = None if pd.isna(r.std_goal_error) else float(r.std_goal_error)
            lag = None if pd.isna(r.normal_lag1) else float(r.normal_lag1)
            summary[(r.controller, int(r.level))] = (int(r.ok), std, lag)
        return len(summary) == len(names) * n_levels, f"{len(summary)} rows (controller x level)"

    checks.run("summary.parquet (pandas)", read_summary)

    def compare(stats):
        problems = []
        worst = 0.0
        if sorted(stats) != sorted(summary):
            problems.append(f"partitions {sorted(stats)} vs summary {sorted(summary)}")
        for key, (rows, ok, std) in stats.items():
            if key not in summary:
                continue
            s_ok, s_std, _ = summary[key]
            if rows != n_seq * n_trials:
                problems.append(f"{key}: {rows} rows, planned {n_seq * n_trials}")
            if ok != s_ok:
                problems.append(f"{key}: ok {ok} vs summary {s_ok}")
            if not close(std, s_std):
                problems.append(f"{key}: std_goal_error {std!r} vs summary {s_std!r}")
            elif std and s_std:
                worst = max(worst, abs(std - s_std) / abs(s_std))
        return not problems, "; ".join(problems) or f"{len(stats)} partitions, ok counts equal, std_goal_error max rel diff {worst:.1e}"

    def pandas_frame():
        df = pd.read_parquet(trials_dir)
        df["level"] = df["level"].astype(int)
        df["controller"] = df["controller"].astype(str)
        return df

    def pandas_checks():
        df = pandas_frame()
        if list(df.columns) != want_cols:
            return False, f"columns {list(df.columns)}, expected {want_cols}"
        types = {c: str(t) for c, t in df.dtypes.items()}
        bad = {c: types[c] for c in cols if types[c] != ("uint64" if c in ("sequence", "trial") else "object" if c == "status" else "float64") and not (c == "status" and pd.api.types.is_string_dtype(df[c]))}
        if bad:
            return False, f"types {bad}"
        if not set(df["status"].unique()) <= STATUSES:
            return False, f"statuses {set(df['status'].unique())}"
        stats = {}
        for (c, l), g in df.groupby(["controller", "level"]):
            okr = g[g["status"] == "ok"]
            std = okr["goal_error"].std(ddof=1) if len(okr) > 1 else None
            stats[(c, int(l))] = (len(g), len(okr), None if std is None or pd.isna(std) else float(std))
        return compare(stats)

    def pandas_lag1():
        df = pandas_frame().sort_values(["controller", "level", "sequence", "trial"])
        worst = 0.0
        for (c, l), g in df.groupby(["controller", "level"]):
            num = den = 0.0
            for _, s in g.groupby("sequence"):
                x = s["normal"].to_numpy()
                x = x - x.mean()
                num += float((x[:-1] * x[1:]).sum())
                den += float((x * x).sum())
            lag = num / den
            want = summary[(c, int(l))][2]
            if not abs(lag - want) <= 1e-9 * abs(want):
                return False, f"({c}, {l}): pandas lag-1 {lag!r} vs summary {want!r}"
            worst = max(worst, abs(lag - want) / abs(want))
        return True, f"pooled lag-1 of normal equals normal_lag1, max rel diff {worst:.1e}"

    checks.run("pandas columns, types, statuses, per-partition ok and std(goal_error) vs summary", pandas_checks)
    checks.run("pandas lag-1 autocorrelation of normal vs summary", pandas_lag1)

    glob = str(trials_dir / "**" / "*.parquet").replace("'", "''")

    def duckdb_checks():
        con = duckdb.connect()
        desc = con.execute(f"DESCRIBE SELECT * FROM read_parquet('{glob}', hive_partitioning = true)").fetchall()
        types = {r[0]: r[1] for r in desc}
        if [r[0] for r in desc] != want_cols:
            return False, f"columns {[r[0] for r in desc]}"
        bad = {c: types[c] for c in cols if types[c] != ("UBIGINT" if c in ("sequence", "trial") else "VARCHAR" if c == "status" else "DOUBLE")}
        if bad:
            return False, f"types {bad}"
        rows = con.execute(
            f"""
            SELECT controller, CAST(level AS INTEGER), count(*),
                   count(*) FILTER (WHERE status = 'ok'),
                   stddev_samp(goal_error) FILTER (WHERE status = 'ok')
            FROM read_parquet('{glob}', hive_partitioning = true)
            GROUP BY ALL
            """
        ).fetchall()
        return compare({(c, int(l)): (int(n), int(k), None if s is None else float(s)) for c, l, n, k, s in rows})

    def polars_checks():
        df = pl.read_parquet(str(trials_dir / "**" / "*.parquet"), hive_partitioning=True)
        if df.columns != want_cols:
            return False, f"columns {df.columns}"
        bad = {c: str(t) for c, t in df.schema.items() if c in cols and str(t) != ("UInt64" if c in ("sequence", "trial") else "String" if c == "status" else "Float64")}
        if bad:
            return False, f"types {bad}"
        agg = df.group_by("controller", "level").agg(
            pl.len().alias("n"),
            (pl.col("status") == "ok").sum().alias("ok"),
            pl.col("goal_error").filter(pl.col("status") == "ok").std(ddof=1).alias("std"),
        )
        return compare({(r["controller"], int(r["level"])): (int(r["n"]), int(r["ok"]), r["std"]) for r in agg.iter_rows(named=True)})

    checks.run("duckdb columns, types, per-partition ok and stddev_samp(goal_error) vs summary", duckdb_checks)
    checks.run("polars columns, types, per-partition ok and std(goal_error) vs summary", polars_checks)
    print(f"{checks.passed} passed, {checks.failed} failed")
    return 1 if checks.failed else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
