"""Smart scaffolding: temporary blocks that make a refused structure buildable bottom-up.

The paper's builder refuses "upside-down L" cells (§IV-A) and names smart
scaffolding as future work (§I, §VI). A scaffold is a set of extra blocks
such that the structure plus the scaffold passes the bottom-up rule
(`achievability`), together with an order in which the scaffold comes out
again once everything is built.

Support model (where the paper is silent): blocks that share a face hold
each other (a block set against a female face latches it; a block set
between two neighbours latches both), and scaffold blocks are *smart*: they
release their latches on command, so a scaffold block may come out even
with blocks set on it, as long as everything left still holds to the floor
through shared faces. A removal pulls the block along a free direction (up,
or sideways into an empty cell).

Choosing the scaffold:

* ``greedy``: bottom-up, join the lowest unsupported cell to the supported
  blocks by the cheapest *monotone* path (up or sideways, never down: the
  bottom-up rule's support paths) through empty cells, 0-1 BFS; repeat.
* ``columns``: a column under every hanging cell, so each is set down on a block
  as usual (the robot sets blocks sideways only where a stance lines up with the face).
* ``falsework``: a column under every block with nothing below it, overhangs the
  rule accepts included, so no block is set sideways (as under an arch).
* ``milp``: fewest scaffold blocks as a support arborescence on HiGHS via
  cvxpy. Every occupied cell that is not already supported takes exactly one
  parent: the cell below it or an in-layer neighbour, itself occupied; layer
  labels forbid in-layer cycles (Miller-Tucker-Zemlin), so a solution is
  exactly a structure the bottom-up rule accepts. Candidates are the empty
  cells of the bounding box (and one column around it) within
  `CANDIDATE_REACH` columns of an unsupported cell and not above the highest
  one, plus the greedy's cells, so the MILP is never worse than the greedy;
  "optimal" and the gap are among those candidates. Cells in a closed cavity,
  or shut in on every side a block could be pulled out along, are never
  candidates (nor greedy path cells). Time-limited.

Both results are proven with `supported_mask` on structure + scaffold, and
the removal order is replayed with a face-connectivity check after every
removal. The lower bound `monotone_bound` is provable: a support path to an
unsupported cell crosses at least as many empty cells as its cheapest
monotone path, so no scaffold is smaller than the largest of those.

A part of the structure that touches no block reaching the floor (a
*floating* part, e.g. tower's centre pillar, thor's hammer) can never stand
once the scaffold is gone: it is refused, or with ``props`` the blocks that
hold it stay for good and are reported as props.
"""

from __future__ import annotations

import math
import time
from collections import deque
from collections.abc import Collection, Iterable, Iterator
from dataclasses import dataclass

import numpy as np
from scipy import ndimage, sparse

from ..errors import InvalidInputError, SolverError, UnachievableStructureError
from ..lattice import Cell, Structure
from .achievability import supported_mask, unsupported_cells
from .milp import solve_milp
from .stairs import stairs_for

METHODS = ("milp", "greedy", "columns", "falsework")
CANDIDATE_REACH = 2
"""Columns (Chebyshev) around an unsupported cell where the MILP may put scaffold."""
DEFAULT_MILP_MAX_NODES = 6_000
"""Above this many MILP cells ``milp`` falls back to ``greedy`` (status says so)."""

_SIDES = ((1, 0, 0), (-1, 0, 0), (0, 1, 0), (0, -1, 0))
PULLS = ((0, 0, 1), *_SIDES)
"""Directions a scaffold block may be pulled out along: up first, then sideways."""
_SIX = ndimage.generate_binary_structure(3, 1)
_PULL_WORDS = {"up": "pulled out upwards", "any": "pulled out up or sideways"}


class FloatingStructureError(UnachievableStructureError):
    """Blocks that touch no block reaching the floor: no scaffold can be taken from under them."""

    def __init__(self, cells: Iterable[Cell], name: str = "structure"):
        self.cells = tuple(cells)
        shown = ", ".join(str(list(c)) for c in self.cells[:3])
        Exception.__init__(
            self, f"{name}: {len(self.cells)} block(s) touch no block that reaches the floor ({shown}"
                  f"{' ...' if len(self.cells) > 3 else ''}); they fall once a scaffold is taken away "
                  f"(props, --props, would keep blocks that hold them)")


