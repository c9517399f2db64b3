"""A seeded corpus of random achievable structures: the bank every planner and executor must pass.

`random_structure` draws one structure of a named kind from a numpy
`Generator`; `corpus` draws ``n`` of them, kinds in turn. Every structure
rests on the floor with its bounding box's low corner at the origin, is
non-empty, and is achievable by the bottom-up builder (paper
§IV-A, "Achievable structures"): each 4-connected component of a layer
touches a buildable cell of the layer below. A draw that is not (only a
city's skybridge can float) is repaired deterministically: its unsupported
cells are dropped. Layer-0 cells are always supported, and every kind puts
blocks on the floor, so the repair never empties a structure.

The kinds and their size limits (``MAX_DIMS`` gives the bounding box, x y z,
in cells):

``pillar``      one 1x1 column 1..10 high, or 2..4 separate columns 1..10 high
                on a 5x5 area (on even cells, so no two touch).            5 x 5 x 10
``tower``       a solid w x d tower, w, d in 1..3, 2..10 high.            3 x 3 x 10
``stairs``      solid stairs of 2..8 steps, rise 1, run 1..2, width 1..4,
                climbing +x, +y, or an L: some steps along +x, the rest
                turning along +y.                                           16 x 18 x 8
``plinth``      a w x d plinth (w, d in 2..10) 1..2 high with 1..4 towers
                (footprints 1..3 a side) standing on it, up to 10 high.    10 x 10 x 10
``hollow-box``  the walls of a w x d x h box (w, d in 3..10, h in 1..6);
                when h >= 2, maybe a roof as its top layer (each roof cell
                off the walls overhangs the courtyard, held through the
                roof layer, which rests on the walls) and maybe a door, one
                cell wide and 1..h-1 high, in a wall away from the corners. 10 x 10 x 6
``arch``        two pillars and a lintel across a gap (a legal overhang: the
                lintel layer rests on the pillar tops), span 1..5, height
                2..6 overall (pillars 1..5 plus the lintel), depth 1..2,
                along x or y.                                               7 x 7 x 6
``city``        a footprint of 6..20 a side, either a one-layer base slab
                with buildings on it or empty ground-level streets (one
                cell wide, between square lots 3..6 a side) with buildings
                in the lots; 2..15 buildings (footprints up to 5x5 on the
                slab, up to a lot in the streets; they may merge) up to 12
                layers high, and 0..3 one-layer skybridges between building
                centres at a random level 1..11 (a bridge that reaches no
                building tall enough floats and is dropped).                20 x 20 x 12

Reproducibility: the draws use only the generator passed in. Structure
``i`` of ``corpus(n, seed, kinds)`` is
``random_structure(kinds[i % len(kinds)], np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(i,))))``
(the i-th child of ``SeedSequence(seed).spawn``), named ``f"{kind}-{i}"``, so
the same seed gives the same corpus and ``corpus(n, seed)[:k] == corpus(k, seed)``.
Kinds in turn, not at random, so any ``n >= len(kinds)`` covers every kind.

Stage: planning (it uses `planning.achievability`); only tests and benchmarks import it.
"""

from __future__ import annotations

import operator
from collections.abc import Callable, Sequence

import numpy as np

from .errors import InvalidInputError, UnknownNameError
from .lattice import Structure
from .planning.achievability import is_achievable, supported_mask
from .structures import arch as _arch

KINDS: tuple[str, ...] = ("pillar", "tower", "stairs", "plinth", "hollow-box", "arch", "city")

MAX_DIMS: dict[str, tuple[int, int, int]] = {
    "pillar": (5, 5, 10),
    "tower": (3, 3, 10),
    "stairs": (16, 18, 8),
    "plinth": (10, 10, 10),
    "hollow-box": (10, 10, 6),
    "arch": (7, 7, 6),
    "city": (20, 20, 12),
}
"""Largest bounding box (x, y, z cells) each kind can draw."""


def _columns(heights: np.ndarray) -> np.ndarray:
    """Bool grid ``[x, y, z]`` with column (x, y) filled from the floor to ``heights[x, y]``."""
    top = max(int(heights.max()), 1)
    return np.arange(top)[None, None, :] < heights[:, :, None]


def _int(rng: np.random.Generator, lo: int, hi: int) -> int:
    """A uniform integer in ``lo..hi``, both inclusive."""
    return int(rng.integers(lo, hi + 1))


