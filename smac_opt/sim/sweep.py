"""Sweeps: structure × robots × feed configuration × seed on dask.distributed, resumable, as one tidy table.

Issue 13 (Throughput), "Sweeps on Dask". The paper's scalability study (§V) is
one structure and 1 to 4 robots; a sweep is the grid over several structures,
robot counts, feed configurations and seeds, each point one `study.RunSpec`
done by `study.execute` (site, plan, simulation, replay of the event log).

Model and choices:

* **Feed configurations.** Each is one way to feed every block of a run: a
  layout name (``corner``: the floor's low corner, the default; ``sides``: the
  middle of each side), ``X,Y`` floor columns, or several of them joined by
  ``;`` (``"3,-1;-1,3"``, ``"sides;5,-1"``). `feed_config` reads them; its
  label names the configuration in the table and in every figure. A layout is
  resolved per structure (`site.feed_layout`); a column off the floor or under
  the structure is that run's failure (stage "plan"), not an error of the
  sweep: the same columns can suit one structure and not another.
* **Keys and the store.** A run is keyed by `RunSpec.key`: the SHA-256 of its
  parameters (the structure's cells, robots, feed columns, seed, claim rule,
  every `SimConfig` field, floor margin, record version). With ``out``, each
  run's record is written as it finishes to ``out/runs/<structure>_<robots>r_
  <feeds>_s<seed>_<key>.json`` (`formats.atomic_write`: a run is stored whole or
  not at all, Ctrl-C included), and a later sweep reuses every stored record
  whose key matches instead of running it again. Runs that stopped for a
  reason outside the run (a worker lost, an internal error: a bug) are not
  stored, so the next sweep tries them again. The key does not cover the code:
  after changing the planner or the executor, pass ``fresh=True`` (``smac
  study ... --fresh``) or use a new folder.
* **Cluster.** ``client=None`` starts a `distributed.LocalCluster` for the
  sweep and closes it after: one single-threaded worker process per core
  (the simulation is pure Python, so threads would share one core), and no
  more workers than runs to do; ``workers`` overrides the count, and
  ``workers=0`` runs everything in this process without dask. Its scheduler
  and HTTP ports are free ones (two sweeps at once do not collide); the
  dashboard link is logged when bokeh is installed. ``client`` may
  be a `distributed.Client` (left open) or a scheduler address such as
  ``tcp://10.0.0.5:8786`` (connected with ``connect_timeout``; its workers
  need smac_opt installed, the same version). Only records travel back: the
  caller writes the store, so workers need no shared file system.
* **Determinism.** Every run draws only from its own seed, so a record does
  not depend on the worker that made it, on their number or on the order runs
  finish in; the table is sorted in grid order (structures, feed
  configurations, robots, seeds as given). Only ``wall_s`` differs between
  two sweeps. (A division MILP that hits its time limit can end elsewhere on a
  loaded machine; the plans of the built-in shapes do not hit it.)

`SweepResult.table` is the tidy table (`sweep_table.TABLE_COLUMNS`, one row per
run), written as CSV and Parquet (`SweepResult.write`, `read_table`);
`SweepResult.studies` gives one `StudyResult` per structure and feed
configuration for the paper's figures (`viz.study`).
"""

from __future__ import annotations

import json
import logging
import math
import os
import re
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import InvalidInputError
from ..formats import atomic_write, check_output_folder, load_structure
from ..lattice import Structure
from ..site import FEED_LAYOUTS, Column, feed_columns, parse_column
from .executor import SimConfig
from .study import DEFAULT_FEEDS, RECORD_VERSION, RunSpec, StudyResult, StudyRun, _robot_counts, execute
from .sweep_table import (TABLE_COLUMNS, _typed, _with_extra, extra_dtypes, read_table,  # noqa: F401 (API)
                          run_row, speedups, write_csv, write_parquet)

log = logging.getLogger(__name__)

RUNS_FOLDER = "runs"
"""Where, inside a sweep's ``out`` folder, each finished run's record is kept."""
TABLE_NAME = "sweep"
"""``out/sweep.csv`` and ``out/sweep.parquet``."""
MAX_WORKERS = 256


@dataclass(frozen=True)
class FeedConfig:
    """One feed configuration: its ``label`` and its ``parts``, each a layout name or a floor column."""

    label: str
    parts: tuple[str | Column, ...]

    def columns(self, structure: Structure, margin: int = 1) -> tuple[Column, ...]:
        """The feed columns on ``structure``'s floor, layouts resolved, in order, without repeats."""
        return feed_columns(self.parts, structure, margin)


