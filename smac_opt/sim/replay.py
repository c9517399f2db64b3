"""Replay a simulation event log without the executor: an independent check of a run.

The checker reads only the log. It shares no code with the executor, the
planner or Face*: it rebuilds the block ledger, every robot's feet and the
solid structure from the events, and reports each event that breaks physics
(a block in two places, a foot on a covered face, a pick out of reach, a
step faster than the clock allows). Only the lattice, the robot geometry and
the closed-form IK (`kinematics.ik`) are shared, for reach.

Event schema, version 1
-----------------------
A log is JSON Lines (`replay_file`) or a list of dicts (`replay`). Every
event has ``"t"`` (s, the end time of the action), ``"robot"`` (int, or null
for the operator) and ``"event"`` (its name). Cells are ``[x, y, z]``; faces
are strings ``"x,y,z,dir"`` such as ``"3,4,0,+z"`` (`Face.parse`). Times
never decrease along the log.

``site`` (first line, robot null)
    ``version`` 1; ``floor`` ``[x0, y0, x1, y1]``, inclusive floor columns,
    whose cells ``(x, y, -1)`` are solid; ``feeds`` ``[[x, y], ...]``;
    ``homes`` ``[[x, y, -1], ...]``; ``blueprint`` ``[[x, y, z], ...]``, the
    cells to build, once each; ``scaffold`` (optional) ``[[x, y, z], ...]``, cells
    built and then taken out again; ``robots`` ``[{"id", "anchor", "anchor_foot"}]``,
    each docked by ``anchor_foot`` (1 or 2) on ``anchor``, the other foot free;
    ``geometry``, the `InchwormGeometry` fields; ``timing`` ``{"mode": "paper"
    | "ompl", "step_s", "engage_s", "disengage_s"}`` (s).
``fed`` (robot null)
    ``block`` (a new int id, or one the operator took back) and ``cell``: the
    operator sets the block loose on a feed column, in the empty cell on top
    of it (the cell below solid).
``unfed`` (robot null)
    ``block``, ``cell``: the operator takes a block lying loose on a feed
    back (to feed a recovered block first); it is fed again later.
``step``
    ``start`` (s); ``anchor``, ``anchor_foot``: the docked foot that stays;
    ``foot``, the other foot, moves ``from`` (its face, or null if free)
    ``to`` a face; ``carrying`` (block id or null), ``carry_foot`` (1, 2 or
    null). A carried block's male face is what docks (it sits between foot
    and face). Afterwards both feet are docked, ``to`` is the anchor and
    ``foot`` the anchored foot: the next step moves the other foot, or, while
    both feet are docked, this one (anchored on the other: a walk re-planned
    mid-way).
``step-failed``
    The fields of a step; the robot is exactly as before. Only its time counts.
``lifted``
    ``start``, ``foot``, ``face``: after a walk the trailing (non-anchored)
    foot lifts off ``face`` (at least ``disengage_s``); it is then free.
``picked``
    ``start``, ``block``, ``cell`` (where it lay loose), ``stance`` (the
    anchored face), ``foot`` (the non-anchored foot; a face it was docked on
    is released). Afterwards that foot holds the block, in the air.
``placed`` (permanent, ``"purpose": "build"``) and ``handed-off`` (left loose)
    ``start``, ``block``, ``cell``, ``attach`` (the solid face the block's
    male face is set against; for a hand-off the +z face of the cell below),
    ``stance``, ``foot`` (the one holding the block). Afterwards that foot is
    free and holds nothing.
``removed``
    ``start``, ``block``, ``cell``, ``attach``, ``stance``, ``foot``: the robot
    takes a placed (failed) block out of its cell, the reverse of setting it
    against ``attach``: no block is set against it and no foot stands on it.
    Afterwards that foot holds it and the cell is empty. A scaffold block may have
    blocks set against it (smart scaffolding releases them); it is pulled out
    away from ``attach`` (the cell that way must be empty), and afterwards every
    placed block still holds to the floor through shared faces.
``returned``
    ``start``, ``block``, ``cell`` (a feed), ``stance``, ``foot``: at a feed the
    operator takes the block the foot holds (at least ``disengage_s``); it has
    left the run, or with ``again`` (optional, true) the operator keeps it to
    feed again.
``robot-stopped``
    The operator lifts the robot off; it never acts again. ``recovered`` (block
    id or null): the block it held, which the operator takes to feed again;
    ``collected`` (optional): a removed block it held, which leaves the run. It
    must hold no other block.
``done``
    The robot finished. Other names (``update``, ``no-path``, ``moved`` ...) are ignored.

Checks
------
Ledger: each block is at a feed or loose on a cell, in one foot, or placed;
a cell holds one block; picks take a block from where it lies; placements
go into empty blueprint cells, against a solid face (floor or placed block,
never a loose one) that faces the cell; a removal takes a placed block no
other is set against and no foot stands on; at the end nothing is loose or
carried, none is left with the operator, every blueprint cell is placed and no
scaffold block is left. Feet: steps start from the
anchored face and foot, ``from`` is where the moving foot is, the carry
fields match what the robot holds, docked faces are exposed and no face is
docked by two feet; no block is set into a cell a docked face looks into.
Reach: picks, placements and strides have an IK branch within the joint
limits for some dowel yaw. Timing: a robot's actions do not overlap and
last at least their minimum (paper mode: ``step_s``, less ``disengage_s``
from a free foot; ompl mode: ``engage_s`` plus ``disengage_s`` from a docked
foot; picks, placements and removals ``engage_s + disengage_s``, a return
``disengage_s``), to 1e-6 s.
"""

