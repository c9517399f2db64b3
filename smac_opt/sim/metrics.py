"""`SimResult`: what a run measured (paper §V-A, "Metrics"), its lower bound, and the event log."""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, field

from ..formats import atomic_write


def lower_bound_s(blocks: int, robots: int, *, engage_s: float, disengage_s: float,
                  feed_interval_s: float = 0.0) -> float:
    """No run can be faster: every block is picked and placed once (an engage and a disengage
    each), shared among the robots, and the operator feeds blocks one interval apart."""
    handling = 2 * (engage_s + disengage_s)
    return max(blocks * handling / robots, blocks * feed_interval_s)


@dataclass(frozen=True)
class SimResult:
    """Metrics of one run. Times in simulated seconds (``makespan_s``: until the last robot
    finished its last task); ``steps`` counts inching steps;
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

    @property
    def ratio_to_lower_bound(self) -> float:
        return self.makespan_s / self.lower_bound_s if self.lower_bound_s > 0 else float("inf")

    def to_dict(self) -> dict:
        """The summary JSON (no event log)."""
        return {"success": self.success, "failure": self.failure, "blocks_placed": self.blocks_placed,
                "blocks_required": self.blocks_required, "makespan_s": self.makespan_s, "steps": self.steps,
                "robots": list(self.robots), "blocks_ferried": self.blocks_ferried, "messages": self.messages,
                "bytes": self.bytes, "lower_bound_s": self.lower_bound_s,
                "ratio_to_lower_bound": self.ratio_to_lower_bound, "violations": list(self.violations),
                "planner_wall_s": self.planner_wall_s, "wall_s": self.wall_s,
                "scaffold_placed": self.scaffold_placed, "scaffold_removed": self.scaffold_removed,
                "messages_by_kind": dict(self.messages_by_kind)}

    def write_events(self, path: str | os.PathLike) -> None:
        """The event log as JSON Lines, written atomically."""
        with atomic_write(path) as fh:
            for e in self.events:
                fh.write(json.dumps(e) + "\n")

    @classmethod
    def collect(cls, sim, wall_s: float) -> SimResult:
        required, c = sim.required, sim.config
        robots = tuple({"id": r.id, **{k: round(v, 6) for k, v in r.seconds.items()}, "steps": r.steps,
                        "failed_steps": r.failed_steps, "ferried": r.ferried, "stopped": not r.alive}
                       for r in sim.robots)
        ok = sim.failure is None and not sim.violations and len(sim.placed_at) == required
        makespan = sim.finished_at if ok else sim.env.now
        return cls(ok, sim.failure, len(sim.placed_at), required, makespan, sum(r.steps for r in sim.robots),
                   robots, sum(r.ferried for r in sim.robots), sim.network.messages, sim.network.bytes,
                   lower_bound_s(required, len(sim.robots), engage_s=c.engage_s, disengage_s=c.disengage_s,
                                 feed_interval_s=c.feed_interval_s),
                   tuple(sim.violations), sim.plan.wall_time + sim.nav_wall_s, wall_s,
                   tuple(sim.events), *_scaffold_counts(sim), dict(sorted(sim.network.sent.items())))


def _scaffold_counts(sim) -> tuple[int, int]:
    """Scaffold blocks placed and taken out in the run (failed-block replacements not counted)."""
    cells = set(sim.scaffold)
    placed = sum(1 for e in sim.events if e["event"] == "placed" and tuple(e["cell"]) in cells)
    removed = sum(1 for e in sim.events if e["event"] == "removed" and tuple(e["cell"]) in cells)
    return placed, removed
