"""3-D voxel pictures of structures."""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np

from ..lattice import Cell, Structure

BLOCK_COLOUR = "#8fb3d9"
HIGHLIGHT_COLOUR = "#d62728"


def plot_structure(structure: Structure, *, highlight: Iterable[Cell] = (), title: str | None = None,
                   ax=None):
    """Draw blocks as voxels, cells in ``highlight`` in red; returns the matplotlib Figure.

    Axes are in lattice cells (block side = 1), z up, equal aspect.
    """
    import matplotlib.pyplot as plt
    from matplotlib.ticker import MaxNLocator

    if ax is None:
        fig = plt.figure(figsize=(6, 5))
        ax = fig.add_subplot(projection="3d")
    fig = ax.figure
    grid = structure.grid
    colours = np.empty(grid.shape, dtype=object)
    colours[grid] = BLOCK_COLOUR
    origin = np.asarray(structure.origin)
    for cell in highlight:
        i, j, k = np.asarray(cell) - origin
        colours[i, j, k] = HIGHLIGHT_COLOUR
    edges = np.indices(np.asarray(grid.shape) + 1).astype(float) + origin[:, None, None, None]
    ax.voxels(*edges, grid, facecolors=colours, edgecolor="#33333355", linewidth=0.3)
    ax.set_box_aspect(grid.shape)
    for axis in (ax.xaxis, ax.yaxis, ax.zaxis):
        axis.set_major_locator(MaxNLocator(integer=True))
    ax.set_xlabel("x [L]")
    ax.set_ylabel("y [L]")
    ax.set_zlabel("z [L]")
    if title:
        ax.set_title(title)
    return fig
