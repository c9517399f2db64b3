"""Checking one inchworm step at the paper's three checkpoints, cached by local geometry (paper §IV-B).

A step: one foot anchored on ``anchor``, the other foot lifts off
``source`` (or starts free), swings, and docks on ``target``. The checks
(paper §IV-B): IK + collision with the foot *disengaged* (``standoff`` above
``source``), *above the goal* (``standoff`` above ``target``) and
*engaged* on ``target``. The engaged and above-goal poses use the same IK
branch (the foot approaches along the normal); the disengaged pose is the
branch nearest the pose the robot is in.

Every docked foot uses dowel yaw 0: the wrists J1 and J5 turn a full
circle, so the yaw changes only those angles, never reach.

Cache: IK is computed in the anchor's canonical frame (anchored face +z at
the origin), so results depend only on the relative faces and are stored
once. A step's verdict also depends on the blocks its checkpoint poses come
near; it is stored with that region (cells, in the canonical frame) and the
occupancy found there, and reused wherever the same relative step meets the
same occupancy.
"""

from __future__ import annotations

import math
from collections import OrderedDict
from dataclasses import dataclass

import numpy as np

from ..design.geometry import InchwormGeometry
from ..kinematics import CollisionChecker, CollisionWorld, Dock, Stance, forward_kinematics, solve_ik_docks
from ..kinematics.collision import DEFAULT_MARGIN
from ..kinematics.docking import Carry, Foot
from ..kinematics.ik import IKResult
from ..kinematics.reachability import CANONICAL_ANCHOR, RelativeFace, to_relative_dock
from ..lattice import Direction, Face
from .facegraph import FaceGraph

Q = tuple[float, float, float, float, float]
REGION_PAD = 8
"""Cells: a step's region within this many cells of its anchor is read from the graph's padded
occupancy array (the paper robot's regions reach 5 cells); a farther one cell by cell."""


SHARED_VERDICTS = 200_000
"""Relative steps whose verdicts the shared cache keeps (`clear_step_caches`), at most."""
_SHARED: dict = {}


def _shared_caches(geometry: InchwormGeometry, standoff: float, margin: float) -> dict:
    """The IK, region and verdict caches of every `StepChecker` of one geometry, standoff and margin
    in this process. Each entry is a function of its key alone (a verdict of its relative step and
    the occupancy of its region), so sharing changes no result: the steps a planner checked are
    not checked again when its plan is simulated, nor by the next run."""
    return _SHARED.setdefault((geometry, standoff, margin), {
        "ik": {}, "relative": {}, "regions": {}, "rotated": {}, "verdicts": {}})


def clear_step_caches() -> None:
    """Forget every shared step check (for cold-cache measurements)."""
    _SHARED.clear()


@dataclass(frozen=True)
class StepQuery:
    """A step to check: ``base_foot`` anchored on ``anchor``, the other foot from ``source`` to ``target``."""

    anchor: Face
    base_foot: Foot
    source: Face | None
    target: Face
    carrying: Carry


@dataclass(frozen=True)
class StepPlan:
    """A checked step and its three checkpoint configurations (J1..J5, rad)."""

    anchor: Face
    base_foot: Foot
    source: Face | None
    target: Face
    carrying: Carry
    q_disengaged: Q | None
    q_above: Q
    q_engaged: Q

    @property
    def moving_foot(self) -> Foot:
        return self.base_foot.other


