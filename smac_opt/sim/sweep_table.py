"""The tidy table of a sweep (`sim.sweep`): one row per run, its columns and dtypes, CSV and Parquet.

A row is made from a run's record (`study.execute`) alone, so a run reused from the store and a
run done now give the same row. Busy fraction: each robot's ``busy_fraction`` in the run's
summary (`metrics`: stepping and gripping time over the makespan). The lower bound is the run
summary's ``lower_bound_s`` and ``ratio_to_lower_bound`` (NaN unless the run succeeded), plus
any further ``lower_bound*`` fields it carries (integers stay integers).
Floats are written to CSV in full (shortest round-trip) precision, NaN as ``nan``;
`read_table` gives back the same frame from either file.
"""

from __future__ import annotations

import math
import os
from collections.abc import Iterable
from pathlib import Path

import numpy as np

from ..errors import InvalidInputError
from ..formats import atomic_write

TABLE_COLUMNS: dict[str, str] = {
    "structure": "str", "blocks": "int64", "feeds": "str", "feed_count": "int64", "robots": "int64",
    "seed": "int64", "claim": "str", "feeding": "str", "repair": "str", "timing": "str",
    "success": "bool", "failure": "str", "stage": "str", "replay": "str",
    "blocks_placed": "int64", "blocks_required": "int64", "makespan_s": "float64",
    "lower_bound_s": "float64", "ratio_to_lower_bound": "float64",
    "busy_min": "float64", "busy_mean": "float64", "busy_max": "float64",
    "steps": "int64", "blocks_ferried": "int64", "messages": "int64", "bytes": "int64",
    "planner_wall_s": "float64", "wall_s": "float64", "key": "str",
}
"""The tidy table's columns and dtypes, in order. ``feeding``: how the plan fed blocks (a run
asked for ``lean`` may have been planned as a brigade); ``repair`` the rung of temporary blocks the
plan was made with (`planning.repair.RUNGS`: "none" for the plain plan; "" when refused); ``feeds`` is the configuration's label,
``feed_count`` its feeds on this structure; ``stage`` where a failed run stopped (`study.RUN_STAGES`,
"" on success); ``replay`` the verdict of the event log's replay ("clean", its first violation, or
"not run"); ``makespan_s`` simulated seconds (when it stopped, for a failed simulation; NaN when
refused at plan time); ``wall_s`` real seconds of plan + simulation + replay; ``key`` names the
run's record in ``out/runs``. Further lower-bound fields a run's summary carries (any number or
text under a ``lower_bound*`` key; a dict is flattened to ``lower_bound_<name>``, e.g.
``lower_bound_feed_s``, ``lower_bound_binding``) come as extra columns after
``ratio_to_lower_bound``, in name order: int64 for integers (``lower_bound_blocks``; nullable Int64
when a run has none), float64 for other numbers, str for texts. ``ratio_to_lower_bound`` is NaN
for a run that did not succeed (it stopped short: the ratio would measure nothing)."""


def run_row(record: dict) -> dict:
    """The table row of one run record (`study.execute`)."""
    p, s = record["params"], record["summary"] or {}
    makespan = float(s.get("makespan_s", math.nan))
    busy = [float(r["busy_fraction"]) for r in record["robots"]]
    row = {
        "structure": p["structure"], "blocks": p["blocks"], "feeds": p["feeds"],
        "feed_count": len(p["feed_columns"]) if p["feed_columns"] is not None else 1,
        "robots": p["robots"], "seed": p["seed"], "claim": p["claim"],
        "feeding": s.get("feeding", p.get("feeding", "brigade")),
        "repair": (s.get("repair") or {"rung": "none"})["rung"] if record["summary"] else "",
        "timing": p["config"]["timing"],
        "success": bool(record["success"]), "failure": record["failure"] or "", "stage": record["stage"] or "",
        "replay": record["replay"],
        "blocks_placed": s.get("blocks_placed", 0), "blocks_required": s.get("blocks_required", p["blocks"]),
        "makespan_s": makespan,
        "lower_bound_s": float(s.get("lower_bound_s", math.nan)),
        # a run that did not succeed stopped short: its makespan over the bound says nothing
        "ratio_to_lower_bound": float(s.get("ratio_to_lower_bound", math.nan)) if record["success"] else math.nan,
        "busy_min": min(busy) if busy else math.nan,
        "busy_mean": float(np.mean(busy)) if busy else math.nan,
        "busy_max": max(busy) if busy else math.nan,
        "steps": s.get("steps", 0), "blocks_ferried": s.get("blocks_ferried", 0),
        "messages": s.get("messages", 0), "bytes": s.get("bytes", 0),
        "planner_wall_s": float(s.get("planner_wall_s", math.nan)), "wall_s": float(record["wall_s"]),
        "key": record["key"],
    }
    row.update(_bound_fields(s))
    return row


