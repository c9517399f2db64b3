"""Placement inside a division: spiral order from the centre, support, and where the robot stands.

Paper §IV-A ("Block placement"): blocks go "in a spiral fashion, starting
from the center of the division and moving outwards", so that after the
first block the robot climbs onto it and pivots like a fixed-base arm; "if
the shape and size of divisions prevent the inchworm from reaching each
location, the robot will inch to place a block."

* `placement_order`: ring by ring (Chebyshev distance from the centre),
  counter-clockwise from +x within a ring, but only ever a cell that is
  supported when it is placed (on the floor or a block below, or beside a
  block already placed in its layer, for horizontal overhangs).
* `StanceChooser`: ranks the top faces a robot may anchor on to pick or place
  a block at a cell (the builder keeps the first one the real kinematics
  accept, `navigation.Worksite`). It prefers the current stance, then the division's own built
  blocks nearest its centre (the pivot), then floor or block tops that will
  not be built on in this layer, and only then faces over cells still to
  build (left again before anyone builds there). Faces of the target's
  column, feeds, loose blocks and other robots' faces are never used, so the
  robot's standing faces stay available. When no column top will do, the
  faces off the column tops (`StanceChooser.off_top`: sides, undersides, tops
  under an overhang) that the links could span are tried next: the last
  blocks of a roof are set from below it or from its side.
"""

from __future__ import annotations

import heapq
import math
from collections.abc import Collection, Iterable, Iterator, Sequence

import numpy as np

from ..lattice import DIRECTIONS, LATERAL, Cell, Direction, Face, offset
from .reach import PlacementReach
from ..site import Column
from .state import BuildState


def spiral_key(cell: Cell, centre: Cell) -> tuple[int, float, int, int]:
    """(ring, angle from +x in [0, 2 pi), x, y): the spiral's order around ``centre``."""
    dx, dy = cell[0] - centre[0], cell[1] - centre[1]
    return (max(abs(dx), abs(dy)), math.atan2(dy, dx) % (2 * math.pi), cell[0], cell[1])


_STEPS = tuple((d.vector[0], d.vector[1]) for d in LATERAL)


def beside(cell: Cell) -> list[Cell]:
    """The four neighbours of ``cell`` in its layer, in `LATERAL` order (+x, -x, +y, -y)."""
    x, y, z = cell
    return [(x + dx, y + dy, z) for dx, dy in _STEPS]


def _supported(cell: Cell, built: Collection[Cell], placed: Collection[Cell]) -> bool:
    if cell[2] == 0 or (cell[0], cell[1], cell[2] - 1) in built:
        return True
    return any(n in placed or n in built for n in beside(cell))


def placement_order(cells: Iterable[Cell], centre: Cell, built: Collection[Cell]) -> tuple[Cell, ...]:
    """The division's cells in spiral order, each supported by ``built`` blocks or earlier cells.

    Raises ValueError when some cell can never be supported from inside the division
    (use `is_buildable` first).
    """
    todo = set(cells)
    placed: set[Cell] = set()
    heap = [(spiral_key(c, centre), c) for c in todo if _supported(c, built, placed)]
    heapq.heapify(heap)
    queued = {c for _, c in heap}
    out: list[Cell] = []
    while heap:
        _, c = heapq.heappop(heap)
        out.append(c)
        placed.add(c)
        for n in beside(c):
            if n in todo and n not in queued:
                queued.add(n)
                heapq.heappush(heap, (spiral_key(n, centre), n))
    if len(out) != len(todo):
        raise ValueError(f"{len(todo) - len(out)} cell(s) of the division cannot be supported yet")
    return tuple(out)


def is_buildable(cells: Sequence[Cell], built: Collection[Cell]) -> bool:
    """True when every cell can be placed using only ``built`` blocks and the division's own cells."""
    if not cells:
        return True
    try:
        placement_order(cells, cells[0], built)
    except ValueError:
        return False
    return True


