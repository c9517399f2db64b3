"""`BlockLedger`: where every physical block is, at every moment of a run.

A block has an identity from the moment the operator sets it down at a feed.
It is then in exactly one place: *loose* on a cell (at a feed or a hand-off
cell), in one robot's *gripper*, *placed* for good, back with the
*operator* (taken from a stopped robot's gripper, or off a feed, to be fed
again), or *collected* by the operator for good (a failed block a robot
took out of the structure and brought back to a feed). Every pick, hand-off,
placement and removal moves it, and each move is checked: a pick takes the block
from the cell where it lies, with an empty gripper; a placement or hand-off
is made by the robot that holds it, into a cell that holds nothing; a cell
holds at most one block. A move that breaks a rule raises `LedgerError`,
which ends the run with that message: a simulation never goes on after a
block was in two places.
"""

from __future__ import annotations

from collections.abc import Collection
from dataclasses import dataclass

from ..errors import SmacError
from ..lattice import Cell


class LedgerError(SmacError):
    """A block moved in a way the physical world does not allow (the run fails, exit 1)."""


@dataclass(frozen=True)
class Whereabouts:
    """Where a block is: ``state`` "loose" (on ``cell``), "gripper" (of ``robot``), "placed" (``cell``),
    "operator" (to be fed again) or "collected" (out of the run)."""

    state: str
    cell: Cell | None = None
    robot: int | None = None

    def __str__(self) -> str:
        if self.state == "gripper":
            return f"in robot {self.robot}'s gripper"
        if self.state == "operator":
            return "is with the operator, to be fed again"
        if self.state == "collected":
            return "was collected by the operator"
        return f"{'lies loose' if self.state == 'loose' else 'is placed'} at {list(self.cell)}"


class BlockLedger:
    """Every block's whereabouts; the methods are the only ways a block moves."""

    def __init__(self) -> None:
        self.where: dict[int, Whereabouts] = {}
        self.loose: dict[Cell, int] = {}
        self.placed: dict[Cell, int] = {}
        self.held: dict[int, int] = {}            # robot -> block

    def occupant(self, cell: Cell) -> int | None:
        """The block in ``cell`` (loose or placed), if any."""
        b = self.loose.get(cell)
        return self.placed.get(cell) if b is None else b

    def _require_empty(self, cell: Cell, what: str) -> None:
        b = self.occupant(cell)
        if b is not None:
            raise LedgerError(f"{what} into {list(cell)}, which holds block {b} ({self.where[b]})")

    def fed(self, block: int, cell: Cell) -> None:
        """The operator sets a new block (or one it took back) down, loose, in ``cell``."""
        if block in self.where and self.where[block].state != "operator":
            raise LedgerError(f"block {block} is fed again, but it {self.where[block]}")
        self._require_empty(cell, f"block {block} is fed")
        self.where[block] = Whereabouts("loose", cell)
        self.loose[cell] = block

    def pick(self, robot: int, block: int, cell: Cell) -> None:
        """``robot`` takes ``block`` from ``cell`` with its empty gripper."""
        if robot in self.held:
            raise LedgerError(f"robot {robot} picks block {block} while holding block {self.held[robot]}")
        if self.loose.get(cell) != block:
            now = self.where.get(block)
            raise LedgerError(f"robot {robot} picks block {block} at {list(cell)}, but it "
                              f"{'was never fed' if now is None else now}")
        del self.loose[cell]
        self.where[block] = Whereabouts("gripper", robot=robot)
        self.held[robot] = block

    def recover(self, robot: int, block: int) -> None:
        """The operator takes ``block`` out of the gripper of ``robot``, which has stopped."""
        if self.held.get(robot) != block:
            raise LedgerError(f"the operator takes block {block} from robot {robot}, but it {self.where.get(block)}")
        del self.held[robot]
        self.where[block] = Whereabouts("operator")

    def unfeed(self, block: int, cell: Cell) -> None:
        """The operator takes the loose ``block`` back off the feed cell ``cell``."""
        if self.loose.get(cell) != block:
            raise LedgerError(f"the operator takes block {block} back from {list(cell)}, but it {self.where.get(block)}")
        del self.loose[cell]
        self.where[block] = Whereabouts("operator")

    def remove(self, robot: int, block: int, cell: Cell) -> None:
        """``robot`` takes the placed ``block`` out of ``cell`` with its empty gripper (a failed block)."""
        if robot in self.held:
            raise LedgerError(f"robot {robot} removes block {block} while holding block {self.held[robot]}")
        if self.placed.get(cell) != block:
            raise LedgerError(f"robot {robot} removes block {block} from {list(cell)}, but it {self.where.get(block)}")
        del self.placed[cell]
        self.where[block] = Whereabouts("gripper", robot=robot)
        self.held[robot] = block

    def collect(self, robot: int, block: int) -> None:
        """The operator takes ``block`` from the gripper of ``robot`` at a feed, out of the run."""
        if self.held.get(robot) != block:
            raise LedgerError(f"the operator collects block {block} from robot {robot}, but it {self.where.get(block)}")
        del self.held[robot]
        self.where[block] = Whereabouts("collected")

    def release(self, robot: int, block: int, cell: Cell, *, placed: bool) -> None:
        """``robot`` sets its ``block`` into ``cell``: for good (``placed``) or loose (a hand-off)."""
        if self.held.get(robot) != block:
            now = self.where.get(block)
            raise LedgerError(f"robot {robot} sets block {block} into {list(cell)}, but it "
                              f"{'was never fed' if now is None else now}")
        self._require_empty(cell, f"robot {robot} sets block {block}")
        del self.held[robot]
        self.where[block] = Whereabouts("placed" if placed else "loose", cell)
        (self.placed if placed else self.loose)[cell] = block

    def problems(self, blueprint: Collection[Cell]) -> list[str]:
        """What is wrong at the end of a run: blocks loose or carried, blueprint cells not placed."""
        out = [f"block {b} left loose at {list(c)}" for c, b in sorted(self.loose.items())]
        out += [f"robot {r} still holds block {b}" for r, b in sorted(self.held.items())]
        out += [f"block {b} was never fed again" for b, w in sorted(self.where.items()) if w.state == "operator"]
        missing = sorted(set(blueprint) - set(self.placed))
        if missing:
            shown = ", ".join(str(list(c)) for c in missing[:5])
            out.append(f"{len(missing)} blueprint cells never placed: {shown}"
                       + (f" and {len(missing) - 5} more" if len(missing) > 5 else ""))
        extra = sorted(set(self.placed) - set(blueprint))
        if extra:
            out.append(f"{len(extra)} blocks placed outside the blueprint, first at {list(extra[0])}")
        return out
