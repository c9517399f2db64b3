"""`Worksite`: the structure as it stands during a build, and the real-kinematics checks on it.

Both the planner (before anything runs) and the simulator (as it runs) ask
the same two questions of the blocks that are there at that moment, placed
or lying loose:

* `grip`: can a robot anchored on a stance dock its free foot where a block
  is gripped? For a placement that is the *attach* face with the block held
  (paper §III-C: the foot holds the face opposite the male face, so a block
  set against a side face is held by a side face); for a pick it is the top
  face of the block lying loose. IK and collision at the three checkpoints
  (`StepChecker`), as if the free foot swung in place.
* `walk`: Face* footsteps from one stance to another, with the block in the
  gripper if the robot carries one (a carrying walk ends with the empty foot
  on the goal, `FaceStar.path`).

Long walks are searched in legs: a route over the column tops (`Surface`)
gives waypoints a few columns apart, and
Face* joins them one by one, each leg starting in the state the last one
ended in (both feet docked). Between column tops a robot holding a block
takes only height changes it can carry a block over (`carry_climb`, found
once per geometry with Face* on a canonical step), so a carrying walk the
tops do not allow fails at once, naming the climb, instead of after an
exhaustive search. A walk to or from a face off the tops (a side, say) is
one search, up a wall too where the tops allow no route; if that search
gives up (a long walk), it goes in legs along the route where there is one.

Loose blocks are obstacles: they are in the collision world, the face they
lie on is covered, and their own faces are never stepped on.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Iterable
from contextlib import contextmanager
from functools import lru_cache

import numpy as np

from ..design.geometry import InchwormGeometry
from ..errors import NoPathError
from ..kinematics.docking import Carry, Foot
from ..lattice import DIRECTIONS, Cell, Direction, Face, Structure
from ..site import FloorExtent
from .facegraph import FaceGraph
from .facestar import FacePath
from .navigator import Navigation, Navigator
from .steps import StepQuery
from .surface import Surface

WALK_EXPANSIONS = 6_000
"""Face* expansions a walk may take before it is declared impossible (a few seconds at most)."""
LEG_EXPANSIONS = 1_500
"""Face* expansions of one leg of a long walk."""
LEG_COLUMNS = 3
"""Columns between the waypoints of a long walk."""
LAST_LEG_RETRIES = 2
"""Times the last leg of a long walk is searched again from an earlier leg's start before the walk
fails (each a search of up to `WALK_EXPANSIONS`: a walk the structure does not allow, to a roof
say, took 50 s with no limit)."""


class Worksite:
    """Placed and loose blocks on a floor, with grip and walk checks (module docstring)."""

    def __init__(self, floor: FloorExtent, geometry: InchwormGeometry | None = None, *, seed: int = 0,
                 max_expansions: int = WALK_EXPANSIONS):
        self.navigator = Navigator(FaceGraph(None, floor), geometry, seed=seed)
        self.geometry = self.navigator.geometry
        self.max_expansions = max_expansions
        self.floor = floor
        self.placed: set[Cell] = set()
        self.loose: dict[Cell, int] = {}
        self._loose_faces: set[Face] = set()
        self.heights = np.zeros(floor.shape, dtype=np.int64)   # top plane of each column (placed blocks)

    @property
    def graph(self) -> FaceGraph:
        return self.navigator.facestar.graph

    # ---- the blocks ------------------------------------------------------------------------
    def add(self, cell: Cell, *, loose: bool = False, block: int = -1) -> None:
        """A block set into ``cell``: placed for good, or left ``loose`` (fed or handed off)."""
        self.navigator.update(self.graph.with_block(cell))
        if loose:
            self.loose[cell] = block
            self._loose_faces.update(Face(cell, d) for d in DIRECTIONS)
        else:
            self._place(cell)

    def _place(self, cell: Cell) -> None:
        self.placed.add(cell)
        i, j = cell[0] - self.floor.x0, cell[1] - self.floor.y0
        if 0 <= i < self.floor.shape[0] and 0 <= j < self.floor.shape[1]:
            self.heights[i, j] = max(self.heights[i, j], cell[2] + 1)

    def take(self, cell: Cell) -> None:
        """The loose block at ``cell`` is picked up."""
        del self.loose[cell]
        self._loose_faces.difference_update(Face(cell, d) for d in DIRECTIONS)
        self.navigator.update(self.graph.without_block(cell))

    def remove(self, cell: Cell) -> None:
        """The placed block at ``cell`` is taken out (a failed block being replaced)."""
        self.placed.remove(cell)
        self.navigator.update(self.graph.without_block(cell))
        i, j = cell[0] - self.floor.x0, cell[1] - self.floor.y0
        if 0 <= i < self.floor.shape[0] and 0 <= j < self.floor.shape[1]:
            self.heights[i, j] = max((c[2] + 1 for c in self.placed if c[:2] == cell[:2]), default=0)

    def top_of(self, column) -> Face:
        """The top face of a floor column: of its highest placed block, or of the floor."""
        x, y = column
        return Face((x, y, int(self.heights[x - self.floor.x0, y - self.floor.y0]) - 1), Direction.PZ)

    def standable(self, face: Face) -> bool:
        """A face a foot may dock on now: exposed, and not a loose block's."""
        return face in self.graph and face not in self._loose_faces

    # ---- checks ----------------------------------------------------------------------------
    def grip(self, stance: Face, target: Face, *, holding: bool, foot: Foot = Foot.ONE) -> str | None:
        """None if a robot anchored on ``stance`` (by ``foot``) can dock its free foot for a grip
        on ``target``, else the reason. ``holding``: the foot holds a block whose male face docks on
        ``target`` (a placement); otherwise the bare foot docks on ``target`` (a pick)."""
        query = StepQuery(stance, foot, None, target, Carry.TIP if holding else Carry.NONE)
        verdict = self.navigator.checker.check(query, None)
        return verdict if isinstance(verdict, str) else None

    def removal(self, stance: Face, cell: Cell, attach: Face, *, foot: Foot = Foot.ONE) -> str | None:
        """None if a robot anchored on ``stance`` can take the placed block at ``cell`` out, else the
        reason: the reverse of setting it against ``attach``, so `grip` with the block held and
        its cell empty."""
        with self.without(cell):
            return self.grip(stance, attach, holding=True, foot=foot)

    @contextmanager
    def without(self, cell: Cell):
        """Within: the placed block at ``cell`` taken out (to check what its removal needs). The
        graph before is restored after, object and all, so what was built for it is reused."""
        graph = self.graph
        self.remove(cell)
        try:
            yield
        finally:
            self._place(cell)
            self.navigator.update(graph)

    def walk(self, start: Face, goal: Face, *, carry_foot: Foot | None = None, start_foot: Foot = Foot.ONE,
             start_source: Face | None = None, occupied: Iterable[Face] = (), motions: bool = False
             ) -> Navigation:
        """Face* (and, with ``motions``, OMPL) from ``start`` to ``goal``; raises `NoPathError`.

        ``start_foot`` is docked on ``start``; the other foot is free or docked on ``start_source``.
        ``carry_foot`` holds a block (the walk then ends with the other foot on ``goal``). Short
        walks are one search; long ones go in legs along a column route (module docstring)."""
        if not self.standable(goal):
            raise NoPathError(f"stance {goal} cannot be stood on now")
        t0 = time.perf_counter()
        blocked = frozenset(occupied) | self._loose_faces
        points = self._waypoints(start, goal, carry_foot is not None, blocked)
        legs = dict(carry_foot=carry_foot, start_foot=start_foot, start_source=start_source, blocked=blocked,
                    motions=motions)
        if len(points) > 1 and not _on_tops(start, goal):
            try:            # off the tops one search first: it finds the shortest walk, up a wall too
                return _joined(start, goal, self._legs(start, [goal], **legs), time.perf_counter() - t0)
            except NoPathError:
                pass        # too far for one search: along the route
        return _joined(start, goal, self._legs(start, points, **legs), time.perf_counter() - t0)

    def _legs(self, start: Face, points: list[Face], *, carry_foot: Foot | None, start_foot: Foot,
              start_source: Face | None, blocked: frozenset[Face], motions: bool) -> list[Navigation]:
        """Face* from ``start`` through ``points`` in turn (`walk`); raises `NoPathError`."""
        legs: list[Navigation] = []
        states = [(start, start_foot, start_source)]        # where each leg starts
        i = backs = 0
        while i < len(points):
            here, foot, source = states[-1]
            last = i == len(points) - 1
            try:
                leg = self.navigator.navigate(here, points[i], start_foot=foot, start_source=source,
                                              carrying_foot=carry_foot, occupied=blocked, motions=motions,
                                              max_expansions=self.max_expansions if last else LEG_EXPANSIONS)
            except NoPathError:
                if not last:
                    i += 1          # skip a waypoint that does not work: the next leg is longer
                    continue
                if not legs or backs >= LAST_LEG_RETRIES:
                    raise
                legs.pop()          # a leg may end where the next cannot lift off: go from its start
                states.pop()
                backs += 1
                continue
            legs.append(leg)
            steps = leg.path.steps
            states.append((points[i], steps[-1].moving_foot, steps[-1].anchor) if steps else states[-1])
            i += 1
        return legs

    def _waypoints(self, start: Face, goal: Face, carrying: bool, blocked: frozenset[Face]) -> list[Face]:
        """Top faces every `LEG_COLUMNS` columns along the column route from ``start``'s column to
        ``goal``'s, then ``goal`` (just ``goal`` for a short walk). Between column tops a robot
        carrying a block takes no climb it cannot carry one over, so no route there is no walk;
        a face off the tops may still be reached up a wall: then just ``goal``."""
        fl = self.floor
        cols = [(f.cell[0], f.cell[1]) for f in (start, goal)]
        tops = _on_tops(start, goal)
        if any(c not in fl for c in cols):
            return [goal]
        if abs(cols[0][0] - cols[1][0]) + abs(cols[0][1] - cols[1][1]) <= 2 * LEG_COLUMNS \
                and not (carrying and tops):
            return [goal]
        h = self.heights
        climb = carry_climb(self.geometry) if carrying else None
        route = Surface(fl, h, climb=climb, blocked=self._blocked_columns(blocked, cols)).route(cols[0], cols[1])
        if route is None and not tops:
            return [goal]
        if route is None and carrying:
            raise NoPathError(f"no carrying route from {start} to {goal}: every way climbs or drops more than "
                              f"the {climb} blocks a robot can carry a block over")
        if route is None:
            raise NoPathError(f"no route over the column tops from {start} to {goal}: loose blocks or other "
                              f"robots cover every way")
        points = []
        for col in route[LEG_COLUMNS:-1:LEG_COLUMNS]:
            face = self.top_of(col)
            if face not in blocked and self.standable(face):
                points.append(face)
        return points + [goal]

    def _blocked_columns(self, blocked: frozenset[Face], keep) -> np.ndarray:
        """Columns whose top face nobody may dock on now (loose blocks, other robots), as a mask."""
        fl = self.floor
        mask = np.zeros(fl.shape, dtype=bool)
        for face in blocked:
            col = (face.cell[0], face.cell[1])
            if face.direction is Direction.PZ and col in fl and col not in keep:
                mask[col[0] - fl.x0, col[1] - fl.y0] = True
        for cell in self.loose:
            col = (cell[0], cell[1])
            if col in fl and col not in keep:
                mask[col[0] - fl.x0, col[1] - fl.y0] = True
        return mask


