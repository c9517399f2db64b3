"""Executing a `ConstructionPlan` with smart blocks and inchworms in simulated time (paper §IV-§V).

SimPy drives one process per robot and one per feed for the operator. A
robot runs its tasks in plan order; each task is a behaviour-tree pass
(`behaviour`):

* **Update**: ask the nearest home block for the structure's state: a query and its
  reply over the block network (hop latency, lost messages resent);
* **Wait**: until the task can start: its block lying where the task picks
  it, the cells it attaches to and stands on built, the cell it fills empty
  and not under another robot's foot, the stance free of other robots;
* **Move**: Face* footsteps to the stance on the structure as it stands now
  (placed and loose blocks, other robots' feet), taken one step at a time:
  each step docks on a face no other foot holds, or the walk is planned
  again. Time per step: the paper's 40 s, or the planned OMPL motion plus
  the gripper's 20 s engage and 10 s disengage; a foot that starts free has
  nothing to disengage. A carrying step may fail (the paper's 80 %) and is
  repeated. A walk ends with the empty foot on the stance; the trailing foot
  then lifts off (one disengage), so the robot works and waits on one foot;
* **Build** / **Ferry**: pick or place (one engage and one disengage), after
  the grip is checked with the real kinematics from the stance. A placed
  block joins the network and announces itself to the home block.

Every block moves through the `BlockLedger`; a move the physical world does
not allow ends the run at once with that reason. The event log starts with
the site and names both feet of every step, so `replay` can check a run
without the executor. A stopped robot's remaining tasks are merged, in plan
order, into the queue of the robot that takes over; a robot waiting for
something an earlier task of that queue provides sets its task aside.

A block that goes offline is found by its neighbours' heartbeats (paper
§III-D). If no block has been set against it, a robot replaces it: it takes
the block out (the reverse of its placement), carries it to a feed, hands it
to the operator, and sets a fresh block in its place; until then nothing is
set against the cell or stood on it. A failed block that has been built
upon, or a floor block, stays, and messages route around it.

A plan built with a scaffold (`planning.scaffold`) ends with its removals:
they start once every block is placed, one after the other in the plan's
order (each was checked to leave everything holding to the floor), and the
neighbours of a removed block report it to the home block.
"""

from __future__ import annotations

import bisect
import dataclasses
import logging
import time
from collections import defaultdict, deque
from dataclasses import dataclass, field

import numpy as np
import simpy

from ..design.geometry import InchwormGeometry
from ..errors import InvalidInputError, NoPathError
from ..kinematics.docking import Foot
from ..lattice import DIRECTIONS, Cell, Direction, Face, manhattan, offset
from ..navigation.navigator import Navigation
from ..navigation.worksite import Worksite, top_face
from ..planning.builder import spanned
from ..planning.plan import ConstructionPlan
from ..planning.tasks import Task
from ..site import Column
from .behaviour import Action, Condition, Selector, Sequence
from .faults import Faults
from .ledger import BlockLedger, LedgerError
from .metrics import SimResult
from .network import BlockNetwork, Led, NetworkConfig

log = logging.getLogger(__name__)

PAPER_STEP_S = 40.0
"""One inching step every 40 s (paper §V-B): ~20 s engaging, ~10 s disengaging, the rest moving."""
TIMINGS = ("paper", "ompl")
BEHAVIOURS = ("Update", "Move", "Wait", "Build", "Ferry")
LOG_VERSION = 1
MAX_DEADLOCK_BREAKS = 1_000
"""Times a run in which every robot waits may ask robots to step aside (`_break_deadlock`)."""
REPAIR_SEQ = -(10**9)
"""Sequence numbers of replacement tasks start here: before every plan task, in the order queued."""


@dataclass(frozen=True)
class SimConfig:
    """Timing of a run (s). ``timing`` "paper" charges ``step_s`` per inching step; "ompl" the planned
    motion plus ``engage_s`` and ``disengage_s``. A pick or a place costs one engage and one disengage.
    The operator sets a block down at each feed every ``feed_interval_s``, or as soon as the spot
    is clear if the last block is still there. A walk that finds no path waits for the site to change
    (or ``retry_wait_s``) and tries again, ``max_retries`` times; a failing carrying step is repeated
    at most ``max_step_attempts`` times."""

    timing: str = "paper"
    step_s: float = PAPER_STEP_S
    engage_s: float = 20.0
    disengage_s: float = 10.0
    feed_interval_s: float = 0.0
    retry_wait_s: float = 60.0
    max_retries: int = 20
    max_step_attempts: int = 50
    network: NetworkConfig = NetworkConfig()
    seed: int = 0

    def __post_init__(self) -> None:
        if self.timing not in TIMINGS:
            raise InvalidInputError(f"unknown timing {self.timing!r}; choose one of {', '.join(TIMINGS)}")
        for name in ("step_s", "engage_s", "disengage_s", "feed_interval_s", "retry_wait_s"):
            if not getattr(self, name) >= 0 or getattr(self, name) == float("inf"):
                raise InvalidInputError(f"{name} must be a finite, non-negative number of seconds")
        if self.step_s < self.disengage_s:
            raise InvalidInputError("step_s must be at least disengage_s")
        if self.max_retries < 0 or self.max_step_attempts < 1:
            raise InvalidInputError("max_retries must be >= 0 and max_step_attempts >= 1")


@dataclass
class Robot:
    """A robot's state during a run: ``face`` is where ``foot`` is docked (its stance); the other
    foot is free, or docked on ``trailing`` during and just after a walk."""

    id: int
    face: Face
    tasks: list[Task]
    foot: Foot = Foot.ONE
    trailing: Face | None = None
    carrying: int | None = None
    carry_foot: Foot | None = None
    alive: bool = True
    stop_requested: bool = False
    seconds: dict = field(default_factory=lambda: {b: 0.0 for b in BEHAVIOURS})
    steps: int = 0
    failed_steps: int = 0
    ferried: int = 0
    waiting_for: str = ""
    awaits: tuple[int, Cell] | None = None   # the block it waits to see set down, and where
    set_down: bool = False            # asked to hand its block back to the operator (`_set_down`)
    stuck: bool = False               # it waits for something another robot or the operator does
    blocked_by: Face | None = None    # the face, another robot's, it waits to have free
    can_give_way: bool = False        # it waits where it may walk aside for a while (`_give_way`)
    give_way: Face | None = None      # asked to step off this face (deadlock breaking)
    keep_off: frozenset = frozenset() # and not to step onto these (another robot's route)
    giving_way: bool = False          # walking aside now: not asked again, no waiting for holes
    task: Task | None = None
    done: bool = False
    wake: simpy.Event | None = None

    @property
    def free_foot(self) -> Foot:
        return self.foot.other

    def at(self, stance: Face) -> bool:
        """Docked on ``stance`` with the foot that can work: the empty one when carrying."""
        return self.face == stance and (self.carrying is None or self.foot is not self.carry_foot)


