"""Render tests that look at the picture (smac_opt.viz).

Every figure kind is drawn for a small input on the Agg backend at a fixed dpi, and its pixels
are read back and compared with an independent coarse rendering: the block, joint and data
points are projected with matplotlib's own axes transforms (the 3-D view's projection matrix,
then ``transData``) from the *input* (cells, face centres, Pinocchio's joint frames, run
numbers, the event log), never from what the viz module computed. A figure that drops a block,
draws the robot in the wrong pose, or puts a bar at the wrong height fails here.

Colour checks use a distance in RGB (0-255) with the tolerance named beside it; positions
a tolerance in pixels (px), usually 2 px: matplotlib anti-aliases edges over about one pixel
and rounds line ends, and markers are a few pixels across.
"""

from __future__ import annotations

from collections import Counter

import matplotlib
import matplotlib.pyplot as plt
import numpy as np
import pytest
from matplotlib.colors import to_rgb
from matplotlib.path import Path as MplPath
from mpl_toolkits.mplot3d import proj3d
from PIL import Image
from scipy import ndimage
from scipy.spatial import ConvexHull

from smac_opt import structures
from smac_opt.design import InchwormGeometry
from smac_opt.kinematics import Carry, Dock, solve_ik
from smac_opt.kinematics.pinocchio_model import build_pinocchio_model
from smac_opt.lattice import Direction, Face, Structure
from smac_opt.sim import BEHAVIOURS, replay, simulate
from smac_opt.sim.study import SMAC_PYRAMID_STEPS, RobotTimes, StudyResult, StudyRun
from smac_opt.viz import (plot_behaviours, plot_navigation, plot_plan, plot_robot, plot_run, plot_scalability,
                          plot_structure)
from smac_opt.viz.robot import FOOT_COLOUR, ROBOT_COLOUR
from smac_opt.viz.sim import BEHAVIOUR_COLOURS
from smac_opt.viz.structure import BLOCK_COLOUR, HIGHLIGHT_COLOUR

DPI = 100  # fixed, so sizes in px are known: 1 pt = 100/72 px
HOUR = 3600.0


# ---- rendering and reading pixels ---------------------------------------------------------------

def _render(make):
    """Build a figure at ``DPI`` on Agg, draw it; returns (fig, RGB int array rows x cols x 3)."""
    assert matplotlib.get_backend().lower() == "agg"
    with plt.rc_context({"figure.dpi": DPI}):
        fig = make()
    return fig, _pixels(fig)


def _pixels(fig) -> np.ndarray:
    fig.canvas.draw()
    return np.asarray(fig.canvas.buffer_rgba())[..., :3].astype(int).copy()


def _rgb(colour) -> np.ndarray:
    return np.array(to_rgb(colour)) * 255


def _over_white(colour, alpha: float) -> np.ndarray:
    """What ``colour`` drawn at ``alpha`` over a white background looks like."""
    return alpha * _rgb(colour) + (1 - alpha) * 255


def _near(img, colour, tol: float) -> np.ndarray:
    """Mask of pixels within ``tol`` (RGB distance, 0-255 scale) of ``colour`` (a name or RGB 0-255)."""
    c = np.asarray(colour, float) if not isinstance(colour, str) else _rgb(colour)
    return np.linalg.norm(img - c, axis=-1) < tol


def _project(ax, xyz) -> np.ndarray:
    """Image (col, row) of 3-D data points on a drawn 3-D axes: mplot3d's projection, then transData."""
    p = np.asarray(xyz, float).reshape(-1, 3)
    x, y, _ = proj3d.proj_transform(p[:, 0], p[:, 1], p[:, 2], ax.get_proj())
    return _to_image(ax, np.c_[x, y])


def _to_image(ax, xy, transform=None) -> np.ndarray:
    """Image (col, row) of 2-D points in ``transform`` (default the axes' data) coordinates."""
    d = (transform or ax.transData).transform(np.asarray(xy, float).reshape(-1, 2))
    height = ax.figure.canvas.get_width_height()[1]
    return np.c_[d[:, 0], height - d[:, 1]]


def _window(mask, colrow, radius: int = 2) -> bool:
    """Whether ``mask`` holds a pixel within ``radius`` px (a square) of the image point ``colrow``."""
    c, r = (int(round(v - 0.5)) for v in colrow)
    return bool(mask[max(r - radius, 0):r + radius + 1, max(c - radius, 0):c + radius + 1].any())