class ScaffoldError(UnachievableStructureError):
    """A scaffold that cannot be taken out again (a block with no free side left)."""

    def __init__(self, message: str, cells: Iterable[Cell] = ()):
        self.cells = tuple(cells)
        Exception.__init__(self, message)


class _TooLarge(Exception):
    """The MILP would be too large; the greedy method is used instead."""


@dataclass(frozen=True)
class Scaffold:
    """Temporary blocks for ``structure``.

    ``cells``: the scaffold, bottom-up (z, y, x); ``removal``: the order they come out, each with
    the direction it is pulled (a unit offset); ``props``: scaffold cells that stay for good
    (they hold a floating part; only with ``props=True``). ``lower_bound``: blocks no scaffold
    can do without (`monotone_bound`); ``gap``: relative gap of the MILP among its candidates
    (0 proven optimal, None for the other methods)."""

    cells: tuple[Cell, ...]
    removal: tuple[tuple[Cell, Cell], ...]
    props: tuple[Cell, ...]
    method: str
    status: str
    lower_bound: int
    gap: float | None
    solve_s: float

    def __len__(self) -> int:
        return len(self.cells)

    def with_structure(self, structure: Structure) -> Structure:
        """``structure`` plus every scaffold block: what is built before the removals."""
        return structure.add(*self.cells) if self.cells else structure

    def final(self, structure: Structure) -> Structure:
        """What stands at the end: ``structure`` plus the props."""
        return structure.add(*self.props) if self.props else structure

    def to_dict(self) -> dict:
        return {"blocks": len(self.cells), "temporary": len(self.cells) - len(self.props),
                "props": [list(c) for c in self.props], "cells": [list(c) for c in self.cells],
                "removal": [{"cell": list(c), "pull": list(d)} for c, d in self.removal],
                "method": self.method, "status": self.status, "lower_bound": self.lower_bound,
                "gap": self.gap, "solve_s": round(self.solve_s, 4)}


# ---- geometry -----------------------------------------------------------------------------------
def floating_cells(structure: Structure) -> tuple[Cell, ...]:
    """Cells of the parts that share no face chain with a layer-0 block, sorted (z, y, x)."""
    return _sorted(_cells_of(structure, ~_grounded(structure.grid, structure.origin)))


def _grounded(grid: np.ndarray, origin: Cell) -> np.ndarray:
    """True where a block holds to the floor through shared faces."""
    labels, _ = ndimage.label(grid, structure=_SIX)
    if origin[2] != 0:
        return np.zeros_like(grid)
    keep = np.zeros(labels.max() + 1, dtype=bool)
    keep[np.unique(labels[:, :, 0])] = True
    keep[0] = False
    return keep[labels]


def _cells_of(structure: Structure, mask: np.ndarray) -> list[Cell]:
    o = np.asarray(structure.origin)
    return [tuple(int(v) for v in c) for c in np.argwhere(structure.grid & mask) + o]


def _sorted(cells: Iterable[Cell]) -> tuple[Cell, ...]:
    return tuple(sorted(cells, key=lambda c: (c[2], c[1], c[0])))


def _box(structure: Structure) -> tuple[Cell, Cell]:
    """Where scaffold may go: the bounding box and one column around it, from the floor up."""
    lo, hi = structure.bounding_box
    return (lo[0] - 1, lo[1] - 1, 0), (hi[0] + 1, hi[1] + 1, hi[2])


def _inside(c: Cell, box: tuple[Cell, Cell]) -> bool:
    lo, hi = box
    return all(lo[i] <= c[i] <= hi[i] for i in range(3))


def monotone_paths(structure: Structure, forbidden: Collection[Cell] = ()
                   ) -> tuple[dict[Cell, int], dict[Cell, Cell | None]]:
    """0-1 BFS over the bounding box: for each cell, the fewest empty cells on a path from a
    supported block (or the floor) that only goes up or sideways, never through a ``forbidden``
    empty cell; and each cell's predecessor."""
    box = _box(structure)
    occupied = set(structure.cells)
    ok = supported_mask(structure)
    sources = _cells_of(structure, ok)
    dist: dict[Cell, int] = {c: 0 for c in sources}
    prev: dict[Cell, Cell | None] = {c: None for c in sources}
    queue: deque[Cell] = deque(sources)
    lo, hi = box
    for x in range(lo[0], hi[0] + 1):                       # the floor supports layer 0
        for y in range(lo[1], hi[1] + 1):
            c = (x, y, 0)
            if c not in dist and c not in forbidden:
                dist[c], prev[c] = (0 if c in occupied else 1), None
                (queue.appendleft if c in occupied else queue.append)(c)
    while queue:
        c = queue.popleft()
        for d in PULLS:
            n = (c[0] + d[0], c[1] + d[1], c[2] + d[2])
            if not _inside(n, box) or n in forbidden:
                continue
            w = 0 if n in occupied else 1
            if dist[c] + w < dist.get(n, 1 << 30):
                dist[n], prev[n] = dist[c] + w, c
                (queue.appendleft if w == 0 else queue.append)(n)
    return dist, prev


