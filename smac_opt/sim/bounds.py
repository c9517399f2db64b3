"""A feed-aware lower bound on the makespan of any run of the executor (issue 13, DESIGN §7 "Throughput").

`lower_bound` returns the largest of three bounds, each valid for every plan
that builds a given set of cells on a given site, whatever the claim rule,
the hand-offs or the order:

(a) **work**: the robots' busy time, shared among them;
(b) **feed**: the operator and the pickers at the feeds, one block at a time;
(c) **critical path**: the tallest support chain, bottom-up.

The executor's rules the proofs use (`executor` module docstring). A fault
only adds work (a stopped robot still counts among the robots), so the bound
holds with faults too, with one corner case: a block the operator takes
back from a stopped robot and feeds again, after its feed had run dry, may
come sooner than ``feed_interval_s`` after the one before.

* a block moves only in a gripper: from a pick (from a feed or a hand-off
  cell) to a placement (for good or loose on a hand-off cell); a robot holds
  one block at a time; a pick and a placement each take ``h = engage_s +
  disengage_s``; a block is taken when its pick *ends*;
* a pick grips the top face of the block's cell with the bare free foot, a
  placement sets the held block's male face on an *attach* face that looks
  into the cell (the held block at the foot's tip), both from the robot's
  stance (its anchored foot's face); both are checked with the inverse
  kinematics, so the free foot's target is in the reachability map for that
  carry state (`kinematics.reachability`: every target the IK reaches; it
  ignores collisions, so it allows more, never less). While the robot holds
  a block its stance changes only by inching steps, each from the anchor to
  a target in the map for a carrying robot (block at the tip or at the base,
  either foot); an empty robot's steps are in the map without a block
  (`MoveSet.of_geometry`: both feet, block at the tip or the base);
* a stance is an exposed face of the floor or of a placed block, so at any
  moment a face of a floor cell or of a cell the plan builds (``cells``; the
  faces are taken whether exposed now or not: a superset);
* paper timing: a step costs ``step_s``, less ``disengage_s`` when its
  moving foot starts free; a foot becomes free only by a lift-off
  (``disengage_s``) or at the start of the run. So ``k >= 1`` steps of one
  carrying leg (pick to placement) or of a robot's first walk take at least
  ``k * step_s - disengage_s``: only the first free start goes unpaid.
  OMPL timing: a step costs its motion (>= 0) plus the navigator's engage and,
  if its foot was docked, its disengage; the same reasoning with
  ``step_s = engage + d`` and ``d = min(navigator's disengage, disengage_s)``;
* every task starts with an Update: a query to the home block and the reply,
  ``hop_latency_s`` per hop each way, from the block under the anchored
  foot; hops >= the Manhattan distance to the nearest home block. After a pick
  the robot's next task is that block's placement, so its Update is asked
  from the pick stance. Only that Update is counted (the others are >= 0);
* the operator sets a block down at a feed (on the floor, cell ``(x, y, 0)``)
  no earlier than ``feed_interval_s`` after the start and after the last one
  set there, and only once that one is taken;
* a block, placed for good or handed off, is set against a face of the floor,
  of the ground (z < 0) or of a placed block: the executor starts the
  placement only after that block's placement ended (and a run that never
  places it does not finish), so the attach block is a cell the plan builds.

**The relaxed carrying graph.** Nodes: a cell holding the block loose (or
placed: a feed, a cell the plan builds, or a cell a held block can be set
into against the ground or a built cell) and "held at stance s" (twice:
before and after the leg's first step). Edges: pick ``cell -> held(s)`` costing ``h + U(s)`` (U: the Update
of the placement that follows, from s); placement ``held(s) -> cell``
costing ``h``; carried step ``held(s) -> held(s')`` costing ``step_s -
disengage_s`` for the first of a leg, ``step_s`` after it. Every block's
real life from its feed to its cell, hand-offs included, is a walk in this
graph that costs no more than the robot time it took, so ``D(f, c)``, the
shortest path (Dijkstra) from feed f's cell to cell c, is a lower bound on
the busy robot time that block costs. This is the issue's "minimise over
hand-offs and steps" done exactly: a hand-off is a placement plus a pick
(``2 h`` plus an Update), a step moves the block only as the map allows (at
most 7.3 cells for the paper's robot), a pick-and-place pair at most the
pick reach plus the placement reach, and the graph also knows which stances
exist.

(a) **Work.** A robot's picks, placements, Updates, steps and lift-offs are
disjoint intervals of its time, all within the makespan M, so
``R * M >= sum over cells c of min_f D(f, c)``. The walks back count too:
take any potential phi on stances that changes by at most 1 along a step
(here the fewest steps to a stance gripping a feed, capped at L, in the
step graph made symmetric). Over a robot's life phi changes by
``phi(end) - phi(start)``, its carried steps change it by some C and its
empty steps by the rest, so it makes at least ``C + phi(start) - phi(end)
>= C + phi(start) - L`` empty steps. Summed over the robots, with every step priced
``step_s`` and one ``disengage_s`` given back per robot (a free start not
paid by a lift-off): ``R * M >= sum_c D_phi(c) + step_s * (sum_r phi(start_r)
- R * L) - R * disengage_s``, where ``D_phi`` is the shortest path from the
feeds with a carried step from s to s' priced ``step_s * (1 + phi(s') -
phi(s)) >= 0``: a block carried outward is paid again by the robot walking
back. Every cap L gives a bound; (a) is the largest over a few caps (0, 1,
2, 3, 5, 8, ... and the largest phi; L = 0: no walk back).

(b) **Feed.** Let pick j at feed k end at ``t_j`` and block j be set down at
``s_j``: ``s_1 >= I`` (the feed interval), ``s_{j+1} >= max(t_j, s_j + I)``,
``t_j >= s_j + h``, and the first pick cannot start before a robot reached a
stance that grips the feed: ``t_1 >= max(I, A_k) + h``, where ``A_k`` is
the least ``A(g)`` over stances g gripping the feed, ``A(g)`` the fewest
steps from any robot's start to g (in the relaxed graph of steps with or
without a block: the robot may have carried one from another feed), priced
as above, plus that robot's first Update. With
one robot, picks j and j + 1 are also separated by the placement of block j
and its Update: ``t_{j+1} >= t_j + 2 h + min U``. The last block picked at
feed k is then still carried and placed: ``r_k = min_c D(k, c) - h`` more.
So the j-th block through feed k cannot be placed before ``V(k, j)``, the
recursion's value plus ``r_k`` (for j = 1 also not before ``min_c E_k(c)``,
below). In any run feed k serves ``n_k`` blocks,
``sum n_k = n`` (every block comes through a feed), and
``M >= max_k V(k, n_k) >= the n-th smallest of all V(k, j)``: the first
``n_k`` values of each feed are n values, none above that maximum. This is
the best split over the feeds, for any assignment of blocks to feeds.

(c) **Critical path.** A block from feed k is picked from some stance g
no sooner than ``max(I, A(g))``, so it cannot be placed at c before
``E_k(c)``: the shortest path from a source linked to each held(g) by
``max(I, A(g)) + h + U(g)``. Nor before ``h`` after the block it is set
against (``E(c) = min_k E_k(c)``). So its placement ends at ``T(c) >= max(E(c), min over neighbours a
of T(a) + h)`` (cells on layer 0 may be set on the floor: ``T(c) >= E(c)``);
the least solution of these inequalities is a Dijkstra-like sweep, and by
induction over the real placement order every real placement ends after
its ``T``. ``M >= max_c T(c)``. On the pyramid it is the top's five layers
after the first block's arrival; it binds for tall, thin structures.

What is *not* counted (so the bound stays valid, not tight): robots in each
other's way, waiting for supports, walks without a block beyond what the
potential forces, Updates before picks and moves, the network's real
(longer) routes, failed steps, and the order the plan imposes. The largest
slack is the reach: a step or a grip may go anywhere the inverse kinematics
reaches with the structure and the floor ignored. For the paper's robot that
is 3 columns between top faces (as real steps and the planner's divisions),
but 4-5 columns to a side face and 6-7 cells straight up, and every face of
a cell to build counts as a stance, exposed or not (real runs step at most
3 cells). A map that knew the floor and the blocks would tighten (a).
"""

