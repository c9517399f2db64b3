"""Divisions: splitting one layer into areas one robot each builds (paper §IV-A, "Division creation").

A division is a set of cells of one layer with a centre cell, such that

* every cell is within the robot's fixed-base reach of the centre
  (`PlacementReach`: the robot stands on the centre block and pivots);
* it has at most ``max_size`` cells (default: the reach capacity, 29 for the
  paper's robot), and at least one;
* it is *geodesically star-shaped* about its centre: each cell is joined to
  the centre by a shortest path of the layer that stays inside the division.
  So the division is contiguous (4-connected), and the robot or a ferried
  block goes from the centre to any of its cells by a shortest route
  without entering a neighbour's division.

Any footprint works, holes and several components included (a division
never spans two components). The objective is lexicographic: fewest
divisions (fewest hand-offs and robots needed), then the least total layer
distance from cells to their centres (compact divisions).

Two solvers, chosen per layer by ``method``:

* ``"milp"``: a capacitated p-median MILP (cvxpy + HiGHS; time limit, gap,
  status recorded; an incumbent required) with shortest-path contiguity
  constraints (``x_ij <= sum of x_kj`` over neighbours k of i one step
  closer to j), which state star-shapedness exactly.
* ``"graph"``: balanced BFS-Voronoi growth along shortest paths (so
  star-shaped by construction) from seeds on a square lattice sized to the
  reach, new seeds for any cells left over, small divisions absorbed into
  their neighbours where they fit, then Lloyd-style recentring, keeping the
  best partition seen. Roughly linear in the layer size (0.3 s for 16,900
  cells); no optimality claim, so its gap is not reported.
* ``"auto"`` (default): both on layers of up to ``milp_max_cells`` cells,
  keeping the better, else the graph method alone.
"""

from __future__ import annotations

import heapq
import logging
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from functools import cached_property

import numpy as np
from scipy.sparse import coo_matrix, csr_matrix
from scipy.sparse.csgraph import connected_components, dijkstra

from ..errors import InvalidInputError, SolverError
from ..lattice import Cell
from .milp import solve_milp
from .placement import beside
from .reach import PlacementReach

log = logging.getLogger(__name__)

METHODS = ("auto", "milp", "graph")
DEFAULT_MILP_MAX_CELLS = 100
"""Largest layer ``auto`` hands to the MILP (the paper's 10x10 layers qualify)."""


@dataclass(frozen=True)
class Division:
    """One division: its cells (sorted by y then x) and centre cell; ``cost`` = sum of
    layer distances (cells) from its cells to the centre."""

    cells: tuple[Cell, ...]
    centre: Cell
    cost: int

    @property
    def size(self) -> int:
        return len(self.cells)


@dataclass(frozen=True)
class DivisionSolve:
    """How a layer's divisions were computed.

    ``status``: ``optimal`` / ``user_limit`` for the MILP (HiGHS via cvxpy),
    ``heuristic`` for the graph method. ``objective`` = ``weight * count + cost``
    (the MILP's scalarised lexicographic objective, also computed for the
    graph result), ``bound`` the MILP dual bound, ``gap`` its relative gap
    (None for the graph method), ``wall_time`` in seconds.
    """

    method: str
    status: str
    count: int
    cost: int
    objective: float
    bound: float | None
    gap: float | None
    wall_time: float
    note: str = ""

    def to_dict(self) -> dict:
        return dict(self.__dict__)

    @classmethod
    def from_dict(cls, d: dict) -> DivisionSolve:
        return cls(**d)


@dataclass(frozen=True)
class LayerDivisions:
    """Divisions of one layer, the solve that produced them, and any solve compared against it."""

    divisions: tuple[Division, ...]
    solve: DivisionSolve
    compared: tuple[DivisionSolve, ...] = ()


