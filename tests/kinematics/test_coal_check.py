"""The C++ verdicts (`kinematics.coal_check`: Pinocchio places the parts, coal tests them against
an octree of the blocks) against the FCL model (`CollisionChecker.contacts`: numpy kinematics,
python-fcl shapes, one box per block). The two share only the part list.

Poses are drawn at random and, to test where verdicts are hard, on the collision boundary
(bisected on the FCL verdict to 2^-30 of a segment): a hundredth of the segment inside it and
outside it. That puts parts about a millimetre into or out of a block, far above either
library's GJK error (~2e-5 m, COOKBOOK §2.1).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from smac_opt.kinematics import Carry, CollisionChecker, CollisionWorld, Dock, Foot, Stance
from smac_opt.lattice import Direction, Face

PLATE = [(x, y, 0) for x in range(5) for y in range(5)]


def fcl_free(checker: CollisionChecker, q) -> bool:
    return checker.stance_free and checker.contacts(q) == ()


def boundary_poses(checker: CollisionChecker, Q: np.ndarray, verdicts: np.ndarray, pairs: int) -> np.ndarray:
    """Poses a hundredth of a segment either side of where the FCL verdict flips along it."""
    out = []
    for a, b in zip(Q[verdicts][:pairs], Q[~verdicts][:pairs]):
        lo, hi = 0.0, 1.0
        for _ in range(30):
            mid = (lo + hi) / 2
            lo, hi = (mid, hi) if fcl_free(checker, a + mid * (b - a)) else (lo, mid)
        out += [a + max(0.0, lo - 0.01) * (b - a), a + min(1.0, hi + 0.01) * (b - a)]
    return np.array(out).reshape(-1, 5)


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), foot=st.sampled_from(list(Foot)),
       carry=st.sampled_from(list(Carry)), extra=st.integers(0, 6))
def test_coal_and_fcl_give_the_same_verdicts(paper, seed, foot, carry, extra):
    rng = np.random.default_rng(seed)
    cells = PLATE + [(int(x), int(y), int(z)) for x, y, z in rng.integers((0, 0, 1), (5, 5, 4), size=(extra, 3))]
    world = CollisionWorld(cells, paper.block_side)
    anchor = Face((2, 2, 0), Direction.PZ) if (2, 2, 1) not in cells else Face((2, 2, 1), Direction.PZ)
    checker = CollisionChecker(paper, world, Stance(Dock(anchor), foot, carry))
    lo, hi = np.asarray(paper.joint_limits).T
    Q = rng.uniform(lo, hi, size=(120, 5))
    verdicts = np.array([fcl_free(checker, q) for q in Q])
    assert np.array_equal(checker.is_free_many(Q), verdicts)
    edge = boundary_poses(checker, Q, verdicts, pairs=8)
    assert np.array_equal(checker.is_free_many(edge), [fcl_free(checker, q) for q in edge])


def test_the_blocks_follow_the_world_as_it_changes(paper):
    """Blocks added near the stance and taken away again: the verdicts follow each version."""
    world = CollisionWorld(PLATE, paper.block_side)
    checker = CollisionChecker(paper, world, Stance(Dock(Face((2, 2, 0), Direction.PZ))))
    Q = np.random.default_rng(7).uniform(*np.asarray(paper.joint_limits).T, size=(200, 5))
    before = checker.is_free_many(Q)
    for cells in (PLATE + [(2, 3, 1), (3, 2, 2)], PLATE + [(1, 1, 1)], PLATE):
        world.sync(cells)
        assert np.array_equal(checker.is_free_many(Q), [fcl_free(checker, q) for q in Q])
    assert np.array_equal(checker.is_free_many(Q), before)


def test_only_the_blocks_within_reach_are_in_the_octree(paper):
    """A block far beyond any part's reach is left out; one inside the reach is kept."""
    far, near = (40, 40, 0), (3, 3, 1)
    world = CollisionWorld(PLATE + [far, near], paper.block_side)
    checker = CollisionChecker(paper, world, Stance(Dock(Face((2, 2, 0), Direction.PZ))))
    checker.is_free(np.zeros(5))
    held = {tuple(c) for c in checker._fast._blocks().tolist()}        # what its octree is built from
    assert near in held and far not in held and held <= set(world.cells)


def test_a_pose_coal_once_called_free_is_a_collision(paper):
    """Regression (`coal_check.CoalRobot`, contacts on): with Pinocchio's requests (no contacts,
    each pair's GJK started from its last direction) coal's octree test called the fifth of
    these poses free, after the four before it, with link C 21 mm inside a block."""
    case = json.loads((Path(__file__).parent / "data" / "coal_octree_case.json").read_text())
    st_ = case["stance"]
    stance = Stance(Dock(Face(tuple(st_["face"]), Direction[st_["direction"]])), Foot[st_["base_foot"]],
                    Carry.parse(st_["carrying"]))
    checker = CollisionChecker(paper, CollisionWorld([tuple(c) for c in case["blocks"]], paper.block_side), stance)
    poses = np.array(case["poses"])
    assert [checker.is_free(q) for q in poses] == [False] * 5
    assert all(checker.contacts(q) for q in poses)
    assert ("C", (6, 2, 1)) in {(c.part, c.other) for c in checker.contacts(poses[-1])}


