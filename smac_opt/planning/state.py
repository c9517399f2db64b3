"""`BuildState`: blocks, loose blocks and robot stances while a plan is made or replayed.

Blocks are *built* (blueprint cells, permanent) or *loose* (a fed block at
a feed, or a block left at a hand-off cell; picked up again). The floor
fills z < 0 over the site's floor extent. A robot stands on any face of a
built block (or of the floor) with the cells in front free for its foot and
link A (`clearance`): a column's top, the top of a block under an overhang, a
side or an underside (paper §V-A: "it can climb vertically and upside-down").
No block is set into those cells and no other robot's foot goes there.
"""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np

from ..errors import InvalidInputError
from ..lattice import LATERAL, Cell, Direction, Face, offset
from ..site import Column, Site


_LATERAL_STEPS = tuple((d, d.vector[0], d.vector[1]) for d in LATERAL)


class BuildState:
    """Mutable construction state; every mutation checks the physical rules it relies on."""

    def __init__(self, site: Site, blueprint: Iterable[Cell] = (), *, clearance: int = 2):
        """``blueprint``: the cells that will be built, so `is_final` knows where nothing will be.
        ``clearance``: cells a docked foot and its link A fill in front of the face it docks on,
        ceil(A / L) (2 for the paper's A = 1.375 L): they must be free for a robot to stand there,
        and for a block to be held by that face."""
        self.site = site
        self.clearance = clearance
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
        self.standing: dict[Cell, int] = {}            # cell a robot's anchored foot is in -> robot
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

    def clear_in_front(self, cell: Cell, direction: Direction) -> bool:
        """The `clearance` cells in front of ``cell``'s face toward ``direction`` are free."""
        return not any(self.occupied(offset(cell, direction, k)) for k in range(1, self.clearance + 1))

    def top_face(self, column: Column) -> Face:
        """The column's top face (of its highest built block, or of the floor)."""
        return Face((column[0], column[1], self.height(column) - 1), Direction.PZ)

    def robot_in(self, cell: Cell) -> int | None:
        """The robot whose anchored foot is in ``cell`` (it stands on a face looking into it)."""
        return self.standing.get(cell)

    def in_the_way(self, cell: Cell) -> list[int]:
        """Robots a block set into ``cell`` would hit: an anchored foot and its link A fill the
        `clearance` cells in front of the face the robot stands on."""
        return [r for r, f in self.stance.items()
                if any(cell == offset(f.cell, f.direction, k) for k in range(1, self.clearance + 1))]

    def robots_on(self, cell: Cell) -> list[int]:
        """Robots standing on a face of the block at ``cell``."""
        return [r for r, f in self.stance.items() if f.cell == cell]

    def attach_face(self, cell: Cell) -> Face | None:
        """The first of `attach_faces`, or None if the block cannot be set there now."""
        return next(iter(self.attach_faces(cell)), None)

    def attach_faces(self, cell: Cell, *, gripped: bool = True, sideways: bool = False) -> list[Face]:
        """Faces of built blocks (or the floor) the block at ``cell`` can be set against now: the
        one below if it is solid; else each built neighbour in its layer with the `clearance`
        cells opposite free, for the foot holds the face opposite the one set against (paper
        §III-C; without ``gripped``, every built neighbour). ``sideways``: after the one below,
        the neighbours too. A block resting on another may be slid in against a neighbour, its
        bottom over the top below: both are female faces, flat, with no pin between them."""
        below = (cell[0], cell[1], cell[2] - 1)
        on_top = [Face(below, Direction.PZ)] if self.solid(below) else []
        if on_top and not sideways:
            return on_top
        x, y, z = cell
        return on_top + [Face((x + dx, y + dy, z), d.opposite) for d, dx, dy in _LATERAL_STEPS
                         if (x + dx, y + dy, z) in self.built
                         and (not gripped or self.clear_in_front(cell, d.opposite))]

    # ---- mutations -----------------------------------------------------------
    def put(self, cell: Cell, attach: Face, *, loose: bool, block: int) -> None:
        """Set a block into ``cell`` against ``attach``; raises if unsupported or occupied."""
        if self.occupied(cell):
            raise InvalidInputError(f"cell {cell} is already occupied")
        if not self.solid(attach.cell) or attach.facing_cell != cell:
            raise InvalidInputError(f"block at {cell} is not attached: {attach} is not a solid face toward it")
        if robots := self.in_the_way(cell):
            raise InvalidInputError(f"robot {robots[0]} stands on {self.stance[robots[0]]}, in the way of a block "
                                    f"at {cell}")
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
        if robots := self.robots_on(cell):
            raise InvalidInputError(f"robot {robots[0]} stands on {cell}")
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
        """Re-anchor ``robot`` on ``face``; raises if the face is not solid, its cell in front is
        taken or below the floor, or another robot stands there."""
        foot = face.facing_cell
        if not self.solid(face.cell) or not self.clear_in_front(face.cell, face.direction) or foot[2] < 0:
            raise InvalidInputError(f"robot {robot} cannot stand on {face}")
        other = self.standing.get(foot)
        if other is not None and other != robot:
            raise InvalidInputError(f"robots {other} and {robot} both with a foot in {foot} ({face})")
        old = self.stance.get(robot)
        if old is not None:
            self.standing.pop(old.facing_cell, None)
        self.stance[robot] = face
        self.standing[foot] = robot
