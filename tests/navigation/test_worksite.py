"""`Worksite`: grips and walks with the real kinematics on the blocks that are there.

These pin down why the paper's robot refuses sheer towers at plan time (and why no hand-off
chain helps without a ledge to set the block on): a carried block goes over climbs of at most
3 blocks, a robot on a wall cannot set a block on the top, and a robot on the top cannot take
a block from the wall. Each "cannot" test has a "can" twin on the same site, so it fails if
the checks stop rejecting, or start rejecting everything.
"""

from __future__ import annotations

import pytest

from smac_opt.errors import NoPathError
from smac_opt.kinematics.docking import Foot
from smac_opt.lattice import Direction, Face
from smac_opt.navigation.worksite import Worksite, carry_climb
from smac_opt.site import FloorExtent

NX, PZ = Direction.NX, Direction.PZ
HEIGHT = 6


@pytest.fixture(scope="module")
def tower() -> Worksite:
    """A 2 x 2 tower, 6 blocks high, on a floor with room around it."""
    work = Worksite(FloorExtent(-4, -3, 5, 4))
    for z in range(HEIGHT):
        for x in (0, 1):
            for y in (0, 1):
                work.add((x, y, z))
    return work


def test_the_paper_robot_carries_a_block_over_climbs_of_three():
    # Face* on a 3 x 3 platform beside the floor: 3 high is walked up and down with the block
    # in the gripper, 4 high is not (the block foot cannot dock on the wall, its tip misses the top)
    assert carry_climb() == 3


def test_a_carrying_walk_up_a_sheer_tower_fails_at_once_naming_the_climb(tower):
    top = Face((0, 0, HEIGHT - 1), PZ)
    empty = tower.walk(Face((-2, 0, -1), PZ), top)                     # an empty robot climbs the wall
    assert any(s.target.direction is NX for s in empty.path.steps)
    with pytest.raises(NoPathError, match="more than the 3 blocks"):
        tower.walk(Face((-3, 0, -1), PZ), top, carry_foot=Foot.TWO)


@pytest.mark.parametrize("z", range(1, HEIGHT))
def test_from_the_wall_a_block_climbs_but_never_reaches_the_top(tower, z):
    wall = Face((0, 0, z), NX)
    # can: set the held block against the wall two blocks higher (up to the top row)
    if z + 2 < HEIGHT:
        assert tower.grip(wall, Face((0, 0, z + 2), NX), holding=True) is None
    # cannot: set it on the tower's top, on this column or the next
    for column in ((0, 0), (1, 0)):
        assert tower.grip(wall, Face((*column, HEIGHT - 1), PZ), holding=True) is not None


def test_from_the_top_a_block_on_the_wall_cannot_be_taken(tower):
    # the block's gripped face is its outer one (opposite its male face, on the wall)
    for z in range(HEIGHT):
        tower.add((-1, 0, z), loose=True, block=0)
        outer = Face((-1, 0, z), NX)
        assert tower.grip(Face((0, 0, HEIGHT - 1), PZ), outer, holding=False) is not None
        assert tower.grip(Face((1, 0, HEIGHT - 1), PZ), outer, holding=False) is not None
        if 1 <= z <= HEIGHT - 2:        # a robot on the wall two blocks above or below takes it
            stance = Face((0, 0, z + 2 if z + 2 < HEIGHT else z - 2), NX)
            assert tower.grip(stance, outer, holding=False) is None
        tower.take((-1, 0, z))


def test_on_the_top_a_block_goes_on_the_next_column(tower):
    assert tower.grip(Face((1, 0, HEIGHT - 1), PZ), Face((0, 0, HEIGHT - 1), PZ), holding=True) is None
