"""Stairs: temporary columns that let a robot carrying a block walk up a tall structure.

A robot holding a block walks only over column tops, up or down at most
`navigation.worksite.carry_climb` blocks at a time (3 for the paper's robot),
and no hand-off lifts a block higher. A structure whose column tops cannot
be reached from the floor that way (a wall more than 3 high, a tower, thor's
handle) cannot be built: its top blocks can never be carried there.

Stairs fix the column tops: beside the lowest column that cannot be reached,
a flight of columns two blocks wide runs straight out, each ``step`` blocks
lower than the one before, until it meets a column a carrying robot reaches.
A robot never stands on the column it sets a block on, so a column that is
reached but has no other column to stand on near it (a 1 x 1 pillar or
spire, which the robot's 3-cell reach cannot top from more than one block
below) gets a *landing*: the flight's first two columns as high as it, rising with it.
The bottom-up builder raises a flight with the structure, so at every layer
its columns are either level with the layer being built or lower by at most
``step``: the same walk works all the way up (`min(h, z)` keeps every step at
most ``step``). The stairs are scaffold: built with the structure, taken out
highest first afterwards (each block's top is free, so it comes out upwards).
A flight ends where a column a robot already reaches lies beside it within
the carry climb (so it may end on a roof, stepping off sideways).

Column tops (a column's highest block + 1) are all this looks at: a column
with a gap under an overhang counts as its top.
"""

from __future__ import annotations

import numpy as np
from scipy import ndimage, sparse
from scipy.sparse.csgraph import connected_components

from ..errors import InvalidInputError, SmacError
from ..lattice import Cell, Structure

Column = tuple[int, int]
MAX_FLIGHT = 40
"""Columns of one flight at most (a flight 80 blocks high at step 2)."""
_DIRS = ((1, 0), (-1, 0), (0, 1), (0, -1))


def stairs_for(structure: Structure, climb: int = 3, step: int = 3, reach: int = 2) -> set[Cell]:
    """Stairs (cells) after which every block of ``structure`` is served when its layer is built:
    some other column within ``reach`` columns (Chebyshev) of it stands at least at the layer's
    plane, or a column beside it (8-neighbours) at most one block lower, and is reached by a
    robot carrying a block over the columns as they stand then (every column cut at that layer),
    or a served block of the same layer is within ``reach`` (robots stand on a layer's blocks to
    set the next ones, paper §IV-A). Flights start beside the column of the
    lowest block not served. Raises `InvalidInputError` for a ``step`` outside 1..``climb``, and
    `StairsError` when no straight flight serves a block."""
    if not 1 <= step <= climb:
        raise InvalidInputError(f"stairs step must be 1..{climb} (the carry climb), got {step}")
    cells = set(structure.cells)
    added: set[Cell] = set()
    window = _Window(structure, step)
    while stuck := window.unserved(cells, climb, reach):
        grid = window.tops(cells)
        near = window.reached(grid, climb)
        tops = {(int(i) + window.x0, int(j) + window.y0): int(grid[i, j]) for i, j in np.argwhere(grid)}
        flight = next((f for c in stuck if (f := _cheapest_flight(c, tops, near, climb, step, c in near)) is not None),
                      None)
        if flight is None:
            raise StairsError(f"no straight flight of stairs serves column {list(stuck[0])} "
                              f"({tops[stuck[0]]} high)", stuck)
        if flight <= added:
            raise StairsError(f"stairs do not serve column {list(stuck[0])} ({tops[stuck[0]]} high)", stuck)
        added |= flight
        cells |= flight
    return added


