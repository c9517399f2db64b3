"""The block lattice: cells, the six face directions, faces, and `Structure`.

Conventions:

* A cell is an integer triple ``(x, y, z)``; z points up (against gravity).
* Cell ``(x, y, z)`` occupies ``[x, x+1] x [y, y+1] x [z, z+1]`` in units of
  the block side ``L``, so its centre is at ``(c + 0.5) * L`` metres.
* The floor fills ``z < 0``: layer 0 rests on it, and no cell may have z < 0.
  The floor surface under cell ``(x, y, 0)`` is the face ``Face((x, y, -1), +z)``.
"""

from __future__ import annotations

import enum
from collections.abc import Iterable, Iterator
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from .errors import InvalidStructureError

Cell = tuple[int, int, int]

MAX_CELLS = 10**8
"""Largest dense grid accepted (cells of the bounding box), about 100 MB as bool."""

MAX_COORDINATE = 10**6
"""Largest |x|, |y|, |z| of a cell or face: far beyond any grid `MAX_CELLS` allows, and small
enough that every sum of coordinates stays exact in int64 and float64."""


class Direction(enum.IntEnum):
    """The six face directions of a cubic block, as outward unit normals."""

    PX = 0
    NX = 1
    PY = 2
    NY = 3
    PZ = 4
    NZ = 5

    @property
    def axis(self) -> int:
        """0, 1 or 2 for x, y, z."""
        return self.value // 2

    @property
    def sign(self) -> int:
        """+1 or -1."""
        return 1 - 2 * (self.value % 2)

    @property
    def vector(self) -> Cell:
        """The unit offset ``(dx, dy, dz)`` toward the neighbouring cell."""
        return _VECTORS[self.value]

    @property
    def opposite(self) -> Direction:
        return Direction(self.value ^ 1)

    @property
    def label(self) -> str:
        """``'+x'``, ``'-z'`` ..., the spelling used in files and on the CLI."""
        return ("+" if self.sign > 0 else "-") + "xyz"[self.axis]

    @classmethod
    def parse(cls, text: str) -> Direction:
        """Read ``'+x'``, ``'-z'``, ``'x'`` (= +x), ``'PX'`` or ``'nz'``."""
        t = text.strip().lower()
        if t in ("x", "y", "z"):
            t = "+" + t
        aliases = {d.label: d for d in cls} | {d.name.lower(): d for d in cls}
        if t not in aliases:
            raise InvalidStructureError(
                f"unknown face direction {text!r}; expected one of {', '.join(d.label for d in cls)}"
            )
        return aliases[t]


_VECTORS: tuple[Cell, ...] = ((1, 0, 0), (-1, 0, 0), (0, 1, 0), (0, -1, 0), (0, 0, 1), (0, 0, -1))
DIRECTIONS: tuple[Direction, ...] = tuple(Direction)
LATERAL: tuple[Direction, ...] = (Direction.PX, Direction.NX, Direction.PY, Direction.NY)


def offset(cell: Cell, direction: Direction, k: int = 1) -> Cell:
    """The cell ``k`` cells from ``cell`` in ``direction`` (the next one across its face by default)."""
    dx, dy, dz = direction.vector
    return (cell[0] + k * dx, cell[1] + k * dy, cell[2] + k * dz)


def manhattan(a: Cell, b: Cell) -> int:
    """Lattice (L1) distance between two cells, in cells."""
    return abs(a[0] - b[0]) + abs(a[1] - b[1]) + abs(a[2] - b[2])


