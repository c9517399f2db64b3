"""Pictures of a navigation: the structure, the footsteps, and the robot at each engaged stance."""

from __future__ import annotations

import numpy as np

from ..kinematics import Dock
from ..lattice import Structure
from .robot import _ON_TOP, plot_robot
from .structure import plot_structure


def plot_navigation(structure: Structure, navigation, geometry, *, title: str | None = None, ax=None):
    """Draw ``structure``, the footsteps of ``navigation`` (numbered) and the robot engaged after each step."""
    import matplotlib.pyplot as plt

    if ax is None:
        fig = plt.figure(figsize=(7, 6))
        ax = fig.add_subplot(projection="3d")
    plot_structure(structure, ax=ax)
    L = geometry.block_side
    path = navigation.path
    centres = np.array([f.centre(L) for f in path.faces]) / L
    ax.plot(*centres.T, "--", color="#2a6f97", lw=1.5, zorder=10**6)
    for k, c in enumerate(centres):  # over the robot, on a white box: a foot stands on every number
        ax.text(*c, str(k), color="#2a6f97", fontsize=8, fontweight="bold", zorder=_ON_TOP + 2, ha="center",
                va="center", bbox={"boxstyle": "round,pad=0.1", "fc": "white", "ec": "none", "alpha": 0.85})
    for step in path.steps:
        plot_robot(geometry, step.q_engaged, Dock(step.anchor, 0), base_foot=step.base_foot,
                   carrying=step.carrying, ax=ax)
    # plot_robot fits the axes to the robot; fit them back to the whole scene
    (x0, y0, _), (x1, y1, z1) = structure.bounding_box
    lo = np.minimum([x0, y0, 0], centres.min(axis=0)) - 1
    hi = np.maximum([x1 + 1, y1 + 1, z1 + 1], centres.max(axis=0)) + [1, 1, 2]
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_zlim(0, hi[2])
    ax.set_box_aspect(hi - [lo[0], lo[1], 0])
    ax.set_title(title or f"{path.start} -> {path.goal}: {path.inching} step{'s' * (path.inching != 1)}, "
                                f"{navigation.total_time_s:.0f} s")
    return ax.figure