class _Window:
    """The floor columns stairs may use: the footprint and as many columns around it as the
    longest flight needs. Column tops as arrays; reachability as graph components."""

    def __init__(self, structure: Structure, step: int):
        lo, hi = structure.bounding_box
        m = 2 * min(MAX_FLIGHT, -(-(hi[2] + 1) // step)) + 3      # a flight may start on a flight
        self.x0, self.y0 = lo[0] - m, lo[1] - m
        self.shape = (hi[0] - lo[0] + 1 + 2 * m, hi[1] - lo[1] + 1 + 2 * m)
        self.layers = hi[2] + 1

    def tops(self, cells) -> np.ndarray:
        t = np.zeros(self.shape, dtype=np.int64)
        for x, y, z in cells:
            i, j = self._index(x, y)
            t[i, j] = max(t[i, j], z + 1)
        return t

    def _index(self, x: int, y: int) -> tuple[int, int]:
        i, j = x - self.x0, y - self.y0
        if not (0 <= i < self.shape[0] and 0 <= j < self.shape[1]):
            raise StairsError(f"stairs run too far out, to column {[x, y]}", [(x, y)])
        return i, j

    def reached(self, tops: np.ndarray, climb: int) -> set[Column]:
        ok = self._reached(tops, climb)
        return {(int(i) + self.x0, int(j) + self.y0) for i, j in np.argwhere(ok)}

    @staticmethod
    def _reached(tops: np.ndarray, climb: int) -> np.ndarray:
        """Bool grid: columns joined to the window's rim by moves of at most ``climb``."""
        idx = np.arange(tops.size).reshape(tops.shape)
        rows, cols = [], []
        for a, b, ta, tb in ((idx[:-1], idx[1:], tops[:-1], tops[1:]),
                             (idx[:, :-1], idx[:, 1:], tops[:, :-1], tops[:, 1:])):
            keep = np.abs(ta - tb) <= climb
            rows.append(a[keep])
            cols.append(b[keep])
        r, c = np.concatenate(rows), np.concatenate(cols)
        graph = sparse.coo_matrix((np.ones(r.size), (r, c)), shape=(tops.size, tops.size))
        _, labels = connected_components(graph, directed=False)
        labels = labels.reshape(tops.shape)
        rim = np.unique(np.concatenate([labels[0], labels[-1], labels[:, 0], labels[:, -1]]))
        return np.isin(labels, rim)

    def unserved(self, cells: set[Cell], climb: int, reach: int) -> list[Column]:
        """Columns of the lowest layer with blocks no stance serves (`stairs_for`), lowest first."""
        grid = np.zeros((*self.shape, self.layers), dtype=bool)
        for x, y, z in cells:
            grid[(*self._index(x, y), z)] = True
        tops = np.zeros(self.shape, dtype=np.int64)
        around, beside = (np.ones((2 * r + 1, 2 * r + 1), dtype=bool) for r in (reach, 1))
        around[reach, reach] = beside[1, 1] = False  # never the column itself: no robot stands where it sets
        for z in range(self.layers):
            layer = grid[:, :, z]
            reached = self._reached(tops, climb)
            served = layer & (ndimage.maximum_filter(reached & (tops >= z), footprint=around, mode="constant")
                              | ndimage.maximum_filter(reached & (tops >= z - 1), footprint=beside, mode="constant"))
            while True:                 # robots stand on the layer's blocks to set the next ones
                more = served | layer & ndimage.maximum_filter(served, footprint=around, mode="constant")
                if (more == served).all():
                    break
                served = more
            bad = layer & ~served
            if bad.any():
                return sorted(((int(i) + self.x0, int(j) + self.y0) for i, j in np.argwhere(bad)),
                              key=lambda c: (c[1], c[0]))
            tops[grid[:, :, z]] = z + 1
        return []


def _cheapest_flight(u: Column, tops: dict[Column, int], near: set[Column], climb: int, step: int,
                     landing: bool = False) -> set[Cell] | None:
    """Two columns wide, straight out from ``u`` in one of four directions, each ``step`` lower,
    ending on a column that is reached: the one with the fewest blocks, or None. ``landing``:
    the first two columns are level with ``u`` (a stance beside it)."""
    best: set[Cell] | None = None
    for dx, dy in _DIRS:
        for side in (1, -1):
            px, py = (dy * side, dx * side)              # the second column of the flight
            flight = _flight(u, (dx, dy), (px, py), tops, near, climb, step, landing)
            if flight is not None and (best is None or len(flight) < len(best)):
                best = flight
    return best


def _flight(u, d, p, tops, near, climb, step, landing=False) -> set[Cell] | None:
    out: set[Cell] = set()
    last, above = [u], tops[u]                      # the flight's last columns and their top
    flight = {u}
    for i in range(1, MAX_FLIGHT + 1):
        if (i > 1 or not landing) and any(n not in flight and n in near and abs(tops.get(n, 0) - above) <= climb
                                          for c in last for n in ((c[0] + dx, c[1] + dy) for dx, dy in _DIRS)):
            return out                              # a robot steps onto the flight from there
        want = max(tops[u] - (i - landing) * step, 0)
        pair = [(u[0] + i * d[0], u[1] + i * d[1])]
        pair.append((pair[0][0] + p[0], pair[0][1] + p[1]))
        if any(tops.get(c, 0) > want for c in pair):
            return None                             # runs into something taller: not this way
        for x, y in pair:
            out.update((x, y, z) for z in range(tops.get((x, y), 0), want))
        last, above = pair, want
        flight.update(pair)
    return None


class StairsError(SmacError):
    """No flight of stairs reaches a column (an enclosed or too tall part)."""

    def __init__(self, message: str, columns=()):
        self.columns = tuple(columns)
        super().__init__(message)
