"""`Task`: one step of a construction plan, the unit the simulator executes.

Kinds and purposes:

* ``pick`` / ``feed``: take the block the operator set down at a feed column;
* ``pick`` / ``handoff``: take a block a neighbouring robot left at a hand-off cell;
* ``pick`` / ``remove``: take a failed block out of the structure (simulator: the reverse
  of its placement, from a stance that grips its ``attach`` face);
* ``place`` / ``return``: hand a removed block to the operator at a feed (simulator);
* ``place`` / ``build``: set the block into its blueprint cell;
* ``place`` / ``handoff``: leave the block at a hand-off cell for the next robot (ferrying);
* ``move`` / ``disperse``: walk to the claimed division at the start of a round;
* ``move`` / ``step-aside``: leave a face another robot is about to build on;
* ``move`` / ``make-way``: a robot steps off another robot's route (planner)
  or, when it has finished, off a face another robot must stand on (simulator).

Tasks carry a global sequence number ``seq``: executing them in that order
is valid (every placement attached, no face shared); a simulator may run
tasks of different robots in parallel as long as each block's own
pick/place chain and each cell's support keep that order.
"""

from __future__ import annotations

from dataclasses import dataclass

from ..errors import InvalidInputError
from ..lattice import Cell, Face

KINDS = {"pick": ("feed", "handoff", "remove"), "place": ("build", "handoff", "return"),
         "move": ("disperse", "step-aside", "make-way")}


@dataclass(frozen=True)
class Task:
    """One robot action.

    ``stance``: the face the robot's anchored foot stands on during the task.
    ``cell``: the block's cell, picked from or placed into (None for a move).
    ``attach``: for a placement, the face of a block (or the floor) the new block is set
    against. ``block``: serial number of the block, in feed order. ``division``: global id of
    the division the robot has claimed (None while idle). ``travel``: the Face* steps of the
    walk to the stance found at plan time (carrying where the robot carries). ``in_reach``:
    the grip from the stance passed the real-kinematics check (always True in a plan made by
    `plan_construction`, which refuses a block it cannot grip).
    """

    seq: int
    robot: int
    kind: str
    purpose: str
    stance: Face
    cell: Cell | None
    attach: Face | None
    block: int | None
    layer: int
    division: int | None
    travel: int
    in_reach: bool = True

    def __post_init__(self) -> None:
        if self.kind not in KINDS or self.purpose not in KINDS[self.kind]:
            raise InvalidInputError(f"task {self.seq}: unknown kind/purpose {self.kind}/{self.purpose}")

    def to_dict(self) -> dict:
        return {"seq": self.seq, "robot": self.robot, "kind": self.kind, "purpose": self.purpose,
                "stance": str(self.stance), "cell": None if self.cell is None else list(self.cell),
                "attach": None if self.attach is None else str(self.attach), "block": self.block,
                "layer": self.layer, "division": self.division, "travel": self.travel,
                "in_reach": self.in_reach}

    @classmethod
    def from_dict(cls, d: dict) -> Task:
        cell = d["cell"]
        return cls(seq=int(d["seq"]), robot=int(d["robot"]), kind=d["kind"], purpose=d["purpose"],
                   stance=Face.parse(d["stance"]),
                   cell=None if cell is None else (int(cell[0]), int(cell[1]), int(cell[2])),
                   attach=None if d["attach"] is None else Face.parse(d["attach"]),
                   block=None if d["block"] is None else int(d["block"]), layer=int(d["layer"]),
                   division=None if d["division"] is None else int(d["division"]),
                   travel=int(d["travel"]), in_reach=bool(d["in_reach"]))