def _on_tops(start: Face, goal: Face) -> bool:
    """Both faces are +z (column tops, or tops under an overhang)."""
    return start.direction is Direction.PZ and goal.direction is Direction.PZ


def _joined(start: Face, goal: Face, legs: list[Navigation], wall_s: float) -> Navigation:
    """One `Navigation` of consecutive legs."""
    if len(legs) == 1:
        return dataclasses.replace(legs[0], wall_s=wall_s)
    steps = tuple(s for leg in legs for s in leg.path.steps)
    paths = [leg.path for leg in legs]
    path = FacePath(start, goal, steps, sum(p.cost for p in paths), sum(p.expansions for p in paths),
                    sum(p.checks for p in paths), sum(p.cache_hits for p in paths), wall_s)
    first = legs[0]
    return Navigation(path, tuple(m for leg in legs for m in leg.motions), first.engage_s, first.disengage_s,
                      sum(leg.ompl_calls for leg in legs), sum(leg.motion_cache_hits for leg in legs), wall_s,
                      sum(leg.replans for leg in legs))


@lru_cache(maxsize=16)
def carry_climb(geometry: InchwormGeometry | None = None, most: int = 6) -> int:
    """The largest height change (blocks) a robot holding a block walks up *and* down between
    column tops: Face* on a canonical step, a 3 x 3 platform ``k`` blocks high beside the floor."""
    best = 0
    floor = FloorExtent(-3, -2, 4, 4)
    for k in range(1, most + 1):
        platform = Structure.from_cells([(x, y, z) for x in range(1, 4) for y in range(0, 3) for z in range(k)])
        star = Navigator(FaceGraph(platform, floor), geometry).facestar
        low, high = Face((-1, 1, -1), Direction.PZ), Face((2, 1, k - 1), Direction.PZ)
        try:
            star.path(low, high, carrying_foot=Foot.TWO, max_expansions=LEG_EXPANSIONS)
            star.path(high, low, carrying_foot=Foot.TWO, max_expansions=LEG_EXPANSIONS)
        except NoPathError:
            break
        best = k
    return best


def top_face(cell: Cell) -> Face:
    """The +z face of ``cell``."""
    return Face(cell, Direction.PZ)
