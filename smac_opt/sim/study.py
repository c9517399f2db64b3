"""The scalability study (paper §V, "Scalability study" and "Task specialization").

The paper builds a 10x10 plane and the 316-block pyramid with 1 to 4 robots,
plots construction time against the number of robots with a second-order
polynomial fitted to it, and stacks each robot's time per behaviour (Update,
Move, Wait, Build, Ferry). `scalability` plans and simulates one run per
(robot count, seed) and keeps exactly those numbers; `fit_makespan` is the
least-squares quadratic.

One run is a `RunSpec` (structure, robots, feed configuration, seed, claim
rule, timing) and `execute` does it: site, plan, simulation, then an
independent `replay` of the event log; a run counts as a success only if the
executor says so *and* its log replays clean. A run refused at plan time (an
unachievable structure, a feed off the floor, more robots than floor) is a
failed run with its reason, not an exception. `execute` returns a JSON-able
record, the unit `sim.sweep` stores, resumes and tabulates; `scalability` is
the sequential study of one structure over the same records.

The SMAC authors' own simulator counts simulator ticks, not
seconds; `SMAC_PYRAMID_STEPS` holds their pyramid figures for comparison of
trends only.
"""

from __future__ import annotations

import csv
import dataclasses
import hashlib
import json
import logging
import math
import os
import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from ..errors import InvalidInputError, SmacError
from ..formats import atomic_write, load_structure
from ..lattice import Structure
from ..site import Column
from .executor import BEHAVIOURS, SimConfig, simulate

log = logging.getLogger(__name__)

SMAC_PYRAMID_STEPS = {1: 61_850, 2: 31_013, 3: 25_155, 4: 19_702}
"""SMAC authors' simulator, pyramid 316 blocks: time steps (ticks) to finish, by robot count."""
SMAC_PYRAMID_PLACED = {1: 316, 2: 316, 3: 313, 4: 311}
"""Blocks those runs placed: the 3- and 4-robot runs stopped short of 316."""

CSV_COLUMNS = ("structure", "blocks", "feeds", "claim", "timing", "robots", "seed", "success", "failure",
               "blocks_placed", "blocks_required", "makespan_s", "steps", "wall_s",
               "robot", "robot_steps", "ferried", *(f"{b}_s" for b in BEHAVIOURS))
"""One CSV row per robot per run; the run's columns repeat on each of its robots' rows (a run refused
at plan time has one row with the robot columns empty). ``feeds`` may be missing in files written before it was added."""
RECORD_VERSION = 1
"""Layout of the run record `execute` returns; part of every run key, so a change reruns stored runs."""
DEFAULT_FEEDS = "corner"
"""The label of the site's default feed configuration: one feed at the floor's low corner."""


@dataclass(frozen=True)
class RobotTimes:
    """One robot's share of a run: simulated seconds per behaviour (in `BEHAVIOURS` order),
    inching steps and blocks ferried."""

    id: int
    seconds: tuple[float, ...]
    steps: int
    ferried: int

    def __getitem__(self, behaviour: str) -> float:
        return self.seconds[BEHAVIOURS.index(behaviour)]

    @property
    def total_s(self) -> float:
        return float(sum(self.seconds))


@dataclass(frozen=True)
class StudyRun:
    """One plan + simulation. ``success``: the run completed and its event log replays clean
    (`replay`); ``makespan_s`` in simulated seconds (when it stopped, for a run that did not complete;
    NaN for a run refused at plan time, which has no robots), ``steps`` the inching steps of all
    robots together, ``wall_s`` the real time of planning, simulating and replaying."""

    robots: int
    seed: int
    success: bool
    failure: str | None
    blocks_placed: int
    blocks_required: int
    makespan_s: float
    steps: int
    wall_s: float
    per_robot: tuple[RobotTimes, ...]

    def behaviour_s(self, behaviour: str) -> np.ndarray:
        """Seconds each robot spent in ``behaviour``, by robot id."""
        return np.array([r[behaviour] for r in self.per_robot])

    @classmethod
    def from_record(cls, record: dict) -> StudyRun:
        """The run an `execute` record describes."""
        p, s = record["params"], record["summary"] or {}
        per_robot = tuple(RobotTimes(int(r["id"]), tuple(float(r[b]) for b in BEHAVIOURS), int(r["steps"]),
                                     int(r["ferried"])) for r in record["robots"])
        return cls(int(p["robots"]), int(p["seed"]), bool(record["success"]), record["failure"],
                   int(s.get("blocks_placed", 0)), int(s.get("blocks_required", p["blocks"])),
                   float(s.get("makespan_s", math.nan)), int(s.get("steps", 0)), float(record["wall_s"]), per_robot)

    def to_dict(self) -> dict:
        return {"robots": self.robots, "seed": self.seed, "success": self.success, "failure": self.failure,
                "blocks_placed": self.blocks_placed, "blocks_required": self.blocks_required,
                "makespan_s": self.makespan_s, "steps": self.steps, "wall_s": self.wall_s,
                "per_robot": [{"id": r.id, **dict(zip(BEHAVIOURS, r.seconds)), "steps": r.steps,
                               "ferried": r.ferried} for r in self.per_robot]}


