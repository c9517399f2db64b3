"""The scalability study (paper §V, "Scalability study" and "Task specialization").

The paper builds a 10x10 plane and the 316-block pyramid with 1 to 4 robots,
plots construction time against the number of robots with a second-order
polynomial fitted to it, and stacks each robot's time per behaviour (Update,
Move, Wait, Build, Ferry). `scalability` plans and simulates one run per
(robot count, seed) and keeps exactly those numbers; `fit_makespan` is the
least-squares quadratic.

The SMAC authors' own simulator counts simulator ticks, not
seconds; `SMAC_PYRAMID_STEPS` holds their pyramid figures for comparison of
trends only.
"""

from __future__ import annotations

import csv
import logging
import os
import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from ..errors import InvalidInputError
from ..formats import atomic_write, load_structure
from ..lattice import Structure
from .executor import BEHAVIOURS, SimConfig, simulate

log = logging.getLogger(__name__)

SMAC_PYRAMID_STEPS = {1: 61_850, 2: 31_013, 3: 25_155, 4: 19_702}
"""SMAC authors' simulator, pyramid 316 blocks: time steps (ticks) to finish, by robot count."""
SMAC_PYRAMID_PLACED = {1: 316, 2: 316, 3: 313, 4: 311}
"""Blocks those runs placed: the 3- and 4-robot runs stopped short of 316."""

CSV_COLUMNS = ("structure", "blocks", "claim", "timing", "robots", "seed", "success", "failure",
               "blocks_placed", "blocks_required", "makespan_s", "steps", "wall_s",
               "robot", "robot_steps", "ferried", *(f"{b}_s" for b in BEHAVIOURS))
"""One CSV row per robot per run; the run's columns repeat on each of its robots' rows."""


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
    (`replay`); ``makespan_s`` in simulated seconds, ``steps`` the inching steps of all robots
    together, ``wall_s`` the real time of planning and simulating."""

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

    def to_dict(self) -> dict:
        return {"robots": self.robots, "seed": self.seed, "success": self.success, "failure": self.failure,
                "blocks_placed": self.blocks_placed, "blocks_required": self.blocks_required,
                "makespan_s": self.makespan_s, "steps": self.steps, "wall_s": self.wall_s,
                "per_robot": [{"id": r.id, **dict(zip(BEHAVIOURS, r.seconds)), "steps": r.steps,
                               "ferried": r.ferried} for r in self.per_robot]}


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


@dataclass(frozen=True)
class StudyResult:
    """Every run of a study of one structure; see `scalability`."""

    structure: str
    blocks: int
    claim: str
    timing: str
    runs: tuple[StudyRun, ...]

    @property
    def robot_counts(self) -> tuple[int, ...]:
        return tuple(sorted({r.robots for r in self.runs}))

    @property
    def all_completed(self) -> bool:
        """Every run succeeded and placed every block."""
        return all(r.success and r.blocks_placed == r.blocks_required for r in self.runs)

    @property
    def fit(self) -> MakespanFit | None:
        """The quadratic fit over the completed runs (a run that did not finish has no makespan to
        speak of); None when no run completed."""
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
        return {"structure": self.structure, "blocks": self.blocks, "claim": self.claim, "timing": self.timing,
                "all_completed": self.all_completed,
                "fit": None if fit is None else {"coefficients": list(fit.coefficients), "degree": fit.degree,
                                                 "r2": fit.r2, "points": fit.points},
                "summary": self.summary(), "runs": [r.to_dict() for r in self.runs]}

    def to_csv(self, path: str | os.PathLike) -> Path:
        """Write one row per robot per run (`CSV_COLUMNS`), atomically; floats keep full precision."""
        target = Path(path)
        with atomic_write(target, "w") as fh:
            w = csv.writer(fh, lineterminator="\n")
            w.writerow(CSV_COLUMNS)
            for run in self.runs:
                head = (self.structure, self.blocks, self.claim, self.timing, run.robots, run.seed, run.success,
                        run.failure or "", run.blocks_placed, run.blocks_required, repr(run.makespan_s), run.steps,
                        repr(run.wall_s))
                for r in run.per_robot:
                    w.writerow((*head, r.id, r.steps, r.ferried, *(repr(s) for s in r.seconds)))
        return target

    @classmethod
    def from_csv(cls, path: str | os.PathLike) -> StudyResult:
        """Read what `to_csv` wrote."""
        with open(path, newline="") as fh:
            rows = list(csv.DictReader(fh))
        if not rows or set(CSV_COLUMNS) - set(rows[0]):
            raise InvalidInputError(f"{path}: not a scalability CSV (expected columns {', '.join(CSV_COLUMNS)})")
        runs: dict[tuple[int, int], list[dict]] = {}
        for row in rows:
            runs.setdefault((int(row["robots"]), int(row["seed"])), []).append(row)
        first = rows[0]
        return cls(first["structure"], int(first["blocks"]), first["claim"], first["timing"],
                   tuple(_run_from_rows(rs) for rs in runs.values()))


def _run_from_rows(rows: list[dict]) -> StudyRun:
    h = rows[0]
    per_robot = tuple(RobotTimes(int(r["robot"]), tuple(float(r[f"{b}_s"]) for b in BEHAVIOURS),
                                 int(r["robot_steps"]), int(r["ferried"])) for r in rows)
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


def scalability(structure: Structure | str, robots: Iterable[int] = (1, 2, 3, 4), seeds: int = 1,
                claim: str = "auction", config: SimConfig = SimConfig(), *, margin: int = 1,
                name: str | None = None,
                progress: Callable[[int, int, StudyRun], None] | None = None) -> StudyResult:
    """Plan and simulate ``structure`` once per robot count and seed (paper §V, scalability study).

    Seeds run from ``config.seed`` to ``config.seed + seeds - 1``; a seed sets the robots' random
    starts (`Site.default` with ``margin`` cells of floor around the footprint) and the run's
    random draws. ``progress(done, total, run)`` is called after each run. Runs that fail (a
    deadlock, say) are kept with their failure; they are left out of the fit.
    """
    from ..planning import plan_construction
    from ..site import Site
    from .replay import replay

    if isinstance(structure, str):
        name = name or structure
        structure = load_structure(structure)
    name = name or "structure"
    counts = _robot_counts(robots)
    if int(seeds) != seeds or seeds < 1:
        raise InvalidInputError(f"seeds must be a positive integer, got {seeds!r}")
    jobs = [(n, config.seed + k) for n in counts for k in range(int(seeds))]
    runs = []
    for done, (n, seed) in enumerate(jobs, start=1):
        wall = time.perf_counter()
        plan = plan_construction(structure, site=Site.default(structure, n, margin=margin, seed=seed),
                                 claim=claim, name=name)
        res = simulate(plan, config=replace(config, seed=seed))
        audit = replay(res.events)  # a run counts as a success only if its log replays clean
        per_robot = tuple(RobotTimes(int(r["id"]), tuple(float(r[b]) for b in BEHAVIOURS), int(r["steps"]),
                                     int(r["ferried"])) for r in res.robots)
        run = StudyRun(n, seed, res.success and audit.ok, res.failure or audit.first(), res.blocks_placed,
                       res.blocks_required,
                       float(res.makespan_s), res.steps, time.perf_counter() - wall, per_robot)
        log.info("%s: %d robots, seed %d: %s, makespan %.0f s, %d steps", name, n, seed,
                 "done" if run.success else f"FAILED ({run.failure})", run.makespan_s, run.steps)
        runs.append(run)
        if progress is not None:
            progress(done, len(jobs), run)
    return StudyResult(name, len(structure), claim, config.timing, tuple(runs))