def _shut_in(structure: Structure) -> set[Cell]:
    """Empty cells a scaffold block could never be pulled out of: in a closed cavity of the
    structure (no way through empty cells to the air around it, `_open_air`), or with a block
    of the structure above and on all four sides."""
    occupied = set(structure.cells)
    air = _open_air(occupied)
    (x0, y0, _), (x1, y1, z1) = structure.bounding_box
    cavity = {c for x in range(x0, x1 + 1) for y in range(y0, y1 + 1) for z in range(z1 + 1)
              if (c := (x, y, z)) not in occupied and not air(c)}
    return cavity | {n for c in occupied for d in PULLS
                     if (n := (c[0] - d[0], c[1] - d[1], c[2] - d[2])) not in occupied and n[2] >= 0
                     and all((n[0] + e[0], n[1] + e[1], n[2] + e[2]) in occupied for e in PULLS)}


def _under(structure: Structure) -> set[Cell]:
    """Empty cells right under a block of the structure: a scaffold block there could only be
    pulled out sideways."""
    occupied = set(structure.cells)
    return {b for x, y, z in occupied if z > 0 and (b := (x, y, z - 1)) not in occupied}


def monotone_bound(structure: Structure) -> int:
    """A lower bound on any scaffold: the largest, over unsupported cells, of the fewest empty
    cells a monotone (up or sideways) path from the supported blocks must cross to reach it."""
    bad = unsupported_cells(structure)
    if not bad:
        return 0
    dist, _ = monotone_paths(structure)
    return max(dist[c] for c in bad)


# ---- choosing the scaffold ----------------------------------------------------------------------
def greedy_scaffold(structure: Structure, pulls: str = "any") -> set[Cell]:
    """The lowest unsupported cell joined by its cheapest monotone path, until none is left."""
    added: set[Cell] = set()
    current = structure
    forbidden = _under(structure) if pulls == "up" else _shut_in(structure)
    while bad := unsupported_cells(current):
        dist, prev = monotone_paths(current, forbidden)
        reached = [c for c in bad if c in dist]
        if not reached:
            raise ScaffoldError(f"no scaffold {_PULL_WORDS[pulls]} reaches {list(bad[0])}", bad)
        path = _empty_on_path(min(reached, key=lambda c: (dist[c], c[2], c[1], c[0])), prev, current)
        added.update(path)
        current = current.add(*path)
    return added


def _empty_on_path(target: Cell, prev: dict[Cell, Cell | None], structure: Structure) -> list[Cell]:
    """The empty cells on the `monotone_paths` path that ends at ``target``."""
    path, c = [], target
    while c is not None:
        if c not in structure:
            path.append(c)
        c = prev[c]
    return path


def column_scaffold(structure: Structure, *, every: bool = False) -> set[Cell]:
    """A column under every unsupported cell that has nothing below it, down to the first block
    or the floor: every hanging cell is then set down on the block under it, as the paper's
    builder sets blocks, and only the scaffold comes out sideways. ``every``: under every block
    with nothing below it, overhangs the bottom-up rule accepts included (falsework, as under
    an arch being built), so that no block is set sideways but above a cell deep in a slot of
    the structure, where each column ends (`_above_slots`)."""
    occupied = set(structure.cells)
    if every:
        return {c for cell in structure.cells for c in _above_slots(_column_under(cell, occupied), occupied)}
    return {c for cell in unsupported_cells(structure) for c in _column_under(cell, occupied)}


def _column_under(cell: Cell, occupied: Collection[Cell]) -> list[Cell]:
    """The empty cells under ``cell``, down to the first block or the floor."""
    x, y, z = cell
    out = []
    for k in range(z - 1, -1, -1):
        if (x, y, k) in occupied:
            break
        out.append((x, y, k))
    return out