from __future__ import annotations

import heapq
import logging
import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from functools import lru_cache
from typing import TYPE_CHECKING

import numpy as np
from scipy.sparse import coo_matrix, csr_matrix
from scipy.sparse.csgraph import dijkstra, shortest_path

from ..design.geometry import InchwormGeometry
from ..kinematics.docking import Carry, Dock, Foot
from ..kinematics.reachability import RelativeFace, reachability_map, to_absolute
from ..lattice import DIRECTIONS, Cell, Direction, Face
from ..navigation.navigator import PAPER_DISENGAGE_S, PAPER_ENGAGE_S
from ..site import Site

if TYPE_CHECKING:
    from .executor import SimConfig

log = logging.getLogger(__name__)

COMPONENTS = ("work", "feed", "critical_path")
"""The bound's components, in the order `LowerBound` lists them."""


@dataclass(frozen=True)
class LowerBound:
    """The feed-aware lower bound on a run's makespan (s) and its three components (module
    docstring): ``work_s`` (a), ``feed_s`` (b), ``critical_path_s`` (c); ``binding`` names the
    largest, ``total_s`` is its value. ``blocks``, ``robots``, ``feeds``: what it was computed for."""

    work_s: float
    feed_s: float
    critical_path_s: float
    blocks: int
    robots: int
    feeds: int

    @property
    def total_s(self) -> float:
        return max(self.work_s, self.feed_s, self.critical_path_s)

    @property
    def binding(self) -> str:
        values = (self.work_s, self.feed_s, self.critical_path_s)
        return COMPONENTS[int(np.argmax(values))]

    def to_dict(self) -> dict:
        return {"total_s": self.total_s, "binding": self.binding, "work_s": self.work_s, "feed_s": self.feed_s,
                "critical_path_s": self.critical_path_s, "blocks": self.blocks, "robots": self.robots,
                "feeds": self.feeds}


