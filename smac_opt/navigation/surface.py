"""Travel over the column tops: the wavefront of paper §IV-A and the routes of long walks.

The paper orders divisions by "the relative distance from the feeding
location ... calculated using the wavefront algorithm" and has robots bid
their distance to a division. Face* (paper §IV-B) answers that for one walk
with the real kinematics but costs milliseconds to seconds a query, so the
planner's orderings and bids, and the waypoints of a long walk
(`Worksite.walk`), use this coarser graph: one node per floor column (its
top face: the floor, or the highest built block). A lateral step costs one
inching step and climbing or descending ``k`` blocks costs ``k`` more, the
Manhattan distance over faces that Face* uses as its cost; Dijkstra (scipy)
because the step costs differ.

``climb`` limits the height change of a step: a robot holding a block
cannot climb walls, only step over height changes of at most
`worksite.carry_climb` blocks, so carried blocks travel over
``Surface(..., climb=carry_climb(geometry))``; an empty robot climbs any wall.
``blocked`` columns (loose blocks, other robots) are not entered.
"""

from __future__ import annotations

from collections.abc import Sequence
from functools import cached_property

import numpy as np
from scipy.sparse import coo_matrix, csr_matrix
from scipy.sparse.csgraph import dijkstra

from ..lattice import Cell
from ..site import Column, FloorExtent


def column_heights(floor: FloorExtent, cells: Sequence[Cell]) -> np.ndarray:
    """Height map ``[x - x0, y - y0]``: highest built z + 1 in each floor column, 0 on bare floor."""
    h = np.zeros(floor.shape, dtype=np.int64)
    if len(cells):
        a = np.asarray(cells, dtype=np.int64)
        np.maximum.at(h, (a[:, 0] - floor.x0, a[:, 1] - floor.y0), a[:, 2] + 1)
    return h


class Surface:
    """A snapshot of the walkable top surface: one node per floor column.

    ``heights[x - x0, y - y0]`` is the z of the column's top face plane (its
    highest built block + 1, or 0 on the floor). Distances are in inching steps (one cell each, not the length unit).
    """

    def __init__(self, floor: FloorExtent, heights: np.ndarray, *, climb: int | None = None,
                 blocked: np.ndarray | None = None):
        h = np.array(heights, dtype=np.int64)
        if h.shape != floor.shape:
            raise ValueError(f"heights shape {h.shape} does not match the floor {floor.shape}")
        h.flags.writeable = False
        self.floor = floor
        self.heights = h
        self.climb = climb
        self.blocked = np.zeros(floor.shape, dtype=bool) if blocked is None else np.asarray(blocked, dtype=bool)

    def index(self, column: Column) -> int:
        """Node index of a column (x-major)."""
        return (column[0] - self.floor.x0) * self.floor.shape[1] + (column[1] - self.floor.y0)

    def column(self, index: int) -> Column:
        nx, ny = self.floor.shape
        return (int(index // ny) + self.floor.x0, int(index % ny) + self.floor.y0)

    def height(self, column: Column) -> int:
        return int(self.heights[column[0] - self.floor.x0, column[1] - self.floor.y0])

    @cached_property
    def graph(self) -> csr_matrix:
        """Undirected 4-neighbour grid; step weight 1 + |height difference|; no step higher than
        ``climb`` or into a ``blocked`` column."""
        nx, ny = self.floor.shape
        idx = np.arange(nx * ny).reshape(nx, ny)
        h, bl = self.heights, self.blocked
        rows, cols, w = [], [], []
        for a, b, ha, hb, ba, bb in ((idx[:-1, :], idx[1:, :], h[:-1, :], h[1:, :], bl[:-1, :], bl[1:, :]),
                                     (idx[:, :-1], idx[:, 1:], h[:, :-1], h[:, 1:], bl[:, :-1], bl[:, 1:])):
            dh = np.abs(ha - hb)
            ok = ~(ba | bb) if self.climb is None else ~(ba | bb) & (dh <= self.climb)
            rows.append(a[ok])
            cols.append(b[ok])
            w.append(1 + dh[ok])
        r, c, ww = np.concatenate(rows), np.concatenate(cols), np.concatenate(w).astype(float)
        return coo_matrix((ww, (r, c)), shape=(nx * ny, nx * ny)).tocsr()

    def distances(self, sources: Sequence[Column]) -> np.ndarray:
        """Inches from each source to every column: shape ``(len(sources), nx, ny)``."""
        if not len(sources):
            return np.zeros((0, *self.floor.shape))
        d = dijkstra(self.graph, directed=False, indices=[self.index(s) for s in sources])
        return np.asarray(d).reshape(len(sources), *self.floor.shape)

    def route(self, a: Column, b: Column) -> list[Column] | None:
        """The cheapest column route from ``a`` to ``b`` (both ends included), or None."""
        src, dst = self.index(a), self.index(b)
        dist, pred = dijkstra(self.graph, directed=False, indices=src, return_predecessors=True)
        if not np.isfinite(dist[dst]):
            return None
        out, k = [], dst
        while k != src:
            out.append(self.column(k))
            k = pred[k]
        return [a, *reversed(out)]

    def wavefront(self, sources: Sequence[Column]) -> tuple[np.ndarray, np.ndarray]:
        """Multi-source wavefront: (steps to the nearest source, index of that source) per column.

        Both arrays are shaped like the floor; the label is an index into ``sources``.
        """
        ids = [self.index(s) for s in sources]
        dist, _, src = dijkstra(self.graph, directed=False, indices=ids, min_only=True,
                                return_predecessors=True)
        lut = np.full(self.graph.shape[0], -1, dtype=np.int64)
        lut[np.asarray(ids, dtype=np.int64)[::-1]] = np.arange(len(ids))[::-1]
        labels = np.where(src >= 0, lut[np.maximum(src, 0)], -1)
        return dist.reshape(self.floor.shape), labels.reshape(self.floor.shape)
