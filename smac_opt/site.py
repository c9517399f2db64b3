"""The construction site: floor extent, feeding locations, home blocks, robot starts.

Paper §V ("Setup"): robots start on a surface made of smart blocks; a home
block holds the planner; a virtual operator sets new blocks down "in a
corner of the layer", the feeding location. Here the site is explicit, and
it may have several feeds and home blocks (the paper's future work).

Model (assumptions where the paper is silent):

* The floor is a rectangle of smart blocks in layer z = -1 (``floor``,
  inclusive cell bounds). Robots walk on it and on the built structure.
* A feed is a floor column ``(x, y)`` beside the structure (outside its
  footprint): the operator puts each new block on the floor there, so a fed
  block never occupies a cell still to build. The default is one feed at the
  low corner of the floor, diagonal to the structure's corner.
* Home blocks are floor blocks ``(x, y, -1)``; by default one under each feed.
* Robot starts are floor faces ``Face((x, y, -1), +z)``, by default drawn
  without repeats from the free floor around the footprint with a seeded
  `numpy.random.Generator` (the paper places robots at random).
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np

from .errors import InvalidInputError
from .lattice import Cell, Direction, Face, Structure

Column = tuple[int, int]


@dataclass(frozen=True)
class FloorExtent:
    """The floor's columns ``x0..x1`` by ``y0..y1`` (inclusive), in lattice cells."""

    x0: int
    y0: int
    x1: int
    y1: int

    def __post_init__(self) -> None:
        if self.x1 < self.x0 or self.y1 < self.y0:
            raise InvalidInputError(f"floor extent {self} is empty")

    @property
    def shape(self) -> tuple[int, int]:
        return (self.x1 - self.x0 + 1, self.y1 - self.y0 + 1)

    def __contains__(self, column: object) -> bool:
        x, y = column  # type: ignore[misc]
        return self.x0 <= x <= self.x1 and self.y0 <= y <= self.y1

    def columns(self) -> Iterable[Column]:
        """All columns, x-major."""
        for x in range(self.x0, self.x1 + 1):
            for y in range(self.y0, self.y1 + 1):
                yield (x, y)

    @classmethod
    def around(cls, structure: Structure, margin: int = 1) -> FloorExtent:
        """The structure's footprint bounding box grown by ``margin`` cells on each side."""
        if margin < 0:
            raise InvalidInputError(f"floor margin must be >= 0 cells, got {margin}")
        (x0, y0, _), (x1, y1, _) = structure.bounding_box
        return cls(x0 - margin, y0 - margin, x1 + margin, y1 + margin)


def footprint(structure: Structure) -> frozenset[Column]:
    """Columns ``(x, y)`` holding at least one cell of the structure."""
    ox, oy, _ = structure.origin
    xs, ys = np.nonzero(structure.grid.any(axis=2))
    return frozenset((int(x) + ox, int(y) + oy) for x, y in zip(xs, ys))


FEED_LAYOUTS = ("corner", "sides")
"""Named feed layouts: ``corner`` the floor's low corner (the default), ``sides`` one feed at the
middle of each side of the floor (the paper's future work: several feeding locations)."""


def feed_layout(name: str, structure: Structure, margin: int = 1) -> tuple[Column, ...]:
    """The feeds of a named layout (`FEED_LAYOUTS`) on the floor `FloorExtent.around` gives."""
    floor = FloorExtent.around(structure, margin)
    if name == "corner":
        return ((floor.x0, floor.y0),)
    if name == "sides":
        mx, my = (floor.x0 + floor.x1) // 2, (floor.y0 + floor.y1) // 2
        return ((mx, floor.y0), (floor.x1, my), (mx, floor.y1), (floor.x0, my))
    raise InvalidInputError(f"unknown feed layout {name!r}; choose one of {', '.join(FEED_LAYOUTS)}")


def feed_columns(parts: Iterable[str | Column], structure: Structure, margin: int = 1) -> tuple[Column, ...]:
    """Feed columns from ``parts`` (layout names, `FEED_LAYOUTS`, and ``(x, y)`` columns): layouts
    resolved on the floor `FloorExtent.around` gives, in order, without repeats."""
    cols: list[Column] = []
    for part in parts:
        for col in (feed_layout(part, structure, margin) if isinstance(part, str) else (part,)):
            if col not in cols:
                cols.append(col)
    return tuple(cols)


def parse_column(text: str, what: str = "--feed") -> Column:
    """Read ``'X,Y'`` (integers, lattice cells) such as ``'-1,-1'``."""
    parts = [p.strip() for p in str(text).split(",")]
    if len(parts) != 2:
        raise InvalidInputError(f"{what} {text!r} must be X,Y (two integers), such as -1,-1")
    try:
        return (int(parts[0]), int(parts[1]))
    except ValueError:
        raise InvalidInputError(f"{what} {text!r}: X and Y must be integers") from None


