"""Ferry routes: the chain of divisions a block crosses from the feed (paper §IV-A, "Ferrying").

"The inchworm in the nearest division picks it up and either places it in
its own division, or it brings it to the border of the division nearest to
the target location. The inchworm responsible for that division picks up
the block and repeats the above procedure" (a bucket brigade).

Blocks travel over the built surface and the floor, not only over the
layer being built (a layer may have several components, or lie far from
the feed), so each division is given a *territory*: the floor columns
nearer to its cells than to any other division's, by the wavefront travel
distance of `Surface`. Territories tile the floor, so their adjacency graph
(the division adjacency graph, which contains every pair of divisions that
touch inside the layer) is connected. A division's route is the shortest
path in that graph, weighted by centre-to-centre distance, from the
feeding division (the territory holding the block's feed: the feed nearest
the division by wavefront) to the division.

Hand-off cells for a hop from territory U to territory S: U's columns on
the border with S, nearest S's centre first (so S's robot reaches in as
little as possible), then U's other columns, then S's columns nearest U.
`FerryNetwork.handoff_candidates` gives that order; the planner takes the
first one that is free at that moment and not a cell still to build.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import networkx as nx
import numpy as np

from ..lattice import Cell
from ..site import Column
from ..navigation.surface import Surface


class FerryNetwork:
    """Territories, the division adjacency graph and routes of one layer (division ids are global)."""

    def __init__(self, surface: Surface, divisions: Mapping[int, tuple[Sequence[Cell], Cell]],
                 feeds: Sequence[Column], feed_of: Mapping[int, int]):
        """``divisions``: id -> (cells, centre); ``feed_of``: id -> index of the feed serving it."""
        self.floor = surface.floor
        ids = sorted(divisions)
        cols, owner = [], []
        for i in ids:
            for c in divisions[i][0]:
                cols.append((c[0], c[1]))
                owner.append(i)
        _, lab = surface.wavefront(cols)
        self.territory = np.asarray(owner, dtype=np.int64)[lab]
        self.centres = {i: (divisions[i][1][0], divisions[i][1][1]) for i in ids}
        t = self.territory
        pairs = set()
        for a, b in ((t[:-1, :], t[1:, :]), (t[:, :-1], t[:, 1:])):
            m = a != b
            pairs.update(zip(np.minimum(a[m], b[m]).tolist(), np.maximum(a[m], b[m]).tolist()))
        self.graph = nx.Graph()
        self.graph.add_nodes_from(ids)
        for a, b in sorted(pairs):
            (ax, ay), (bx, by) = self.centres[a], self.centres[b]
            self.graph.add_edge(a, b, weight=float(np.hypot(ax - bx, ay - by)))
        self.feeding = tuple(int(self.territory_of(f)) for f in feeds)
        paths = [nx.single_source_dijkstra_path(self.graph, src, weight="weight") for src in self.feeding]
        self.routes: dict[int, tuple[int, ...]] = {i: tuple(paths[feed_of[i]][i]) for i in ids}
        self._cells_of: dict[int, np.ndarray] = {}
        self._handoffs: dict[tuple[int, int], tuple[Column, ...]] = {}

    @property
    def edges(self) -> tuple[tuple[int, int], ...]:
        return tuple(sorted((min(a, b), max(a, b)) for a, b in self.graph.edges))

    def territory_of(self, column: Column) -> int:
        return int(self.territory[column[0] - self.floor.x0, column[1] - self.floor.y0])

    def _columns(self, division: int) -> np.ndarray:
        if division not in self._cells_of:
            ij = np.argwhere(self.territory == division)
            self._cells_of[division] = ij + np.array([self.floor.x0, self.floor.y0])
        return self._cells_of[division]

    def handoff_candidates(self, u: int, s: int) -> tuple[Column, ...]:
        """Columns for a hand-off from territory ``u`` to ``s``, best first (module docstring)."""
        key = (u, s)
        if key not in self._handoffs:
            cu, cs = self._columns(u), self._columns(s)
            su, ss = np.array(self.centres[u]), np.array(self.centres[s])
            s_set = {tuple(c) for c in cs.tolist()}
            border = np.array([any((x + dx, y + dy) in s_set for dx, dy in ((1, 0), (-1, 0), (0, 1), (0, -1)))
                               for x, y in cu.tolist()], dtype=bool)

            def ranked(cols: np.ndarray, toward: np.ndarray, away: np.ndarray) -> list[Column]:
                if not len(cols):
                    return []
                d1 = ((cols - toward) ** 2).sum(axis=1)
                d2 = ((cols - away) ** 2).sum(axis=1)
                order = np.lexsort((cols[:, 1], cols[:, 0], d2, d1))
                return [(int(cols[k, 0]), int(cols[k, 1])) for k in order]

            self._handoffs[key] = tuple(ranked(cu[border], ss, su) + ranked(cu[~border], ss, su)
                                        + ranked(cs, su, ss))
        return self._handoffs[key]
