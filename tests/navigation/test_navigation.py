"""Navigation motions: dense collision re-check, limits, determinism, cache, times."""

from __future__ import annotations

import numpy as np
import pytest

from smac_opt import structures
from smac_opt.design import InchwormGeometry
from smac_opt.kinematics import CollisionChecker, CollisionWorld, Dock, Stance
from smac_opt.lattice import Direction as D
from smac_opt.lattice import Face
from smac_opt.navigation.navigator import Navigator, PAPER_DISENGAGE_S, PAPER_ENGAGE_S
from smac_opt.navigation.timing import TimingLimits

G = InchwormGeometry.paper()
PYRAMID = structures.pyramid()
START, TOP = Face((-1, -1, -1), D.PZ), Face((4, 4, 4), D.PZ)


@pytest.fixture(scope="module")
def climb():
    return Navigator(PYRAMID, G, seed=3).navigate(START, TOP)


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
    assert climb.path.steps[0].source is None and all(s.source is not None for s in climb.path.steps[1:])
    assert climb.total_time_s == pytest.approx(
        climb.motion_time_s + climb.path.inching * PAPER_ENGAGE_S + (climb.path.inching - 1) * PAPER_DISENGAGE_S)


def test_same_seed_same_motions(climb):
    again = Navigator(PYRAMID, G, seed=3).navigate(START, TOP)
    assert [m.step for m in again.motions] == [m.step for m in climb.motions]
    for a, b in zip(again.motions, climb.motions):
        assert np.array_equal(a.trajectory.q, b.trajectory.q)


def test_repeated_queries_reuse_motions():
    nav = Navigator(structures.plane(10, 10), G)
    first = nav.navigate(Face((0, 0, 0), D.PZ), Face((9, 9, 0), D.PZ))
    second = nav.navigate(Face((0, 0, 0), D.PZ), Face((9, 9, 0), D.PZ))
    assert first.ompl_calls >= 1 and second.ompl_calls == 0
    assert second.motion_cache_hits == len(second.motions)
    assert [m.trajectory.duration for m in first.motions] == [m.trajectory.duration for m in second.motions]


def test_peak_torques_stay_under_the_papers_servo(climb):
    # JX PDI-HV5932MG: 30 kg-cm = 2.94 N*m (paper §III-B); slow motions stay well below it
    assert 0 < max(climb.peak_torque) < 30 * 0.0980665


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
    nav = Navigator(structures.plane(8, 8), G)
    plain = Navigator(structures.plane(8, 8), G).facestar.path(Face((0, 0, 0), D.PZ), Face((7, 7, 0), D.PZ))
    result = nav.navigate(Face((0, 0, 0), D.PZ), Face((7, 7, 0), D.PZ))
    assert result.replans == 1
    assert result.path.steps[-1].target == Face((7, 7, 0), D.PZ)
    assert [s.target for s in result.path.steps] != [s.target for s in plain.steps]
