"""`plan_construction`: the whole build as layers -> divisions -> ordered tasks (paper §IV-A).

Per layer, bottom-up:

1. divisions (`divisions.make_divisions`: MILP or graph method, reach-sized);
2. partial order: the wavefront distance (`navigation.Surface`) from the
   nearest feed to each division over the built surface and floor, over
   the climbs a robot can carry a block over (`carry_climb`); the priority
   queue takes nearer divisions first, those a block cannot be carried to
   yet last (ties: the distance over any climb, the centre's distance,
   then the centre's y, x);
3. ferry network: territories, the division adjacency graph, routes from
   the feeding division (`ferry.FerryNetwork`);
4. rounds (reactive replanning, "once the inchworms have finished building
   or ferrying a division, the inchworms will disperse themselves again"):
   the first ``robots`` divisions of the queue that can be built now are
   claimed (`claims`: the paper's auction and the optimal bottleneck
   assignment are both computed on the same travel costs; ``claim`` picks
   which one is used); robots disperse to their divisions; blocks are fed
   one at a time and ferried along their routes, placed in each division's
   spiral order (`placement`). The round ends when its divisions are built.
   How blocks leave the feed (``feeding``, `FEEDING`):

   * ``brigade`` (the paper's): round-robin over the claimed divisions in
     queue order; the feeding division's robot carries each block to the
     border of the next staffed division on its route, and so on. Idle
     robots (more robots than divisions) wait on faces nothing will be
     built on.
   * ``lean``: each block goes to the division whose robot the plan's time
     estimate (`TaskBuilder.clock`: 40 s a step, 35 s a pick or place) has
     done first; a robot left without a division stays at the feed, picks
     and, without a step, sets the block down where the builder fetches it
     (`TaskBuilder.deliver`); the feeding division's robot does the same
     while the estimate says it is the busier one. Robots left without a
     division or a feed relay: each takes the block from a stance nearer
     the division and hands it on in place (`_relays`: to the divisions
     farthest from their feeds first, none nearer than `RELAY_STEPS`); with
     one feed, so do the robots of divisions on the block's route the
     estimate has free before its builder. A lean plan that walls a robot
     in is made again as a brigade (``ConstructionPlan.feeding``).

Assumptions where the paper is silent: a robot's claim cost is its
wavefront travel to the division's centre column (over any climb: it walks
there empty, and an empty robot climbs walls); a block is handed on
only between divisions staffed in the current round, and the carrier
crosses any unstaffed division on its route itself (built divisions are
not kept staffed as relays, so on layers with many more divisions than
robots the builders fetch most blocks from the feed themselves; with lean
feeding, robots without a division relay, and with one feed the robots
of the staffed divisions on a block's route).

The result is a `ConstructionPlan` of frozen dataclasses with a JSON round
trip; `ConstructionPlan.tasks()` lists every task in execution order.
"""

from __future__ import annotations

import itertools
import json
import logging
import math
import time
from collections.abc import Iterator, Sequence
from dataclasses import dataclass

import numpy as np

from ..design.geometry import InchwormGeometry
from ..errors import InfeasiblePlanError, InvalidInputError
from ..lattice import Cell, Structure, manhattan
from ..navigation.surface import Surface
from ..navigation.worksite import carry_climb
from .achievability import require_achievable
from .builder import TaskBuilder
from .claims import CLAIM_RULES, ClaimResult, auction_claims, optimal_claims
from .divisions import (DEFAULT_MILP_MAX_CELLS, METHODS, Division, DivisionSolve, LayerDivisions, make_divisions,
                        merge_lids)
from .ferry import FerryNetwork
from .placement import is_buildable, placement_order
from .reach import PlacementReach, placement_reach
from .scaffold import Scaffold, removable
from ..site import Site
from .tasks import Task

log = logging.getLogger(__name__)

