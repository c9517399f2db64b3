"""Closed-form inverse kinematics from an anchored foot to a target sole pose.

J1 turns the leg plane about the base normal, so a target is reachable only
if its sole centre and normal lie in a leg plane through the base normal.
Then J2..J4 are a planar 3R chain with the end orientation fixed: the target
normal fixes link D's direction and so the ankle J4; B and C close the
triangle J2-J3-J4 with two elbow branches; J5 matches the target's dowel
yaw. Each target gives up to 4 branches: 2 leg-plane headings (q1 and
q1 + pi, the second bending the other way) x 2 elbows. When the target
centre and normal both lie on the base normal's line, J1 is free; the
solver then returns the 4 headings along the base sole's axes, q1 in
{0, pi, +-pi/2} (8 branches), and flags ``j1_free``.

Unreachable targets are not errors: the result carries an `Unreachable`
reason, the first stage no branch passes (leg plane, reach, joint limits).
Wrist angles are wrapped to [-pi, pi) and then shifted by 2 pi once if that
brings them inside the limits.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass

import numpy as np

from ..design.geometry import InchwormGeometry
from ..errors import InvalidInputError
from .docking import Carry, Dock, Foot, sole_frame
from .model import Chain, as_pose, rigid_inverse, wrap_angle

POSITION_TOL = 1e-9
"""m: a target centre this close to the leg plane (or to the reach limits) counts as on it."""
DIRECTION_TOL = 1e-9
"""A target normal whose component across the leg plane is below this counts as in it."""
ANGLE_TOL = 1e-9
"""rad: slack on the joint limits (solutions are then clipped into the limits)."""

N_BRANCHES = 8
"""Branch slots per target: 4 leg-plane headings x 2 elbows (headings 2, 3 only when J1 is free)."""


class Unreachable(enum.Enum):
    """Why no branch reaches a target."""

    OUTSIDE_LEG_PLANE = "outside_leg_plane"
    """The target centre or normal is not in any plane containing the base normal."""
    OUT_OF_REACH = "out_of_reach"
    """The J2-J4 distance is longer than B + C or shorter than |B - C|."""
    JOINT_LIMITS = "joint_limits"
    """Geometric solutions exist but every one breaks a joint limit."""


_REASONS = (None, Unreachable.OUTSIDE_LEG_PLANE, Unreachable.OUT_OF_REACH, Unreachable.JOINT_LIMITS)


@dataclass(frozen=True)
class IKSolution:
    """One branch: ``q`` (rad, J1..J5) and its labels.

    ``elbow``: sign of q3 (0 when B and C are collinear). ``heading``: 0 when
    the leg plane points from the base toward the target, 1 when J1 is turned
    by pi and the arch bends the other way (with no foot offset the same
    shape in space), 2 and 3 the extra lattice-aligned headings when J1 is free.
    """

    q: tuple[float, float, float, float, float]
    elbow: int
    heading: int

    @property
    def array(self) -> np.ndarray:
        return np.asarray(self.q)


@dataclass(frozen=True)
class IKResult:
    """All branches reaching a target, or none and the ``reason``."""

    solutions: tuple[IKSolution, ...]
    reason: Unreachable | None
    j1_free: bool = False

    @property
    def reachable(self) -> bool:
        return bool(self.solutions)

    @property
    def configurations(self) -> np.ndarray:
        """(k, 5) array of the branches' configurations (k = 0 when unreachable)."""
        return np.array([s.q for s in self.solutions]).reshape(-1, 5)

    def nearest(self, q) -> IKSolution:
        """The branch closest to ``q`` in wrapped joint distance (for continuity along a path)."""
        if not self.solutions:
            raise InvalidInputError(f"no IK branch to choose from ({self.reason.value if self.reason else ''})")
        d = np.abs(wrap_angle(self.configurations - np.asarray(q, dtype=float))).sum(axis=1)
        return self.solutions[int(np.argmin(d))]


