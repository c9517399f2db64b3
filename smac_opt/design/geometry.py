"""`InchwormGeometry`: the robot's dimensions, produced by design, consumed by
kinematics, planning and sim.

Side view (paper §III-B, "Link design and analysis"): the robot is a planar
4-link chain A-B-C-D between its two feet. Each foot docks at a face centre;
link A leaves the face along its outward normal up to the ankle pitch joint
(J2), B runs to the middle pitch joint (J3), C to the other ankle (J4), D
down to the other foot. J1 and J5 are wrists turning the leg plane about
each foot's normal. All lengths in metres, angles in radians.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

from ..errors import InvalidInputError
from ..units import INCH_IN_M

PAPER_BLOCK_SIDE_M = 3 * INCH_IN_M
"""Block side L = 3 in (paper §III-B)."""
PAPER_AD_OVER_L = 1.375
"""A = D = 1.375 L (paper §III-B)."""
PAPER_BC_OVER_L = 1.506
"""B = C = 1.506 L, the paper's vector-loop result (§III-B)."""
SMAC_CODE_BC_OVER_L = 2.143
"""B = C = 6.429 in = 2.143 L in the SMAC authors' robot code (README, Assumptions)."""

_DEFAULT_LIMITS = ((-math.pi, math.pi),) + ((-math.radians(150), math.radians(150)),) * 3 + ((-math.pi, math.pi),)


@dataclass(frozen=True)
class InchwormGeometry:
    """Dimensions of the symmetric 5-joint inchworm.

    ``foot_offset`` is the in-plane distance from the dock centre to the axis
    of link A (0: A stands on the face normal through the dock centre),
    positive toward the robot's middle (the other foot); used by the side-view
    vector loops (`design.vector_loop`), not by the torque model.
    ``foot_thickness`` is the foot plate, part of A, that sits on the face.
    ``link_radius`` is the collision radius of links (capsules).
    ``joint_limits`` are (low, high) for J1..J5; J1/J5 wrists, J2-J4 pitch.
    """

    block_side: float = PAPER_BLOCK_SIDE_M
    a: float = PAPER_AD_OVER_L * PAPER_BLOCK_SIDE_M
    b: float = PAPER_BC_OVER_L * PAPER_BLOCK_SIDE_M
    c: float = PAPER_BC_OVER_L * PAPER_BLOCK_SIDE_M
    d: float = PAPER_AD_OVER_L * PAPER_BLOCK_SIDE_M
    foot_offset: float = 0.0
    foot_thickness: float = 0.25 * INCH_IN_M
    foot_radius: float = 0.4 * PAPER_BLOCK_SIDE_M
    link_radius: float = 0.5 * INCH_IN_M
    joint_limits: tuple[tuple[float, float], ...] = field(default=_DEFAULT_LIMITS)

    def __post_init__(self) -> None:
        for name in ("block_side", "a", "b", "c", "d", "foot_radius", "link_radius"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise InvalidInputError(f"InchwormGeometry.{name} must be a positive length in m, got {v!r}")
        for name in ("foot_offset", "foot_thickness"):
            v = getattr(self, name)
            if not math.isfinite(v) or (name == "foot_thickness" and v < 0):
                raise InvalidInputError(f"InchwormGeometry.{name} must be a finite length in m, got {v!r}")
        if self.foot_thickness >= min(self.a, self.d):
            raise InvalidInputError("InchwormGeometry.foot_thickness must be shorter than links A and D")
        if len(self.joint_limits) != 5 or any(len(p) != 2 or not p[0] < p[1] for p in self.joint_limits):
            raise InvalidInputError("InchwormGeometry.joint_limits needs 5 (low, high) pairs with low < high")

    @classmethod
    def paper(cls, block_side: float = PAPER_BLOCK_SIDE_M) -> InchwormGeometry:
        """A = D = 1.375 L, B = C = 1.506 L (paper §III-B), other sizes scaled with L."""
        return cls.scaled(block_side, PAPER_AD_OVER_L, PAPER_BC_OVER_L)

    @classmethod
    def smac_code(cls, block_side: float = PAPER_BLOCK_SIDE_M) -> InchwormGeometry:
        """B = C = 2.143 L as in the SMAC authors' robot code (README, Assumptions)."""
        return cls.scaled(block_side, PAPER_AD_OVER_L, SMAC_CODE_BC_OVER_L)

    @classmethod
    def scaled(cls, block_side: float, ad_over_l: float, bc_over_l: float) -> InchwormGeometry:
        """Links as multiples of L; plate, foot and link radii scale with L from the 3 in defaults."""
        k = block_side / PAPER_BLOCK_SIDE_M
        base = cls()
        return cls(
            block_side=block_side,
            a=ad_over_l * block_side, b=bc_over_l * block_side,
            c=bc_over_l * block_side, d=ad_over_l * block_side,
            foot_thickness=base.foot_thickness * k, foot_radius=base.foot_radius * k,
            link_radius=base.link_radius * k,
        )

    def with_links(self, **lengths: float) -> InchwormGeometry:
        """A copy with some of a, b, c, d (m) replaced."""
        return replace(self, **lengths)

    @property
    def reach(self) -> float:
        """Longest straight distance between the two ankle joints, B + C (m)."""
        return self.b + self.c
