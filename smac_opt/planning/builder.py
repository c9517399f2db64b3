"""`TaskBuilder`: turns claims, routes and placement orders into a task sequence the robot can do.

It keeps a `BuildState` (the plan's physical rules: support, covered and
shared faces) and a `Worksite` (the same blocks for the real kinematics) and
emits `Task` records in execution order: dispersal moves at the start of a
round, then per block the ferry legs (pick at the feed, hand-offs between
staffed divisions, the build placement), moving any robot off a column
before a block is set on it.

Plan-time feasibility: every stance is chosen among the ranked candidates of
`StanceChooser` (column tops, then, for a pick or placement no top will do,
faces off the column tops: sides, undersides, tops under an overhang) as the
first one from which the robot can really grip the block (IK and collision
for the grip the attachment needs) *and* that it can walk to with Face*
(carrying the block where it carries one). A block that no
candidate or hand-off can place raises `InfeasiblePlanError` naming the cell
and the reasons, at plan time. Which block of a division goes next is
`order.BlockOrder`'s (blocks over open space, walls that would shut others out).

No relay over terraces (leave the block on a ledge, climb empty, pick it up
again): a robot can set a block at most about 2 blocks above its stance but
carries one over climbs of 3 (the paper's links), so a ledge it could lift a
block onto is one it could have carried the block to.
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Collection, Iterable, Iterator, Mapping, Sequence

from ..design.geometry import InchwormGeometry
from ..errors import InfeasiblePlanError, NoPathError
from ..kinematics.docking import Foot, direction_of
from ..lattice import Cell, Face, manhattan
from ..navigation.navigator import Navigation
from ..navigation.worksite import Worksite, top_face
from ..site import Column, Site
from .ferry import FerryNetwork
from .order import BlockOrder
from .placement import StanceChooser
from .reach import PlacementReach
from .scaffold import PULLS
from .state import BuildState
from .tasks import Task

WALK_TRIES = 4
"""Candidate stances whose grip passes that are tried with Face* before giving up on a block."""
LEAN_CELLS = 1
"""Hand-off cells a feeder keeps per receiver. Two, used in turn, let it set the next block down
while the receiver is on its way to the last: pyramid-316, one feed, 4 robots 16.5 -> 15.3 h; but
the blocks lying there wall in the feed (16 robots: no lean plan) or, in a run, a robot on its
way to its block (bridge, 3 robots: a deadlock the plan did not foresee)."""
NO_ROUTE = ("walk: no carrying route", "walk: no route over the column tops")
"""How a walk refused over the column tops begins (`Worksite.walk`, carrying or not): no Face*
search was made."""
RELAY_GAIN = 2.0
"""Cells: a relay takes a block from a stance at least this much nearer its target than the carrier's."""
EST_STEP_S = 40.0
"""Plan-time estimate of an inching step (paper §V-B), for the order blocks are fed in."""
EST_HANDLING_S = 35.0
"""Plan-time estimate of a pick or place: one engage and one disengage, and the Update before it."""