@dataclass(frozen=True, eq=False)
class IKBatch:
    """Vectorized IK output for N targets: ``q`` (N, 8, 5) J1..J5, ``valid`` (N, 8), ``reason`` codes (N,)."""

    q: np.ndarray
    valid: np.ndarray
    reason_code: np.ndarray
    j1_free: np.ndarray
    elbow: np.ndarray

    @property
    def reachable(self) -> np.ndarray:
        return self.valid.any(axis=1)

    def reason(self, i: int) -> Unreachable | None:
        return _REASONS[int(self.reason_code[i])]

    def result(self, i: int) -> IKResult:
        """The `IKResult` of target ``i``, with duplicate branches (same q within 1e-9 rad) merged."""
        sols: list[IKSolution] = []
        for k in np.flatnonzero(self.valid[i]):
            q = self.q[i, k]
            if any(np.abs(wrap_angle(q - s.array)).max() < 1e-9 for s in sols):
                continue
            sols.append(IKSolution(tuple(float(v) for v in q), int(self.elbow[i, k]), int(k // 2)))
        return IKResult(tuple(sols), self.reason(i), bool(self.j1_free[i]))


def solve_ik(geometry: InchwormGeometry, base: Dock, target: Dock, *, base_foot: Foot | int = Foot.ONE,
             carrying: Carry | bool | None = Carry.NONE, standoff: float = 0.0) -> IKResult:
    """Every branch putting the free foot on ``target`` while the ``base_foot`` is docked on ``base``.

    With ``carrying`` TIP the free foot holds a block whose male face docks on
    ``target``; with BASE the anchored foot's block is the one docked on ``base``.
    ``standoff`` (m) keeps the free foot (or its block) that far above the
    target face along its normal: the "disengaged" and "above the goal"
    checkpoints of a Face* step (paper §IV-B).
    """
    carry = Carry.parse(carrying)
    L = geometry.block_side
    if not isinstance(base, Dock) or not isinstance(target, Dock):
        raise InvalidInputError("solve_ik takes Docks; use solve_ik_frames for arbitrary sole frames")
    return _solve(Chain.of(geometry, base_foot), sole_frame(base, L, carry is Carry.BASE),
                  sole_frame(target, L, carry is Carry.TIP, standoff)[None]).result(0)


def solve_ik_docks(geometry: InchwormGeometry, base: Dock, targets, *, base_foot: Foot | int = Foot.ONE,
                   carrying: Carry | bool | None = Carry.NONE, standoff: float = 0.0) -> tuple[IKResult, ...]:
    """`solve_ik` for many target docks at once (one vectorized solve: a few us per target
    instead of ~0.2 ms per call), results in the order of ``targets``."""
    carry = Carry.parse(carrying)
    L = geometry.block_side
    docks = list(targets)
    if not isinstance(base, Dock) or not all(isinstance(d, Dock) for d in docks):
        raise InvalidInputError("solve_ik_docks takes a base Dock and a sequence of target Docks")
    if not docks:
        return ()
    soles = np.array([sole_frame(d, L, carry is Carry.TIP, standoff) for d in docks])
    batch = _solve(Chain.of(geometry, base_foot), sole_frame(base, L, carry is Carry.BASE), soles)
    return tuple(batch.result(i) for i in range(len(docks)))


def solve_ik_frames(geometry: InchwormGeometry, base_sole, target_sole, *,
                    base_foot: Foot | int = Foot.ONE) -> IKResult:
    """IK between two sole frames (4x4, m): the base sole and the wanted tip sole."""
    base = as_pose(base_sole, "base_sole")
    target = as_pose(target_sole, "target_sole")
    return _solve(Chain.of(geometry, base_foot), base, target[None]).result(0)


def solve_ik_many(geometry: InchwormGeometry, base_sole, target_soles, *,
                  base_foot: Foot | int = Foot.ONE) -> IKBatch:
    """Vectorized IK for many target sole frames (N, 4, 4) from one base sole frame."""
    base = as_pose(base_sole, "base_sole")
    targets = np.asarray(target_soles, dtype=float)
    if targets.ndim != 3 or targets.shape[1:] != (4, 4) or not np.all(np.isfinite(targets)):
        raise InvalidInputError(f"target_soles must be a finite (N, 4, 4) array, got shape {targets.shape}")
    return _solve(Chain.of(geometry, base_foot), base, targets)


def _solve(chain: Chain, base: np.ndarray, targets: np.ndarray) -> IKBatch:
    qc, valid, reason, free, elbow = _solve_chain(chain, rigid_inverse(base) @ targets)
    return IKBatch(chain.to_physical(qc), valid, reason, free, elbow)


def _solve_chain(ch: Chain, rel: np.ndarray):
    """Core solver in the base sole frame; q in base-to-tip order."""
    n_tgt = rel.shape[0]
    p, x_t, y_t, nrm = rel[:, :3, 3], rel[:, :3, 0], rel[:, :3, 1], rel[:, :3, 2]

    # Leg-plane headings: toward the target centre, else along its normal, else free.
    p_xy, n_xy = np.hypot(p[:, 0], p[:, 1]), np.hypot(nrm[:, 0], nrm[:, 1])
    by_p, by_n = p_xy > POSITION_TOL, n_xy > DIRECTION_TOL
    theta0 = np.where(by_p, np.arctan2(p[:, 1], p[:, 0]), np.where(by_n, np.arctan2(nrm[:, 1], nrm[:, 0]), 0.0))
    j1_free = ~by_p & ~by_n
    theta = theta0[:, None] + np.array([0.0, np.pi, np.pi / 2, -np.pi / 2])        # (N, 4)
    c1, s1 = np.cos(theta), np.sin(theta)
    across_p = -s1 * p[:, None, 0] + c1 * p[:, None, 1]
    across_n = -s1 * nrm[:, None, 0] + c1 * nrm[:, None, 1]
    in_plane = (np.abs(across_p) <= POSITION_TOL) & (np.abs(across_n) <= DIRECTION_TOL)
    in_plane &= np.array([True, True, False, False]) | j1_free[:, None]

    # Planar problem in the leg plane, coordinates (along u, along the base normal).
    X = c1 * p[:, None, 0] + s1 * p[:, None, 1]
    Z = np.broadcast_to(p[:, None, 2], X.shape)
    Nu = c1 * nrm[:, None, 0] + s1 * nrm[:, None, 1]
    Nz = np.broadcast_to(nrm[:, None, 2], X.shape)
    phi_d = np.arctan2(-Nu, -Nz)
    cd, sd = np.cos(phi_d), np.sin(phi_d)
    du = X + ch.offset * cd - ch.d * sd - ch.offset          # J4 - J2
    dz = Z - ch.offset * sd - ch.d * cd - ch.a
    r = np.hypot(du, dz)
    in_reach = (r <= ch.b + ch.c + POSITION_TOL) & (r >= abs(ch.b - ch.c) - POSITION_TOL)
    cos_g = np.clip((ch.b ** 2 + r ** 2 - ch.c ** 2) / (2 * ch.b * np.maximum(r, 1e-300)), -1.0, 1.0)
    gamma = np.arccos(cos_g)
    psi = np.arctan2(du, dz)
    sign = np.array([1.0, -1.0])
    phi_b = psi[..., None] - sign * gamma[..., None]                                # (N, 4, 2)
    cu = du[..., None] - ch.b * np.sin(phi_b)
    cz = dz[..., None] - ch.b * np.cos(phi_b)
    phi_c = np.arctan2(cu, cz)

    # J5 from the target x axis: x of the tip ankle = cos(phi_D) u - sin(phi_D) n_base.
    xa = (cd[..., None] * np.stack([c1, s1, np.zeros_like(c1)], -1)
          - sd[..., None] * np.array([0.0, 0.0, 1.0]))                                # (N, 4, 3)
    q5 = np.arctan2(np.einsum("nhk,nk->nh", xa, y_t), np.einsum("nhk,nk->nh", xa, x_t))

    q = np.empty((n_tgt, 4, 2, 5))
    q[..., 0] = theta[..., None]
    q[..., 1] = phi_b
    q[..., 2] = phi_c - phi_b
    q[..., 3] = phi_d[..., None] - phi_c
    q[..., 4] = q5[..., None]
    q = q.reshape(n_tgt, N_BRANCHES, 5)
    q, in_limits = _into_limits(q, ch.limits)
    geo_ok = np.repeat(in_plane, 2, axis=1)
    reach_ok = geo_ok & np.repeat(in_reach, 2, axis=1)
    valid = reach_ok & in_limits
    reason = np.where(valid.any(1), 0, np.where(reach_ok.any(1), 3, np.where(geo_ok.any(1), 2, 1))).astype(np.int8)
    elbow = np.where(np.abs(q[..., 2]) < 1e-12, 0, np.sign(q[..., 2])).astype(np.int8)
    return q, valid, reason, j1_free, elbow


def _into_limits(q: np.ndarray, limits) -> tuple[np.ndarray, np.ndarray]:
    """Wrap each angle to [-pi, pi), shift by 2 pi once toward the limits, test and clip them."""
    lo = np.array([p[0] for p in limits])
    hi = np.array([p[1] for p in limits])
    q = wrap_angle(q)
    q = np.where(q < lo - ANGLE_TOL, q + 2 * np.pi, q)
    q = np.where(q > hi + ANGLE_TOL, q - 2 * np.pi, q)
    ok = np.all((q >= lo - ANGLE_TOL) & (q <= hi + ANGLE_TOL), axis=-1)
    return np.clip(q, lo, hi), ok
