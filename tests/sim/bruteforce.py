"""The exact optimum makespan of a tiny abstract SMAC build, by exhaustive search (for `test_bounds`).

Independent of `smac_opt.sim.bounds` (it shares only the lattice and the kinematics' frame
change `to_relative`). The model keeps the executor's rules that the bound's proof names and
drops the rest, so it allows every run the executor allows (its optimum is at most any
simulated makespan) and the bound must never exceed its optimum:

* time runs in whole ticks (every duration an integer);
* a robot stands on a face of the floor or of a blueprint cell (built or not, exposed or not),
  one foot docked and one free, or both docked after a step; robots may share a face and pass
  through each other;
* actions: a step to a face the relation allows (``carry`` holding a block, ``empty`` not):
  ``step_s``, less ``disengage_s`` if the moving foot starts free, then both feet are docked (a
  lift-off, ``disengage_s``, would free a foot again: it never pays, since it and the cheaper
  step after it take a step's time, so the search leaves it out); a pick (``engage_s + disengage_s``) of a loose block
  whose cell's top face the ``pick`` relation reaches (the block is reserved at the start and
  taken at the end); a placement (same time) into an empty cell, against a face looking into
  it that the ``place`` relation reaches and that is the ground's (z < 0) or a placed block's:
  for good into a blueprint cell, or loose (a hand-off); an Update: ``2 hop_latency_s`` per
  Manhattan hop to the nearest home block, once at the start and after every pick, at the
  robot's stance, before anything else;
* each feed's operator sets a block down on its cell ``(x, y, 0)`` when it is empty, no sooner
  than ``feed_interval_s`` after the start and after the last one there; as many blocks are fed
  in all as there are blueprint cells (the executor feeds the plan's), from any feeds;
* the makespan is when the last blueprint cell is placed.

The search is A* over decision points: the lowest robot free now chooses an action, or
waits until the next event (an action ends, an operator feeds); actions start at those
moments only, which loses no schedule's makespan (an action that could start at some time
could start at the last event before it). States are time-invariant (times kept as time
left), the robots sorted (they are alike), sets of cells bit masks; the A* estimate is the
placements and picks still to do, shared among the robots. An Update is done at once (it
needs nothing, so waiting first never helps).
"""

from __future__ import annotations

import heapq
import math
from dataclasses import dataclass

from smac_opt.kinematics.docking import Dock
from smac_opt.kinematics.reachability import RelativeFace, to_relative
from smac_opt.lattice import DIRECTIONS, Direction, Face


@dataclass(frozen=True)
class Rules:
    """Relative faces (canonical frame: anchor +z face of (0, 0, 0)) an anchored robot reaches."""

    pick: frozenset
    place: frozenset
    carry: frozenset
    empty: frozenset


def top_rules(step: int = 1, pick: int = 1, place: int = 1, rise: int = 1) -> Rules:
    """A robot that only docks on (and grips) top faces: every +z face within ``r`` columns
    (Manhattan) and ``rise`` layers of the anchor's top face, per relation."""
    def within(r: int) -> frozenset:
        return frozenset(RelativeFace((x, y, z), Direction.PZ) for x in range(-r, r + 1) for y in range(-r, r + 1)
                         for z in range(-rise, rise + 1) if abs(x) + abs(y) <= r and (x, y, z) != (0, 0, 0))
    return Rules(pick=within(pick), place=within(place), carry=within(step), empty=within(step))


def cube_rules(step: int = 1, pick: int = 1, place: int = 1, *, norm: int = 0) -> Rules:
    """Every relative face within ``r`` cells of the anchor's cell, per relation: on each axis
    (``norm`` 0), or in Manhattan distance (``norm`` 1)."""
    def within(r: int) -> frozenset:
        return frozenset(RelativeFace((x, y, z), d) for x in range(-r, r + 1) for y in range(-r, r + 1)
                         for z in range(-r, r + 1) for d in DIRECTIONS
                         if not ((x, y, z) == (0, 0, 0) and d is Direction.PZ)
                         and (norm == 0 or abs(x) + abs(y) + abs(z) <= r))
    return Rules(pick=within(pick), place=within(place), carry=within(step), empty=within(step))


stats: dict = {}
IDLE, WAIT, STEP, UPDATE, PICK, PLACE, HANDOFF = range(7)
GRIPS = (PICK, PLACE, HANDOFF)