def feed_config(value, what: str = "feed configuration") -> FeedConfig:
    """Read one feed configuration: None (``corner``), a `FeedConfig`, a text such as ``corner``,
    ``sides``, ``3,-1`` or ``3,-1;-1,3;sides`` (parts joined by ``;``), or a sequence of columns."""
    if value is None:
        return FeedConfig(DEFAULT_FEEDS, (DEFAULT_FEEDS,))
    if isinstance(value, FeedConfig):
        return value
    if isinstance(value, str):
        parts: list[str | Column] = []
        for text in (p.strip() for p in value.split(";")):
            if text in FEED_LAYOUTS:
                parts.append(text)
            elif "," in text:
                parts.append(parse_column(text, what))
            else:
                shown = repr(value) if len(value) <= 40 else repr(value[:40] + "...")
                raise InvalidInputError(
                    f"{what} {shown}: each part must be X,Y (two integers) or a layout ({', '.join(FEED_LAYOUTS)}); "
                    "join several with ';', e.g. \"3,-1;-1,3\"")
    else:
        try:
            parts = [(int(x), int(y)) for x, y in value]
        except (TypeError, ValueError):
            raise InvalidInputError(f"{what} {value!r}: give a text such as 'sides' or '3,-1;-1,3', "
                                    "or a sequence of (x, y) columns") from None
        if not parts:
            raise InvalidInputError(f"{what}: no feed given")
    label = ";".join(p if isinstance(p, str) else f"{p[0]},{p[1]}" for p in parts)
    return FeedConfig(label, tuple(parts))


@dataclass(frozen=True)
class SweepResult:
    """The records of every run of a sweep, in grid order; ``reused`` of them came from the store,
    ``ran`` were run now, on ``engine`` (e.g. "a local cluster of 2 workers"); ``folder`` the sweep's
    ``out`` (None without one)."""

    records: tuple[dict, ...]
    reused: int
    ran: int
    folder: Path | None = None
    engine: str = ""

    @property
    def all_completed(self) -> bool:
        """Every run succeeded (completed, every block placed, log replayed clean)."""
        return all(r["success"] for r in self.records)

    def rows(self) -> list[dict]:
        """One dict per run (`run_row`), in grid order."""
        return [run_row(r) for r in self.records]

    def table(self):
        """The tidy table: a `pandas.DataFrame`, one row per run, `TABLE_COLUMNS` (and any extra
        lower-bound columns) with their dtypes."""
        import pandas as pd

        rows = self.rows()
        columns = _with_extra(extra_dtypes(rows))
        frame = pd.DataFrame(rows, columns=list(columns)) if rows else pd.DataFrame(columns=list(columns))
        return _typed(frame.astype({c: t for c, t in columns.items() if t != "str"}))

    def studies(self) -> tuple[StudyResult, ...]:
        """One `StudyResult` per structure and feed configuration, in grid order (for the figures)."""
        groups: dict[tuple[str, str], list[dict]] = {}
        for r in self.records:
            groups.setdefault((r["params"]["structure"], r["params"]["feeds"]), []).append(r)
        out = []
        for (name, feeds), recs in groups.items():
            p = recs[0]["params"]
            out.append(StudyResult(name, int(p["blocks"]), p["claim"], p["config"]["timing"],
                                   tuple(StudyRun.from_record(r) for r in recs), feeds))
        return tuple(out)

    def write(self, folder: str | os.PathLike) -> dict[str, Path]:
        """Write the table as ``folder/sweep.csv`` and ``folder/sweep.parquet`` (atomically)."""
        table = self.table()
        return {"csv": write_csv(table, Path(folder) / f"{TABLE_NAME}.csv"),
                "parquet": write_parquet(table, Path(folder) / f"{TABLE_NAME}.parquet")}


# ---- the grid -------------------------------------------------------------------------------------