@dataclass(frozen=True)
class MoveSet:
    """What an anchored robot can reach, as relative faces in the canonical frame of
    `kinematics.reachability` (anchor: +z face of cell (0, 0, 0), yaw 0): ``pick`` the faces a
    bare free foot can dock on (a pick grips the block's top face), ``place`` the attach faces a
    held block can be set on, ``carry`` the targets of a step with a block (at the tip or the
    base), ``empty`` those of a step without one. `of_geometry` takes them from the robot's
    reachability maps (both feet); tests may give small ones."""

    pick: frozenset[RelativeFace]
    place: frozenset[RelativeFace]
    carry: frozenset[RelativeFace]
    empty: frozenset[RelativeFace]

    @classmethod
    def of_geometry(cls, geometry: InchwormGeometry | None = None) -> MoveSet:
        return _moves_of(InchwormGeometry.paper() if geometry is None else geometry)

    def turned(self, which: str) -> dict[Direction, np.ndarray]:
        """For each anchor direction, the relation ``which`` as absolute rows (dx, dy, dz, direction)
        from the anchor's cell (a yaw-0 dock, as the executor docks every foot)."""
        return _turned(self, which)


@lru_cache(maxsize=8)
def _moves_of(geometry: InchwormGeometry) -> MoveSet:
    def targets(carry: Carry) -> frozenset[RelativeFace]:
        return frozenset(s.target for foot in Foot for s in reachability_map(geometry, carry, base_foot=foot).steps)
    return MoveSet(pick=targets(Carry.NONE), place=targets(Carry.TIP),
                   carry=targets(Carry.TIP) | targets(Carry.BASE), empty=targets(Carry.NONE))


@lru_cache(maxsize=64)
def _turned(moves: MoveSet, which: str) -> dict[Direction, np.ndarray]:
    out = {}
    for d in DIRECTIONS:
        anchor = Dock(Face((0, 0, 0), d), 0)
        rows = sorted({(*to_absolute(t, anchor).cell, int(to_absolute(t, anchor).direction))
                       for t in getattr(moves, which)})
        out[d] = np.array(rows, dtype=np.int64).reshape(-1, 4)
    return out


@dataclass(frozen=True)
class _Timing:
    handle: float        # h: a pick or a placement
    step: float          # a carried (or empty) step after the first of a leg
    discount: float      # the first step of a leg costs step - discount
    hop: float           # one hop of an Update, one way
    interval: float      # the operator's feed interval

    @classmethod
    def of(cls, c: SimConfig) -> _Timing:
        if c.timing == "paper":
            step, discount = c.step_s, c.disengage_s
        else:  # the navigator's gripper times (today its defaults), or the config's if smaller
            d = min(PAPER_DISENGAGE_S, c.disengage_s)
            step, discount = min(PAPER_ENGAGE_S, c.engage_s) + d, d
        return cls(c.engage_s + c.disengage_s, step, discount, c.network.hop_latency_s, c.feed_interval_s)

    def walk(self, steps) -> np.ndarray:
        """Least time of ``steps`` steps starting with a free foot (0 for none)."""
        steps = np.asarray(steps, dtype=float)
        return np.where(steps > 0, steps * self.step - self.discount, 0.0)


