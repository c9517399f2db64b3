"""CollisionWorld.sync: a world moved in place holds exactly what a fresh world would.

Oracle: a `CollisionWorld` built from scratch on the same blocks (the constructor's whole-grid
surface computation shares no code with sync's local neighbourhood update), and checkers on the
two worlds giving the same verdict for the same configurations.
"""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from smac_opt.design import InchwormGeometry
from smac_opt.kinematics import CollisionChecker, CollisionWorld, Dock, Stance, solve_ik
from smac_opt.lattice import Direction, Face

from lattice_strategies import cells

L = 0.0762


@settings(max_examples=60, deadline=None)
@given(st.lists(st.sets(cells, max_size=12), min_size=1, max_size=5))
def test_synced_world_matches_a_fresh_one(sequence):
    world = CollisionWorld(sequence[0], L)
    for previous, blocks in zip(sequence, sequence[1:]):
        before = world.version
        world.sync(blocks)
        fresh = CollisionWorld(blocks, L)
        assert world.cells == fresh.cells and len(world) == len(fresh)
        assert world.version == before + (blocks != previous)  # a no-op sync keeps checkers' verdicts
        for cell in world.cells:  # every broadphase box maps back to its cell
            obj, box = world._object_at[cell]
            assert world.cell_of(box) == cell


def test_a_stance_checker_sees_blocks_added_and_removed_in_place(paper):
    anchor = Dock(Face((1, 1, 0), Direction.PZ))
    plate = {(x, y, 0) for x in range(6) for y in range(4)}
    world = CollisionWorld(plate, L)
    checker = CollisionChecker(paper, world, Stance(anchor))
    q = [s.array for s in solve_ik(paper, anchor, Dock(Face((3, 1, 0), Direction.PZ))).solutions]
    assert checker.stance_free and all(checker.is_free(x) for x in q)
    wall = plate | {(2, y, z) for y in range(4) for z in (1, 2, 3)}  # a wall between the feet
    world.sync(wall)
    fresh = CollisionChecker(paper, CollisionWorld(wall, L), Stance(anchor))
    assert [checker.is_free(x) for x in q] == [fresh.is_free(x) for x in q] == [False] * len(q)
    world.sync(wall | {(1, 1, 1)})  # a block on the anchored face: the stance itself collides
    assert not checker.stance_free and not checker.is_free(q[0])
    world.sync(plate)
    assert checker.stance_free and all(checker.is_free(x) for x in q)
    assert np.array_equal(checker.is_free_many(np.array(q)), np.ones(len(q), dtype=bool))


def _hits(world: CollisionWorld, cell) -> bool:
    """Does a small ball at ``cell``'s centre touch a block of ``world``'s broadphase?"""
    import fcl

    probe = fcl.CollisionObject(fcl.Sphere(0.2 * L), fcl.Transform((np.asarray(cell, float) + 0.5) * L))
    data = fcl.CollisionData()
    world.manager.collide(probe, data, fcl.defaultCollisionCallback)
    return data.result.is_collision


@settings(max_examples=20, deadline=None)
@given(st.lists(st.tuples(st.integers(0, 11), st.integers(0, 11), st.integers(1, 2)), min_size=1, max_size=14,
                unique=True))
def test_blocks_synced_one_by_one_are_found_before_the_tree_is_rebalanced(added):
    # sync rebalances the broadphase tree only after edits of a tenth of it (here about 14 of
    # 144 blocks): every block must be found by a query at once, and a removed one no longer
    plate = {(x, y, 0) for x in range(12) for y in range(12)}
    world, blocks = CollisionWorld(plate, L), set(plate)
    for cell in added:
        blocks.add(cell)
        world.sync(blocks)
        assert _hits(world, cell)
    for cell in added:
        blocks.discard(cell)
        world.sync(blocks)
        assert not _hits(world, cell)
    assert world.cells == CollisionWorld(blocks, L).cells


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 2**32 - 1), st.lists(st.tuples(st.integers(-2, 5), st.integers(-2, 4), st.integers(1, 3)),
                                           min_size=1, max_size=6, unique=True))
def test_a_path_free_before_blocks_were_added_is_checked_near_them_alone(seed, added):
    # oracle: every row checked against the whole world after the blocks came (is_free), for
    # rows free before them; all_free(near=added) looks only at rows that come near the blocks
    paper = InchwormGeometry.paper()
    plate = {(x, y, 0) for x in range(4) for y in range(3)}
    world = CollisionWorld(plate, L)
    checker = CollisionChecker(paper, world, Stance(Dock(Face((1, 1, 0), Direction.PZ))))
    lo, hi = np.asarray(paper.joint_limits).T
    Q = np.random.default_rng(seed).uniform(lo, hi, size=(200, 5))
    Q = Q[checker.is_free_many(Q)]
    world.sync(plate | set(added))
    if not checker.stance_free:     # a block on the docked foot: nothing is free, near or not
        assert not checker.all_free(Q, near=np.array(added)) or len(Q) == 0
        return
    for q in Q:
        assert checker.all_free(q[None], near=np.array(added)) == checker.is_free(q)
