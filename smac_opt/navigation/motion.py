"""Collision-free joint-space paths with OMPL: the motions between Face* footsteps (paper §IV-B).

`plan_joint_path` plans between two joint configurations of an n-joint arm
in a box of joint limits, given any validity test ``is_valid(q) -> bool``
(navigation passes the FCL collision model). It is seeded, and a search ends
after a budget of validity checks (not of wall time), so the same seed gives
the same path on any machine under any load; motions are checked every
``resolution`` rad; the path is simplified (OMPL's `PathSimplifier`:
redundant vertices dropped, then rope shortcuts; deterministic) and returned
as numpy. Measured on 40 transfers of pyramid-316 x 4 that a straight line
could not make: half the validity checks of `simplifySolution` (3.0 s against
6.1 s) and paths 10 % shorter in joint space (169 against 189 rad summed).

Seeds are integers >= 0 (a negative one is `InvalidInputError`). OMPL
refuses 0, so each seed is mapped deterministically to ``seed % OMPL_SEEDS
+ 1``: any size is taken, since navigation plans step k with ``seed + k``
from seeds up to 2**63 - 1; seeds OMPL_SEEDS apart give the same paths.
"""

from __future__ import annotations

import logging
import math
import operator
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ..errors import InvalidInputError, NoPathError, UnknownNameError
from ..solvers import SolverInfo

log = logging.getLogger(__name__)

PLANNERS = ("RRTConnect", "RRT", "RRTstar", "InformedRRTstar", "BITstar", "KPIECE1", "BKPIECE1",
            "LBKPIECE1", "PRM")
"""OMPL geometric planners this module offers (all bound by the OMPL 2.0 wheel)."""
_OPTIMIZING = {"RRTstar", "InformedRRTstar", "BITstar"}
_THREADED = {"PRM"}
"""Planners that test termination from a second thread. The solve holds the GIL, so that thread
cannot run a Python condition: these stop on the time backstop alone (not reproducible)."""
OMPL_SEEDS = 2**31 - 2
"""How many distinct OMPL seeds a seed is mapped onto (1 .. OMPL_SEEDS)."""


@dataclass(frozen=True)
class MotionConfig:
    """Planner name, search budget, motion-check resolution (rad), and simplification on/off.

    A search stops after ``max_checks`` validity checks: the budget that makes results
    reproducible (PRM excepted, see `_THREADED`); ``time_limit_s`` is a backstop for slow
    validity tests. The default budget is sized for RRTConnect; single-tree planners need more.
    Measured on the 179 searches of pyramid-316 x 4 with OMPL timing: those that succeed take
    738 checks at the median, 3,119 at p90 and 37,456 at most; the 10 that found nothing had
    each spent 2 s (the old wall-clock limit) and 28,000 to 42,000 checks, a quarter of the
    build's wall time.

    ``search_resolution`` (rad): the coarser check OMPL searches with when navigating; the path
    found is then checked every ``resolution`` and planned again at ``resolution`` if that finds
    a collision (`Navigator.step_motion`). Measured on 40 transfers of pyramid-316 x 4 a
    straight line could not make: 5.8 s against 23.2 s at 0.01 rad, paths as long."""

    planner: str = "RRTConnect"
    max_checks: int = 20_000
    time_limit_s: float = 20.0
    resolution: float = 0.01
    simplify: bool = True
    search_resolution: float = 0.05
    range: float | None = 0.5
    """Longest tree extension (rad) of the planners that take one (RRT, KPIECE families); None:
    OMPL's default, a fifth of the joint box's diagonal (2.8 rad here). Measured on 40 pyramid
    transfers with RRTConnect: 0.5 rad makes half the validity checks of the default, paths as short."""

    def __post_init__(self) -> None:
        if self.planner not in PLANNERS:
            raise UnknownNameError(f"unknown planner {self.planner!r}; choose one of {', '.join(PLANNERS)}")
        if not (isinstance(self.max_checks, int) and self.max_checks > 0):
            raise InvalidInputError(f"max_checks must be positive (a number of checks), got {self.max_checks!r}")
        if not (self.time_limit_s > 0 and self.resolution > 0 and self.search_resolution > 0
                and (self.range is None or self.range > 0)):
            raise InvalidInputError("time_limit_s, resolution, search_resolution and range must be positive")


@dataclass(frozen=True)
class JointPath:
    """Waypoints (M x n, rad) from start to goal, and the planner run that made them
    (``solver.iterations`` counts validity checks, ``solver.objective`` is the path length)."""

    waypoints: np.ndarray
    solver: SolverInfo

    @property
    def length(self) -> float:
        """Euclidean length in joint space (rad)."""
        return float(np.linalg.norm(np.diff(self.waypoints, axis=0), axis=1).sum())

    def dense(self, step: float) -> np.ndarray:
        """The path resampled so consecutive points are at most ``step`` rad apart."""
        return densify(self.waypoints, step)


