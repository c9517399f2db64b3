"""The robot figure helper (viz.robot): axes fitted to the robot (closed form), one faded pose per
configuration, the saved PNG shows the robot and its block; it refuses mixed units. Where the
robot is drawn, pixel by pixel against Pinocchio's frames, is in tests/test_pictures.py."""

from __future__ import annotations

import numpy as np
import pytest
from matplotlib.colors import to_rgb
from PIL import Image

from smac_opt.errors import InvalidInputError
from smac_opt.kinematics import Carry, Dock, solve_ik
from smac_opt.lattice import Direction, Face, Structure
from smac_opt.viz import plot_robot, save_figure
from smac_opt.viz.robot import ROBOT_COLOUR

ANCHOR = Dock(Face((0, 1, 0), Direction.PZ))
PLATE = Structure.from_cells([(x, y, 0) for x in range(4) for y in range(3)])


def _height(paper) -> float:
    """The straight robot (q = 0), sole to sole (m)."""
    return paper.a + paper.b + paper.c + paper.d


def test_motion_on_blocks_renders_in_block_units(paper, tmp_path):
    q = solve_ik(paper, ANCHOR, Dock(Face((2, 1, 0), Direction.PZ))).solutions[0].array
    fig = plot_robot(paper, np.linspace(np.zeros(5), q, 4), ANCHOR, structure=PLATE, carrying=Carry.TIP,
                     title="step")
    ax = fig.axes[0]
    # the first pose stands straight up from the plate's top (z = 1) with a block on its tip foot: the axes
    # end exactly at the block's top (closed form; 1e-9 for float sums)
    assert ax.get_zlim() == pytest.approx((0.0, 1 + _height(paper) / paper.block_side + 1), abs=1e-9)
    assert (ax.get_xlabel(), ax.get_zlabel()) == ("x [L]", "z [L]")
    # one pose per configuration: four opacities, the last pose opaque, the earlier ones fainter in order
    alphas = sorted({round(line.get_alpha(), 6) for line in ax.lines if line.get_color() == ROBOT_COLOUR})
    assert len(alphas) == 4 and alphas[-1] == 1.0 and alphas[0] < 0.5
    out = save_figure(fig, tmp_path / "robot.png")
    with Image.open(out) as im:
        assert im.format == "PNG"
        img = np.asarray(im.convert("RGB")).astype(int)
    # the opaque pose in the robot's colour (RGB distance 40: anti-aliasing), at least ~3 L of a 4 pt
    # line at the saved 150 dpi (about 400 px); the carried block in its green hue
    orange = np.linalg.norm(img - np.array(to_rgb(ROBOT_COLOUR)) * 255, axis=-1) < 40
    green = (img[..., 1] > img[..., 0] + 20) & (img[..., 1] > img[..., 2] + 20)
    assert orange.sum() > 400 and green.sum() > 400


def test_metres_without_structure_and_unit_checks(paper):
    fig = plot_robot(paper, np.zeros(5), Dock(Face((0, 0, -1), Direction.PZ)), units="m")
    ax = fig.axes[0]
    # standing on the floor (z = 0) straight up: the axes end at the tip sole (closed form, float sums)
    assert ax.get_zlim() == pytest.approx((0.0, _height(paper)), abs=1e-12)
    assert ax.get_zlabel() == "z [m]"
    with pytest.raises(InvalidInputError):
        plot_robot(paper, np.zeros(5), ANCHOR, structure=PLATE, units="m")
    with pytest.raises(InvalidInputError):
        plot_robot(paper, np.zeros(5), ANCHOR, units="in")
