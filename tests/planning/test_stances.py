"""Stances off the column tops: a robot on a side, an underside or a top under an overhang.

Paper §V-A: the inchworm "can climb vertically and upside-down". A robot
anchored on a face fills the cells in front of it with its foot and link A
(2 cells for A = 1.375 L), so `BuildState` keeps them free, and a block is
held sideways only where those cells are free beyond it (§III-C).
"""

from __future__ import annotations

import pytest

from smac_opt import structures
from smac_opt.errors import InvalidInputError
from smac_opt.kinematics.docking import Foot
from smac_opt.lattice import Direction, Face, Structure
from smac_opt.navigation.worksite import Worksite
from smac_opt.planning import placement_reach
from smac_opt.planning.placement import StanceChooser
from smac_opt.planning.state import BuildState
from smac_opt.site import FloorExtent, Site

PX, PZ = Direction.PX, Direction.PZ


def _state(cells, robots: int = 1) -> BuildState:
    s = Structure.from_cells(cells)
    st = BuildState(Site.default(s, robots), cells)
    for c in sorted(cells, key=lambda c: (c[2], c)):
        st.put(c, st.attach_faces(c, gripped=False)[0], loose=False, block=0)
    return st


def test_a_robot_on_a_side_face_keeps_its_foot_and_link_cells_free():
    st = _state([(0, 0, 0), (0, 0, 1), (0, 0, 2), (1, 0, 0), (2, 0, 0)])
    st.move(0, Face((0, 0, 1), PX))                     # foot in (1, 0, 1), link A in (2, 0, 1)
    assert st.robot_in((1, 0, 1)) == 0 and st.robots_on((0, 0, 1)) == [0]
    assert st.in_the_way((2, 0, 1)) == [0] and st.in_the_way((3, 0, 1)) == []
    for cell in ((1, 0, 1), (2, 0, 1)):
        with pytest.raises(InvalidInputError, match="in the way"):
            st.put(cell, Face((cell[0], cell[1], 0), PZ), loose=False, block=2)
    with pytest.raises(InvalidInputError, match="stands on"):
        st.remove((0, 0, 1))
    st.move(0, Face((0, 0, 2), PZ))                     # the pillar's top: the side is free again
    st.put((1, 0, 1), Face((1, 0, 0), PZ), loose=False, block=2)


def test_no_stance_where_a_block_lies_two_cells_in_front():
    st = _state([(0, 0, 0), (0, 0, 1), (2, 0, 0), (2, 0, 1)])
    with pytest.raises(InvalidInputError, match="cannot stand"):
        st.move(0, Face((0, 0, 1), PX))                 # link A would be inside (2, 0, 1)
    st.move(0, Face((0, 0, 1), Direction.NX))           # the outer side is free
    assert st.stance[0] == Face((0, 0, 1), Direction.NX)


def test_a_block_is_held_sideways_only_with_room_for_the_foot_and_its_link_beyond_it():
    # (1, 0, 1) over open space beside (0, 0, 1): held by its +x face, so (2, 0, 1) and (3, 0, 1)
    st = _state([(0, 0, 0), (0, 0, 1), (3, 0, 0)])
    assert st.attach_faces((1, 0, 1)) == [Face((0, 0, 1), PX)]
    st.put((3, 0, 1), Face((3, 0, 0), PZ), loose=False, block=1)
    assert st.attach_faces((1, 0, 1)) == []                         # the link would be inside it
    assert st.attach_faces((1, 0, 1), gripped=False) == [Face((0, 0, 1), PX)]


def test_a_block_resting_on_another_may_also_be_slid_in_against_a_neighbour():
    """(1, 0, 1) over (1, 0, 0): set on that top, or, ``sideways``, after it against (0, 0, 1),
    held by its +x face, while (2, 0, 1) and (3, 0, 1) are free for the foot and its link."""
    st = _state([(0, 0, 0), (0, 0, 1), (1, 0, 0), (3, 0, 0)])
    assert st.attach_faces((1, 0, 1)) == [Face((1, 0, 0), PZ)]
    assert st.attach_faces((1, 0, 1), sideways=True) == [Face((1, 0, 0), PZ), Face((0, 0, 1), PX)]
    st.put((3, 0, 1), Face((3, 0, 0), PZ), loose=False, block=1)
    assert st.attach_faces((1, 0, 1), sideways=True) == [Face((1, 0, 0), PZ)]


def _temple_without(target) -> tuple[Worksite, BuildState]:
    cells = sorted(set(structures.get("temple").cells) - {target}, key=lambda c: c[2])
    work = Worksite(FloorExtent(-2, -2, 9, 7))
    for cell in cells:
        work.add(cell)
    return work, _state(cells)


def test_the_reach_prefilter_never_rules_out_a_stance_the_kinematics_accepts():
    """Brute force: every exposed face within 5 cells of the temple's roof edge (6, 3, 4), any
    direction, either foot; each that IK and collision accept for the grip must pass
    `may_dock`, and `off_top` must offer it unless it is a column top."""
    target = (6, 3, 4)
    work, st = _temple_without(target)
    reach = placement_reach()
    attach = Face((5, 3, 4), PX)
    foot = ((6.5, 3.0, 4.0), (1, 0, 0))                  # the face it is held by: +x, opposite
    near = [f for f in work.graph.faces if sum(abs(a - b) for a, b in zip(f.cell, target)) <= 5]
    assert len(near) > 90
    gripping = [f for f in near if any(work.grip(f, attach, holding=True, foot=k) is None for k in Foot)]
    assert Face((6, 2, 4), PX) in gripping                              # the roof's outer side
    centre = {f: (tuple(c + 0.5 * v for c, v in zip(f.cell, f.direction.vector)), f.direction.vector)
              for f in near}
    assert all(reach.may_dock(centre[f], foot) for f in gripping)
    assert sum(reach.may_dock(centre[f], foot) for f in near) < len(near) / 2     # and it prunes
    offered = set(StanceChooser(st, reach).off_top(0, attach, holding=True))
    tops = {Face((x, y, st.height((x, y)) - 1), PZ) for x, y in st.floor.columns()}
    assert {f for f in gripping if f not in tops and st.clear_in_front(f.cell, f.direction)} <= offered
    assert all(f not in tops or f.cell[:2] == target[:2] for f in offered)   # its own column's, below it
    assert Face((6, 2, 4), PX) in offered