def _named_structures(structures) -> list[tuple[str, Structure]]:
    """``structures``: a mapping name -> Structure, or a sequence of built-in names / files (named as
    the CLI names them), `Structure` objects (``structure``, ``structure2`` ...) or (name, Structure)."""
    if isinstance(structures, (str, Structure)) or (isinstance(structures, tuple) and len(structures) == 2
                                                    and isinstance(structures[1], Structure)):
        structures = [structures]
    items = list(structures.items()) if isinstance(structures, Mapping) else list(structures)
    named = []
    for k, item in enumerate(items):
        if isinstance(item, tuple):
            name, s = item
        elif isinstance(item, Structure):
            name, s = ("structure" if k == 0 else f"structure{k + 1}"), item
        else:
            source = os.fspath(item)
            name, s = (Path(source).stem if Path(source).suffix else source), load_structure(source)
        if not isinstance(s, Structure):
            raise InvalidInputError(f"structure {name!r}: not a Structure")
        named.append((str(name), s))
    if not named:
        raise InvalidInputError("the sweep needs at least one structure")
    names = [n for n, _ in named]
    repeated = sorted({n for n in names if names.count(n) > 1})
    if repeated:
        raise InvalidInputError(f"two structures are named {repeated[0]!r}; give them different names")
    return named


def _seed_list(seeds, first: int) -> tuple[int, ...]:
    if isinstance(seeds, (int, np.integer)) and not isinstance(seeds, bool):
        if seeds < 1:
            raise InvalidInputError(f"seeds must be a positive count or a list of seeds, got {seeds!r}")
        values = tuple(range(first, first + int(seeds)))
    else:
        values = tuple(seeds)
        if not values:
            raise InvalidInputError("the sweep needs at least one seed")
    for v in values:
        if isinstance(v, bool) or int(v) != v or not 0 <= v < 2**63:
            raise InvalidInputError(f"seeds must be integers 0 to 2**63 - 1, got {v!r}")
    if len(set(values)) != len(values):
        raise InvalidInputError(f"seed repeated in {list(values)}")
    return tuple(int(v) for v in values)


def grid(structures, robots: Iterable[int] = (1, 2, 3, 4), feeds: Iterable = (DEFAULT_FEEDS,), seeds=1, *,
         claim: str = "auction", config: SimConfig = SimConfig(), margin: int = 1, feeding: str = "brigade",
         repair: bool = True) -> list[RunSpec]:
    """The runs of a sweep (see `sweep`), in grid order: structures, feed configurations, robots, seeds."""
    from ..planning.claims import CLAIM_RULES
    from ..planning.plan import FEEDING

    named = _named_structures(structures)
    counts = _robot_counts(robots)
    configs = [feed_config(f) for f in (feeds if not isinstance(feeds, (str, FeedConfig)) else [feeds])]
    if not configs:
        raise InvalidInputError("the sweep needs at least one feed configuration")
    labels = [c.label for c in configs]
    if len(set(labels)) != len(labels):
        raise InvalidInputError(f"feed configuration repeated in {labels}")
    if claim not in CLAIM_RULES:
        raise InvalidInputError(f"unknown claim rule {claim!r}; choose one of {', '.join(CLAIM_RULES)}")
    if feeding not in FEEDING:
        raise InvalidInputError(f"unknown feeding {feeding!r}; choose one of {', '.join(FEEDING)}")
    if isinstance(margin, bool) or int(margin) != margin or margin < 0:
        raise InvalidInputError(f"margin must be a non-negative number of cells, got {margin!r}")
    seed_values = _seed_list(seeds, config.seed)
    return [RunSpec(name, s, n, seed, fc.label, fc.columns(s, int(margin)), claim, config, int(margin), feeding,
                    bool(repair), fc.parts)
            for name, s in named for fc in configs for n in counts for seed in seed_values]


def check_sites(specs: Sequence[RunSpec]) -> None:
    """Raise `InvalidInputError` when the site of every run in ``specs`` is bad input (a feed under
    the structure or off the floor, more robots than free floor): every run would then fail at plan
    time for one reason, and a sweep of them would store only failures. The message names the first
    such run and its reason. A sweep with some good sites passes: its bad ones are failed rows
    (`sweep` itself never calls this; `smac study scalability` does, before any run). Sites do not
    depend on the seed's draws for their validity, so one check per structure, feed configuration
    and robot count covers every seed."""
    from ..site import Site

    one: dict[tuple[str, str, int], RunSpec] = {}
    for spec in specs:
        one.setdefault((spec.name, spec.feeds, spec.robots), spec)
    first = None
    for spec in one.values():
        try:
            Site.default(spec.structure, spec.robots, feeds=spec.feed_columns, margin=spec.margin, seed=spec.seed)
        except InvalidInputError as exc:
            first = first or (spec, exc)
        else:
            return
    if first is not None:
        spec, exc = first
        raise InvalidInputError(f"{spec.name}, feeds {spec.feeds}, {spec.robots} robot{'s' * (spec.robots > 1)}: "
                                f"{exc}; every run of the sweep would fail at plan time, so none was run")


