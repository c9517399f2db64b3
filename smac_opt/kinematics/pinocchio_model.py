"""The inchworm as a Pinocchio model, built in code from `InchwormGeometry` and `MassBudget`.

Used to cross-check `forward_kinematics` and for dynamics (RNEA, gravity
torques) with the point-mass model of the paper (§III-B, "a point mass
dynamic model of the robot"). The model is fixed-base: the base foot is
docked and its sole frame is placed at ``base_pose`` in the world (gravity is
the world's -z). Joints J1..J5 in the same order and sign as
`forward_kinematics` (J5 turns about the tip sole's -z, see `model`).

Point masses (`MassBudget` fields):

* one servo per joint: J2, J3, J4 at their axes; J1 and J5 on the foot normal
  at the top of the foot plate (``foot_thickness`` above the sole);
* ``link_per_m`` times each link length at the link's midpoint;
* ``foot`` at the middle of each foot plate;
* ``electronics`` at the middle joint J3;
* ``block`` at the carried block's centre, half a block beyond the sole.

Masses fixed to the base foot (its plate, J1's servo, a block it carries)
are attached to the universe: they do not load J1..J5, and
`pinocchio.computeTotalMass` leaves them out; `PinocchioRobot.total_mass`
counts everything.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..design.geometry import InchwormGeometry
from ..design.mass import MassBudget
from ..errors import InvalidInputError
from .docking import Carry, Foot
from .model import Chain, as_configurations, as_pose

FRAMES = ("base_sole", "j2", "j3", "j4", "tip_sole")
"""Operational frames added to the model, by name."""


@dataclass(frozen=True, eq=False)
class PinocchioRobot:
    """A built model and the ids of its `FRAMES`; ``data`` is a scratch buffer (not thread-safe)."""

    model: object
    data: object
    frame_ids: dict
    base_foot: Foot
    total_mass: float

    def frame_poses(self, q) -> dict[str, np.ndarray]:
        """World 4x4 poses of `FRAMES` at configuration ``q`` (J1..J5, physical order)."""
        import pinocchio as pin

        qc = self._chain_q(q)
        pin.framesForwardKinematics(self.model, self.data, qc)
        return {name: self.data.oMf[fid].homogeneous.copy() for name, fid in self.frame_ids.items()}

    def rnea(self, q, v, a) -> np.ndarray:
        """Joint torques (N*m, J1..J5) for positions, velocities (rad/s), accelerations (rad/s^2)."""
        import pinocchio as pin

        tau = pin.rnea(self.model, self.data, self._chain_q(q), self._chain_q(v), self._chain_q(a))
        return self._physical(tau)

    def rnea_many(self, Q, V, A) -> np.ndarray:
        """`rnea` for each row of ``Q``, ``V``, ``A`` (N, 5): joint torques (N, 5), N*m."""
        import pinocchio as pin

        rows = [as_configurations(x) for x in (Q, V, A)]
        if not (rows[0].ndim == 2 and rows[0].shape == rows[1].shape == rows[2].shape):
            raise InvalidInputError(f"expected three (N, 5) arrays, got shapes {[r.shape for r in rows]}")
        rows = [np.ascontiguousarray(self._flip(r)) for r in rows]
        tau = np.array([pin.rnea(self.model, self.data, q, v, a) for q, v, a in zip(*rows)]).reshape(-1, 5)
        return self._flip(tau).copy()

    def gravity_torque(self, q) -> np.ndarray:
        """Torques (N*m, J1..J5) that hold the pose ``q`` against gravity."""
        import pinocchio as pin

        return self._physical(pin.computeGeneralizedGravity(self.model, self.data, self._chain_q(q)))

    def _chain_q(self, q) -> np.ndarray:
        arr = as_configurations(q)
        if arr.shape != (5,):
            raise InvalidInputError(f"expected one configuration of 5 angles, got shape {arr.shape}")
        return self._flip(arr).copy()

    def _physical(self, tau: np.ndarray) -> np.ndarray:
        return self._flip(np.array(tau, dtype=float)).copy()

    def _flip(self, a: np.ndarray) -> np.ndarray:
        """Angles (last axis) between physical order J1..J5 and the model's base-to-tip order."""
        return a if self.base_foot is Foot.ONE else a[..., ::-1]


