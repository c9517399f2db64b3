"""Collision model (kinematics.collision) on hand-built scenes.

Robot poses come from the analytic IK, so feet are exactly on their faces.
Clearances are built in millimetres against the 1 mm default margin; FCL's
GJK error (~2e-5 m, COOKBOOK §2.1) is far below every gap used here.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from smac_opt import structures
from smac_opt.errors import InvalidInputError
from smac_opt.kinematics import (FLOOR, Carry, CollisionChecker, CollisionWorld, Dock, Stance, solve_ik,
                                 solve_ik_frames)
from smac_opt.kinematics.docking import translation
from smac_opt.lattice import Direction, Face, Structure

L = 0.0762
PLATE = [(x, y, 0) for x in range(6) for y in range(4)]
ANCHOR = Dock(Face((1, 1, 0), Direction.PZ))
STEP = Dock(Face((3, 1, 0), Direction.PZ))


def checker(g, cells, stance=Stance(ANCHOR), **kw) -> CollisionChecker:
    return CollisionChecker(g, CollisionWorld(cells, g.block_side, floor=kw.pop("floor", True)), stance, **kw)


def test_clear_planar_step_is_free_in_every_branch(paper):
    ck = checker(paper, PLATE)
    sols = solve_ik(paper, ANCHOR, STEP).solutions
    assert len(sols) == 4 and ck.stance_free
    for s in sols:
        assert ck.is_free(s.array) and ck.contacts(s.array) == ()


def test_link_through_a_block_collides(paper):
    """Elbow-up branch of the 2 L step: J3 sits at (2.5, 1.5, 3.5) L, inside cell (2, 1, 3)."""
    ck = checker(paper, PLATE + [(2, 1, 3)])
    sols = solve_ik(paper, ANCHOR, STEP).solutions
    up = [s for s in sols if s.heading == 0 and s.elbow > 0][0]
    assert not ck.is_free(up.array)
    hits = {(c.part, c.other) for c in ck.contacts(up.array)}
    assert {("B", (2, 1, 3)), ("C", (2, 1, 3))} <= hits
    down = [s for s in sols if s.heading == 0 and s.elbow < 0][0]      # low arch passes under it
    assert ck.is_free(down.array)


def test_engaged_foot_on_its_face_is_not_a_collision_but_a_pushed_one_is(paper):
    ck = checker(paper, PLATE)
    base, face = ANCHOR.frame(L), STEP.frame(L)
    for depth, free in ((0.0, True), (5e-6, True), (1e-3, False)):   # CONTACT_TOL is 1e-5 m
        q = solve_ik_frames(paper, base, face @ translation(-depth)).solutions[0].array
        assert ck.is_free(q) is free
        if not free:
            assert ("foot2", (3, 1, 0)) in {(c.part, c.other) for c in ck.contacts(q)}


def test_clearance_margin_is_a_distance_threshold(paper):
    """A fat link (radius L/2 - 0.5 mm) stands 0.5 mm from a wall: a collision with the
    1 mm default margin, free with a 0.25 mm margin."""
    g = dataclasses.replace(paper, link_radius=0.5 * L - 0.0005)
    cells = PLATE + [(2, 1, 1)]
    q = np.zeros(5)                                          # straight up beside the wall
    assert not checker(g, cells, margin=1e-3).is_free(q)
    assert "A" in {c.part for c in checker(g, cells, margin=1e-3).contacts(q)}
    assert checker(g, cells, margin=2.5e-4).is_free(q)


def test_floor_is_a_collision_except_for_the_docked_sole(paper):
    on_floor = Stance(Dock(Face((0, 0, -1), Direction.PZ)))
    ck = checker(paper, [(5, 5, 0)], on_floor)
    assert ck.stance_free and ck.is_free(np.zeros(5))
    lying = np.array([0, np.radians(100), 0, 0, 0])          # tip 0.61 L above the floor
    sinking = np.array([0, np.radians(120), 0, 0, 0])        # tip 0.82 L below it
    assert ck.is_free(lying)
    assert not ck.is_free(sinking)
    assert ("foot2", FLOOR) in {(c.part, c.other) for c in ck.contacts(sinking)}
    assert checker(paper, [(5, 5, 0)], on_floor, floor=False).is_free(sinking)


def test_self_collision_of_a_wall_right_beside_the_foot(paper):
    """A wall face 0.5 L from the anchored foot: IK reaches it, but link D would pass through
    link A. Only the anchor and wall blocks exist, so every contact is robot-robot."""
    target = Dock(Face((1, 0, 1), Direction.NX))
    anchor = Dock(Face((0, 0, 0), Direction.PZ))
    sols = solve_ik(paper, anchor, target).solutions
    assert sols
    ck = checker(paper, [(0, 0, 0), (1, 0, 1)], Stance(anchor), floor=False)
    for s in sols:
        assert not ck.is_free(s.array)
        parts = {(c.part, c.other) for c in ck.contacts(s.array)}
        assert ("A", "D") in parts
    no_self = checker(paper, [(0, 0, 0), (1, 0, 1)], Stance(anchor), floor=False, self_collision=False)
    assert any(no_self.is_free(s.array) for s in sols)


def test_carried_block_fits_flush_between_neighbours_but_not_into_a_block(paper):
    stance = Stance(ANCHOR, carrying=Carry.TIP)
    slot = [(2, 1, 1), (4, 1, 1), (3, 0, 1), (3, 2, 1)]      # the new block's four lateral neighbours
    sols = solve_ik(paper, ANCHOR, STEP, carrying=Carry.TIP).solutions
    ck = checker(paper, PLATE + slot, stance)
    assert any(ck.is_free(s.array) for s in sols)
    taken = checker(paper, PLATE + [(3, 1, 1)], stance)
    for s in sols:
        assert not taken.is_free(s.array)
        assert ("block@foot2", (3, 1, 1)) in {(c.part, c.other) for c in taken.contacts(s.array)}


def test_anchored_block_and_blocked_stances(paper):
    stance = Stance(ANCHOR, carrying=Carry.BASE)
    sols = solve_ik(paper, ANCHOR, STEP, carrying=Carry.BASE).solutions          # 2 L ahead, 1 L down
    assert sols and any(checker(paper, PLATE, stance).is_free(s.array) for s in sols)
    blocked = checker(paper, PLATE + [(1, 1, 1)])                # a block sits on the anchored face
    assert not blocked.stance_free and not blocked.is_free(np.zeros(5))
    assert not checker(paper, PLATE + [(1, 1, 1)], stance).stance_free


def test_either_foot_as_base_gives_the_same_verdicts(paper):
    """Foot ONE on X and foot TWO on Y with the same q are one physical pose."""
    cells = PLATE + [(2, 1, 3)]
    from_one = checker(paper, cells, Stance(ANCHOR, 1))
    from_two = checker(paper, cells, Stance(STEP, 2))
    verdicts = [(from_one.is_free(s.array), from_two.is_free(s.array)) for s in solve_ik(paper, ANCHOR, STEP).solutions]
    assert all(a == b for a, b in verdicts) and {a for a, _ in verdicts} == {True, False}


def test_only_surface_blocks_enter_the_broadphase_and_batches_agree(paper):
    cube = Structure.from_cells([(x, y, z) for x in range(6) for y in range(6) for z in range(3)])
    assert len(CollisionWorld(cube, L).cells) == 6 * 6 * 3 - 4 * 4 * 1
    pyramid = structures.pyramid()
    top = max(pyramid.cells, key=lambda c: c[2])
    ck = checker(paper, pyramid, Stance(Dock(Face(top, Direction.PZ))))
    Q = np.random.default_rng(7).uniform(-2.6, 2.6, (300, 5))
    batch = ck.is_free_many(Q)
    assert np.array_equal(batch, [ck.is_free(q) for q in Q])
    assert 0.05 < batch.mean() < 0.95                            # the sample has both kinds
    for k in range(0, 300, 7):                                    # all_free: the same verdict, in any stride
        rows = Q[k:k + 9]
        assert ck.all_free(rows) == ck.all_free(rows, stride=1) == bool(batch[k:k + 9].all())
    assert ck.all_free(Q[batch]) and not ck.all_free(Q) and ck.all_free(Q[:0])
    for stride in (0, -1):
        with pytest.raises(InvalidInputError, match="stride"):
            ck.all_free(Q, stride=stride)


def test_bad_input_raises(paper):
    world = CollisionWorld(PLATE, L)
    for kw in ({"margin": -1e-3}, {"margin": 0.01}):            # 10 mm > L/2 - foot radius = 7.6 mm
        with pytest.raises(InvalidInputError):
            CollisionChecker(paper, world, Stance(ANCHOR), **kw)
    with pytest.raises(InvalidInputError):
        CollisionChecker(paper, CollisionWorld(PLATE, 0.1), Stance(ANCHOR))
    ck = CollisionChecker(paper, world, Stance(ANCHOR))
    with pytest.raises(InvalidInputError):
        ck.is_free(np.zeros((2, 5)))
    with pytest.raises(InvalidInputError):
        ck.is_free([0, 0, np.inf, 0, 0])
    with pytest.raises(InvalidInputError):
        CollisionWorld([(0.5, 0, 0)], L)