def _bound_fields(summary: dict) -> dict:
    """The ``lower_bound*`` numbers and texts of a summary beyond the two fixed columns, flattened."""
    fields = {}
    for k, v in summary.items():
        if not k.startswith("lower_bound") or k in TABLE_COLUMNS:
            continue
        for name, x in ({f"{k}_{sub}": x for sub, x in v.items()} if isinstance(v, dict) else {k: v}).items():
            if _is_number(x):
                fields[name] = int(x) if _is_integer(x) else float(x)
            elif isinstance(x, str):
                fields[name] = x
    return fields


def _is_number(v) -> bool:
    return isinstance(v, (int, float, np.number)) and not isinstance(v, bool)


def _is_integer(v) -> bool:
    return isinstance(v, (int, np.integer)) and not isinstance(v, (bool, np.bool_))


def extra_dtypes(rows: Iterable[dict]) -> dict[str, str]:
    """The extra (lower-bound) columns of ``rows`` and their dtypes: str if any value is a text,
    else float64 if any is a float; integers stay integers: int64 when every row has one, pandas'
    nullable Int64 (<NA> where a run has none, e.g. refused at plan time) otherwise."""
    rows = list(rows)
    seen: dict[str, set[str]] = {}
    for row in rows:
        for k, v in row.items():
            if k not in TABLE_COLUMNS:
                seen.setdefault(k, set()).add("str" if isinstance(v, str) else "int" if _is_integer(v) else "float")
    kinds = {}
    for k, found in seen.items():
        if "str" in found:
            kinds[k] = "str"
        elif "float" in found:
            kinds[k] = "float64"
        else:
            kinds[k] = "int64" if all(k in row for row in rows) else "Int64"
    return dict(sorted(kinds.items()))


def _with_extra(extra: dict[str, str]) -> dict[str, str]:
    cols = list(TABLE_COLUMNS.items())
    at = list(TABLE_COLUMNS).index("ratio_to_lower_bound") + 1
    return dict(cols[:at] + list(extra.items()) + cols[at:])


def _typed(df):
    """``df`` with `TABLE_COLUMNS` dtypes (extra columns: float64 when numeric, else str), whatever
    file it came from."""
    import pandas as pd

    extra = {c: _extra_dtype(df[c]) for c in sorted(df.columns) if c not in TABLE_COLUMNS}
    dtypes = _with_extra(extra)
    missing = [c for c in TABLE_COLUMNS if c not in df.columns]
    if missing:
        raise InvalidInputError(f"not a sweep table: no column {', '.join(missing)}")
    df = df[list(dtypes)]
    for c, t in dtypes.items():
        df[c] = df[c].fillna("").astype(t) if t == "str" else df[c].astype(t)
    return df.reset_index(drop=True)


def _extra_dtype(column) -> str:
    """An extra column's dtype from its values: an integer column stays one (Int64 when it has
    gaps), other numbers float64, the rest str."""
    import pandas as pd

    if pd.api.types.is_integer_dtype(column):
        return "Int64" if isinstance(column.dtype, pd.Int64Dtype) else "int64"
    return "float64" if pd.api.types.is_numeric_dtype(column) else "str"


