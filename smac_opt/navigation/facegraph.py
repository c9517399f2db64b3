"""The face graph Face* searches (paper §IV-B): faces a foot can dock on, and their steps.

Nodes are the exposed faces of the structure's blocks (not the bottoms of
layer 0, which rest on the floor) and the floor faces ``Face((x, y, -1), +z)``
of the site's floor not covered by a block. Edges are one inchworm step:
the faces the kinematic reachability map puts in reach of an anchored foot
(`smac_opt.kinematics.reachability`), turned onto the anchor. Edges are
found on demand from the map, so adding or removing a block only changes
the nodes around it (`with_block`, `without_block`).

The ground below z = 0 is solid everywhere (the floor extent only limits
where a foot may stand), which is what the collision model assumes too.
"""

from __future__ import annotations

from collections.abc import Iterator
from functools import lru_cache

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

from ..errors import InvalidInputError
from ..kinematics import Dock, reachability_map
from ..kinematics.docking import Carry, Foot
from ..kinematics.reachability import to_absolute
from ..lattice import DIRECTIONS, Cell, Direction, Face, Structure, offset
from ..site import FloorExtent


class FaceGraph:
    """Standable faces of ``structure`` and of the ``floor`` around it (immutable; edits return a copy).

    ``structure`` may be None (nothing built yet: only the floor); then ``floor`` is required.
    """

    def __init__(self, structure: Structure | None, floor: FloorExtent | None = None):
        if structure is None and floor is None:
            raise InvalidInputError("a face graph without blocks needs a floor extent")
        self.structure = structure
        self.floor = floor or FloorExtent.around(structure, margin=2)
        faces = set(structure.exposed_faces(include_floor_contact=False)) if structure is not None else set()
        faces.update(Face((x, y, -1), Direction.PZ) for x, y in self.floor.columns()
                     if structure is None or (x, y, 0) not in structure)
        self._faces = frozenset(faces)

    @classmethod
    def _from(cls, structure: Structure, floor: FloorExtent, faces: frozenset[Face], parent: FaceGraph | None = None,
              cell: Cell | None = None, removed=(), added=()) -> FaceGraph:
        """A graph after one block edit at ``cell`` (``removed`` and ``added`` faces): the parent's
        occupancies and indices are carried over, edited in place of a rebuild, where the edit
        stays within their margins."""
        g = cls.__new__(cls)
        g.structure, g.floor, g._faces = structure, floor, faces
        if parent is not None:
            filled = cell in structure
            occupancies = {pad: o.edited(cell, filled) for pad, o in parent.__dict__.get("_occupancies", {}).items()}
            indices = {pad: i.edited(removed, added) for pad, i in parent.__dict__.get("_indices", {}).items()}
            g._occupancies = {pad: o for pad, o in occupancies.items() if o is not None}
            g._indices = {pad: i for pad, i in indices.items() if i is not None}
        return g

    # ---- nodes -----------------------------------------------------------------------------
    def __contains__(self, face: object) -> bool:
        return face in self._faces

    def __len__(self) -> int:
        return len(self._faces)

    def __iter__(self) -> Iterator[Face]:
        return iter(sorted(self._faces))

    @property
    def faces(self) -> frozenset[Face]:
        return self._faces

    def require(self, face: Face, what: str = "face") -> None:
        """Raise `InvalidInputError` naming why ``face`` is not a node."""
        if face in self._faces:
            return
        x, y, z = face.cell
        if z < 0:
            why = ("the floor faces are X,Y,-1,+z" if face.direction is not Direction.PZ or z != -1
                   else "it is outside the floor extent" if (x, y) not in self.floor else "a block stands on it")
        elif self.structure is None or face.cell not in self.structure:
            why = "there is no block at that cell"
        elif face.facing_cell in self.structure or (face.direction is Direction.NZ and z == 0):
            why = "it touches another block or the floor"
        else:
            why = "it cannot be stood on"
        raise InvalidInputError(f"{what} {face} is not an exposed face: {why}")

    # ---- incremental edits ------------------------------------------------------------------
    def with_block(self, cell: Cell) -> FaceGraph:
        """The graph after placing a block at ``cell``."""
        structure = Structure.from_cells([cell]) if self.structure is None else self.structure.add(cell)
        covered = [Face(offset(cell, d), d.opposite) for d in DIRECTIONS]
        if cell[2] == 0:
            covered.append(Face((cell[0], cell[1], -1), Direction.PZ))
        removed = [f for f in covered if f in self._faces]
        added = self._block_faces(structure, cell)
        return FaceGraph._from(structure, self.floor, self._faces.difference(removed).union(added), self, cell,
                               removed, added)

    def without_block(self, cell: Cell) -> FaceGraph:
        """The graph after removing the block at ``cell``."""
        if self.structure is not None and len(self.structure) == 1 and cell in self.structure:
            return FaceGraph(None, self.floor)
        structure = self.structure.remove(cell)
        removed = [f for f in (Face(cell, d) for d in DIRECTIONS) if f in self._faces]
        added = [Face(offset(cell, d), d.opposite) for d in DIRECTIONS if offset(cell, d) in structure]
        if cell[2] == 0 and (cell[0], cell[1]) in self.floor:
            added.append(Face((cell[0], cell[1], -1), Direction.PZ))
        return FaceGraph._from(structure, self.floor, self._faces.difference(removed).union(added), self, cell,
                               removed, added)

    @staticmethod
    def _block_faces(structure: Structure, cell: Cell) -> list[Face]:
        return [Face(cell, d) for d in DIRECTIONS
                if offset(cell, d) not in structure and not (d is Direction.NZ and cell[2] == 0)]

    # ---- occupancy and steps --------------------------------------------------------------
    def occupied(self, cells: np.ndarray) -> np.ndarray:
        """For an (N, 3) integer array of cells: True for blocks and for the ground (z < 0)."""
        cells = np.asarray(cells, dtype=np.int64).reshape(-1, 3)
        if self.structure is None:
            return cells[:, 2] < 0
        grid, o = self.structure.grid, np.asarray(self.structure.origin)
        rel = cells - o
        inside = np.all((rel >= 0) & (rel < np.asarray(grid.shape)), axis=1)
        out = cells[:, 2] < 0
        out[inside] |= grid[tuple(rel[inside].T)]
        return out

    def occupancy(self, pad: int) -> Occupancy:
        """`occupied` as a padded array over the floor and the blocks, ``pad`` cells beyond them
        on every side (built once per graph and pad)."""
        cache = self.__dict__.setdefault("_occupancies", {})
        if pad not in cache:
            cache[pad] = Occupancy(self, pad)
        return cache[pad]

    def steps(self, anchor: Face, geometry, *, base_foot: Foot = Foot.ONE,
              carrying: Carry = Carry.NONE) -> tuple[Face, ...]:
        """Faces of this graph one step from ``anchor``: the map's clear targets that are nodes."""
        x, y, z = anchor.cell
        targets = (Face((x + dx, y + dy, z + dz), d)
                   for (dx, dy, dz), d in _step_offsets(geometry, carrying, base_foot, anchor.direction))
        return tuple(f for f in targets if f in self._faces)

    def index(self, pad: int) -> FaceIndex:
        """The nodes as a `FaceIndex` with ``pad`` cells of margin (built once per graph and pad)."""
        cache = self.__dict__.setdefault("_indices", {})
        if pad not in cache:
            cache[pad] = FaceIndex(self._faces, pad)
        return cache[pad]


