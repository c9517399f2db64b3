"""Navigation motions: dense collision re-check, limits, determinism, cache, times."""

from __future__ import annotations

import numpy as np
import pytest

from smac_opt import structures
from smac_opt.design import InchwormGeometry
from smac_opt.design.mass import MassBudget
from smac_opt.errors import NoPathError
from smac_opt.kinematics import CollisionChecker, CollisionWorld, Dock, Stance, build_pinocchio_model
from smac_opt.kinematics.docking import Carry, Foot
from smac_opt.lattice import Direction as D
from smac_opt.lattice import Face, Structure
from smac_opt.navigation.navigator import Navigator
from smac_opt.navigation.timing import TimingLimits
from smac_opt.site import FloorExtent

G = InchwormGeometry.paper()
PYRAMID = structures.pyramid()
START, TOP = Face((-1, -1, -1), D.PZ), Face((4, 4, 4), D.PZ)


ENGAGE_S, DISENGAGE_S = 20.0, 10.0
"""Paper §V-B: a step takes about 40 s, "about 20 s engaging" and "10 s disengaging" the gripper."""


@pytest.fixture(scope="module")
def climb():
    return Navigator(PYRAMID, G, seed=3).navigate(START, TOP)


@pytest.fixture(scope="module")
def wall_climb():
    """Up a 1 x 1 x 3 tower: the second step is anchored on the tower's -x side (gravity along the face)."""
    return Navigator(structures.tower(1, 3), G, seed=2).navigate(Face((-2, 0, -1), D.PZ), Face((0, 0, 2), D.PZ))


@pytest.fixture(scope="module")
def carrying_walk():
    """A walk with a block in foot TWO from the floor onto a lone block (an even number of steps)."""
    nav = Navigator(Structure.from_cells([(0, 0, 0)]), G, floor=FloorExtent(-3, -3, 3, 3), seed=1)
    return nav.navigate(Face((-2, 0, -1), D.PZ), Face((0, 0, 0), D.PZ), carrying_foot=Foot.TWO)


def gripper_seconds(path, start_foot=Foot.ONE, start_source=None, engage=ENGAGE_S, disengage=DISENGAGE_S):
    """Gripper time recounted from where the feet are: every step engages its moving foot on the
    target; it first disengages that foot only if the foot stood on a face (the paper's timing)."""
    where = {start_foot: path.start, start_foot.other: start_source}
    total = 0.0
    for s in path.steps:
        assert where[s.base_foot] == s.anchor        # the anchored foot is where it was put down
        mover = s.base_foot.other
        total += engage + (disengage if where[mover] is not None else 0.0)
        where[mover] = s.target
    return total


def rest_to_rest_time(distance, v, a):
    """Closed form: least time to cover ``distance`` from rest to rest at |speed| <= v, |accel| <= a."""
    return distance / v + v / a if distance >= v * v / a else 2.0 * np.sqrt(distance / a)


def test_every_trajectory_is_collision_free_when_rechecked_densely(climb):
    world = CollisionWorld(PYRAMID, G.block_side, floor=True)
    for m in climb.motions:
        checker = CollisionChecker(G, world, Stance(Dock(m.step.anchor, 0), m.step.base_foot, m.step.carrying))
        t = np.linspace(0.0, m.trajectory.duration, 2000)
        q = m.trajectory.sample(t)
        steps = np.abs(np.diff(q, axis=0)).max()
        assert steps < 0.01  # 2000 samples are denser than the 0.01 rad planning resolution
        free = checker.is_free_many(q[1:-1])  # the ends are engaged on their faces
        assert free.all(), f"{m.step.anchor} -> {m.step.target}"
        assert np.allclose(q[-1], m.step.q_engaged, atol=1e-9)


def test_motions_respect_the_joint_limits_and_chain_up(climb):
    v = TimingLimits().arrays(5)[0]
    prev = None
    for m in climb.motions:
        assert np.all(np.abs(m.trajectory.qd) <= v * (1 + 1e-9))
        if prev is not None:
            assert np.allclose(m.trajectory.q[0], prev.step.q_engaged, atol=1e-9)
        prev = m
    # the first step swings the free foot: an engage but no disengage (issue: 156.5 s charged for 146.5 s)
    assert climb.path.steps[0].source is None
    docked = gripper_seconds(climb.path)
    assert docked == ENGAGE_S * climb.path.inching + DISENGAGE_S * (climb.path.inching - 1)
    motion = sum(m.trajectory.t[-1] - m.trajectory.t[0] for m in climb.motions)
    assert climb.total_time_s == pytest.approx(motion + docked, rel=1e-12)