@dataclass(frozen=True, order=True)
class Face:
    """One face of a block: the cell it belongs to and its outward direction."""

    cell: Cell
    direction: Direction

    @property
    def facing_cell(self) -> Cell:
        """The cell the face looks into (empty for an exposed face)."""
        return offset(self.cell, self.direction)

    @property
    def on_floor(self) -> bool:
        """True for the floor surface (a face of the floor, z = -1, facing up)."""
        return self.cell[2] < 0

    def centre(self, block_side: float) -> np.ndarray:
        """Face centre in metres, for blocks of side ``block_side`` (m)."""
        c = np.asarray(self.cell, dtype=float) + 0.5
        return (c + 0.5 * np.asarray(self.direction.vector, dtype=float)) * block_side

    def normal(self) -> np.ndarray:
        """Outward unit normal."""
        return np.asarray(self.direction.vector, dtype=float)

    def __str__(self) -> str:
        x, y, z = self.cell
        return f"{x},{y},{z},{self.direction.label}"

    @classmethod
    def parse(cls, text: str) -> Face:
        """Read ``'X,Y,Z,DIR'`` such as ``'3,0,1,+z'``."""
        parts = [p.strip() for p in text.split(",")]
        if len(parts) != 4:
            raise InvalidStructureError(f"face {text!r} must be X,Y,Z,DIR such as 3,0,1,+z")
        try:
            cell = (int(parts[0]), int(parts[1]), int(parts[2]))
        except ValueError:
            raise InvalidStructureError(f"face {text!r}: X, Y and Z must be integers") from None
        if any(abs(v) > MAX_COORDINATE for v in cell):
            raise InvalidStructureError(f"face {text!r}: coordinates must be within +-{MAX_COORDINATE:,}")
        return cls(cell, Direction.parse(parts[3]))