class Occupancy:
    """A graph's `FaceGraph.occupied` over a padded box, as a flat array: the cells around an
    anchor are one gather (`around`)."""

    def __init__(self, graph: FaceGraph, pad: int):
        f = graph.floor
        lo, hi = np.array([f.x0, f.y0, -1]), np.array([f.x1, f.y1, 0])
        if graph.structure is not None:
            a, b = graph.structure.bounding_box
            lo, hi = np.minimum(lo, a), np.maximum(hi, b)
        self.pad = pad
        self.lo = lo - pad
        self.shape = shape = hi + pad + 1 - self.lo
        box = np.zeros(tuple(shape), dtype=bool)
        box[:, :, :-self.lo[2]] = True  # the ground, z < 0
        if graph.structure is not None:
            at = np.asarray(graph.structure.origin) - self.lo
            grid = graph.structure.grid
            box[at[0]:at[0] + grid.shape[0], at[1]:at[1] + grid.shape[1], at[2]:at[2] + grid.shape[2]] = grid
        self.flat = box.ravel()
        self.strides = np.array([shape[1] * shape[2], shape[2], 1], dtype=np.int64)
        self._ints = _ints(self.strides, self.lo)

    def edited(self, cell: Cell, filled: bool) -> Occupancy | None:
        """A copy with ``cell`` set to ``filled``; None if ``cell`` is not ``pad`` cells inside the box."""
        rel = np.asarray(cell) - self.lo
        if not _inside(rel, self.pad, self.shape):
            return None
        out = Occupancy.__new__(Occupancy)
        out.pad, out.lo, out.shape, out.strides, out._ints = self.pad, self.lo, self.shape, self.strides, self._ints
        out.flat = self.flat.copy()
        out.flat[rel @ self.strides] = filled
        return out

    def around(self, cell, offsets: np.ndarray) -> np.ndarray:
        """`FaceGraph.occupied` of ``cell + offsets`` for offsets within ``pad`` cells of a face's cell."""
        (x, y, z), (sx, sy, _, lx, ly, lz) = cell, self._ints
        return self.flat[(x - lx) * sx + (y - ly) * sy + (z - lz) + offsets @ self.strides]