def _distance_to_polyline(shape, pts) -> np.ndarray:
    """Distance (px) of every pixel centre to the polyline through image points ``pts``."""
    rows, cols = np.mgrid[0:shape[0], 0:shape[1]]
    p = np.stack([cols + 0.5, rows + 0.5], axis=-1).astype(float)
    best = np.full(shape, np.inf)
    for a, b in zip(pts[:-1], pts[1:]):
        ab = b - a
        t = np.clip(((p - a) @ ab) / max(ab @ ab, 1e-12), 0.0, 1.0)
        best = np.minimum(best, np.linalg.norm(p - (a + t[..., None] * ab), axis=-1))
    return best


_CUBE = np.array([(i, j, k) for i in (0, 1) for j in (0, 1) for k in (0, 1)], float)


def _silhouette(ax, cells, shape) -> np.ndarray:
    """Coarse rendering of unit cubes at ``cells``: the union of each cube's projected outline
    (the convex hull of its 8 projected corners), as a pixel mask."""
    rows, cols = np.mgrid[0:shape[0], 0:shape[1]]
    centres = np.c_[cols.ravel() + 0.5, rows.ravel() + 0.5]
    mask = np.zeros(len(centres), bool)
    for cell in cells:
        corners = _project(ax, np.asarray(cell, float) + _CUBE)
        mask |= MplPath(corners[ConvexHull(corners).vertices]).contains_points(centres)
    return mask.reshape(shape)


def _is_blue(img) -> np.ndarray:
    """Block blue (#8fb3d9) under mplot3d's face shading, which scales brightness, keeps the hue:
    blue at least 25 above red on every shade (the darkest side is about (59, 74, 90))."""
    return (img[..., 2] > img[..., 0] + 25) & (img[..., 2] >= img[..., 1])


def _is_red(img) -> np.ndarray:
    """Highlight red (#d62728) under the same shading: red above twice green and blue."""
    return (img[..., 0] > 2 * np.maximum(img[..., 1], img[..., 2])) & (img[..., 0] > 60)


@pytest.fixture(autouse=True)
def _close_figures():
    yield
    plt.close("all")


@pytest.fixture(scope="module")
def paper():
    return InchwormGeometry.paper()


# ---- structure view -----------------------------------------------------------------------------

L_SHAPE = [(0, 0, 0), (1, 0, 0), (2, 0, 0), (2, 1, 0), (0, 0, 1)]
RED_CELL = (0, 0, 1)


def test_blocks_cover_their_projected_cubes_and_nothing_else():
    fig, full = _render(lambda: plot_structure(Structure.from_cells(L_SHAPE), highlight=[RED_CELL]))
    ax = fig.axes[0]
    for c in list(ax.collections):      # the same axes, view and ticks without the voxels: the empty scene
        c.remove()
    drawn = np.abs(full - _pixels(fig)).sum(axis=-1) > 30   # 30: well above Agg's rounding noise (0)
    coarse = _silhouette(ax, L_SHAPE, drawn.shape)
    # 2 px: anti-aliased cube edges and the 0.3 pt voxel edge lines
    assert not (drawn & ~ndimage.binary_dilation(coarse, iterations=2)).any(), "paint outside the blocks"
    assert not (ndimage.binary_erosion(coarse, iterations=2) & ~drawn).any(), "a block is missing"
    # the check can fail: the same picture against the scene without one block leaves that block's paint over
    without_one = _silhouette(ax, [c for c in L_SHAPE if c != (2, 1, 0)], drawn.shape)
    assert (drawn & ~ndimage.binary_dilation(without_one, iterations=2)).sum() > 500