SCAFFOLD_MARGIN = 3
"""Floor columns around a structure built with scaffold: a block pulled out sideways is gripped
from a stance three columns out, in line with the pull (measured with `Worksite.removal`)."""
REMOVAL_TRIES = 8
"""Scaffold blocks tried in turn when the next one in the removal order cannot come out yet."""
FEEDING = ("brigade", "lean")
"""brigade: the feeding division's robot carries each block to its border, robots hand it on
(paper §IV-A); lean: a robot at the feed hands blocks out in place, builders fetch them, and a
robot with no division feeds (`TaskBuilder.deliver`), blocks going to whoever the estimate says is
free first."""
RELAY_STEPS = 6
"""Wavefront steps: a division nearer its feed than this gets no relays, whose hand-offs would cost
more than the walks they save (4 robots, one feed: the 27-block cube 0.78 h without them, 1.49 h
with; pyramid-316's top layer, 12 steps out, 2.4 h -> 0.5 h with two)."""
PLAN_FORMAT = "smac_opt.construction_plan"
PLAN_VERSION = 1


def _cell(v) -> Cell:
    return (int(v[0]), int(v[1]), int(v[2]))


@dataclass(frozen=True)
class PlannedDivision:
    """A division as planned: ``cells`` in placement (spiral) order; ``priority`` = wavefront steps
    from its feed; ``rank`` its place in the layer's priority queue; ``route`` the division ids a
    block crosses from the feeding division; ``tasks`` those of the robot that claimed it, in order."""

    id: int
    layer: int
    cells: tuple[Cell, ...]
    centre: Cell
    cost: int
    priority: float
    rank: int
    feed: int
    route: tuple[int, ...]
    round: int
    robot: int
    tasks: tuple[Task, ...]

    def to_dict(self) -> dict:
        return {"id": self.id, "layer": self.layer, "cells": [list(c) for c in self.cells],
                "centre": list(self.centre), "cost": self.cost, "priority": self.priority, "rank": self.rank,
                "feed": self.feed, "route": list(self.route), "round": self.round, "robot": self.robot,
                "tasks": [t.to_dict() for t in self.tasks]}

    @classmethod
    def from_dict(cls, d: dict) -> PlannedDivision:
        return cls(int(d["id"]), int(d["layer"]), tuple(_cell(c) for c in d["cells"]), _cell(d["centre"]),
                   int(d["cost"]), float(d["priority"]), int(d["rank"]), int(d["feed"]),
                   tuple(int(i) for i in d["route"]), int(d["round"]), int(d["robot"]),
                   tuple(Task.from_dict(t) for t in d["tasks"]))


@dataclass(frozen=True)
class RoundPlan:
    """One claiming round: the divisions claimed (ids, queue order), the travel ``costs``
    (robots x divisions, inching steps) and both claim rules' results on them (pairs are
    (robot, index into ``divisions``)); ``rule`` is the one used."""

    index: int
    divisions: tuple[int, ...]
    costs: tuple[tuple[float, ...], ...]
    auction: ClaimResult
    optimal: ClaimResult
    rule: str
    idle: tuple[int, ...]

    @property
    def claims(self) -> dict[int, int]:
        """robot -> division id under the rule used."""
        used = self.auction if self.rule == "auction" else self.optimal
        return {r: self.divisions[k] for r, k in used.pairs}

    def to_dict(self) -> dict:
        return {"index": self.index, "divisions": list(self.divisions), "costs": [list(r) for r in self.costs],
                "auction": self.auction.to_dict(), "optimal": self.optimal.to_dict(), "rule": self.rule,
                "idle": list(self.idle)}

    @classmethod
    def from_dict(cls, d: dict) -> RoundPlan:
        return cls(int(d["index"]), tuple(int(i) for i in d["divisions"]),
                   tuple(tuple(float(v) for v in r) for r in d["costs"]), ClaimResult.from_dict(d["auction"]),
                   ClaimResult.from_dict(d["optimal"]), d["rule"], tuple(int(r) for r in d["idle"]))


