"""Collision model of the inchworm among blocks.

Verdicts (`CollisionChecker.is_free` and its batch forms) run in C++ on
Pinocchio and coal (`coal_check`); `CollisionChecker.contacts` (which part
touches which block) and the docked foot's test run on python-fcl, with one
box per block. Both use the same shapes and pairs, and the tests hold their
verdicts equal.

Shapes, sized from `InchwormGeometry` and grown by the clearance ``margin``
(m; a pose is in collision when any part comes closer than ``margin`` to a
block or to the floor, or two non-adjacent parts closer than ``2 * margin``;
soles and carried blocks are the exceptions below):

* links A-D: capsules of radius ``link_radius + margin`` along the link axes.
  Link A starts ``link_radius + margin`` above the top of its foot plate so
  its rounded end stops at the plate; D mirrors it;
* feet: cylinders of radius ``foot_radius + margin`` from `CONTACT_TOL`
  above the sole to ``foot_thickness + margin`` above it. The sole itself
  gets no margin: it is the docking surface, so a foot engaged on its face
  (or just resting on any face plane) is not a collision, while a sole
  pushed into a block by more than `CONTACT_TOL` is;
* a carried block: a box of side ``L - 2 * carried_block_gap`` held under
  the sole, with no margin, so a block placed flush against its neighbours
  and on its target face is not a collision;
* blocks: boxes of side L, one per cell with an exposed face (a part cannot
  reach a buried block without crossing an exposed one), in an FCL dynamic
  AABB tree, and for verdicts the ones within the robot's reach as an octree;
* the floor (z < 0): a half-space (tested exactly, without FCL, for contacts).

Self-collision is tested for every pair of parts that are not adjacent in
the chain (foot-A, A-B, B-C, C-D, D-foot and block-foot are adjacent).

The base foot (and a block it holds) cannot move during a motion: it is
placed and tested once per `CollisionChecker` (`CollisionChecker.stance_free`).
COOKBOOK §2 pitfalls handled: ``update()`` after moving objects, and a
first-hit callback (``defaultCollisionCallback`` does not stop early).
"""

from __future__ import annotations

import logging
import math
from collections import deque
from collections.abc import Iterable
from dataclasses import dataclass
from functools import partial

import coal
import fcl
import numpy as np

from ..design.geometry import InchwormGeometry
from ..errors import InvalidInputError
from ..lattice import DIRECTIONS, Cell, Structure, offset
from .coal_check import CoalStance, shared_robot
from .docking import Carry, Dock, Foot, sole_frame
from .model import BASE_ANKLE, BASE_SOLE, J2, J3, J4, TIP_SOLE, Chain, chain_frames, as_configurations, as_foot

log = logging.getLogger(__name__)

DEFAULT_MARGIN = 1e-3
"""m: default clearance margin (1 mm; well above FCL's GJK error of about 2e-5 m, COOKBOOK §2.1)."""
CONTACT_TOL = 1e-5
"""m: a sole may sink this far into a face before it counts as a collision."""
CARRIED_BLOCK_GAP = 5e-4
"""m: a carried block's collision box is this much smaller than L/2 on each side."""

_CHANGES_KEPT = 64
"""Versions of a `CollisionWorld` whose changed cells are kept (`CollisionWorld.changed_since`)."""

FLOOR = "floor"
"""The ``other`` of a `Contact` with the floor."""


@dataclass(frozen=True)
class Stance:
    """What is fixed during a motion: the base foot's dock, which foot it is, and any carried block."""

    base: Dock
    base_foot: Foot = Foot.ONE
    carrying: Carry = Carry.NONE

    def __post_init__(self) -> None:
        object.__setattr__(self, "base_foot", as_foot(self.base_foot))
        object.__setattr__(self, "carrying", Carry.parse(self.carrying))
        if not isinstance(self.base, Dock):
            raise InvalidInputError(f"Stance.base must be a Dock, got {self.base!r}")

    def base_sole(self, block_side: float) -> np.ndarray:
        """World pose (4x4, m) of the base sole; one block out when the base foot holds the docked block."""
        return sole_frame(self.base, block_side, self.carrying is Carry.BASE)