def test_highlighted_block_is_red_and_only_there():
    fig, img = _render(lambda: plot_structure(Structure.from_cells(L_SHAPE), highlight=[RED_CELL]))
    ax = fig.axes[0]
    red, blue = _is_red(img), _is_blue(img)
    tops = [c for c in L_SHAPE if (c[0], c[1], c[2] + 1) not in L_SHAPE]      # top faces the camera sees
    for x, y, z in tops:
        col, row = _project(ax, [(x + 0.5, y + 0.5, z + 1)])[0]
        mask = red if (x, y, z) == RED_CELL else blue
        assert mask[int(row), int(col)], ((x, y, z), img[int(row), int(col)])
    for x, y, z in [(0, 0, 0), RED_CELL]:                                      # their -y sides face the camera
        col, row = _project(ax, [(x + 0.5, y, z + 0.5)])[0]
        assert (red if (x, y, z) == RED_CELL else blue)[int(row), int(col)]
    red_cube = ndimage.binary_dilation(_silhouette(ax, [RED_CELL], red.shape), iterations=2)
    assert red.sum() > 2000 and not (red & ~red_cube).any()                  # a cube of ~60 px sides is red
    assert blue.sum() > 5 * red.sum() / 2                                    # four blue blocks


def _shade_of(pixel, colour) -> float:
    """RGB distance from ``pixel`` to the nearest shade k * ``colour`` (mplot3d's face shading scales
    all three channels by one factor, so every face of a block is a multiple of its colour)."""
    c = _rgb(colour)
    k = float(np.clip(pixel @ c / (c @ c), 0.0, 1.0))
    return float(np.linalg.norm(pixel - k * c))


@pytest.mark.parametrize("face", [(0.5, 0.5, 1.0), (0.5, 0.0, 0.5), (2.0, 0.5, 0.5)], ids=["top", "-y", "+x"])
def test_each_visible_face_is_a_shade_of_the_block_colour(face):
    fig, img = _render(lambda: plot_structure(structures.plane(2, 2)))
    col, row = _project(fig.axes[0], [face])[0]
    assert _shade_of(img[int(row), int(col)], BLOCK_COLOUR) < 4        # 4: rounding to 8 bits per channel
    assert _shade_of(img[int(row), int(col)], HIGHLIGHT_COLOUR) > 40   # and not the highlight's


def test_smac_show_writes_a_picture_with_the_unsupported_cells_in_red(tmp_path):
    from typer.testing import CliRunner

    from smac_opt.cli import app

    out = tmp_path / "udl.png"
    result = CliRunner().invoke(app, ["show", "upside-down-l", "--out", str(out)])
    assert result.exit_code == 0, result.output
    with Image.open(out) as im:
        assert im.format == "PNG"
        img = np.asarray(im.convert("RGB")).astype(int)
    s = structures.get("upside-down-l")
    red, blue = _is_red(img).sum(), _is_blue(img).sum()
    # the column x = 3 hangs from the top bar: its cells [3,0,1] and [3,0,2] have nothing under them
    # ((3,0,0) is empty), 2 of the 9 blocks; red covers about their share of the paint (0.7x to 1.4x:
    # each block shows a different area, depending on what hides it)
    assert (3, 0, 0) not in s and {(3, 0, 1), (3, 0, 2)} <= set(s.cells)
    share = 2 / len(s)
    assert 0.7 * share < red / (red + blue) < 1.4 * share


# ---- plan view ----------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def plan_and_run():
    """A 4x4 plane, 2 robots, divisions of at most 4 cells (so one layer has several divisions),
    planned and simulated once; the run's event log must replay clean (our oracle for the run)."""
    from smac_opt.planning import plan_construction

    plan = plan_construction(structures.plane(4, 4), 2, max_division_size=4, seed=0, name="plane4")
    result = simulate(plan)
    report = replay(result.events)
    assert result.success and report.ok, report.first()
    return plan, result, report


def _cell_colours(ax, img, cells) -> dict:
    """Most common colour over a 5x5 grid of points inside each lattice cell (x, y) of a top view,
    away from its border (labels, arrows and the star cover a few of them)."""
    out = {}
    offsets = np.linspace(0.15, 0.85, 5)
    for cx, cy in cells:
        pts = _to_image(ax, [(cx + u, cy + v) for u in offsets for v in offsets])
        colours = Counter(tuple(img[int(r), int(c)]) for c, r in pts)
        colour, count = colours.most_common(1)[0]
        out[(cx, cy)] = (np.array(colour), count / len(pts))
    return out