@dataclass(frozen=True)
class LayerPlan:
    """One layer: divisions in queue order, how they were computed, the division adjacency
    graph (edges of division ids), the claiming rounds, and tasks of robots that were idle."""

    z: int
    divisions: tuple[PlannedDivision, ...]
    solve: DivisionSolve
    compared: tuple[DivisionSolve, ...]
    adjacency: tuple[tuple[int, int], ...]
    rounds: tuple[RoundPlan, ...]
    idle_tasks: tuple[Task, ...]

    def to_dict(self) -> dict:
        return {"z": self.z, "divisions": [d.to_dict() for d in self.divisions], "solve": self.solve.to_dict(),
                "compared": [s.to_dict() for s in self.compared], "adjacency": [list(e) for e in self.adjacency],
                "rounds": [r.to_dict() for r in self.rounds], "idle_tasks": [t.to_dict() for t in self.idle_tasks]}

    @classmethod
    def from_dict(cls, d: dict) -> LayerPlan:
        return cls(int(d["z"]), tuple(PlannedDivision.from_dict(x) for x in d["divisions"]),
                   DivisionSolve.from_dict(d["solve"]), tuple(DivisionSolve.from_dict(s) for s in d["compared"]),
                   tuple((int(a), int(b)) for a, b in d["adjacency"]),
                   tuple(RoundPlan.from_dict(r) for r in d["rounds"]),
                   tuple(Task.from_dict(t) for t in d["idle_tasks"]))


@dataclass(frozen=True)
class ScaffoldPlan:
    """The scaffold of a plan: ``cells`` built with the structure and taken out again by
    ``tasks`` (per block: a removal and the hand-over to the operator, after everything is built,
    one block after the other), except the ``props``, which stay; ``solve`` is
    `planning.scaffold.Scaffold.to_dict`, its removals pulled the way the plan found the robot can."""

    cells: tuple[Cell, ...]
    props: tuple[Cell, ...]
    tasks: tuple[Task, ...]
    solve: dict

    def to_dict(self) -> dict:
        return {"cells": [list(c) for c in self.cells], "props": [list(c) for c in self.props],
                "tasks": [t.to_dict() for t in self.tasks], "solve": self.solve}

    @classmethod
    def from_dict(cls, d: dict) -> ScaffoldPlan:
        return cls(tuple(_cell(c) for c in d["cells"]), tuple(_cell(c) for c in d["props"]),
                   tuple(Task.from_dict(t) for t in d["tasks"]), dict(d["solve"]))


@dataclass(frozen=True)
class ConstructionPlan:
    """A complete plan: what the simulator executes. ``reach_radius`` in cells, ``wall_time`` in s."""

    name: str
    blocks: int
    site: Site
    claim_rule: str
    division_method: str
    reach_radius: float
    max_division_size: int
    layers: tuple[LayerPlan, ...]
    wall_time: float
    scaffold: ScaffoldPlan | None = None
    feeding: str = "brigade"
    """How blocks leave the feeds (`FEEDING`): "brigade" (the paper's), or "lean"; a plan asked
    for lean feeding that walled a robot in is made again as a brigade and says so."""

    @property
    def robots(self) -> int:
        return self.site.robots

    def divisions(self) -> Iterator[PlannedDivision]:
        for layer in self.layers:
            yield from layer.divisions

    def tasks(self) -> list[Task]:
        """Every task, in execution order (by ``seq``)."""
        out = [t for layer in self.layers for d in layer.divisions for t in d.tasks]
        out += [t for layer in self.layers for t in layer.idle_tasks]
        out += list(self.scaffold.tasks) if self.scaffold else []
        out.sort(key=lambda t: t.seq)
        return out

    def summary(self) -> dict:
        """Headline numbers: counts, travel, claim objectives (summed over rounds), solver records."""
        tasks = self.tasks()
        travel = [0] * self.robots
        for t in tasks:
            travel[t.robot] += t.travel
        rounds = [r for layer in self.layers for r in layer.rounds]

        def count(kind, purpose):
            return sum(1 for t in tasks if t.kind == kind and t.purpose == purpose)

        return {
            "name": self.name, "blocks": self.blocks, "layers": len(self.layers), "robots": self.robots,
            "divisions": sum(len(layer.divisions) for layer in self.layers), "rounds": len(rounds),
            "tasks": len(tasks), "handoffs": count("place", "handoff"), "step_asides": count("move", "step-aside"),
            "out_of_reach": sum(1 for t in tasks if not t.in_reach),
            "travel_per_robot": travel, "claim_rule": self.claim_rule,
            "auction": {"max_sum": sum(r.auction.max_cost for r in rounds),
                        "total": sum(r.auction.total_cost for r in rounds)},
            "optimal": {"max_sum": sum(r.optimal.max_cost for r in rounds),
                        "total": sum(r.optimal.total_cost for r in rounds)},
            "feeding": self.feeding,
            "division_solves": [{"z": layer.z, "method": layer.solve.method, "status": layer.solve.status,
                                 "count": layer.solve.count, "gap": layer.solve.gap,
                                 "wall_time": layer.solve.wall_time, "divisions": len(layer.divisions),
                                 "note": layer.solve.note} for layer in self.layers],
            "scaffold": None if self.scaffold is None else {
                "placed": len(self.scaffold.cells), "removed": count("pick", "remove"),
                "props": len(self.scaffold.props)},
            "wall_time": self.wall_time,
        }

    def to_dict(self) -> dict:
        return {"format": PLAN_FORMAT, "version": PLAN_VERSION, "name": self.name, "blocks": self.blocks,
                "site": self.site.to_dict(), "claim_rule": self.claim_rule,
                "division_method": self.division_method, "reach_radius": self.reach_radius,
                "max_division_size": self.max_division_size, "wall_time": self.wall_time, "feeding": self.feeding,
                "layers": [layer.to_dict() for layer in self.layers],
                **({} if self.scaffold is None else {"scaffold": self.scaffold.to_dict()})}

    @classmethod
    def from_dict(cls, d: dict) -> ConstructionPlan:
        if d.get("format") != PLAN_FORMAT or d.get("version") != PLAN_VERSION:
            raise InvalidInputError(f"not a {PLAN_FORMAT} version {PLAN_VERSION} document")
        return cls(d["name"], int(d["blocks"]), Site.from_dict(d["site"]), d["claim_rule"], d["division_method"],
                   float(d["reach_radius"]), int(d["max_division_size"]),
                   tuple(LayerPlan.from_dict(x) for x in d["layers"]), float(d["wall_time"]),
                   None if d.get("scaffold") is None else ScaffoldPlan.from_dict(d["scaffold"]),
                   d.get("feeding", "brigade"))

    def to_json(self, indent: int | None = None) -> str:
        return json.dumps(self.to_dict(), indent=indent)

    @classmethod
    def from_json(cls, text: str) -> ConstructionPlan:
        try:
            data = json.loads(text)
        except json.JSONDecodeError as exc:
            raise InvalidInputError(f"construction plan is not valid JSON: {exc}") from None
        return cls.from_dict(data)