class StanceChooser:
    """Ranks the anchor faces for handling a block at a cell (see the module docstring).

    Every stance is the top (+z) face of a floor column, so candidates are columns. The ranking
    uses the lateral reach model (`PlacementReach`) only to order candidates; whether a robot can
    really grip from a stance, and walk there, is the caller's check with the real kinematics.
    """

    def __init__(self, state: BuildState, reach: PlacementReach):
        self.state = state
        self.reach = reach
        r = int(math.floor(reach.radius)) + 1
        window = [(dx * dx + dy * dy, dx, dy) for dx in range(-r, r + 1) for dy in range(-r, r + 1)
                  if (dx, dy) != (0, 0) and dx * dx + dy * dy <= (reach.radius + 1) ** 2]
        self._window = [(dx, dy, d2) for d2, dx, dy in sorted(window)]
        self._lo2 = reach.min_radius ** 2 - 1e-9
        self._hi2 = reach.radius ** 2 + 1e-9

    def _height_if_usable(self, robot: int, column: Column, target_column: Column,
                          avoid: Collection[Column]) -> int:
        """The column's top height if ``robot`` may stand on it, else -1."""
        st = self.state
        fl = st.floor
        x, y = column
        if not (fl.x0 <= x <= fl.x1 and fl.y0 <= y <= fl.y1) or column == target_column \
                or column in avoid or column in st.feeds:
            return -1
        h = int(st.heights[x - fl.x0, y - fl.y0])
        if (x, y, h) in st.loose:
            return -1
        owner = st.robot_in((x, y, h))
        if owner is not None and owner != robot:
            return -1
        return h

    def ranked(self, robot: int, target: Cell, *, home: Collection[Cell] = (), home_centre: Cell | None = None,
               remaining: Collection[Cell] = (), avoid: Collection[Column] = ()) -> list[Face]:
        """Stances around ``target`` for ``robot``, best first: the current stance when the reach
        model allows it, then columns the model puts in reach (by preference class, then distance),
        then the rest of the window one cell beyond the model's reach.

        ``home``: the robot's division's cells; ``remaining``: cells of the layer still to build
        (faces over them are used last); ``avoid``: columns not to stand on.
        """
        st = self.state
        tx, ty, tz = target
        plane = tz + 1
        tcol = (tx, ty)
        cur = st.stance[robot].cell
        ccol = (cur[0], cur[1])
        hc = home_centre or target
        keyed = []
        for dx, dy, d2 in [(ccol[0] - tx, ccol[1] - ty, None)] + self._window:
            col = (tx + dx, ty + dy)
            if d2 is None:
                d2 = dx * dx + dy * dy
                if d2 > (self.reach.radius + 1) ** 2:
                    continue
            elif col == ccol:
                continue
            h = self._height_if_usable(robot, col, tcol, avoid)
            if h < 0:
                continue
            dz = h - plane
            modelled = self._lo2 <= d2 + dz * dz <= self._hi2
            current = col == ccol and (col[0], col[1], h) not in remaining
            key = (not modelled, not current) + self._rank(col, h, ccol, home, hc, remaining) + (d2, col[0], col[1])
            keyed.append((key, Face((col[0], col[1], h - 1), Direction.PZ)))
        keyed.sort(key=lambda k: k[0])
        return [f for _, f in keyed]

    def _rank(self, col: Column, h: int, cur: Column, home: Collection[Cell], centre: Cell,
              remaining: Collection[Cell], park: bool = False) -> tuple[int, int]:
        """Preference class of a usable column top (lower is better) and a tie-break distance."""
        x, y = col
        over_remaining = (x, y, h) in remaining
        if park:
            return (3, 0) if over_remaining else ((0 if self.state.is_final(col) else 2), 0)
        if (x, y, h - 1) in home and (x, y, h - 1) in self.state.built:
            return (1, (x - centre[0]) ** 2 + (y - centre[1]) ** 2)
        if not over_remaining:
            return (2, 0)
        return (3 if col == cur else 4, 0)

    def off_top(self, robot: int, grip: Face, *, holding: bool, remaining: Collection[Cell] = ()) -> list[Face]:
        """Stances that are not column tops from which ``robot`` may grip ``grip``
        (`PlacementReach.may_dock`), nearest first, faces in front of cells still to build last.
        ``holding``: a placement against ``grip``, the foot holding the block by its face opposite;
        otherwise a pick of the block whose top is ``grip``. A face qualifies when its block is
        built (or the floor, under an overhang), the cells in front are free and not the target's
        (the top of the column under a block over open space qualifies), the foot's cell above
        the floor, no feed's and no other robot's."""
        st, reach = self.state, self.reach
        normal = grip.direction.vector
        target = offset(grip.cell, grip.direction) if holding else grip.cell
        centre = tuple(t + 0.5 * n for t, n in zip(target, normal))
        ankle = reach.ankle or 0.0
        wrist = tuple(c + ankle * n for c, n in zip(centre, normal))
        r = reach.radius + reach.slack + ankle + 0.5
        lo = [math.ceil(w - r) for w in wrist]
        hi = [math.floor(w + r) for w in wrist]
        keyed = []
        for x in range(lo[0], hi[0] + 1):
            for y in range(lo[1], hi[1] + 1):
                if (x, y) not in st.floor:
                    continue
                top = st.height((x, y))
                for z in range(max(lo[2], -1), min(hi[2], top - 1) + 1):
                    cell = (x, y, z)
                    if not st.solid(cell):
                        continue
                    for d in DIRECTIONS:
                        foot = offset(cell, d)
                        if foot[2] < 0 or (d is Direction.PZ and foot[2] == top and foot[:2] != target[:2]) \
                                or any(offset(cell, d, k) == target for k in range(1, st.clearance + 1)) \
                                or not st.clear_in_front(cell, d) or foot[:2] in st.feeds \
                                or st.robot_in(foot) not in (None, robot):
                            continue
                        v = d.vector
                        face = (tuple(c + 0.5 * n for c, n in zip(cell, v)), v)
                        if not reach.may_dock(face, (centre, normal)):
                            continue
                        d2 = sum((c + 0.5 * n - w) ** 2 for c, n, w in zip(cell, v, wrist))
                        keyed.append(((foot in remaining, d2, cell, d.value), Face(cell, d)))
        keyed.sort(key=lambda k: k[0])
        return [f for _, f in keyed]

    def nearest(self, robot: int, target: Cell, *, home: Collection[Cell] = (), centre: Cell | None = None,
                remaining: Collection[Cell] = (), avoid: Collection[Column] = (), park: bool = False
                ) -> Iterator[Face]:
        """Usable top faces nearest ``target`` first, best-ranked class first (``park``: faces nothing
        will be built on come first; otherwise the division's own pivot blocks)."""
        st = self.state
        fl = st.floor
        centre = centre or target
        xs = np.arange(fl.x0, fl.x1 + 1)[:, None]
        ys = np.arange(fl.y0, fl.y1 + 1)[None, :]
        d2 = (xs - target[0]) ** 2 + (ys - target[1]) ** 2 + (st.heights - target[2] - 1) ** 2
        c = st.stance[robot].cell
        cur = (c[0], c[1])
        tcol = (target[0], target[1])
        keyed = []
        for flat in np.argsort(d2, axis=None, kind="stable"):
            i, j = divmod(int(flat), fl.shape[1])
            col = (fl.x0 + i, fl.y0 + j)
            h = self._height_if_usable(robot, col, tcol, avoid)
            if h < 0:
                continue
            key = self._rank(col, h, cur, home, centre, remaining, park)
            keyed.append(((key[0], int(d2[i, j]), key[1], len(keyed)), Face((col[0], col[1], h - 1), Direction.PZ)))
        keyed.sort(key=lambda k: k[0])
        for _, face in keyed:
            yield face