def test_a_change_out_of_reach_keeps_the_octree_and_one_in_reach_rebuilds_it(paper):
    world = CollisionWorld(PLATE, paper.block_side)
    checker = CollisionChecker(paper, world, Stance(Dock(Face((2, 2, 0), Direction.PZ))))
    checker.is_free(np.zeros(5))
    held = checker._fast._octree
    world.sync(PLATE + [(60, 0, 0)])                       # far away
    world.sync(PLATE + [(60, 0, 0), (61, 0, 0)])
    assert np.array_equal(world.changed_since(world.version - 2), [[60, 0, 0], [61, 0, 0]])
    checker.is_free(np.zeros(5))
    assert checker._fast._octree is held
    world.sync(PLATE + [(3, 3, 1)])                        # within reach, and the far blocks gone
    checker.is_free(np.zeros(5))
    assert checker._fast._octree is not held


def test_verdicts_follow_the_world_after_more_changes_than_are_kept(paper):
    """More versions than `collision._CHANGES_KEPT` between two verdicts: the blocks are read again."""
    from smac_opt.kinematics.collision import _CHANGES_KEPT

    world = CollisionWorld(PLATE, paper.block_side)
    checker = CollisionChecker(paper, world, Stance(Dock(Face((2, 2, 0), Direction.PZ))))
    Q = np.random.default_rng(3).uniform(*np.asarray(paper.joint_limits).T, size=(150, 5))
    checker.is_free_many(Q)
    for k in range(_CHANGES_KEPT + 5):
        world.sync(PLATE + [(3, 2, 1)] + [(70 + k, 0, 0)])
    assert world.changed_since(0) is None
    assert np.array_equal(checker.is_free_many(Q), [fcl_free(checker, q) for q in Q])


def test_two_stances_sharing_one_robot_each_see_their_own_blocks(paper):
    """Checkers of one thread share the C++ robot model and swap their octree into it: verdicts
    taken in turn, on two worlds, are each world's own."""
    a = CollisionChecker(paper, CollisionWorld(PLATE, paper.block_side), Stance(Dock(Face((2, 2, 0), Direction.PZ))))
    b = CollisionChecker(paper, CollisionWorld(PLATE + [(3, 2, 1), (2, 3, 2), (1, 2, 1)], paper.block_side),
                         Stance(Dock(Face((2, 2, 0), Direction.PZ))))
    Q = np.random.default_rng(11).uniform(*np.asarray(paper.joint_limits).T, size=(150, 5))
    got_a, got_b = zip(*[(a.is_free(q), b.is_free(q)) for q in Q])
    assert a._fast.robot is b._fast.robot
    assert list(got_a) == [fcl_free(a, q) for q in Q] and list(got_b) == [fcl_free(b, q) for q in Q]
    assert got_a != got_b


def test_each_thread_has_its_own_robot_model(paper):
    """The shared C++ robot model is per thread, so checkers used in two threads do not swap
    their blocks under each other (a checker itself is still for one thread)."""
    import threading

    def robot_of_new_checker(out: list) -> None:
        checker = CollisionChecker(paper, CollisionWorld(PLATE, paper.block_side), Stance(Dock(Face((2, 2, 0),
                                                                                                    Direction.PZ))))
        checker.is_free(np.zeros(5))
        out.append(checker._fast.robot)

    here, there = [], []
    robot_of_new_checker(here)
    robot_of_new_checker(here)
    worker = threading.Thread(target=robot_of_new_checker, args=(there,))
    worker.start()
    worker.join()
    assert here[0] is here[1] and there[0] is not here[0]


def test_octrees_dropped_for_memory_are_built_again(paper, monkeypatch):
    """Only `coal_check.OCTREES_KEPT` octrees stay built; a stance whose octree was dropped builds it
    again at its next verdict, and every verdict still matches FCL."""
    from smac_opt.kinematics import coal_check

    monkeypatch.setattr(coal_check, "OCTREES_KEPT", 2)
    checkers = [CollisionChecker(paper, CollisionWorld(PLATE + extra, paper.block_side),
                                 Stance(Dock(Face((2, 2, 0), Direction.PZ))))
                for extra in ([], [(3, 2, 1)], [(2, 3, 2), (1, 2, 1)], [(3, 3, 1), (1, 1, 2)])]
    Q = np.random.default_rng(13).uniform(*np.asarray(paper.joint_limits).T, size=(40, 5))
    for q in Q:
        for checker in checkers:
            assert checker.is_free(q) == fcl_free(checker, q)
        assert sum(checker._fast._octree is not None for checker in checkers) <= 2