class FaceIndex:
    """Faces as integer ids, flat indices into a padded (x, y, z, direction) array that marks the
    graph's nodes, so one gather finds which of a stance's step targets are nodes.

    Any face within ``pad`` cells of a node has an id; `step_table` gives, per anchor direction,
    the id offsets of the step targets with their half-centre offsets and lengths.
    """

    def __init__(self, faces, pad: int):
        arr = np.array([(*f.cell, f.direction.value) for f in faces], dtype=np.int64).reshape(-1, 4)
        lo = arr[:, :3].min(axis=0) - pad if len(arr) else np.zeros(3, np.int64)
        shape = (arr[:, :3].max(axis=0) + pad + 1 - lo) if len(arr) else np.ones(3, np.int64)
        self.lo, self.pad, self.shape = lo, pad, shape
        self.strides = np.array([shape[1] * shape[2] * 6, shape[2] * 6, 6], dtype=np.int64)
        self._ints = _ints(self.strides, lo)
        self.nodes = np.zeros(int(np.prod(shape)) * 6, dtype=bool)
        self.nodes[(arr[:, :3] - lo) @ self.strides + arr[:, 3]] = True
        self._faces: dict[int, Face] = {}
        self._tables: dict = {}
        self._relaxed: dict = {}
        self._fields: dict = {}

    def edited(self, removed, added) -> FaceIndex | None:
        """A copy without the ``removed`` and with the ``added`` nodes, sharing the step tables;
        None if an added face is not ``pad`` cells inside the box."""
        cells = np.array([f.cell for f in added], dtype=np.int64).reshape(-1, 3) - self.lo
        if not _inside(cells, self.pad, self.shape):
            return None
        out = FaceIndex.__new__(FaceIndex)
        out.lo, out.pad, out.shape, out.strides, out._ints = self.lo, self.pad, self.shape, self.strides, self._ints
        out.nodes = self.nodes.copy()
        out.nodes[[self.id(f) for f in removed]] = False
        out.nodes[[self.id(f) for f in added]] = True
        out._faces, out._tables = self._faces, self._tables   # both depend on the box only
        out._relaxed, out._fields = {}, {}
        return out

    def id(self, face: Face) -> int:
        (x, y, z), (sx, sy, sz, lx, ly, lz) = face.cell, self._ints
        return (x - lx) * sx + (y - ly) * sy + (z - lz) * sz + face.direction   # an int: IntEnum

    def face(self, i: int) -> Face:
        f = self._faces.get(i)
        if f is None:
            sx, sy, sz, lx, ly, lz = self._ints
            f = Face((i // sx + lx, i % sx // sy + ly, i % sy // sz + lz), Direction(i % 6))
            self._faces[i] = f
        return f

    def step_table(self, geometry, carrying: Carry, base_foot: Foot, direction: Direction):
        """For an anchor facing ``direction``: (id offsets (K,) from the anchor's cell id, target
        half-centre offsets from the anchor's (K, 3), step lengths in block sides (K,)), in the
        order of `FaceGraph.steps`."""
        key = (geometry, carrying, base_foot, direction)
        table = self._tables.get(key)
        if table is None:
            cells, dirs, half, length = _step_arrays(geometry, carrying, base_foot, direction)
            table = (cells @ self.strides + dirs, half, length)
            self._tables[key] = table
        return table

    def distances_to(self, goal: Face, geometry, modes, *, unit_steps: bool = False) -> np.ndarray:
        """Cost of the cheapest walk from every face id to ``goal`` when every step the maps put in
        reach is allowed (no IK, collision or robot checks): a lower bound on any checked walk, so an
        admissible and consistent Face* heuristic (inf: ``goal`` cannot be reached at all).
        ``modes`` are the (carry, base foot) pairs a walk steps with; a step costs its length in
        block sides, at least 1, or 1 with ``unit_steps``. Reverse Dijkstra (scipy) over the
        relaxed step graph, both kept for this graph."""
        key = (geometry, tuple(modes), unit_steps)
        if key not in self._relaxed:
            self._relaxed[key] = self._relaxed_graph(geometry, modes, unit_steps)
        reverse, ids = self._relaxed[key]
        found = self._fields.get((key, goal))
        if found is None:
            at = np.searchsorted(ids, self.id(goal))
            dist = dijkstra(reverse, directed=True, indices=int(at))
            found = np.full(len(self.nodes), np.inf)
            found[ids] = dist
            if len(self._fields) >= 8:  # a dense array each (5 MB at 17,000 blocks)
                self._fields.clear()
            self._fields[key, goal] = found
        return found

    def _relaxed_graph(self, geometry, modes, unit_steps: bool):
        """The step graph over the nodes with every mapped step allowed, reversed (CSR), and the node ids."""
        ids = np.flatnonzero(self.nodes)
        pos = np.full(len(self.nodes), -1, dtype=np.int64)
        pos[ids] = np.arange(len(ids))
        rows, cols, costs = [], [], []
        for d in Direction:
            anchors = ids[ids % 6 == int(d)]
            for carry, foot in modes:
                offsets, _, length = self.step_table(geometry, carry, foot, d)
                targets = (anchors - int(d))[:, None] + offsets[None, :]
                a, k = np.nonzero(self.nodes[targets])
                rows.append(pos[targets[a, k]])          # reversed: target -> anchor
                cols.append(pos[anchors[a]])
                costs.append(np.ones(len(k)) if unit_steps else np.maximum(1.0, length[k]))
        rows, cols, costs = (np.concatenate(x) for x in (rows, cols, costs))
        order = np.lexsort((costs, cols, rows))            # one edge per pair, the cheapest
        rows, cols, costs = rows[order], cols[order], costs[order]
        first = np.ones(len(rows), dtype=bool)
        first[1:] = (rows[1:] != rows[:-1]) | (cols[1:] != cols[:-1])
        n = len(ids)
        return csr_matrix((costs[first], (rows[first], cols[first])), shape=(n, n)), ids


def _ints(strides, lo) -> tuple[int, ...]:
    """Strides and low corner as Python ints, for index arithmetic on one cell (numpy scalars
    cost several times more there)."""
    return (*(int(v) for v in strides), *(int(v) for v in lo))


def _inside(rel: np.ndarray, pad: int, shape: np.ndarray) -> bool:
    """Every cell of ``rel`` (box coordinates) lies ``pad`` cells inside a box of ``shape``."""
    return bool(np.all(rel >= pad) and np.all(rel < shape - pad))


@lru_cache(maxsize=256)
def _step_arrays(geometry, carrying: Carry, base_foot: Foot, direction: Direction):
    """`_step_offsets` as arrays: cell offsets, target directions, target half-centre offsets from
    the anchor face's, and the Manhattan distance between the face centres (block sides)."""
    steps = _step_offsets(geometry, carrying, base_foot, direction)
    cells = np.array([c for c, _ in steps], dtype=np.int64).reshape(-1, 3)
    dirs = np.array([int(d) for _, d in steps], dtype=np.int64)
    vectors = np.array([d.vector for _, d in steps], dtype=np.int64).reshape(-1, 3)
    half = 2 * cells + vectors - np.asarray(direction.vector, dtype=np.int64)
    return cells, dirs, half, np.abs(half).sum(axis=1) / 2.0


@lru_cache(maxsize=256)
def _step_offsets(geometry, carrying: Carry, base_foot: Foot, direction: Direction):
    """(cell offset, direction) of every clear one-step target from an anchor facing ``direction``
    (docked with yaw 0), precomputed once per map and anchor direction."""
    rmap = reachability_map(geometry, carrying, base_foot=base_foot)
    anchor = Dock(Face((0, 0, 0), direction), 0)
    out = []
    for rel in rmap.faces(clear=True):
        f = to_absolute(rel, anchor)
        out.append((f.cell, f.direction))
    return tuple(out)
