"""The Pinocchio model (kinematics.pinocchio_model): same frames as our FK, and the point-mass
gravity torques of the paper's static analysis, checked by hand.

Frames to 1e-10 m (two independent float implementations of the same chain
agree to ~1e-15 m); torques to 1e-9 relative (sums of a dozen products).
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from smac_opt.design import InchwormGeometry, MassBudget
from smac_opt.errors import InvalidInputError
from smac_opt.kinematics import Carry, Foot, build_pinocchio_model, forward_kinematics
from smac_opt.kinematics.model import J2, J3, J4

G = 9.81


@settings(max_examples=40)
@given(st.lists(st.floats(-3.1, 3.1), min_size=5, max_size=5), st.lists(st.floats(-3, 3), min_size=3, max_size=3),
       st.sampled_from([1, 2]), st.floats(-0.01, 0.01))
def test_pinocchio_frames_match_forward_kinematics(q, euler, base_foot, offset):
    g = dataclasses.replace(InchwormGeometry.paper(), d=0.09, c=0.13, foot_offset=offset)   # asymmetric
    base = np.eye(4)
    base[:3, :3] = Rotation.from_euler("xyz", euler).as_matrix()
    base[:3, 3] = [0.3, -0.1, 0.2]
    robot = build_pinocchio_model(g, base_pose=base, base_foot=base_foot)
    frames = robot.frame_poses(q)
    ours = forward_kinematics(g, q, base, base_foot=base_foot).frames
    assert np.abs(frames["tip_sole"] - ours[-1]).max() < 1e-10
    assert np.abs(frames["base_sole"] - base).max() < 1e-10
    for name, k in (("j2", J2), ("j3", J3), ("j4", J4)):
        assert np.abs(frames[name][:3, 3] - ours[k, :3, 3]).max() < 1e-10


def test_upright_robot_needs_no_holding_torque(paper):
    """Every point mass lies on the vertical line through the pitch axes: zero moment."""
    robot = build_pinocchio_model(paper)
    assert np.abs(robot.gravity_torque(np.zeros(5))).max() < 1e-12


def test_horizontal_arm_torque_matches_hand_computation(paper):
    """B, C, D horizontal (q2 = 90 deg): the J2 holding torque is -g * sum(m_i * x_i) with x_i the
    horizontal lever of each point mass beyond J2 (a positive q2 lowers them)."""
    m = MassBudget()
    g = paper
    t = g.foot_thickness
    levers = [
        (m.link_per_m * g.b, g.b / 2), (m.servo + m.electronics, g.b),
        (m.link_per_m * g.c, g.b + g.c / 2), (m.servo, g.b + g.c),
        (m.link_per_m * g.d, g.b + g.c + g.d / 2), (m.servo, g.b + g.c + g.d - t),
        (m.foot, g.b + g.c + g.d - t / 2),
    ]
    expected = -G * sum(mass * x for mass, x in levers)
    q = np.array([0, np.pi / 2, 0, 0, 0])
    tau = build_pinocchio_model(g, m).gravity_torque(q)
    assert abs(tau[1] - expected) < 1e-9 * abs(expected)
    carried = build_pinocchio_model(g, m, carrying=Carry.TIP).gravity_torque(q)
    block_lever = g.b + g.c + g.d + g.block_side / 2            # block centre half a block beyond the sole
    assert abs(carried[1] - (expected - G * m.block * block_lever)) < 1e-9 * abs(expected)
    assert abs(tau[0]) < 1e-12                                  # J1 turns about the vertical


def test_rnea_at_rest_is_gravity_and_mass_is_complete(paper):
    robot = build_pinocchio_model(paper)
    q = np.array([0.3, 0.7, -1.1, 0.4, 0.2])
    assert np.allclose(robot.rnea(q, np.zeros(5), np.zeros(5)), robot.gravity_torque(q), atol=1e-12)
    m = MassBudget()
    budget = 5 * m.servo + 2 * m.foot + m.electronics + m.link_per_m * (paper.a + paper.b + paper.c + paper.d)
    assert abs(robot.total_mass - budget) < 1e-12


def test_base_foot_two_reports_torques_in_physical_joint_order(paper):
    """The mirrored pose held from foot TWO of the symmetric paper robot: J4 does J2's job and
    J2 does J4's, and the torques come back in J1..J5 order."""
    q = np.array([0, np.pi / 2, 0, 0, 0])
    one = build_pinocchio_model(paper).gravity_torque(q)
    mirrored = np.array([0, 0, 0, np.pi / 2, 0])                # from foot TWO: J4 plays J2's role
    two = build_pinocchio_model(paper, base_foot=2).gravity_torque(mirrored)
    assert np.allclose(two, one[::-1], atol=1e-12) and abs(two[3]) > 0.5


@pytest.mark.parametrize("foot", [Foot.ONE, Foot.TWO])
def test_rnea_many_is_rnea_row_by_row(paper, foot):
    robot = build_pinocchio_model(paper, base_foot=foot, carrying=Carry.TIP)
    rng = np.random.default_rng(5)
    Q, V, A = (rng.uniform(-1.5, 1.5, size=(7, 5)) for _ in range(3))
    assert np.allclose(robot.rnea_many(Q, V, A), [robot.rnea(q, v, a) for q, v, a in zip(Q, V, A)], atol=1e-12)
    with pytest.raises(InvalidInputError):
        robot.rnea_many(Q[0], V[0], A[0])