@dataclass(frozen=True)
class Site:
    """Where construction happens; see the module docstring for the model."""

    floor: FloorExtent
    feeds: tuple[Column, ...]
    homes: tuple[Cell, ...]
    robot_starts: tuple[Face, ...]

    @property
    def robots(self) -> int:
        return len(self.robot_starts)

    @classmethod
    def default(cls, structure: Structure, robots: int = 4, *, feeds: Sequence[Column] | None = None,
                margin: int = 1, seed: int = 0) -> Site:
        """A site for ``structure``: floor = footprint box + ``margin``, feeds (default: the floor's
        low corner), a home block under each feed, ``robots`` seeded random starts on free floor."""
        if int(robots) != robots or robots < 1:
            raise InvalidInputError(f"robots must be a positive integer, got {robots!r}")
        floor = FloorExtent.around(structure, margin)
        feed_cols = (tuple((int(x), int(y)) for x, y in feeds) if feeds
                     else feed_layout("corner", structure, margin))
        _check_feeds(feed_cols, floor, footprint(structure))
        taken = footprint(structure) | set(feed_cols)
        free = [c for c in floor.columns() if c not in taken]
        if len(free) < robots:
            raise InvalidInputError(
                f"{robots} robots do not fit on the {len(free)} free floor columns around the structure; "
                "use a larger floor margin or fewer robots")
        rng = np.random.default_rng(seed)
        picks = rng.choice(len(free), size=int(robots), replace=False)
        starts = tuple(Face((free[i][0], free[i][1], -1), Direction.PZ) for i in sorted(picks.tolist()))
        site = cls(floor, feed_cols, tuple((x, y, -1) for x, y in feed_cols), starts)
        site.validate(structure)
        return site

    def validate(self, structure: Structure) -> None:
        """Raise `InvalidInputError` (one line) if this site cannot serve ``structure``."""
        foot = footprint(structure)
        outside = sorted(c for c in foot if c not in self.floor)
        if outside:
            raise InvalidInputError(f"floor extent {self.floor} does not cover the structure's column {outside[0]}")
        _check_feeds(self.feeds, self.floor, foot)
        for h in self.homes:
            if len(h) != 3 or h[2] != -1 or (h[0], h[1]) not in self.floor:
                raise InvalidInputError(f"home block {h} must be a floor block (x, y, -1) inside {self.floor}")
        if not self.robot_starts:
            raise InvalidInputError("the site needs at least one robot start")
        seen: set[Face] = set()
        for f in self.robot_starts:
            col = (f.cell[0], f.cell[1])
            if f.cell[2] != -1 or f.direction is not Direction.PZ or col not in self.floor:
                raise InvalidInputError(f"robot start {f} must be a floor face X,Y,-1,+z inside {self.floor}")
            if col in self.feeds:
                raise InvalidInputError(f"robot start {f} is on a feed column")
            if f in seen:
                raise InvalidInputError(f"two robots start on the same face {f}")
            seen.add(f)

    def to_dict(self) -> dict:
        return {"floor": [self.floor.x0, self.floor.y0, self.floor.x1, self.floor.y1],
                "feeds": [list(c) for c in self.feeds], "homes": [list(c) for c in self.homes],
                "robot_starts": [str(f) for f in self.robot_starts]}

    @classmethod
    def from_dict(cls, d: dict) -> Site:
        x0, y0, x1, y1 = (int(v) for v in d["floor"])
        return cls(FloorExtent(x0, y0, x1, y1), tuple((int(a), int(b)) for a, b in d["feeds"]),
                   tuple((int(a), int(b), int(c)) for a, b, c in d["homes"]),
                   tuple(Face.parse(t) for t in d["robot_starts"]))


def _check_feeds(feeds: Sequence[Column], floor: FloorExtent, foot: frozenset[Column]) -> None:
    if not feeds:
        raise InvalidInputError("the site needs at least one feed")
    if len(set(feeds)) != len(feeds):
        raise InvalidInputError(f"duplicate feed in {list(feeds)}")
    for c in feeds:
        if c not in floor:
            raise InvalidInputError(
                f"feed {c[0]},{c[1]} is off the floor (x {floor.x0}..{floor.x1}, y {floor.y0}..{floor.y1})")
        if c in foot:
            raise InvalidInputError(
                f"feed {c[0]},{c[1]} is inside the structure's footprint; put it on the floor beside the structure")