def optimum(cells, site, config, rules: Rules, *, max_states: int = 400_000) -> int | None:
    """The least makespan (s) of the model, or None if it cannot be built."""
    e, d, step_s = int(config.engage_s), int(config.disengage_s), int(config.step_s)
    h, interval, two_hops = e + d, int(config.feed_interval_s), 2 * config.network.hop_latency_s
    assert (e, d, step_s, interval) == (config.engage_s, config.disengage_s, config.step_s, config.feed_interval_s)
    assert step_s - d >= 1 and h >= 1, "every action takes time"
    blueprint = sorted({tuple(c) for c in cells})
    stances = sorted({Face((x, y, -1), Direction.PZ) for x, y in site.floor.columns()}
                     | {Face(c, k) for c in blueprint for k in DIRECTIONS if not (k is Direction.NZ and c[2] == 0)})
    index = {f: i for i, f in enumerate(stances)}

    def update(f: Face) -> int:
        u = two_hops * min(sum(abs(a - b) for a, b in zip(f.cell, home)) for home in site.homes)
        assert u == int(u)
        return int(u)

    def rel(anchor: Face, face: Face) -> RelativeFace:
        r = to_relative(face, Dock(anchor, 0))
        return RelativeFace(tuple(int(v) for v in r.offset), r.direction)

    span = 1 + max(max(abs(v) for v in r.offset) for rs in (rules.pick, rules.place) for r in rs)
    steps, pick_cells, place_cells = [], [], []
    for a in stances:
        steps.append((tuple(index[f] for f in stances if rel(a, f) in rules.empty),
                      tuple(index[f] for f in stances if rel(a, f) in rules.carry)))
        ax, ay, az = a.cell
        box = [(ax + i, ay + j, az + k) for i in range(-span, span + 1) for j in range(-span, span + 1)
               for k in range(-span, span + 1)]
        pick_cells.append([c for c in box if rel(a, Face(c, Direction.PZ)) in rules.pick])
        place_cells.append([(c, tuple(_step(c, k.opposite) for k in DIRECTIONS
                                      if rel(a, Face(_step(c, k.opposite), k)) in rules.place))
                            for c in box])
    feeds = [(x, y, 0) for x, y in site.feeds]
    place_cells = [[(c, on) for c, on in cs if on] for cs in place_cells]
    universe = sorted(set(blueprint) | set(feeds) | {c for cs in place_cells for c, _ in cs})
    bit = {c: 1 << i for i, c in enumerate(universe)}
    picks = [sum(bit[c] for c in cs if c in bit) for cs in pick_cells]

    def against(on) -> int | None:
        """The blocks one of which must be placed to set a block against them (0: the ground will do)."""
        if any(a[2] < 0 for a in on):
            return 0
        need = sum(bit[a] for a in on if a in bit and a in set(blueprint))
        return need or None

    places = [tuple((bit[c], need) for c, on in cs if (need := against(on)) is not None) for cs in place_cells]
    todo = sum(bit[c] for c in blueprint)
    ups = [update(f) for f in stances]
    world = _World(todo, [bit[c] for c in feeds], interval, ups, h)

    # a robot: (stance, free foot, holding, needs an Update, mode, cell bit or stance, time left)
    robots = tuple(sorted((index[f], 1, 0, int(ups[index[f]] > 0), IDLE, 0, 0) for f in site.robot_starts))
    first = world.settle(robots, 0, 0, (len(blueprint), *(interval for _ in feeds)))
    best = {first: 0}
    heap = [(world.rest(first), 0, 0, first)]
    serial = 1
    while heap:
        _, t0, _, state = heapq.heappop(heap)
        if best.get(state, math.inf) < t0:
            continue
        if state == "done":
            stats["states"] = len(best)
            return t0
        robots, loose, placed, cool = state
        k = next(i for i, r in enumerate(robots) if r[4] == IDLE)
        s, free, holding, needs, *_ = robots[k]
        busy = 0
        for r in robots:
            if r[4] in GRIPS:
                busy |= r[5]
        if needs:
            opts = [(UPDATE, 0, ups[s])]
        else:
            opts = [(WAIT, 0, 0)]
            opts += [(STEP, t, step_s - d if free else step_s) for t in steps[s][holding]]
            if not holding:
                free_blocks = picks[s] & loose & ~busy
                opts += [(PICK, b, h) for b in _bits(free_blocks)]
            else:
                for b, need in places[s]:
                    if b & (loose | placed | busy) or (need and not need & placed):
                        continue
                    opts.append((HANDOFF, b, h))
                    if b & todo:
                        opts.append((PLACE, b, h))
        for mode, arg, dur in opts:
            r2 = list(robots)
            r2[k] = (s, free, holding, needs, mode, arg, dur)
            out = world.advance(r2, loose & ~arg if mode == PICK else loose, placed, cool)
            if out is None:
                continue
            dt, nxt = out
            if best.get(nxt, math.inf) <= t0 + dt:
                continue
            best[nxt] = t0 + dt
            heapq.heappush(heap, (t0 + dt + world.rest(nxt), t0 + dt, serial, nxt))
            serial += 1
        if len(best) > max_states:
            raise RuntimeError("instance too large for the exhaustive search")
    stats["states"] = len(best)
    return None