FIT_KINDS = {0: "constant", 1: "linear", 2: "quadratic"}
"""A fit's degree in words: `fit_makespan` drops to linear with two robot counts, constant with one."""


@dataclass(frozen=True)
class MakespanFit:
    """Least-squares polynomial of makespan (s) against robot count; ``coefficients`` highest power
    first (numpy.polyfit order), so a quadratic is ``a n^2 + b n + c``."""

    coefficients: tuple[float, ...]
    r2: float
    points: int

    @property
    def degree(self) -> int:
        return len(self.coefficients) - 1

    @property
    def kind(self) -> str:
        """What was fitted, in words: ``quadratic`` (the paper's), ``linear`` (two robot counts),
        ``constant`` (one), or ``degree k``."""
        return FIT_KINDS.get(self.degree, f"degree {self.degree}")

    def __call__(self, robots) -> np.ndarray:
        return np.polyval(self.coefficients, np.asarray(robots, dtype=float))

    def formula(self, unit_s: float = 1.0) -> str:
        """The polynomial as text in units of ``unit_s`` seconds, e.g. ``+1.6 n² -12.2 n +44``."""
        powers = range(self.degree, -1, -1)
        return " ".join(f"{c / unit_s:+.3g}" + ("", " n", " n²", " n³")[p] if p < 4 else f"{c / unit_s:+.3g} n^{p}"
                        for p, c in zip(powers, self.coefficients))


def fit_makespan(robots: Sequence[float], makespan_s: Sequence[float], degree: int = 2) -> MakespanFit:
    """The paper's second-order polynomial fit (§V, "Scalability study"). With fewer distinct robot
    counts than ``degree + 1`` the degree drops so the fit stays determined."""
    x = np.asarray(robots, dtype=float)
    y = np.asarray(makespan_s, dtype=float)
    if x.shape != y.shape or x.size == 0:
        raise InvalidInputError("fit_makespan needs one makespan per robot count, and at least one")
    deg = min(int(degree), len(np.unique(x)) - 1)
    coeffs = np.polyfit(x, y, deg)
    residual = y - np.polyval(coeffs, x)
    spread = float(np.sum((y - y.mean()) ** 2))
    r2 = 1.0 - float(np.sum(residual ** 2)) / spread if spread > 0 else 1.0
    return MakespanFit(tuple(float(c) for c in coeffs), r2, int(x.size))


def fit_description(fits: Iterable[MakespanFit | None]) -> str:
    """What was fitted, for a title: "quadratic least-squares fit (paper §V)" when every fit is the
    paper's quadratic; otherwise the kinds fitted and why, e.g. "linear least-squares fit (2 robot
    counts; the paper's quadratic needs 3)"."""
    fits = [f for f in fits if f is not None]
    kinds = list(dict.fromkeys(f.kind for f in sorted(fits, key=lambda f: -f.degree)))
    if not kinds:
        return "no fit (no run completed)"
    if kinds == ["quadratic"]:
        return "quadratic least-squares fit (paper §V)"
    fewer = sorted({f.degree for f in fits if f.degree < 2}, reverse=True)
    why = ", ".join(("" if kinds == [FIT_KINDS[d]] else f"{FIT_KINDS[d]}: ")
                    + f"{d + 1} robot count{'s' * (d > 0)}" for d in fewer)
    return " / ".join(kinds) + f" least-squares fit ({why}; the paper's quadratic needs 3)"