def test_motion_times_are_no_shorter_than_the_closed_form_minimum(climb):
    """Each joint covers at least its path's total variation from rest to rest, so a motion lasts at
    least the bang-coast-bang time of its busiest joint; the QP timing is near time-optimal."""
    v, a = TimingLimits().arrays(5)
    for m in climb.motions:
        travel = np.abs(np.diff(m.trajectory.q, axis=0)).sum(axis=0)
        bound = max(rest_to_rest_time(d, vj, aj) for d, vj, aj in zip(travel, v, a))
        # the QP linearises the acceleration limit between grid points (second order off straight
        # segments, timing.py) and OSQP stops at 1e-5: 0.1 % covers both
        assert m.trajectory.duration >= bound * (1 - 1e-3), (m.step.anchor, m.step.target)


def test_same_seed_same_motions(climb):
    again = Navigator(PYRAMID, G, seed=3).navigate(START, TOP)
    assert [m.step for m in again.motions] == [m.step for m in climb.motions]
    for a, b in zip(again.motions, climb.motions):
        assert np.array_equal(a.trajectory.q, b.trajectory.q)


def test_repeated_queries_reuse_motions():
    nav = Navigator(structures.plane(10, 10), G)
    first = nav.navigate(Face((0, 0, 0), D.PZ), Face((9, 9, 0), D.PZ))
    second = nav.navigate(Face((0, 0, 0), D.PZ), Face((9, 9, 0), D.PZ))
    assert first.motion_cache_hits < len(first.motions) and second.ompl_calls == 0
    assert second.motion_cache_hits == len(second.motions)
    assert [m.trajectory.duration for m in first.motions] == [m.trajectory.duration for m in second.motions]


def test_a_clear_straight_transfer_needs_no_ompl_a_blocked_one_does(climb):
    # the pyramid climb: flat steps swing straight over clear top faces; steps up the pyramid's
    # 1-block risers would sweep the foot through the riser on a straight line, so OMPL plans them
    assert 1 <= climb.ompl_calls < len(climb.motions)


@pytest.mark.parametrize("collides", [False, True])
def test_a_cached_motion_is_reused_where_the_blocks_near_it_changed_only_if_still_clear(collides):
    # the second step of a walk on a plane; then a block appears among the cells its motion passes
    # near. The cached motion is reused only if it is still collision-free there (by a fresh FCL
    # check here), else a new one is planned, and it is collision-free
    plane = structures.plane(8, 8)
    nav = Navigator(plane, G, seed=0)
    first_step, step = nav.facestar.path(Face((0, 0, 0), D.PZ), Face((6, 0, 0), D.PZ)).steps[:2]
    q_from = np.asarray(first_step.q_engaged)
    first = nav.step_motion(step, q_from)
    before = nav.facestar.graph
    origin, R = np.asarray(step.anchor.cell), Dock(step.anchor, 0).rotation()
    (entry,) = next(v for v in nav._motions.values() if v)
    near = sorted({tuple(int(v) for v in c) for c in origin + entry[0] @ R.T} - set(plane.cells))
    tried = 0
    for cell in (c for c in near if c[2] >= 0 and c != step.target.cell):
        graph = before.with_block(cell)
        fresh = Navigator(graph, G).checker.stance_checker(step)
        if bool(fresh.is_free_many(first.trajectory.q[1:-1]).all()) == collides:
            continue
        nav.update(graph)
        hits = nav.motion_cache_hits
        try:
            again = nav.step_motion(step, q_from)
        except NoPathError:      # the block is in the way of the lift or the approach too
            nav.update(before)
            continue
        tried += 1
        assert again.planned == collides and (nav.motion_cache_hits == hits + 1) == (not collides)
        assert (again.trajectory is first.trajectory) == (not collides)
        assert fresh.is_free_many(again.trajectory.q[1:-1]).all()
        break
    assert tried == 1, "no cell near the motion of the kind wanted"


