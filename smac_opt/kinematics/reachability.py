"""One-step reachability map: the lattice faces a free foot can dock on from an anchored foot.

Feeds Face* (paper §IV-B, Alg. 1 "isReachable"). The map is
computed once per geometry in a canonical frame and cached:

* the anchored foot docks on `CANONICAL_ANCHOR`, the +z face of cell
  (0, 0, 0), with yaw 0 (its sole frame is the world frame moved to the face
  centre (0.5, 0.5, 1) L);
* a target is a `RelativeFace`: the target face's cell offset from the
  anchor's cell and its direction, in that frame, plus a relative yaw;
* `to_absolute` / `to_relative` turn relative faces into real `Face` and
  `Dock` objects for any anchor (one of the 24 lattice rotations, fixed by
  the anchor's face direction and yaw).

A target is *reachable* when the analytic IK finds a branch within the joint
limits. The map does not know the structure, so it ignores collisions with
it (that is navigation's job with `CollisionChecker`); it only drops
targets that contradict the premise (a foot inside the anchor block, a
target face glued to the anchor block, the anchor face itself). Each step
also records ``clear_yaws``: the yaws with a branch free of self-collision
and of the two blocks that must exist (the anchor's and the target's), in
the engaged pose. That is a necessary condition, independent of the rest of
the structure, and a cheap prefilter for navigation.
"""

from __future__ import annotations

import enum
import logging
import math
import time
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from ..design.geometry import InchwormGeometry
from ..lattice import DIRECTIONS, Cell, Direction, Face
from .collision import DEFAULT_MARGIN, CollisionChecker, CollisionWorld, Stance
from .docking import Carry, Dock, Foot, direction_of, sole_frame, sole_frames
from .ik import solve_ik_many
from .model import Chain, as_foot

log = logging.getLogger(__name__)

CANONICAL_ANCHOR = Dock(Face((0, 0, 0), Direction.PZ), 0)
"""The anchored dock of the canonical frame."""


class StepKind(enum.Enum):
    """The kind of move a relative target makes, from its normal and position only (paper Fig. 3).

    Seen from the anchored face, whatever its orientation: climbing a wall is
    PLANAR in the wall's frame, walking on a ceiling is PLANAR upside down.
    "Toward" means the target's normal points back at the anchor's side.
    """

    PLANAR = "planar"          # same normal, same level
    STEP_UP = "step_up"        # same normal, higher level
    STEP_DOWN = "step_down"    # same normal, lower level
    CONCAVE = "concave"        # perpendicular face turned toward the anchor (a wall rising ahead)
    CONVEX = "convex"          # perpendicular face turned away (over an edge)
    CEILING = "ceiling"        # opposite normal, above: the face looks down at the anchor (upside-down)
    UNDERSIDE = "underside"    # opposite normal, not above: wrapping under a ledge


@dataclass(frozen=True, order=True)
class RelativeFace:
    """A face in the canonical frame: cell ``offset`` from the anchor's cell, and ``direction``."""

    offset: Cell
    direction: Direction

    @property
    def face(self) -> Face:
        """The face itself in canonical coordinates (anchor cell at the origin)."""
        return Face(tuple(int(v) for v in self.offset), self.direction)

    @property
    def kind(self) -> StepKind:
        n = np.asarray(self.direction.vector)
        d = _half_centre(self.face) - _half_centre(CANONICAL_ANCHOR.face)
        if self.direction is Direction.PZ:
            return StepKind.PLANAR if d[2] == 0 else StepKind.STEP_UP if d[2] > 0 else StepKind.STEP_DOWN
        if self.direction is Direction.NZ:
            return StepKind.CEILING if d[2] > 0 else StepKind.UNDERSIDE
        return StepKind.CONCAVE if n @ d < 0 else StepKind.CONVEX

    def __str__(self) -> str:
        x, y, z = self.offset
        return f"{x:+d},{y:+d},{z:+d},{self.direction.label}"


@dataclass(frozen=True)
class ReachableStep:
    """A reachable target, the relative yaws (0..3) that reach it, and the yaws clear in the engaged pose."""

    target: RelativeFace
    yaws: tuple[int, ...]
    clear_yaws: tuple[int, ...]

    @property
    def kind(self) -> StepKind:
        return self.target.kind

    @property
    def clear(self) -> bool:
        return bool(self.clear_yaws)