@dataclass(frozen=True)
class StudyResult:
    """Every run of a study of one structure with one feed configuration (``feeds``, a label such as
    ``corner``, ``sides`` or ``3,-1;-1,3``; see `sim.sweep.feed_config`); see `scalability`."""

    structure: str
    blocks: int
    claim: str
    timing: str
    runs: tuple[StudyRun, ...]
    feeds: str = DEFAULT_FEEDS

    @property
    def robot_counts(self) -> tuple[int, ...]:
        return tuple(sorted({r.robots for r in self.runs}))

    @property
    def all_completed(self) -> bool:
        """Every run succeeded and placed every block."""
        return all(r.success and r.blocks_placed == r.blocks_required for r in self.runs)

    @property
    def fit(self) -> MakespanFit | None:
        """The least-squares fit over the completed runs (a run that did not finish has no makespan
        to speak of): quadratic, or of degree min(2, robot counts completed - 1) (`MakespanFit.kind`);
        None when no run completed."""
        done = [r for r in self.runs if r.success]
        if not done:
            return None
        return fit_makespan([r.robots for r in done], [r.makespan_s for r in done])

    def makespan_s(self, robots: int) -> np.ndarray:
        """Makespans (s) of the completed runs with ``robots`` robots, by seed."""
        return np.array([r.makespan_s for r in self.runs if r.robots == robots and r.success])

    def summary(self) -> list[dict]:
        """One row per robot count: runs, completed, makespan mean / min / max (s), the fit there,
        mean inching steps, and the SMAC authors' steps when this is their pyramid."""
        fit = self.fit
        rows = []
        for n in self.robot_counts:
            runs = [r for r in self.runs if r.robots == n]
            t = self.makespan_s(n)
            ref = SMAC_PYRAMID_STEPS.get(n) if self.blocks == 316 and self.structure.startswith("pyramid") else None
            rows.append({
                "robots": n, "runs": len(runs), "completed": int(sum(r.success for r in runs)),
                "makespan_s": float(t.mean()) if t.size else None,
                "makespan_min_s": float(t.min()) if t.size else None,
                "makespan_max_s": float(t.max()) if t.size else None,
                "fit_s": float(fit(n)) if fit is not None else None,
                "steps": float(np.mean([r.steps for r in runs])),
                "smac_authors_steps": ref,
            })
        return rows

    def to_dict(self) -> dict:
        fit = self.fit
        return {"structure": self.structure, "blocks": self.blocks, "feeds": self.feeds, "claim": self.claim,
                "timing": self.timing, "all_completed": self.all_completed,
                "fit": None if fit is None else {"coefficients": list(fit.coefficients), "degree": fit.degree,
                                                 "kind": fit.kind,
                                                 "r2": fit.r2, "points": fit.points},
                "summary": self.summary(), "runs": [r.to_dict() for r in self.runs]}

    def to_csv(self, path: str | os.PathLike) -> Path:
        """Write one row per robot per run (`CSV_COLUMNS`), atomically; floats keep full precision."""
        target = Path(path)
        with atomic_write(target, "w") as fh:
            w = csv.writer(fh, lineterminator="\n")
            w.writerow(CSV_COLUMNS)
            for run in self.runs:
                head = (self.structure, self.blocks, self.feeds, self.claim, self.timing, run.robots, run.seed,
                        run.success, run.failure or "", run.blocks_placed, run.blocks_required, repr(run.makespan_s),
                        run.steps, repr(run.wall_s))
                for r in run.per_robot:
                    w.writerow((*head, r.id, r.steps, r.ferried, *(repr(s) for s in r.seconds)))
                if not run.per_robot:  # refused at plan time: the run's columns, no robot
                    w.writerow((*head, "", "", "", *("" for _ in BEHAVIOURS)))
        return target

    @classmethod
    def from_csv(cls, path: str | os.PathLike) -> StudyResult:
        """Read what `to_csv` wrote."""
        with open(path, newline="") as fh:
            rows = list(csv.DictReader(fh))
        if not rows or set(CSV_COLUMNS) - {"feeds"} - set(rows[0]):
            raise InvalidInputError(f"{path}: not a scalability CSV (expected columns {', '.join(CSV_COLUMNS)})")
        runs: dict[tuple[int, int], list[dict]] = {}
        for row in rows:
            runs.setdefault((int(row["robots"]), int(row["seed"])), []).append(row)
        first = rows[0]
        return cls(first["structure"], int(first["blocks"]), first["claim"], first["timing"],
                   tuple(_run_from_rows(rs) for rs in runs.values()), first.get("feeds") or DEFAULT_FEEDS)