class LayerGraph:
    """The 4-connected grid graph of one layer's cells, with bounded shortest-path distances."""

    def __init__(self, cells: Sequence[Cell]):
        if not len(cells):
            raise InvalidInputError("a layer needs at least one cell")
        zs = {c[2] for c in cells}
        if len(zs) != 1:
            raise InvalidInputError(f"cells of one layer expected, got layers {sorted(zs)}")
        self.cells = tuple(sorted(set(cells), key=lambda c: (c[1], c[0])))
        self.z = self.cells[0][2]
        xy = np.array([(c[0], c[1]) for c in self.cells], dtype=np.int64)
        self.xy = xy
        self.lo = xy.min(axis=0)
        shape = xy.max(axis=0) - self.lo + 1
        self.pos = np.full(shape, -1, dtype=np.int64)
        self.pos[xy[:, 0] - self.lo[0], xy[:, 1] - self.lo[1]] = np.arange(len(xy))
        rows, cols = [], []
        for dx, dy in ((1, 0), (0, 1)):
            nb = self.lookup(xy[:, 0] + dx, xy[:, 1] + dy)
            ok = nb >= 0
            rows.append(np.flatnonzero(ok))
            cols.append(nb[ok])
        r, c = np.concatenate(rows), np.concatenate(cols)
        n = len(xy)
        a = coo_matrix((np.ones(len(r)), (r, c)), shape=(n, n))
        self.adj: csr_matrix = (a + a.T).tocsr()
        self._disk_cache: dict[tuple, dict[int, dict[int, int]]] = {}

    def __len__(self) -> int:
        return len(self.cells)

    def lookup(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Cell indices at columns (x, y), -1 where the layer has no cell."""
        x = np.asarray(x) - self.lo[0]
        y = np.asarray(y) - self.lo[1]
        ok = (x >= 0) & (y >= 0) & (x < self.pos.shape[0]) & (y < self.pos.shape[1])
        out = np.full(np.shape(x), -1, dtype=np.int64)
        out[ok] = self.pos[x[ok], y[ok]]
        return out

    @cached_property
    def _nbr(self) -> list[list[int]]:
        ind, ptr = self.adj.indices.tolist(), self.adj.indptr.tolist()
        return [ind[ptr[i]:ptr[i + 1]] for i in range(len(self.cells))]

    def neighbours(self, i: int) -> list[int]:
        """Indices of the cells sharing a side with cell ``i``."""
        return self._nbr[i]

    def distances(self, sources: Sequence[int], limit: float = np.inf) -> np.ndarray:
        """Steps (cells) along the layer from each source to every cell; inf beyond ``limit``."""
        d = dijkstra(self.adj, directed=False, indices=list(sources), unweighted=True, limit=limit)
        return np.atleast_2d(d)

    def reach_disks(self, centres: Sequence[int], reach: PlacementReach, limit: int
                    ) -> list[dict[int, int]]:
        """For each centre: {cell index: layer distance} over the cells within ``reach`` of it whose
        layer distance is at most ``limit`` (longer paths cannot fit in a star-shaped division).
        Results are cached per (centre, reach, limit)."""
        key = (reach, limit)
        cache = self._disk_cache.setdefault(key, {})
        todo = [int(j) for j in dict.fromkeys(int(c) for c in centres) if int(j) not in cache]
        offs = np.asarray(reach.offsets, dtype=np.int64)
        batch = 64
        for start in range(0, len(todo), batch):
            chunk = todo[start:start + batch]
            d = self.distances(chunk, limit=limit)
            for row, j in zip(d, chunk):
                idx = self.lookup(self.xy[j, 0] + offs[:, 0], self.xy[j, 1] + offs[:, 1])
                idx = idx[idx >= 0]
                dd = row[idx]
                fin = np.isfinite(dd)
                cache[j] = dict(zip(idx[fin].tolist(), dd[fin].astype(np.int64).tolist()))
        return [cache[int(j)] for j in centres]


def objective_weight(graph: LayerGraph, max_size: int) -> int:
    """Weight of one division in ``weight * count + cost``: one more than any partition's total cost,
    so fewer divisions always wins (lexicographic order)."""
    return len(graph) * max(max_size - 1, 0) + 1


def make_divisions(cells: Sequence[Cell], reach: PlacementReach, *, method: str = "auto",
                   max_size: int | None = None, milp_max_cells: int = DEFAULT_MILP_MAX_CELLS,
                   time_limit: float = 10.0, mip_rel_gap: float = 0.0, graph_iterations: int = 8
                   ) -> LayerDivisions:
    """Divisions of one layer's ``cells`` (see the module docstring).

    ``time_limit``: seconds per MILP. ``mip_rel_gap``: HiGHS's relative gap to stop at; the default
    0 proves the optimum (the objective is an integer, so any gap below 1 / objective is exact too).
    """
    if method not in METHODS:
        raise InvalidInputError(f"unknown division method {method!r}; expected one of {', '.join(METHODS)}")
    cap = reach.capacity if max_size is None else int(max_size)
    if cap < 1 or cap > reach.capacity:
        raise InvalidInputError(f"max division size must be 1..{reach.capacity} (the reach capacity), got {max_size}")
    graph = LayerGraph(cells)
    if method == "graph" or (method == "auto" and len(graph) > milp_max_cells):
        return graph_divisions(graph, reach, cap, iterations=graph_iterations)
    if method == "milp":
        return milp_divisions(graph, reach, cap, time_limit=time_limit, mip_rel_gap=mip_rel_gap)
    fast = graph_divisions(graph, reach, cap, iterations=graph_iterations)
    try:
        exact = milp_divisions(graph, reach, cap, time_limit=time_limit, mip_rel_gap=mip_rel_gap)
    except SolverError as exc:
        log.warning("layer z=%d: %s; using the graph divisions", graph.z, exc)
        s = fast.solve
        return LayerDivisions(fast.divisions, DivisionSolve(
            s.method, s.status, s.count, s.cost, s.objective, None, None, s.wall_time, note=f"MILP: {exc}"))
    if (exact.solve.count, exact.solve.cost) <= (fast.solve.count, fast.solve.cost):
        return LayerDivisions(exact.divisions, exact.solve, (fast.solve,))
    return LayerDivisions(fast.divisions, fast.solve, (exact.solve,))


def merge_lids(ld: LayerDivisions, rests: Callable[[Cell], bool]) -> LayerDivisions:
    """``ld`` with each part of the layer that holds a lid over a closed cavity made one division.

    A lid (cells that do not ``rest`` on a block, all of whose neighbours in the layer are cells of
    the layer, so nothing but the layer closes it) can only be set in strips that run out to a
    part of its rim not yet built, each block held through the strip still open in front of it
    (`order.BlockOrder`): its last blocks need a free side, and divisions built one after the
    other would close it from every side. One division, bigger than the reach and so not
    star-shaped, is the price: its robot inches to place (paper §IV-A). The solve's record is
    kept as the solver left it, its note saying what was merged."""
    if all(rests(c) for d in ld.divisions for c in d.cells):     # most layers: no graph to build
        return ld
    graph = LayerGraph([c for d in ld.divisions for c in d.cells])
    layer = set(graph.cells)
    lid = np.flatnonzero([not rests(c) for c in graph.cells])
    part = connected_components(graph.adj, directed=False)[1]
    alone = connected_components(graph.adj[lid][:, lid], directed=False)[1]
    groups = (lid[alone == k] for k in np.unique(alone))
    closed = {int(part[g[0]]) for g in groups if all(n in layer for i in g for n in beside(graph.cells[int(i)]))}
    if not closed:
        return ld
    kept = [d for d in ld.divisions if int(part[graph.lookup(np.array([d.centre[0]]), np.array([d.centre[1]]))[0]])
            not in closed]
    for k in sorted(closed):
        members = np.flatnonzero(part == k)
        mean = graph.xy[members].mean(axis=0)
        j = int(members[np.argmin(((graph.xy[members] - mean) ** 2).sum(axis=1))])
        dist = graph.distances([j])[0]
        kept.append(Division(tuple(graph.cells[int(i)] for i in members), graph.cells[j],
                             int(dist[members].sum())))
    kept.sort(key=lambda d: (d.centre[1], d.centre[0]))
    s = ld.solve
    note = f"then {len(closed)} lid(s) over a closed cavity made one division each: {len(kept)} divisions"
    solve = replace(s, note=f"{s.note}; {note}" if s.note else note)   # the solve as it was
    return LayerDivisions(tuple(kept), solve, ld.compared)


# ---- MILP -----------------------------------------------------------------------
def milp_divisions(graph: LayerGraph, reach: PlacementReach, max_size: int, *, time_limit: float = 10.0,
                   mip_rel_gap: float = 0.0) -> LayerDivisions:
    """Capacitated p-median with shortest-path contiguity, solved by HiGHS through cvxpy.

    x_ij = 1 when cell i belongs to the division centred on j (x_jj opens j):
    min W sum_j x_jj + sum_ij d_ij x_ij  s.t.  sum_j x_ij = 1;  x_ij <= x_jj;
    sum_i x_ij <= max_size x_jj;  x_ij <= sum_{k in N(i), d_kj = d_ij - 1} x_kj  (i != j);
    pairs (i, j) only within reach and with d_ij <= max_size - 1. Raises `SolverError` without an incumbent.
    """
    import cvxpy as cp

    t0 = time.perf_counter()
    n = len(graph)
    disks = graph.reach_disks(range(n), reach, max_size - 1)
    pair = {}
    for j, disk in enumerate(disks):
        for i in sorted(disk):
            pair[(i, j)] = len(pair)
    m = len(pair)
    dist = np.zeros(m)
    a_rows, a_cols = [], []            # assignment: sum_j x_ij == 1
    le_rows, le_cols, le_vals = [], [], []
    row = 0

    def le(entries):
        nonlocal row
        for col, val in entries:
            le_rows.append(row)
            le_cols.append(col)
            le_vals.append(val)
        row += 1

    for (i, j), p in pair.items():
        dist[p] = disks[j][i]
        a_rows.append(i)
        a_cols.append(p)
        if i != j:
            le([(p, 1.0), (pair[(j, j)], -1.0)])
            closer = [pair[(k, j)] for k in graph.neighbours(i)
                      if (k, j) in pair and disks[j][int(k)] == disks[j][i] - 1]
            le([(p, 1.0)] + [(q, -1.0) for q in closer])
    for j, disk in enumerate(disks):
        if len(disk) > max_size:
            le([(pair[(i, j)], 1.0) for i in disk if i != j] + [(pair[(j, j)], -(max_size - 1.0))])
    A = coo_matrix((np.ones(len(a_rows)), (a_rows, a_cols)), shape=(n, m)).tocsr()
    G = coo_matrix((le_vals, (le_rows, le_cols)), shape=(row, m)).tocsr()
    weight = objective_weight(graph, max_size)
    centre_cols = np.array([pair[(j, j)] for j in range(n)])
    c = dist.copy()
    c[centre_cols] += weight
    x = cp.Variable(m, boolean=True)
    prob = cp.Problem(cp.Minimize(c @ x), [A @ x == 1, G @ x <= 0])
    res = solve_milp(prob, time_limit=time_limit, mip_rel_gap=mip_rel_gap,
                     name=f"division MILP (layer z={graph.z}, {n} cells, {m} binaries)")
    chosen = np.asarray(x.value) > 0.5
    label = np.full(n, -1, dtype=np.int64)
    for (i, j), p in pair.items():
        if chosen[p]:
            if label[i] != -1:
                raise SolverError(f"division MILP returned cell {graph.cells[i]} in two divisions")
            label[i] = j
    if (label < 0).any():
        raise SolverError("division MILP left a cell without a division")
    divisions = _divisions_from_labels(graph, label, disks)
    problems = division_violations(graph, divisions, reach, max_size)
    if problems:                       # HiGHS tolerances must not leak into the plan
        raise SolverError(f"division MILP solution is not valid: {problems[0]}")
    count, cost = len(divisions), sum(d.cost for d in divisions)
    solve = DivisionSolve("milp", res.status, count, cost, float(weight * count + cost), res.bound, res.gap,
                          time.perf_counter() - t0, note=f"{m} binaries, HiGHS {res.wall_time:.3f} s")
    return LayerDivisions(divisions, solve)


# ---- graph method ---------------------------------------------------------------
def graph_divisions(graph: LayerGraph, reach: PlacementReach, max_size: int, *, iterations: int = 8,
                    phases: int | None = None) -> LayerDivisions:
    """Balanced BFS-Voronoi divisions grown from lattice seeds, with merging and Lloyd recentring.

    Seeds sit on a square lattice whose pitch is the largest odd square that fits in the reach disk
    and in ``max_size`` (5 x 5 for the paper's robot), at up to ``phases`` offsets. For each
    seeding: grow (`_grow`), seed and grow any leftover patches, absorb small divisions into their
    neighbours where they fit (`_absorb_small`), recentre each division on the cell nearest its
    centroid, and repeat up to ``iterations`` times. The best (fewest divisions, then least cost)
    wins. ``phases`` defaults to 4 up to 2,500 cells and 1 above (the offset matters at the
    layer's edges, which are a small share of a big layer). Deterministic: no randomness,
    ties broken by index.
    """
    t0 = time.perf_counter()
    limit = max_size - 1
    if phases is None:
        phases = 4 if len(graph) <= 2500 else 1
    best_label, best_disks, best_key = None, None, None
    passes = 0
    for seeds in _lattice_seedings(graph, reach, max_size, phases):
        tried: set[tuple[int, ...]] = set()
        for _ in range(max(1, iterations)):
            passes += 1
            label, seeds, disks = _grow_complete(graph, reach, max_size, limit, seeds)
            label, seeds, disks = _absorb_small(graph, max_size, label, seeds, disks)
            tried.add(tuple(sorted(seeds)))
            key = (len(seeds), sum(disks[r][i] for i, r in enumerate(label)))
            if best_key is None or key < best_key:
                best_key = key
                best_label = np.array([seeds[r] for r in label])
                best_disks = {s: disks[r] for r, s in enumerate(seeds)}
            seeds = _recentre(graph, label, len(seeds))
            if tuple(sorted(seeds)) in tried:
                break
    assert best_label is not None and best_disks is not None
    divisions = _divisions_from_labels(graph, best_label, best_disks)
    count, cost = len(divisions), sum(d.cost for d in divisions)
    weight = objective_weight(graph, max_size)
    solve = DivisionSolve("graph", "heuristic", count, cost, float(weight * count + cost), None, None,
                          time.perf_counter() - t0, note=f"{passes} growth passes")
    return LayerDivisions(divisions, solve)


def _lattice_seedings(graph: LayerGraph, reach: PlacementReach, max_size: int, phases: int):
    """Seed lists on a square lattice (pitch p = 2m + 1: the largest square of cells within reach of
    its centre and at most ``max_size``), centred on the layer's box, then shifted by p // 2."""
    m = int(math.floor(reach.radius / math.sqrt(2.0) + 1e-9))
    while m > 0 and (2 * m + 1) ** 2 > max_size:
        m -= 1
    p = 2 * m + 1
    lo = graph.xy.min(axis=0)
    span = graph.xy.max(axis=0) - lo + 1
    base = lo - ((-(-span // p)) * p - span) // 2          # first square's low corner, centred
    shifts = [(0, 0), (p // 2, 0), (0, p // 2), (p // 2, p // 2)]
    seen = set()
    for sx, sy in shifts[:max(1, phases)]:
        x0, y0 = int(base[0]) - sx, int(base[1]) - sy
        seeds = []
        for cx in range(x0 + m, int(lo[0] + span[0]) + p, p):
            for cy in range(y0 + m, int(lo[1] + span[1]) + p, p):
                s = _nearest_in_square(graph, cx, cy, m)
                if s is not None:
                    seeds.append(s)
        key = tuple(sorted(set(seeds)))
        if seeds and key not in seen:
            seen.add(key)
            yield seeds


def _nearest_in_square(graph: LayerGraph, cx: int, cy: int, m: int) -> int | None:
    """The layer cell nearest (cx, cy) within Chebyshev distance m, or None."""
    r = np.arange(-m, m + 1)
    dx, dy = np.meshgrid(r, r, indexing="ij")
    idx = graph.lookup(cx + dx.ravel(), cy + dy.ravel())
    ok = idx >= 0
    if not ok.any():
        return None
    key = np.where(ok, (dx.ravel() ** 2 + dy.ravel() ** 2) * (len(graph) + 1) + idx, np.iinfo(np.int64).max)
    return int(idx[int(np.argmin(key))])


def _grow(graph: LayerGraph, max_size: int, seeds: Sequence[int], disks: Sequence[dict[int, int]],
          label: np.ndarray, first_region: int) -> None:
    """Grow regions ``first_region..`` from their seeds into unlabelled cells, in place."""
    heap = [(0, 0, r, seeds[r]) for r in range(first_region, len(seeds)) if label[seeds[r]] == -1]
    heapq.heapify(heap)
    _grow_heap(graph, max_size, heap, disks, label, np.zeros(len(seeds), dtype=np.int64))


def _grow_heap(graph: LayerGraph, max_size: int, heap: list[tuple[int, int, int, int]],
               disks: Sequence[dict[int, int]], label: np.ndarray, size: np.ndarray) -> int:
    """Pop (distance, size, region, cell) entries and grow, in place; returns the cells labelled.

    A cell joins region r only from a neighbour one layer-step closer to r's centre (shortest-path
    growth keeps regions star-shaped), within r's reach disk, while r is below ``max_size``.
    Ties go to the nearer centre, then the smaller region: a balanced BFS-Voronoi.
    """
    placed = 0
    while heap:
        d, _, r, c = heapq.heappop(heap)
        if label[c] != -1 or size[r] >= max_size:
            continue
        label[c] = r
        size[r] += 1
        placed += 1
        disk = disks[r]
        for nb in graph.neighbours(c):
            nb = int(nb)
            if label[nb] == -1 and disk.get(nb) == d + 1:
                heapq.heappush(heap, (d + 1, int(size[r]), r, nb))
    return placed


def _grow_complete(graph: LayerGraph, reach: PlacementReach, max_size: int, limit: int, seeds: list[int]
                   ) -> tuple[np.ndarray, list[int], list[dict[int, int]]]:
    """Grow from ``seeds``; seed each leftover patch at its most central cell and grow again until none."""
    seeds = list(dict.fromkeys(int(s) for s in seeds))
    disks = graph.reach_disks(seeds, reach, limit)
    label = np.full(len(graph), -1, dtype=np.int64)
    first = 0
    while True:
        _grow(graph, max_size, seeds, disks, label, first)
        left = np.flatnonzero(label == -1)
        if not len(left):
            break
        new = _patch_centres(graph, left)
        first = len(seeds)
        seeds.extend(new)
        disks.extend(graph.reach_disks(new, reach, limit))
    # drop seeds that never grew (their seed cell was taken by another region first)
    used = np.unique(label)
    remap = np.full(len(seeds), -1, dtype=np.int64)
    remap[used] = np.arange(len(used))
    return remap[label], [seeds[r] for r in used], [disks[r] for r in used]


def _absorb_small(graph: LayerGraph, max_size: int, label: np.ndarray, seeds: list[int],
                  disks: list[dict[int, int]]) -> tuple[np.ndarray, list[int], list[dict[int, int]]]:
    """Dissolve divisions, smallest first, whose cells all fit into their neighbours (by the same
    shortest-path growth and size cap); returns the compacted labelling."""
    label = label.copy()
    k = len(seeds)
    size = np.bincount(label, minlength=k)
    alive = np.ones(k, dtype=bool)
    changed = True
    while changed and alive.sum() > 1:
        changed = False
        for r in np.argsort(np.where(alive, size, np.iinfo(np.int64).max), kind="stable"):
            r = int(r)
            if not alive[r] or size[r] >= max_size:
                break
            members = np.flatnonzero(label == r).tolist()
            label[members] = -1
            before = size.copy()
            size[r] = 0
            heap: list[tuple[int, int, int, int]] = []
            for c in members:
                for nb in graph.neighbours(c):
                    q = int(label[nb])
                    if q >= 0 and disks[q].get(c) == disks[q][nb] + 1:
                        heap.append((disks[q][c], int(size[q]), q, c))
            heapq.heapify(heap)
            if _grow_heap(graph, max_size, heap, disks, label, size) == len(members):
                alive[r] = False
                changed = True
                break
            label[members] = r          # undo
            size[:] = before
    used = np.flatnonzero(alive)
    remap = np.full(k, -1, dtype=np.int64)
    remap[used] = np.arange(len(used))
    return remap[label], [seeds[r] for r in used], [disks[r] for r in used]


def _patch_centres(graph: LayerGraph, left: np.ndarray) -> list[int]:
    """One seed per 4-connected patch of unassigned cells: the patch cell nearest the patch's centroid."""
    from scipy.sparse.csgraph import connected_components

    sub = graph.adj[left][:, left]
    k, comp = connected_components(sub, directed=False)
    out = []
    for c in range(k):
        members = left[comp == c]
        pts = graph.xy[members]
        out.append(int(members[int(np.argmin(((pts - pts.mean(axis=0)) ** 2).sum(axis=1)))]))
    return out


def _recentre(graph: LayerGraph, label: np.ndarray, k: int) -> list[int]:
    """Each region's cell nearest its centroid (Lloyd step; ties to the lower index)."""
    out = []
    for r in range(k):
        members = np.flatnonzero(label == r)
        pts = graph.xy[members]
        out.append(int(members[int(np.argmin(((pts - pts.mean(axis=0)) ** 2).sum(axis=1)))]))
    return out


def _divisions_from_labels(graph: LayerGraph, centre_of: np.ndarray, disks) -> tuple[Division, ...]:
    """Divisions from a per-cell centre index; ``disks`` maps centre -> {cell: distance}."""
    out = []
    for j in np.unique(centre_of):
        j = int(j)
        members = np.flatnonzero(centre_of == j)
        disk = disks[j]
        cost = int(sum(disk[int(i)] for i in members))
        out.append(Division(tuple(graph.cells[int(i)] for i in members), graph.cells[j], cost))
    out.sort(key=lambda d: (d.centre[1], d.centre[0]))
    return tuple(out)


def division_violations(graph: LayerGraph, divisions: Sequence[Division], reach: PlacementReach,
                        max_size: int) -> list[str]:
    """Why these divisions break the module's definition ([] when they do not)."""
    problems = []
    seen: dict[Cell, int] = {}
    for k, d in enumerate(divisions):
        for c in d.cells:
            if c in seen:
                problems.append(f"cell {c} in divisions {seen[c]} and {k}")
            seen[c] = k
        if not 1 <= d.size <= max_size:
            problems.append(f"division {k} has {d.size} cells, outside 1..{max_size}")
        if d.centre not in d.cells:
            problems.append(f"division {k}: centre {d.centre} is not one of its cells")
            continue
        idx = [int(graph.lookup(np.array([c[0]]), np.array([c[1]]))[0]) for c in d.cells]
        j = idx[d.cells.index(d.centre)]
        full = graph.distances([j])[0]
        sub = graph.adj[idx][:, idx]
        inside = dijkstra(sub, directed=False, indices=[idx.index(j)], unweighted=True)[0]
        for c, i, din in zip(d.cells, idx, inside):
            dx, dy = c[0] - d.centre[0], c[1] - d.centre[1]
            if dx * dx + dy * dy > reach.radius ** 2 + 1e-9:
                problems.append(f"division {k}: cell {c} is out of reach of centre {d.centre}")
            if din != full[i]:
                problems.append(f"division {k}: cell {c} has no shortest path to {d.centre} inside the division")
    missing = set(graph.cells) - set(seen)
    if missing:
        problems.append(f"{len(missing)} cell(s) in no division, e.g. {min(missing)}")
    return problems
