"""Faults injected into a simulation, seeded through the run's Generator.

Spec text for the CLI, comma-separated, any subset::

    step=0.2          a step while carrying fails with this probability (paper: 8/10 succeed)
    loss=0.05         each block-to-block message is lost with this probability (resent until confirmed)
    robot=1@600       robot 1 stops at t = 600 s (repeatable)
    block=3:4:0@900   the block at cell (3, 4, 0) goes offline at t = 900 s (repeatable)

Parsing refuses probabilities outside [0, 1), times that are not finite and
>= 0, negative robot ids and cells below the floor (z < -1); `Faults.check`
refuses robots and blocks the run does not have.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from ..errors import InvalidInputError
from ..lattice import MAX_COORDINATE, Cell

MAX_SPEC_CHARS = 10_000
"""Longest fault spec read."""

PAPER_CARRY_STEP_FAILURE = 0.2
"""Steps carrying a block succeeded 8 times in 10 (paper §V-B, "Inching precision test")."""


@dataclass(frozen=True)
class Faults:
    """What goes wrong in a run; the default is nothing."""

    step_failure: float = 0.0
    message_loss: float = 0.0
    robot_stops: tuple[tuple[int, float], ...] = ()
    block_offline: tuple[tuple[Cell, float], ...] = ()

    def __post_init__(self) -> None:
        for name, p in (("step", self.step_failure), ("loss", self.message_loss)):
            if not 0 <= p < 1:  # also refuses nan; 1 would repeat a step or a message forever
                raise InvalidInputError(f"fault {name}={p!r}: a probability must be in [0, 1) (at 1 every "
                                        f"{'step' if name == 'step' else 'message'} would fail, forever)")
        for what, t in [(f"robot={r}", t) for r, t in self.robot_stops] + \
                       [(f"block={':'.join(map(str, c))}", t) for c, t in self.block_offline]:
            if not (math.isfinite(t) and t >= 0):
                raise InvalidInputError(f"fault {what}@{t!r}: the time must be a finite number of seconds >= 0")
        for r, _ in self.robot_stops:
            if r < 0:
                raise InvalidInputError(f"fault robot={r}: robot ids are 0, 1, ...")
        for c, _ in self.block_offline:
            if c[2] < -1 or any(abs(v) > MAX_COORDINATE for v in c):
                raise InvalidInputError(f"fault block={':'.join(map(str, c))}: no block can be there "
                                        f"(z >= -1, the floor's blocks; coordinates within +-{MAX_COORDINATE:,})")

    def check(self, structure, robots: int, floor=None) -> Faults:
        """Refuse faults naming a robot or a block the run does not have; call before simulating.

        Blocks are the structure's cells and the floor's smart blocks (z = -1)
        under ``floor``, the site's floor columns (x, y); without ``floor`` any
        z = -1 cell counts as floor.
        """
        for r, _ in self.robot_stops:
            if not 0 <= r < robots:
                raise InvalidInputError(f"fault robot={r}: there are {robots} robot(s), ids 0 to {robots - 1}")
        columns = None if floor is None else {tuple(c) for c in floor}
        for c, _ in self.block_offline:
            on_floor = c[2] == -1 and (columns is None or (c[0], c[1]) in columns)
            if not on_floor and tuple(c) not in structure:
                raise InvalidInputError(f"fault block={':'.join(map(str, c))}: neither the structure nor the "
                                        f"floor has a block there")
        return self

    @classmethod
    def parse(cls, text: str | None) -> Faults:
        """Read a spec such as ``step=0.2,loss=0.01,robot=1@600,block=3:4:0@900`` (see the module)."""
        if not text:
            return cls()
        if len(text) > MAX_SPEC_CHARS:
            raise InvalidInputError(f"fault spec is longer than {MAX_SPEC_CHARS:,} characters")
        step = loss = 0.0
        robots: list = []
        blocks: list = []
        for item in (p.strip() for p in text.split(",") if p.strip()):
            key, sep, value = item.partition("=")
            try:
                if key == "step":
                    step = float(value)
                elif key == "loss":
                    loss = float(value)
                elif key == "robot":
                    who, at = value.split("@")
                    robots.append((int(who), float(at)))
                elif key == "block":
                    where, at = value.split("@")
                    x, y, z = (int(v) for v in where.split(":"))
                    blocks.append(((x, y, z), float(at)))
                else:
                    raise InvalidInputError(f"unknown fault {key!r} in {text!r}; use step, loss, robot or block")
            except InvalidInputError:
                raise
            except ValueError:
                raise InvalidInputError(f"cannot read fault {item!r}: expected e.g. step=0.2, robot=1@600, "
                                        "block=3:4:0@900") from None
        return cls(step, loss, tuple(robots), tuple(blocks))

    def with_offline(self, cells, fraction: float, until_s: float, rng: np.random.Generator,
                     after: Mapping[Cell, float] | None = None) -> Faults:
        """These faults plus ``fraction`` of ``cells`` (rounded) going offline at uniform random
        times in [``after[cell]``, ``until_s``) s (``after``: e.g. when each block was placed in a
        fault-free run; default 0), drawn from ``rng``."""
        cells = sorted(tuple(c) for c in cells)
        if not 0 <= fraction <= 1 or not (math.isfinite(until_s) and until_s >= 0):
            raise InvalidInputError(f"offline fraction must be in [0, 1] and the horizon finite >= 0, "
                                    f"got {fraction!r} and {until_s!r}")
        picks = rng.choice(len(cells), size=round(fraction * len(cells)), replace=False)
        start = np.array([0.0 if after is None else min(after.get(cells[i], 0.0), until_s) for i in picks.tolist()])
        times = rng.uniform(start, until_s)
        extra = tuple((cells[i], float(t)) for i, t in sorted(zip(picks.tolist(), times.tolist())))
        return dataclasses.replace(self, block_offline=self.block_offline + extra)

    def to_dict(self) -> dict:
        return {"step_failure": self.step_failure, "message_loss": self.message_loss,
                "robot_stops": [list(r) for r in self.robot_stops],
                "block_offline": [[list(c), t] for c, t in self.block_offline]}
