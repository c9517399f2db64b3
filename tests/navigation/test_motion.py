"""OMPL joint-space planning: seeded determinism, dense re-check, statuses become errors."""

from __future__ import annotations

import time

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from smac_opt.errors import InvalidInputError, NoPathError, UnknownNameError
from smac_opt.navigation.motion import OMPL_SEEDS, PLANNERS, MotionConfig, plan_joint_path

LIMITS = [(-np.pi, np.pi)] * 5
START, GOAL = np.array([-0.8, 1, 0, 0, 0.0]), np.array([0.8, -1, 0.5, 0.5, 0.5])


def wall(q, margin=0.0):
    """Free outside a slab of joint space; ``margin`` inflates it."""
    return not (abs(q[1]) < 0.3 + margin and q[0] > -margin)


def test_same_seed_same_path_other_seed_other_path():
    a = plan_joint_path(wall, START, GOAL, LIMITS, seed=7)
    b = plan_joint_path(wall, START, GOAL, LIMITS, seed=7)
    c = plan_joint_path(wall, START, GOAL, LIMITS, seed=8)
    assert np.array_equal(a.waypoints, b.waypoints)
    assert not np.array_equal(a.waypoints, c.waypoints)
    assert np.allclose(a.waypoints[[0, -1]], [START, GOAL])
    assert a.solver.status == "Exact solution" and a.solver.name == "ompl.RRTConnect"


@pytest.mark.parametrize("seed", [-1, -(2**63), 2.5, "7"])
def test_a_seed_ompl_cannot_take_is_invalid_input(seed):
    with pytest.raises(InvalidInputError, match="seed") as err:
        plan_joint_path(wall, START, GOAL, LIMITS, seed=seed)
    assert len(str(err.value).splitlines()) == 1


def test_big_seeds_map_deterministically_onto_ompls_range():
    # navigation plans step k with seed + k from CLI seeds up to 2**63 - 1: those must plan, reproducibly
    top = plan_joint_path(wall, START, GOAL, LIMITS, seed=2**63 - 1 + 4)
    assert np.array_equal(top.waypoints, plan_joint_path(wall, START, GOAL, LIMITS, seed=2**63 - 1 + 4).waypoints)
    same = plan_joint_path(wall, START, GOAL, LIMITS, seed=np.int64(7) + OMPL_SEEDS)
    assert np.array_equal(same.waypoints, plan_joint_path(wall, START, GOAL, LIMITS, seed=7).waypoints)


@pytest.mark.parametrize("planner", PLANNERS)
def test_every_planner_gives_a_valid_path(planner):
    # planned against the wall inflated by the 0.01 rad check resolution, re-checked against the true one
    inflated = lambda q: wall(q, margin=0.01)  # noqa: E731
    # the default check budget is sized for RRTConnect; single-tree RRTs need more
    config = MotionConfig(planner=planner, max_checks=500_000, time_limit_s=5.0)
    path = plan_joint_path(inflated, START, GOAL, LIMITS, config=config, seed=1)
    assert all(wall(q) for q in path.dense(0.001))


def balls(centres, radius):
    return lambda q: bool(np.all(np.linalg.norm(centres - q[None, :], axis=1) > radius))


@settings(max_examples=15, deadline=None)
@given(st.integers(0, 10_000))
def test_paths_clear_obstacles_when_rechecked_densely(seed):
    rng = np.random.default_rng(seed)
    centres = rng.uniform(-1.5, 1.5, size=(6, 5))
    start, goal = np.full(5, -2.5), np.full(5, 2.5)
    config = MotionConfig(resolution=0.02)
    # planned against balls inflated by the check resolution, re-checked against the true balls:
    # a straight segment checked every 0.02 rad cannot enter a ball inflated by 0.02 rad unseen
    path = plan_joint_path(balls(centres, 0.62), start, goal, LIMITS, config=config, seed=seed)
    assert all(balls(centres, 0.6)(q) for q in path.dense(0.001))


def test_invalid_ends_and_no_solution_raise():
    with pytest.raises(NoPathError, match="start configuration .* in collision"):
        plan_joint_path(wall, [0.5, 0, 0, 0, 0], GOAL, LIMITS)
    with pytest.raises(NoPathError, match="outside the joint limits"):
        plan_joint_path(wall, START, [4.0, 0, 0, 0, 0], LIMITS)
    enclosed = lambda q: not (0.5 < np.linalg.norm(q - 2.0) < 0.8)  # noqa: E731
    with pytest.raises(NoPathError, match="no collision-free motion"):
        plan_joint_path(enclosed, np.zeros(5), np.full(5, 2.0), LIMITS, config=MotionConfig(max_checks=2_000))
    with pytest.raises(UnknownNameError, match="unknown planner"):
        MotionConfig(planner="AStar")
    for bad in ({"range": 0.0}, {"search_resolution": -0.05}, {"max_checks": 0}):
        with pytest.raises(InvalidInputError, match="must be positive"):
            MotionConfig(**bad)


def test_a_search_ends_on_its_check_budget_alike_on_a_slow_machine():
    # the budget counts validity checks, not seconds: a slower test (as on a loaded machine)
    # ends the same search at the same point, with the same path or the same refusal
    def enclosed(calls, pause):
        def valid(q):
            calls.append(q)
            time.sleep(pause)
            return not (0.5 < np.linalg.norm(q - 2.0) < 0.8)
        return valid

    config = MotionConfig(max_checks=1_000)
    runs = []
    for pause in (0.0, 2e-4):
        calls: list = []
        with pytest.raises(NoPathError, match=r"in 1,0\d\d validity checks"):
            plan_joint_path(enclosed(calls, pause), np.zeros(5), np.full(5, 2.0), LIMITS, config=config, seed=3)
        runs.append(np.array(calls))
    # RRTConnect looks at the budget once per iteration: it may overshoot by one extension
    assert len(runs[0]) == len(runs[1]) and 1_000 <= len(runs[0]) < 1_100
    assert np.array_equal(runs[0], runs[1])


@pytest.mark.parametrize("reach", [None, 0.5, 0.1])
def test_the_tree_extension_range_is_the_planners(reach):
    # unsimplified, the path is tree edges, each at most the range long; every path is valid
    # whatever the range (re-checked densely against the true wall)
    inflated = lambda q: wall(q, margin=0.01)  # noqa: E731
    path = plan_joint_path(inflated, START, GOAL, LIMITS, config=MotionConfig(range=reach, simplify=False), seed=1)
    assert all(wall(q) for q in path.dense(0.001))
    if reach is not None:
        assert np.linalg.norm(np.diff(path.waypoints, axis=0), axis=1).max() <= reach + 1e-9