class Structure:
    """An immutable set of occupied lattice cells.

    Backed by a dense bool grid over the bounding box plus the cell of its
    index ``[0, 0, 0]`` (``origin``). Equal structures hold the same cells;
    structures are hashable and can key caches. ``add``/``remove`` return a
    new structure.
    """

    def __init__(self, grid: np.ndarray, origin: Iterable[int] = (0, 0, 0)):
        """Build from a 3-D bool grid indexed ``[x, y, z]`` whose index 0 sits at ``origin``.

        Prefer `from_cells` or `from_array`; this constructor trims the grid
        to its bounding box and checks it.
        """
        g = np.asarray(grid)
        if g.ndim != 3:
            raise InvalidStructureError(f"expected a 3-D grid, got {g.ndim}-D with shape {g.shape}")
        if g.dtype != bool:
            raise InvalidStructureError(f"grid must be boolean, got {g.dtype}")
        o = tuple(int(v) for v in origin)
        if len(o) != 3:
            raise InvalidStructureError(f"origin must have 3 integers, got {origin!r}")
        if not g.any():
            raise InvalidStructureError("structure contains no blocks")
        lo, hi = _occupied_bounds(g)
        g = np.ascontiguousarray(g[lo[0] : hi[0], lo[1] : hi[1], lo[2] : hi[2]])
        g.flags.writeable = False
        o = (o[0] + lo[0], o[1] + lo[1], o[2] + lo[2])
        _check_coordinates(o, g.shape)
        if o[2] < 0:
            raise InvalidStructureError(f"cells below the floor (z = {o[2]} < 0)")
        self._grid = g
        self._origin = o

    # ---- construction -------------------------------------------------------
    @classmethod
    def from_cells(cls, cells: Iterable[Iterable[int]]) -> Structure:
        """Build from integer cells ``(x, y, z)``; duplicates are merged."""
        try:
            arr = np.asarray(list(cells))
        except (TypeError, ValueError):  # ragged rows, or values numpy cannot hold
            raise InvalidStructureError("cells must be (x, y, z) triples of integers") from None
        if arr.size == 0:
            raise InvalidStructureError("structure contains no blocks")
        if arr.ndim != 2 or arr.shape[1] != 3:
            raise InvalidStructureError(f"cells must be (x, y, z) triples, got shape {arr.shape}")
        arr = _integer_cells(arr)
        lo = arr.min(axis=0)
        shape = tuple(int(s) for s in arr.max(axis=0) - lo + 1)
        _check_size(shape)
        grid = np.zeros(shape, dtype=bool)
        grid[tuple((arr - lo).T)] = True
        return cls(grid, lo)

    @classmethod
    def from_array(
        cls,
        array: np.ndarray,
        up_axis: int = 2,
        *,
        origin: Iterable[int] = (0, 0, 0),
        drop_empty_bottom: bool = True,
    ) -> Structure:
        """Build from a 3-D 0/1 (or bool) voxel array whose axis ``up_axis`` points up.

        The array is turned by a cyclic axis permutation (a proper rotation,
        so handedness is kept) to put ``up_axis`` last: for ``up_axis=1``,
        array axes (0, 1, 2) become (y, z, x). Empty bottom layers are dropped
        so the lowest block sits on the floor (z = 0) unless
        ``drop_empty_bottom`` is False. Index ``[0, 0, 0]`` of the turned array
        is the cell ``origin``.
        """
        a = np.asarray(array)
        if a.ndim != 3:
            raise InvalidStructureError(f"expected a 3-D voxel array, got {a.ndim}-D with shape {a.shape}")
        if up_axis not in (0, 1, 2):
            raise InvalidStructureError(f"up_axis must be 0, 1 or 2, got {up_axis}")
        _check_size(a.shape)
        a = np.transpose(a, ((up_axis + 1) % 3, (up_axis + 2) % 3, up_axis))
        grid = _as_bool_grid(a)
        o = [int(v) for v in origin]
        if drop_empty_bottom and grid.any():
            first = int(np.argmax(grid.any(axis=(0, 1))))
            grid = grid[:, :, first:]
        return cls(grid, o)

    # ---- basic protocol ----------------------------------------------------
    @property
    def origin(self) -> Cell:
        """The cell of grid index ``[0, 0, 0]`` (the bounding box's low corner)."""
        return self._origin

    @property
    def grid(self) -> np.ndarray:
        """Read-only bool grid indexed ``[x - ox, y - oy, z - oz]`` over the bounding box."""
        return self._grid

    def to_array(self) -> np.ndarray:
        """A writable copy of `grid` (x, y, z axes, z up)."""
        return self._grid.copy()

    @cached_property
    def cells(self) -> tuple[Cell, ...]:
        """Occupied cells, sorted bottom-up: by z, then y, then x."""
        idx = np.argwhere(self._grid) + np.asarray(self._origin)
        order = np.lexsort((idx[:, 0], idx[:, 1], idx[:, 2]))
        return tuple((int(x), int(y), int(z)) for x, y, z in idx[order])

    @cached_property
    def _cell_set(self) -> frozenset[Cell]:
        return frozenset(self.cells)

    def __len__(self) -> int:
        return int(np.count_nonzero(self._grid))

    def __iter__(self) -> Iterator[Cell]:
        return iter(self.cells)

    def __contains__(self, cell: object) -> bool:
        try:
            x, y, z = cell  # type: ignore[misc]
            i, j, k = int(x) - self._origin[0], int(y) - self._origin[1], int(z) - self._origin[2]
        except (TypeError, ValueError):
            return False
        sx, sy, sz = self._grid.shape
        return 0 <= i < sx and 0 <= j < sy and 0 <= k < sz and bool(self._grid[i, j, k])

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Structure):
            return NotImplemented
        return self._origin == other._origin and np.array_equal(self._grid, other._grid)

    def __hash__(self) -> int:
        return hash((self._origin, self._grid.shape, self._grid.tobytes()))

    def __repr__(self) -> str:
        return f"Structure({len(self)} blocks, dims={self.dims}, origin={self._origin})"

    # ---- geometry ----------------------------------------------------------
    @property
    def dims(self) -> Cell:
        """Bounding-box size ``(nx, ny, nz)`` in cells."""
        sx, sy, sz = self._grid.shape
        return (sx, sy, sz)

    @property
    def bounding_box(self) -> tuple[Cell, Cell]:
        """Lowest and highest occupied cell corners, both inclusive."""
        lo = self._origin
        return lo, (lo[0] + self.dims[0] - 1, lo[1] + self.dims[1] - 1, lo[2] + self.dims[2] - 1)

    @property
    def layers(self) -> int:
        """Number of layers from the floor to the top block (top z + 1)."""
        return self._origin[2] + self.dims[2]

    def layer(self, z: int) -> tuple[Cell, ...]:
        """Cells of layer ``z``, sorted by y then x."""
        ox, oy, _ = self._origin
        ij = np.argwhere(self.layer_grid(z).T)  # transposed: rows come out sorted by y, then x
        return tuple((int(i) + ox, int(j) + oy, z) for j, i in ij)

    def layer_grid(self, z: int) -> np.ndarray:
        """Bool grid ``[x - ox, y - oy]`` of layer z over the bounding box (all False outside)."""
        k = z - self._origin[2]
        if 0 <= k < self.dims[2]:
            return self._grid[:, :, k].copy()
        return np.zeros(self.dims[:2], dtype=bool)

    def neighbours(self, cell: Cell) -> tuple[Cell, ...]:
        """Occupied cells sharing a face with ``cell``, in `DIRECTIONS` order."""
        return tuple(n for d in DIRECTIONS if (n := offset(cell, d)) in self)

    def adjacent_pairs(self) -> int:
        """Number of unordered pairs of occupied cells sharing a face."""
        g = self._grid
        return int(
            np.count_nonzero(g[1:] & g[:-1])
            + np.count_nonzero(g[:, 1:] & g[:, :-1])
            + np.count_nonzero(g[:, :, 1:] & g[:, :, :-1])
        )

    def exposed_faces(self, *, include_floor_contact: bool = True) -> tuple[Face, ...]:
        """Faces not shared with another block, sorted by cell then direction.

        Their count is ``6 n - 2 * adjacent_pairs()``. With
        ``include_floor_contact=False`` the bottom faces of layer 0, which
        rest on the floor, are left out (a foot cannot reach them).
        """
        padded = np.pad(self._grid, 1)
        inner = padded[1:-1, 1:-1, 1:-1]
        o = np.asarray(self._origin)
        out: list[Face] = []
        for d in DIRECTIONS:
            dx, dy, dz = d.vector
            shifted = padded[1 + dx : padded.shape[0] - 1 + dx,
                             1 + dy : padded.shape[1] - 1 + dy,
                             1 + dz : padded.shape[2] - 1 + dz]
            mask = inner & ~shifted
            for x, y, z in np.argwhere(mask) + o:
                if not include_floor_contact and d is Direction.NZ and z == 0:
                    continue
                out.append(Face((int(x), int(y), int(z)), d))
        out.sort()
        return tuple(out)

    # ---- editing -----------------------------------------------------------
    def add(self, *cells: Cell) -> Structure:
        """A new structure with ``cells`` added; each must be empty now."""
        taken = [c for c in cells if c in self]
        if taken:
            raise InvalidStructureError(f"cannot add {list(taken[0])}: already occupied")
        if not cells:
            return self
        new = _integer_cells(np.asarray([tuple(c) for c in cells]).reshape(-1, 3))
        o = np.asarray(self._origin)
        lo = np.minimum(o, new.min(axis=0))
        shape = np.maximum(o + np.asarray(self._grid.shape), new.max(axis=0) + 1) - lo
        _check_size(shape)
        grid = np.zeros(tuple(int(v) for v in shape), dtype=bool)  # grid edits: no per-cell Python work
        at = o - lo
        grid[at[0]:at[0] + self._grid.shape[0], at[1]:at[1] + self._grid.shape[1], at[2]:at[2] + self._grid.shape[2]] = self._grid
        grid[tuple((new - lo).T)] = True
        return Structure(grid, lo)

    def remove(self, *cells: Cell) -> Structure:
        """A new structure with ``cells`` removed; each must be occupied now."""
        missing = [c for c in cells if c not in self]
        if missing:
            raise InvalidStructureError(f"cannot remove {list(missing[0])}: no block there")
        grid = self._grid.copy()
        o = self._origin
        for x, y, z in cells:
            grid[int(x) - o[0], int(y) - o[1], int(z) - o[2]] = False
        return Structure(grid, o)

    def translated(self, dx: int, dy: int, dz: int = 0) -> Structure:
        """The same shape moved by whole cells."""
        x, y, z = self._origin
        return Structure(self._grid, (x + dx, y + dy, z + dz))