def _bits(mask: int):
    while mask:
        low = mask & -mask
        yield low
        mask ^= low


def _step(c, k: Direction):
    v = k.vector
    return (c[0] + v[0], c[1] + v[1], c[2] + v[2])


class _World:
    """Moves the clock from one decision to the next: actions end, operators feed, waiters wake."""

    def __init__(self, todo, feeds, interval, ups, h):
        self.todo, self.feeds, self.interval, self.ups, self.h = todo, feeds, interval, ups, h

    def settle(self, robots, loose, placed, cool):
        """Feed where an operator may now (``cool``: blocks still to feed, then each feed's time
        until it may feed again)."""
        busy = 0
        for r in robots:
            if r[4] in GRIPS:
                busy |= r[5]
        cool = list(cool)
        for k, b in enumerate(self.feeds, start=1):
            if cool[0] > 0 and cool[k] == 0 and not b & (loose | placed | busy):
                loose |= b
                cool[k] = self.interval
                cool[0] -= 1
        return tuple(sorted(robots)), loose, placed, tuple(cool)

    def rest(self, state) -> int:
        """A* estimate, never above the time still needed: every unplaced cell still needs its
        placement, and its pick unless a robot holds its block, shared among the robots."""
        if state == "done":
            return 0
        robots, loose, placed, cool = state
        unplaced = bin(self.todo & ~placed).count("1")
        held = sum(1 for r in robots if r[2] and r[4] != PLACE)
        placing = [r[6] for r in robots if r[4] == PLACE]
        work = (unplaced - len(placing)) * 2 * self.h - held * self.h + sum(placing)
        return max(0, -(-work // len(robots)))

    def advance(self, robots, loose, placed, cool):
        """(time passed, the next decision state or "done"), or None when nothing can happen."""
        elapsed = 0
        while not any(r[4] == IDLE for r in robots):
            busy = 0
            for r in robots:
                if r[4] in GRIPS:
                    busy |= r[5]
            waits = [r[6] for r in robots if r[4] != WAIT]
            waits += [cool[k] for k, b in enumerate(self.feeds, start=1)
                      if cool[0] > 0 and cool[k] > 0 and not b & (loose | placed | busy)]
            if not waits:
                return None
            dt = min(waits)
            elapsed += dt
            cool = (cool[0], *(max(0, c - dt) for c in cool[1:]))
            out = []
            for s, free, holding, needs, mode, arg, left in robots:
                if mode == WAIT:
                    out.append((s, free, holding, needs, IDLE, 0, 0))   # an event: it wakes
                    continue
                left -= dt
                if left > 0:
                    out.append((s, free, holding, needs, mode, arg, left))
                    continue
                if mode == STEP:
                    s, free = arg, 0
                elif mode == UPDATE:
                    needs = 0
                elif mode == PICK:
                    holding, needs = 1, int(self.ups[s] > 0)
                elif mode == PLACE:
                    holding = 0
                    placed |= arg
                elif mode == HANDOFF:
                    holding = 0
                    loose |= arg
                out.append((s, free, holding, needs, IDLE, 0, 0))
            if not self.todo & ~placed:
                return elapsed, "done"
            robots, loose, placed, cool = self.settle(out, loose, placed, cool)
        return elapsed, self.settle(robots, loose, placed, cool)