def plan_construction(structure: Structure, robots: int | None = None, *, site: Site | None = None,
                      claim: str = "auction", divisions: str = "auto", geometry: InchwormGeometry | None = None,
                      reach: PlacementReach | None = None, max_division_size: int | None = None,
                      milp_max_cells: int = DEFAULT_MILP_MAX_CELLS, time_limit: float = 10.0,
                      mip_rel_gap: float = 0.0, seed: int = 0, name: str = "structure",
                      scaffold: Scaffold | None = None, feeding: str = "brigade") -> ConstructionPlan:
    """Plan the construction of ``structure`` (see the module docstring).

    ``robots`` (default 4, or the site's count) robots start where ``site`` says (default
    `Site.default` with ``seed``). ``claim``: "auction" (paper) or "optimal". ``divisions``:
    "auto", "milp" or "graph". ``reach`` (cells) defaults to `placement_reach(geometry)`, the
    paper's robot; ``max_division_size`` to its capacity. ``time_limit`` (s) and ``mip_rel_gap``
    apply to each division MILP. Raises `UnachievableStructureError` naming the unsupported cells,
    and `InfeasiblePlanError` naming a block the real robot cannot grip or get to (every stance
    is checked with the kinematics and Face* as the plan is made; see `builder`).

    ``scaffold`` (`planning.scaffold.plan_scaffold` of ``structure``): its blocks are built with
    the structure, layer by layer, and taken out in its removal order once everything is built
    (a block no robot can pull out yet waits for the ones nearest it, `_take_out`);
    ``blocks`` then counts every placement, scaffold included. ``feeding``: "brigade" (paper)
    or "lean" (module docstring, step 4).
    """
    t0 = time.perf_counter()
    if claim not in CLAIM_RULES:
        raise InvalidInputError(f"unknown claim rule {claim!r}; expected one of {', '.join(CLAIM_RULES)}")
    if divisions not in METHODS:
        raise InvalidInputError(f"unknown division method {divisions!r}; expected one of {', '.join(METHODS)}")
    if feeding not in FEEDING:
        raise InvalidInputError(f"unknown feeding {feeding!r}; expected one of {', '.join(FEEDING)}")
    if not (math.isfinite(time_limit) and time_limit > 0):
        raise InvalidInputError(f"time_limit must be a finite number of seconds > 0, got {time_limit!r}")
    target = structure
    if scaffold is not None:
        structure = scaffold.with_structure(structure)
    require_achievable(structure, name)
    if site is None:
        site = Site.default(structure, 4 if robots is None else robots, seed=seed,
                            **({} if scaffold is None else {"margin": SCAFFOLD_MARGIN}))
    elif robots is not None and robots != site.robots:
        raise InvalidInputError(f"robots={robots} but the site has {site.robots} robot starts")
    site.validate(structure)
    reach = reach or placement_reach(geometry)
    size = reach.capacity if max_division_size is None else int(max_division_size)
    solved: dict[int, LayerDivisions] = {}

    def divisions_of(z: int) -> LayerDivisions:
        if z not in solved:
            ld = make_divisions(structure.layer(z), reach, method=divisions, max_size=size,
                                milp_max_cells=milp_max_cells, time_limit=time_limit, mip_rel_gap=mip_rel_gap)
            solved[z] = merge_lids(ld, lambda c: c[2] == 0 or (c[0], c[1], c[2] - 1) in structure)
        return solved[z]

    try:
        builder, layers = _plan_layers(structure, site, reach, geometry, seed, claim, divisions_of,
                                       lean=feeding == "lean")
    except InfeasiblePlanError as exc:
        if feeding != "lean":
            raise
        log.info("lean feeding: %s; planned again with the brigade", exc)   # blocks at hand-offs wall a robot in
        feeding = "brigade"
        builder, layers = _plan_layers(structure, site, reach, geometry, seed, claim, divisions_of, lean=False)
    builder.finish()
    planned_scaffold = None
    if scaffold is not None:
        builder.begin_round({}, {})
        first = len(builder.tasks)
        _take_out(builder, structure, scaffold)
        tasks = tuple(builder.tasks[first:])
        pulled = [{"cell": list(t.cell), "pull": [c - a for c, a in zip(t.cell, t.attach.cell)]}
                  for t in tasks if t.purpose == "remove"]        # the way the robot can, found above
        planned_scaffold = ScaffoldPlan(tuple(c for c in scaffold.cells if c not in scaffold.props), scaffold.props,
                                        tasks, {**scaffold.to_dict(), "removal": pulled})
        target = scaffold.final(target)
    if builder.state.built != set(target.cells):
        raise RuntimeError("planner bug: the plan does not build the blueprint exactly")
    return ConstructionPlan(name, len(structure), site, claim, divisions, reach.radius, size, tuple(layers),
                            time.perf_counter() - t0, planned_scaffold, feeding)


