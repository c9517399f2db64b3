"""`BuildState`: blocks, loose blocks and robot stances while a plan is made or replayed.

Blocks are *built* (blueprint cells, permanent) or *loose* (a fed block at
a feed, or a block left at a hand-off cell; picked up again). The floor
fills z < 0 over the site's floor extent. Robots stand on top faces.
"""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np

from ..errors import InvalidInputError
from ..lattice import LATERAL, Cell, Direction, Face
from ..site import Column, Site


_LATERAL_STEPS = tuple((d, d.vector[0], d.vector[1]) for d in LATERAL)


class BuildState:
    """Mutable construction state; every mutation checks the physical rules it relies on."""

    def __init__(self, site: Site, blueprint: Iterable[Cell] = ()):
        """``blueprint``: the cells that will be built, so `is_final` knows where nothing will be."""
        self.site = site
        self.floor = site.floor
        self.heights = np.zeros(site.floor.shape, dtype=np.int64)   # built blocks only
        self.final_heights = np.zeros(site.floor.shape, dtype=np.int64)
        cells = np.asarray(list(blueprint), dtype=np.int64).reshape(-1, 3)
        if len(cells):
            np.maximum.at(self.final_heights, (cells[:, 0] - self.floor.x0, cells[:, 1] - self.floor.y0),
                          cells[:, 2] + 1)
        self.built: set[Cell] = set()
        self.loose: dict[Cell, int] = {}
        self.stance: dict[int, Face] = {}
        self.standing: dict[Column, int] = {}          # column -> robot on its top face
        for r, f in enumerate(site.robot_starts):
            self.move(r, f)
        self.feeds = frozenset(site.feeds)

    # ---- queries --------------------------------------------------------------
    def height(self, column: Column) -> int:
        """z of the column's top face plane (highest built block + 1; 0 on the floor)."""
        return int(self.heights[column[0] - self.floor.x0, column[1] - self.floor.y0])

    def is_final(self, column: Column) -> bool:
        """True when nothing of the blueprint will ever be built above the column's top face."""
        i, j = column[0] - self.floor.x0, column[1] - self.floor.y0
        return bool(self.heights[i, j] >= self.final_heights[i, j])

    def solid(self, cell: Cell) -> bool:
        """A built block, or the floor under the floor extent."""
        return cell in self.built or (cell[2] < 0 and (cell[0], cell[1]) in self.floor)

    def occupied(self, cell: Cell) -> bool:
        return self.solid(cell) or cell in self.loose

    def top_face(self, column: Column) -> Face:
        """The column's top face (of its highest built block, or of the floor)."""
        return Face((column[0], column[1], self.height(column) - 1), Direction.PZ)

    def standing_on(self, column: Column) -> list[int]:
        """Robots standing on this column (on its top face; at most one)."""
        r = self.standing.get(column)
        return [] if r is None else [r]

    def attach_face(self, cell: Cell) -> Face | None:
        """The first of `attach_faces`, or None if the block cannot be set there now."""
        return next(iter(self.attach_faces(cell)), None)

    def attach_faces(self, cell: Cell, *, gripped: bool = True) -> list[Face]:
        """Faces of built blocks (or the floor) the block at ``cell`` can be set against now: the
        one below if it is solid; else each built neighbour in its layer whose opposite cell is
        free, for the foot holds the face opposite the one set against (paper §III-C; without
        ``gripped``, every built neighbour)."""
        below = (cell[0], cell[1], cell[2] - 1)
        if self.solid(below):
            return [Face(below, Direction.PZ)]
        x, y, z = cell
        return [Face((x + dx, y + dy, z), d.opposite) for d, dx, dy in _LATERAL_STEPS
                if (x + dx, y + dy, z) in self.built and not (gripped and self.occupied((x - dx, y - dy, z)))]

    # ---- mutations -----------------------------------------------------------
    def put(self, cell: Cell, attach: Face, *, loose: bool, block: int) -> None:
        """Set a block into ``cell`` against ``attach``; raises if unsupported or occupied."""
        if self.occupied(cell):
            raise InvalidInputError(f"cell {cell} is already occupied")
        if not self.solid(attach.cell) or attach.facing_cell != cell:
            raise InvalidInputError(f"block at {cell} is not attached: {attach} is not a solid face toward it")
        if self.standing_on((cell[0], cell[1])):
            raise InvalidInputError(f"robot {self.standing_on((cell[0], cell[1]))[0]} stands under {cell}")
        if loose:
            self.loose[cell] = block
        else:
            self.built.add(cell)
            x, y = cell[0] - self.floor.x0, cell[1] - self.floor.y0
            self.heights[x, y] = max(self.heights[x, y], cell[2] + 1)

    def remove(self, cell: Cell) -> None:
        """Take the built block at ``cell`` out (a scaffold block); the column's height follows."""
        if cell not in self.built:
            raise InvalidInputError(f"no built block at {cell}")
        if self.standing_on((cell[0], cell[1])) and self.height((cell[0], cell[1])) == cell[2] + 1:
            raise InvalidInputError(f"robot {self.standing_on((cell[0], cell[1]))[0]} stands on {cell}")
        self.built.remove(cell)
        x, y = cell[0] - self.floor.x0, cell[1] - self.floor.y0
        self.heights[x, y] = max((c[2] + 1 for c in self.built if c[:2] == cell[:2]), default=0)

    def drop_feed(self, column: Column, block: int) -> Cell:
        """The operator sets a block down at a feed column; returns its cell."""
        if column not in self.feeds:
            raise InvalidInputError(f"{column} is not a feed")
        cell = (column[0], column[1], self.height(column))
        self.put(cell, Face((cell[0], cell[1], cell[2] - 1), Direction.PZ), loose=True, block=block)
        return cell

    def take(self, cell: Cell) -> int:
        """Pick up the loose block at ``cell``; returns its serial."""
        if cell not in self.loose:
            raise InvalidInputError(f"no loose block at {cell}")
        return self.loose.pop(cell)

    def move(self, robot: int, face: Face) -> None:
        """Re-anchor ``robot`` on ``face``, a column's top face; raises if it is covered, not solid,
        not a top face or taken by another robot."""
        col = (face.cell[0], face.cell[1])
        if face.direction is not Direction.PZ or not self.solid(face.cell) or self.occupied(face.facing_cell):
            raise InvalidInputError(f"robot {robot} cannot stand on {face}")
        other = self.standing.get(col)
        if other is not None and other != robot:
            raise InvalidInputError(f"robots {other} and {robot} on the same face {face}")
        old = self.stance.get(robot)
        if old is not None:
            self.standing.pop((old.cell[0], old.cell[1]), None)
        self.stance[robot] = face
        self.standing[col] = robot
