"""Docking poses on lattice faces: `Dock` (a face plus a dowel yaw), foot frames, `Foot`, `Carry`.

A foot docks at a face centre with its sole on the face (paper
§III-A, "Inchworm-block docking interface": four dowel pins, so the foot can
sit in four orientations, multiples of 90 deg about the face normal).

Frame of a docked foot (the *sole frame*), in metres:

* origin at the face centre, on the face;
* z along the face's outward normal, i.e. from the sole into the robot;
* x along the face's reference axis (`reference_axis`) turned by
  ``yaw * 90 deg`` about z (right hand); y = z x x.

The reference axis is the next lattice axis after the normal's axis, positive:
faces +-x use +y, faces +-y use +z, faces +-z use +x. So a +z face with yaw 0
has the world axes as its frame.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from ..errors import InvalidInputError
from ..lattice import Direction, Face

QUARTER_TURN = np.pi / 2


class Foot(enum.IntEnum):
    """The two feet. ``ONE`` carries joint J1, ``TWO`` carries J5 (the configuration order)."""

    ONE = 1
    TWO = 2

    @property
    def other(self) -> Foot:
        return Foot.TWO if self is Foot.ONE else Foot.ONE


class Carry(enum.Enum):
    """Where a carried block is, relative to a step.

    ``TIP``: the moving (free) foot holds the block; its male face docks on
    the target face (placing it, or walking on it). ``BASE``: the anchored
    foot holds the block, and the block is docked on the anchored face. The
    foot holds a block by its top female face (the one with the Allen-key
    input, paper §III-C), so the block's male face points away from the sole.
    """

    NONE = "none"
    TIP = "tip"
    BASE = "base"

    @classmethod
    def parse(cls, value: Carry | bool | str | None) -> Carry:
        """``True`` means `TIP` (the block the robot is about to place), ``False``/``None`` `NONE`."""
        if isinstance(value, Carry):
            return value
        if value is None or value is False:
            return cls.NONE
        if value is True:
            return cls.TIP
        try:
            return cls(str(value).lower())
        except ValueError:
            raise InvalidInputError(f"carrying must be one of none, tip, base (or a bool), got {value!r}") from None


def reference_axis(direction: Direction) -> Direction:
    """The in-face x axis of yaw 0 for a face with outward normal ``direction``."""
    return Direction(2 * ((direction.axis + 1) % 3))


def direction_of(vector) -> Direction:
    """The `Direction` of an integer unit vector (or a float one within 1e-9)."""
    v = np.asarray(vector, dtype=float)
    k = int(np.argmax(np.abs(v)))
    if v.shape != (3,) or abs(abs(v[k]) - 1) > 1e-9 or np.abs(np.delete(v, k)).max() > 1e-9:
        raise InvalidInputError(f"{vector!r} is not a lattice axis")
    return Direction(2 * k + (0 if v[k] > 0 else 1))


@lru_cache(maxsize=None)
def turn(vector: Direction, normal: Direction, quarter_turns: int) -> Direction:
    """``vector`` (perpendicular to ``normal``) turned by ``quarter_turns * 90 deg`` about ``normal``."""
    if vector.axis == normal.axis:
        raise InvalidInputError(f"{vector.label} is not perpendicular to {normal.label}")
    v, n = vector.vector, normal.vector
    for _ in range(quarter_turns % 4):
        v = (n[1] * v[2] - n[2] * v[1], n[2] * v[0] - n[0] * v[2], n[0] * v[1] - n[1] * v[0])
    return direction_of(v)


@lru_cache(maxsize=None)
def _rotation(normal: Direction, yaw: int) -> tuple[tuple[int, int, int], ...]:
    x, z = turn(reference_axis(normal), normal, yaw).vector, normal.vector
    y = (z[1] * x[2] - z[2] * x[1], z[2] * x[0] - z[0] * x[2], z[0] * x[1] - z[1] * x[0])
    return tuple(zip(x, y, z))


@dataclass(frozen=True, order=True)
class Dock:
    """A foot (or a carried block's male face) docked on ``face`` with dowel yaw ``yaw`` (quarter turns, 0..3)."""

    face: Face
    yaw: int = 0

    def __post_init__(self) -> None:
        if not isinstance(self.face, Face):
            raise InvalidInputError(f"Dock.face must be a Face, got {self.face!r}")
        if isinstance(self.yaw, bool) or not isinstance(self.yaw, (int, np.integer)) or not 0 <= self.yaw < 4:
            raise InvalidInputError(f"Dock.yaw must be an integer 0..3 (quarter turns), got {self.yaw!r}")
        object.__setattr__(self, "yaw", int(self.yaw))

    @classmethod
    def with_x_axis(cls, face: Face, x_axis: Direction) -> Dock:
        """The dock on ``face`` whose sole x axis is ``x_axis`` (must lie in the face)."""
        if x_axis.axis == face.direction.axis:
            raise InvalidInputError(f"x axis {x_axis.label} is not in the plane of face {face}")
        ref = reference_axis(face.direction)
        for k in range(4):
            if turn(ref, face.direction, k) is x_axis:
                return cls(face, k)
        raise AssertionError("unreachable")  # pragma: no cover

    @property
    def x_axis(self) -> Direction:
        """The sole's x axis as a lattice direction."""
        return turn(reference_axis(self.face.direction), self.face.direction, self.yaw)

    def rotation(self) -> np.ndarray:
        """3x3 integer rotation whose columns are the sole's x, y, z axes in world coordinates."""
        return np.array(_rotation(self.face.direction, self.yaw), dtype=np.int64)

    def frame(self, block_side: float) -> np.ndarray:
        """4x4 pose of the sole frame in the world (m)."""
        T = np.eye(4)
        T[:3, :3] = self.rotation()
        T[:3, 3] = self.face.centre(block_side)
        return T

    def __str__(self) -> str:
        return f"{self.face}@{90 * self.yaw}deg"


def translation(z: float) -> np.ndarray:
    """4x4 translation by ``z`` (m) along the local z axis."""
    T = np.eye(4)
    T[2, 3] = z
    return T


def sole_frames(faces: list[Face], yaw: int, block_side: float, carrying_block: bool = False) -> np.ndarray:
    """`sole_frame` of a dock with ``yaw`` on each of ``faces``, at once: (N, 4, 4)."""
    T = np.zeros((len(faces), 4, 4))
    if not faces:
        return T
    T[:, :3, :3] = [_rotation(f.direction, yaw) for f in faces]
    cells = np.array([f.cell for f in faces], dtype=float) + 0.5
    T[:, :3, 3] = (cells + 0.5 * np.array([f.direction.vector for f in faces], dtype=float)) * block_side
    if carrying_block:
        T[:, :3, 3] += block_side * T[:, :3, 2]
    T[:, 3, 3] = 1.0
    return T


def sole_frame(dock: Dock, block_side: float, carrying_block: bool = False, standoff: float = 0.0) -> np.ndarray:
    """The foot's sole frame for ``dock``: one block further out with a carried block, and
    ``standoff`` (m) further along the normal (a foot hovering above its face, paper §IV-B)."""
    out = block_side * bool(carrying_block) + standoff
    if not np.isfinite(out):
        raise InvalidInputError(f"standoff must be a finite length in m, got {standoff!r}")
    T = dock.frame(block_side)
    return T @ translation(out) if out else T