def _plan_layers(structure: Structure, site: Site, reach: PlacementReach, geometry, seed: int, claim: str,
                 divisions_of, *, lean: bool) -> tuple[TaskBuilder, list[LayerPlan]]:
    """Every layer, bottom-up, with a fresh `TaskBuilder` (``lean``: lean feeding, `FEEDING`)."""
    builder = TaskBuilder(site, reach, structure.cells, geometry, seed=seed, lean=lean)
    layers: list[LayerPlan] = []
    for z in range(structure.layers):
        ld = divisions_of(z)
        first_id = sum(len(layer.divisions) for layer in layers)
        layers.append(_plan_layer(z, structure.layer(z), ld, builder, site, claim, first_id))
        log.info("layer %d: %d cells, %d divisions (%s, %s), %d rounds", z, len(structure.layer(z)),
                 len(ld.divisions), ld.solve.method, ld.solve.status, len(layers[-1].rounds))
    return builder, layers


@dataclass(frozen=True)
class _Queued:
    """A division in the layer's priority queue: global id, rank, wavefront steps, feed index."""

    id: int
    rank: int
    division: Division
    priority: float
    feed: int


def _priority_queue(divs: Sequence[Division], carried: Surface, surface: Surface, feeds, first_id: int
                    ) -> list[_Queued]:
    """Divisions nearest the feeds first (module docstring, step 2). Each division is fed from
    the feed nearest its nearest cell (by carrying, else over any climb)."""
    (wave, wave_feed), (any_wave, any_feed) = carried.wavefront(feeds), surface.wavefront(feeds)
    fl = surface.floor

    def at(arr, c):
        return arr[c[0] - fl.x0, c[1] - fl.y0]

    keyed = []
    for d in divs:
        near = min(d.cells, key=lambda c: (at(wave, c), at(any_wave, c), c[1], c[0]))
        carry = bool(np.isfinite(at(wave, near)))
        priority = float(at(wave if carry else any_wave, near))
        feed = int(at(wave_feed if carry else any_feed, near))
        keyed.append(((not carry, priority, float(at(any_wave, d.centre)), d.centre[1], d.centre[0]), d, priority, feed))
    keyed.sort(key=lambda k: k[0])
    return [_Queued(first_id + rank, rank, d, priority, feed) for rank, (_, d, priority, feed) in enumerate(keyed)]