def _run_from_rows(rows: list[dict]) -> StudyRun:
    h = rows[0]
    per_robot = tuple(RobotTimes(int(r["robot"]), tuple(float(r[f"{b}_s"]) for b in BEHAVIOURS),
                                 int(r["robot_steps"]), int(r["ferried"])) for r in rows if r["robot"] != "")
    return StudyRun(int(h["robots"]), int(h["seed"]), h["success"] == "True", h["failure"] or None,
                    int(h["blocks_placed"]), int(h["blocks_required"]), float(h["makespan_s"]), int(h["steps"]),
                    float(h["wall_s"]), per_robot)


def _robot_counts(robots: Iterable[int]) -> tuple[int, ...]:
    counts = tuple(robots)
    if not counts:
        raise InvalidInputError("the study needs at least one robot count")
    for n in counts:
        if isinstance(n, bool) or int(n) != n or n < 1:
            raise InvalidInputError(f"robot counts must be positive integers, got {n!r}")
    if len(set(counts)) != len(counts):
        raise InvalidInputError(f"robot count repeated in {list(counts)}")
    return tuple(int(n) for n in counts)


@dataclass(frozen=True)
class RunSpec:
    """One run: ``structure`` (called ``name``) with ``robots`` robots and ``seed`` (robot starts and
    the run's draws), fed at ``feed_columns`` (floor columns; None: the site's default, the floor's
    low corner) under the label ``feeds``, claims by ``claim``, timing ``config`` (its seed is
    replaced by ``seed``), ``margin`` floor cells around the footprint; ``repair``: a refused plan is
    planned again with temporary blocks (`planning.repair`), its site's feeds resolved from
    ``feed_parts`` (the configuration's layout names and columns; None: ``feed_columns``) on the
    ground with them."""

    name: str
    structure: Structure
    robots: int
    seed: int
    feeds: str = DEFAULT_FEEDS
    feed_columns: tuple[Column, ...] | None = None
    claim: str = "auction"
    config: SimConfig = SimConfig()
    margin: int = 1
    feeding: str = "brigade"
    repair: bool = True
    feed_parts: tuple[str | Column, ...] | None = None

    def params(self) -> dict:
        """Everything the run's outcome depends on, as JSON: the structure by its cells' SHA-256."""
        cells = json.dumps([[int(v) for v in c] for c in sorted(self.structure.cells)], separators=(",", ":"))
        config = dataclasses.asdict(self.config)
        config.pop("seed")
        return {"version": RECORD_VERSION, "structure": self.name,
                "structure_sha256": hashlib.sha256(cells.encode()).hexdigest(), "blocks": len(self.structure),
                "robots": int(self.robots), "feeds": self.feeds,
                "feed_columns": None if self.feed_columns is None else [list(c) for c in self.feed_columns],
                "seed": int(self.seed), "claim": self.claim, "margin": int(self.margin), "config": config,
                **({} if self.feeding == "brigade" else {"feeding": self.feeding}),
                **({} if self.repair else {"repair": False})}

    @property
    def key(self) -> str:
        """20 hex digits of the SHA-256 of `params` (canonical JSON): equal keys, equal runs."""
        text = json.dumps(self.params(), sort_keys=True, separators=(",", ":"))
        return hashlib.sha256(text.encode()).hexdigest()[:20]


RUN_STAGES = ("plan", "simulate", "replay", "error", "worker")
"""Where a failed run stopped: refused while its site or plan was made, did not complete in the
simulation, completed but its log did not replay clean, an unexpected exception (a bug), or (in a
sweep on dask) the worker never returned it (lost, or could not import smac_opt)."""