def _pillar(rng: np.random.Generator) -> np.ndarray:
    if rng.random() < 0.5:
        return np.ones((1, 1, _int(rng, 1, 10)), dtype=bool)
    spots = [(x, y) for x in (0, 2, 4) for y in (0, 2, 4)]
    heights = np.zeros((5, 5), dtype=int)
    for s in rng.choice(len(spots), size=_int(rng, 2, 4), replace=False):
        heights[spots[s]] = _int(rng, 1, 10)
    return _columns(heights)


def _tower(rng: np.random.Generator) -> np.ndarray:
    return np.ones((_int(rng, 1, 3), _int(rng, 1, 3), _int(rng, 2, 10)), dtype=bool)


def _stairs(rng: np.random.Generator) -> np.ndarray:
    steps, run, width = _int(rng, 2, 8), _int(rng, 1, 2), _int(rng, 1, 4)
    shape = ("+x", "+y", "L")[_int(rng, 0, 2)]
    if shape != "L":
        heights = np.repeat((np.arange(steps * run) // run + 1)[:, None], width, axis=1)
        return _columns(heights if shape == "+x" else heights.T)
    k = _int(rng, 1, steps - 1)  # steps along +x; the rest turn along +y at the far end
    length = k * run
    shift = max(0, width - length)  # the second leg is `width` wide and ends at x = length
    heights = np.zeros((length + shift, width + (steps - k) * run), dtype=int)
    heights[shift:, :width] = (np.arange(length) // run + 1)[:, None]
    for j in range(steps - k):
        heights[shift + length - width : shift + length, width + j * run : width + (j + 1) * run] = k + j + 1
    return _columns(heights)


def _plinth(rng: np.random.Generator) -> np.ndarray:
    w, d, base = _int(rng, 2, 10), _int(rng, 2, 10), _int(rng, 1, 2)
    heights = np.full((w, d), base)
    for _ in range(_int(rng, 1, 4)):
        tw, td = _int(rng, 1, min(3, w)), _int(rng, 1, min(3, d))
        x, y = _int(rng, 0, w - tw), _int(rng, 0, d - td)
        patch = heights[x : x + tw, y : y + td]
        np.maximum(patch, _int(rng, base + 1, 10), out=patch)
    return _columns(heights)


def _hollow_box(rng: np.random.Generator) -> np.ndarray:
    w, d, h = _int(rng, 3, 10), _int(rng, 3, 10), _int(rng, 1, 6)
    grid = np.zeros((w, d, h), dtype=bool)
    grid[[0, -1], :, :] = True
    grid[:, [0, -1], :] = True
    if h >= 2 and rng.random() < 0.5:
        grid[:, :, h - 1] = True  # roof
    if h >= 2 and rng.random() < 0.5:
        side, high = _int(rng, 0, 3), _int(rng, 1, h - 1)
        if side < 2:  # a wall along x (y = 0 or y = d - 1)
            grid[_int(rng, 1, w - 2), 0 if side == 0 else d - 1, :high] = False
        else:  # a wall along y
            grid[0 if side == 2 else w - 1, _int(rng, 1, d - 2), :high] = False
    return grid


def _arch_grid(rng: np.random.Generator) -> np.ndarray:
    grid = _arch(span=_int(rng, 1, 5), height=_int(rng, 2, 6) - 1, depth=_int(rng, 1, 2)).to_array()
    return grid if rng.random() < 0.5 else np.transpose(grid, (1, 0, 2))


def _city(rng: np.random.Generator) -> np.ndarray:
    w, d = _int(rng, 6, 20), _int(rng, 6, 20)
    slab = rng.random() < 0.5
    heights = np.full((w, d), 1 if slab else 0)
    boxes: list[tuple[int, int, int, int, int]] = []  # x, y, width, depth, top
    if slab:
        for _ in range(_int(rng, 2, 15)):
            bw, bd = _int(rng, 1, 5), _int(rng, 1, 5)
            boxes.append((_int(rng, 0, w - bw), _int(rng, 0, d - bd), bw, bd, _int(rng, 2, 12)))
    else:
        lot = _int(rng, 3, 6)
        lots_x = [(s, min(s + lot, w)) for s in range(0, w, lot + 1)]
        lots_y = [(s, min(s + lot, d)) for s in range(0, d, lot + 1)]
        for _ in range(_int(rng, 2, 15)):
            (x0, x1), (y0, y1) = lots_x[_int(rng, 0, len(lots_x) - 1)], lots_y[_int(rng, 0, len(lots_y) - 1)]
            bw, bd = _int(rng, 1, x1 - x0), _int(rng, 1, y1 - y0)
            boxes.append((_int(rng, x0, x1 - bw), _int(rng, y0, y1 - bd), bw, bd, _int(rng, 1, 12)))
    for x, y, bw, bd, top in boxes:
        patch = heights[x : x + bw, y : y + bd]
        np.maximum(patch, top, out=patch)
    grid = np.zeros((w, d, 12), dtype=bool)
    grid[:, :, : int(heights.max())] = _columns(heights)
    for _ in range(_int(rng, 0, 3)):
        i, j = rng.choice(len(boxes), size=2, replace=False)
        (ax, ay), (bx, by) = ((b[0] + (b[2] - 1) // 2, b[1] + (b[3] - 1) // 2) for b in (boxes[i], boxes[j]))
        z = _int(rng, 1, 11)
        grid[min(ax, bx) : max(ax, bx) + 1, ay, z] = True
        grid[bx, min(ay, by) : max(ay, by) + 1, z] = True
    return grid


_DRAWS: dict[str, Callable[[np.random.Generator], np.ndarray]] = {
    "pillar": _pillar,
    "tower": _tower,
    "stairs": _stairs,
    "plinth": _plinth,
    "hollow-box": _hollow_box,
    "arch": _arch_grid,
    "city": _city,
}
"""Each kind's raw draw: a bool grid ``[x, y, z]`` (z = 0 on the floor), not yet repaired."""


def _repair(structure: Structure) -> Structure:
    """Drop unsupported cells until the structure is achievable (one pass suffices:
    removing a whole unsupported component leaves every supported cell supported)."""
    while not is_achievable(structure):
        structure = Structure(structure.grid & supported_mask(structure), structure.origin)
    return structure


def _kind(kind: object) -> str:
    key = kind.strip().lower().replace("_", "-") if isinstance(kind, str) else None
    if key not in _DRAWS:
        raise UnknownNameError(f"unknown structure kind {kind!r}; choose one of {', '.join(KINDS)}")
    return key


def random_structure(kind: str, rng: np.random.Generator) -> Structure:
    """One achievable structure of ``kind`` (see the module docstring), drawn from ``rng`` alone.

    The result rests on the floor with its bounding box's low corner at
    (0, 0, 0) and fits in ``MAX_DIMS[kind]``. ``kind`` is matched like the
    built-in names (case and ``_``/``-`` do not matter).
    """
    key = _kind(kind)
    if not isinstance(rng, np.random.Generator):
        raise InvalidInputError(
            f"rng must be a numpy Generator, got {type(rng).__name__}; pass e.g. np.random.default_rng(0)"
        )
    s = _repair(Structure(_DRAWS[key](rng)))
    return s.translated(-s.origin[0], -s.origin[1])


def corpus(n: int, seed: int = 0, kinds: Sequence[str] = KINDS) -> list[tuple[str, Structure]]:
    """``n`` named achievable structures, ``kinds`` in turn, reproducible from ``seed``.

    Structure ``i`` is ``(f"{kind}-{i}", random_structure(kind, rng_i))`` with
    ``kind = kinds[i % len(kinds)]`` and ``rng_i`` seeded by
    ``SeedSequence(seed, spawn_key=(i,))``, so a shorter corpus is a prefix
    of a longer one. ``kinds`` may also be a single kind name.
    """
    try:
        count, root = operator.index(n), operator.index(seed)
    except TypeError:
        raise InvalidInputError(f"n and seed must be integers, got n={n!r}, seed={seed!r}") from None
    if isinstance(n, bool) or isinstance(seed, bool):
        raise InvalidInputError(f"n and seed must be integers, not booleans (n={n!r}, seed={seed!r})")
    if count < 0:
        raise InvalidInputError(f"n must be >= 0, got {n}")
    if root < 0:
        raise InvalidInputError(f"seed must be >= 0, got {seed}; e.g. corpus({count}, seed=0)")
    chosen = (_kind(kinds),) if isinstance(kinds, str) else tuple(_kind(k) for k in kinds)
    if not chosen:
        raise InvalidInputError(f"kinds is empty; pass some of {', '.join(KINDS)} (default: all)")
    out: list[tuple[str, Structure]] = []
    for i in range(count):
        kind = chosen[i % len(chosen)]
        rng = np.random.default_rng(np.random.SeedSequence(root, spawn_key=(i,)))
        out.append((f"{kind}-{i}", random_structure(kind, rng)))
    return out