class Simulation:
    """One run of ``plan``; call `run`."""

    def __init__(self, plan: ConstructionPlan, geometry: InchwormGeometry | None = None, *,
                 config: SimConfig = SimConfig(), faults: Faults = Faults()):
        self.plan, self.config, self.faults = plan, config, faults
        self.env = simpy.Environment()
        self.rng = np.random.default_rng(config.seed)
        site = plan.site
        self.work = Worksite(site.floor, geometry, seed=config.seed, max_expansions=20_000)
        self.geometry = self.work.geometry
        floor = [(x, y, -1) for x, y in site.floor.columns()]
        self.network = BlockNetwork.from_cells(floor, self.env, config.network)
        self.home = site.homes[0]
        self.robots = [Robot(i, f, []) for i, f in enumerate(site.robot_starts)]
        self.tasks = plan.tasks()  # in plan order; sorted once
        self._fed_by = {t.block: t for t in self.tasks if t.kind == "pick" and t.purpose == "feed"}
        self._queues: dict[Column, deque] = defaultdict(deque)   # the operator's blocks per feed, in order
        for t in self._fed_by.values():
            self._queues[t.cell[:2]].append((t.block, t.cell))
        self._feeding: set[Column] = set()
        for t in self.tasks:
            self.robots[t.robot].tasks.append(t)
        self.docked: dict[Face, int] = {r.face: r.id for r in self.robots}
        self.filling: set[Cell] = set()           # cells a robot is setting a block into right now
        self.ledger = BlockLedger()
        self.placed_at: dict[Cell, float] = {}
        removals = [t for t in plan.scaffold.tasks if t.purpose == "remove"] if plan.scaffold else []
        self.scaffold = [t.cell for t in removals]                    # in removal order
        # one removal after the other, each once the block before is back at its feed: the plan's
        # walk there was checked with the next block still standing (it may be the way down)
        returned = {t.block: t.seq for t in plan.scaffold.tasks if t.purpose == "return"} if removals else {}
        self._removal_before = {b.seq: returned.get(a.block, a.seq) for a, b in zip(removals, removals[1:])}
        builds = [t.cell for t in self.tasks if t.kind == "place" and t.purpose == "build"]
        self._builds_left = len(builds)
        self.blueprint = [c for c in builds if c not in set(self.scaffold)] if removals else builds  # at the end
        self.required = len(self.blueprint)
        self.violations: list[str] = []
        self.events: list[dict] = []
        self._signals: dict = {}
        self._change = self.env.event()
        self.failure: str | None = None
        self.nav_wall_s = 0.0
        self.finished_at = 0.0
        self._round_of, self._round_builds = _rounds(plan, self.tasks)
        self._before = _earlier_on_same_cells(self.tasks)
        self._round_placed: dict[int, int] = defaultdict(int)
        self._progress = None
        self._placement: dict[Cell, Task] = {}           # each placed cell's placement, with its real stance
        self._attached_on: dict[Cell, set[Cell]] = defaultdict(set)   # cell -> cells set against it
        self._picking: set[Cell] = set()                 # cells a robot is taking a loose block from now
        self.removing: set[Cell] = set()                 # cells whose (failed) block is being taken out now
        self._holes: set[Cell] = set()                   # cells taken out, their fresh block not set yet
        self._repairing: Cell | None = None              # the failed block being replaced now
        self._waiting_repairs: deque[Cell] = deque()     # failed blocks found meanwhile, in order
        self._asked: set[tuple[int, Face]] = set()       # robots asked to give way since the last placement
        self._watching, self._breaks = False, 0
        self._fresh: dict[int, int] = {}                 # failed block -> the block that replaces it
        self._fed_again: set[int] = set()                # blocks handed back to be fed again (`_set_down`)
        self._held_until: dict[int, int] = {}            # a pick of such a block -> the task it waits for
        self._next_block = 1 + max((t.block for t in self.tasks if t.block is not None), default=-1)
        self._repair_seq = REPAIR_SEQ

    # ---- signals: one SimPy event per fact, made on first use ----------------------------------------
    def signal(self, key) -> simpy.Event:
        if key not in self._signals:
            self._signals[key] = self.env.event()
        return self._signals[key]

    def fire(self, key) -> None:
        ev = self.signal(key)
        if not ev.triggered:
            ev.succeed()

    def _changed(self) -> None:
        """Something on the site changed (a block or a foot moved): wake walks that found no path."""
        ev, self._change = self._change, self.env.event()
        ev.succeed()

    def log(self, robot: int | None, event: str, **data) -> None:
        self.events.append({"t": round(self.env.now, 6), "robot": robot, "event": event, **data})

    def _header(self) -> None:
        site, c = self.plan.site, self.config
        self.log(None, "site", version=LOG_VERSION, floor=[site.floor.x0, site.floor.y0, site.floor.x1, site.floor.y1],
                 feeds=[list(f) for f in site.feeds], homes=[list(h) for h in site.homes],
                 blueprint=[list(cell) for cell in self.blueprint],
                 **({"scaffold": [list(cell) for cell in self.scaffold]} if self.scaffold else {}),
                 robots=[{"id": r.id, "anchor": str(r.face), "anchor_foot": int(r.foot)} for r in self.robots],
                 geometry=_jsonable(dataclasses.asdict(self.geometry)),
                 timing={"mode": c.timing, "step_s": c.step_s, "engage_s": c.engage_s, "disengage_s": c.disengage_s})

    # ---- the run -----------------------------------------------------------------------------------
    def run(self, progress=None) -> SimResult:
        """Simulate to the end. ``progress(placed, required)`` is called after each placement."""
        self._progress = progress
        wall = time.perf_counter()
        self._header()
        for col in self._queues:
            self.env.process(self._feed(col))
        for robot in self.robots:
            self.env.process(self._robot(robot))
        for robot_id, at in self.faults.robot_stops:
            self.env.process(self._stop_robot(robot_id, at))
        for cell, at in self.faults.block_offline:
            self.env.process(self._block_offline(cell, at))
        try:
            self.env.run()
            # nothing left to happen while robots still wait: a wait-for cycle. Break it: a robot
            # takes the block lying where it waits, or hands its own back, or one steps aside
            while self.failure is None and not all(r.done for r in self.robots if r.alive) \
                    and self._breaks < MAX_DEADLOCK_BREAKS \
                    and (self._take_instead() or self._set_down() or self._break_deadlock()):
                self._breaks += 1
                self.env.run()
        except LedgerError as exc:
            self.failure = f"t={self.env.now:.1f} s: {exc}"
        if self.failure is None and not all(r.done for r in self.robots if r.alive):
            stuck = "; ".join(f"robot {r.id} at task {r.task.seq if r.task else '-'} waits for {r.waiting_for}"
                              for r in self.robots if r.alive and not r.done)
            self.failure = f"deadlock: {stuck}"
        if self.failure is None:
            self.violations.extend(self.ledger.problems(self.blueprint))
            if self.violations:
                self.failure = self.violations[0]
        return SimResult.collect(self, time.perf_counter() - wall)

    def _feed(self, col: Column):
        """The operator (paper §V, a virtual operator) sets a block down at the feed every
        ``feed_interval_s``; while the spot is taken, it waits and then sets the next one at once.
        A block taken back from a stopped robot goes to the front of the queue (`_refeed`)."""
        self._feeding.add(col)
        queue, due = self._queues[col], self.config.feed_interval_s
        while queue:
            yield self.env.timeout(max(0.0, due - self.env.now))
            yield from self._until_settable(queue[0][1], f"feed {col}")
            b, cell = queue.popleft()
            self.ledger.fed(b, cell)
            self.work.add(cell, loose=True, block=b)
            self.fire(("lies", b, cell))
            self._changed()
            self.log(None, "fed", block=b, cell=list(cell))
            feed_block = (col[0], col[1], -1)  # the floor block under the feed tells everyone
            if feed_block in self.network.graph:
                self.network.announce(feed_block, self.home)
            due = self.env.now + self.config.feed_interval_s
            yield self.signal(("taken", b, cell))
        self._feeding.discard(col)

    def _until_settable(self, cell: Cell, who: str, robot: Robot | None = None):
        """Wait until ``cell`` holds no block and no foot is docked on a face looking into it."""
        while True:
            b = self.ledger.occupant(cell)
            if b is not None:
                if cell in self.ledger.placed:
                    raise LedgerError(f"{who} sets a block into {list(cell)}, where block {b} is placed")
                if robot is None:
                    yield self.signal(("taken", b, cell))
                else:
                    robot.waiting_for = f"cell {list(cell)} to be cleared of block {b}"
                    yield from self._waiting(robot, self.signal(("taken", b, cell)), give_way=False)
                continue
            under = [f for f in self._faces_into(cell) if f in self.docked and self.docked[f] != getattr(robot, "id", -1)]
            if under:
                if robot is None:
                    yield self._change
                else:
                    robot.waiting_for = f"robot {self.docked[under[0]]} to leave {under[0]}"
                    self._finished_makes_way(under[0])
                    yield from self._waiting(robot, self._change, blocked_by=under[0], give_way=False)
                continue
            return

    @staticmethod
    def _faces_into(cell: Cell) -> list[Face]:
        return [Face(offset(cell, d), d.opposite) for d in DIRECTIONS]

    # ---- a robot -----------------------------------------------------------------------------------
    def _robot(self, robot: Robot):
        tree = Sequence("task", [
            Action("Update", self._update, "Update"),
            Selector("ready", [Condition("ready", self._ready), Action("Wait", self._wait, "Wait")]),
            Selector("at stance", [Condition("at stance", lambda ctx: ctx.robot.at(ctx.robot.task.stance)),
                                   Action("Move", self._move, self._moving_behaviour)]),
            Action("Work", self._work, self._task_behaviour),
        ])
        while robot.tasks:
            if robot.stop_requested:
                self._retire(robot)
                return
            robot.task = robot.tasks.pop(self._next_task(robot))
            ctx = _Ctx(self, robot)
            ok = yield from tree.run(ctx)
            if ok:
                self.fire(("task done", robot.task.seq))
            if ctx.set_aside:  # an earlier task was merged in: do it first
                bisect.insort(robot.tasks, robot.task, key=lambda t: t.seq)
                continue
            if not ok:
                self.failure = self.failure or f"robot {robot.id} failed task {robot.task.seq}: {robot.waiting_for}"
                return
        robot.done, robot.task = True, None      # (a finished make-way walk must not look under way)
        self.finished_at = max(self.finished_at, self.env.now)
        self.log(robot.id, "done")

    def _next_task(self, robot: Robot) -> int:
        """Index of the task to do next: the first in plan order, but a robot holding a block first
        sets it down (tasks merged in from a stopped robot may come earlier in plan order), and the
        pick of a block handed back (`_set_down`) waits for the task it was handed back for."""
        if robot.carrying is not None:
            for k, t in enumerate(robot.tasks):
                if t.kind == "place" and t.block == robot.carrying:
                    return k
        own = {t.seq for t in robot.tasks}
        return next((k for k, t in enumerate(robot.tasks) if self._held_until.get(t.seq) not in own), 0)

    def _task_behaviour(self, ctx) -> str:
        t = ctx.robot.task
        if t.kind == "move":
            return "Move"
        return "Ferry" if t.purpose == "handoff" else "Build"

    def _moving_behaviour(self, ctx) -> str:
        r = ctx.robot
        if r.carrying is None:
            return "Move"
        return "Ferry" if r.task.purpose == "handoff" else "Build"

    def _update(self, ctx):
        """Query the nearest home block (fewest hops; with several feeds there is one under each)
        from the block under the robot's anchored foot and wait for the reply. With no route (that
        block, or every way to a home, offline) the robot goes on with the task it has, without the
        update."""
        r = ctx.robot
        hops, home = min(((h, home) for home in self.plan.site.homes
                          if (h := self.network.hops_from(home, r.face.cell)) is not None), default=(None, None))
        if hops is None:
            self.log(r.id, "no-update", block=list(r.face.cell), why="no network route to the home block")
            return True
        latency, sends = 0.0, []
        for _ in range(2 * hops):  # query there, reply back, one hop at a time; a lost message is resent
            tries = 1 if self.faults.message_loss == 0 else int(self.rng.geometric(1 - self.faults.message_loss))
            latency += tries * self.config.network.hop_latency_s
            sends.append(tries)
        self.network.route(r.face.cell, home, sends)
        yield self.env.timeout(latency)
        return True

    def _requirements(self, t: Task) -> list:
        need = [("task done", s) for s in self._before.get(t.seq, ())]
        k = self._round_of.get(t.seq, 0)
        if k > 0:  # reactive replanning (paper §IV-A): a round starts when the one before is built
            need.append(("round built", k - 1))
        if t.kind == "pick" and t.purpose != "remove" and t.seq >= 0:  # a replacement's pick waits at the feed
            need.append(("lies", t.block, t.cell))
        if t.purpose == "remove" and t.seq >= 0:    # scaffold: once all is built, one block after the other
            need.append(("built all",))
            if t.seq in self._removal_before:
                need.append(("task done", self._removal_before[t.seq]))
        if t.kind == "place" and t.attach is not None and t.attach.cell[2] >= 0:
            need.append(("placed", t.attach.cell))
        if t.stance.cell[2] >= 0:
            need.append(("placed", t.stance.cell))
        if t.kind == "pick" and t.seq in self._held_until:
            need.append(("task done", self._held_until[t.seq]))
        return need

    def _ready(self, ctx) -> bool:
        t = ctx.robot.task
        return self._stance_free(ctx.robot) and all(self.signal(k).triggered for k in self._requirements(t))

    def _stance_free(self, r: Robot) -> bool:
        """No other robot stands on the task's stance; a replacement's pick or placement stance
        need not be free (the robot may grip from another, or ask the one there to step aside:
        `_move`). Moves, the simulator's make-way included, wait as before."""
        return self.docked.get(r.task.stance, r.id) == r.id or (r.task.seq < 0 and r.task.kind != "move")

    def _wait(self, ctx):
        r, t = ctx.robot, ctx.robot.task
        while (key := next((k for k in self._requirements(r.task) if not self.signal(k).triggered), None)):
            # r.task, not t: a block it waits for may have been swapped for another (`_swap`)
            r.waiting_for = f"{key[0]} {' '.join(str(list(v)) if isinstance(v, tuple) else str(v) for v in key[1:])}"
            r.awaits = key[1:] if key[0] == "lies" else None
            if r.carrying is None and r.tasks and r.tasks[0].seq < t.seq:
                ctx.set_aside = True
                return False
            r.wake = self.env.event()
            yield from self._waiting(r, self.signal(key) | r.wake)
            r.awaits = None
            if r.set_down:  # hand the block back first (`_set_down`), then come back to this task
                r.set_down, ctx.set_aside = False, True
                return False
        while not self._stance_free(r):
            r.waiting_for = f"face {t.stance} (robot {self.docked[t.stance]} stands there)"
            self._finished_makes_way(t.stance)
            yield from self._waiting(r, self._change, blocked_by=t.stance)
        r.waiting_for = ""
        return True

    def _waiting(self, r: Robot, event, *, blocked_by: Face | None = None, give_way: bool = True):
        """Wait for ``event``; with ``give_way`` the robot may be asked to step aside meanwhile,
        and does so before it goes on. When every working robot waits while a failed block is
        being replaced (work out of plan order), `_watch` looks for a robot to ask."""
        r.stuck, r.blocked_by, r.can_give_way = True, blocked_by, give_way and not r.giving_way
        if self._repairing is not None and not self._watching and \
                all(o.stuck for o in self.robots if o.alive and not o.done):
            self._watching = True
            self.env.process(self._watch())
        yield event
        r.stuck, r.blocked_by, r.can_give_way = False, None, False
        if r.give_way is not None:
            yield from self._give_way(r)

    def _watch(self):
        """Once the events of this instant are done, break a wait-for cycle if every working robot
        still waits (`_break_deadlock`), at most ``MAX_DEADLOCK_BREAKS`` times in a run."""
        yield self.env.timeout(0)
        self._watching = False
        if all(o.stuck for o in self.robots if o.alive and not o.done) and self._breaks < MAX_DEADLOCK_BREAKS:
            self._breaks += self._break_deadlock()

    def _give_way(self, r: Robot):
        """Step off ``r.give_way`` to the nearest free finished column top, holding a block or not."""
        face, r.give_way = r.give_way, None
        spot = self._aside(r, {face} | r.keep_off)
        r.keep_off = frozenset()
        if spot is not None and r.face == face:
            self.log(r.id, "give-way", to=str(spot), frees=str(face))
            r.giving_way = True
            yield from self._walk_to(r, spot, max_retries=1)
            r.giving_way = False

    def _break_deadlock(self) -> bool:
        """Every robot waits: ask each robot that stands on a face another waits for, and waits
        where it may walk, to step off it; if none can be asked (or all were, since the last
        placement), ask the waiting robots themselves, one by one: one may stand in the way of
        the robot it waits for. False if no robot is left to ask (a true deadlock)."""
        working = [r for r in self.robots if r.alive and not r.done]
        asks = [(self.robots[self.docked[r.blocked_by]], r.blocked_by) for r in working if r.blocked_by in self.docked]
        asks = [(o, f) for o, f in asks if o.can_give_way and (o.id, f) not in self._asked]
        if not asks:
            asks = [(r, r.face) for r in working if r.can_give_way and (r.id, r.face) not in self._asked][:1]
        for other, face in asks:
            other.give_way = face
            self._asked.add((other.id, face))
            if other.wake is not None and not other.wake.triggered:
                other.wake.succeed()
        if asks:
            self._changed()
        return bool(asks)

    def _take_instead(self) -> bool:
        """At rest in a wait-for cycle: a robot waiting for its block to be set down where another
        block lies, one no robot is taking, takes that one (blocks are alike until picked); the
        block it waited for goes to the robot that was to take the other (`_swap`). The usual
        case: the block a stopped robot held, fed again ahead of the rest, while the robot at the
        feed waits for the next block and its heir waits for the feed stance."""
        for r in self.robots:
            if r.alive and not r.done and r.awaits is not None and self._take_lying(r, *r.awaits):
                self._changed()
                return True
        return False

    def _take_lying(self, r: Robot, block: int, cell: Cell) -> bool:
        """``r``, waiting for ``block`` at ``cell``, takes the other block lying there instead, if no
        robot is taking it now: the two trade places in every robot's tasks (`_swap`)."""
        lying = self.ledger.loose.get(cell)
        if lying is None or lying == block or cell in self._picking:
            return False
        self._swap(lying, block)
        self.log(r.id, "took-instead", block=lying, of=block, cell=list(cell))
        return True

    def _set_down(self) -> bool:
        """At rest in a wait-for cycle: a robot holding a block for a task that waits on a task in
        its own queue (merged in from a stopped robot; it needs empty hands) hands the block back
        to the operator at the block's feed; the block is fed again, and picked once that task is
        done."""
        for r in self.robots:
            if not (r.alive and not r.done and r.carrying is not None and r.task is not None
                    and r.wake is not None and not r.wake.triggered):
                continue
            own = {t.seq for t in r.tasks}
            waits = [k[1] for k in self._requirements(r.task)
                     if k[0] == "task done" and k[1] in own and not self.signal(k).triggered]
            if not waits:
                continue
            block, feed = r.carrying, self._fed_by[r.carrying]
            back = dataclasses.replace(feed, seq=self._repair_seq, robot=r.id, kind="place", purpose="return",
                                       division=None, travel=0)
            self._repair_seq += 1
            again = dataclasses.replace(feed, robot=r.id)
            self._held_until[again.seq] = max(waits)
            self._fed_again.add(block)
            r.tasks = sorted(r.tasks + [back, again], key=lambda t: t.seq)
            r.set_down = True
            self.log(r.id, "set-down-queued", block=block, waits_for=max(waits))
            r.wake.succeed()
            return True
        return False

    def _undock(self, face: Face | None, robot: Robot) -> None:
        if face is not None and self.docked.get(face) == robot.id:
            del self.docked[face]
            self._changed()

    def _others(self, robot: Robot) -> list[Face]:
        """Faces ``robot`` may not step on: other robots' feet, and `_at_work`."""
        return [f for f, rid in self.docked.items() if rid != robot.id] + self._at_work()

    def _at_work(self) -> list[Face]:
        """Faces of cells being filled and of blocks being taken out: no foot may dock on them."""
        return ([f for cell in self.filling for f in self._faces_into(cell)]
                + [Face(cell, d) for cell in self.removing for d in DIRECTIONS])

    def _walk_here(self, r: Robot, goal: Face, occupied: list[Face]) -> Navigation | None:
        """Face* for ``r`` from where it stands to ``goal`` around ``occupied`` (no motions), or
        None: would the walk plan if only those faces were taken?"""
        try:
            return self.work.walk(r.face, goal, carry_foot=r.carry_foot, start_foot=r.foot,
                                  start_source=r.trailing, occupied=occupied)
        except NoPathError:
            return None

    def _can_dock(self, robot: Robot, face: Face) -> bool:
        return (self.docked.get(face, robot.id) == robot.id and face.facing_cell not in self.filling
                and face.cell not in self.removing and self.work.standable(face))

    def _move(self, ctx):
        r, t = ctx.robot, ctx.robot.task
        taken = not self.work.standable(t.stance) or t.stance in self.docked
        if t.seq < 0 and t.purpose in ("remove", "build") and taken:
            # a replacement's stance, chosen when it was queued, is covered or taken now: grip from
            # another if one is free (a robot standing there may be waiting for this robot's work)
            if (yield from self._regrip(r, t)):
                return True
        return (yield from self._walk_to(r, t.stance))

    def _walk_to(self, r: Robot, goal: Face, max_retries: int | None = None):
        """Walk to ``goal``; on no path (robots or loose blocks in the way), wait for the site to
        change and plan again; a step whose face another foot took meanwhile re-plans the rest."""
        max_retries = self.config.max_retries if max_retries is None else max_retries
        ompl = self.config.timing == "ompl"
        retries, pending = 0, None      # pending: the planned step a broken-off walk stopped before
        while not r.at(goal):
            if goal.cell[2] >= 0 and not self.signal(("placed", goal.cell)).triggered:
                r.waiting_for = f"block {list(goal.cell)}, being replaced, to stand on"
                yield from self._waiting(r, self.signal(("placed", goal.cell)))
                continue
            holder = self.docked.get(goal, r.id)
            if holder != r.id:  # wait for the robot on the stance to leave (a finished one makes way)
                r.waiting_for = f"face {goal} (robot {holder} stands there)"
                other = self.robots[holder]
                if not self._finished_makes_way(goal) and other.task is not None \
                        and other.task.stance == r.face and r.id < holder:
                    # each wants the other's face: the lower id steps aside and lets it by
                    spot = self._aside(r, {goal})
                    if spot is not None:
                        self.log(r.id, "step-aside", to=str(spot), lets=holder)
                        yield from self._walk_to(r, spot, max_retries=1)
                        continue
                yield from self._waiting(r, self._change, blocked_by=goal)
                continue
            try:
                nav = self.work.walk(r.face, goal, carry_foot=r.carry_foot, start_foot=r.foot,
                                     start_source=r.trailing, occupied=self._others(r), motions=ompl)
            except NoPathError as exc:
                if pending is not None and pending[0].anchor == r.face and pending[0].source == r.trailing \
                        and pending[0].target in self.work.graph:
                    # mid-walk, the only way on is the step planned before: wait until it is free
                    # (a face that is gone, a scaffold block taken out, is not waited for)
                    r.waiting_for = f"face {pending[0].target} for the next step"
                    while not self._can_dock(r, pending[0].target):
                        yield self._change
                    yield from self._step(r, *pending)
                    pending = None
                    continue
                if r.trailing is not None and self._anchor_trailing(r, goal):
                    continue    # both feet docked: the foot that came last lifts next instead
                r.waiting_for = f"a path to {goal} ({exc})"
                if retries < max_retries and self._clear_route(r, goal):
                    retries += 1
                    yield self._change | self.env.timeout(self.config.retry_wait_s)
                    continue
                if self._repairing is not None:   # out of plan: robots that have finished may be in the way
                    for other in self.robots:
                        if other.alive and other.done and other.face.cell[2] >= 0:
                            self._park(other)
                own = r.task.cell if r.task is not None and r.task.seq < 0 else None   # a replacement's own
                holes = [self.signal(("placed", c)) for c in sorted(self._holes - {own})]
                if holes and not r.giving_way:
                    # a failed block is out of the structure: the way may pass there once it is back
                    self.log(r.id, "no-path", goal=str(goal), attempt=retries, waits_for="a replaced block")
                    yield from self._waiting(r, self.env.any_of(holes) | self._change)
                    continue
                retries += not self._busy_in_the_way(r, goal)   # robots at work move on: no retry used
                self.log(r.id, "no-path", goal=str(goal), attempt=retries)
                if retries > max_retries:
                    return False
                yield self._change | self.env.timeout(self.config.retry_wait_s)
                continue
            self.nav_wall_s += nav.wall_s
            motions = nav.motions if ompl else [None] * nav.path.inching
            pending = None
            for step, motion in zip(nav.path.steps, motions):
                if not (yield from self._until_dockable(r, step.target)):
                    pending = (step, motion)
                    break  # a block covers the face now, or its robot stays: plan again from here
                yield from self._step(r, step, motion)
            self.log(r.id, "moved", to=str(r.face), steps=nav.path.inching)
        yield from self._lift_trailing(r)
        return True

    def _anchor_trailing(self, r: Robot, goal: Face) -> bool:
        """Mid-walk, with both feet docked and no walk on that lifts the trailing foot: if one
        lifts the other (the foot that docked last), the trailing foot becomes the anchor (no
        motion, no time) and True; the walk is then planned again from there."""
        try:
            self.work.walk(r.trailing, goal, carry_foot=r.carry_foot, start_foot=r.foot.other,
                           start_source=r.face, occupied=self._others(r), motions=False)
        except NoPathError:
            return False
        r.face, r.trailing, r.foot = r.trailing, r.face, r.foot.other
        return True

    def _grip(self, stance: Face, t: Task, foot: Foot = Foot.ONE) -> str | None:
        """Why a robot anchored on ``stance`` by ``foot`` cannot do ``t``'s pick or placement, or None."""
        if t.purpose == "remove":
            return self.work.removal(stance, t.cell, t.attach, foot=foot)
        if t.kind == "place":
            return self.work.grip(stance, t.attach, holding=True, foot=foot)
        return self.work.grip(stance, top_face(t.cell), holding=False, foot=foot)

    def _regrip(self, r: Robot, t: Task):
        """The planned stance no longer grips (blocks placed since, out of plan order, are in the
        way): walk to the nearest other top face that does, if one can be reached. True on success."""
        fl, (tx, ty, _) = self.plan.site.floor, t.cell
        spots = sorted((max(abs(x - tx), abs(y - ty)), abs(x - tx) + abs(y - ty), x, y)
                       for x in range(tx - 3, tx + 4) for y in range(ty - 3, ty + 4)
                       if (x, y) in fl and (x, y) != (tx, ty) and (x, y) not in self.plan.site.feeds)
        for *_, x, y in spots:
            face = self.work.top_of((x, y))
            if face == r.face or not self._can_dock(r, face) or face in self.docked:
                continue
            if self._grip(face, t) is not None:
                continue
            self.log(r.id, "regrip", stance=str(face), planned=str(t.stance))
            if (yield from self._walk_to(r, face, max_retries=1)) and \
                    self._grip(r.face, t, r.foot) is None:
                return True
        return False

    def _until_dockable(self, r: Robot, face: Face):
        """True once ``face`` can be docked on; a robot on it is waited for (it is passing by, and
        the walk was planned from this very stance) up to ``retry_wait_s``, then False."""
        deadline = self.env.now + self.config.retry_wait_s
        while not self._can_dock(r, face):
            if not self.work.standable(face) or self.env.now >= deadline:
                return False
            r.waiting_for = f"face {face} to be free for the next step"
            yield self._change | self.env.timeout(deadline - self.env.now)
        return True

    def _finished_makes_way(self, face: Face) -> bool:
        """If the robot docked on ``face`` has finished, it makes way (`_make_way`): True."""
        holder = self.robots[self.docked[face]]
        if holder.done and holder.alive:
            self._make_way(holder, face)
            return True
        return False

    def _make_way(self, robot: Robot, face: Face) -> None:
        """A robot that has finished steps off ``face`` (another robot's stance) to the nearest top
        face of a finished column that no one stands on or is filling."""
        if robot.task is not None and robot.task.purpose == "make-way":
            return
        top = self._aside(robot, {face})
        if top is not None:
            self._step_off_to(robot, top)

    def _busy_in_the_way(self, r: Robot, goal: Face) -> bool:
        """No path for ``r`` to ``goal`` with the other robots' feet where they are, but one
        without them, and some other robot still at work: they move on (a corridor crossed by
        robots at work is free again later), so waiting for them is no failed attempt."""
        return any(o.alive and not o.done and o.id != r.id for o in self.robots) \
            and self._walk_here(r, goal, self._at_work()) is not None

    def _clear_route(self, r: Robot, goal: Face) -> bool:
        """No path for ``r`` to ``goal``: if robots that have finished, or wait where they may step
        aside, stand in the way of the walk it would make without them, ask them to step off its
        route. True if any was asked."""
        idle = {o.face: o for o in self.robots
                if o.alive and o.id != r.id and (o.done or (o.stuck and o.can_give_way and o.give_way is None))}
        if not idle:
            return False
        free = self._walk_here(r, goal, [f for f in self._others(r) if f not in idle])
        if free is None:
            return False
        route = {col for s in free.path.steps for col in spanned(s.anchor.cell, s.target.cell)}
        tops = frozenset(self.work.top_of(c) for c in route)
        asked = False
        for face, other in idle.items():
            if face.cell[:2] not in route:
                continue
            if not other.done:                   # it steps aside once woken, and comes back (`_give_way`)
                other.give_way, other.keep_off = face, tops
                if other.wake is not None and not other.wake.triggered:
                    other.wake.succeed()
                asked = True
            elif (spot := self._aside(other, tops)) is not None:
                self.log(other.id, "step-aside", to=str(spot), lets=r.id)
                self._step_off_to(other, spot)
                asked = True
        if asked:
            self._changed()
        return asked

    def _park(self, robot: Robot) -> None:
        """A robot that has finished walks off the structure to the nearest free floor face
        outside the blueprint (not a feed), where it is in no one's way."""
        cols = {(c[0], c[1]) for c in self.blueprint} | set(self.plan.site.feeds)
        here = robot.face.cell
        spots = sorted((abs(x - here[0]) + abs(y - here[1]), x, y) for x, y in self.plan.site.floor.columns()
                       if (x, y) not in cols)
        for _, x, y in spots:
            face = Face((x, y, -1), Direction.PZ)
            if face not in self.docked and self._can_dock(robot, face):
                self.log(robot.id, "park", to=str(face))
                self._step_off_to(robot, face)
                return

    def _step_off_to(self, robot: Robot, face: Face) -> None:
        """Give the finished ``robot`` one more task: a make-way walk to ``face``."""
        self._assign(robot, [Task(-1, robot.id, "move", "make-way", face, None, None, None, 0, None, 0)])

    def _aside(self, robot: Robot, avoid) -> Face | None:
        """The nearest top face of a finished column, not a feed nor in ``avoid``, that ``robot``
        may dock on now (among the 12 nearest), or None."""
        todo = {(c[0], c[1]) for c in self.blueprint if c not in self.placed_at}
        fl, here = self.plan.site.floor, robot.face.cell
        spots = sorted(((abs(x - here[0]) + abs(y - here[1]), x, y) for x, y in fl.columns()
                        if (x, y) not in todo and (x, y) not in self.plan.site.feeds), key=lambda k: k[0])
        for _, x, y in spots[:12]:
            top = self.work.top_of((x, y))
            if top not in avoid and top != robot.face and top not in self.docked and self._can_dock(robot, top):
                return top
        return None

    def _step(self, r: Robot, step, motion):
        """One inching step: reserve the target face, take the time (repeating failed carrying
        attempts), then the trailing foot's old face is free and the roles swap."""
        self.docked[step.target] = r.id
        c, docked = self.config, step.source is not None     # a foot that starts free has nothing to undock
        if motion is None:
            d = c.step_s - (0.0 if docked else c.disengage_s)
        else:
            d = motion.trajectory.duration + c.engage_s + (c.disengage_s if docked else 0.0)
        fields = {"anchor": str(step.anchor), "anchor_foot": int(step.base_foot), "foot": int(step.moving_foot),
                  "from": None if step.source is None else str(step.source), "to": str(step.target),
                  "carrying": r.carrying, "carry_foot": None if r.carry_foot is None else int(r.carry_foot)}
        for attempt in range(self.config.max_step_attempts):
            start = self.env.now
            yield self.env.timeout(d)
            if r.carrying is None or self.rng.random() >= self.faults.step_failure:
                break
            r.failed_steps += 1  # the step slipped: back off and do it again (paper: 8/10 succeed)
            self.log(r.id, "step-failed", start=start, **fields)
        else:
            raise LedgerError(f"robot {r.id}: step {step.anchor} -> {step.target} failed "
                              f"{self.config.max_step_attempts} times")
        self._undock(step.source, r)
        r.trailing, r.face, r.foot = step.anchor, step.target, step.moving_foot
        r.steps += 1
        self.log(r.id, "step", start=start, **fields)

    def _lift_trailing(self, r: Robot):
        """After a walk the trailing foot lifts off (one disengage): the robot stands on one foot."""
        if r.trailing is None:
            return
        start = self.env.now
        yield self.env.timeout(self.config.disengage_s)
        self.log(r.id, "lifted", start=start, foot=int(r.free_foot), face=str(r.trailing))
        self._undock(r.trailing, r)
        r.trailing = None

    def _work(self, ctx):
        r, t = ctx.robot, ctx.robot.task
        if t.kind == "move":
            return True
        if t.purpose == "return":
            yield from self._return(r, t)
            return True
        if t.purpose == "remove" and not (yield from self._until_removable(r, t)):
            return True
        if t.kind == "place":
            yield from self._until_settable(t.cell, f"robot {r.id}", r)
        elif t.purpose != "remove":
            t = yield from self._until_lies(r, t)
            self._picking.add(t.cell)       # from now on no one takes this block instead
        why = self._grip(r.face, t, r.foot)
        if why is not None and not (yield from self._regrip(r, t)):
            raise LedgerError(f"robot {r.id} cannot {t.kind} block {t.block} at {list(t.cell)} from "
                              f"{t.stance}: {why}")
        start = self.env.now
        busy = self.filling if t.kind == "place" else self.removing if t.purpose == "remove" else self._picking
        busy.add(t.cell)
        yield self.env.timeout(self.config.engage_s + self.config.disengage_s)
        busy.discard(t.cell)
        data = {"start": start, "block": t.block, "cell": list(t.cell), "stance": str(r.face),
                "foot": int(r.free_foot)}
        if t.purpose == "remove":
            self._take_out(r, t, data)
            return True
        if t.kind == "pick":
            self.ledger.pick(r.id, t.block, t.cell)
            self.work.take(t.cell)
            r.carrying, r.carry_foot = t.block, r.free_foot
            self.fire(("taken", t.block, t.cell))
            self._changed()
            self.log(r.id, "picked", **data)
            return True
        self.ledger.release(r.id, t.block, t.cell, placed=t.purpose == "build")
        r.carrying = r.carry_foot = None
        data["attach"] = str(t.attach)
        if t.purpose == "handoff":
            r.ferried += 1
            self.work.add(t.cell, loose=True, block=t.block)
            self.fire(("lies", t.block, t.cell))
            self._changed()
            self.log(r.id, "handed-off", **data)
            return True
        self._place(r, t, data)
        return True

    def _place(self, robot: Robot, t: Task, data: dict) -> None:
        cell = t.cell
        self._asked.clear()
        if cell in self._holes:
            self._holes.discard(cell)
            self._next_repair()
        self.placed_at[cell] = self.env.now
        self._placement[cell] = dataclasses.replace(t, stance=robot.face)
        if t.attach.cell[2] >= 0:
            self._attached_on[t.attach.cell].add(cell)
        if t.seq >= 0:  # not a replacement
            self._builds_left -= 1
            if not self._builds_left:
                self.fire(("built all",))
            k = self._round_of[t.seq]
            self._round_placed[k] += 1
            if self._round_placed[k] == self._round_builds[k]:
                self.fire(("round built", k))
        self.work.add(cell)
        self.network.add_block(cell)
        self.fire(("placed", cell))
        self._changed()
        self.log(robot.id, "placed", purpose="build", **data)
        if self._progress is not None:
            self._progress(len(self.placed_at), self.required)
        self.env.process(self._announce(cell))

    def _announce(self, cell: Cell):
        """The new block floods its arrival; it turns green when the home block's answer is back."""
        hops = self.network.announce(cell, self.home)
        if hops is not None:
            yield self.env.timeout(2 * hops * self.config.network.hop_latency_s)
        if self.network.led.get(cell) is Led.WAITING:
            self.network.led[cell] = Led.INCORPORATED

    def _report_removal(self, cell: Cell, neighbours: list[Cell]):
        """A scaffold block came out: its neighbours flash red (paper §III-C, "an adjacent block has
        been removed") and flood the news to the home block; once it is there they turn green."""
        around = [n for n in neighbours if n in self.network.graph]
        for n in around:
            self.network.led[n] = Led.NEIGHBOUR_FAILED
        if not around:
            return
        delivery = yield self.network.flood(around[0])
        if self.home in delivery.arrival:
            yield self.env.timeout(delivery.arrival[self.home] - delivery.sent_at)
        for n in around:
            if n in self.network.graph and self.network.led[n] is Led.NEIGHBOUR_FAILED \
                    and not self.network.failed_seen_by(n):
                self.network.led[n] = Led.INCORPORATED
        self.log(None, "removal-reported", cell=list(cell), by=[list(n) for n in around])

    # ---- faults ------------------------------------------------------------------------------------
    def _stop_robot(self, robot_id: int, at: float):
        """Fault: the robot stops at its first task boundary after ``at`` s, holding a block or not."""
        if not 0 <= robot_id < len(self.robots):
            raise InvalidInputError(f"fault names robot {robot_id}, but there are {len(self.robots)}")
        yield self.env.timeout(at)
        self.robots[robot_id].stop_requested = True
        self.log(robot_id, "robot-fault")

    def _retire(self, r: Robot) -> None:
        """The operator lifts the stopped robot off, with the block it holds, if any, which is fed
        again (`_refeed`); a robot with empty hands and the fewest tasks left takes over the rest
        of its work, merged into its own queue in plan order."""
        r.alive, r.done = False, True
        for face in [f for f, rid in self.docked.items() if rid == r.id]:
            self._undock(face, r)
        heir = self._taker()
        block, r.carrying, r.carry_foot = r.carrying, None, None
        failed = block in self._fresh          # a failed block on its way back: the operator keeps it
        if block is not None:
            (self.ledger.collect if failed else self.ledger.recover)(r.id, block)
        kept = {"recovered": None, "collected": block} if failed else {"recovered": block}
        if heir is None:
            self.log(r.id, "robot-stopped", reassigned_to=None, tasks=len(r.tasks), **kept)
            self.failure = f"robot {r.id} stopped and no robot is left"
            return
        moved, r.tasks = r.tasks, []
        self.log(r.id, "robot-stopped", reassigned_to=heir.id, tasks=len(moved), **kept)
        if failed:
            moved = [t for t in moved if not (t.purpose == "return" and t.block == block)]
            self._feed_first(self._fresh[block], self._fed_by[self._fresh[block]].cell)
        elif block is not None:
            moved.append(self._refeed(block, heir))
        self._assign(heir, moved)

    def _taker(self) -> Robot | None:
        """The robot that takes on extra work: a live one with empty hands and the fewest tasks."""
        alive = [o for o in self.robots if o.alive]
        return min(alive, key=lambda o: (o.carrying is not None, len(o.tasks), o.id)) if alive else None

    def _assign(self, robot: Robot, tasks: list[Task]) -> None:
        """Merge ``tasks`` into ``robot``'s queue in sequence order; wake it, or start it again."""
        restart = robot.done and bool(tasks)
        robot.tasks = sorted(robot.tasks + tasks, key=lambda t: t.seq)
        if robot.wake is not None and not robot.wake.triggered:
            robot.wake.succeed()
        if restart:
            robot.done = False
            self.env.process(self._robot(robot))

    def _refeed(self, block: int, robot: Robot) -> Task:
        """The operator feeds ``block`` again ahead of every block not yet set down: if the next
        block already lies at the feed and no robot is on its way to it, that one is taken back
        too (the feed serves blocks in plan order). Returns ``robot``'s task to pick it up."""
        pick = dataclasses.replace(self._fed_by[block], robot=robot.id)
        col, cell = pick.cell[:2], pick.cell
        queue = self._queues[col]
        lying = self.ledger.loose.get(cell)
        coming = any(o.alive and o.task is not None and o.task.kind == "pick" and o.task.block == lying
                     for o in self.robots)
        if lying is not None and not coming:
            self.ledger.unfeed(lying, cell)
            self.work.take(cell)
            self.fire(("taken", lying, cell))              # the operator's wait ends
            self._forget(lying, cell)
            queue.appendleft((lying, cell))
            self.log(None, "unfed", block=lying, cell=list(cell))
        self._feed_first(block, cell)
        return pick

    def _feed_first(self, block: int, cell: Cell) -> None:
        """The operator sets ``block`` down at ``cell`` (a feed) before every block not yet set down."""
        col = cell[:2]
        self._forget(block, cell)
        self._queues[col].appendleft((block, cell))
        if col not in self._feeding:
            self.env.process(self._feed(col))
        self._changed()

    def _forget(self, block: int, cell: Cell) -> None:
        """``block`` will be set down at ``cell`` again: its lies/taken signals start over."""
        for key in (("lies", block, cell), ("taken", block, cell)):
            self._signals.pop(key, None)

    def _block_offline(self, cell: Cell, at: float):
        """A block goes silent at ``at`` s; its neighbours' heartbeats find it and flash red."""
        yield self.env.timeout(at)
        if cell not in self.network.graph:
            self.log(None, "fault-skipped", cell=list(cell), why="no block there")
            return
        self.network.fail(cell)
        self.log(None, "block-offline", cell=list(cell))
        self.network.start_heartbeats(list(self.network.graph.neighbors(cell)), until_declared=cell)
        self.env.process(self._await_detection(cell))

    def _await_detection(self, cell: Cell):
        yield self.network.declared(cell)
        self.log(None, "block-failure-detected", cell=list(cell),
                 by=[list(n) for n in self.network.graph.neighbors(cell) if self.network.led[n] is Led.NEIGHBOUR_FAILED])
        self._replace(cell)

    # ---- replacing a failed block --------------------------------------------------------------------
    def _kept_because(self, cell: Cell) -> str | None:
        """Why the failed block at ``cell`` cannot be taken out now, or None."""
        if cell[2] < 0:
            return "a floor block"
        on = sorted(self._attached_on.get(cell, ()))
        if on:
            return f"built upon: {len(on)} block(s) set against it, first at {list(on[0])}"
        return None

    def _replace(self, cell: Cell) -> None:
        """Queue the replacement of the failed block at ``cell`` with the robot that takes on extra
        work: take it out, hand it to the operator at the feed, set a fresh block in. Meanwhile no
        task stands on the cell or sets a block against it (its "placed" signal starts over)."""
        if self._repairing is not None:      # one at a time: a second hole could cut the first's way
            self._waiting_repairs.append(cell)
            return
        why = self._kept_because(cell)
        robot = self._taker()
        if why is None and robot is None:
            why = "no robot is left"
        if why is not None:
            self.log(None, "failed-block-kept", cell=list(cell), why=why)
            self._next_repair()
            return
        self._repairing = cell
        placement, dead, fresh = self._placement[cell], self.ledger.placed[cell], self._next_block
        feed = min(self._fed_by.values(), key=lambda f: (manhattan(f.cell, cell), f.seq))
        self._next_block += 1
        seq, self._repair_seq = self._repair_seq, self._repair_seq + 4
        make = lambda k, kind, purpose, stance, at, attach, block: Task(   # noqa: E731
            seq + k, robot.id, kind, purpose, stance, at, attach, block, cell[2], None, 0)
        chain = [make(0, "pick", "remove", placement.stance, cell, placement.attach, dead),
                 make(1, "place", "return", feed.stance, feed.cell, None, dead),
                 make(2, "pick", "feed", feed.stance, feed.cell, None, fresh),
                 make(3, "place", "build", placement.stance, cell, placement.attach, fresh)]
        self._fresh[dead], self._fed_by[fresh] = fresh, chain[2]
        self._signals.pop(("placed", cell), None)
        self.log(robot.id, "replacement-queued", cell=list(cell), block=dead, fresh=fresh)
        self._assign(robot, chain)

    def _until_removable(self, r: Robot, t: Task):
        """Wait until no other foot stands on the block and no block is being set next to it. A
        scaffold block (a planned removal) is waited for as long as it takes. For a failed block,
        at most ``retry_wait_s`` x ``max_retries``: True to go on; False, with the rest of the
        replacement dropped and the block kept, if it was built upon meanwhile or stays stood on."""
        if t.seq >= 0:                       # a scaffold block: it comes out, whatever is set on it
            while (feet := self._in_the_way(r, t.cell)) is not None:
                r.waiting_for = f"the scaffold block at {list(t.cell)} to be free to take out"
                yield from self._waiting(r, self._change, blocked_by=feet[0] if feet else None, give_way=False)
            return True
        deadline = self.env.now + self.config.retry_wait_s * max(1, self.config.max_retries)
        while (why := self._kept_because(t.cell)) is None:
            if (feet := self._in_the_way(r, t.cell)) is None:
                return True
            if self.env.now >= deadline:
                why = f"robot {self.docked[feet[0]]} stays on it" if feet else "a block is being set next to it"
                break
            r.waiting_for = f"the failed block at {list(t.cell)} to be free to take out"
            yield from self._waiting(r, self._change | self.env.timeout(deadline - self.env.now),
                                     blocked_by=feet[0] if feet else None, give_way=False)
        r.tasks = [o for o in r.tasks if not (t.seq < o.seq < t.seq + 4)]
        self._fed_by.pop(self._fresh.pop(t.block), None)
        self.fire(("placed", t.cell))
        self.log(r.id, "failed-block-kept", cell=list(t.cell), why=why)
        self._next_repair()
        return False

    def _in_the_way(self, r: Robot, cell: Cell) -> list[Face] | None:
        """Other robots' feet on the block at ``cell`` (maybe none, when a block is being set next
        to it), or None when nothing keeps it from being taken out."""
        feet = [f for f in (Face(cell, d) for d in DIRECTIONS) if self.docked.get(f, r.id) != r.id]
        near = any(manhattan(c, cell) == 1 for c in self.filling)
        return feet if feet or near else None

    def _next_repair(self) -> None:
        """The replacement under way ended: start the next one found meanwhile, if any."""
        self._repairing = None
        if self._waiting_repairs:
            self._replace(self._waiting_repairs.popleft())

    def _take_out(self, r: Robot, t: Task, data: dict) -> None:
        """The block (a failed one, or scaffold) leaves its cell in ``r``'s gripper; the structure
        and network lose it."""
        self.ledger.remove(r.id, t.block, t.cell)
        self.work.remove(t.cell)
        neighbours = sorted(self.network.graph.neighbors(t.cell))
        self.network.remove_block(t.cell)
        if t.seq >= 0:
            self.env.process(self._report_removal(t.cell, neighbours))
        del self.placed_at[t.cell]
        self._attached_on.pop(t.cell, None)
        if t.seq < 0:
            self._holes.add(t.cell)
        r.carrying, r.carry_foot = t.block, r.free_foot
        self._changed()
        self.log(r.id, "removed", attach=str(t.attach), **data)

    def _return(self, r: Robot, t: Task):
        """At the feed the operator takes the failed block from the gripper (a disengage), and sets
        the fresh one down first."""
        start = self.env.now
        yield self.env.timeout(self.config.disengage_s)
        again = t.block in self._fed_again
        (self.ledger.recover if again else self.ledger.collect)(r.id, t.block)
        self.log(r.id, "returned", start=start, block=t.block, cell=list(t.cell), stance=str(r.face),
                 foot=int(r.carry_foot), **({"again": True} if again else {}))
        r.carrying = r.carry_foot = None
        if again:
            self._fed_again.discard(t.block)
            self._feed_first(t.block, t.cell)
        if t.block in self._fresh:
            self._feed_first(self._fresh[t.block], t.cell)

    def _until_lies(self, r: Robot, t: Task):
        """Wait at the stance until the task's block lies in its cell; returns the task. A robot
        fetching a replacement takes any block lying at the feed that no one is taking right now
        (blocks are alike until picked): the robot that was to fetch it gets the fresh one."""
        key = ("lies", t.block, t.cell)
        while not self.signal(key).triggered:
            if t.seq < 0 and self._take_lying(r, t.block, t.cell):
                return r.task
            r.waiting_for, r.awaits = f"block {t.block} to be set down at {list(t.cell)}", (t.block, t.cell)
            yield from self._waiting(r, self.signal(key) | self._change, give_way=False)
            r.awaits = None
            if r.task.block != t.block:  # it took another block instead (`_take_instead`)
                return r.task
        return t

    def _swap(self, a: int, b: int) -> None:
        """Blocks ``a`` and ``b``, neither picked yet, trade places in every robot's tasks."""
        other = {a: b, b: a}

        def relabel(t: Task | None) -> Task | None:
            return t if t is None or t.block not in other else dataclasses.replace(t, block=other[t.block])
        for o in self.robots:
            o.task, o.tasks = relabel(o.task), [relabel(t) for t in o.tasks]
            if o.wake is not None and not o.wake.triggered:
                o.wake.succeed()
        fa, fb = self._fed_by.pop(a), self._fed_by.pop(b)
        self._fed_by[b], self._fed_by[a] = relabel(fa), relabel(fb)