@dataclass(frozen=True)
class ReachabilityMap:
    """All one-step targets from the canonical anchor, for one geometry, carry state and base foot."""

    geometry: InchwormGeometry
    carrying: Carry
    base_foot: Foot
    margin: float
    steps: tuple[ReachableStep, ...]
    seconds: float

    def faces(self, clear: bool = False) -> tuple[RelativeFace, ...]:
        """Reachable relative faces, sorted; with ``clear`` only those with a clear engaged pose."""
        return tuple(s.target for s in self.steps if s.clear or not clear)

    def step(self, target: RelativeFace) -> ReachableStep | None:
        return self._index.get(target)

    def __contains__(self, target: object) -> bool:
        return target in self._index

    def __len__(self) -> int:
        return len(self.steps)

    def counts(self, clear: bool = False) -> dict[StepKind, int]:
        """Number of reachable faces of each `StepKind`."""
        out = {k: 0 for k in StepKind}
        for s in self.steps:
            if s.clear or not clear:
                out[s.kind] += 1
        return out

    def docks(self, anchor: Dock, clear: bool = False) -> tuple[Dock, ...]:
        """Every reachable target dock (face and yaw) from a real ``anchor``."""
        out = []
        for s in self.steps:
            for yaw in (s.clear_yaws if clear else s.yaws):
                out.append(to_absolute_dock(s.target, yaw, anchor))
        return tuple(out)

    @property
    def _index(self) -> dict[RelativeFace, ReachableStep]:
        idx = self.__dict__.get("_idx")
        if idx is None:
            idx = {s.target: s for s in self.steps}
            object.__setattr__(self, "_idx", idx)
        return idx


def reachable_faces(geometry: InchwormGeometry, carrying: Carry | bool | None = False, *,
                    clear: bool = False) -> tuple[RelativeFace, ...]:
    """The relative faces reachable in one step (see `reachability_map`), sorted."""
    return reachability_map(geometry, carrying).faces(clear)


def reachability_map(geometry: InchwormGeometry, carrying: Carry | bool | None = Carry.NONE, *,
                     base_foot: Foot | int = Foot.ONE, margin: float = DEFAULT_MARGIN) -> ReachabilityMap:
    """The cached `ReachabilityMap` for this geometry (computed on first use, a fraction of a second)."""
    return _cached_map(geometry, Carry.parse(carrying), as_foot(base_foot), float(margin))


@lru_cache(maxsize=64)
def _cached_map(geometry: InchwormGeometry, carry: Carry, base_foot: Foot, margin: float) -> ReachabilityMap:
    t0 = time.perf_counter()
    L = geometry.block_side
    candidates = _candidate_faces(geometry, carry, base_foot)
    base = sole_frame(CANONICAL_ANCHOR, L, carry is Carry.BASE)

    def solve(faces: list[RelativeFace], yaw: int):
        return solve_ik_many(geometry, base, sole_frames([f.face for f in faces], yaw, L, carry is Carry.TIP),
                             base_foot=base_foot)

    # the leg-plane test does not depend on the yaw: screen with yaw 0, then solve every yaw
    first = solve(candidates, 0)
    in_plane = [f for k, f in enumerate(candidates) if first.reason_code[k] != 1]
    batches = [solve(in_plane, yaw) for yaw in range(4)]
    reachable = [b.reachable for b in batches]
    world = CollisionWorld((), L, floor=False)  # the anchor's block and the target's, one pair at a time
    checker = CollisionChecker(geometry, world, Stance(CANONICAL_ANCHOR, base_foot, carry), margin=margin)
    steps = []
    for k, face in enumerate(in_plane):
        yaws = tuple(y for y in range(4) if reachable[y][k])
        if not yaws:
            continue
        world.sync({(0, 0, 0), tuple(face.offset)})
        clear = tuple(y for y in yaws
                      if any(checker.is_free(q) for q in batches[y].result(k).configurations))
        steps.append(ReachableStep(face, yaws, clear))
    steps.sort(key=lambda s: s.target)
    dt = time.perf_counter() - t0
    log.info("reachability map (carry=%s, base foot %d): %d candidates, %d reachable, %d clear, %.2f s",
             carry.value, base_foot, len(candidates), len(steps), sum(s.clear for s in steps), dt)
    return ReachabilityMap(geometry, carry, base_foot, margin, tuple(steps), dt)


def _straight_reach(geometry: InchwormGeometry, carry: Carry) -> float:
    """m: the robot's straight-line reach from the anchored sole, plus a block when carrying."""
    ch = Chain.of(geometry, Foot.ONE)
    reach = math.hypot(ch.a, ch.offset) + ch.b + ch.c + math.hypot(ch.d, ch.offset)
    return reach + (geometry.block_side if carry is not Carry.NONE else 0.0)