from __future__ import annotations

import json
from collections.abc import Iterable
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path

from ..design.geometry import InchwormGeometry
from ..errors import SmacError
from ..kinematics.docking import Carry, Dock, Foot
from ..kinematics.ik import solve_ik_docks
from ..lattice import Cell, Direction, Face

SCHEMA_VERSION = 1
TIME_TOL_S = 1e-6
"""s: slack on every timing comparison (the executor rounds times to 1 us)."""
ACTIONS = frozenset({"step", "step-failed", "lifted", "picked", "placed", "handed-off", "removed", "returned"})
"""Events that occupy a robot from ``start`` to ``t``."""


@dataclass(frozen=True)
class ReplayReport:
    """The outcome of a replay: ``ok`` when no violation was found.

    ``violations`` holds at most ``max_violations`` messages, plus one line
    counting the rest; ``placed`` counts blocks placed permanently,
    ``required`` the blueprint cells, ``steps`` the successful steps;
    ``makespan_s`` is the time of the last event (s).
    """

    ok: bool
    violations: tuple[str, ...]
    placed: int
    required: int
    makespan_s: float
    steps: int

    def first(self) -> str | None:
        """The first violation, or None for a clean log."""
        return self.violations[0] if self.violations else None


@dataclass
class _Robot:
    """One robot as the log has left it."""

    anchor: Face
    anchor_foot: int
    docked: dict[int, Face | None]
    held: dict[int, int | None] = field(default_factory=lambda: {1: None, 2: None})
    busy_until: float = 0.0
    stopped: bool = False


class _BadEvent(Exception):
    """An event missing a field or holding an unreadable value."""


def replay(events: Iterable[dict], *, check_reach: bool = True, max_violations: int = 50) -> ReplayReport:
    """Replay ``events`` (the site header first) and report every violation found."""
    it = iter(events)
    header = next(it, None)
    if not isinstance(header, dict) or header.get("event") != "site" or header.get("version") != SCHEMA_VERSION:
        got = header.get("event") if isinstance(header, dict) else header
        return _refused(f"line 1: the log must start with a site header (event 'site', version "
                        f"{SCHEMA_VERSION}), got {got!r}")
    try:
        run = _Replay(header, check_reach, max_violations)
    except KeyError as exc:
        return _refused(f"line 1: the site header lacks {exc}")
    except (_BadEvent, TypeError, ValueError, SmacError) as exc:
        return _refused(f"line 1: unreadable site header: {exc}")
    for ev in it:
        run.apply(ev)
    return run.report()