def _rounds(plan: ConstructionPlan, tasks: list[Task]) -> tuple[dict[int, int], dict[int, int]]:
    """Each task's claiming round (counted over all layers, bottom-up) and the builds of each round.

    A round's tasks are a contiguous run of sequence numbers; the moves of robots left idle are
    planned as the next round begins, so they belong to that round."""
    ends = [max(t.seq for d in layer.divisions if d.id in rnd.divisions for t in d.tasks)
            for layer in plan.layers for rnd in layer.rounds]
    round_of = {t.seq: min(bisect.bisect_left(ends, t.seq), len(ends) - 1) for t in tasks}
    builds: dict[int, int] = defaultdict(int)
    for t in tasks:
        if t.kind == "place" and t.purpose == "build":
            builds[round_of[t.seq]] += 1
    return round_of, builds


def _earlier_on_same_cells(tasks: list[Task]) -> dict[int, tuple[int, ...]]:
    """For each task, the last earlier task of every other robot that used one of its cells.

    A task uses the two cells in front of its stance face (where the robot's foot and its link
    are) and the cell it picks from or fills. Robots use a cell in plan order: a robot takes a
    stance only after the robots the plan put there before it have done their work, and a block
    is set on a face only after the robot the plan had standing there has used it. Without this, a robot that ran ahead
    of the plan can stand where an earlier task needs to be, or a hand-off can cover a stance."""
    last: dict = defaultdict(dict)                 # cell -> robot -> last seq so far
    out: dict[int, tuple[int, ...]] = {}
    for t in tasks:
        cells = {t.stance.facing_cell, offset(t.stance.cell, t.stance.direction, 2)} \
            | ({t.cell} if t.cell is not None else set())
        prior = {seq for cell in cells for robot, seq in last[cell].items() if robot != t.robot}
        if prior:
            out[t.seq] = tuple(sorted(prior))
        for cell in cells:
            last[cell][t.robot] = t.seq
    return out


def _jsonable(value):
    if isinstance(value, tuple):
        return [_jsonable(v) for v in value]
    return value


@dataclass
class _Ctx:
    """What a behaviour-tree pass sees: the simulation, its robot, and where time is booked."""

    sim: Simulation
    robot: Robot
    set_aside: bool = False

    @property
    def env(self):
        return self.sim.env

    def book(self, behaviour: str, seconds: float) -> None:
        self.robot.seconds[behaviour] += seconds


def simulate(plan: ConstructionPlan, geometry: InchwormGeometry | None = None, *, config: SimConfig = SimConfig(),
             faults: Faults = Faults(), progress=None) -> SimResult:
    """Run ``plan`` once and return its metrics (see `SimResult`)."""
    return Simulation(plan, geometry, config=config, faults=faults).run(progress)
