"""`BlockOrder`: which block of a division goes next, checked with the real kinematics.

Blocks resting on another (or the floor) go in the division's spiral order
(`placement.placement_order`), two rules aside:

* a block over open space is set against a side and held by the face
  opposite (paper §III-C), so whether and from where it can be set depends
  on what stands around it, and blocks set earlier may take that away: a gap
  two cells wide leaves no room for the foot and its link, and a block with
  a block on every side it could go against is enclosed. A division with such
  blocks follows an order searched for with their grips (IK and collision,
  no walk), depth first: from column tops, or, if no order has them all,
  from any face (`TaskBuilder.candidates`). A lid over a closed cavity (one
  division, `divisions.merge_lids`) is not searched for but swept in strips
  (`BlockOrder._sweep`): its last block needs a side the layer leaves open,
  so the strips run out to a part of the rim set after them;
* a layer's first blocks can wall in its last: raising a column cuts the
  step up from a neighbour more than `carry_climb` below its new top, so a
  block that would leave another of its layer with no stance a robot carrying
  a block from a feed reaches goes later.

Measured (paper robot): the bridge's deck is built without temporary blocks
(falsework before); a wall 3, 6, 9, 10 high without stairs; a closed 5 x 5 x 5
box's lid from the walls' outer sides; the lids of a 12 x 12 x 8 box and of
the 20 x 20 x 20 `hollow-cube` from their own tops, one division swept (reach-sized
divisions built one after the other closed their middles in); the temple's roof (its last block over a
pillar is slid in sideways, `BuildState.attach_faces`, for no carrying walk
reaches the roof then, though this column-top model says one does).
"""

from __future__ import annotations

from collections.abc import Sequence
from contextlib import ExitStack, contextmanager
from typing import TYPE_CHECKING

import numpy as np

from ..lattice import LATERAL, Cell, Direction, offset
from ..navigation.surface import Surface
from ..navigation.worksite import carry_climb
from .placement import beside

if TYPE_CHECKING:
    from .builder import TaskBuilder

ORDER_NODES = 400
"""States a search for the order of a division with blocks over open space visits at most."""