class TaskBuilder:
    """Emits tasks for one plan; ``begin_layer`` and ``begin_round`` set the context."""

    def __init__(self, site: Site, reach: PlacementReach, blueprint: Collection[Cell],
                 geometry: InchwormGeometry | None = None, *, seed: int = 0, lean: bool = False):
        self.site = site
        self.lean = lean                                      # lean feeding (`deliver`); False: the brigade
        self.work = Worksite(site.floor, geometry, seed=seed)
        g = self.work.geometry
        self.state = BuildState(site, blueprint, clearance=math.ceil(max(g.a, g.d) / g.block_side - 1e-9))
        self.stances = StanceChooser(self.state, reach)
        self.feet: dict[int, Foot] = {r: Foot.ONE for r in range(site.robots)}   # the anchored foot
        self.holding: dict[int, int] = {}                     # robot -> block in its gripper
        self.tasks: list[Task] = []
        self.blocks = 0
        self.layer = 0
        self.remaining: set[Cell] = set()
        self.claim: dict[int, int] = {}                       # robot -> division id (this round)
        self.homes: dict[int, tuple[frozenset[Cell], Cell]] = {}   # division id -> (cells, centre)
        self.pivots: set[Column] = set()
        self.total = len(blueprint)
        self.refilled: dict[Column, Cell] = {}                # feed -> the operator's next block, set down
        self._lean: dict[int, dict[int, list[Column]]] = {}   # feeder -> receiver -> its hand-off columns
        self.order = BlockOrder(self)                         # which block of a division goes next
        self._kept: set[Cell] = set()                         # their cells, planned as if a block lay there
        self.clock: dict[int, float] = {r: 0.0 for r in range(site.robots)}   # estimated time each is done (s)
        self._cell_clock: dict[Cell, float] = {}              # estimated time a cell's last pick/place ends

    # ---- context -------------------------------------------------------------
    def begin_layer(self, z: int, cells: Collection[Cell]) -> None:
        self.layer = z
        self.remaining = set(cells)

    def begin_round(self, claims: Mapping[int, int], homes: Mapping[int, tuple[frozenset[Cell], Cell]]) -> None:
        """``claims``: robot -> division id; ``homes``: division id -> (cells, centre)."""
        self.claim = dict(claims)
        self.homes = dict(homes)
        self.pivots = {(c[0], c[1]) for _, c in self.homes.values()}
        self._lean.clear()
        self.order.reset()
        for cell in list(self._kept):
            self._unkeep(cell)

    # ---- feasibility ---------------------------------------------------------
    def ranked(self, robot: int, target: Cell, avoid: Collection[Column] = ()) -> list[Face]:
        """Stances for ``robot`` to work on ``target`` from, best first (`StanceChooser.ranked`)."""
        home = self.homes.get(self.claim.get(robot, -1))
        cells, centre = home if home is not None else (frozenset(), None)
        return self.stances.ranked(robot, target, home=cells, home_centre=centre, remaining=self.remaining,
                                   avoid=avoid)

    def _walk(self, robot: int, stance: Face, make_way: bool = False) -> Navigation | str:
        """Face* for ``robot`` from where it stands to ``stance`` (other robots' stances blocked).
        A robot waits and works on its anchored foot alone, so every walk starts with a free foot.
        ``make_way``: the walk with the other robots where they stand has failed; if only they are
        in the way, they step off its route first."""
        others = {r: f for r, f in self.state.stance.items() if r != robot}
        foot = self.feet[robot]
        carry = foot.other if robot in self.holding else None
        here = self.state.stance[robot]
        try:
            if make_way:
                free = self.work.walk(here, stance, start_foot=foot, carry_foot=carry)
            else:
                return self.work.walk(here, stance, start_foot=foot, occupied=others.values(), carry_foot=carry)
        except NoPathError as exc:
            return f"walk: {_short(exc)}"
        route = {col for s in free.path.steps for col in spanned(s.anchor.cell, s.target.cell)}
        in_way = [r for r, f in others.items() if f.cell[:2] in route]
        if not in_way or any(r in self.holding for r in in_way) \
                or not all(self._step_off(r, route) for r in in_way):
            return "walk: other robots in the way"
        others = [f for r, f in self.state.stance.items() if r != robot]
        try:
            return self.work.walk(here, stance, start_foot=foot, occupied=others, carry_foot=carry)
        except NoPathError as exc:
            return f"walk: {_short(exc)}"

    def _step_off(self, robot: int, route: Collection[Column]) -> bool:
        """Move ``robot``, which holds nothing, off ``route`` (columns) to the nearest face nothing
        will be built on; False when it cannot walk to one."""
        here = self.state.stance[robot].cell
        candidates = self.stances.nearest(robot, (here[0], here[1], here[2] + 1), avoid=route,
                                          remaining=self.remaining, park=True)
        found = self._reach(robot, candidates, None, False, Counter(), make_way=False)
        if found is None:
            return False
        self._emit(robot, "move", "make-way", found[0], found[1])
        return True

    def _reach(self, robot: int, candidates: Iterable[Face], grip: Face | None, holding: bool,
               reasons: Counter, tries: int = WALK_TRIES, make_way: bool = True, taking_out: Cell | None = None
               ) -> tuple[Face, Navigation | None] | None:
        """The first candidate stance that grips ``grip`` (if any) and that ``robot`` can walk to;
        if robots are in the way of every walk, the first such stance after they step aside.
        ``taking_out``: the placed block at that cell comes out (`Worksite.removal`)."""
        current = self.state.stance[robot]
        blocked: list[Face] = []
        searched = 0
        if taking_out is not None:          # the grips with the block out, all at once; the walks with it in
            candidates, grip = self._pullable(candidates, taking_out, grip, reasons), None
        for stance in candidates:
            if grip is not None:
                why = self.work.grip(stance, grip, holding=holding)
                if why is not None:
                    reasons[f"grip: {why}"] += 1
                    continue
            if stance == current:
                return stance, None
            nav = self._walk(robot, stance)
            if isinstance(nav, str):
                reasons[nav] += 1
                blocked.append(stance)
                searched += not nav.startswith(NO_ROUTE)   # refused over the tops: found without a search
                if searched >= tries:
                    break
                continue
            return stance, nav
        for stance in blocked if make_way and len(self.state.stance) > 1 else ():
            nav = self._walk(robot, stance, make_way=True)
            if not isinstance(nav, str):
                return stance, nav
        return None

    def _pullable(self, candidates: Iterable[Face], cell: Cell, attach: Face, reasons: Counter) -> list[Face]:
        """The ``candidates`` from which the placed block at ``cell`` can be pulled off ``attach``
        (`Worksite.removal`, with the block taken out once for all of them)."""
        out = []
        with self.work.without(cell):
            for stance in candidates:
                why = self.work.grip(stance, attach, holding=True)
                if why is None:
                    out.append(stance)
                else:
                    reasons[f"grip: {why}"] += 1
        return out

    # ---- primitives ----------------------------------------------------------
    def _emit(self, robot: int, kind: str, purpose: str, stance: Face, nav: Navigation | None, *,
              cell: Cell | None = None, attach: Face | None = None, block: int | None = None) -> None:
        if nav is not None and nav.path.steps:
            self.feet[robot] = nav.path.steps[-1].moving_foot
        self.state.move(robot, stance)
        travel = 0 if nav is None else nav.path.inching
        self._clock(robot, kind, cell, travel)
        self.tasks.append(Task(len(self.tasks), robot, kind, purpose, stance, cell, attach, block,
                               self.layer, self.claim.get(robot), travel))

    def _clock(self, robot: int, kind: str, cell: Cell | None, travel: int) -> None:
        """Advance the estimate of when ``robot`` is done (`clock`, s): the walk at `EST_STEP_S` a
        step, then a pick or place of `EST_HANDLING_S`, which waits for the cell: a pick until its
        block was set down there, a place until the block there before was taken."""
        start = self.clock[robot] + travel * EST_STEP_S
        if cell is not None:
            start = max(start, self._cell_clock.get(cell, 0.0))
        end = start + (EST_HANDLING_S if kind != "move" else 0.0)
        self.clock[robot] = end
        if cell is not None:
            self._cell_clock[cell] = end

    def move_toward(self, robot: int, target: Cell, purpose: str, avoid: Collection[Column] = (),
                    park: bool = False) -> None:
        """Re-anchor ``robot`` where it can work on ``target`` (no task when it already can, or when
        no such stance can be walked to: its next pick or place then finds its own)."""
        if park:
            candidates = self.stances.nearest(robot, target, avoid=avoid, remaining=self.remaining, park=True)
        else:
            candidates = self.ranked(robot, target, avoid)
        found = self._reach(robot, candidates, None, False, Counter(), tries=WALK_TRIES)
        if found is None:
            col = self._column(robot)
            if col in avoid:
                raise InfeasiblePlanError(f"robot {robot} cannot step off column {col[0]},{col[1]} before "
                                          f"{list(target)} is built there: no free face it can walk to", [target])
            return
        stance, nav = found
        if stance != self.state.stance[robot]:
            self._emit(robot, "move", purpose, stance, nav)

    def park(self, robot: int) -> None:
        """An idle robot leaves any face that will be built on, for the nearest one that never will."""
        col = self._column(robot)
        if not self.state.is_final(col):
            self.move_toward(robot, (col[0], col[1], self.state.height(col)), "step-aside", avoid={col}, park=True)

    def _column(self, robot: int) -> Column:
        """The column ``robot``'s anchored foot is in."""
        c = self.state.stance[robot].facing_cell
        return (c[0], c[1])

    def _clear(self, cell: Cell, robots: Iterable[int]) -> None:
        """Step ``robots`` aside, off the column of ``cell``, before a block is set there or taken out."""
        column = (cell[0], cell[1])
        for r in robots:
            home = self.homes.get(self.claim.get(r, -1))
            target = (column[0], column[1], self.state.height(column)) if home is None else home[1]
            self.move_toward(r, target, "step-aside", avoid={column}, park=home is None)

    def _taken_stance(self, robot: int, attach: Face, reasons: Counter, taking_out: Cell | None = None
                      ) -> tuple[Face, Navigation | None] | None:
        """When no free stance grips ``attach`` (``taking_out``: as in `_reach`): a stance another
        robot, holding nothing, stands on that does (the only one beside a narrow pier, say); that
        robot steps off it first."""
        for other, face in sorted(self.state.stance.items()):
            if other == robot or other in self.holding:
                continue
            why = self.work.grip(face, attach, holding=True) if taking_out is None \
                else self.work.removal(face, taking_out, attach)
            if why is not None:
                continue
            if self._step_off(other, {face.cell[:2]}):       # the grip is checked: only the walk is left
                found = self._reach(robot, [face], None, True, reasons)
                if found is not None:
                    return found
        return None

    def candidates(self, robot: int, target: Cell, grip: Face, holding: bool,
                   tops: Sequence[Face] | None = None) -> Iterator[Face]:
        """`ranked` stances (``tops``, if already ranked), then the faces off the column tops that
        may grip ``grip`` (`StanceChooser.off_top`, looked at only if no column top will do)."""
        yield from self.ranked(robot, target) if tops is None else tops
        yield from self.stances.off_top(robot, grip, holding=holding, remaining=self.remaining)

    def _pick_stance(self, robot: int, cell: Cell, reasons: Counter) -> tuple[Face, Navigation | None] | None:
        return self._reach(robot, self.candidates(robot, cell, top_face(cell), False), top_face(cell), False,
                           reasons)

    def _place_stance(self, robot: int, cell: Cell, attach: Face, reasons: Counter
                      ) -> tuple[Face, Navigation | None] | None:
        return self._reach(robot, self.candidates(robot, cell, attach, True), attach, True, reasons)

    def pick(self, robot: int, cell: Cell, purpose: str, block: int,
             found: tuple[Face, Navigation | None] | None = None) -> None:
        reasons: Counter = Counter()
        found = found or self._pick_stance(robot, cell, reasons)
        if found is None:
            raise InfeasiblePlanError(f"block {block} at {list(cell)}: robot {robot} has no stance to pick it "
                                      f"up from ({_reasons(reasons)})", [cell])
        self._emit(robot, "pick", purpose, found[0], found[1], cell=cell, block=block)
        self.state.take(cell)
        self.work.take(cell)
        self.holding[robot] = block
        if purpose == "feed" and self.blocks < self.total:
            self._refill((cell[0], cell[1]))

    def _refill(self, feed: Column) -> None:
        """The operator sets the next block down at ``feed`` as soon as the last one is taken (as in
        the simulator), so walks are planned around it. With several feeds the next block may come
        from another one: the one set down here then waits for its turn (conservative)."""
        cell = self.state.drop_feed(feed, -1)
        self.work.add(cell, loose=True, block=-1)
        self.refilled[feed] = cell

    def _fed(self, feed: Column, block: int) -> Cell:
        """The cell of the block the operator set down at ``feed`` for ``block``."""
        cell = self.refilled.pop(feed, None)
        if cell is None:
            cell = self.state.drop_feed(feed, block)
            self.work.add(cell, loose=True, block=block)
        self.state.loose[cell] = self.work.loose[cell] = block
        return cell

    def finish(self) -> None:
        """Take away blocks set down at feeds that no delivery used (several feeds), and the
        stand-ins of kept hand-off cells."""
        for cell in list(self._kept):
            self._unkeep(cell)
        for cell in self.refilled.values():
            self.state.take(cell)
            self.work.take(cell)
        self.refilled.clear()

    def place(self, robot: int, cell: Cell, purpose: str, block: int,
              found: tuple[Face, Navigation | None] | None = None) -> None:
        """Set ``robot``'s block into ``cell`` from the first stance that grips it and can be reached."""
        self._clear(cell, self.state.in_the_way(cell))
        attaches = self.state.attach_faces(cell, sideways=purpose == "build")
        if not attaches:
            why = ("enclosed in its layer, every block it could be set against has a block opposite it, where "
                   "the foot would hold it") if self.state.attach_faces(cell, gripped=False) else \
                "nothing below or beside it stands yet, and no other block of its layer can be set first"
            raise InfeasiblePlanError(f"block {block} at {list(cell)} (layer {cell[2]}): {why}", [cell])
        reasons: Counter = Counter()
        attach = attaches[0]
        if found is None:
            for attach in attaches:   # a block over open space may go against any side with its opposite free
                found = self._place_stance(robot, cell, attach, reasons) or self._taken_stance(robot, attach, reasons)
                if found is not None:
                    break
        if found is None:
            raise InfeasiblePlanError(f"block {block} at {list(cell)} (layer {cell[2]}): robot {robot} can carry "
                                      f"it to no stance that grips it ({_reasons(reasons)})", [cell])
        self._emit(robot, "place", purpose, found[0], found[1], cell=cell, attach=attach, block=block)
        self.state.put(cell, attach, loose=purpose == "handoff", block=block)
        self.work.add(cell, loose=purpose == "handoff", block=block)
        del self.holding[robot]
        if purpose == "build":
            self.remaining.discard(cell)

    # ---- scaffold ------------------------------------------------------------
    def take_out(self, cell: Cell, pull: Cell) -> None:
        """Take the scaffold block at ``cell`` out with the robot nearest it and hand it to the
        operator at the nearest feed. It is pulled along ``pull`` (a unit offset: up, or sideways
        into an empty cell) or, if no stance grips it that way, along another free direction. The
        reverse of setting it against the face behind, so the grip is checked with the block held
        and its cell empty (`Worksite.removal`); the stance must be one the robot can then carry
        the block away from (not, say, the floor of a slot it can only leave empty-handed)."""
        self.layer = cell[2]
        block = next(t.block for t in reversed(self.tasks) if t.kind == "place" and t.cell == cell)
        robot = min(self.state.stance, key=lambda r: (manhattan(self.state.stance[r].cell, cell), r))
        self._clear(cell, self.state.robots_on(cell))
        feed = min(self.site.feeds, key=lambda f: (manhattan((*f, 0), (*cell[:2], 0)), f))
        at = (feed[0], feed[1], self.state.height(feed))
        drop = top_face((at[0], at[1], at[2] - 1))
        reasons: Counter = Counter()
        stuck: set[Face] = set()                 # stances to pull it from that it cannot carry it away from
        while True:
            found = self._removal_stance(robot, cell, pull, reasons, stuck)
            if found is None:
                raise InfeasiblePlanError(f"scaffold block at {list(cell)}: robot {robot} has no stance to pull it "
                                          f"out from ({_reasons(reasons)})", [cell])
            (stance, nav), attach = found
            if self._carries_away(robot, (stance, nav), cell, at, drop):
                break
            reasons[f"walk: no carrying walk from {stance} to feed {list(feed)}"] += 1
            stuck.add(stance)
        self._emit(robot, "pick", "remove", stance, nav, cell=cell, attach=attach, block=block)
        self.state.remove(cell)
        self.work.remove(cell)
        self.holding[robot] = block
        found = self._reach(robot, self.ranked(robot, at), drop, True, reasons) \
            or self._taken_stance(robot, drop, reasons)
        if found is None:
            raise InfeasiblePlanError(f"scaffold block from {list(cell)}: robot {robot} can carry it to no stance "
                                      f"at feed {list(feed)} ({_reasons(reasons)})", [cell])
        self._emit(robot, "place", "return", found[0], found[1], cell=at, block=block)
        del self.holding[robot]

    def _removal_stance(self, robot: int, cell: Cell, pull: Cell, reasons: Counter, stuck: Collection[Face]
                        ) -> tuple[tuple[Face, Navigation | None], Face] | None:
        """The stance (and walk) to pull the block at ``cell`` out from, not one of ``stuck``, and the
        face it comes off (`take_out`): ``pull`` first, then the other free directions, each from
        the column tops; then each from the faces off them (falsework under an overhang: only a
        wall may line up with its pull)."""
        tops = [f for f in self.ranked(robot, cell) if f.cell != cell and f not in stuck]
        pulls = [pull] + [d for d in PULLS if d != pull]
        free = [Face((cell[0] - d[0], cell[1] - d[1], cell[2] - d[2]), direction_of(d)) for d in pulls
                if not self.state.occupied((cell[0] + d[0], cell[1] + d[1], cell[2] + d[2]))]
        for off_tops in (False, True):
            for attach in free:
                stances = tops if not off_tops else [
                    f for f in self.stances.off_top(robot, attach, holding=True, remaining=self.remaining)
                    if f.cell != cell and f not in stuck]
                found = self._reach(robot, stances, attach, True, reasons, taking_out=cell)
                if found is None and not off_tops:
                    found = self._taken_stance(robot, attach, reasons, taking_out=cell)
                if found is not None and found[0] not in stuck:
                    return found, attach
        return None

    def _carries_away(self, robot: int, take: tuple[Face, Navigation | None], cell: Cell, at: Cell,
                      drop: Face) -> bool:
        """Could ``robot``, having taken the block at ``cell`` out from ``take``'s stance, carry it
        to a stance that sets it down at ``at`` (on ``drop``), were the other robots out of its way?
        Nothing is emitted."""
        stance, nav = take
        foot = nav.path.steps[-1].moving_foot if nav is not None and nav.path.steps else self.feet[robot]
        with self.work.without(cell):
            taken = [f for r, f in sorted(self.state.stance.items()) if r != robot and r not in self.holding]
            goals = [g for g in [*self.ranked(robot, at), *taken] if self.work.grip(g, drop, holding=True) is None]
            for goal in goals[:WALK_TRIES]:
                try:
                    self.work.walk(stance, goal, start_foot=foot, carry_foot=foot.other)
                    return True
                except NoPathError:
                    continue
            return False

    # ---- ferrying ------------------------------------------------------------
    def handoff_cells(self, u: int, s: int, ferry: FerryNetwork) -> Iterable[Cell]:
        """Free hand-off cells from territory u toward s, best first: never a cell still to build,
        a feed, a division's pivot column, or a face a robot stands on."""
        st = self.state
        for col in ferry.handoff_candidates(u, s):
            if col in st.feeds or col in self.pivots:
                continue
            cell = (col[0], col[1], st.height(col))
            if cell in self.remaining or cell in st.loose or st.in_the_way(cell):
                continue
            yield cell

    def lean_cells(self, carrier: int, receiver: int, toward: Cell) -> Iterable[Cell]:
        """Cells the carrier can set a block on without a step (within the reach model of its
        stance), for ``receiver``: the `LEAN_CELLS` kept for it, the one used longest ago first
        (until it has them all, new ones nearest ``toward`` first). Never a cell still to build, a
        feed, a pivot or a robot's column; a new one is not next to (8-neighbours) a cell kept for another
        receiver, so that blocks lying there do not wall in the feed; last, the cells kept for other
        receivers (shared, used in turn)."""
        st, here = self.state, self.state.stance[carrier].cell
        kept = self._lean.setdefault(carrier, {})
        mine = kept.setdefault(receiver, [])
        crowd = [c for r, cols in kept.items() if r != receiver for c in cols]
        r2 = self.stances.reach.radius ** 2
        disk = [(here[0] + dx, here[1] + dy) for dx, dy in self.stances.reach.offsets if dx * dx + dy * dy <= r2]
        disk.sort(key=lambda c: ((c[0] - toward[0]) ** 2 + (c[1] - toward[1]) ** 2, c))
        fresh = [c for c in disk if c not in mine and all(max(abs(c[0] - o[0]), abs(c[1] - o[1])) > 1 for o in crowd)]
        shared = [c for c in disk if c in crowd and c not in mine]    # another receiver's, used in turn
        for col in (fresh + mine if len(mine) < LEAN_CELLS else mine + fresh) + shared:
            if col not in st.floor or col in st.feeds or col in self.pivots:
                continue
            cell = (col[0], col[1], st.height(col))
            if cell in self.remaining or (cell in st.loose and cell not in self._kept) or st.in_the_way(cell):
                continue
            yield cell

    def _keep_lean(self, carrier: int, receiver: int, col: Column) -> None:
        mine = self._lean[carrier][receiver]
        if col in mine:
            mine.remove(col)
        mine.append(col)
        del mine[:-LEAN_CELLS]

    def _hand_over_lean(self, carrier: int, receiver: int, division: int, target: Cell, block: int,
                        relay: bool = False) -> bool:
        """The carrier, which has just picked (at a feed, or a relay from a hand-off cell), sets the
        block down without a step on a cell (`lean_cells`) the receiver can walk to, pick it from
        and carry it on from to ``target``: a feeder picks, swings and hands off in place, and the
        builder fetches. ``relay``: the receiver hands it on, so it takes it from a stance at least
        `RELAY_GAIN` nearer ``target`` than the carrier's. The cells kept for hand-offs are planned
        as if a block lay on each (`_keep`), so every walk of the round goes around them; False
        when no cell works."""
        here = self.state.stance[carrier]
        tried = 0
        for hand in self.lean_cells(carrier, receiver, self.homes[division][1]):
            if tried >= WALK_TRIES:
                break
            was_kept = hand in self._kept
            self._unkeep(hand)
            take = None
            if self.work.grip(here, top_face((hand[0], hand[1], hand[2] - 1)), holding=True) is None:
                tried += 1
                stances = self.ranked(receiver, hand)
                if relay:      # a relay stands nearer the target than the carrier, as near as it can
                    near = math.dist(here.cell, target) - RELAY_GAIN
                    now = self.state.stance[receiver]
                    stances = sorted((f for f in stances if math.dist(f.cell, target) <= near),
                                     key=lambda f: (f != now, math.dist(f.cell, target)))
                take = self._reach(receiver, stances, top_face(hand), False, Counter(), tries=1, make_way=False)
            if take is not None and take[0] != here and self._carries_on(receiver, take, target):
                self._keep_lean(carrier, receiver, hand[:2])
                self.place(carrier, hand, "handoff", block, found=(here, None))
                self.pick(receiver, hand, "handoff", block, found=take)
                self._keep(hand)
                return True
            if was_kept:
                self._keep(hand)
        return False

    def _carries_on(self, robot: int, take: tuple[Face, Navigation | None], target: Cell) -> bool:
        """Could ``robot``, standing at ``take``'s stance with a block, walk to a stance that sets
        it into ``target``? (Checked before a lean hand-off is planned; nothing is emitted.)"""
        attach = self.state.attach_face(target)
        if attach is None:
            return False
        here, foot = self.state.stance[robot], self.feet[robot]
        nav = take[1]
        self.state.move(robot, take[0])
        if nav is not None and nav.path.steps:
            self.feet[robot] = nav.path.steps[-1].moving_foot
        self.holding[robot] = -1
        try:
            found = self._reach(robot, self.ranked(robot, target), attach, True, Counter(), make_way=False)
            return found is not None
        finally:
            del self.holding[robot]
            self.feet[robot] = foot
            self.state.move(robot, here)

    def _keep(self, cell: Cell) -> None:
        """Plan as if a block lay on the kept hand-off ``cell`` (a stand-in, serial -1)."""
        if cell not in self.state.loose and not self.state.in_the_way(cell):
            self.state.put(cell, top_face((cell[0], cell[1], cell[2] - 1)), loose=True, block=-1)
            self.work.add(cell, loose=True, block=-1)
            self._kept.add(cell)

    def _unkeep(self, cell: Cell) -> None:
        if cell in self._kept:
            self._kept.discard(cell)
            self.state.take(cell)
            self.work.take(cell)

    def _hand_over(self, carrier: int, receiver: int, u: int, s: int, block: int, ferry: FerryNetwork) -> bool:
        """Hand the block from ``carrier`` to ``receiver`` at the first free cell both can really
        work from (the carrier places, the receiver picks); False when there is none."""
        for k, hand in enumerate(self.handoff_cells(u, s, ferry)):
            if k >= WALK_TRIES:
                return False
            below = top_face((hand[0], hand[1], hand[2] - 1))
            drop = self._reach(carrier, self.ranked(carrier, hand), below, True, Counter(), tries=1,
                               make_way=False)     # a hand-off is optional: no one steps aside for it
            if drop is None:
                continue
            take = self._reach(receiver, self.ranked(receiver, hand), top_face(hand), False, Counter(), tries=1)
            if take is None or take[0] == drop[0]:
                continue
            self.place(carrier, hand, "handoff", block, found=drop)
            # re-checked now that the carrier stands at its drop stance (the earlier check was before)
            self.pick(receiver, hand, "handoff", block, found=self._pick_stance(receiver, hand, Counter()) or take)
            return True
        return False

    def deliver(self, target: Cell, division: int, route: Sequence[int], staffed: Mapping[int, int],
                feed: Column, ferry: FerryNetwork, feeder: int | None = None, relays: Sequence[int] = ()) -> None:
        """Feed one block and carry it along ``route`` (division ids from the feeding division)
        to ``target``. The robot at the feed (``feeder``, a robot without a division this round,
        else the feeding division's) picks it and, where its reach allows, hands it in place to the
        division's robot, who fetches it (lean feeding): always from a ``feeder``, else when the
        estimate says the robot at the feed is busier than the builder (`clock`). On the way the
        ``relays`` (robots with neither a division nor a feed), then, with one feed, the robots of
        the staffed divisions on the route that the estimate has free before the builder (the
        brigade's stations; with several feeds they slowed pyramid-316 with 8 robots from 4.3 h
        to 5.7 h), take it in turn, each from a stance at least `RELAY_GAIN` nearer ``target``
        than the last, and hand it on in place; one that cannot is passed over. Otherwise each
        staffed division's robot carries it to a hand-off toward the next staffed division (the
        paper's brigade; a feeder without a division hands it toward the feeding division);
        unstaffed divisions are crossed by the carrier; if no hand-off cell works the carrier goes
        on itself."""
        block = self.blocks
        self.blocks += 1
        chain = [d for d in route if d in staffed]
        if not chain or chain[-1] != division:
            raise RuntimeError(f"planner bug: division {division} is not staffed")
        cell = self._fed(feed, block)
        carrier = staffed[chain[0]] if feeder is None else feeder
        self.pick(carrier, cell, "feed", block)
        builder = staffed[division]
        lean = self.lean and carrier != builder and (feeder is not None
                                                      or self.clock[carrier] >= self.clock[builder])
        if lean:
            helpers = [staffed[d] for d in chain[:-1] if staffed[d] != carrier
                       and self.clock[staffed[d]] < self.clock[builder]] if len(self.site.feeds) == 1 else []
            for receiver in [*relays, *helpers, builder]:
                if self._hand_over_lean(carrier, receiver, division, target, block, relay=receiver != builder):
                    carrier = receiver
            if carrier == builder:
                self.place(builder, target, "build", block)   # the builder fetched it from the feeder
                return
        if carrier != staffed[chain[0]] and self._hand_over(carrier, staffed[chain[0]], chain[0], chain[0], block,
                                                            ferry):
            carrier = staffed[chain[0]]
        pos = {d: k for k, d in enumerate(route)}
        for s in chain[1:]:
            if self._hand_over(carrier, staffed[s], route[pos[s] - 1], s, block, ferry):
                carrier = staffed[s]
        self.place(carrier, target, "build", block)


def spanned(a: Cell, b: Cell) -> Iterable[Column]:
    """The columns a step from cell ``a`` to cell ``b`` passes over (their bounding box)."""
    for x in range(min(a[0], b[0]), max(a[0], b[0]) + 1):
        for y in range(min(a[1], b[1]), max(a[1], b[1]) + 1):
            yield x, y


def _short(exc: Exception) -> str:
    text = str(exc)
    return text.split(";")[0][:120]


def _reasons(reasons: Counter) -> str:
    """The two commonest reasons, and the commonest walk's if it is not one of them (a walk is
    tried only from a stance that grips: it names what was in the way of one that did)."""
    top = reasons.most_common(2)
    walk = next(((why, n) for why, n in reasons.most_common() if why.startswith("walk")), None)
    if walk is not None and walk not in top:
        top.append(walk)
    return "; ".join(f"{n}x {why}" for why, n in top) or "no usable stance"