_BASE = 1 << 10


def _keys(xyz: np.ndarray, d: np.ndarray | None = None) -> np.ndarray:
    """Integer keys of cells (and faces, with a direction 0..5); coordinates within +-512."""
    x, y, z = (xyz[..., k].astype(np.int64) + _BASE // 2 for k in range(3))
    key = (x * _BASE + y) * _BASE + z
    return key if d is None else key * 6 + d.astype(np.int64)


def _unique(keys: np.ndarray) -> np.ndarray:
    """The sorted distinct values of the integer array ``keys``: `np.unique` by a sort. numpy 2's
    hash-based `np.unique` is many times slower on large integer arrays (numpy issue 31969;
    measured here: 8.1 s against 0.22 s on 19 million keys, 12 of the 27 s of the graph of a
    11,324-block pyramid)."""
    out = np.sort(keys, axis=None)
    return out[np.concatenate([[True], out[1:] != out[:-1]])] if len(out) else out


def _lookup(sorted_keys: np.ndarray, keys: np.ndarray) -> np.ndarray:
    """Index of each key in ``sorted_keys``, -1 where absent."""
    pos = np.searchsorted(sorted_keys, keys)
    pos = np.minimum(pos, len(sorted_keys) - 1)
    return np.where(sorted_keys[pos] == keys, pos, -1)


class _Graph:
    """The relaxed stance and carrying graphs of a site and a set of cells (module docstring)."""

    def __init__(self, cells: Sequence[Cell], site: Site, moves: MoveSet, timing: _Timing):
        self.timing = timing
        fl = site.floor
        stances = [(x, y, -1, int(Direction.PZ)) for x, y in fl.columns()]
        stances += [(*c, int(d)) for c in cells for d in DIRECTIONS if not (d is Direction.NZ and c[2] == 0)]
        st = np.array(sorted(set(stances)), dtype=np.int64).reshape(-1, 4)
        self.stances = st
        self.stance_keys = _keys(st[:, :3], st[:, 3])
        order = np.argsort(self.stance_keys)
        self.stances, self.stance_keys = st[order], self.stance_keys[order]
        ns = len(self.stances)
        homes = np.array(site.homes, dtype=np.int64).reshape(-1, 3)
        hops = np.abs(self.stances[:, None, :3] - homes[None, :, :]).sum(axis=2).min(axis=1)
        self.update = 2.0 * timing.hop * hops                         # U(s)
        by_dir = {d: np.flatnonzero(self.stances[:, 3] == int(d)) for d in DIRECTIONS}
        solid = _unique(_keys(np.array([(x, y, -1) for x, y in fl.columns()] + list(cells), np.int64)))

        def related(which: str):
            """(stance index, target stance index) of every step of relation ``which`` between stances."""
            rows = moves.turned(which)
            src, tgt = [], []
            for d, idx in by_dir.items():
                rel = rows[d]
                if not len(idx) or not len(rel):
                    continue
                xyz = self.stances[idx, None, :3] + rel[None, :, :3]
                found = _lookup(self.stance_keys, _keys(xyz, np.broadcast_to(rel[None, :, 3], xyz.shape[:2])))
                keep = found >= 0
                src.append(np.broadcast_to(idx[:, None], keep.shape)[keep].astype(np.int32))
                tgt.append(found[keep].astype(np.int32))
            if not src:
                return np.zeros(0, np.int32), np.zeros(0, np.int32)
            return np.concatenate(src), np.concatenate(tgt)

        # a pick grips a +z face: the block's cell is that face's
        ps, pk = [], []
        for d, r in moves.turned("pick").items():
            r = r[r[:, 3] == int(Direction.PZ)]
            idx = by_dir[d]
            if len(idx) and len(r):
                ps.append(np.repeat(idx, len(r)))
                pk.append(_keys(self.stances[idx, None, :3] + r[None, :, :3]).reshape(-1))
        ps = np.concatenate(ps) if ps else np.zeros(0, np.int64)
        pk = np.concatenate(pk) if pk else np.zeros(0, np.int64)
        # a placement fills the cell the attach face looks into; the attach face is the floor's, the
        # ground's (z < 0) or a built cell's (the executor waits for it to be placed, hand-offs too)
        qs, qk = [], []
        for d, r in moves.turned("place").items():
            idx = by_dir[d]
            if not (len(idx) and len(r)):
                continue
            vec = np.array([DIRECTIONS[k].vector for k in r[:, 3]], dtype=np.int64).reshape(-1, 3)
            attach = self.stances[idx, None, :3] + r[None, :, :3]
            ok = (attach[..., 2] < 0) | (_lookup(solid, _keys(attach)) >= 0)
            key = _keys(attach + vec[None, :, :])
            pair = _unique(np.broadcast_to(idx[:, None], ok.shape)[ok].astype(np.int64) * (1 << 34) + key[ok])
            qs.append(pair >> 34)
            qk.append(pair & ((1 << 34) - 1))
        qs = np.concatenate(qs) if qs else np.zeros(0, np.int64)
        qk = np.concatenate(qk) if qk else np.zeros(0, np.int64)
        feeds = np.array([(x, y, 0) for x, y in site.feeds], dtype=np.int64).reshape(-1, 3)
        cell_keys = _unique(np.concatenate([qk, _keys(feeds), _keys(np.array(cells, np.int64).reshape(-1, 3))]))
        self.cell_keys = cell_keys
        nc = len(cell_keys)
        self.feed_nodes = _lookup(cell_keys, _keys(feeds))
        # nodes: cells [0, nc), held before the first step [nc, nc + ns), held after it [nc + ns, nc + 2 ns)
        h0, h1 = nc, nc + ns
        pc = _lookup(cell_keys, pk)
        keep = pc >= 0
        pick_src, pick_dst = pc[keep], h0 + ps[keep]
        qc = _lookup(cell_keys, qk)
        place_s, place_c = qs[qc >= 0], qc[qc >= 0]
        cs, ct = related("carry")
        t = timing
        # node ids fit int32 (scipy's own index type): half the memory of int64 on the carry
        # edges, which are most of it (66 million at 11,324 blocks)
        src = np.concatenate([pick_src, h0 + place_s, h1 + place_s, h0 + cs, h1 + cs], dtype=np.int32)
        dst = np.concatenate([pick_dst, place_c, place_c, h1 + ct, h1 + ct], dtype=np.int32)
        w = np.concatenate([t.handle + self.update[pick_dst - h0], np.full(2 * len(place_s), t.handle),
                            np.full(len(cs), t.step - t.discount), np.full(len(cs), t.step)])
        self.nodes = nc + 2 * ns
        self._legs = (pick_src, pick_dst - h0, place_s, place_c, cs, ct)
        self.carrying = _matrix(src, dst, w, nc + 2 * ns)
        del src, dst, w
        self._pick_src, self._pick_dst = pick_src, pick_dst - h0
        es, et = related("empty")
        es, et = np.concatenate([es, cs]), np.concatenate([et, ct])      # steps empty or carrying
        # only ever searched unweighted: parallel edges (a step both ways) may add up
        self.walking = coo_matrix((np.ones(len(es)), (es, et)), shape=(ns, ns)).tocsr()
        self.cell_index = lambda cs_: _lookup(cell_keys, _keys(np.array(cs_, np.int64).reshape(-1, 3)))
        self.stance_index = lambda fs: _lookup(self.stance_keys, _keys(
            np.array([f.cell for f in fs], np.int64).reshape(-1, 3), np.array([int(f.direction) for f in fs])))

    def potential_work(self, site: Site, targets: np.ndarray) -> float:
        """The robots' busy time with the walks back (module docstring, (a)): the best over caps L."""
        t, nc, ns = self.timing, len(self.cell_keys), len(self.stances)
        pick_src, pick_s, place_s, place_c, cs, ct = self._legs
        grip = np.unique(np.concatenate([self.gripping(k) for k in range(len(site.feeds))]))
        if not len(grip):
            return 0.0
        phi = dijkstra(self.walking, directed=False, indices=grip, min_only=True, unweighted=True)
        phi = np.where(np.isfinite(phi), phi, 0.0)
        starts = self.stance_index(site.robot_starts)
        best = 0.0
        top = int(phi.max())
        src = np.concatenate([pick_src, nc + place_s, nc + cs], dtype=np.int32)
        dst = np.concatenate([nc + pick_s, place_c, nc + ct], dtype=np.int32)
        graph = _matrix(src, dst, np.arange(1.0, len(src) + 1), nc + ns)   # no parallel edges: data = edge + 1
        assert graph.nnz == len(src), "parallel edges in the relaxed carrying graph"
        order = graph.data.astype(np.int32) - 1
        del src, dst
        for cap in sorted({c for c in (0, 1, 2, 3, 5, 8, 13, 21) if c < top} | {top}):
            f = np.minimum(phi, cap)
            w = np.concatenate([t.handle + self.update[pick_s], np.full(len(place_s), t.handle),
                                t.step * (1.0 + f[ct] - f[cs])])
            graph.data = w[order]
            dist = dijkstra(graph, indices=self.feed_nodes, min_only=True)[targets]
            if not np.isfinite(dist).all():
                return 0.0
            total = dist.sum() + t.step * (f[starts].sum() - cap * len(starts)) - t.discount * len(starts)
            best = max(best, float(total))
        return best

    def gripping(self, feed: int) -> np.ndarray:
        """Stance indices that can pick the block at feed ``feed`` (its cell node)."""
        return np.unique(self._pick_dst[self._pick_src == self.feed_nodes[feed]])


def _matrix(src, dst, w, n):
    """A sparse graph keeping the cheapest of parallel edges (coo -> csr would add them up)."""
    src, dst, w = (np.asarray(a) for a in (src, dst, w))
    m = coo_matrix((w.astype(float, copy=False), (src, dst)), shape=(n, n)).tocsr()
    edges = m.nnz
    m.sum_duplicates()
    if m.nnz == edges:      # no parallel edges: the usual case, the relations' rows are unique
        return m
    order = np.lexsort((w, dst, src))
    src, dst, w = src[order], dst[order], w[order]
    first = np.ones(len(src), bool)
    first[1:] = (src[1:] != src[:-1]) | (dst[1:] != dst[:-1])
    return coo_matrix((w[first].astype(float), (src[first], dst[first])), shape=(n, n)).tocsr()


def _with_sources(m, edges: Sequence[tuple[np.ndarray, np.ndarray]]):
    """The n x n csr graph ``m`` with a node added for each (targets, weights) of ``edges``, whose
    only edges go out of it to those targets (each target once): ``m``'s arrays are reused as
    they are, not gathered into edge lists again (that took 2.4 GB at 11,324 blocks)."""
    n, k = m.shape[0], len(edges)
    counts = np.cumsum([len(c) for c, _ in edges], dtype=m.indptr.dtype)
    indptr = np.concatenate([m.indptr, m.indptr[-1] + counts])
    indices = np.concatenate([m.indices, *(c for c, _ in edges)], dtype=m.indices.dtype)
    data = np.concatenate([m.data, *(w for _, w in edges)])
    return csr_matrix((data, indices, indptr), shape=(n + k, n + k))


def lower_bound(cells: Iterable[Cell], site: Site, *, config: SimConfig | None = None,
                geometry: InchwormGeometry | None = None, robots: int | None = None,
                moves: MoveSet | None = None) -> LowerBound:
    """The feed-aware lower bound (module docstring) on the makespan of any run that builds
    ``cells`` (every block the plan places for good, scaffold included) on ``site`` with
    ``robots`` robots (default: the site's), timing ``config``, robot ``geometry`` (default the
    paper's) or a given `MoveSet` ``moves``. Times in s."""
    if config is None:
        from .executor import SimConfig
        config = SimConfig()
    cells = sorted({tuple(int(v) for v in c) for c in cells})
    robots = site.robots if robots is None else int(robots)
    t = _Timing.of(config)
    if not cells:
        return LowerBound(0.0, 0.0, 0.0, 0, robots, len(site.feeds))
    moves = moves or MoveSet.of_geometry(geometry)
    g = _Graph(cells, site, moves, t)
    targets = g.cell_index(cells)
    dist = dijkstra(g.carrying, indices=g.feed_nodes, min_only=False)[:, targets]   # (feeds, cells)
    if not np.isfinite(dist.min(axis=0)).all():
        bad = [cells[i] for i in np.flatnonzero(~np.isfinite(dist.min(axis=0)))]
        log.warning("lower bound: no relaxed carrying path from any feed to %s (and %d more); "
                    "counted as one pick and one placement", list(bad[0]), len(bad) - 1)
        dist = np.where(np.isfinite(dist), dist, np.inf)
        dist[:, ~np.isfinite(dist.min(axis=0))] = 2 * t.handle
    # (a): each block's own cost (the walks back ignored), or with them (potential_work), over the robots
    work = max(float(dist.min(axis=0).sum()), g.potential_work(site, targets) if site.robots == robots else 0.0)
    work /= robots
    arrive = _arrivals(g, site)                                        # A(s) for every stance
    nf, h0 = len(site.feeds), len(g.cell_keys)
    grips = [g.gripping(k) for k in range(nf)]
    first_pick = np.array([max(t.interval, float(arrive[gr].min())) if len(gr) else math.inf for gr in grips])
    # E_k(c): a block fed at k and picked (no sooner than I, nor than a robot there) gets to c
    fed = _with_sources(g.carrying, [(h0 + gr, np.maximum(t.interval, arrive[gr]) + t.handle + g.update[gr])
                                     for gr in grips])
    timed = dijkstra(fed, indices=g.nodes + np.arange(nf))[:, targets]
    remaining = np.where(np.isfinite(dist), dist, np.inf).min(axis=1) - t.handle        # r_k
    feed = _feed_bound(len(cells), first_pick, timed.min(axis=1), remaining, t, robots,
                       [float(g.update[gr].min()) if len(gr) else 0.0 for gr in grips])
    earliest = timed.min(axis=0)                                       # E(c)
    earliest = np.where(np.isfinite(earliest), earliest, dist.min(axis=0))
    path = _critical_path(cells, earliest, t.handle)
    return LowerBound(work, feed, path, len(cells), robots, nf)


def _arrivals(g: _Graph, site: Site) -> np.ndarray:
    """A(s): the earliest a robot can stand on stance s, ready to grip (its first Update and walk)."""
    starts = g.stance_index(site.robot_starts)
    if (starts < 0).any():
        raise ValueError("a robot start is not a floor face of the site")
    steps = shortest_path(g.walking, unweighted=True, indices=starts)              # (robots, stances)
    walk = np.where(np.isfinite(steps), g.timing.walk(np.where(np.isfinite(steps), steps, 0)), np.inf)
    return (g.update[starts][:, None] + walk).min(axis=0)


def _feed_bound(n: int, first_pick: np.ndarray, first_done: np.ndarray, remaining: np.ndarray, t: _Timing,
                robots: int, min_update: Sequence[float]) -> float:
    """(b): the n-th smallest of every feed's slot times (module docstring). ``first_pick``: the
    earliest start of a pick at each feed; ``first_done``: the earliest a block from it is placed."""
    slots: list[float] = []
    for k in range(len(first_pick)):
        if not (math.isfinite(first_pick[k]) and math.isfinite(remaining[k])):
            continue
        set_down, taken = t.interval, first_pick[k] + t.handle           # s_1 >= I, t_1 >= max(I, A_k) + h
        slots.append(max(first_done[k], taken + remaining[k]))
        for _ in range(n - 1):
            set_down = max(taken, set_down + t.interval)
            nxt = set_down + t.handle
            if robots == 1:  # the one robot places block j (and asks its Update) before pick j + 1
                nxt = max(nxt, taken + 2 * t.handle + min_update[k])
            taken = nxt
            slots.append(taken + remaining[k])
    if len(slots) < n:
        return 0.0
    return float(heapq.nsmallest(n, slots)[-1])


def _critical_path(cells: Sequence[Cell], earliest: np.ndarray, handle: float) -> float:
    """(c): the least T with T(c) >= E(c) and, off layer 0, T(c) >= min over neighbours of T + h."""
    index = {c: i for i, c in enumerate(cells)}
    best = {c: math.inf for c in cells}
    heap = []
    for c in cells:
        if c[2] == 0:
            best[c] = float(earliest[index[c]])
            heap.append((best[c], c))
    heapq.heapify(heap)
    done = set()
    while heap:
        tc, c = heapq.heappop(heap)
        if c in done:
            continue
        done.add(c)
        for d in DIRECTIONS:
            v = d.vector
            n = (c[0] + v[0], c[1] + v[1], c[2] + v[2])
            if n in index and n not in done:
                cand = max(float(earliest[index[n]]), tc + handle)
                if cand < best[n]:
                    best[n] = cand
                    heapq.heappush(heap, (cand, n))
    reached = [v for v in best.values() if math.isfinite(v)]
    return max(reached) if reached else 0.0