class BlockOrder:
    """The next block for each robot's division (module docstring); one per `TaskBuilder`."""

    def __init__(self, builder: TaskBuilder):
        self.builder = builder
        self.state = builder.state
        self.work = builder.work
        self._searched: dict[int, list[Cell]] = {}            # robot -> its division's searched order

    def reset(self) -> None:
        """A new round: every division's order is searched again when needed."""
        self._searched.clear()

    def next_cell(self, robot: int, queue: list[Cell]) -> Cell | None:
        """Pop the cell ``robot`` builds next from ``queue`` (a division's placement order,
        reversed), or None when it should wait for other divisions (`forced` then picks one).
        The next queued block, unless it is over open space or would enclose or wall in another
        (module docstring); then the division's order is searched (`_hanging_order`), and again
        whenever its next block cannot be set."""
        st = self.state
        if all(st.solid(_below(c)) for c in queue) and not self._encloses(queue[-1]) \
                and not self._walls_in(queue[-1]):
            return queue.pop()
        order = self._searched.get(robot)
        if not order or order[0] not in queue or not self._can_set(robot, order[0]):
            order = self._searched[robot] = self._hanging_order(robot, queue)
        if not order:
            return None
        cell = order.pop(0)
        queue.remove(cell)
        return cell

    def forced(self, queue: list[Cell]) -> Cell:
        """Pop a cell of ``queue`` when no division can set one now: the first queued cell with a
        free side against a block, else with a block beside it, else the next; its placement then
        says why it cannot be set."""
        st = self.state
        cell = next((c for c in reversed(queue) if st.attach_faces(c)),
                    next((c for c in reversed(queue) if st.attach_faces(c, gripped=False)), queue[-1]))
        queue.remove(cell)
        return cell

    def _can_set(self, robot: int, cell: Cell, tops_only: bool = False) -> bool:
        """A block resting on another, or one over open space against a side with its opposite
        free, that encloses nothing, walls nothing in (`_walls_in`) and has a stance that grips it
        (``tops_only``: a column top)."""
        if not (self.state.solid(_below(cell)) or self.state.attach_faces(cell)):
            return False
        return not self._encloses(cell) and not self._walls_in(cell) and self._grips(robot, cell, tops_only)

    def _hanging_order(self, robot: int, queue: Sequence[Cell]) -> list[Cell]:
        """An order for the cells of ``queue`` in which each can be set when its turn comes
        (`_can_set`, with the ones before it in place), searched first with grips from column tops
        only, then, if that finds none, from any face; the longest prefix found when there is none.
        A lid over a closed cavity is swept instead (`_sweep`)."""
        order = self._sweep(robot, queue)
        if order is not None:
            return order
        order = self._search(robot, queue, tops_only=True)
        if len(order) < len(queue):
            wider = self._search(robot, queue, tops_only=False)
            order = wider if len(wider) > len(order) else order
        return order

    def _search(self, robot: int, queue: Sequence[Cell], tops_only: bool) -> list[Cell]:
        """Depth first over the orders of ``queue``: blocks over open space first (blocks set later
        may take their grips away), then queue order, at most `ORDER_NODES` states; the first
        complete order, or the longest prefix found."""
        todo = list(reversed(queue))
        path: list[Cell] = []
        best: list[Cell] = []
        failed: set[frozenset[Cell]] = set()
        nodes = 0

        def search() -> bool:
            nonlocal best, nodes
            if len(path) > len(best):
                best = list(path)
            left = frozenset(todo).difference(path)
            if not left:
                return True
            if left in failed or nodes >= ORDER_NODES:
                return False
            nodes += 1
            for cell in sorted((c for c in todo if c in left), key=lambda c: self.state.solid(_below(c))):
                if not self._can_set(robot, cell, tops_only):
                    continue
                path.append(cell)
                with self._supposing(cell):
                    if search():
                        return True
                path.pop()
            failed.add(left)
            return False

        search()
        return best

    def _sweep(self, robot: int, queue: Sequence[Cell]) -> list[Cell] | None:
        """An order of ``queue`` setting its blocks over open space in strips along a lateral
        direction d, the strips in turn along a direction p across them, each block set against
        the one before it along d and held through the strip still open in front of it. The blocks
        that rest on another go first, but those in front of the strips (within `clearance` along
        d or p) last: the last block set in a lid over a closed cavity needs a free side, and a
        strip walled in on both sides leaves no room for the links. `_search` finds such orders
        too, but visits at most `ORDER_NODES` states (measured on a 22 x 22 lid with the walls
        standing: swept in 8.5 s, the search not done in 10 min). The first (d, p) whose every
        block can be set in turn (`_can_set`); None for a queue with no such lid (a block over open
        space with a side the layer leaves open)."""
        st = self.state
        hanging = [c for c in queue if not st.solid(_below(c))]
        left = self.builder.remaining
        if not hanging or any(n not in left and n not in st.built for c in hanging for n in beside(c)):
            return None
        todo = set(queue)
        for d, p in ((d, p) for d in LATERAL for p in LATERAL if p.axis != d.axis):
            front = {offset(c, e, k) for c in hanging for e in (d, p) for k in range(1, st.clearance + 1)}
            if any(offset(c, d.opposite) not in todo and not st.occupied(offset(c, d.opposite)) for c in hanging) \
                    or any(st.occupied(f) for f in front):
                continue
            first = [c for c in reversed(queue) if c not in front and st.solid(_below(c))]
            last = [c for c in reversed(queue) if c in front and st.solid(_below(c))]
            along = sorted(hanging, key=lambda c: (p.sign * c[p.axis], d.sign * c[d.axis]))
            order = first + along + last
            if self._settable(robot, order):
                return order
        return None

    def _settable(self, robot: int, order: Sequence[Cell]) -> bool:
        """Every cell of ``order`` can be set in turn, the ones before it in place (`_can_set`)."""
        with ExitStack() as stack:
            for cell in order:
                if not self._can_set(robot, cell):
                    return False
                stack.enter_context(self._supposing(cell))
        return True

    @contextmanager
    def _supposing(self, cell: Cell):
        """The plan's state as if a block were built at ``cell`` (for searching orders)."""
        st = self.state
        i, j = cell[0] - st.floor.x0, cell[1] - st.floor.y0
        height = int(st.heights[i, j])
        st.built.add(cell)
        st.heights[i, j] = max(height, cell[2] + 1)
        self.builder.remaining.discard(cell)
        self.work.add(cell)
        try:
            yield
        finally:
            self.work.remove(cell)
            self.builder.remaining.add(cell)
            st.built.discard(cell)
            st.heights[i, j] = height

    def _grips(self, robot: int, cell: Cell, tops_only: bool = False) -> bool:
        """Some stance of ``robot`` grips a block set into ``cell`` now (`TaskBuilder.candidates`,
        ``tops_only``: `TaskBuilder.ranked`; no walk checked)."""
        tops = self.builder.ranked(robot, cell)
        return any(self.work.grip(f, a, holding=True) is None for a in self.state.attach_faces(cell, sideways=True)
                   for f in (tops if tops_only else self.builder.candidates(robot, cell, a, True, tops)))

    def _walls_in(self, cell: Cell) -> bool:
        """Would a block at ``cell`` take away every stance a robot carrying a block from a feed
        could reach for some other block of the layer still to build? Raising a column cuts the
        steps to neighbours more than `carry_climb` below its new top, so a layer's first blocks
        can wall in its last; such a block goes later (it is often the step up to the others)."""
        st, fl = self.state, self.state.floor
        climb = carry_climb(self.work.geometry)
        i, j = cell[0] - fl.x0, cell[1] - fl.y0
        old, new = int(st.heights[i, j]), max(int(st.heights[i, j]), cell[2] + 1)
        steps = [(i + di, j + dj) for di, dj in ((1, 0), (-1, 0), (0, 1), (0, -1))
                 if 0 <= i + di < fl.shape[0] and 0 <= j + dj < fl.shape[1]]
        if not any(abs(st.heights[n] - old) <= climb < abs(st.heights[n] - new) for n in steps):
            return False
        others = [c for c in self.builder.remaining if c != cell and c[2] == cell[2]]
        now = len(self._served(others, st.heights, climb))
        raised = st.heights.copy()
        raised[i, j] = new
        st.built.add(cell)
        try:
            return len(self._served(others, raised, climb)) < now
        finally:
            st.built.discard(cell)

    def _served(self, cells: Sequence[Cell], heights, climb: int) -> list[Cell]:
        """The ``cells`` with a stance a robot carrying a block from a feed reaches over the column
        ``heights``: another column within 2 (Chebyshev) at least at the cell's plane, or beside it
        at most one lower (the reach model of `planning.stairs`); or, for a block over open space,
        a column top within 3 (its own, below it, too) the links could span to a side it can be
        held by (`may_dock`)."""
        st, fl, reach = self.state, self.state.floor, self.builder.stances.reach
        dist, _ = Surface(fl, heights, climb=climb).wavefront(list(st.feeds))
        reached = np.isfinite(dist)

        def column(i: int, j: int) -> bool:
            return 0 <= i < fl.shape[0] and 0 <= j < fl.shape[1] and bool(reached[i, j])

        def stance(c: Cell) -> bool:
            i, j, z = c[0] - fl.x0, c[1] - fl.y0, c[2]
            if any(column(i + a, j + b) and heights[i + a, j + b] >= z - (max(abs(a), abs(b)) == 1)
                   for a in range(-2, 3) for b in range(-2, 3) if a or b):
                return True
            if st.solid(_below(c)):
                return False
            sides = [((c[0] + 0.5 * d.vector[0], c[1] + 0.5 * d.vector[1], z), d.vector)
                     for _, d in _sides(c) if st.clear_in_front(c, d)]
            return any(column(i + a, j + b) and (a or b or heights[i, j] + st.clearance <= z)
                       and reach.may_dock(((c[0] + a, c[1] + b, heights[i + a, j + b] - 0.5), (0, 0, 1)), side)
                       for a in range(-3, 4) for b in range(-3, 4) for side in sides)
        return [c for c in cells if stance(c)]

    def _encloses(self, cell: Cell) -> bool:
        """Would a block at ``cell`` leave a block of the layer still to build over open space with
        no way to be set? Such a block needs a side against a block that is built or will be
        (resting on one, or settable in turn) with the cells opposite free now (`clear_in_front`)."""
        st = self.state
        near = [offset(cell, d, k) for d in LATERAL for k in range(1, st.clearance + 2)]
        if not any(n in self.builder.remaining and not st.solid(_below(n)) for n in near):
            return False
        hanging = {c for c in self.builder.remaining if c != cell and not st.solid(_below(c))}
        st.built.add(cell)
        try:
            holds = st.built | {c for c in self.builder.remaining if c != cell and c not in hanging}
            frontier = True
            while frontier:     # grow what can be set, until nothing more can
                frontier = {c for c in hanging
                            if any(n in holds and st.clear_in_front(c, away) for n, away in _sides(c))}
                holds |= frontier
                hanging -= frontier
            return any(n in hanging for n in near)
        finally:
            st.built.discard(cell)


def _below(cell: Cell) -> Cell:
    return cell[0], cell[1], cell[2] - 1


def _sides(cell: Cell) -> list[tuple[Cell, Direction]]:
    """(neighbour in its layer, the direction away from it) pairs of ``cell``."""
    return [(offset(cell, d), d.opposite) for d in LATERAL]