def _above_slots(column: list[Cell], occupied: Collection[Cell]) -> list[Cell]:
    """The cells of ``column`` (top down, `_column_under`) above its highest cell deep in a slot
    of the structure: blocks of it on two opposite sides, and the slot going on past both others."""
    def slot(c: Cell, side: Cell) -> bool:
        return all((c[0] + s * side[0], c[1] + s * side[1], c[2]) in occupied for s in (1, -1))

    for k, c in enumerate(column):
        for side, along in (((1, 0, 0), (0, 1, 0)), ((0, 1, 0), (1, 0, 0))):
            if all(slot((c[0] + s * along[0], c[1] + s * along[1], c[2]), side) for s in (0, 1, -1)):
                return column[:k]
    return column


def _falsework(structure: Structure, pulls: str) -> set[Cell]:
    """`column_scaffold` with ``every``, less the columns the bottom-up rule does not need that
    could not come out again (in a closed cavity): dropped until the rest can. Such a column
    also ends above a cell deep in a slot of the structure (blocks of it on two opposite sides,
    the slot going on past both others): a block there comes out only along the slot or up the
    shaft the column leaves under the block it held, where no gripper reaches (the temple's
    pediment); the block above it is set sideways instead."""
    needed = column_scaffold(structure)
    cells = needed | column_scaffold(structure, every=True)
    while True:
        try:
            removal_order(structure, cells, pulls=pulls)
            return cells
        except ScaffoldError as exc:
            stuck = {c[:2] for c in exc.cells}
            drop = {c for c in cells - needed if c[:2] in stuck}
            if not drop:
                raise
            cells -= drop


def milp_scaffold(structure: Structure, *, pulls: str = "any", time_limit: float = 10.0,
                  mip_rel_gap: float = 0.0, max_nodes: int = DEFAULT_MILP_MAX_NODES):
    """Fewest scaffold blocks (module docstring); returns (cells, MilpResult). Raises `_TooLarge`
    when the MILP would have more than ``max_nodes`` cells."""
    import cvxpy as cp

    bad = unsupported_cells(structure)
    box = _box(structure)
    top = max(c[2] for c in bad)
    fixed = set(_cells_of(structure, supported_mask(structure)))       # supported already: sources
    occupied = set(structure.cells)
    cols = {(c[0] + dx, c[1] + dy) for c in bad for dx in range(-CANDIDATE_REACH, CANDIDATE_REACH + 1)
            for dy in range(-CANDIDATE_REACH, CANDIDATE_REACH + 1)}
    forbidden = _under(structure) if pulls == "up" else _shut_in(structure)
    cand = {(x, y, z) for x, y in cols for z in range(top + 1)
            if (x, y, z) not in occupied and (x, y, z) not in forbidden and _inside((x, y, z), box)}
    cand = sorted(cand | greedy_scaffold(structure, pulls))     # never worse than the greedy
    nodes = list(bad) + cand
    if len(nodes) > max_nodes:
        raise _TooLarge(len(nodes))
    index = {c: i for i, c in enumerate(nodes)}
    n, nb = len(nodes), len(bad)
    arcs = [(p, c) for c in nodes for d in ((0, 0, -1), *_SIDES)
            if (p := (c[0] + d[0], c[1] + d[1], c[2] + d[2])) in index or p in fixed]
    floor = [index[c] for c in nodes if c[2] == 0]
    child = np.array([index[c] for _, c in arcs])
    parent = np.array([index.get(p, -1) for p, _ in arcs])
    occ = cp.Variable(len(cand), boolean=True)          # node nb + i is candidate i
    a = cp.Variable(len(arcs), boolean=True)
    label = cp.Variable(n)
    k = np.arange(len(arcs))
    into = sparse.csr_matrix((np.ones(len(arcs)), (child, k)), shape=(n, len(arcs)))
    pick = sparse.csr_matrix((np.ones(len(cand)), (np.arange(nb, n), np.arange(len(cand)))), shape=(n, len(cand)))
    parents = into @ a
    if floor:
        f = cp.Variable(len(floor), boolean=True)
        parents = parents + sparse.csr_matrix((np.ones(len(floor)), (floor, np.arange(len(floor)))),
                                              shape=(n, len(floor))) @ f
    rhs = np.r_[np.ones(nb), np.zeros(len(cand))]
    cons = [parents == rhs + pick @ occ, label >= 0, label <= n]
    from_cand = np.flatnonzero(parent >= nb)              # an arc needs its parent there
    if from_cand.size:
        sel = sparse.csr_matrix((np.ones(from_cand.size), (np.arange(from_cand.size), from_cand)),
                                shape=(from_cand.size, len(arcs)))
        cons.append(sel @ a <= occ[parent[from_cand] - nb])
    flat = np.flatnonzero((parent >= 0) & (np.array([p[2] == c[2] for p, c in arcs])))
    if flat.size:                                          # in-layer arcs: labels rise along them
        rows = np.arange(flat.size)
        up = sparse.csr_matrix((np.r_[np.ones(flat.size), -np.ones(flat.size)],
                                (np.r_[rows, rows], np.r_[child[flat], parent[flat]])), shape=(flat.size, n))
        sel = sparse.csr_matrix((np.ones(flat.size), (rows, flat)), shape=(flat.size, len(arcs)))
        cons.append(up @ label >= 1 - (n + 1) * (1 - sel @ a))
    prob = cp.Problem(cp.Minimize(cp.sum(occ)), cons)
    res = solve_milp(prob, time_limit=time_limit, mip_rel_gap=mip_rel_gap, name="scaffold MILP")
    chosen = {c for c, v in zip(cand, np.asarray(occ.value).ravel()) if v > 0.5}
    return chosen, res