def _occupied_bounds(grid: np.ndarray) -> tuple[list[int], list[int]]:
    lo, hi = [], []
    for axis in range(3):
        others = tuple(a for a in range(3) if a != axis)
        used = np.flatnonzero(grid.any(axis=others))
        lo.append(int(used[0]))
        hi.append(int(used[-1]) + 1)
    return lo, hi


def _integer_cells(arr: np.ndarray) -> np.ndarray:
    """An (n, 3) array of cells as int64, every coordinate an integer within `MAX_COORDINATE`."""
    if arr.dtype == object:  # Python ints too big for int64, or mixed types
        values = arr.ravel().tolist()
        if not all(isinstance(v, int) and not isinstance(v, bool) for v in values):
            raise InvalidStructureError("cell coordinates must be integers")
        if any(abs(v) > MAX_COORDINATE for v in values):
            raise InvalidStructureError(f"cell coordinates must be within +-{MAX_COORDINATE:,}")
        return np.asarray(values, dtype=np.int64).reshape(arr.shape)
    if arr.dtype.kind not in "iuf":  # bool, complex, timedelta, strings ...
        raise InvalidStructureError("cell coordinates must be integers")
    if arr.dtype.kind == "f" and not (np.all(np.isfinite(arr)) and np.all(arr == np.round(arr))):
        raise InvalidStructureError("cell coordinates must be integers")
    if np.any(arr < -MAX_COORDINATE) or np.any(arr > MAX_COORDINATE):
        raise InvalidStructureError(f"cell coordinates must be within +-{MAX_COORDINATE:,}")
    return arr.astype(np.int64)