def replay_file(path: str | Path, *, check_reach: bool = True, max_violations: int = 50) -> ReplayReport:
    """`replay` of a JSON Lines file such as ``events.jsonl`` (blank lines skipped)."""
    events = []
    for n, line in enumerate(Path(path).read_text().splitlines(), start=1):
        if line.strip():
            try:
                events.append(json.loads(line))
            except json.JSONDecodeError as exc:
                return _refused(f"line {n}: not JSON ({exc.msg})")
    return replay(events, check_reach=check_reach, max_violations=max_violations)


def _refused(message: str) -> ReplayReport:
    return ReplayReport(False, (message,), 0, 0, 0.0, 0)


@lru_cache(maxsize=None)
def _face(text: str) -> Face:
    return Face.parse(text)


def _cell(value) -> Cell:
    x, y, z = (int(v) for v in value)
    return (x, y, z)


def _c(cell: Cell) -> str:
    return str(list(cell))


def _field(ev: dict, key: str):
    if key not in ev:
        raise _BadEvent(f"missing {key!r}")
    return ev[key]


def _opt_face(value) -> Face | None:
    return None if value is None else _face(value)


class _Replay:
    """The world as the log builds it: solid cells, loose blocks, robots, docked faces."""

    def __init__(self, header: dict, check_reach: bool, max_violations: int):
        x0, y0, x1, y1 = (int(v) for v in header["floor"])
        self.floor = (x0, y0, x1, y1)
        self.feeds = {(int(x), int(y)) for x, y in header["feeds"]}
        blueprint = [_cell(c) for c in header["blueprint"]]
        self.blueprint, self.required = set(blueprint), len(blueprint)
        self.scaffold = {_cell(c) for c in header.get("scaffold", ())}
        timing = header["timing"]
        self.mode = timing["mode"]
        if self.mode not in ("paper", "ompl"):
            raise _BadEvent(f"timing mode must be 'paper' or 'ompl', got {self.mode!r}")
        self.step_s, self.engage_s, self.disengage_s = (float(timing[k]) for k in ("step_s", "engage_s", "disengage_s"))
        self.check_reach, self.max_violations = check_reach, max_violations
        if check_reach:
            g = dict(header["geometry"])
            g["joint_limits"] = tuple(tuple(float(v) for v in p) for p in g.get("joint_limits", ()))
            self.geometry = InchwormGeometry(**g)
        self.violations: list[str] = []
        self.hidden = 0
        self.where: dict[int, tuple] = {}       # block -> ("loose", cell) | ("held", robot, foot) | ("placed", cell)
        self.placed: dict[Cell, int] = {}
        self.attached: dict[Cell, Face] = {}            # placed cell -> the face it was set against
        self.loose: dict[Cell, int] = {}
        self.owner: dict[Face, tuple[int, int]] = {}   # docked face -> (robot, foot)
        self.looking: dict[Cell, set[Face]] = {}       # cell -> docked faces looking into it
        self.reach_cache: dict[tuple, tuple[bool, str]] = {}
        self.t, self.steps = float(header.get("t", 0.0)), 0
        self.robots: dict[int, _Robot] = {}
        if len(blueprint) != len(self.blueprint):
            self.flag(0.0, "the blueprint lists a cell more than once")
        for spec in header["robots"]:
            rid, anchor, foot = int(spec["id"]), _face(spec["anchor"]), int(spec["anchor_foot"])
            self.robots[rid] = _Robot(anchor, foot, {foot: anchor, 3 - foot: None})
            self.check_dock(0.0, rid, foot, anchor)
            self.dock(rid, foot, anchor)

    # ---- bookkeeping --------------------------------------------------------------------------------
    def flag(self, t: float, message: str) -> None:
        if len(self.violations) < self.max_violations:
            self.violations.append(f"t={t:.1f} s: {message}")
        else:
            self.hidden += 1

    def solid(self, cell: Cell) -> bool:
        x0, y0, x1, y1 = self.floor
        return cell in self.placed or (cell[2] == -1 and x0 <= cell[0] <= x1 and y0 <= cell[1] <= y1)

    def content(self, cell: Cell) -> str | None:
        """What occupies ``cell`` (a placed or a loose block), in words, or None when empty."""
        if cell in self.placed:
            return f"block {self.placed[cell]} (placed)"
        if cell in self.loose:
            return f"block {self.loose[cell]} (loose)"
        return None

    def describe(self, block: int) -> str:
        """Where ``block`` is, as the end of a sentence."""
        w = self.where.get(block)
        if w is None:
            return "it was never fed"
        if w[0] == "held":
            return f"robot {w[1]} holds it in foot {w[2]}"
        if w[0] == "lifted":
            return f"it left with robot {w[1]}"
        if w[0] == "operator":
            return "the operator has it"
        if w[0] == "collected":
            return "the operator collected it"
        return f"it {'lies' if w[0] == 'loose' else 'is placed'} at {_c(w[1])}"

    def dock(self, rid: int, foot: int, face: Face) -> None:
        self.owner[face] = (rid, foot)
        self.looking.setdefault(face.facing_cell, set()).add(face)

    def undock(self, rid: int, foot: int) -> None:
        face = self.robots[rid].docked[foot]
        if face is not None and self.owner.get(face) == (rid, foot):
            del self.owner[face]
            self.looking[face.facing_cell].discard(face)
        self.robots[rid].docked[foot] = None

    def check_dock(self, t: float, rid: int, foot: int, face: Face) -> None:
        """Rules 2 and 3: ``face`` must be exposed and docked by no other foot."""
        who = f"robot {rid} docks foot {foot} on {face}"
        if not self.solid(face.cell):
            self.flag(t, f"{who}, but {_c(face.cell)} is not solid")
        elif (what := self.content(face.facing_cell)) is not None:
            self.flag(t, f"{who}, but it is covered by {what} at {_c(face.facing_cell)}")
        if face in self.owner and self.owner[face] != (rid, foot):
            r, f = self.owner[face]
            self.flag(t, f"{who}, but robot {r}'s foot {f} is docked there")

    def check_free_cell(self, t: float, who: str, cell: Cell) -> None:
        """A block may go only into an empty cell that no docked face looks into."""
        if (what := self.content(cell)) is not None:
            self.flag(t, f"{who}, but the cell already holds {what}")
        for face in sorted(self.looking.get(cell, ())):
            r, f = self.owner[face]
            self.flag(t, f"{who}, but robot {r}'s foot {f} docked on {face} looks into it")

    def reach(self, base: Face, base_foot: int, target: Face, carry: Carry) -> tuple[bool, str]:
        """Whether IK reaches ``target`` from ``base`` for some dowel yaw, cached by the relative pose."""
        rel = tuple(a - b for a, b in zip(target.cell, base.cell))
        key = (base.direction, rel, target.direction, base_foot, carry)
        if key not in self.reach_cache:
            origin = Face((0, 0, 0), base.direction)
            goal = Face(_cell(rel), target.direction)
            res = solve_ik_docks(self.geometry, Dock(origin, 0), [Dock(goal, yaw) for yaw in range(4)],
                                 base_foot=Foot(base_foot), carrying=carry)
            ok = any(r.reachable for r in res)
            self.reach_cache[key] = (ok, "" if ok else res[0].reason.value)
        return self.reach_cache[key]

    # ---- events -------------------------------------------------------------------------------------
    def apply(self, ev: dict) -> None:
        if not isinstance(ev, dict):
            self.flag(self.t, f"an event must be a JSON object, got {ev!r}")
            return
        name = ev.get("event")
        try:
            t = float(_field(ev, "t"))
            if t < self.t - TIME_TOL_S:
                self.flag(t, f"event {name!r} comes after t={self.t:.1f} s (times must not decrease)")
            self.t = max(self.t, t)
            handler = _HANDLERS.get(name)
            if handler is None:
                if name == "site":
                    self.flag(t, "a second site header")
                return
            rid = ev.get("robot")
            if handler not in (_Replay.fed, _Replay.unfed):         # the operator's
                if rid not in self.robots:
                    raise _BadEvent(f"unknown robot {rid!r}")
                if self.robots[rid].stopped:
                    self.flag(t, f"robot {rid} acts ({name!r}) after it was stopped")
                    return
                if name in ACTIONS:
                    self.check_time(t, rid, ev)
            handler(self, t, rid, ev)
        except (_BadEvent, KeyError, TypeError, ValueError, SmacError) as exc:
            self.flag(self.t, f"robot {ev.get('robot')}: unreadable {name!r} event ({exc})")

    def check_time(self, t: float, rid: int, ev: dict) -> None:
        """Rule 5: actions do not overlap and last at least their minimum."""
        robot, name, start = self.robots[rid], ev["event"], float(_field(ev, "start"))
        if start < robot.busy_until - TIME_TOL_S:
            self.flag(t, f"robot {rid}'s {name} starts at {start:.1f} s, before its previous action "
                         f"ended at {robot.busy_until:.1f} s")
        if name in ("step", "step-failed"):
            docked = _field(ev, "from") is not None
            if self.mode == "paper":
                least = self.step_s - (0.0 if docked else self.disengage_s)
            else:
                least = self.engage_s + (self.disengage_s if docked else 0.0)
        elif name in ("lifted", "returned"):
            least = self.disengage_s
        else:
            least = self.engage_s + self.disengage_s
        if t - start < least - TIME_TOL_S:
            self.flag(t, f"robot {rid}'s {name} lasts {t - start:.1f} s, less than the minimum "
                         f"{least:.1f} s ({self.mode} timing)")
        robot.busy_until = max(robot.busy_until, t)

    def fed(self, t: float, rid, ev: dict) -> None:
        block, cell = int(_field(ev, "block")), _cell(_field(ev, "cell"))
        who = f"operator feeds block {block} at {_c(cell)}"
        if block in self.where and self.where[block][0] != "operator":
            self.flag(t, f"{who}, but block {block} already exists ({self.describe(block)})")
        if cell[:2] not in self.feeds:
            self.flag(t, f"{who}, but {list(cell[:2])} is not a feed")
        below = (cell[0], cell[1], cell[2] - 1)
        if not self.solid(below):
            self.flag(t, f"{who}, but the cell below, {_c(below)}, is not solid")
        self.check_free_cell(t, who, cell)
        self.set_loose(block, cell)

    def unfed(self, t: float, rid, ev: dict) -> None:
        block, cell = int(_field(ev, "block")), _cell(_field(ev, "cell"))
        if self.loose.get(cell) != block or cell[:2] not in self.feeds:
            self.flag(t, f"operator takes block {block} back from {_c(cell)}, but {self.describe(block)}")
        self.take(block)
        self.where[block] = ("operator",)

    def step(self, t: float, rid: int, ev: dict) -> None:
        robot = self.robots[rid]
        anchor, anchor_foot, foot = _face(_field(ev, "anchor")), int(_field(ev, "anchor_foot")), int(_field(ev, "foot"))
        src, to = _opt_face(_field(ev, "from")), _face(_field(ev, "to"))
        carrying, carry_foot = _field(ev, "carrying"), _field(ev, "carry_foot")
        who = f"robot {rid} steps foot {foot} from {src or 'free'} to {to}"
        if anchor_foot != robot.anchor_foot and robot.docked.get(anchor_foot) == anchor \
                and robot.docked.get(robot.anchor_foot) == robot.anchor:
            robot.anchor, robot.anchor_foot = anchor, anchor_foot     # both feet docked: either may lift
        if anchor != robot.anchor:
            self.flag(t, f"{who} with anchor {anchor}, but it is anchored on {robot.anchor}")
        if anchor_foot != robot.anchor_foot:
            self.flag(t, f"{who} with anchor foot {anchor_foot}, but its anchored foot is {robot.anchor_foot}")
        if foot != 3 - anchor_foot:
            self.flag(t, f"{who}, but with anchor foot {anchor_foot} it must move foot {3 - anchor_foot}")
        if src != robot.docked.get(foot):
            now = robot.docked.get(foot)
            self.flag(t, f"{who}, but that foot is {'free' if now is None else f'docked on {now}'}")
        holds = {f: b for f, b in robot.held.items() if b is not None}
        claimed = {} if carrying is None else {int(carry_foot): int(carrying)}
        if holds != claimed:
            self.flag(t, f"{who} carrying {_holding(claimed)}, but it holds {_holding(holds)}")
        self.check_dock(t, rid, foot, to)
        if self.check_reach:
            carry = Carry.NONE if carry_foot is None else Carry.TIP if int(carry_foot) == foot else Carry.BASE
            ok, why = self.reach(anchor, anchor_foot, to, carry)
            if not ok:
                self.flag(t, f"{who}: out of reach from {anchor} ({why}, carry {carry.value})")
        self.undock(rid, foot)
        robot.docked[foot] = to
        self.dock(rid, foot, to)
        robot.anchor, robot.anchor_foot = to, foot
        self.steps += 1

    def step_failed(self, t: float, rid: int, ev: dict) -> None:
        """The robot is as before: only its time (already checked) counts."""

    def lifted(self, t: float, rid: int, ev: dict) -> None:
        """The trailing foot lifts off ``face`` after a walk: the robot stands on its anchored foot."""
        robot = self.robots[rid]
        foot, face = int(_field(ev, "foot")), _face(_field(ev, "face"))
        if foot == robot.anchor_foot:
            self.flag(t, f"robot {rid} lifts foot {foot} off {face}, but that is its anchored foot")
        elif robot.docked.get(foot) != face:
            now = robot.docked.get(foot)
            self.flag(t, f"robot {rid} lifts foot {foot} off {face}, but that foot is "
                         f"{'free' if now is None else f'docked on {now}'}")
        self.undock(rid, foot)

    def picked(self, t: float, rid: int, ev: dict) -> None:
        robot = self.robots[rid]
        block, cell, foot = int(_field(ev, "block")), _cell(_field(ev, "cell")), int(_field(ev, "foot"))
        stance = _face(_field(ev, "stance"))
        who = f"robot {rid} picks block {block} at {_c(cell)}"
        if self.where.get(block) != ("loose", cell):
            self.flag(t, f"{who}, but {self.describe(block)}")
        if robot.held.get(foot) is not None:
            self.flag(t, f"{who} with foot {foot}, but that foot already holds block {robot.held[foot]}")
        below = Face((cell[0], cell[1], cell[2] - 1), Direction.PZ)
        self.check_stance(t, rid, who, stance, foot, below)
        self.take(block)
        self.undock(rid, foot)
        robot.held[foot] = block
        self.where[block] = ("held", rid, foot)

    def set_down(self, t: float, rid: int, ev: dict) -> None:
        """``placed`` and ``handed-off``: the block leaves the foot for a cell."""
        name = ev["event"]
        block, cell, foot = int(_field(ev, "block")), _cell(_field(ev, "cell")), int(_field(ev, "foot"))
        attach, stance = _face(_field(ev, "attach")), _face(_field(ev, "stance"))
        verb = "places" if name == "placed" else "hands off"
        who = f"robot {rid} {verb} block {block} at {_c(cell)}"
        if self.where.get(block) != ("held", rid, foot):
            self.flag(t, f"{who} with foot {foot}, but {self.describe(block)}")
        self.check_free_cell(t, who, cell)
        if name == "placed" and cell not in self.blueprint and cell not in self.scaffold:
            self.flag(t, f"{who}, but the cell is not in the blueprint")
        below = Face((cell[0], cell[1], cell[2] - 1), Direction.PZ)
        if name == "handed-off" and attach != below:
            self.flag(t, f"{who} against {attach}, but a hand-off sits on the +z face below, {below}")
        if attach.facing_cell != cell:
            self.flag(t, f"{who} against {attach}, but that face looks into {_c(attach.facing_cell)}")
        if not self.solid(attach.cell):
            what = self.content(attach.cell) or "nothing"
            self.flag(t, f"{who} against {attach}, but {_c(attach.cell)} is not solid (it holds {what})")
        self.check_stance(t, rid, who, stance, foot, attach)
        self.take(block)
        if name == "placed":
            self.placed.setdefault(cell, block)
            self.attached.setdefault(cell, attach)
            self.where[block] = ("placed", cell)
        else:
            self.set_loose(block, cell)

    def removed(self, t: float, rid: int, ev: dict) -> None:
        robot = self.robots[rid]
        block, cell, foot = int(_field(ev, "block")), _cell(_field(ev, "cell")), int(_field(ev, "foot"))
        attach, stance = _face(_field(ev, "attach")), _face(_field(ev, "stance"))
        who = f"robot {rid} takes block {block} out of {_c(cell)}"
        if self.where.get(block) != ("placed", cell):
            self.flag(t, f"{who}, but {self.describe(block)}")
        if robot.held.get(foot) is not None:
            self.flag(t, f"{who} with foot {foot}, but that foot already holds block {robot.held[foot]}")
        scaffold = cell in self.scaffold
        if scaffold:
            away = tuple(2 * c - a for c, a in zip(cell, attach.cell))
            if attach.facing_cell != cell:
                self.flag(t, f"{who} away from {attach}, but that face looks into {_c(attach.facing_cell)}")
            elif self.content(away) is not None or self.solid(away):
                self.flag(t, f"{who} toward {_c(away)}, but that cell holds {self.content(away) or 'the floor'}")
        elif self.attached.get(cell) != attach:
            self.flag(t, f"{who} against {attach}, but it was set against {self.attached.get(cell)}")
        on = sorted(c for c, a in self.attached.items() if a.cell == cell)
        if on and not scaffold:
            self.flag(t, f"{who}, but block {self.placed[on[0]]} at {_c(on[0])} is set against it")
        for face, (r, f) in sorted(self.owner.items()):
            if face.cell == cell:
                self.flag(t, f"{who}, but robot {r}'s foot {f} stands on it ({face})")
        del self.placed[cell], self.attached[cell]      # reach is checked with the cell empty
        if scaffold and (loose := self.ungrounded()):
            self.flag(t, f"{who}, and {len(loose)} placed block(s) no longer hold to the floor, "
                         f"first {_c(loose[0])}")
        self.check_stance(t, rid, who, stance, foot, attach)
        self.where.pop(block, None)
        self.undock(rid, foot)
        robot.held[foot] = block
        self.where[block] = ("held", rid, foot)

    def ungrounded(self) -> list[Cell]:
        """Placed blocks with no chain of shared faces down to a block on the floor."""
        seen = {c for c in self.placed if c[2] == 0}
        todo = list(seen)
        while todo:
            x, y, z = todo.pop()
            for n in ((x + 1, y, z), (x - 1, y, z), (x, y + 1, z), (x, y - 1, z), (x, y, z + 1), (x, y, z - 1)):
                if n in self.placed and n not in seen:
                    seen.add(n)
                    todo.append(n)
        return sorted((c for c in self.placed if c not in seen), key=lambda c: (c[2], c[1], c[0]))

    def returned(self, t: float, rid: int, ev: dict) -> None:
        robot = self.robots[rid]
        block, cell, foot = int(_field(ev, "block")), _cell(_field(ev, "cell")), int(_field(ev, "foot"))
        stance = _face(_field(ev, "stance"))
        who = f"robot {rid} hands block {block} to the operator at {_c(cell)}"
        if self.where.get(block) != ("held", rid, foot):
            self.flag(t, f"{who} with foot {foot}, but {self.describe(block)}")
        if cell[:2] not in self.feeds:
            self.flag(t, f"{who}, but {list(cell[:2])} is not a feed")
        if stance != robot.anchor:
            self.flag(t, f"{who} from stance {stance}, but it is anchored on {robot.anchor}")
        self.take(block)
        self.where[block] = ("operator",) if ev.get("again") else ("collected",)  # "again": to be fed again

    def check_stance(self, t: float, rid: int, who: str, stance: Face, foot: int, target: Face) -> None:
        """Rules 2 and 4 for a pick or a placement: anchored stance, the free foot, reach to ``target``."""
        robot = self.robots[rid]
        if stance != robot.anchor:
            self.flag(t, f"{who} from stance {stance}, but it is anchored on {robot.anchor}")
        if foot != 3 - robot.anchor_foot:
            self.flag(t, f"{who} with foot {foot}, but that is its anchored foot")
        if self.check_reach:
            ok, why = self.reach(stance, robot.anchor_foot, target, Carry.TIP)
            if not ok:
                self.flag(t, f"{who} from stance {stance}: {target} is out of reach ({why})")

    def robot_stopped(self, t: float, rid: int, ev: dict) -> None:
        robot = self.robots[rid]
        recovered, collected = ev.get("recovered"), ev.get("collected")
        for foot, block in robot.held.items():
            if block is not None:
                if block not in (recovered, collected):
                    self.flag(t, f"robot {rid} is lifted off holding block {block} in foot {foot}")
                self.where[block] = (("operator",) if block == recovered else ("collected",) if block == collected
                                     else ("lifted", rid))
                robot.held[foot] = None
        if recovered is not None and self.where.get(recovered) != ("operator",):
            self.flag(t, f"the operator recovers block {recovered} from robot {rid}, but {self.describe(recovered)}")
        for foot in (1, 2):
            self.undock(rid, foot)
        robot.stopped = True

    def done(self, t: float, rid: int, ev: dict) -> None:
        """A marker: the robot has no more work."""

    def take(self, block: int) -> None:
        """Lift ``block`` from where the ledger has it: after a violation the log's word is taken."""
        w = self.where.pop(block, None)
        if w is not None and w[0] == "loose" and self.loose.get(w[1]) == block:
            del self.loose[w[1]]
        elif w is not None and w[0] == "held" and self.robots[w[1]].held[w[2]] == block:
            self.robots[w[1]].held[w[2]] = None

    def set_loose(self, block: int, cell: Cell) -> None:
        self.loose.setdefault(cell, block)
        self.where[block] = ("loose", cell)

    # ---- the end ------------------------------------------------------------------------------------
    def report(self) -> ReplayReport:
        t = self.t
        for block, w in sorted(self.where.items()):
            if w[0] == "loose":
                self.flag(t, f"at the end, block {block} lies loose at {_c(w[1])}")
            elif w[0] == "held":
                self.flag(t, f"at the end, robot {w[1]} still holds block {block} in foot {w[2]}")
            elif w[0] == "operator":
                self.flag(t, f"at the end, block {block} is still with the operator")
        missing = sorted((c for c in self.blueprint if c not in self.placed), key=lambda c: (c[2], c[1], c[0]))
        if missing:
            more = f" and {len(missing) - 5} more" if len(missing) > 5 else ""
            self.flag(t, f"at the end, {len(missing)} blueprint cell(s) never placed: "
                         f"{', '.join(_c(c) for c in missing[:5])}{more}")
        left = sorted((c for c in self.scaffold if c in self.placed), key=lambda c: (c[2], c[1], c[0]))
        if left:
            self.flag(t, f"at the end, {len(left)} scaffold block(s) still stand, first at {_c(left[0])}")
        shown = tuple(self.violations) + ((f"... and {self.hidden} more violation(s)",) if self.hidden else ())
        placed = sum(1 for w in self.where.values() if w[0] == "placed")
        return ReplayReport(not shown, shown, placed, self.required, t, self.steps)


def _holding(held: dict[int, int]) -> str:
    return " and ".join(f"block {b} in foot {f}" for f, b in sorted(held.items())) or "nothing"


_HANDLERS = {
    "fed": _Replay.fed,
    "unfed": _Replay.unfed,
    "step": _Replay.step,
    "step-failed": _Replay.step_failed,
    "lifted": _Replay.lifted,
    "picked": _Replay.picked,
    "placed": _Replay.set_down,
    "handed-off": _Replay.set_down,
    "removed": _Replay.removed,
    "returned": _Replay.returned,
    "robot-stopped": _Replay.robot_stopped,
    "done": _Replay.done,
}