def execute(spec: RunSpec) -> dict:
    """Do one run and return its record (JSON-able): ``key``, ``params``, ``success`` (completed *and*
    the event log replays clean), ``failure`` and ``stage`` (`RUN_STAGES`; None on success),
    ``replay`` ("clean", the replay's first violation, or "not run"), ``summary`` (`SimResult.to_dict`
    without its robots; None when refused at plan time), ``robots`` (per robot: seconds per behaviour,
    steps, ferried ...) and ``wall_s`` (plan + simulation + replay, real seconds). A `SmacError` while
    the site or plan is made is a failed run (stage "plan"); any other exception is logged with its
    traceback and recorded as stage "error"."""
    from ..planning import plan_construction
    from ..planning.repair import plan_repaired
    from ..site import Site
    from .replay import replay

    wall = time.perf_counter()
    record = {"key": spec.key, "params": spec.params(), "success": False, "failure": None, "stage": None,
              "replay": "not run", "summary": None, "robots": [], "wall_s": 0.0}
    stage = "plan"
    try:
        options = {"claim": spec.claim, "name": spec.name, "feeding": spec.feeding}
        repaired = None
        if spec.repair:
            feeds = spec.feed_columns if spec.feed_parts is None else spec.feed_parts
            repaired = plan_repaired(spec.structure, spec.robots, feeds=feeds, seed=spec.seed, margin=spec.margin,
                                     **options)
            plan = repaired.plan
        else:
            site = Site.default(spec.structure, spec.robots, feeds=spec.feed_columns, margin=spec.margin,
                                seed=spec.seed)
            plan = plan_construction(spec.structure, site=site, **options)
        stage = "simulate"
        res = simulate(plan, config=replace(spec.config, seed=spec.seed))
        audit = replay(res.events)  # a run counts as a success only if its log replays clean
    except SmacError as exc:
        record.update(failure=str(exc), stage=stage)
    except Exception as exc:  # a bug: keep the sweep going, say what it was
        log.exception("%s, %d robots, feeds %s, seed %d", spec.name, spec.robots, spec.feeds, spec.seed)
        doing = "planning" if stage == "plan" else "simulating"
        record.update(failure=f"internal error while {doing}: {type(exc).__name__}: {exc}", stage="error")
    else:
        summary = {**res.to_dict(), "feeding": plan.feeding,   # lean may have been planned as a brigade
                   "repair": None if repaired is None else repaired.to_dict()}
        record["robots"] = summary.pop("robots", [])
        summary.pop("violations", None)  # the failure names the first; the replay verdict is its own field
        ok = res.success and audit.ok
        record.update(success=ok, failure=None if ok else (res.failure or audit.first()),
                      stage=None if ok else ("simulate" if not res.success else "replay"),
                      replay="clean" if audit.ok else audit.first(), summary=_jsonable(summary))
    record["wall_s"] = time.perf_counter() - wall
    log.info("%s, %d robots, feeds %s, seed %d: %s", spec.name, spec.robots, spec.feeds, spec.seed,
             "done" if record["success"] else f"FAILED at {record['stage']} ({record['failure']})")
    return record


def _jsonable(value):
    """Plain JSON types (NumPy scalars to Python, tuples to lists), recursively."""
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if isinstance(value, np.generic):
        return value.item()
    return value


def scalability(structure: Structure | str, robots: Iterable[int] = (1, 2, 3, 4), seeds: int = 1,
                claim: str = "auction", config: SimConfig = SimConfig(), *, margin: int = 1,
                repair: bool = True, name: str | None = None,
                progress: Callable[[int, int, StudyRun], None] | None = None) -> StudyResult:
    """Plan and simulate ``structure`` once per robot count and seed (paper §V, scalability study),
    one after the other in this process, with the site's default feed (the floor's low corner).

    Seeds run from ``config.seed`` to ``config.seed + seeds - 1``; a seed sets the robots' random
    starts (`Site.default` with ``margin`` cells of floor around the footprint) and the run's
    random draws; ``repair`` as in `RunSpec`. ``progress(done, total, run)`` is called after each run. Runs that fail (refused at
    plan time, a deadlock, a log that does not replay) are kept with their failure; they are left
    out of the fit. For several structures, feed configurations, a cluster or a resumable folder,
    use `sim.sweep.sweep`: its runs are the same (`execute`).
    """
    if isinstance(structure, str):
        name = name or structure
        structure = load_structure(structure)
    name = name or "structure"
    counts = _robot_counts(robots)
    if int(seeds) != seeds or seeds < 1:
        raise InvalidInputError(f"seeds must be a positive integer, got {seeds!r}")
    specs = [RunSpec(name, structure, n, config.seed + k, claim=claim, config=config, margin=margin, repair=repair)
             for n in counts for k in range(int(seeds))]
    runs = []
    for done, spec in enumerate(specs, start=1):
        run = StudyRun.from_record(execute(spec))
        runs.append(run)
        if progress is not None:
            progress(done, len(specs), run)
    return StudyResult(name, len(structure), claim, config.timing, tuple(runs))
