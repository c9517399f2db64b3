"""How far an anchored inchworm can place a block: the size of a division.

Paper §IV-A ("Block placement"): after the first block of a division is
placed at its centre, the inchworm climbs onto it and "acts as a fixed-base
robot arm, pivoting around the block to place additional blocks". A division
is therefore the set of cells the robot reaches from that one anchor without
inching. This module derives that set from `InchwormGeometry`: it sizes the
divisions and ranks candidate stances. Whether a grip is really possible from
a stance (the held block, its attachment, collisions) is decided by the
kinematics when the plan is made (`builder`, `navigation.Worksite.grip`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

from ..design.geometry import InchwormGeometry
from ..errors import InvalidInputError

Vec = tuple[float, float, float]


@dataclass(frozen=True)
class PlacementReach:
    """Lateral reach of an anchored robot, in lattice cells (block side L = 1).

    ``radius``: largest centre-to-centre distance (cells) between the anchor
    face and a face the free foot can dock on, both facing +z.
    ``min_radius``: smallest such distance (the middle joint cannot fold further).
    A cell ``(x + dx, y + dy, z)`` of the anchor's layer is placeable from the
    anchor when ``min_radius <= hypot(dx, dy) <= radius`` (`reaches`).

    A division is a disk of `offsets` (every cell within ``radius``, the anchor
    ``(0, 0)`` first, then by distance): cells nearer than ``min_radius``, if
    any, are placed from another block of the same division. The paper's robot
    has none (min 0.78 cell), so its divisions are built from the centre alone.

    ``ankle``: distance (cells) from a docked face to its ankle pitch joint (J2 or J4), along
    the face normal (None: unknown, `may_dock` then rules nothing out); ``slack`` (cells) widens
    `may_dock`'s bounds for a foot offset and unequal A and D links. `may_dock` is the same
    reach for any two faces, whatever their normals.
    """

    radius: float
    min_radius: float = 0.0
    ankle: float | None = None
    slack: float = 0.0

    def __post_init__(self) -> None:
        if not (math.isfinite(self.radius) and self.radius >= 1.0):
            raise InvalidInputError(
                f"placement reach radius must be at least 1 cell (a neighbour), got {self.radius!r}")
        if not (math.isfinite(self.min_radius) and 0.0 <= self.min_radius < self.radius):
            raise InvalidInputError(
                f"minimum reach must be >= 0 and below the reach radius {self.radius:g}, got {self.min_radius!r}")

    @cached_property
    def offsets(self) -> tuple[tuple[int, int], ...]:
        """Lateral offsets ``(dx, dy)`` of a division's disk: the anchor ``(0, 0)`` first, then by distance."""
        r = int(math.floor(self.radius))
        hi = self.radius ** 2 + 1e-9
        out = [(dx, dy) for dx in range(-r, r + 1) for dy in range(-r, r + 1)
               if (dx, dy) != (0, 0) and dx * dx + dy * dy <= hi]
        out.sort(key=lambda o: (o[0] ** 2 + o[1] ** 2, math.atan2(o[1], o[0]) % (2 * math.pi)))
        return ((0, 0), *out)

    @property
    def capacity(self) -> int:
        """Cells of one division: the anchor block plus every cell within ``radius`` of it."""
        return len(self.offsets)

    @property
    def fixed_base(self) -> int:
        """Cells placed from the anchor without moving it: the anchor plus those `reaches` allows."""
        return 1 + sum(1 for dx, dy in self.offsets[1:] if self.reaches(dx * dx + dy * dy))

    def may_dock(self, anchor: tuple[Vec, Vec], foot: tuple[Vec, Vec]) -> bool:
        """False when the free foot surely cannot dock on ``foot`` from ``anchor``, each a face as
        (centre, unit normal) in cells: the two ankle joints sit `ankle` out along the normals,
        and links B and C join them only between the folded and straight lengths. A prefilter
        for stances off the column tops; IK and collision decide (`navigation.Worksite.grip`)."""
        if self.ankle is None:
            return True
        (ca, na), (cf, nf) = anchor, foot
        d2 = sum((a + self.ankle * u - f - self.ankle * v) ** 2 for a, u, f, v in zip(ca, na, cf, nf))
        lo = max(self.min_radius - self.slack, 0.0)
        return lo * lo - 1e-9 <= d2 <= (self.radius + self.slack) ** 2 + 1e-9

    def reaches(self, squared_distance: float) -> bool:
        """True when a +z face at this squared distance (cells^2) from the anchor face is reachable."""
        eps = 1e-9
        return self.min_radius ** 2 - eps <= squared_distance <= self.radius ** 2 + eps


def placement_reach(geometry: InchwormGeometry | None = None) -> PlacementReach:
    """The robot's fixed-base placement reach, derived from its link lengths and middle-joint limit.

    Derivation (paper §III-B side view): the anchored foot sits on
    the top face of the division's centre block; to set a block on layer z
    the free foot holds the block by its top face, which ends in the same
    plane (z + 1) with the same +z normal. Links A and D leave both feet
    along that normal, so the ankle pitch joints J2 and J4 sit at the same
    height a = d above the plane and are as far apart as the two face
    centres, r L. B and C join them when the middle joint J3 can bend to the
    triangle's angle: r^2 L^2 = B^2 + C^2 + 2 B C cos(q3) with |q3| <= q3max
    (the J3 limit), so r L <= B + C (straight) and
    r^2 L^2 >= B^2 + C^2 + 2 B C cos(q3max) (folded). The wrist J1 turns the
    leg plane about the normal, so every direction is available; J2 and J4
    stay within their limits (the knee rises above the ankles). A foot offset
    moves each ankle off its dock centre, which costs up to 2 |foot_offset|
    of reach. The links run about A above the layer, clear of its blocks.

    Paper robot (A = D = 1.375 L, B = C = 1.506 L, J3 within +-150 deg):
    3.012 cells out, 0.78 in: 29 cells per division, all from the centre.
    This matches the kinematics IK reachability map, carried block included
    (tests/planning/test_reach.py cross-checks it). This is the single
    function to replace with that map (``reachable_faces`` in
    ``smac_opt.kinematics``) if the planner should follow it exactly.
    """
    g = InchwormGeometry.paper() if geometry is None else geometry
    L = g.block_side
    radius = (g.b + g.c - 2.0 * abs(g.foot_offset)) / L
    q3max = min(abs(g.joint_limits[2][0]), abs(g.joint_limits[2][1]), math.pi)
    folded2 = g.b ** 2 + g.c ** 2 + 2.0 * g.b * g.c * math.cos(q3max)
    # each ankle lies within |foot_offset| of where the offset-free model puts it, and within
    # |A - D| / 2 of the mean link's: `may_dock`'s slack (radius already lost 2 |foot_offset|)
    slack = (4.0 * abs(g.foot_offset) + abs(g.a - g.d)) / L
    return PlacementReach(radius=radius, min_radius=math.sqrt(max(folded2, 0.0)) / L,
                          ankle=(g.a + g.d) / (2.0 * L), slack=slack)


def division_capacity(geometry: InchwormGeometry | None = None) -> int:
    """Largest division (cells) one robot builds from its centre block: 29 for the paper's robot.

    See `placement_reach` for the derivation from the links.
    """
    return placement_reach(geometry).capacity
