"""Face*: A* over block faces for an inchworm (paper §IV-B, Alg. 1).

The robot walks by flipping: with one foot anchored, the other foot lifts
off its face, swings, and docks on a face in reach; then the roles swap.
Only the lead foot's path is searched; the other foot follows in its
footsteps. A search state is the pair (face the swinging foot leaves,
anchored face). Each candidate step is checked by IK and collision at the
paper's three checkpoints: the swinging foot disengaged above its old face,
above the goal face, and engaged on it (`StepChecker`). If a foot starts
free, the first step swings it from the anchored foot directly, like a
fixed-base arm.

Cost: ``"inching"`` (default, the paper's) charges each step the Manhattan
distance between the anchored and the new face centres in block sides, at
least 1; ``"steps"`` charges 1 per step. The heuristic, the Manhattan
distance from the lead face to the goal (divided by the longest possible
step for ``"steps"``), is admissible and consistent for both; a search that runs long starts over
with a sharper one, the exact cost to the goal over every step in reach with no checks
(`FIELD_AFTER`). Checks are lazy: a step is checked when the search pops it, and checks are
cached by local geometry.
"""

from __future__ import annotations

import heapq
import itertools
import logging
import math
import time
from collections.abc import Iterable
from dataclasses import dataclass, field

import numpy as np

from ..design.geometry import InchwormGeometry
from ..errors import InvalidInputError, NoPathError
from ..kinematics.docking import Carry, Foot
from ..kinematics.reachability import _half_centre, max_step_offset
from ..lattice import Face, Structure
from .facegraph import FaceGraph, _step_offsets
from ..site import FloorExtent
from .steps import StepChecker, StepPlan, StepQuery

log = logging.getLogger(__name__)

COSTS = ("inching", "steps")
ENTERABLE_CHECK_AFTER = 100
"""Expansions after which Face* checks that some face can step onto the goal at all (cheap next to
an exhaustive search, wasted on the many short searches that end sooner)."""
FIELD_AFTER = 100
"""Expansions after which Face* starts over with the distance-field heuristic (`FaceIndex.distances_to`):
far fewer expansions on long walks around or over the structure, for one reverse Dijkstra over
the relaxed step graph (about 1.6 ms at 11,324 blocks), which short searches never pay. Measured,
200 warm queries each: p99 18-20 ms at 200 expansions, 11 ms at 100 on pyramid-11324 (17-35
against 12 ms on pyramid-17116, 17 against 7-9 ms on pyramid-316), the same path lengths."""
_AGAIN = object()
"""Marks a heap entry that expands a state further (`FaceStar._push`)."""
REFUSED_KEPT = 4096
"""Failed searches remembered per graph (`FaceStar.path`), at most."""


def face_distance(a: Face, b: Face) -> float:
    """Manhattan distance between two face centres, in block sides."""
    (ax, ay, az), (bx, by, bz) = a.cell, b.cell
    (au, av, aw), (bu, bv, bw) = a.direction.vector, b.direction.vector
    return (abs(2 * (ax - bx) + au - bu) + abs(2 * (ay - by) + av - bv) + abs(2 * (az - bz) + aw - bw)) / 2.0


@dataclass(frozen=True)
class FacePath:
    """A Face* result: the steps from ``start`` to ``goal``, their cost, and search statistics."""

    start: Face
    goal: Face
    steps: tuple[StepPlan, ...]
    cost: float
    expansions: int
    checks: int
    cache_hits: int
    wall_s: float = field(compare=False)

    @property
    def faces(self) -> tuple[Face, ...]:
        """The lead foot's footsteps: the start face, then each face a foot docks on."""
        return (self.start,) + tuple(s.target for s in self.steps)

    @property
    def inching(self) -> int:
        """Number of inching steps."""
        return len(self.steps)


