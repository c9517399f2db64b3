"""`SimResult`: what a run measured (paper §V-A, "Metrics"), its lower bound, and the event log.

Busy time (per robot, ``busy_s``; ``busy_fraction`` = busy_s / makespan): the time the robot
moves or grips, read from the event log: its inching steps (failed attempts included), lift-offs,
picks, placements, hand-offs, removals and returns. Waiting is not busy, wherever the behaviour
tree books it (a robot at its stance waiting for the feed or for a cell to clear books Build or
Ferry), nor are Updates (the robot waits for the home block's answer) and the time after the
robot finished. So ``1 - busy_fraction`` is at least the Wait share.
"""

from __future__ import annotations

import json
import os
from collections import defaultdict
from dataclasses import dataclass, field

from ..formats import atomic_write
from .bounds import LowerBound, lower_bound

BUSY_EVENTS = ("step", "step-failed", "lifted", "picked", "placed", "handed-off", "removed", "returned")
"""Events whose span (``start`` to ``t``) is busy robot time."""


def lower_bound_s(blocks: int, robots: int, *, engage_s: float, disengage_s: float,
                  feed_interval_s: float = 0.0) -> float:
    """The structure-free bound (every block picked and placed once, shared among the robots; the
    operator feeds blocks one interval apart). Summaries report the feed-aware `bounds.lower_bound`,
    which is never below this one's work part; kept for callers that know only counts."""
    handling = 2 * (engage_s + disengage_s)
    return max(blocks * handling / robots, blocks * feed_interval_s)


@dataclass(frozen=True)
class SimResult:
    """Metrics of one run. Times in simulated seconds (``makespan_s``: until the last robot
    finished its last task); ``steps`` counts inching steps; ``lower_bound_s`` is the feed-aware
    bound (`bounds.lower_bound`; its components in ``lower_bound``); each robot's ``busy_s`` and
    ``busy_fraction`` are defined in the module docstring;
    ``planner_wall_s`` is the real time of the construction plan plus every Face* query;
    ``scaffold_placed``/``scaffold_removed`` count the temporary blocks built and taken out."""

    success: bool
    failure: str | None
    blocks_placed: int
    blocks_required: int
    makespan_s: float
    steps: int
    robots: tuple[dict, ...]
    blocks_ferried: int
    messages: int
    bytes: int
    lower_bound_s: float
    violations: tuple[str, ...]
    planner_wall_s: float
    wall_s: float
    events: tuple[dict, ...]
    scaffold_placed: int = 0
    scaffold_removed: int = 0
    messages_by_kind: dict = field(default_factory=dict)
    """Messages by kind: ``query`` (routed to the home block and back), ``announcement`` (floods),
    ``heartbeat`` (neighbour polls)."""
    lower_bound: LowerBound | None = None
    queries: dict = field(default_factory=dict)
    """Queries routed to a home block: ``count``, ``mean_hops`` (one way) and ``messages_per_query``
    (2 x hops with no loss, paper §V-B; more when messages are lost and sent again)."""

    @property
    def ratio_to_lower_bound(self) -> float:
        return self.makespan_s / self.lower_bound_s if self.lower_bound_s > 0 else float("inf")

    def to_dict(self) -> dict:
        """The summary JSON (no event log)."""
        return {"success": self.success, "failure": self.failure, "blocks_placed": self.blocks_placed,
                "blocks_required": self.blocks_required, "makespan_s": self.makespan_s, "steps": self.steps,
                "robots": list(self.robots), "blocks_ferried": self.blocks_ferried, "messages": self.messages,
                "bytes": self.bytes, "lower_bound_s": self.lower_bound_s,
                "ratio_to_lower_bound": self.ratio_to_lower_bound,
                **({} if self.lower_bound is None else {"lower_bound": self.lower_bound.to_dict()}),
                "violations": list(self.violations),
                "planner_wall_s": self.planner_wall_s, "wall_s": self.wall_s,
                "scaffold_placed": self.scaffold_placed, "scaffold_removed": self.scaffold_removed,
                "messages_by_kind": dict(self.messages_by_kind), "queries": dict(self.queries)}

    def write_events(self, path: str | os.PathLike) -> None:
        """The event log as JSON Lines, written atomically."""
        with atomic_write(path) as fh:
            for e in self.events:
                fh.write(json.dumps(e) + "\n")

    @classmethod
    def collect(cls, sim, wall_s: float) -> SimResult:
        required = sim.required
        ok = sim.failure is None and not sim.violations and len(sim.placed_at) == required
        makespan = sim.finished_at if ok else sim.env.now
        busy = _busy_seconds(sim.events)
        robots = tuple({"id": r.id, **{k: round(v, 6) for k, v in r.seconds.items()}, "steps": r.steps,
                        "failed_steps": r.failed_steps, "ferried": r.ferried, "stopped": not r.alive,
                        "busy_s": round(busy[r.id], 6),
                        "busy_fraction": round(busy[r.id] / makespan, 6) if makespan > 0 else 0.0}
                       for r in sim.robots)
        # every block the plan places for good (its scaffold too) is fed, carried and placed
        bound = lower_bound(set(sim.blueprint) | set(sim.scaffold), sim.plan.site, config=sim.config,
                            geometry=sim.geometry, robots=len(sim.robots))
        return cls(ok, sim.failure, len(sim.placed_at), required, makespan, sum(r.steps for r in sim.robots),
                   robots, sum(r.ferried for r in sim.robots), sim.network.messages, sim.network.bytes,
                   bound.total_s, tuple(sim.violations), sim.plan.wall_time + sim.nav_wall_s, wall_s,
                   tuple(sim.events), *_scaffold_counts(sim), dict(sorted(sim.network.sent.items())), bound,
                   _queries(sim.network))


def _queries(net) -> dict:
    """The summary's ``queries`` (`SimResult.queries`)."""
    n = net.queries
    return {"count": n, "mean_hops": round(net.query_hops / n, 3) if n else 0.0,
            "messages_per_query": round(net.sent["query"] / n, 3) if n else 0.0}


def _busy_seconds(events) -> dict[int, float]:
    """Busy seconds per robot id (module docstring), from the event log."""
    busy: dict[int, float] = defaultdict(float)
    for e in events:
        if e["event"] in BUSY_EVENTS and e.get("robot") is not None and "start" in e:
            busy[e["robot"]] += e["t"] - e["start"]
    return busy


def _scaffold_counts(sim) -> tuple[int, int]:
    """Scaffold blocks placed and taken out in the run (failed-block replacements not counted)."""
    cells = set(sim.scaffold)
    placed = sum(1 for e in sim.events if e["event"] == "placed" and tuple(e["cell"]) in cells)
    removed = sum(1 for e in sim.events if e["event"] == "removed" and tuple(e["cell"]) in cells)
    return placed, removed