def _extra_from_text(column):
    """An extra CSV column read as text: integers (``20``; ``nan`` for a gap) as int64 or Int64,
    other numbers (written with a point or an exponent, ``20.0``) as float64, else the texts."""
    import pandas as pd

    values = column.fillna("").astype(str)
    present = values[(values != "") & (values != "nan")]
    if len(present) and present.str.fullmatch(r"[+-]?\d+").all():
        ints = pd.Series([pd.NA if v in ("", "nan") else int(v) for v in values], index=values.index,
                         dtype="Int64")
        return ints.astype("int64") if len(present) == len(values) else ints
    try:
        return values.replace("", "nan").astype("float64")
    except ValueError:
        return column.fillna("")


def write_csv(table, path: str | os.PathLike) -> Path:
    """The table as CSV (atomically): floats in full precision, NaN as ``nan``, no index."""
    target = Path(path)
    with atomic_write(target, "w") as fh:
        table.to_csv(fh, index=False, na_rep="nan", float_format=_full, lineterminator="\n")
    return target


def _full(value) -> str:
    return repr(float(value))  # the shortest text that reads back as the same double


def write_parquet(table, path: str | os.PathLike) -> Path:
    """The table as Parquet (pyarrow; atomically)."""
    target = Path(path)
    with atomic_write(target, "wb") as fh:
        table.to_parquet(fh, index=False, engine="pyarrow")
    return target


def read_table(path: str | os.PathLike):
    """Read a sweep table that `SweepResult.write` wrote (.csv or .parquet), with its dtypes."""
    import pandas as pd

    path = Path(path)
    try:
        if path.suffix.lower() == ".parquet":
            df = pd.read_parquet(path, engine="pyarrow")
        else:
            floats = [c for c, t in TABLE_COLUMNS.items() if t == "float64"]
            header = pd.read_csv(path, nrows=0).columns
            extra = [c for c in header if c not in TABLE_COLUMNS]
            strings = {c: str for c, t in TABLE_COLUMNS.items() if t == "str"} | {c: str for c in extra}
            df = pd.read_csv(path, dtype=strings, keep_default_na=False, na_values={c: ["nan"] for c in floats})
            for c in extra:  # as text first: 20 is an integer, 20.0 a float (`write_csv` writes floats so)
                df[c] = _extra_from_text(df[c])
    except (OSError, ValueError) as exc:
        raise InvalidInputError(f"{path}: not a readable sweep table ({exc})") from None
    return _typed(df)


def speedups(table, baseline: int | None = None):
    """Speed-up per structure, feed configuration and robot count: the mean makespan of the completed
    runs with ``baseline`` robots (default: the fewest run) over that with n robots, beside the
    ideal n / baseline; a `pandas.DataFrame` with columns structure, feeds, robots, runs, completed,
    makespan_s, lower_bound_s, ratio_to_lower_bound, busy_mean, busy_max, speedup, ideal."""
    import pandas as pd

    rows = []
    for (name, feeds), g in table.groupby(["structure", "feeds"], sort=False):
        ok = g[g["success"]]
        base = baseline if baseline is not None else int(g["robots"].min())
        t0 = ok.loc[ok["robots"] == base, "makespan_s"].mean() if (ok["robots"] == base).any() else math.nan
        for n, gn in g.groupby("robots", sort=True):
            done = ok[ok["robots"] == n]
            t = done["makespan_s"].mean() if len(done) else math.nan
            rows.append({"structure": name, "feeds": feeds, "robots": int(n), "runs": len(gn),
                         "completed": len(done), "makespan_s": t,
                         "lower_bound_s": done["lower_bound_s"].mean() if len(done) else math.nan,
                         "ratio_to_lower_bound": done["ratio_to_lower_bound"].mean() if len(done) else math.nan,
                         "busy_mean": done["busy_mean"].mean() if len(done) else math.nan,
                         "busy_max": done["busy_max"].mean() if len(done) else math.nan,
                         "speedup": t0 / t if t > 0 else math.nan, "ideal": n / base})
    return pd.DataFrame(rows)