class FaceStar:
    """Face* on one structure for one robot geometry.

    ``floor`` limits where a foot may stand on the ground (default: the
    structure's footprint grown by 2 cells). ``standoff`` (m, default L/4)
    is how far a disengaged foot hovers above its face, clearing the paper's
    half-inch dowel pins. ``margin`` (m) is the collision clearance.
    """

    def __init__(self, structure: Structure | FaceGraph, geometry: InchwormGeometry | None = None, *,
                 floor: FloorExtent | None = None, standoff: float | None = None, margin: float | None = None,
                 cost: str = "inching"):
        if cost not in COSTS:
            raise InvalidInputError(f"unknown cost {cost!r}; choose one of {', '.join(COSTS)}")
        self.graph = structure if isinstance(structure, FaceGraph) else FaceGraph(structure, floor)
        self.geometry = geometry or InchwormGeometry.paper()
        self.cost = cost
        self.checker = StepChecker(self.graph, self.geometry, standoff=standoff, margin=margin)
        self._pad = max_step_offset(self.geometry)
        self._refused: dict[tuple, NoPathError] = {}     # searches that failed on this graph (`path`)

    def update(self, graph: FaceGraph) -> None:
        """Search ``graph`` from now on (the structure changed), keeping the caches."""
        self.graph = graph
        self.checker.update(graph)
        self._refused.clear()

    def path(self, start: Face, goal: Face, *, start_foot: Foot = Foot.ONE, carrying_foot: Foot | None = None,
             occupied: Iterable[Face] = (), max_expansions: int = 20_000, weight: float = 1.0,
             start_source: Face | None = None, goal_foot: Foot | None = None) -> FacePath:
        """The cheapest checked path moving a foot from ``start`` to ``goal``.

        ``start_foot`` is the foot docked on ``start``; the other foot is free, or docked on
        ``start_source`` (then the first step lifts it from there). ``carrying_foot``, if
        any, holds a block throughout; a carrying walk always ends with the *other* foot docked
        on ``goal`` (the block foot free to place), and ``goal_foot`` asks for that foot in any
        walk. Faces in ``occupied`` (other robots) are never stepped on. ``weight`` > 1 inflates the heuristic (weighted A*): far fewer
        expansions on long climbs, a cost at most ``weight`` times the optimum. Raises
        `NoPathError` with the reason. A search is deterministic, so one that failed is not run
        again on the same graph with the same arguments: the planner asks again (another robot's
        turn, a second try after robots make way), and an exhaustive failure takes a second.
        """
        key = (start, goal, start_foot, carrying_foot, frozenset(occupied), max_expansions, weight, start_source,
               goal_foot)
        if key in self._refused:
            raise NoPathError(str(self._refused[key]))
        try:
            return self._search(*key)
        except NoPathError as exc:
            if len(self._refused) >= REFUSED_KEPT:
                self._refused.clear()
            self._refused[key] = exc
            raise

    def _search(self, start: Face, goal: Face, start_foot: Foot, carrying_foot: Foot | None, blocked: frozenset,
                max_expansions: int, weight: float, start_source: Face | None, goal_foot: Foot | None) -> FacePath:
        if not (weight >= 1.0 and math.isfinite(weight)):
            raise InvalidInputError(f"weight must be a finite number >= 1 (1: optimal paths), got {weight!r}")
        g = self.graph
        g.require(start, "start")
        g.require(goal, "goal")
        if goal in blocked:
            raise NoPathError(f"goal {goal} is occupied by another robot")
        t0 = time.perf_counter()
        checks0, hits0 = self.checker.checks, self.checker.cache_hits
        if carrying_foot is not None:
            if goal_foot is carrying_foot:
                raise InvalidInputError("a carrying walk ends with the empty foot on the goal, not the block foot")
            goal_foot = carrying_foot.other
        prechecked = start == goal
        scale = (1.0 if self.cost == "inching" else self._longest_step(start_foot, carrying_foot)) / weight
        index = g.index(self._pad)
        nodes, face = index.nodes, index.face
        goal_id, goal_half = index.id(goal), _half_centre(goal)
        blocked_ids = [index.id(f) for f in blocked if f in g]
        if blocked_ids:   # faces other robots stand on are no nodes for this search
            nodes = nodes.copy()
            nodes[blocked_ids] = False
        counter = itertools.count()
        # Search states are (source id, anchor id, anchored foot), ids from the graph's FaceIndex.
        # Heap entries: (f, -g, tie, g, state, parent state, step to check as (anchor, foot, source,
        # target, carry)). Among equal f the deepest state goes first: many footstep orders tie,
        # and this finishes one. Expansion is partial (PEA*, Goldenberg et al. 2014): a state pushes
        # only the successors whose f is within its current f, and goes back on the heap with the
        # next f among the others (entry parent AGAIN, step the f already pushed up to), so most
        # successors, which a consistent heuristic ranks above the goal, are never pushed.
        start_state = (-1 if start_source is None else index.id(start_source), index.id(start), start_foot)
        heap: list = [(face_distance(start, goal) / scale, 0.0, next(counter), 0.0, start_state, None, None)]
        closed: dict = {}
        successors: dict = {}   # state -> its successors (ids, g, f), mover and carry, for AGAIN entries
        expansions = 0
        rejected: dict[str, int] = {}
        field = None      # the distance-field heuristic, once the search is long (FIELD_AFTER)
        unreachable = False
        while heap:
            f_now, _, _, cost, state, parent, step = heapq.heappop(heap)
            if parent is _AGAIN:    # a state expanded before: push its successors up to f_now
                self._push(heap, counter, closed, state, cost, *successors[state], step, f_now)
                continue
            if state in closed:
                continue
            if step is not None:  # lazy check of the step that leads into this state
                prev_q = closed[parent][1].q_engaged if closed[parent][1] is not None else None
                a, base_foot, src, tgt, carry = step
                plan = self.checker.check(StepQuery(face(a), base_foot, None if src < 0 else face(src), face(tgt),
                                                    carry), prev_q)
                if isinstance(plan, str):
                    rejected[plan] = rejected.get(plan, 0) + 1
                    continue
                step = plan
            closed[state] = (parent, step)
            source, anchor, foot = state
            if anchor == goal_id and (goal_foot is None or foot is goal_foot):
                return self._result(start, goal, closed, state, cost, expansions, checks0, hits0, t0)
            expansions += 1
            if expansions > max_expansions:
                break
            if expansions == ENTERABLE_CHECK_AFTER and not prechecked:
                self._require_enterable(goal, carrying_foot, goal_foot, blocked)  # a long search: is the goal isolated?
                prechecked = True
            if expansions == FIELD_AFTER and field is None:  # a long search: start over, better informed
                modes = tuple((_carry(carrying_foot, f.other), f) for f in (Foot.ONE, Foot.TWO))
                field = index.distances_to(goal, self.geometry, modes, unit_steps=self.cost == "steps")
                if math.isinf(field[start_state[1]]):
                    unreachable = True
                    break
                heap = [(field[start_state[1]] * weight, 0.0, next(counter), 0.0, start_state, None, None)]
                closed, successors = {}, {}
                continue
            # the foot that is not anchored swings next, from its own face (or from the air at the start)
            mover = foot.other
            carry = _carry(carrying_foot, mover)
            anchor_face = face(anchor)
            offsets, half, length = index.step_table(self.geometry, carry, foot, anchor_face.direction)
            targets = offsets + (anchor - anchor % 6)
            hits = np.flatnonzero(nodes[targets])
            ids = targets[hits]
            keep = (ids != source) & (ids != anchor)
            hits, ids = hits[keep], ids[keep]
            if not hits.size:
                continue
            if field is None:
                to_goal = np.abs(half[hits] + (_half_centre(anchor_face) - goal_half)).sum(axis=1) / 2.0 / scale
            else:
                to_goal = field[ids] * weight
            step_costs = np.ones(hits.size) if self.cost == "steps" else np.maximum(1.0, length[hits])
            successors[state] = (ids, cost + step_costs, cost + step_costs + to_goal, mover, carry)
            self._push(heap, counter, closed, state, cost, *successors[state], -math.inf, f_now)
        reasons = ", ".join(f"{n} {why}" for why, n in sorted(rejected.items(), key=lambda kv: -kv[1]))
        limit = (f" after {max_expansions} expansions" if expansions > max_expansions
                 else " (none, even with every step in reach allowed)" if unreachable else "")
        raise NoPathError(f"no path from {start} to {goal}{limit}: {expansions} stances explored"
                          + (f"; steps rejected: {reasons}" if reasons else "; no step leads on"))

    @staticmethod
    def _push(heap, counter, closed, state, cost, targets, g, f, mover, carry, above: float, upto: float) -> None:
        """Push ``state``'s successors whose f is in (``above``, ``upto``], and ``state`` again at
        the least f beyond (partial expansion, `_search`)."""
        tol = 1e-7    # block sides: f values that differ by rounding alone are one f
        later = f > upto + tol
        now = ~later if above == -math.inf else ~later & (f > above + tol)
        source, anchor, foot = state
        for i in np.flatnonzero(now).tolist():
            target = int(targets[i])
            nxt = (anchor, target, mover)
            if nxt not in closed:
                g2 = float(g[i])
                heapq.heappush(heap, (float(f[i]), -g2, next(counter), g2, nxt, state,
                                      (anchor, foot, source, target, carry)))
        if later.any() and math.isfinite(again := float(f[later].min())):
            heapq.heappush(heap, (again, -cost, next(counter), cost, state, _AGAIN, upto))

    def _require_enterable(self, goal: Face, carrying_foot: Foot | None, goal_foot: Foot | None,
                           blocked: frozenset[Face]) -> None:
        """Fail fast when no face can step onto ``goal`` (with ``goal_foot``, if given): the last
        step's checks, tried from every face in reach of it (the step relation is symmetric: anchor
        and tip swap, and so does a block). Those checks are of the goal's poses alone, which do not
        depend on the pose the step starts from, so a refusal here is exact."""
        reasons: dict[str, int] = {}
        for foot in (Foot.ONE, Foot.TWO) if goal_foot is None else (goal_foot.other,):
            carry = _carry(carrying_foot, foot.other)
            back = {Carry.TIP: Carry.BASE, Carry.BASE: Carry.TIP}.get(carry, carry)
            for face in self.graph.steps(goal, self.geometry, base_foot=foot.other, carrying=back):
                if face in blocked:
                    continue
                plan = self.checker.check(StepQuery(face, foot, None, goal, carry), None)
                if not isinstance(plan, str):
                    return
                reasons[plan] = reasons.get(plan, 0) + 1
        why = ", ".join(f"{n} {r}" for r, n in sorted(reasons.items(), key=lambda kv: -kv[1])) or "none in reach"
        raise NoPathError(f"no path to {goal}: no face can step onto it ({why})")

    def _result(self, start, goal, closed, state, cost, expansions, checks0, hits0, t0) -> FacePath:
        steps = []
        while True:
            parent, step = closed[state]
            if step is None:
                break
            steps.append(step)
            state = parent
        return FacePath(start, goal, tuple(reversed(steps)), cost, expansions,
                        self.checker.checks - checks0, self.checker.cache_hits - hits0, time.perf_counter() - t0)

    def _longest_step(self, start_foot: Foot, carrying_foot: Foot | None) -> float:
        longest = 1.0
        for foot in (Foot.ONE, Foot.TWO):
            for d in {f.direction for f in self.graph.faces}:
                anchor = Face((0, 0, 0), d)
                for delta, dd in _step_offsets(self.geometry, _carry(carrying_foot, foot.other), foot, d):
                    longest = max(longest, face_distance(anchor, Face(delta, dd)))
        return longest


def _carry(carrying_foot: Foot | None, mover: Foot) -> Carry:
    """Where the block is during a step in which ``mover`` swings."""
    if carrying_foot is None:
        return Carry.NONE
    return Carry.TIP if carrying_foot is mover else Carry.BASE