def build_pinocchio_model(geometry: InchwormGeometry, masses: MassBudget | None = None, *,
                          base_pose=None, base_foot: Foot | int = Foot.ONE,
                          carrying: Carry | bool | None = Carry.NONE,
                          gravity: float = 9.81) -> PinocchioRobot:
    """Fixed-base Pinocchio model of the robot docked by ``base_foot`` at ``base_pose`` (4x4, m).

    ``carrying`` TIP puts the block mass on the free foot, BASE on the base
    foot. ``gravity`` (m/s^2) acts along the world's -z.
    """
    import pinocchio as pin

    m = masses if masses is not None else MassBudget()
    carry = Carry.parse(carrying)
    ch = Chain.of(geometry, base_foot)
    g, L = geometry, geometry.block_side
    T0 = np.eye(4) if base_pose is None else as_pose(base_pose, "base_pose")
    t = g.foot_thickness

    model = pin.Model()
    model.name = "inchworm"
    model.gravity = pin.Motion(np.array([0.0, 0.0, -float(gravity)]), np.zeros(3))
    zero3 = np.zeros((3, 3))

    def point(joint: int, mass: float, where) -> None:
        if mass > 0:
            model.appendBodyToJoint(joint, pin.Inertia(float(mass), np.asarray(where, float), zero3),
                                    pin.SE3.Identity())

    def revolute(parent: int, joint_model, placement: np.ndarray, index: int) -> int:
        lo, hi = ch.limits[index]
        return model.addJoint(parent, joint_model, pin.SE3(placement), f"J{index + 1}",
                              np.array([np.inf]), np.array([np.inf]), np.array([lo]), np.array([hi]))

    def trans(x: float, y: float, z: float) -> np.ndarray:
        T = np.eye(4)
        T[:3, 3] = (x, y, z)
        return T

    base_block = carry is Carry.BASE
    tip_block = carry is Carry.TIP
    # base foot: fixed to the world
    point(0, m.foot, T0[:3, :3] @ [0, 0, t / 2] + T0[:3, 3])
    point(0, m.servo, T0[:3, :3] @ [0, 0, t] + T0[:3, 3])
    if base_block:
        point(0, m.block, T0[:3, :3] @ [0, 0, -L / 2] + T0[:3, 3])
    j1 = revolute(0, pin.JointModelRZ(), T0, 0)
    point(j1, m.link_per_m * ch.a, [ch.offset, 0, ch.a / 2])
    point(j1, m.servo, [ch.offset, 0, ch.a])
    j2 = revolute(j1, pin.JointModelRY(), trans(ch.offset, 0, ch.a), 1)
    point(j2, m.link_per_m * ch.b, [0, 0, ch.b / 2])
    point(j2, m.servo + m.electronics, [0, 0, ch.b])
    j3 = revolute(j2, pin.JointModelRY(), trans(0, 0, ch.b), 2)
    point(j3, m.link_per_m * ch.c, [0, 0, ch.c / 2])
    point(j3, m.servo, [0, 0, ch.c])
    j4 = revolute(j3, pin.JointModelRY(), trans(0, 0, ch.c), 3)
    point(j4, m.link_per_m * ch.d, [0, 0, ch.d / 2])
    point(j4, m.servo, [-ch.offset, 0, ch.d - t])          # tip ankle z = -(link D z)
    flip = trans(-ch.offset, 0, ch.d)
    flip[:3, :3] = np.diag([1.0, -1.0, -1.0])                # tip ankle: link D frame turned by pi about x
    j5 = revolute(j4, pin.JointModelRevoluteUnaligned(np.array([0.0, 0.0, -1.0])), flip, 4)
    point(j5, m.foot, [0, 0, t / 2])
    if tip_block:
        point(j5, m.block, [0, 0, -L / 2])

    ids = {
        "base_sole": model.addFrame(pin.Frame("base_sole", 0, pin.SE3(T0), pin.FrameType.OP_FRAME)),
        "j2": model.addFrame(pin.Frame("j2", j2, pin.SE3.Identity(), pin.FrameType.OP_FRAME)),
        "j3": model.addFrame(pin.Frame("j3", j3, pin.SE3.Identity(), pin.FrameType.OP_FRAME)),
        "j4": model.addFrame(pin.Frame("j4", j4, pin.SE3.Identity(), pin.FrameType.OP_FRAME)),
        "tip_sole": model.addFrame(pin.Frame("tip_sole", j5, pin.SE3.Identity(), pin.FrameType.OP_FRAME)),
    }
    total = (5 * m.servo + m.link_per_m * (g.a + g.b + g.c + g.d) + 2 * m.foot + m.electronics
             + (m.block if carry is not Carry.NONE else 0.0))
    return PinocchioRobot(model, model.createData(), ids, ch.base_foot, float(total))