def _claim_round(queue: Sequence[_Queued], builder: TaskBuilder, site: Site, claim: str, index: int
                 ) -> RoundPlan:
    """Claim the first buildable divisions of ``queue`` (at most one per robot) by both rules."""
    state = builder.state
    active = []
    for q in queue:
        if is_buildable(q.division.cells, state.built):
            active.append(q.id)
            if len(active) == site.robots:
                break
    if not active:
        raise RuntimeError("planner bug: no buildable division left in the layer")
    by_id = {q.id: q for q in queue}
    fl = site.floor
    robots = sorted(state.stance)
    dist = Surface(fl, state.heights).distances([state.stance[r].cell[:2] for r in robots])
    costs = np.array([[dist[k, by_id[i].division.centre[0] - fl.x0, by_id[i].division.centre[1] - fl.y0]
                       for i in active] for k in range(len(robots))])
    auction, optimal = auction_claims(costs), optimal_claims(costs)
    claimed = {p[0] for p in (auction if claim == "auction" else optimal).pairs}
    return RoundPlan(index, tuple(active), tuple(tuple(float(v) for v in row) for row in costs), auction, optimal,
                     claim, tuple(r for r in robots if r not in claimed))


def _plan_layer(z: int, cells: Sequence[Cell], ld: LayerDivisions, builder: TaskBuilder, site: Site, claim: str,
                first_id: int) -> LayerPlan:
    """Queue, route and build one layer, round after round (module docstring, steps 2-4)."""
    state = builder.state
    surface = Surface(site.floor, state.heights)
    carried = Surface(site.floor, state.heights, climb=carry_climb(builder.work.geometry))
    queue = _priority_queue(ld.divisions, carried, surface, site.feeds, first_id)
    ferry = FerryNetwork(surface, {q.id: (q.division.cells, q.division.centre) for q in queue}, site.feeds,
                         {q.id: q.feed for q in queue})
    builder.begin_layer(z, cells)
    start_task = len(builder.tasks)
    rounds: list[RoundPlan] = []
    done: dict[int, tuple[tuple[Cell, ...], int, int]] = {}       # id -> (placement order, round, robot)
    waiting = list(queue)
    while waiting:
        rnd = _claim_round(waiting, builder, site, claim, len(rounds))
        rounds.append(rnd)
        staffed = {i: r for r, i in rnd.claims.items()}
        by_id = {q.id: q for q in waiting}
        builder.begin_round(rnd.claims, {i: (frozenset(by_id[i].division.cells), by_id[i].division.centre)
                                         for i in rnd.divisions})
        queues = {}
        for i in rnd.divisions:
            d = by_id[i].division
            order = placement_order(d.cells, d.centre, state.built)
            done[i] = (order, rnd.index, staffed[i])
            queues[i] = list(reversed(order))
        feeders = _feeders(rnd.idle, {by_id[i].feed for i in rnd.divisions}, state, site) if builder.lean else {}
        for r in rnd.idle:
            if r not in feeders.values():
                builder.park(r)
        relays = _relays(rnd.idle, feeders, rnd.divisions, by_id) if builder.lean else {}
        for i in rnd.divisions:
            builder.move_toward(staffed[i], done[i][0][0], "disperse")
        laid: dict[int, list[Cell]] = {i: [] for i in rnd.divisions}     # the order blocks really go in

        def feed(i: int, cell: Cell) -> None:
            laid[i].append(cell)
            builder.deliver(cell, i, ferry.routes[i], staffed, site.feeds[by_id[i].feed], ferry,
                            feeders.get(by_id[i].feed), relays.get(i, ()))

        while any(queues.values()):
            live = [i for i in rnd.divisions if queues[i]]
            if builder.lean:   # the next block to the division whose robot is done first (estimate)
                live.sort(key=lambda i: builder.clock[staffed[i]])
            fed = False        # otherwise round-robin, one block per division, queue order
            for i in live:
                cell = builder.order.next_cell(staffed[i], queues[i])
                if cell is not None:
                    feed(i, cell)
                    fed = True
                    if builder.lean:
                        break
            if not fed:        # no division can set a block now: the next one's placement says why
                feed(live[0], builder.order.forced(queues[live[0]]))
        for i in rnd.divisions:
            done[i] = (tuple(laid[i]), rnd.index, staffed[i])
        waiting = [q for q in waiting if q.id not in staffed]
    by_div: dict[int, list[Task]] = {q.id: [] for q in queue}
    idle_tasks = []
    for t in builder.tasks[start_task:]:
        (by_div[t.division] if t.division is not None else idle_tasks).append(t)
    planned = tuple(PlannedDivision(q.id, z, done[q.id][0], q.division.centre, q.division.cost, q.priority, q.rank,
                                    q.feed, ferry.routes[q.id], done[q.id][1], done[q.id][2], tuple(by_div[q.id]))
                    for q in queue)
    return LayerPlan(z, planned, ld.solve, ld.compared, ferry.edges, tuple(rounds), tuple(idle_tasks))