def record_path(folder: str | os.PathLike, spec: RunSpec) -> Path:
    """Where a sweep with ``out=folder`` keeps ``spec``'s record."""
    def slug(text: str) -> str:
        return re.sub(r"[^A-Za-z0-9.+-]+", "~", text).strip("~.")[:40] or "x"

    return Path(folder) / RUNS_FOLDER / f"{slug(spec.name)}_{spec.robots}r_{slug(spec.feeds)}_s{spec.seed}_{spec.key}.json"


def load_record(path: Path, spec: RunSpec) -> dict | None:
    """The stored record of ``spec`` at ``path``, or None when there is none (or it is not that run's)."""
    try:
        record = json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        return None
    except (OSError, ValueError) as exc:
        log.warning("%s: not a run record (%s); running it again", path, exc)
        return None
    if not isinstance(record, dict) or record.get("key") != spec.key or \
            record.get("params", {}).get("version") != RECORD_VERSION:
        log.warning("%s: a record of another run; running it again", path)
        return None
    return record


def store_record(path: Path, record: dict) -> None:
    with atomic_write(path) as fh:
        json.dump(record, fh, indent=1, allow_nan=True)
        fh.write("\n")


# ---- the sweep ------------------------------------------------------------------------------------


def machine_cores() -> int:
    """Cores this process may use."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not Linux
        return os.cpu_count() or 1


def sweep(structures, robots: Iterable[int] = (1, 2, 3, 4), feeds: Iterable = (DEFAULT_FEEDS,), seeds=1, *,
          claim: str = "auction", config: SimConfig = SimConfig(), margin: int = 1, feeding: str = "brigade",
          repair: bool = True, out: str | os.PathLike | None = None, client=None, workers: int | None = None,
          connect_timeout: float = 10.0, fresh: bool = False,
          progress: Callable[[int, int, dict], None] | None = None) -> SweepResult:
    """Run ``structures`` × ``robots`` × ``feeds`` × ``seeds`` (see the module docstring).

    ``structures``: built-in names or files, `Structure` objects, (name, Structure) pairs or a
    mapping name -> Structure. ``feeds``: feed configurations (`feed_config`), e.g.
    ``("corner", "sides", "3,-1;-1,3")``. ``seeds``: a count (seeds ``config.seed`` onwards) or
    the seeds themselves. ``claim``, ``config`` and ``margin`` as in `study.scalability`;
    ``feeding`` as in `planning.plan_construction`; ``repair`` as in `study.RunSpec`.

    ``out``: a folder; every finished run is stored in ``out/runs`` as it completes, stored runs
    are reused (``fresh=True``: run them all again), and the table is written as
    ``out/sweep.csv`` and ``out/sweep.parquet``. ``client``: None (a `LocalCluster` of
    ``workers`` single-threaded processes, default one per core and at most one per run to do;
    ``workers=0``: in this process), a `distributed.Client`, or a scheduler address.
    ``progress(done, total, record)``: once before any run with ``record`` None and ``done`` the
    runs reused, then after each run done now.

    Raises `InvalidInputError` for bad input or a scheduler that does not answer within
    ``connect_timeout`` seconds (or has no worker by then); a run that fails is a failed row.
    """
    specs = grid(structures, robots, feeds, seeds, claim=claim, config=config, margin=margin, feeding=feeding,
                 repair=repair)
    if workers is not None and (isinstance(workers, bool) or int(workers) != workers
                                or not 0 <= workers <= MAX_WORKERS):
        raise InvalidInputError(f"workers must be 0 to {MAX_WORKERS}, got {workers!r}")
    if workers is not None and client is not None:
        raise InvalidInputError("workers sizes the local cluster; a given client or scheduler runs on its own workers")
    if not (isinstance(connect_timeout, (int, float)) and math.isfinite(connect_timeout) and connect_timeout > 0):
        raise InvalidInputError(f"connect_timeout must be a positive number of seconds, got {connect_timeout!r}")
    folder = None if out is None else check_output_folder(out, "sweep folder")
    records: dict[str, dict] = {}
    if folder is not None and not fresh:
        for spec in specs:
            rec = load_record(record_path(folder, spec), spec)
            if rec is not None:
                records[spec.key] = rec
    todo = [spec for spec in specs if spec.key not in records]
    reused = len(records)
    if reused:
        log.info("reused %d of %d runs stored in %s", reused, len(specs), folder / RUNS_FOLDER)
    done = [reused]
    if progress is not None:
        progress(reused, len(specs), None)

    def finished(spec: RunSpec, record: dict) -> None:
        if folder is not None and record["stage"] not in ("error", "worker"):
            store_record(record_path(folder, spec), record)
        records[spec.key] = record
        done[0] += 1
        if progress is not None:
            progress(done[0], len(specs), record)

    engine = "nothing to run"
    if todo and client is None and workers == 0:
        engine = "this process"
        for spec in todo:
            finished(spec, execute(spec))
    elif todo:
        engine = _on_dask(todo, finished, client=client, workers=workers, connect_timeout=float(connect_timeout))
    result = SweepResult(tuple(records[s.key] for s in specs), reused, len(todo), folder, engine)
    if folder is not None:
        result.write(folder)
    return result


def _on_dask(todo: Sequence[RunSpec], finished, *, client, workers: int | None, connect_timeout: float) -> str:
    """Run ``todo`` on a dask cluster (see `sweep`), calling ``finished(spec, record)`` as each completes;
    returns what ran them, in words."""
    from distributed import Client, LocalCluster, as_completed

    cluster = own = None
    quiet = logging.getLogger("distributed")  # its INFO lines (workers starting, closing) are not ours to print
    level = quiet.level
    quiet.setLevel(max(level, logging.ERROR))
    try:
        if client is None:
            n = workers or max(1, min(machine_cores(), len(todo)))
            cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=":0",
                                   silence_logs=logging.ERROR)
            client = own = Client(cluster, set_as_default=False)
            log.info("local dask cluster of %d workers at %s (dashboard %s)", n, cluster.scheduler_address,
                     getattr(cluster, "dashboard_link", "none"))
            engine = f"a local cluster of {n} worker{'s' * (n > 1)}"
        elif isinstance(client, (str, os.PathLike)):
            client = own = _connect(os.fspath(client), connect_timeout)
            engine = f"the dask scheduler at {client.scheduler.address}"
        else:
            engine = f"the dask scheduler at {client.scheduler.address}"
        futures = {client.submit(execute, spec, key=f"smac-run-{spec.key}", pure=False): spec for spec in todo}
        for future in as_completed(list(futures), loop=client.loop):
            spec = futures.pop(future)
            try:
                record = future.result()
            except Exception as exc:  # the worker, not the run: lost, or could not import smac_opt
                record = _worker_failure(spec, exc)
            future.release()
            finished(spec, record)
        return engine
    finally:
        if own is not None:
            own.close()
        if cluster is not None:
            cluster.close()
        quiet.setLevel(level)


def _connect(address: str, timeout: float):
    """A client of the scheduler at ``address`` that has at least one worker, or `InvalidInputError`."""
    from distributed import Client

    hint = "start one with `dask scheduler` and `dask worker ADDRESS`, or leave the scheduler out for a local cluster"
    try:  # the form first: a Client that fails on a malformed address lingers and complains when collected
        from distributed.comm.addressing import parse_address, parse_host_port
        from distributed.comm.registry import get_backend

        scheme, location = parse_address(address.strip())
        get_backend(scheme)
        if scheme in ("tcp", "tls", "ws", "wss"):
            parse_host_port(location)
    except (ValueError, TypeError) as exc:
        raise InvalidInputError(f"dask scheduler address {address!r}: {' '.join(str(exc).split())}; "
                                "give one such as tcp://127.0.0.1:8786") from None
    try:
        client = Client(address.strip(), timeout=timeout, set_as_default=False)
    except (OSError, ValueError, TypeError) as exc:
        reason = " ".join(str(exc).split()) or type(exc).__name__
        raise InvalidInputError(f"dask scheduler {address!r} did not answer: {reason}; {hint}") from None
    try:
        client.wait_for_workers(1, timeout=timeout)
    except (OSError, TimeoutError):
        client.close()
        raise InvalidInputError(f"dask scheduler {address!r} has no worker after {timeout:g} s; "
                                "start one with `dask worker ADDRESS`") from None
    return client


def _worker_failure(spec: RunSpec, exc: BaseException) -> dict:
    reason = " ".join(f"{type(exc).__name__}: {exc}".split())
    return {"key": spec.key, "params": spec.params(), "success": False,
            "failure": f"the worker did not return the run: {reason}", "stage": "worker", "replay": "not run",
            "summary": None, "robots": [], "wall_s": 0.0}