def removal_order(structure: Structure, scaffold: Iterable[Cell], *, pulls: str = "any"
                  ) -> tuple[tuple[Cell, Cell], ...]:
    """The order the scaffold comes out (highest first), each with its pull direction (a unit
    offset into a cell that is empty at that moment and open to the outside, not a closed
    cavity), such that after every removal each block left holds to the floor through shared
    faces. Raises `ScaffoldError` when some block cannot go."""
    left = set(scaffold)
    standing = set(structure.cells) | left
    out: list[tuple[Cell, Cell]] = []
    while left:
        c, pull = next(removable(standing, sorted(left, key=lambda c: (-c[2], c[1], c[0])), pulls=pulls),
                       (None, None))
        if c is None:
            first = list(_sorted(left)[0])
            raise ScaffoldError(f"{len(left)} scaffold block(s) cannot be {_PULL_WORDS[pulls]} into the open "
                                f"without something falling, first {first}", _sorted(left))
        left.discard(c)
        standing.discard(c)
        out.append((c, pull))
    return tuple(out)


def removable(standing: Collection[Cell], candidates: Iterable[Cell], *, pulls: str = "any"
              ) -> Iterator[tuple[Cell, Cell]]:
    """The ``candidates`` (scaffold blocks among ``standing``) that may come out now, in the order
    given, each with its first free pull (`removal_order`'s rule: into the open air, and every
    block left still holds to the floor)."""
    standing = set(standing)
    air = _open_air(standing)
    ways = PULLS if pulls == "any" else PULLS[:1]
    for c in candidates:
        pull = next((d for d in ways if air((c[0] + d[0], c[1] + d[1], c[2] + d[2]))), None)
        if pull is not None and _all_grounded(standing - {c}):
            yield c, pull


def _open_air(standing: set[Cell]):
    """A test: is this cell empty and joined through empty cells to the air around ``standing``
    (anything beyond its bounding box, or above it)?"""
    s = Structure.from_cells(standing)
    o = np.asarray(s.origin) - (1, 1, 0)
    grid = np.zeros(np.asarray(s.grid.shape) + (2, 2, 1), dtype=bool)
    grid[1:-1, 1:-1, :-1] = s.grid
    labels, _ = ndimage.label(~grid, structure=_SIX)
    rim = np.unique(np.concatenate([labels[0].ravel(), labels[-1].ravel(), labels[:, 0].ravel(),
                                    labels[:, -1].ravel(), labels[:, :, -1].ravel()]))
    outside = np.isin(labels, rim[rim > 0])

    def air(c: Cell) -> bool:
        i, j, k = c[0] - o[0], c[1] - o[1], c[2] - o[2]
        if k < 0:
            return False
        if not (0 <= i < grid.shape[0] and 0 <= j < grid.shape[1] and k < grid.shape[2]):
            return True
        return bool(outside[i, j, k])
    return air


def _all_grounded(cells: set[Cell]) -> bool:
    if not cells:
        return True
    s = Structure.from_cells(cells)
    return bool(_grounded(s.grid, s.origin)[s.grid].all())