def _feeders(idle: Sequence[int], feeds: set[int], state, site: Site) -> dict[int, int]:
    """Feed index -> a robot left without a division this round that stays there and feeds (the
    idle robot nearest each feed in use, nearest feeds first); feeds without one are fed by the
    robot of the division they feed first."""
    free, out = set(idle), {}
    for f in sorted(feeds):
        if not free:
            break
        fx, fy = site.feeds[f]
        r = min(free, key=lambda r: (abs(state.stance[r].cell[0] - fx) + abs(state.stance[r].cell[1] - fy), r))
        out[f] = r
        free.discard(r)
    return out


def _relays(idle: Sequence[int], feeders: dict[int, int], divisions: Sequence[int], by_id) -> dict[int, list[int]]:
    """Division id -> the robots left without a division or a feed this round that relay its blocks
    from the feeder, dealt to the divisions farthest from their feeds first (none to one nearer
    than `RELAY_STEPS`)."""
    spare = [r for r in idle if r not in feeders.values()]
    far = sorted((i for i in divisions if by_id[i].priority >= RELAY_STEPS), key=lambda i: (-by_id[i].priority, i))
    if not far:
        return {}
    out: dict[int, list[int]] = {}
    for k, r in enumerate(spare):
        out.setdefault(far[k % len(far)], []).append(r)
    return out


def _take_out(builder: TaskBuilder, structure: Structure, scaffold: Scaffold) -> None:
    """Take the scaffold out in its removal order. When no robot can pull the next block out yet
    (a neighbour is in the way of the one pull a stance lines up with), the blocks nearest it that
    may come out now (`scaffold.removable`) are tried first, up to `REMOVAL_TRIES`, and it is tried
    again after them. Once the order has changed, every removal is checked before it is tried."""
    pulls = dict(scaffold.removal)
    left = list(pulls)
    standing = set(structure.cells) | set(scaffold.cells)
    planned = True
    while left:
        head, rest = left[0], left[1:]
        rest.sort(key=lambda c: manhattan(c, head))         # stable: the planned order among equals
        checked = removable(standing, rest) if planned else removable(standing, [head, *rest])
        candidates = itertools.chain([(head, pulls[head])] if planned else [], checked)
        refused: InfeasiblePlanError | None = None
        for cell, pull in itertools.islice(candidates, REMOVAL_TRIES):
            try:
                builder.take_out(cell, pull)
            except InfeasiblePlanError as exc:
                refused = refused or exc
                continue
            planned = planned and cell == head
            left.remove(cell)
            standing.discard(cell)
            break
        else:
            raise refused or InfeasiblePlanError(f"scaffold block at {list(head)}: none of the scaffold left "
                                                 f"can come out without something falling", [head])
