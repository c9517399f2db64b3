"""Built-in structures: the paper's shapes and a few test shapes.

Every generator returns a `Structure` (z up, lowest layer on the floor) and
its docstring gives the block count for the defaults. `BUILTINS` maps the
names the CLI accepts to zero-argument factories.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from .errors import InvalidStructureError, UnknownNameError
from .lattice import MAX_CELLS, Structure


MAX_SIDE = 1000
"""Longest side (cells) a generator accepts: a 1000 x 1000 x 100 grid is `lattice.MAX_CELLS`."""


def _positive(**values: int) -> None:
    for name, v in values.items():
        if not (isinstance(v, (int, np.integer)) and not isinstance(v, bool)) or v < 1:
            raise InvalidStructureError(f"{name} must be a positive integer, got {v!r}")
        if v > MAX_SIDE:
            raise InvalidStructureError(f"{name} = {v} is over the limit of {MAX_SIDE} cells")


def _grid(shape: tuple[int, int, int], fill: bool = False) -> np.ndarray:
    """A bool grid of ``shape``, refused before allocation when over `MAX_CELLS`."""
    n = int(np.prod(shape, dtype=object))
    if n > MAX_CELLS:
        raise InvalidStructureError(f"a {' x '.join(map(str, shape))} grid is {n:,} cells, "
                                    f"over the limit of {MAX_CELLS:,}")
    return np.full(shape, fill, dtype=bool)


def plane(width: int = 10, depth: int = 10) -> Structure:
    """One layer of ``width x depth`` blocks (paper §V: 10x10, 100 blocks)."""
    _positive(width=width, depth=depth)
    return Structure(_grid((width, depth, 1), fill=True))


def pyramid(base: int = 10, steps: int = 4, shrink: int = 2, floor: bool = True) -> Structure:
    """Stepped pyramid: an optional ``base x base`` floor, then centred square layers
    of side ``base, base - shrink, ...`` (``steps`` of them).

    The default is the paper's 316-block pyramid (§V): a 10x10 floor plus
    10x10, 8x8, 6x6 and 4x4 layers = 100 + 100 + 64 + 36 + 16.
    """
    _positive(base=base, steps=steps, shrink=shrink)
    sides = [base] * bool(floor) + [base - shrink * i for i in range(steps)]
    if sides[-1] < 1:
        raise InvalidStructureError(f"pyramid with base {base} cannot have {steps} steps shrinking by {shrink}")
    grid = _grid((base, base, len(sides)))
    for z, side in enumerate(sides):
        m = (base - side) // 2
        grid[m : m + side, m : m + side, z] = True
    return Structure(grid)


def cube(side: int = 3, hollow: bool = False) -> Structure:
    """A solid cube (``side**3`` blocks, 27 by default) or a hollow shell
    (``side**3 - (side - 2)**3``; 2,168 blocks for side 20)."""
    _positive(side=side)
    grid = _grid((side, side, side), fill=True)
    if hollow and side > 2:
        grid[1:-1, 1:-1, 1:-1] = False
    return Structure(grid)


def stairs(steps: int = 4, width: int = 2) -> Structure:
    """Solid stairs: column ``x = i`` is ``i + 1`` high, ``width`` deep
    (``width * steps * (steps + 1) / 2`` blocks; 20 by default)."""
    _positive(steps=steps, width=width)
    grid = _grid((steps, width, steps))
    for i in range(steps):
        grid[i, :, : i + 1] = True
    return Structure(grid)


def tower(side: int = 2, height: int = 8) -> Structure:
    """A square tower (``side**2 * height`` blocks; 32 by default)."""
    _positive(side=side, height=height)
    return Structure(_grid((side, side, height), fill=True))


def temple(width: int = 7, depth: int = 5, column_height: int = 3) -> Structure:
    """A platform, columns on every other perimeter cell, and a roof slab.

    The roof spans the gaps between columns: a legal horizontal overhang.
    Default: 35 platform + 10 columns x 3 + 35 roof = 100 blocks.
    """
    _positive(width=width, depth=depth, column_height=column_height)
    if width < 3 or depth < 3:
        raise InvalidStructureError("temple needs width and depth of at least 3")
    top = column_height + 1
    grid = _grid((width, depth, top + 1))
    grid[:, :, 0] = True
    grid[:, :, top] = True
    for x in range(width):
        for y in range(depth):
            on_edge_x = y in (0, depth - 1) and (x % 2 == 0 or x == width - 1)
            on_edge_y = x in (0, width - 1) and (y % 2 == 0 or y == depth - 1)
            if on_edge_x or on_edge_y:
                grid[x, y, 1:top] = True
    return Structure(grid)


def castle(size: int = 9, wall_height: int = 3, tower_height: int = 5) -> Structure:
    """Curtain walls around a courtyard, 2x2 corner towers, crenellated wall tops.

    Default: 9x9 footprint, walls 3 high, towers 5 high, crenels on every
    other wall cell: 152 blocks.
    """
    _positive(size=size, wall_height=wall_height, tower_height=tower_height)
    if size < 5 or tower_height <= wall_height:
        raise InvalidStructureError("castle needs size >= 5 and towers taller than the walls")
    grid = _grid((size, size, tower_height))
    ring = _grid((size, size))
    ring[[0, -1], :] = True
    ring[:, [0, -1]] = True
    grid[:, :, :wall_height] = ring[:, :, None]
    crenel = ring & ((np.add.outer(np.arange(size), np.arange(size)) % 2) == 0)
    if wall_height < tower_height:
        grid[:, :, wall_height] |= crenel
    for cx in (0, size - 2):
        for cy in (0, size - 2):
            grid[cx : cx + 2, cy : cy + 2, :] = True
    return Structure(grid)


def arch(span: int = 3, height: int = 3, depth: int = 1) -> Structure:
    """Two pillars ``height`` high with a lintel across a ``span``-cell gap.

    The lintel's middle cells hang over the gap, held by the pillars through
    their own layer: a legal horizontal overhang. Blocks:
    ``depth * (2 * height + span + 2)``; 11 by default.
    """
    _positive(span=span, height=height, depth=depth)
    grid = _grid((span + 2, depth, height + 1))
    grid[[0, -1], :, :height] = True
    grid[:, :, height] = True
    return Structure(grid)


def bridge(span: int = 6, width: int = 2, pier_height: int = 2, cantilever: int = 2) -> Structure:
    """A deck on two piers, running ``cantilever`` cells past each pier.

    Every deck cell off the piers is a horizontal overhang held through the
    deck layer. Blocks: ``width * (2 * pier_height + span + 2 + 2 * cantilever)``;
    32 by default.
    """
    _positive(span=span, width=width, pier_height=pier_height)
    if not isinstance(cantilever, (int, np.integer)) or isinstance(cantilever, bool) or not 0 <= cantilever <= MAX_SIDE:
        raise InvalidStructureError(f"cantilever must be an integer 0 to {MAX_SIDE}, got {cantilever!r}")
    length = span + 2 + 2 * cantilever
    grid = _grid((length, width, pier_height + 1))
    grid[[cantilever, cantilever + span + 1], :, :pier_height] = True
    grid[:, :, pier_height] = True
    return Structure(grid)


def upside_down_l() -> Structure:
    """A column with an arm whose tip hangs downward: the paper's unachievable
    "upside-down L" (§IV-A). 9 blocks; cells (3, 0, 1) and (3, 0, 2) hang
    under the arm with nothing below, so they are unsupported."""
    column = [(0, 0, z) for z in range(4)]
    arm = [(x, 0, 3) for x in range(1, 4)]
    hanging = [(3, 0, 1), (3, 0, 2)]
    return Structure.from_cells(column + arm + hanging)


def hook() -> Structure:
    """An upside-down L the paper's robot can build with a scaffold: a 2 x 2 tower 3 high, an arm
    2 wide reaching 3 columns out on top, and its tip hanging one block down. 20 blocks; (4, 0, 1)
    and (4, 1, 1) are unsupported (`smac check hook --scaffold`)."""
    tower = [(x, y, z) for x in range(2) for y in range(2) for z in range(3)]
    arm = [(x, y, 2) for x in range(2, 5) for y in range(2)]
    return Structure.from_cells(tower + arm + [(4, 0, 1), (4, 1, 1)])


@dataclass(frozen=True)
class Builtin:
    """A named built-in structure."""

    name: str
    factory: Callable[[], Structure]
    summary: str


BUILTINS: dict[str, Builtin] = {
    b.name: b
    for b in (
        Builtin("plane", plane, "10x10 plane (paper's scalability run)"),
        Builtin("pyramid", pyramid, "paper's 316-block stepped pyramid"),
        Builtin("cube", cube, "solid 3x3x3 cube"),
        Builtin("hollow-cube", lambda: cube(20, hollow=True), "20x20x20 hollow cube (benchmark)"),
        Builtin("stairs", stairs, "4-step stairs, 2 deep"),
        Builtin("tower", tower, "2x2 tower, 8 high"),
        Builtin("temple", temple, "platform, columns and roof"),
        Builtin("castle", castle, "walls, corner towers, crenellations"),
        Builtin("arch", arch, "two pillars and a lintel (legal overhang)"),
        Builtin("bridge", bridge, "deck on two piers with cantilevers (legal overhang)"),
        Builtin("upside-down-l", upside_down_l, "unachievable upside-down L overhang"),
        Builtin("hook", hook, "2x2 tower, arm with a hanging tip (builds with --scaffold)"),
    )
}


def get(name: str) -> Structure:
    """The built-in structure called ``name``; `UnknownNameError` lists the choices."""
    key = name.strip().lower().replace("_", "-")
    if key not in BUILTINS:
        shown = repr(name) if len(name) <= 60 else repr(name[:57]) + "..."
        raise UnknownNameError(
            f"unknown structure {shown}: not a built-in ({', '.join(BUILTINS)}) "
            f"and not a file path ending in .npy, .json, .vox, .stl or .obj"
        )
    return BUILTINS[key].factory()
