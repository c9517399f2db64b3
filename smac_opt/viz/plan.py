"""Per-layer pictures of a construction plan: divisions, queue order, claims, ferry routes."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

MAX_PANELS = 24
"""Most layers drawn in one figure; taller plans show evenly spaced layers."""
MAX_LABELLED = 80
"""Layers with more divisions than this get no per-division text."""


def _layers_to_draw(plan, layers: Sequence[int] | None) -> list:
    by_z = {layer.z: layer for layer in plan.layers}
    if layers is not None:
        return [by_z[z] for z in layers if z in by_z]
    out = list(plan.layers)
    if len(out) > MAX_PANELS:
        keep = np.unique(np.linspace(0, len(out) - 1, MAX_PANELS).round().astype(int))
        out = [out[i] for i in keep]
    return out


def _colours(layer) -> dict[int, int]:
    """Palette index per division: a greedy colouring of the division adjacency graph, so that
    neighbouring divisions differ (ten colours are plenty for these near-planar graphs)."""
    import networkx as nx

    g = nx.Graph(layer.adjacency)
    g.add_nodes_from(d.id for d in layer.divisions)
    return {i: c % 10 for i, c in nx.greedy_color(g, strategy="largest_first").items()}


def plot_plan(plan, *, layers: Sequence[int] | None = None, title: str | None = None):
    """One top-view panel per layer; returns the matplotlib Figure.

    Cells are coloured by division (neighbours differ); each division's centre is labelled ``rank/robot``
    (its place in the layer's priority queue, nearest the feed first, and the robot that
    claimed it, e.g. ``2/R1``); arrows follow the ferry routes from the feeding division;
    the star is the feed, grey the floor. Axes in lattice cells.
    """
    import matplotlib.pyplot as plt
    from matplotlib.colors import ListedColormap
    from matplotlib.patches import Rectangle

    panels = _layers_to_draw(plan, layers)
    n = max(1, len(panels))
    cols = min(4, n)
    rows = math.ceil(n / cols)
    fl = plan.site.floor
    w, h = fl.shape
    scale = 3.2 / max(w, h) ** 0.15
    fig, axes = plt.subplots(rows, cols, figsize=(cols * scale * 1.3, rows * scale * 1.3), squeeze=False)
    palette = ListedColormap(plt.get_cmap("tab10").colors)
    for ax in axes.ravel()[len(panels):]:
        ax.set_axis_off()
    for ax, layer in zip(axes.ravel(), panels):
        ax.add_patch(Rectangle((fl.x0, fl.y0), w, h, color="#eeeeee", zorder=0))
        img = np.full((w, h), np.nan)
        colour = _colours(layer)
        for d in layer.divisions:
            for c in d.cells:
                img[c[0] - fl.x0, c[1] - fl.y0] = colour[d.id]
        ax.imshow(img.T, origin="lower", extent=(fl.x0, fl.x1 + 1, fl.y0, fl.y1 + 1), cmap=palette,
                  vmin=0, vmax=palette.N - 1, interpolation="nearest", zorder=1)
        centre = {d.id: (d.centre[0] + 0.5, d.centre[1] + 0.5) for d in layer.divisions}
        edges = {(r[k], r[k + 1]) for d in layer.divisions for r in [d.route] for k in range(len(r) - 1)}
        for a, b in sorted(edges):
            (x0, y0), (x1, y1) = centre[a], centre[b]
            ax.annotate("", xy=(x1, y1), xytext=(x0, y0), zorder=3,
                        arrowprops={"arrowstyle": "->", "color": "#333333", "lw": 0.8, "shrinkA": 4, "shrinkB": 4})
        if len(layer.divisions) <= MAX_LABELLED:
            for d in layer.divisions:
                x, y = centre[d.id]
                ax.text(x, y, f"{d.rank}/R{d.robot}", ha="center", va="center", fontsize=6, zorder=4,
                        bbox={"boxstyle": "round,pad=0.15", "fc": "white", "ec": "none", "alpha": 0.8})
        for fx, fy in plan.site.feeds:
            ax.plot(fx + 0.5, fy + 0.5, marker="*", color="#d62728", markersize=9, zorder=5)
        ax.set_xlim(fl.x0, fl.x1 + 1)
        ax.set_ylim(fl.y0, fl.y1 + 1)
        ax.set_aspect("equal")
        ax.set_title(f"z = {layer.z}: {len(layer.divisions)} div, {len(layer.rounds)} rounds "
                     f"({layer.solve.method})", fontsize=7)
        ax.tick_params(labelsize=6)
        ax.set_xlabel("x [cells]", fontsize=6)
        ax.set_ylabel("y [cells]", fontsize=6)
    fig.suptitle(title or f"{plan.name}: {plan.blocks} blocks, {plan.robots} robots, "
                 f"claims by {plan.claim_rule}", fontsize=9)
    fig.tight_layout()
    return fig
