"""The fundamental motions of the paper's navigation figure as side-view stances.

Paper §III-B ("Link design and analysis", Fig. "Navigation capabilities"):
planar step, convex corner, concave corner, vertical climb, step with a
block. The figure is missing from the text, so each motion is written here
as the double-support stance(s) at which both feet are docked; the vector
loop foot 1 -> A -> B -> C -> D -> foot 2 must close there. The swing
between stances is the motion planner's job.

Side view, lengths in units of the block side L, x to the right, y up.
Blocks are axis-aligned rectangles (x0, y0, x1, y1) made of whole cells.
"""

from __future__ import annotations

from dataclasses import dataclass

Vec = tuple[float, float]
Rect = tuple[float, float, float, float]


@dataclass(frozen=True)
class Dock:
    """A foot docked at a face centre ``point`` with outward unit ``normal``.

    ``toward`` is the unit direction in the face, toward the robot's middle,
    along which a positive foot offset moves link A's axis.
    """

    point: Vec
    normal: Vec
    toward: Vec


@dataclass(frozen=True)
class Stance:
    """Both feet docked: the structure (``blocks``), the two docks, and a
    point near which the middle joint sits (initial guess, picks the branch).

    ``corner`` is the block corner the paper measures its clearance vector
    from (convex corner only).
    """

    name: str
    motion: str
    blocks: tuple[Rect, ...]
    docks: tuple[Dock, Dock]
    elbow_hint: Vec
    corner: Vec | None = None

    def corners(self) -> tuple[Vec, ...]:
        """All rectangle corners: where a link can wrap closest to the structure."""
        return tuple((x, y) for (x0, y0, x1, y1) in self.blocks for x in (x0, x1) for y in (y0, y1))


UP, DOWN, LEFT, RIGHT = (0.0, 1.0), (0.0, -1.0), (-1.0, 0.0), (1.0, 0.0)

CONVEX_CORNER = Stance(
    "convex_corner", "convex corner",
    blocks=((-4.0, -4.0, 0.0, 0.0),),
    docks=(Dock((-0.5, 0.0), UP, RIGHT), Dock((0.0, -0.5), RIGHT, UP)),
    elbow_hint=(0.2, 0.2), corner=(0.0, 0.0),
)
"""Paper's sizing case: feet on the top and side faces of the same edge block,
middle joint wrapped around the corner at (0, 0)."""

STANCES: tuple[Stance, ...] = (
    Stance("planar_step_1", "planar step", ((-3.0, -1.0, 5.0, 0.0),),
           (Dock((0.5, 0.0), UP, RIGHT), Dock((1.5, 0.0), UP, LEFT)), (1.0, 2.5)),
    Stance("planar_step_2", "planar step", ((-3.0, -1.0, 5.0, 0.0),),
           (Dock((0.5, 0.0), UP, RIGHT), Dock((2.5, 0.0), UP, LEFT)), (1.5, 2.0)),
    CONVEX_CORNER,
    # Foot 1 one cell back from the wall: with the foot next to the wall the
    # A links of 1.375 L would cross (1.375 L > 1 L).
    Stance("concave_corner", "concave corner", ((-4.0, -1.0, 2.0, 0.0), (1.0, 0.0, 2.0, 4.0)),
           (Dock((-1.5, 0.0), UP, RIGHT), Dock((1.0, 0.5), LEFT, DOWN)), (-1.5, 2.0)),
    Stance("vertical_climb", "vertical climb", ((-1.0, 0.0, 0.0, 6.0), (-1.0, -1.0, 5.0, 0.0)),
           (Dock((0.0, 0.5), RIGHT, UP), Dock((0.0, 2.5), RIGHT, DOWN)), (2.0, 1.5)),
    # Carrying a block: the foot holds the block's top face; the block (cell
    # being filled) is part of the scene; the foot docks one level up.
    Stance("step_with_block_1", "step with a block", ((-3.0, -1.0, 5.0, 0.0), (1.0, 0.0, 2.0, 1.0)),
           (Dock((0.5, 0.0), UP, RIGHT), Dock((1.5, 1.0), UP, LEFT)), (0.5, 3.0)),
    Stance("step_with_block_2", "step with a block", ((-3.0, -1.0, 5.0, 0.0), (2.0, 0.0, 3.0, 1.0)),
           (Dock((0.5, 0.0), UP, RIGHT), Dock((2.5, 1.0), UP, LEFT)), (1.5, 2.5)),
)
"""Every fundamental motion, each as one or more double-support stances."""

MOTIONS: tuple[str, ...] = tuple(dict.fromkeys(s.motion for s in STANCES))


def stance(name: str) -> Stance:
    """The stance called ``name`` (see `STANCES`)."""
    from ..errors import UnknownNameError

    for s in STANCES:
        if s.name == name:
            return s
    raise UnknownNameError(f"unknown stance {name!r}; expected one of {', '.join(s.name for s in STANCES)}")