def test_plan_cells_take_their_division_colour_and_neighbours_differ(plan_and_run):
    plan, _, _ = plan_and_run
    fig, img = _render(lambda: plot_plan(plan))
    tab10 = [_rgb(c) for c in plt.get_cmap("tab10").colors]
    fl = plan.site.floor
    for ax, layer in zip(fig.axes, plan.layers):
        of = {c[:2]: d.id for d in layer.divisions for c in d.cells}
        floor = [(x, y) for x in range(fl.x0, fl.x1 + 1) for y in range(fl.y0, fl.y1 + 1)]
        seen = _cell_colours(ax, img, floor)
        colour = {}
        for cell, (c, share) in seen.items():
            assert share >= 0.5, (cell, share)               # one colour fills the cell
            if cell in of:
                k = int(np.argmin([np.linalg.norm(c - t) for t in tab10]))
                assert np.linalg.norm(c - tab10[k]) < 3, (cell, c)   # a palette colour (exact but for rounding)
                assert colour.setdefault(of[cell], k) == k, f"division {of[cell]} has two colours"
            else:
                assert np.linalg.norm(c - _rgb("#eeeeee")) < 3, (cell, c)    # the floor's grey
        # neighbours computed here from the cells (4-neighbours), not from the plan's adjacency
        touching = {tuple(sorted((of[(x, y)], of[n]))) for (x, y) in of
                    for n in ((x + 1, y), (x, y + 1)) if n in of and of[n] != of[(x, y)]}
        assert touching and all(colour[a] != colour[b] for a, b in touching)
        assert len(colour) == len(layer.divisions) >= 4
        for fx, fy in plan.site.feeds:                       # the feed star, red
            assert _window(_near(img, "#d62728", 40), _to_image(ax, [(fx + 0.5, fy + 0.5)])[0], 3)


def test_plan_labels_name_the_robot_that_built_each_division(plan_and_run):
    """The ``rank/Rk`` label at each division's centre names the robot whose 'placed' events (the
    run's log, an independent record) put that division's blocks."""
    plan, result, _ = plan_and_run
    fig, img = _render(lambda: plot_plan(plan))
    builder = {tuple(e["cell"]): e["robot"] for e in result.events
               if e["event"] == "placed" and e.get("purpose") == "build"}
    for ax, layer in zip(fig.axes, plan.layers):
        texts = {t.get_position(): t.get_text() for t in ax.texts}
        for d in layer.divisions:
            label = texts[(d.centre[0] + 0.5, d.centre[1] + 0.5)]
            robots = {builder[c] for c in d.cells}
            assert robots == {d.robot} and label == f"{d.rank}/R{d.robot}", (d.id, label, robots)
            # the label is legible: its white box and its black text both show round the centre
            col, row = _to_image(ax, [(d.centre[0] + 0.5, d.centre[1] + 0.5)])[0]
            box = img[int(row) - 3:int(row) + 4, int(col) - 8:int(col) + 9]
            # white at alpha 0.8 over a tab10 colour stays within 0.2 x 435 (the blue's distance) < 100 of white
            assert (np.abs(box - 255).sum(axis=-1) < 100).any() and (box.sum(axis=-1) < 200).any()
        ranks = sorted(d.rank for d in layer.divisions)
        assert ranks == list(range(len(ranks)))


def test_plan_arrows_run_along_each_ferry_route(plan_and_run):
    plan, _, _ = plan_and_run
    fig, img = _render(lambda: plot_plan(plan))
    dark = _near(img, "#333333", 90)     # the 0.8 pt arrow shaft, anti-aliased over cell colours
    for ax, layer in zip(fig.axes, plan.layers):
        centre = {d.id: np.array(d.centre[:2]) + 0.5 for d in layer.divisions}
        edges = {(r[k], r[k + 1]) for d in layer.divisions for r in [d.route] for k in range(len(r) - 1)}
        assert edges, "this plan ferries (4-cell divisions, one feed)"
        for a, b in edges:
            for f in (0.4, 0.6):                            # along the shaft, clear of the labels at the ends
                p = _to_image(ax, [centre[a] + f * (centre[b] - centre[a])])[0]
                assert _window(dark, p, 2), (a, b, f)


# ---- simulation run -----------------------------------------------------------------------------

def _segments_in_column(ax, img, col, colours, below=0) -> dict:
    """Pixel count of each named colour down one image column inside the axes, from row ``below`` on
    (tick labels under the axes have grey anti-aliased edges); RGB distance < 20: bar fills are flat
    colours, their anti-aliased ends are not counted."""
    bottom = ax.figure.canvas.get_width_height()[1] - ax.bbox.y0
    column = img[int(below):int(bottom), int(col)]
    return {name: int(_near(column, c, 20).sum()) for name, c in colours.items()}


