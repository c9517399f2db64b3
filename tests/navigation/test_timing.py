"""Minimum-time time-parameterization (Clarabel, OSQP as the second route): analytic trapezoids,
limits on any path, the time-scaling law, both solvers agreeing."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from smac_opt.errors import InvalidInputError, UnknownNameError
from smac_opt.navigation.timing import (
    DEFAULT_JOINT_ACCELERATION, PAPER_JOINT_SPEED, JointTrajectory, TimingLimits, time_parameterize,
)

V, A = PAPER_JOINT_SPEED, DEFAULT_JOINT_ACCELERATION


def accelerations(tr: JointTrajectory) -> np.ndarray:
    return np.diff(tr.qd, axis=0) / np.diff(tr.t)[:, None]


def test_defaults_are_the_sizing_profile():
    assert (math.degrees(V), math.degrees(A)) == pytest.approx((30.0, 20.0))


def test_straight_line_is_the_analytic_trapezoid():
    tr = time_parameterize(np.array([[0, 0, 0, 0, 0], [1.0, 0.5, 0, 0, 0]]))
    # joint 1 leads: 1 rad at 30 deg/s with 60 deg/s^2 ramps takes D/v + v/a
    assert tr.duration == pytest.approx(1.0 / V + V / A, rel=1e-3)  # grid of 0.01 rad
    # an interior-point optimum approaches the speed bound from inside, to its tolerance
    assert np.abs(tr.qd[:, 0]).max() == pytest.approx(V, rel=1e-4)
    assert tr.solver.name == "clarabel" and tr.solver.status == "solved"


def test_short_move_is_a_triangle():
    tr = time_parameterize(np.array([[0.0] * 5, [0.1, 0, 0, 0, 0]]))
    assert tr.duration == pytest.approx(2 * math.sqrt(0.1 / A), rel=1e-3)
    assert np.abs(tr.qd).max() < V


def test_rest_to_rest_and_no_motion():
    tr = time_parameterize(np.array([[0.0] * 5, [0.3, -0.2, 0.1, 0, 0], [0.3, 0.4, 0, 0, 0.2]]))
    assert np.allclose(tr.qd[[0, -1]], 0.0)
    assert np.allclose(tr.q[[0, -1]], [[0.0] * 5, [0.3, 0.4, 0, 0, 0.2]])
    still = time_parameterize(np.zeros((3, 5)))
    assert still.duration == 0.0


paths = st.integers(2, 5).flatmap(
    lambda k: arrays(float, (k, 5), elements=st.floats(-1.5, 1.5, allow_nan=False, width=32)))


@settings(max_examples=25)
@given(paths)
def test_limits_hold_on_any_polyline(path):
    tr = time_parameterize(path)
    if tr.duration == 0.0:
        return
    # the speed cap is enforced exactly (b is clipped to it); the acceleration rows to the
    # solver's feasibility tolerance (Clarabel's is 1e-8), so 1e-4 relative is ample
    assert np.all(np.abs(tr.qd) <= V * (1 + 1e-9))
    assert np.all(np.abs(accelerations(tr)) <= A * (1 + 1e-4))
    # no joint can beat its own distance at full speed
    lower = np.abs(np.diff(path, axis=0)).sum(axis=0).max() / V
    assert tr.duration >= lower * (1 - 1e-9)


@settings(max_examples=15)
@given(paths)
def test_clarabel_and_osqp_agree(path):
    ipm, admm = time_parameterize(path), time_parameterize(path, solver="osqp")
    assume(ipm.duration > 0)
    assert (ipm.solver.name, admm.solver.name) == ("clarabel", "osqp")
    # the same strongly convex QP: one optimum. OSQP stops at eps 1e-5 and polishes; measured
    # agreement on 219 pieces of a pyramid build was 2e-5, so 1e-3 leaves room
    assert ipm.duration == pytest.approx(admm.duration, rel=1e-3, abs=1e-9)


@settings(max_examples=10)
@given(paths, st.floats(0.5, 3.0))
def test_time_scales_with_speed(path, k):
    slow = time_parameterize(path)
    fast = time_parameterize(path, TimingLimits(V * k, A * k * k))
    # k times the speed and k^2 the acceleration: the same profile, k times faster
    assert fast.duration == pytest.approx(slow.duration / k, rel=1e-3, abs=1e-9)


def test_bad_input():
    with pytest.raises(InvalidInputError, match="positive"):
        time_parameterize(np.zeros((2, 5)), TimingLimits(velocity=0.0))
    with pytest.raises(InvalidInputError, match="finite"):
        time_parameterize(np.array([[0.0, np.nan]]))
    with pytest.raises(InvalidInputError, match=r"\(M, n\)"):
        time_parameterize(np.zeros(5))
    with pytest.raises(UnknownNameError, match="unknown timing solver 'ecos'"):
        time_parameterize(np.zeros((2, 5)), solver="ecos")


def test_sample_interpolates_positions():
    tr = time_parameterize(np.array([[0.0] * 5, [1.0, 0, 0, 0, 0]]))
    mid = tr.sample(tr.duration / 2)
    assert mid[0, 0] == pytest.approx(0.5, abs=1e-3)  # symmetric trapezoid: halfway at half time


def test_a_reversal_stops_and_is_two_trapezoids():
    tr = time_parameterize(np.array([[0.0] * 5, [1.0, 0, 0, 0, 0], [0.0] * 5]))
    assert tr.duration == pytest.approx(2 * (1.0 / V + V / A), rel=1e-3)
    turn = int(np.argmax(tr.q[:, 0]))
    assert np.allclose(tr.qd[turn], 0.0)