def densify(waypoints: np.ndarray, step: float) -> np.ndarray:
    """The polyline ``waypoints`` (M x n) with every segment split into pieces of at most ``step``."""
    pts = [waypoints[:1]]
    for a, b in zip(waypoints[:-1], waypoints[1:]):
        k = max(1, math.ceil(np.linalg.norm(b - a) / step))
        pts.append(a + (b - a) * (np.arange(1, k + 1) / k)[:, None])
    return np.concatenate(pts)


def plan_joint_path(is_valid: Callable[[np.ndarray], bool], start, goal, limits, *,
                    config: MotionConfig = MotionConfig(), seed: int = 0) -> JointPath:
    """Plan a valid path from ``start`` to ``goal`` (rad) inside ``limits`` ((low, high) per joint).

    Raises `NoPathError` when the start or goal is invalid or no exact solution
    is found within ``config.max_checks`` validity checks (or the time backstop;
    an approximate one is never used),
    `InvalidInputError` for a seed that is not an integer >= 0.
    """
    from ompl import base as ob
    from ompl import geometric as og
    from ompl import util as ou

    ompl_seed = _ompl_seed(seed)
    lo, hi = np.asarray(limits, dtype=float).T
    q0, q1 = np.asarray(start, dtype=float), np.asarray(goal, dtype=float)
    n = len(lo)
    if q0.shape != (n,) or q1.shape != (n,):
        raise InvalidInputError(f"start and goal must have {n} joint values")
    for name, q in (("start", q0), ("goal", q1)):
        if np.any(q < lo) or np.any(q > hi):
            raise NoPathError(f"{name} configuration {np.round(q, 4).tolist()} is outside the joint limits")
        if not is_valid(q):
            raise NoPathError(f"{name} configuration {np.round(q, 4).tolist()} is in collision")

    _seed_ompl(ou, ompl_seed)
    space = ob.RealVectorStateSpace(n)
    bounds = ob.RealVectorBounds(n)
    for j in range(n):
        bounds.setLow(j, float(lo[j]))
        bounds.setHigh(j, float(hi[j]))
    space.setBounds(bounds)
    ss = og.SimpleSetup(space)
    si = ss.getSpaceInformation()
    calls = [0]

    def check(state) -> bool:
        calls[0] += 1
        return bool(is_valid(np.fromiter((state[i] for i in range(n)), float, n)))

    ss.setStateValidityChecker(check)
    si.setStateValidityCheckingResolution(config.resolution / float(np.linalg.norm(hi - lo)))
    a, b = si.allocState(), si.allocState()
    a[0:n] = q0.tolist()
    b[0:n] = q1.tolist()
    ss.setStartAndGoalStates(a, b)
    if config.planner in _OPTIMIZING:  # stop at the first solution instead of using the whole budget
        objective = ob.PathLengthOptimizationObjective(si)
        objective.setCostThreshold(ob.Cost(1e9))
        ss.setOptimizationObjective(objective)
    planner = getattr(og, config.planner)(si)
    if config.range is not None and hasattr(planner, "setRange"):
        planner.setRange(config.range)
    ss.setPlanner(planner)
    started = time.perf_counter()
    ptc = ob.timedPlannerTerminationCondition(config.time_limit_s)
    if config.planner not in _THREADED:
        spent = ob.PlannerTerminationCondition(lambda: calls[0] >= config.max_checks)
        ptc = ob.plannerOrTerminationCondition(spent, ptc)
    status = ss.solve(ptc)
    if status != ob.PlannerStatus.EXACT_SOLUTION:
        raise NoPathError(f"{config.planner} found no collision-free motion in {calls[0]:,} validity checks, "
                          f"{time.perf_counter() - started:.2f} s ({status})")
    path = ss.getSolutionPath()
    if config.simplify:
        simplifier = og.PathSimplifier(si)
        simplifier.reduceVertices(path)
        simplifier.ropeShortcutPath(path)
    waypoints = np.array([[s[i] for i in range(n)] for s in path.getStates()])
    wall = time.perf_counter() - started
    info = SolverInfo(f"ompl.{config.planner}", str(status), iterations=calls[0],
                      objective=float(path.length()), wall_s=wall)
    del path, ss
    return JointPath(waypoints, info)


def _ompl_seed(seed) -> int:
    """The OMPL seed (1 .. `OMPL_SEEDS`) for ``seed``, an integer >= 0; anything else is `InvalidInputError`."""
    try:
        value = operator.index(seed)
    except TypeError:
        raise InvalidInputError(f"seed {seed!r} is not an integer") from None
    if value < 0:
        raise InvalidInputError(f"seed {value} is negative: motion-planner seeds are integers >= 0")
    return value % OMPL_SEEDS + 1


def _seed_ompl(ou, seed: int) -> None:
    """Seed OMPL's RNG; planners made afterwards use it. Re-seeding logs an OMPL error, so hush it."""
    level = ou.getLogLevel()
    ou.setLogLevel(ou.LOG_NONE)
    ou.RNG.setSeed(seed)
    ou.setLogLevel(level if level.value >= ou.LOG_WARN.value else ou.LOG_WARN)  # OMPL's warnings, not its info chatter