def _bar_column(ax, x_data, half_width):
    """An image column inside the bar centred at ``x_data``, clear of the legend if one is."""
    legend = ax.get_legend().get_window_extent()
    cols = [ax.transData.transform([(x_data + f * half_width, 0)])[0, 0] for f in np.linspace(-0.8, 0.8, 17)]
    return next((c for c in cols if not legend.x0 - 2 <= c <= legend.x1 + 2), cols[len(cols) // 2])


def _below_legend(ax) -> float:
    """First image row under the legend (its swatches carry the behaviour colours too)."""
    return ax.figure.canvas.get_width_height()[1] - ax.get_legend().get_window_extent().y0 + 1


def _px_per_hour(ax) -> float:
    return abs(ax.transData.transform([(0, 1)])[0, 1] - ax.transData.transform([(0, 0)])[0, 1])


def test_run_bars_are_as_tall_as_each_robots_time_per_behaviour(plan_and_run):
    _, result, report = plan_and_run
    fig, img = _render(lambda: plot_run(result))
    left = fig.axes[0]
    per_h = _px_per_hour(left)
    for i, robot in enumerate(result.robots):
        counts = _segments_in_column(left, img, _bar_column(left, i, 0.4), BEHAVIOUR_COLOURS)
        for name in BEHAVIOURS:
            # 2 px: each segment's two anti-aliased ends
            assert abs(counts[name] - robot[name] / HOUR * per_h) <= 2, (i, name, counts[name])
        top = sum(robot[n] for n in BEHAVIOURS) / HOUR
        assert top * per_h > 100                                 # bars tall enough for a 2 px check to mean something
        assert top <= report.makespan_s / HOUR + 1e-9            # no robot busier than the replayed makespan
    assert [t.get_text() for t in left.get_xticklabels()] == [f"R{r['id']}" for r in result.robots]
    assert [t.get_text() for t in left.get_legend().get_texts()] == list(BEHAVIOUR_COLOURS)


def test_run_curve_climbs_at_each_placement_of_the_log(plan_and_run):
    _, result, report = plan_and_run
    fig, img = _render(lambda: plot_run(result))
    right = fig.axes[1]
    t = sorted(e["t"] / HOUR for e in result.events if e["event"] == "placed")
    assert len(t) == report.placed == result.blocks_required == 16
    line = _near(img, "C0", 60)
    checked = 0
    for k in range(len(t) - 1):                                 # the flat part at k + 1 blocks, t_k .. t_k+1
        a, b = _to_image(right, [(t[k], k + 1), (t[k + 1], k + 1)])
        if b[0] - a[0] >= 8:                                    # wide enough to sample clear of the risers
            assert _window(line, (a + b) / 2, 1), k
            below = (a + b) / 2 + [0, 6]                         # 6 px lower: no curve (it only climbs)
            assert not _window(line, below, 1), k
            checked += 1
    assert checked >= 8
    grey = _near(img, "0.6", 40)                               # the dashed line at the blocks required
    xs = np.linspace(*right.get_xlim(), 40)
    at = _to_image(right, [(x, result.blocks_required) for x in xs])
    assert 0.3 < np.mean([_window(grey, p, 1) for p in at]) < 0.9                # dashed: dashes and gaps
    assert not any(_window(grey, p + [0, 6], 1) for p in at)                    # and there, not 6 px lower
    assert f"makespan {report.makespan_s / HOUR:.1f} h" in right.get_title()
    assert right.get_xlabel() == "simulated time (h)" and fig.axes[0].get_ylabel() == "time (h)"


# ---- scalability study --------------------------------------------------------------------------

# a study whose makespans lie on a known quadratic, in hours: 0.05 n^2 - 0.5 n + 2 (exact, so the
# least-squares fit is this polynomial), and one 5-robot run that failed at 0.4 h
QUADRATIC = (0.05, -0.5, 2.0)


def _study(failed: bool = True) -> StudyResult:
    def run(n, hours, ok=True):
        share = hours * HOUR / 4
        robots = tuple(RobotTimes(i, (share / 2, share, share / 2, share, share / 2 * (i % 2)), 10, i)
                       for i in range(n))
        return StudyRun(n, 0, ok, None if ok else "deadlock", 9 if ok else 4, 9, hours * HOUR, 10 * n, 0.1, robots)

    runs = [run(n, np.polyval(QUADRATIC, n)) for n in (1, 2, 3, 4)]
    return StudyResult("synthetic", 9, "auction", "paper", tuple(runs + ([run(5, 0.4, ok=False)] if failed else [])))


def test_scalability_puts_every_run_and_the_fit_where_their_numbers_are():
    study = _study()
    fig, img = _render(lambda: plot_scalability(study))
    ax = fig.axes[0]
    legend = ax.get_legend().get_window_extent()
    dots = _near(img, _over_white("C0", 0.5), 40)         # completed runs: C0 at alpha 0.5
    for r in study.runs:
        p = _to_image(ax, [(r.robots, r.makespan_s / HOUR)])[0]
        assert not legend.contains(p[0], fig.canvas.get_width_height()[1] - p[1]), f"legend hides run {r.robots}"
        if r.success:
            assert _window(dots, p, 2), r.robots
        else:                                              # the failed run: a red cross where it stopped
            assert _window(_near(img, "red", 40), p, 2) and not _window(dots, p, 3)
    fit = _near(img, "C0", 60)
    for x in (1.5, 2.5, 3.5):                              # between the dots, the quadratic's own values
        assert _window(fit, _to_image(ax, [(x, np.polyval(QUADRATIC, x))])[0], 2), x
        assert not _window(fit, _to_image(ax, [(x, np.polyval(QUADRATIC, x) + 0.15)])[0], 2), x
    assert not _window(fit, _to_image(ax, [(4.5, np.polyval(QUADRATIC, 4.5))])[0], 3)   # no fit past the data
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    expected = "fit: " + " ".join(f"{c:+.3g}" + unit for c, unit in zip(QUADRATIC, (" n²", " n", ""))) + " h"
    assert expected in labels and "did not complete" in labels, labels
    assert ax.get_ylabel() == "makespan (simulated h)"


def test_scalability_reference_is_drawn_on_its_own_axis_in_ticks():
    fig, img = _render(lambda: plot_scalability(_study(failed=False), reference=SMAC_PYRAMID_STEPS))
    ax, twin = fig.axes
    diamonds = _near(img, "0.35", 40)
    for n, steps in SMAC_PYRAMID_STEPS.items():           # SMAC authors' pyramid ticks (sim.study), twin axis
        assert _window(diamonds, _to_image(twin, [(n, steps)], twin.transData)[0], 2), n
    assert twin.get_ylim()[0] == 0 and twin.get_ylim()[1] >= max(SMAC_PYRAMID_STEPS.values())
    assert twin.get_ylabel().endswith("(ticks)") and "(ticks)" in ax.get_legend().get_texts()[-1].get_text()


def test_scalability_without_failures_draws_no_failure_marker():
    fig, img = _render(lambda: plot_scalability(_study(failed=False)))
    assert not _near(img, "red", 40).any()
    assert "did not complete" not in [t.get_text() for t in fig.axes[0].get_legend().get_texts()]


def test_behaviour_bars_stack_each_robots_hours_run_by_run():
    study = _study()
    fig, img = _render(lambda: plot_behaviours(study))
    ax = fig.axes[0]
    per_h, below = _px_per_hour(ax), _below_legend(ax)
    x = 0.0
    for run in study.runs:
        for k, robot in enumerate(run.per_robot):
            top = _to_image(ax, [(x + k, robot.total_s / HOUR)])[0, 1]
            assert top > below, "the legend hides a bar's top"       # the 15 % headroom is there for this
            counts = _segments_in_column(ax, img, _bar_column(ax, x + k, 0.425), BEHAVIOUR_COLOURS, below)
            for name in BEHAVIOURS:
                # 2 px: each segment's two anti-aliased ends
                assert abs(counts[name] - robot[name] / HOUR * per_h) <= 2, (run.robots, k, name)
        x += len(run.per_robot) + 1.0
    groups = [t.get_text() for t in ax.texts]
    assert groups == ["1 robot", "2 robots", "3 robots", "4 robots", "5 robots (failed)"]
    assert ax.get_ylabel() == "time (simulated h)"


# ---- navigation ---------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def bar_walk(paper):
    """One step along a 4x1 bar: from the top of cell 0 to the top of cell 3."""
    from smac_opt.navigation import Navigator

    bar = structures.plane(4, 1)
    nav = Navigator(bar, paper).navigate(Face((0, 0, 0), Direction.PZ), Face((3, 0, 0), Direction.PZ))
    return bar, nav


def _ring(centre, radius, n=12):
    t = np.linspace(0, 2 * np.pi, n, endpoint=False)
    return np.c_[centre[0] + radius * np.cos(t), centre[1] + radius * np.sin(t), np.full(n, centre[2])]


def test_navigation_feet_stand_on_the_path_faces(paper, bar_walk):
    bar, nav = bar_walk
    fig, img = _render(lambda: plot_navigation(bar, nav, paper))
    ax = fig.axes[0]
    L = paper.block_side
    ends = [np.array(f.cell) + [0.5, 0.5, 1.0] for f in nav.path.faces]   # +z face centres, in blocks
    orange, grey = _near(img, ROBOT_COLOUR, 60), _near(img, FOOT_COLOUR, 60)
    for c in ends:
        # a foot flat on a face leaves along its normal: its ankle link is vertical here (closed form)
        for h in np.linspace(0.2, 0.9, 5) * paper.a / L:
            assert _window(orange, _project(ax, [c + [0, 0, h]])[0], 2), (c, h)
        ring = _project(ax, _ring(c, paper.foot_radius / L))
        assert sum(_window(grey, p, 2) for p in ring) >= 9              # the leg hides a few of the 12
    path = _near(img, "#2a6f97", 60)
    along = [_window(path, _project(ax, [ends[0] + f * (ends[1] - ends[0])])[0], 2) for f in np.linspace(.2, .8, 25)]
    assert np.mean(along) > 0.5                                        # dashed
    assert ax.get_title().endswith(f"{nav.total_time_s:.0f} s") and ax.get_xlabel() == "x [L]"


def _label_ink(fig, ax, centres, box: int = 12) -> list[int]:
    """Pixels the axes' texts change within ``box`` px of each image point in ``centres``."""
    with_text = _pixels(fig)
    for t in list(ax.texts):
        t.remove()
    changed = np.abs(with_text - _pixels(fig)).sum(axis=-1) > 60
    return [int(changed[max(int(r) - box, 0):int(r) + box, max(int(c) - box, 0):int(c) + box].sum())
            for c, r in centres]


def test_navigation_footstep_numbers_can_be_read(paper, bar_walk):
    bar, nav = bar_walk
    centres = [np.array(f.cell) + [0.5, 0.5, 1.0] for f in nav.path.faces]
    fig, _ = _render(lambda: plot_navigation(bar, nav, paper))
    shown = _label_ink(fig, fig.axes[0], _project(fig.axes[0], centres))
    # the reference: the same figure with the robot's lines taken out, so nothing covers the numbers
    fig, _ = _render(lambda: plot_navigation(bar, nav, paper))
    ax = fig.axes[0]
    for line in [ln for ln in ax.lines if ln.get_color() in (ROBOT_COLOUR, FOOT_COLOUR, "k")]:
        line.remove()
    free = _label_ink(fig, ax, _project(ax, centres))
    assert min(free) >= 10                                   # the check has something to see (~22 px a digit)
    # two thirds of each number's ink must show (the dashed path line crosses them a little)
    assert all(s >= 2 * f / 3 for s, f in zip(shown, free)), (shown, free)


# ---- robot pose ---------------------------------------------------------------------------------

ANCHOR = Dock(Face((0, 1, 0), Direction.PZ))
PLATE = Structure.from_cells([(x, y, 0) for x in range(4) for y in range(3)])


def _anchor_pose(paper) -> np.ndarray:
    """The +z face of cell (0, 1, 0), written out: sole at its centre, axes the world's (yaw 0)."""
    T = np.eye(4)
    T[:3, 3] = np.array([0.5, 1.5, 1.0]) * paper.block_side
    return T


def test_robot_is_drawn_where_pinocchio_puts_its_joints(paper):
    q = solve_ik(paper, ANCHOR, Dock(Face((2, 1, 0), Direction.PZ))).solutions[0].array
    fig, img = _render(lambda: plot_robot(paper, q, ANCHOR, structure=PLATE))
    ax = fig.axes[0]
    frames = build_pinocchio_model(paper, base_pose=_anchor_pose(paper)).frame_poses(q)
    joints = np.array([frames[n][:3, 3] for n in ("base_sole", "j2", "j3", "j4", "tip_sole")]) / paper.block_side
    assert np.allclose(joints[-1], [2.5, 1.5, 1.0], atol=1e-6)        # the IK target face, as a sanity check
    chain = _project(ax, joints)
    orange = _near(img, ROBOT_COLOUR, 60)
    for a, b in zip(chain[:-1], chain[1:]):
        for f in np.linspace(0.2, 0.8, 7):
            assert _window(orange, a + f * (b - a), 2), f
    # every orange pixel is on the links: 4 pt wide lines with round caps reach 2.8 px; 5 px with anti-aliasing
    assert orange.sum() > 500 and _distance_to_polyline(orange.shape, chain)[orange].max() <= 5
    black = _near(img, "k", 80)
    for p in chain[1:4]:                                               # J2, J3, J4 dots
        assert _window(black, p, 2)
    grey = _near(img, FOOT_COLOUR, 60)
    for sole in (joints[0], joints[-1]):
        assert sum(_window(grey, p, 2) for p in _project(ax, _ring(sole, paper.foot_radius / paper.block_side))) >= 9


def test_upright_robot_carrying_is_a_vertical_segment_with_the_block_above_it(paper):
    fig, img = _render(lambda: plot_robot(paper, np.zeros(5), ANCHOR, structure=PLATE, carrying=Carry.TIP))
    ax = fig.axes[0]
    H = (paper.a + paper.b + paper.c + paper.d) / paper.block_side     # q = 0 stands straight up (closed form)
    base, top = np.array([0.5, 1.5, 1.0]), np.array([0.5, 1.5, 1.0 + H])
    chain = _project(ax, [base, top])
    orange = _near(img, ROBOT_COLOUR, 60)
    for f in np.linspace(0.1, 0.9, 9):
        assert _window(orange, chain[0] + f * (chain[1] - chain[0]), 2), f
    assert _distance_to_polyline(orange.shape, chain)[orange].max() <= 5
    # the carried block: a cube on the tip sole, seen through at alpha 0.6
    # green hue (#9bd18b through alpha 0.6, one or two faces deep); the floor and panes are grey, the plate blue
    green = (img[..., 1] > img[..., 0] + 20) & (img[..., 1] > img[..., 2] + 20)
    cube = [tuple(top - [0.5, 0.5, 0.0])]
    inside = ndimage.binary_erosion(_silhouette(ax, cube, green.shape), iterations=3)
    assert green[inside].mean() > 0.5 and not green[~ndimage.binary_dilation(
        _silhouette(ax, cube, green.shape), iterations=2)].any()


# ---- units --------------------------------------------------------------------------------------

def _labels(fig) -> list[str]:
    out = []
    for ax in fig.axes:
        for get in ("get_xlabel", "get_ylabel", "get_zlabel"):
            if hasattr(ax, get) and (ax.axison or ax.name == "3d"):   # 3-D axes draw their own axis lines
                out.append(getattr(ax, get)())
    return out


COUNTS = {"robots", "blocks placed"}   # axes that count things need no unit


def _has_unit(label: str) -> bool:
    return label in COUNTS or any(f"{o}{u}{c}" in label for o, c in ("[]", "()")
                                  for u in ("L", "m", "h", "s", "simulated h", "ticks", "cells"))


def test_run_study_robot_and_navigation_axes_carry_units(paper, plan_and_run, bar_walk):
    _, result, _ = plan_and_run
    bar, nav = bar_walk
    figs = [plot_run(result), plot_scalability(_study(), reference=SMAC_PYRAMID_STEPS), plot_behaviours(_study()),
            plot_robot(paper, np.zeros(5), ANCHOR, units="m"), plot_navigation(bar, nav, paper)]
    for fig in figs:
        labels = [x for x in _labels(fig) if x]
        assert labels and all(map(_has_unit, labels)), labels


def test_structure_axes_carry_units():
    labels = _labels(plot_structure(structures.plane(2, 2)))
    assert labels and all(map(_has_unit, labels)), labels


def test_plan_axes_carry_units(plan_and_run):
    labels = _labels(plot_plan(plan_and_run[0]))
    assert labels and all(map(_has_unit, labels)), labels