@dataclass(frozen=True)
class Contact:
    """A colliding pair: a robot ``part`` and a block cell, `FLOOR`, or another part's name."""

    part: str
    other: Cell | str


class CollisionWorld:
    """The blocks (and optionally the floor) a robot must not touch, in an FCL broadphase manager.

    `sync` moves the world to another set of blocks in place, touching only the blocks that
    changed and their neighbours; `version` counts the changes, so checkers built on the world
    know when to test their stance again.
    """

    def __init__(self, blocks: Structure | Iterable[Cell], block_side: float, *, floor: bool = True):
        if not (np.isfinite(block_side) and block_side > 0):
            raise InvalidInputError(f"block_side must be a positive length in m, got {block_side!r}")
        self.block_side = float(block_side)
        self.floor = bool(floor)
        self.version = 0
        self._edits = 0    # objects registered or unregistered since the tree was last rebalanced
        self._changes: deque[np.ndarray] = deque(maxlen=_CHANGES_KEPT)   # cells changed by each version
        self._object_at: dict[Cell, tuple[fcl.CollisionObject, fcl.Box]] = {}
        self._cell_of: dict[int, Cell] = {}
        self._grid, self._origin = _occupancy(blocks)
        self.manager = fcl.DynamicAABBTreeCollisionManager()
        surface = _surface_cells(self._grid, self._origin)
        if surface:
            self.manager.registerObjects([self._new_object(cell) for cell in surface])
        self.manager.setup()
        log.debug("collision world: %d surface blocks, floor=%s", len(surface), self.floor)

    def __len__(self) -> int:
        """The number of blocks in the broadphase (those with an exposed face)."""
        return len(self._object_at)

    @property
    def cells(self) -> tuple[Cell, ...]:
        """The blocks with an exposed face, sorted."""
        return tuple(sorted(self._object_at))

    def surface_in(self, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
        """The cells (K, 3) with an exposed face in the box ``lo`` .. ``hi`` (inclusive), in order."""
        lo, hi = np.asarray(lo, dtype=np.int64), np.asarray(hi, dtype=np.int64)
        a, b = lo - 1 - self._origin, hi + 2 - self._origin       # the box grown by one, in the grid
        ga, gb = np.maximum(a, 0), np.minimum(b, self._grid.shape)
        if self._grid.size == 0 or np.any(gb <= ga):
            return np.zeros((0, 3), dtype=np.int64)
        box = np.zeros(tuple(b - a), dtype=bool)
        box[tuple(slice(int(i), int(j)) for i, j in zip(ga - a, gb - a))] = \
            self._grid[tuple(slice(int(i), int(j)) for i, j in zip(ga, gb))]
        return np.argwhere(_exposed(box)) + lo

    def cell_of(self, geometry) -> Cell | None:
        """The cell of a block's FCL geometry (as found in a contact), or None."""
        return self._cell_of.get(id(geometry))

    def sync(self, blocks: Structure | Iterable[Cell]) -> None:
        """Make the world hold ``blocks``: cost grows with the blocks that changed, not with all."""
        grid, origin = _occupancy(blocks)
        changed = _changed_cells(self._grid, self._origin, grid, origin)
        self._grid, self._origin = grid, origin
        if not changed:
            return
        near = {n for c in changed for n in (c, *(offset(c, d) for d in DIRECTIONS))}
        for cell in near:
            exposed = _is_surface(grid, origin, cell)
            held = self._object_at.get(cell)
            if exposed and held is None:
                self.manager.registerObject(self._new_object(cell))
                self._edits += 1
            elif held is not None and not exposed:
                obj, box = self._object_at.pop(cell)
                self.manager.unregisterObject(obj)
                del self._cell_of[id(box)]
                self._edits += 1
        # A block object is put into the tree (or taken out) when it is registered, so queries see
        # it at once; `update` rebalances the tree, O(blocks), so it is done only once the tree
        # has changed by a tenth (measured: 0.18 ms a block at 3,000 blocks when done every time).
        if self._edits > len(self._object_at) // 10:
            self.manager.update()
            self._edits = 0
        self.version += 1
        self._changes.append(np.array(changed, dtype=np.int64))

    def changed_since(self, version: int) -> np.ndarray | None:
        """The cells (K, 3) that gained or lost a block after ``version``, oldest change first; None
        when that is too long ago to say (more than `_CHANGES_KEPT` versions)."""
        back = self.version - version
        if not 0 <= back <= len(self._changes):
            return None
        if back == 0:
            return np.zeros((0, 3), dtype=np.int64)
        return np.concatenate([self._changes[-k] for k in range(back, 0, -1)])

    def _new_object(self, cell: Cell) -> fcl.CollisionObject:
        box = fcl.Box(self.block_side, self.block_side, self.block_side)
        obj = fcl.CollisionObject(box, fcl.Transform((np.asarray(cell, float) + 0.5) * self.block_side))
        self._object_at[cell] = (obj, box)
        self._cell_of[id(box)] = cell
        return obj


def _occupancy(blocks: Structure | Iterable[Cell]) -> tuple[np.ndarray, np.ndarray]:
    """An occupancy grid of ``blocks`` and its origin cell (a 0-size grid when there are none)."""
    if isinstance(blocks, Structure):
        return blocks.grid, np.asarray(blocks.origin, dtype=np.int64)
    arr = np.asarray([tuple(c) for c in blocks], dtype=float).reshape(-1, 3)
    if arr.size == 0:
        return np.zeros((0, 0, 0), dtype=bool), np.zeros(3, dtype=np.int64)
    if not np.all(arr == np.round(arr)):
        raise InvalidInputError("block cells must be integer triples")
    arr = arr.astype(np.int64)
    origin = arr.min(axis=0)
    grid = np.zeros(tuple(arr.max(axis=0) - origin + 1), dtype=bool)
    grid[tuple((arr - origin).T)] = True
    return grid, origin


def _surface_cells(grid: np.ndarray, origin: np.ndarray) -> tuple[Cell, ...]:
    """Cells with at least one exposed face, sorted."""
    if grid.size == 0:
        return ()
    idx = np.argwhere(_exposed(np.pad(grid, 1))) + origin
    return tuple(sorted((int(x), int(y), int(z)) for x, y, z in idx))


def _exposed(padded: np.ndarray) -> np.ndarray:
    """Of an occupancy grid with a one-cell rim, the inner cells that hold a block with a face
    not against another block."""
    p = padded
    buried = (p[2:, 1:-1, 1:-1] & p[:-2, 1:-1, 1:-1] & p[1:-1, 2:, 1:-1] & p[1:-1, :-2, 1:-1]
              & p[1:-1, 1:-1, 2:] & p[1:-1, 1:-1, :-2])
    return p[1:-1, 1:-1, 1:-1] & ~buried


def _changed_cells(grid_a: np.ndarray, origin_a: np.ndarray, grid_b: np.ndarray,
                   origin_b: np.ndarray) -> list[Cell]:
    """Cells occupied in one grid and not in the other."""
    boxes = [(o, o + np.asarray(g.shape)) for g, o in ((grid_a, origin_a), (grid_b, origin_b)) if g.size]
    if not boxes:
        return []
    lo = np.min([b[0] for b in boxes], axis=0)
    hi = np.max([b[1] for b in boxes], axis=0)
    diff = np.zeros(tuple(hi - lo), dtype=bool)
    for g, o in ((grid_a, origin_a), (grid_b, origin_b)):
        if g.size:
            at = tuple(slice(int(a), int(a) + n) for a, n in zip(o - lo, g.shape))
            diff[at] ^= g
    return [(int(x), int(y), int(z)) for x, y, z in np.argwhere(diff) + lo]


def _is_surface(grid: np.ndarray, origin: np.ndarray, cell: Cell) -> bool:
    """True when ``cell`` holds a block with at least one face not against another block."""
    def occupied(c) -> bool:
        i = (c[0] - origin[0], c[1] - origin[1], c[2] - origin[2])
        return all(0 <= i[k] < grid.shape[k] for k in range(3)) and bool(grid[i])

    return occupied(cell) and not all(occupied(offset(cell, d)) for d in DIRECTIONS)


_CAPSULE, _CYLINDER, _BOX = 0, 1, 2


@dataclass(frozen=True)
class PartShape:
    """One collision shape of the robot, grown by the margin, placed in one of the chain frames."""

    name: str
    kind: int
    frame: int                    # index into the chain frames
    centre: tuple[float, float, float]   # in that frame
    size: tuple[float, float]     # capsule (radius, segment length), cylinder (radius, height), box (side, side)
    static: bool                  # fixed to the base sole

    @property
    def bound(self) -> float:
        """Radius of a sphere around the centre that holds the (grown) shape."""
        s0, s1 = self.size
        if self.kind == _CAPSULE:
            return s1 / 2 + s0
        if self.kind == _CYLINDER:
            return float(np.hypot(s0, s1 / 2))
        return s0 * np.sqrt(3) / 2


def robot_parts(geometry: InchwormGeometry, *, margin: float = DEFAULT_MARGIN, base_foot: Foot | int = Foot.ONE,
                carrying: Carry | bool | None = Carry.NONE,
                carried_block_gap: float = CARRIED_BLOCK_GAP) -> tuple[PartShape, ...]:
    """The collision shapes in chain order (base foot, links, tip foot, then any carried block)."""
    g, ch = geometry, Chain.of(geometry, base_foot)
    carry = Carry.parse(carrying)
    if not (np.isfinite(margin) and margin >= 0):
        raise InvalidInputError(f"margin must be a non-negative length in m, got {margin!r}")
    if margin >= 0.5 * g.block_side - g.foot_radius:
        raise InvalidInputError(
            f"margin {margin} m leaves no room between a docked foot (radius {g.foot_radius} m) and the face edge")
    if not 0 <= carried_block_gap < 0.25 * g.block_side:
        raise InvalidInputError(f"carried_block_gap must be in [0, L/4), got {carried_block_gap!r}")
    names = ("foot1", "A", "B", "C", "D", "foot2") if ch.base_foot is Foot.ONE else \
        ("foot2", "D", "C", "B", "A", "foot1")
    r = g.link_radius + margin
    start = g.foot_thickness + r                 # link A's segment starts here above the sole
    if ch.a <= start or ch.d <= start:
        raise InvalidInputError("links A and D must be longer than foot_thickness + link_radius + margin")
    lo, hi = CONTACT_TOL, g.foot_thickness + margin
    foot = (g.foot_radius + margin, max(hi - lo, 1e-9))
    zf = (lo + hi) / 2
    parts = [
        PartShape(names[0], _CYLINDER, BASE_SOLE, (0.0, 0.0, zf), foot, True),
        PartShape(names[1], _CAPSULE, BASE_ANKLE, (ch.offset, 0.0, (start + ch.a) / 2), (r, ch.a - start), False),
        PartShape(names[2], _CAPSULE, J2, (0.0, 0.0, ch.b / 2), (r, ch.b), False),
        PartShape(names[3], _CAPSULE, J3, (0.0, 0.0, ch.c / 2), (r, ch.c), False),
        PartShape(names[4], _CAPSULE, J4, (0.0, 0.0, (ch.d - start) / 2), (r, ch.d - start), False),
        PartShape(names[5], _CYLINDER, TIP_SOLE, (0.0, 0.0, zf), foot, False),
    ]
    side = g.block_side - 2 * carried_block_gap
    if carry is Carry.BASE:
        parts.append(PartShape("block@" + names[0], _BOX, BASE_SOLE, (0.0, 0.0, -g.block_side / 2), (side, side), True))
    elif carry is Carry.TIP:
        parts.append(PartShape("block@" + names[5], _BOX, TIP_SOLE, (0.0, 0.0, -g.block_side / 2), (side, side), False))
    return tuple(parts)


def _adjacent_pairs(parts: tuple[PartShape, ...]) -> set[tuple[int, int]]:
    """Parts that touch by design: chain neighbours, and a carried block with the foot holding it."""
    pairs = {(k, k + 1) for k in range(5)}
    if len(parts) > 6:
        pairs.add((0, 6) if parts[6].static else (5, 6))
    return pairs


class CollisionChecker:
    """Validity checks of configurations for one `Stance` in one `CollisionWorld`.

    ``is_free(q)`` is the OMPL-style state validity test. Not thread-safe (checkers of one
    thread share their C++ robot model and the world's FCL objects); make one checker per
    thread or process.
    """

    def __init__(self, geometry: InchwormGeometry, world: CollisionWorld, stance: Stance, *,
                 margin: float = DEFAULT_MARGIN, self_collision: bool = True,
                 carried_block_gap: float = CARRIED_BLOCK_GAP):
        if abs(world.block_side - geometry.block_side) > 1e-12:
            raise InvalidInputError(f"world block side {world.block_side} m differs from the robot's "
                                    f"{geometry.block_side} m")
        self.geometry, self.world, self.stance, self.margin = geometry, world, stance, float(margin)
        self._chain = Chain.of(geometry, stance.base_foot)
        self._base = stance.base_sole(geometry.block_side)
        self.parts = robot_parts(geometry, margin=margin, base_foot=stance.base_foot, carrying=stance.carrying,
                                 carried_block_gap=carried_block_gap)
        self._frame_idx = np.array([p.frame for p in self.parts])
        self._local_c = np.array([p.centre for p in self.parts])
        self._kind = np.array([p.kind for p in self.parts])
        self._size = np.array([p.size for p in self.parts])
        capsule, cylinder = self._kind == _CAPSULE, self._kind == _CYLINDER
        self._half_axis = np.where(capsule | cylinder, self._size[:, 1] / 2, 0.0)   # lowest point below the
        self._rim = np.where(cylinder, self._size[:, 0], 0.0)                     # centre: half axis * |a_z|
        self._round = np.where(capsule, self._size[:, 0], 0.0)                    # + rim * sin + round end
        self._boxes = np.flatnonzero(self._kind == _BOX)
        self._objects = [fcl.CollisionObject(_shape(fcl, p), fcl.Transform()) for p in self.parts]
        self._req = fcl.CollisionRequest()
        n, adjacent = len(self.parts), _adjacent_pairs(self.parts)
        self._pairs = [(i, j) for i in range(n) for j in range(i + 1, n) if (i, j) not in adjacent
                       and not (self.parts[i].static and self.parts[j].static)] if self_collision else []
        self._bounds = np.array([p.bound for p in self.parts])
        # every part stays within `reach` of the base sole: the floor matters only if that reaches
        # below z = 0, and the blocks only in the cells that reach touches
        reach = (np.hypot(self._chain.a, self._chain.offset) + self._chain.b + self._chain.c
                 + np.hypot(self._chain.d, self._chain.offset) + geometry.block_side + self._bounds.max())
        self._floor_near = world.floor and self._base[2, 3] - reach < 0
        sole, L = self._base[:3, 3], geometry.block_side
        self._region = (np.floor((sole - reach) / L).astype(np.int64), np.floor((sole + reach) / L).astype(np.int64))
        self._fast: CoalStance | None = None    # built at the first verdict
        self._fast_version = None
        # static parts (base foot, a block it holds) are placed once, and tested again only when
        # the world changes
        R, c = self._place(chain_frames(self._chain, np.zeros((1, 5)))[0])
        self._static = [i for i, p in enumerate(self.parts) if p.static]
        for i in self._static:
            self._set(i, R[i], c[i])
        self._static_on_floor_ok = not (world.floor and np.any(self._floor_depth(R, c)[self._static] < 0))
        self._static_version = None
        self._static_free = False
        if not self._static_ok:
            log.debug("stance %s: the docked foot or its block already collides", stance)

    # ---- public -------------------------------------------------------------
    @property
    def stance_free(self) -> bool:
        """False when the base foot (or the block it holds) already touches a block or the floor."""
        return self._static_ok

    @property
    def _static_ok(self) -> bool:
        if self._static_version != self.world.version:
            self._static_free = self._static_on_floor_ok and not any(
                self._hits_world(self._objects[i]) for i in self._static)
            self._static_version = self.world.version
        return self._static_free

    def is_free(self, q) -> bool:
        """True when configuration ``q`` (J1..J5, rad) is collision free with the clearance margin."""
        if not self._static_ok:
            return False
        arr = np.asarray(q, dtype=float)
        if arr.shape != (5,):
            raise InvalidInputError(f"is_free takes one configuration of 5 angles, got shape {arr.shape}; "
                                    "use is_free_many for several")
        if not np.isfinite(arr).all():
            raise InvalidInputError("configurations must be finite")
        return self._coal().free(np.ascontiguousarray(self._chain.to_chain(arr)))

    def is_free_many(self, Q) -> np.ndarray:
        """`is_free` for each row of ``Q`` (N, 5)."""
        qc = self._rows(Q, "is_free_many")
        if not self._static_ok:
            return np.zeros(len(qc), dtype=bool)
        fast = self._coal()
        return np.array([fast.free(q) for q in qc], dtype=bool)

    def all_free(self, Q, stride: int = 8, *, near: np.ndarray | None = None) -> bool:
        """Every row of ``Q`` (N, 5) `is_free`: as ``is_free_many(Q).all()``, but every ``stride``-th
        row first and stopping at the first collision (a dense path that collides usually does
        so over a stretch, found in the sparse pass).

        ``near`` (K, 3): cells just filled, the rows known free of every block before them. Only
        the rows where a part comes within its bounding sphere of one of those blocks are
        checked. Exact: a block the world loses cannot make a row collide, and one that became
        exposed was touched by no row before (it was walled in by blocks no row touched)."""
        if not (isinstance(stride, int) and stride >= 1):
            raise InvalidInputError(f"all_free takes a stride of 1 or more rows, got {stride!r}")
        qc = self._rows(Q, "all_free")
        if not self._static_ok:
            return len(qc) == 0
        rows = np.arange(len(qc))
        if near is not None and len(qc):
            _, c = self._place(chain_frames(self._chain, qc))
            centres = (np.asarray(near, dtype=float).reshape(-1, 3) + 0.5) * self.world.block_side
            reach = self._bounds + self.world.block_side * math.sqrt(3) / 2    # part sphere + block's
            gap = c[:, :, None, :] - centres[None, None]
            rows = np.flatnonzero(((gap * gap).sum(axis=-1) < reach[None, :, None] ** 2).any(axis=(1, 2)))
        order = np.concatenate([rows[::stride], rows[np.arange(len(rows)) % stride != 0]])
        fast = self._coal()
        return all(fast.free(qc[k]) for k in order.tolist())

    def _rows(self, Q, what: str) -> np.ndarray:
        """``Q`` (N, 5) in chain order, contiguous rows."""
        qc = self._chain.to_chain(as_configurations(Q))
        if qc.ndim != 2:
            raise InvalidInputError(f"{what} takes an (N, 5) array, got shape {qc.shape}")
        return np.ascontiguousarray(qc)

    def contacts(self, q) -> tuple[Contact, ...]:
        """Every colliding pair at ``q`` (slow; for diagnostics and tests)."""
        qc = self._chain.to_chain(as_configurations(q))
        if qc.shape != (5,):
            raise InvalidInputError(f"contacts takes one configuration, got shape {qc.shape}")
        R, c = self._place(chain_frames(self._chain, qc[None])[0])
        for i in range(len(self.parts)):
            self._set(i, R[i], c[i])
        out: list[Contact] = []
        if self.world.floor:
            out += [Contact(self.parts[i].name, FLOOR) for i in np.flatnonzero(self._floor_depth(R, c) < 0)]
        for i, obj in enumerate(self._objects):
            found: list = []

            def collect(o1, o2, cdata, found=found):
                res = fcl.CollisionResult()
                if fcl.collide(o1, o2, fcl.CollisionRequest(), res):
                    for geom in (res.contacts[0].o1, res.contacts[0].o2):
                        cell = self.world.cell_of(geom)
                        if cell is not None:
                            found.append(cell)
                return False

            self.world.manager.collide(obj, fcl.CollisionData(), collect)
            out += [Contact(self.parts[i].name, cell) for cell in sorted(set(found))]
        for i, j in self._pairs:
            if fcl.collide(self._objects[i], self._objects[j], self._req, fcl.CollisionResult()):
                out.append(Contact(self.parts[i].name, self.parts[j].name))
        return tuple(out)

    # ---- internals ----------------------------------------------------------
    def _place(self, frames: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """World rotations (..., P, 3, 3) and centres (..., P, 3) of the parts from chain frames."""
        F = self._base @ frames[..., self._frame_idx, :, :]
        R = F[..., :3, :3]
        c = np.einsum("...pij,pj->...pi", R, self._local_c) + F[..., :3, 3]
        return R, c

    def _floor_depth(self, R: np.ndarray, c: np.ndarray) -> np.ndarray:
        """Height (m) of each part's lowest point above the floor plane z = 0 (negative: collision)."""
        rz = R[:, 2, :]                                             # world z of each local axis
        az = np.abs(rz[:, 2])
        low = self._half_axis * az + self._rim * np.sqrt(np.maximum(0.0, 1.0 - az * az)) + self._round
        if self._boxes.size:
            low[self._boxes] = self._size[self._boxes, 0] / 2 * np.abs(rz[self._boxes]).sum(axis=1)
        return c[:, 2] - low

    def _set(self, i: int, R: np.ndarray, c: np.ndarray) -> None:
        obj = self._objects[i]
        obj.setRotation(R)
        obj.setTranslation(c)

    def _hits_world(self, obj) -> bool:
        cdata = fcl.CollisionData(self._req, fcl.CollisionResult())
        self.world.manager.collide(obj, cdata, _first_hit)
        return cdata.result.is_collision

    def _coal(self) -> CoalStance:
        """The C++ test of this stance, against the blocks near it as the world stands now."""
        lo, hi = self._region
        if self._fast is None:
            robot = shared_robot(self.geometry, self._chain.base_foot, self.stance.carrying, self.parts, self._pairs,
                                 floor=self._floor_near, shape=partial(_shape, coal))
            self._fast = CoalStance(robot, self._base, partial(self.world.surface_in, lo, hi), self.geometry.block_side)
        elif self._fast_version != self.world.version:
            changed = self.world.changed_since(self._fast_version)
            # a change in the region grown by one cell may change which of its cells are exposed
            if changed is None or np.all((changed >= lo - 1) & (changed <= hi + 1), axis=1).any():
                self._fast.drop()
        self._fast_version = self.world.version
        return self._fast


def _first_hit(o1, o2, cdata) -> bool:
    """Broadphase callback that stops at the first colliding pair (COOKBOOK §2.2)."""
    if cdata.done:
        return True
    fcl.collide(o1, o2, cdata.request, cdata.result)
    cdata.done = cdata.result.is_collision
    return cdata.done


def _shape(lib, part: PartShape):
    """The shape of ``part`` in ``lib`` (`coal` or `fcl`; capsules and cylinders along z in both)."""
    s0, s1 = part.size
    if part.kind == _CAPSULE:
        return lib.Capsule(s0, s1)
    if part.kind == _CYLINDER:
        return lib.Cylinder(s0, s1)
    return lib.Box(s0, s0, s0)