def _check_coordinates(origin: Cell, shape: tuple[int, ...]) -> None:
    """Every cell of a grid of ``shape`` placed at ``origin`` lies within `MAX_COORDINATE`."""
    if any(o < -MAX_COORDINATE or o + n - 1 > MAX_COORDINATE for o, n in zip(origin, shape)):
        raise InvalidStructureError(f"cell coordinates must be within +-{MAX_COORDINATE:,}; "
                                    f"a grid of {' x '.join(map(str, shape))} at {list(origin)} is not")


def _check_size(shape: Iterable[int]) -> None:
    dims = [int(s) for s in shape]
    n = int(np.prod(dims, dtype=object))
    if n > MAX_CELLS:
        raise InvalidStructureError(
            f"grid of {' x '.join(map(str, dims))} = {n:,} cells exceeds the limit of {MAX_CELLS:,}"
        )


def _as_bool_grid(a: np.ndarray) -> np.ndarray:
    """0/1 or bool values to a bool grid; anything else is refused with the culprit."""
    if a.dtype == bool:
        raw = a.view(np.uint8)  # a bool read from a file may hold any byte; only 0 and 1 are booleans
        if (raw > 1).any():
            raise InvalidStructureError(f"voxel values must be 0 or 1; found the byte {int(raw.max())} in a boolean "
                                        f"array ({int((raw > 1).sum())} cells)")
        return a
    if a.dtype.kind not in "iuf":  # numpy counts timedelta64 as an integer type
        raise InvalidStructureError(f"voxel values must be 0/1 or boolean, got dtype {a.dtype}")
    if np.issubdtype(a.dtype, np.floating) and np.isnan(a).any():
        raise InvalidStructureError(f"voxel array contains NaN ({int(np.isnan(a).sum())} cells)")
    bad = (a != 0) & (a != 1)
    if bad.any():
        first = a[bad].flat[0]
        raise InvalidStructureError(
            f"voxel values must be 0 or 1; found {first!r} ({int(bad.sum())} non-binary cells)"
        )
    return a == 1