def pinocchio_peaks(m, *, carrying=None, anchor=None):
    """Peak |tau| per joint along a motion by Pinocchio RNEA on a model docked at the step's real
    stance (base sole in the world, gravity -z), q and qd from the trajectory samples and qdd their
    time derivative (central differences, the samples being irregular in time)."""
    step = m.step
    carry = step.carrying if carrying is None else carrying
    stance = Stance(Dock(step.anchor if anchor is None else anchor, 0), step.base_foot, carry)
    robot = build_pinocchio_model(G, MassBudget(), base_pose=stance.base_sole(G.block_side),
                                  base_foot=step.base_foot, carrying=carry)
    t, q, qd = m.trajectory.t, m.trajectory.q, m.trajectory.qd
    qdd = np.gradient(qd, t, axis=0)
    return np.abs([robot.rnea(q[i], qd[i], qdd[i]) for i in range(len(t))]).max(axis=0)


def check_reported_peaks(nav):
    for m in nav.motions:
        # both are RNEA on the same point masses; only the base placement differs: round-off
        np.testing.assert_allclose(m.peak_torque, pinocchio_peaks(m), rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(nav.peak_torque, np.max([pinocchio_peaks(m) for m in nav.motions], axis=0),
                               rtol=1e-9, atol=1e-12)


def test_peak_torques_are_rnea_along_the_trajectories(climb, wall_climb):
    check_reported_peaks(climb)
    check_reported_peaks(wall_climb)
    # the check sees the gravity direction: the wall-anchored step recomputed as if its anchor were
    # a top face, or a top-anchored step as if on a wall, is off by far more than the tolerance
    wall = next(m for m in wall_climb.motions if m.step.anchor.direction is D.NX)
    upright = pinocchio_peaks(wall, anchor=Face(wall.step.anchor.cell, D.PZ))
    assert np.max(np.abs(upright - np.asarray(wall.peak_torque))) > 1e-2
    top = climb.motions[0]
    sideways = pinocchio_peaks(top, anchor=Face(top.step.anchor.cell, D.PX))
    assert np.max(np.abs(sideways - np.asarray(top.peak_torque))) > 1e-2


def test_peak_torques_of_a_carrying_walk_count_the_block(carrying_walk):
    assert {m.step.carrying for m in carrying_walk.motions} == {Carry.TIP, Carry.BASE}
    check_reported_peaks(carrying_walk)
    for m in carrying_walk.motions:
        without = pinocchio_peaks(m, carrying=Carry.NONE)
        if m.step.carrying is Carry.TIP:     # the 150 g block on the swinging foot loads the joints
            assert np.max(np.asarray(m.peak_torque) - without) > 1e-2
        else:                                # on the anchored foot it loads only the interface
            np.testing.assert_allclose(m.peak_torque, without, rtol=1e-9, atol=1e-12)


def test_peak_torques_stay_under_the_papers_servo(climb, wall_climb, carrying_walk):
    # JX PDI-HV5932MG: 30 kg-cm = 2.94 N*m (paper §III-B), the rating the motor was chosen by
    for nav in (climb, wall_climb, carrying_walk):
        assert max(nav.peak_torque) < 30 * 0.0980665


def test_a_step_without_a_motion_is_searched_around(monkeypatch):
    import smac_opt.navigation.navigator as navigator
    from smac_opt.errors import NoPathError

    real = navigator.plan_joint_path
    calls = []

    def first_fails(*args, **kwargs):
        calls.append(1)
        if len(calls) == 1:
            raise NoPathError("no motion (forced)")
        return real(*args, **kwargs)

    monkeypatch.setattr(navigator, "plan_joint_path", first_fails)
    nav = Navigator(PYRAMID, G, seed=3)            # its climb needs OMPL (a straight swing hits a riser)
    plain = Navigator(PYRAMID, G, seed=3).facestar.path(START, TOP)
    result = nav.navigate(START, TOP)
    assert result.replans == 1
    assert result.path.steps[-1].target == TOP
    assert [s.target for s in result.path.steps] != [s.target for s in plain.steps]
