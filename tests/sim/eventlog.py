"""Numbers recomputed from a run's event log alone, sharing no code with the executor.

The log (schema in `smac_opt.sim.replay`) names every action a robot takes with its start and end;
from it these helpers rebuild how long each robot was busy and, for a lone robot, how long each
task's Update took, which the paper's hop model predicts on its own: a query to the home block and
its reply, each hop 0.5 s (paper §V-B: a 62-byte packet exchanged in 0.5 s on average), over the
shortest chain of blocks (floor blocks and those placed so far) between the robot's anchored face
and the home block.
"""

from __future__ import annotations

from collections import deque

ACTIONS = ("step", "step-failed", "lifted", "picked", "placed", "handed-off", "removed", "returned")
"""Events that occupy a robot from ``start`` to ``t``."""
WORK = ("picked", "placed", "handed-off")
"""The action that ends a pick or place task."""
PAPER_HOP_S = 0.5
"""s per block-to-block hop (paper §V-B)."""


def face_cell(face: str) -> tuple[int, int, int]:
    """The cell of a face written ``"x,y,z,dir"``."""
    x, y, z, _ = face.split(",")
    return int(x), int(y), int(z)


def final_cells(events) -> set[tuple[int, int, int]]:
    """Cells holding a placed block at the end of the log (placements minus removals)."""
    cells: set = set()
    for e in events:
        if e["event"] == "placed":
            cells.add(tuple(e["cell"]))
        elif e["event"] == "removed":
            cells.discard(tuple(e["cell"]))
    return cells


def action_seconds(events, robot: int) -> float:
    """Seconds ``robot`` spent in logged actions (steps, failed steps, lifts, picks, placements ...)."""
    return sum(e["t"] - e["start"] for e in events if e["robot"] == robot and e["event"] in ACTIONS)


def hops(solid: set, start, goal) -> int | None:
    """Face-to-face hops between two blocks through ``solid`` cells (breadth first), None if cut off."""
    seen, todo = {start: 0}, deque([start])
    while todo:
        c = todo.popleft()
        if c == goal:
            return seen[c]
        for axis in range(3):
            for d in (-1, 1):
                n = tuple(v + d if k == axis else v for k, v in enumerate(c))
                if n in solid and n not in seen:
                    seen[n] = seen[c] + 1
                    todo.append(n)
    return None


def idle_gaps(events, robot: int = 0) -> list[tuple[float, int | None]]:
    """Every stretch of time ``robot`` spends outside logged actions before its last one, with the
    hops from the block it is anchored on to the home block at that moment: (seconds, hops).

    A lone robot that never waits is idle only while it updates, once at the start of each task."""
    header = events[0]
    x0, y0, x1, y1 = header["floor"]
    solid = {(x, y, -1) for x in range(x0, x1 + 1) for y in range(y0, y1 + 1)}
    home = tuple(header["homes"][0])
    (me,) = [r for r in header["robots"] if r["id"] == robot]
    anchor, free_at = face_cell(me["anchor"]), 0.0
    out: list[tuple[float, int | None]] = []
    for e in events[1:]:
        if e["event"] == "placed":
            solid.add(tuple(e["cell"]))
        if e["robot"] != robot or e["event"] not in ACTIONS:
            continue
        if e["start"] > free_at + 1e-9:            # the log rounds times to 1 us
            out.append((e["start"] - free_at, hops(solid, anchor, home)))
        free_at = e["t"]
        if e["event"] == "step":
            anchor = face_cell(e["to"])
    return out