class StepChecker:
    """Three-checkpoint validation of steps on one `FaceGraph`, with the caches described above."""

    def __init__(self, graph: FaceGraph, geometry: InchwormGeometry, *, standoff: float | None = None,
                 margin: float | None = None, max_checkers: int = 2048):
        self.graph, self.geometry = graph, geometry
        self.standoff = 0.25 * geometry.block_side if standoff is None else float(standoff)
        self.margin = DEFAULT_MARGIN if margin is None else float(margin)
        self.world = CollisionWorld(graph.structure or (), geometry.block_side, floor=True)
        self._checkers: OrderedDict = OrderedDict()
        self._max_checkers = max_checkers
        shared = _shared_caches(geometry, self.standoff, self.margin)
        self._ik: dict = shared["ik"]
        self._relative: dict = shared["relative"]  # (anchor direction, offset, face direction) -> relative dock
        self._regions: dict = shared["regions"]    # (foot, carry, rel_s, rel_t) -> region offsets
        self._rotated: dict = shared["rotated"]    # (foot, carry, rel_s, rel_t, anchor direction) -> turned region
        self._verdicts: dict = shared["verdicts"]  # key -> {occupancy of its region (bytes): verdict}
        self._forbidden: dict = {}    # key -> [(region offsets, occupancy, reason)] found by motion planning
        self.checks = 0
        self.cache_hits = 0

    def update(self, graph: FaceGraph) -> None:
        """Switch to ``graph`` (blocks added or removed). The collision world changes in place, so
        the stance checkers built on it stay. The IK and verdict caches stay valid: a verdict is
        reused only where the occupancy of its region still matches."""
        self.graph = graph
        self.world.sync(graph.structure or ())

    def check(self, step: StepQuery, q_current: np.ndarray | None) -> StepPlan | str:
        """The checked `StepPlan`, or a short reason why the step fails."""
        self.checks += 1
        key = self._key(step, q_current)
        (_, _, rel_s, rel_t, _) = key
        origin = step.anchor.cell
        for offsets, occupancy, reason in self._forbidden.get(key, ()):
            if np.array_equal(self.graph.occupied(origin + offsets @ _rotation(step.anchor).T), occupancy):
                return reason
        entry = self._verdicts.get(key)
        if entry is not None:  # one region per relative step (it follows from the IK poses alone)
            verdict = entry.get(self._occupancy(key, step.anchor))
            if verdict is not None:
                self.cache_hits += 1
                return self._realize(step, verdict)
        verdict = self._decide(step, Dock(step.anchor, 0), rel_s, rel_t, q_current)
        if len(self._verdicts) >= SHARED_VERDICTS:
            self._verdicts.clear()
        self._verdicts.setdefault(key, {})[self._occupancy(key, step.anchor)] = verdict
        return self._realize(step, verdict)

    def _occupancy(self, key, anchor: Face) -> bytes:
        """The occupancy of a relative step's region around ``anchor``, as a cache key."""
        step = key[:4]  # the region does not depend on the pose the step starts from
        turned = self._rotated.get((step, anchor.direction))
        if turned is None:
            turned = self._region(*step) @ _rotation(anchor).T
            self._rotated[step, anchor.direction] = turned
        if len(turned) and np.abs(turned).max() <= REGION_PAD:
            return self.graph.occupancy(REGION_PAD).around(anchor.cell, turned).tobytes()
        return self.graph.occupied(turned + anchor.cell).tobytes()

    def forbid(self, step: StepQuery | StepPlan, q_current: np.ndarray | None, reason: str) -> None:
        """Record that ``step`` fails for a reason found later (no collision-free motion): Face* will
        reject it wherever the same relative step meets the same blocks within the robot's reach."""
        key = self._key(step, q_current)
        n = int(math.ceil(self._reach() / self.geometry.block_side)) + 1
        axis = np.arange(-n, n + 1)
        offsets = np.stack(np.meshgrid(axis, axis, axis, indexing="ij"), axis=-1).reshape(-1, 3)
        occupancy = self.graph.occupied(step.anchor.cell + offsets @ _rotation(step.anchor).T)
        self._forbidden.setdefault(key, []).append((offsets, occupancy, reason))

    def _key(self, step, q_current):
        """The cache key of a step: its faces relative to the anchor (canonical frame) and the pose
        it starts from."""
        rel_t = self._relative_dock(step.anchor, step.target)
        rel_s = self._relative_dock(step.anchor, step.source) if step.source is not None else None
        q_key = None if q_current is None else tuple(np.round(np.asarray(q_current), 6))
        return (step.base_foot, step.carrying, rel_s, rel_t, q_key)

    def _relative_dock(self, anchor: Face, face: Face) -> tuple[RelativeFace, int]:
        """`to_relative_dock` of ``face`` (yaw 0) from ``anchor`` (yaw 0): it depends only on the
        offset between their cells and the two directions, so it is computed once per such triple."""
        (ax, ay, az), (fx, fy, fz) = anchor.cell, face.cell
        k = (anchor.direction, fx - ax, fy - ay, fz - az, face.direction)
        rel = self._relative.get(k)
        if rel is None:
            rel = to_relative_dock(Dock(Face(k[1:4], face.direction), 0), Dock(Face((0, 0, 0), anchor.direction), 0))
            self._relative[k] = rel
        return rel

    def _reach(self) -> float:
        g = self.geometry
        return g.a + g.b + g.c + g.d + abs(g.foot_offset) * 2 + g.foot_radius + 2 * g.block_side

    # ---- the three checkpoints ------------------------------------------------------------
    def _decide(self, step: StepQuery, anchor: Dock, rel_s, rel_t, q_current):
        foot, carry = step.base_foot, step.carrying
        above = self._solve(foot, carry, rel_t, self.standoff)
        engaged = self._solve(foot, carry, rel_t, 0.0)
        leaving = self._solve(foot, carry, rel_s, self.standoff) if rel_s is not None else None
        checker = self._checker(step.anchor, anchor, foot, carry)
        if not checker.stance_free:
            return "anchored foot collides"
        reference = np.zeros(5) if q_current is None else np.asarray(q_current, dtype=float)
        q_dis = None
        if leaving is not None:
            if not leaving.reachable:
                return f"disengaged pose {leaving.reason.value}"
            q_dis = leaving.nearest(reference).array
            if not checker.is_free(q_dis):
                return "collision when disengaged"
            reference = q_dis
        if not above.reachable or not engaged.reachable:
            why = (above.reason or engaged.reason).value
            return f"goal {why}"
        best, best_d, failure = None, math.inf, "collision above the goal"
        for sol in above.solutions:
            same = [e for e in engaged.solutions if (e.elbow, e.heading) == (sol.elbow, sol.heading)]
            if not same or not checker.is_free(sol.array):
                continue
            eng = min(same, key=lambda e: float(np.abs(e.array - sol.array).sum()))
            if not checker.is_free(eng.array):
                failure = "collision engaged on the goal"
                continue
            d = float(np.abs(sol.array - reference).sum())
            if d < best_d:
                best, best_d = (sol.q, eng.q), d
        if best is None:
            return failure
        return (None if q_dis is None else tuple(float(v) for v in q_dis), best[0], best[1])

    def _solve(self, foot: Foot, carry: Carry, rel: tuple[RelativeFace, int], standoff: float) -> IKResult:
        key = (foot, carry, rel, standoff)
        if key not in self._ik:
            face, yaw = rel
            target = Dock(face.face, yaw)
            self._ik[key] = solve_ik_docks(self.geometry, CANONICAL_ANCHOR, [target], base_foot=foot,
                                           carrying=carry, standoff=standoff)[0]
        return self._ik[key]

    def _region(self, foot: Foot, carry: Carry, rel_s, rel_t) -> np.ndarray:
        """The region of a relative step: the cells its three checkpoints' IK poses can touch."""
        key = (foot, carry, rel_s, rel_t)
        offsets = self._regions.get(key)
        if offsets is None:
            solved = [self._solve(foot, carry, rel_t, self.standoff), self._solve(foot, carry, rel_t, 0.0)]
            if rel_s is not None:
                solved.append(self._solve(foot, carry, rel_s, self.standoff))
            offsets = self.region(np.concatenate([r.configurations for r in solved]), foot, carry)
            self._regions[key] = offsets
        return offsets

    def region(self, configs: np.ndarray, foot: Foot, carry: Carry) -> np.ndarray:
        """Canonical cells (K, 3) that the robot's parts can touch in any of ``configs``."""
        L = self.geometry.block_side
        grow = max(self.geometry.foot_radius, self.geometry.link_radius) + self.margin
        grow += 1.4 * L if carry is not Carry.NONE else 0.0  # a held block reaches L/2 + L*sqrt(3)/2 out
        if len(configs) == 0:
            lo = hi = np.array([0.5, 0.5, 1.0]) * L
        else:
            base = Stance(CANONICAL_ANCHOR, foot, carry).base_sole(L)
            pts = forward_kinematics(self.geometry, configs, base_pose=base, base_foot=foot).frames[..., :3, 3]
            pts = pts.reshape(-1, 3)
            lo, hi = pts.min(axis=0), pts.max(axis=0)
        a, b = np.floor((lo - grow) / L).astype(int), np.floor((hi + grow) / L).astype(int)
        axes = [np.arange(a[k], b[k] + 1) for k in range(3)]
        return np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)

    def _checker(self, face: Face, anchor: Dock, foot: Foot, carry: Carry) -> CollisionChecker:
        key = (face, foot, carry)
        checker = self._checkers.get(key)
        if checker is None:
            checker = CollisionChecker(self.geometry, self.world, Stance(anchor, foot, carry), margin=self.margin)
            self._checkers[key] = checker
            if len(self._checkers) > self._max_checkers:
                self._checkers.popitem(last=False)
        else:
            self._checkers.move_to_end(key)
        return checker

    def stance_checker(self, step: StepPlan | StepQuery) -> CollisionChecker:
        """The collision checker of a step's anchored stance (for motion planning)."""
        return self._checker(step.anchor, Dock(step.anchor, 0), step.base_foot, step.carrying)

    @staticmethod
    def _realize(step: StepQuery, verdict) -> StepPlan | str:
        if isinstance(verdict, str):
            return verdict
        q_dis, q_above, q_eng = verdict
        return StepPlan(step.anchor, step.base_foot, step.source, step.target, step.carrying, q_dis, q_above, q_eng)


_ROTATIONS = {d: Dock(Face((0, 0, 0), d), 0).rotation() for d in Direction}


def _rotation(anchor: Face) -> np.ndarray:
    """The rotation of a yaw-0 dock on ``anchor`` (canonical frame -> world)."""
    return _ROTATIONS[anchor.direction]
