"""`Worksite`: grips and walks with the real kinematics on the blocks that are there.

These pin down why the paper's robot refuses sheer towers at plan time (and why no hand-off
chain helps without a ledge to set the block on): a carried block goes over climbs of at most
3 blocks, a robot on a wall cannot set a block on the top, and a robot on the top cannot take
a block from the wall; and why a roof over open space needs an order: no face sets its middle
sideways once the blocks around it stand (the temple, `BlockOrder`). Each "cannot" test has a
"can" twin on the same site, so it fails if the checks stop rejecting, or start rejecting everything.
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


def _temple_without(target) -> Worksite:
    from smac_opt import structures

    work = Worksite(FloorExtent(-2, -2, 9, 7))
    for cell in sorted(set(structures.get("temple").cells) - {target}, key=lambda c: c[2]):
        work.add(cell)
    return work


def test_no_stance_on_any_face_sets_the_middle_of_a_roof_over_open_space():
    """The temple's roof middle, (3, 2, 4), with every other block in place: for each of the four
    neighbours it could be set against (held by the face opposite, paper §III-C), no face within
    5 cells, top, side or underside, gives a grip with either foot. Why the roof goes in an order
    that leaves each block a side (and falsework, which could not come out from under it, does not help)."""
    from smac_opt.lattice import DIRECTIONS

    target = (3, 2, 4)
    work = _temple_without(target)
    beside = [Face(n, d.opposite) for d in DIRECTIONS if d.vector[2] == 0
              for n in [tuple(t + v for t, v in zip(target, d.vector))] if n in work.placed]
    assert len(beside) == 4
    near = [f for f in work.graph.faces if sum(abs(a - b) for a, b in zip(f.cell, target)) <= 5]
    assert len(near) > 100
    assert all(work.grip(f, attach, holding=True, foot=foot) is not None
               for attach in beside for f in near for foot in (Foot.ONE, Foot.TWO))


def test_the_roof_edge_over_a_gap_is_set_from_the_side_of_the_roof():
    """The twin: (6, 3, 4), on the roof's edge between two columns, goes against (5, 3, 4) from a
    robot anchored on the roof's outer side face (6, 2, 4) +x, not from a top."""
    work = _temple_without((6, 3, 4))
    assert work.grip(Face((6, 2, 4), Direction.PX), Face((5, 3, 4), Direction.PX), holding=True) is None
    assert work.grip(Face((6, 2, 4), PZ), Face((5, 3, 4), Direction.PX), holding=True) is not None


def test_a_long_carrying_walk_to_a_side_face_goes_in_legs_when_one_search_gives_up():
    """A wall 5 high across the floor but for one gap, and the goal the side of a pillar beyond it:
    with 100 expansions one Face* search gives up (its heuristic leads into the wall), so the walk
    goes along the column route through the gap in legs and ends on the side face."""
    from smac_opt.lattice import Direction

    work = Worksite(FloorExtent(-1, -1, 16, 4), max_expansions=100)
    for z in range(2):
        work.add((14, 1, z))
    for y in range(-1, 3):
        for z in range(5):
            work.add((6, y, z))
    start, goal = Face((0, 1, -1), PZ), Face((14, 1, 1), Direction.NX)
    with pytest.raises(NoPathError):
        work.navigator.navigate(start, goal, start_foot=Foot.ONE, carrying_foot=Foot.TWO, max_expansions=100)
    walk = work.walk(start, goal, carry_foot=Foot.TWO)
    assert walk.path.steps[-1].target == goal and any(s.target.cell[1] >= 3 for s in walk.path.steps)
