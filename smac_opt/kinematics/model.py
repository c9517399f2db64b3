"""Forward kinematics of the inchworm, vectorized over configurations (paper §III-B).

Conventions (SI; angles in rad):

* A configuration is ``q = (q1, q2, q3, q4, q5)`` for J1..J5 in that order,
  J1 at foot ONE, J5 at foot TWO, whichever foot is the base.
* Zero pose: the robot fully extended, every link along the base foot's
  normal, the other foot upside down at the top (the paper's static worst
  case, §III-B, turned upright).
* J1 turns the leg plane about the base sole's z axis (right hand). The leg
  plane's forward direction is ``u = cos(q1) x + sin(q1) y`` of the base sole.
* J2, J3, J4 pitch about the leg plane normal ``y_leg = z x u``: a positive
  angle tips the distal links from the normal toward ``+u``. Link directions
  in the leg plane are ``phi_B = q2``, ``phi_C = q2 + q3``,
  ``phi_D = q2 + q3 + q4`` measured from the base normal toward ``u``.
* J5 turns the distal sole about its own normal; the sole frame is the distal
  ankle frame turned by ``-q5``. With this sign, taking foot TWO as the base
  reverses the configuration exactly: ``q_from_two = q[::-1]``.
* Link A runs from the sole along the normal to J2 at ``(foot_offset, 0, a)``
  in the leg frame; D mirrors it at the other end.

Frames returned by `forward_kinematics`, base to tip (`FRAME_NAMES`):
base sole, base ankle (leg frame after J1, origin at the sole), J2, J3, J4
(origin at the joint, z along links B, C, D), tip ankle (origin at the tip
sole, z along the tip normal, x in the leg plane), tip sole.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..design.geometry import InchwormGeometry
from ..errors import InvalidInputError
from .docking import Foot

FRAME_NAMES: tuple[str, ...] = ("base_sole", "base_ankle", "j2", "j3", "j4", "tip_ankle", "tip_sole")
"""Names of the 7 frames of a `ChainPose`, from the base sole to the tip sole."""

BASE_SOLE, BASE_ANKLE, J2, J3, J4, TIP_ANKLE, TIP_SOLE = range(7)


@dataclass(frozen=True)
class Chain:
    """The geometry read from one base foot: lengths (m) and joint limits (rad) in base-to-tip order."""

    a: float
    b: float
    c: float
    d: float
    offset: float
    limits: tuple[tuple[float, float], ...]
    base_foot: Foot

    @classmethod
    def of(cls, geometry: InchwormGeometry, base_foot: Foot | int = Foot.ONE) -> Chain:
        foot = as_foot(base_foot)
        g = geometry
        if foot is Foot.ONE:
            return cls(g.a, g.b, g.c, g.d, g.foot_offset, tuple(g.joint_limits), foot)
        return cls(g.d, g.c, g.b, g.a, g.foot_offset, tuple(g.joint_limits)[::-1], foot)

    def to_chain(self, q: np.ndarray) -> np.ndarray:
        """Physical order (J1..J5) to base-to-tip order."""
        return q if self.base_foot is Foot.ONE else q[..., ::-1]

    to_physical = to_chain  # reversing is its own inverse


def as_foot(foot: Foot | int) -> Foot:
    try:
        return Foot(foot)
    except ValueError:
        raise InvalidInputError(f"foot must be 1 or 2, got {foot!r}") from None


def as_configurations(q) -> np.ndarray:
    """``q`` as a float array of shape (..., 5); raises `InvalidInputError` otherwise."""
    arr = np.asarray(q, dtype=float)
    if arr.ndim == 0 or arr.shape[-1] != 5:
        raise InvalidInputError(f"configurations must have 5 joint angles in the last axis, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise InvalidInputError("configurations must be finite")
    return arr


def as_pose(T, name: str = "pose") -> np.ndarray:
    """A 4x4 rigid transform (rotation orthonormal and right-handed to 1e-6), as floats."""
    arr = np.asarray(T, dtype=float)
    if arr.shape != (4, 4) or not np.isfinite(arr).all():
        raise InvalidInputError(f"{name} must be a finite 4x4 transform, got shape {arr.shape}")
    R = arr[:3, :3]
    err = np.abs(R.T @ R - _I3).max()
    det = float(np.dot(np.cross(R[:, 0], R[:, 1]), R[:, 2]))
    if err > 1e-6 or det < 0 or np.abs(arr[3] - _LAST_ROW).max() > 0:
        raise InvalidInputError(f"{name} must be a rigid transform (orthonormal rotation, last row 0 0 0 1)")
    return arr


_I3 = np.eye(3)
_LAST_ROW = np.array([0.0, 0.0, 0.0, 1.0])


def rigid_inverse(T: np.ndarray) -> np.ndarray:
    """Inverse of a rigid 4x4 transform."""
    out = np.eye(4)
    R = T[:3, :3]
    out[:3, :3] = R.T
    out[:3, 3] = -R.T @ T[:3, 3]
    return out


@dataclass(frozen=True, eq=False)
class ChainPose:
    """Result of `forward_kinematics`: ``frames`` has shape (..., 7, 4, 4), see `FRAME_NAMES`."""

    frames: np.ndarray
    base_foot: Foot

    @property
    def base_sole(self) -> np.ndarray:
        return self.frames[..., BASE_SOLE, :, :]

    @property
    def tip_sole(self) -> np.ndarray:
        return self.frames[..., TIP_SOLE, :, :]

    def sole(self, foot: Foot | int) -> np.ndarray:
        """Sole frame (..., 4, 4) of the physical foot ``foot``."""
        return self.base_sole if as_foot(foot) is self.base_foot else self.tip_sole

    @property
    def points(self) -> np.ndarray:
        """(..., 5, 3) positions (m): base sole, J2, J3, J4, tip sole."""
        return self.frames[..., [BASE_SOLE, J2, J3, J4, TIP_SOLE], :3, 3]


def forward_kinematics(geometry: InchwormGeometry, q, base_pose=None,
                       base_foot: Foot | int = Foot.ONE) -> ChainPose:
    """Frames of the chain for configurations ``q`` (..., 5), base sole at ``base_pose`` (4x4, default identity)."""
    chain = Chain.of(geometry, base_foot)
    qc = chain.to_chain(as_configurations(q))
    local = chain_frames(chain, qc)
    if base_pose is not None:
        local = as_pose(base_pose, "base_pose") @ local
    return ChainPose(local, chain.base_foot)


def chain_frames(chain: Chain, qc: np.ndarray) -> np.ndarray:
    """Frames (..., 7, 4, 4) in the base sole frame for chain-ordered ``qc`` (see `Chain.to_chain`)."""
    q1, q5 = qc[..., 0], qc[..., 4]
    phi = np.cumsum(qc[..., 1:4], axis=-1)                       # phi_B, phi_C, phi_D
    shape = qc.shape[:-1]
    c1, s1 = np.cos(q1), np.sin(q1)
    zero, one = np.zeros(shape), np.ones(shape)
    u = np.stack([c1, s1, zero], axis=-1)                         # (..., 3)
    y = np.stack([-s1, c1, zero], axis=-1)
    n = np.stack([zero, zero, one], axis=-1)
    cp, sp = np.cos(phi)[..., None], np.sin(phi)[..., None]       # (..., 3, 1)
    xl = cp * u[..., None, :] - sp * n[..., None, :]              # (..., 3, 3): x of links B, C, D
    zl = sp * u[..., None, :] + cp * n[..., None, :]              # z of links B, C, D
    j2 = chain.offset * u + chain.a * n
    j3 = j2 + chain.b * zl[..., 0, :]
    j4 = j3 + chain.c * zl[..., 1, :]
    tip = j4 - chain.offset * xl[..., 2, :] + chain.d * zl[..., 2, :]
    x_t, y_t, z_t = xl[..., 2, :], -y, -zl[..., 2, :]             # tip ankle = link D frame turned by pi about x
    c5, s5 = np.cos(q5)[..., None], np.sin(q5)[..., None]
    xs, ys = c5 * x_t - s5 * y_t, s5 * x_t + c5 * y_t            # tip sole = tip ankle * Rz(-q5)

    frames = np.zeros(shape + (7, 4, 4))
    frames[..., 3, 3] = 1.0
    frames[..., BASE_SOLE, :3, :3] = np.eye(3)
    frames[..., BASE_ANKLE, :3, :3] = np.stack([u, y, n], axis=-1)
    ylink = np.broadcast_to(y[..., None, :], xl.shape)
    frames[..., J2:J4 + 1, :3, :3] = np.stack([xl, ylink, zl], axis=-1)
    frames[..., TIP_ANKLE, :3, :3] = np.stack([x_t, y_t, z_t], axis=-1)
    frames[..., TIP_SOLE, :3, :3] = np.stack([xs, ys, z_t], axis=-1)
    frames[..., J2, :3, 3] = j2
    frames[..., J3, :3, 3] = j3
    frames[..., J4, :3, 3] = j4
    frames[..., TIP_ANKLE, :3, 3] = tip
    frames[..., TIP_SOLE, :3, 3] = tip
    return frames


def wrap_angle(q):
    """Angles wrapped into [-pi, pi)."""
    return (np.asarray(q) + np.pi) % (2 * np.pi) - np.pi
