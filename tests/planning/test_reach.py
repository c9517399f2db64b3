"""Division size from the robot's reach (paper §III-B links, §IV-A fixed-base placement)."""

from __future__ import annotations

import math

import pytest

from smac_opt.design import InchwormGeometry
from smac_opt.errors import InvalidInputError
from smac_opt.lattice import Direction
from smac_opt.planning import PlacementReach, division_capacity, placement_reach


def test_paper_robot_reaches_3_cells_and_builds_29_blocks_per_division():
    r = placement_reach(InchwormGeometry.paper())
    assert r.radius == pytest.approx(2 * 1.506)                                   # (B + C) / L, straight
    assert r.min_radius == pytest.approx(2 * 1.506 * math.sin(math.radians(15)))  # J3 folded to 150 deg
    assert r.fixed_base == r.capacity
    # lattice points with dx^2 + dy^2 <= 9.07: 1 + 4 + 4 + 4 + 8 + 4 + 4
    assert r.capacity == division_capacity() == 29
    assert r.offsets[0] == (0, 0)
    assert (3, 0) in r.offsets and (2, 2) in r.offsets and (3, 1) not in r.offsets


def test_capacity_follows_the_links_not_a_constant():
    long = placement_reach(InchwormGeometry.smac_code())               # B = C = 2.143 L: radius 4.286
    assert division_capacity(InchwormGeometry.smac_code()) == long.capacity == 61
    assert long.min_radius == pytest.approx(1.109, abs=1e-3)           # too long to fold onto a neighbour
    # all but the four neighbours at distance 1, nearer than the 1.109 fold limit
    assert long.fixed_base == long.capacity - 4 and not long.reaches(1) and long.reaches(2)
    g = InchwormGeometry.paper()
    shorter = g.with_links(b=0.5 * g.block_side, c=0.5 * g.block_side)  # B + C = 1 L: the 4 neighbours
    assert placement_reach(shorter).capacity == 5
    offset = placement_reach(InchwormGeometry(foot_offset=0.25 * g.block_side))
    assert offset.radius == pytest.approx(3.012 - 0.5)


def test_offsets_are_symmetric_and_sorted_by_distance():
    r = PlacementReach(2.5)
    offs = set(r.offsets)
    assert all((-dx, dy) in offs and (dy, dx) in offs for dx, dy in offs)
    d = [math.hypot(*o) for o in r.offsets]
    assert d == sorted(d)
    assert r.capacity == sum(1 for dx in range(-2, 3) for dy in range(-2, 3) if dx * dx + dy * dy <= 6.25) == 21


@pytest.mark.parametrize("radius, low", [(0.5, 0.0), (float("nan"), 0.0), (float("inf"), 0.0), (2.0, 2.0),
                                         (2.0, -0.1)])
def test_bad_radius_is_refused(radius, low):
    with pytest.raises(InvalidInputError):
        PlacementReach(radius, low)


@pytest.mark.parametrize("geometry", [InchwormGeometry.paper(), InchwormGeometry.smac_code()], ids=["paper", "smac_code"])
def test_matches_the_kinematics_reachability_map(geometry):
    """Cross-check of the analytic derivation against the IK map (kinematics package): the +z faces
    one level below the anchor face are exactly the support faces a carried block can be set on in
    the anchor's own layer (the block's male face docks there)."""
    from smac_opt.kinematics.reachability import reachable_faces

    r = placement_reach(geometry)
    ik = {(f.offset[0], f.offset[1]) for f in reachable_faces(geometry, True, clear=True)
          if f.direction is Direction.PZ and f.offset[2] == -1}
    mine = {o for o in r.offsets[1:] if r.reaches(o[0] ** 2 + o[1] ** 2)}
    assert ik == mine and len(ik) + 1 == r.fixed_base
