"""Which cells a bottom-up builder can place (paper §IV-A, "Achievable structures").

The builder finishes a layer before the next and never removes a block, so
a block can only be placed attached to blocks already there: layer 0 rests
on the floor, and a 4-connected component of layer z is buildable when at
least one of its cells stands on a buildable cell of layer z - 1. Horizontal
overhangs (arches, cantilevers) pass; "upside-down L" cells, which need a
block above them first, fail, and so does everything resting only on them.
"""

from __future__ import annotations

import numpy as np
from scipy import ndimage

from ..errors import UnachievableStructureError
from ..lattice import Cell, Structure

_FOUR_CONNECTED = ndimage.generate_binary_structure(2, 1)


def supported_mask(structure: Structure) -> np.ndarray:
    """Bool grid like ``structure.grid``: True where the cell is buildable bottom-up."""
    grid = structure.grid
    ok = np.zeros_like(grid)
    below = np.ones(grid.shape[:2], dtype=bool) if structure.origin[2] == 0 else np.zeros(grid.shape[:2], bool)
    for k in range(grid.shape[2]):
        labels, count = ndimage.label(grid[:, :, k], structure=_FOUR_CONNECTED)
        if count:
            keep = np.zeros(count + 1, dtype=bool)
            keep[np.unique(labels[below & (labels > 0)])] = True
            keep[0] = False
            ok[:, :, k] = keep[labels]
        below = ok[:, :, k]
    return ok


def unsupported_cells(structure: Structure) -> tuple[Cell, ...]:
    """Cells the bottom-up builder can never place, sorted bottom-up (z, y, x)."""
    bad = structure.grid & ~supported_mask(structure)
    idx = np.argwhere(bad) + np.asarray(structure.origin)
    order = np.lexsort((idx[:, 0], idx[:, 1], idx[:, 2]))
    return tuple((int(x), int(y), int(z)) for x, y, z in idx[order])


def is_achievable(structure: Structure) -> bool:
    return not structure.grid[~supported_mask(structure)].any()


def require_achievable(structure: Structure, name: str = "structure") -> None:
    """Raise `UnachievableStructureError` naming the unsupported cells, if any."""
    cells = unsupported_cells(structure)
    if cells:
        raise UnachievableStructureError(cells, name)