def props_for(structure: Structure, *, columns: bool = False) -> set[Cell]:
    """Blocks that join each floating part to the rest for good, part after part: the cheapest
    monotone path from the supported blocks to a floating cell, or with ``columns`` a column
    under the part's lowest cell down to the first block or the floor (set down, not sideways)."""
    added: set[Cell] = set()
    current = structure
    while floating := floating_cells(current):
        if columns:
            path = _column_under(floating[0], set(current.cells))
        else:
            dist, prev = monotone_paths(current)
            path = _empty_on_path(min(floating, key=lambda c: (dist.get(c, 1 << 30), c[2], c[1], c[0])), prev,
                                  current)
        added.update(path)
        current = current.add(*path)
    return added


def plan_scaffold(structure: Structure, *, method: str = "milp", props: bool = False, pulls: str = "any",
                  stairs: int | None = None, stairs_step: int | None = None, time_limit: float = 10.0,
                  milp_max_nodes: int = DEFAULT_MILP_MAX_NODES, name: str = "structure") -> Scaffold:
    """Choose a scaffold for ``structure`` (empty when it is achievable) and its removal order.

    ``method``: ``"milp"`` (fewest blocks, time-limited, greedy above ``milp_max_nodes`` cells),
    ``"greedy"``, ``"columns"`` (`column_scaffold`: more blocks, no hanging cell set sideways) or
    ``"falsework"`` (a column under every block with nothing below it: no block set sideways).
    ``props``: join floating parts to the rest with blocks that stay (`props_for`) instead of
    refusing them. ``pulls``: ``"any"`` (default) pulls a block up where its top is free, else
    sideways; ``"up"`` puts no scaffold under a block of the structure, so every scaffold block
    comes out upwards (more blocks; hanging cells are then set against the scaffold sideways).
    ``stairs``: the carry climb (blocks; `navigation.worksite.carry_climb`): add stairs so that a
    robot carrying a block gets up every column (`stairs.stairs_for`), taken out with the rest;
    ``stairs_step``: the rise of each flight step (blocks, 1..``stairs``; default ``stairs``)."""
    if method not in METHODS:
        raise InvalidInputError(f"unknown scaffold method {method!r}; choose one of {', '.join(METHODS)}")
    if pulls not in _PULL_WORDS:
        raise InvalidInputError(f"unknown pulls {pulls!r}; choose one of {', '.join(_PULL_WORDS)}")
    if not (isinstance(time_limit, (int, float)) and math.isfinite(time_limit) and time_limit > 0):
        raise InvalidInputError(f"scaffold time limit must be a finite number of seconds > 0, got {time_limit!r}")
    if method in ("columns", "falsework") and pulls == "up":
        raise InvalidInputError("columns stand under blocks of the structure: they come out sideways, "
                                "not with pulls='up'")
    floating = floating_cells(structure)
    if floating and not props:
        raise FloatingStructureError(floating, name)
    t0 = time.perf_counter()
    kept = props_for(structure, columns=method in ("columns", "falsework")) if floating else set()
    permanent = structure.add(*kept) if kept else structure
    bound = monotone_bound(permanent)
    gap: float | None = None
    if bound == 0 and method != "falsework":
        cells, status = set(), "achievable"
    elif method == "greedy":
        cells, status = greedy_scaffold(permanent, pulls), "greedy"
    elif method == "columns":
        cells, status = column_scaffold(permanent), method
    elif method == "falsework":
        cells, status = _falsework(permanent, pulls), method
    else:
        try:
            cells, res = milp_scaffold(permanent, pulls=pulls, time_limit=time_limit, max_nodes=milp_max_nodes)
            status, gap = res.status, res.gap
        except _TooLarge:
            cells, status = greedy_scaffold(permanent, pulls), "greedy (too large for the MILP)"
        except SolverError as exc:           # infeasible among its candidates: the greedy looks further
            cells, status = greedy_scaffold(permanent, pulls), f"greedy (MILP: {exc})"
    if stairs is not None:
        cells |= stairs_for(permanent.add(*cells) if cells else permanent, climb=stairs,
                            step=stairs if stairs_step is None else stairs_step)
        status += " + stairs"
    built = permanent.add(*cells) if cells else permanent
    if unsupported_cells(built):                 # second route: the bottom-up checker itself
        raise ScaffoldError(f"{name}: the {method} scaffold leaves cells unsupported", unsupported_cells(built))
    removal = removal_order(permanent, cells, pulls=pulls)
    return Scaffold(_sorted(cells | kept), removal, _sorted(kept), method, status, bound, gap,
                    time.perf_counter() - t0)