def max_step_offset(geometry: InchwormGeometry, carry: Carry = Carry.BASE) -> int:
    """The largest cell offset (on any axis) from the anchor's cell that a map for ``carry`` can
    hold: the straight-line reach in cells, plus one."""
    return int(math.ceil(_straight_reach(geometry, carry) / geometry.block_side)) + 1


def _candidate_faces(geometry: InchwormGeometry, carry: Carry, base_foot: Foot) -> list[RelativeFace]:
    """Faces within the robot's straight-line reach that do not contradict the anchored premise."""
    L = geometry.block_side
    reach = _straight_reach(geometry, carry)  # the same for either base foot
    n = max_step_offset(geometry, carry)
    rng = np.arange(-n, n + 1)
    cells = np.stack(np.meshgrid(rng, rng, rng, indexing="ij"), -1).reshape(-1, 3)
    anchor_half = _half_centre(CANONICAL_ANCHOR.face)
    limit = (2 * reach / L + 1e-9) ** 2
    out = []
    for d in DIRECTIONS:
        half = 2 * cells + 1 + np.asarray(d.vector)
        near = ((half - anchor_half) ** 2).sum(axis=1) <= limit
        for cell in cells[near]:
            face = RelativeFace((int(cell[0]), int(cell[1]), int(cell[2])), d)
            if _compatible(face, carry):
                out.append(face)
    return sorted(out)


def _compatible(target: RelativeFace, carry: Carry) -> bool:
    """False for targets that put a foot inside a block or a block inside a foot or a block."""
    t = target.offset
    if t == (0, 0, 0) and target.direction is Direction.PZ:
        return False                                    # the anchored face itself
    v = target.direction.vector
    ahead = (t[0] + v[0], t[1] + v[1], t[2] + v[2])    # the cell the target face looks into
    solid_a = {(0, 0, 0)} | ({(0, 0, 1)} if carry is Carry.BASE else set())
    foot_a = (0, 0, 2) if carry is Carry.BASE else (0, 0, 1)
    solid_t = {t} | ({ahead} if carry is Carry.TIP else set())
    foot_t = (ahead[0] + v[0], ahead[1] + v[1], ahead[2] + v[2]) if carry is Carry.TIP else ahead
    if foot_t in solid_a or foot_a in solid_t:
        return False
    if carry is Carry.TIP and (ahead in solid_a or ahead == foot_a):
        return False
    if carry is Carry.BASE and ((0, 0, 1) in solid_t or (0, 0, 1) == foot_t):
        return False
    return True


# ---- lattice rotations ---------------------------------------------------------------------------

def _half_centre(face: Face) -> np.ndarray:
    """Face centre in half block sides (integers): 2 * cell + 1 + normal."""
    return 2 * np.asarray(face.cell, dtype=np.int64) + 1 + np.asarray(face.direction.vector, dtype=np.int64)


def _face_at(half: np.ndarray, direction: Direction) -> Face:
    cell = (half - 1 - np.asarray(direction.vector)) // 2
    return Face((int(cell[0]), int(cell[1]), int(cell[2])), direction)


def to_absolute(target: RelativeFace, anchor: Dock) -> Face:
    """The real face that ``target`` names when the anchored foot docks on ``anchor``."""
    R = anchor.rotation()
    half = _half_centre(anchor.face) + R @ (_half_centre(target.face) - _half_centre(CANONICAL_ANCHOR.face))
    return _face_at(half, direction_of(R @ np.asarray(target.direction.vector)))


def to_absolute_dock(target: RelativeFace, yaw: int, anchor: Dock) -> Dock:
    """The real dock for relative target ``target`` with relative yaw ``yaw`` from ``anchor``."""
    R = anchor.rotation()
    x_axis = direction_of(R @ np.asarray(Dock(target.face, yaw).x_axis.vector))
    return Dock.with_x_axis(to_absolute(target, anchor), x_axis)


def to_relative(face: Face, anchor: Dock) -> RelativeFace:
    """Inverse of `to_absolute`: ``face`` seen from ``anchor`` in the canonical frame."""
    Rt = anchor.rotation().T
    half = _half_centre(CANONICAL_ANCHOR.face) + Rt @ (_half_centre(face) - _half_centre(anchor.face))
    f = _face_at(half, direction_of(Rt @ np.asarray(face.direction.vector)))
    return RelativeFace(f.cell, f.direction)


def to_relative_dock(dock: Dock, anchor: Dock) -> tuple[RelativeFace, int]:
    """Inverse of `to_absolute_dock`: the relative face and relative yaw of ``dock``."""
    rel = to_relative(dock.face, anchor)
    x_axis = direction_of(anchor.rotation().T @ np.asarray(dock.x_axis.vector))
    return rel, Dock.with_x_axis(rel.face, x_axis).yaw
