"""One scene description of a run, shared by the HTML viewer (`web`) and the video (`video`).

A `Scene` is what both renderers draw, in block sides ``L`` (cell ``(x, y, z)``
spans ``[x, x+1] x [y, y+1] x [z, z+1]``, z up) and simulated seconds:

* **blocks**: every physical block and its *changes*: at time ``t`` (s, the
  event's end time, as `sim.replay` reads the log) block ``b`` takes palette
  state ``s`` in cell ``(x, y, z)``, or rides in robot ``r``'s foot ``f``, or
  leaves the scene (state 0). Between changes nothing about a block changes.
* **robots**: per robot, a `RobotTrack` of FK samples (`viz.poses`): times
  (s), the seven chain points and both soles' axes, interpolated linearly.
* **events**: per robot, its block events (pick, place, hand-off, removal,
  return, stop), for "jump to the next event".
* **verdict** (runs): success, or the failure, from the run's summary.json
  (`verdict_of`); without one, what the log alone shows.

Both renderers list the same legend (`legend`), frame the same box (floor,
feeds, structure: `Scene.structure_bounds`) and draw the same blocks
(`Scene.drawn_at`: never two boxes in one cell).

From a run log (`run_scene`), block states are: *placed* (LED green,
"incorporated", paper §III-C), *loose* at a feed or a hand-off cell (LED
flashing yellow, "waiting to be added"), *carried*, and *offline* (a placed
block the log reports offline: LED red). The log (schema v1) records no LED
changes itself; an event ``{"event": "led", "cell": [x, y, z], "led":
"green" | "flashing yellow" | "flashing red"}`` recolours a placed block if a
log carries one.

Where the log is silent about the robot (dowel yaw, the swing between checkpoints), `viz.poses`
says what is assumed.
"""

from __future__ import annotations

import json
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..design.geometry import InchwormGeometry
from ..errors import InvalidInputError
from ..lattice import Cell, Direction, Face
from .poses import DEFAULT_STANDOFF, POINTS, RobotPoser, RobotTrack, face_of

__all__ = ["Scene", "RobotTrack", "run_scene", "load_run", "read_events", "blocks_scene", "verdict_of", "legend",
           "POINTS", "RUN_PALETTE"]


GONE = 0
"""Palette state 0: the block is not in the scene (not fed yet, or taken away)."""
RUN_PALETTE: tuple[tuple[str, str], ...] = (
    ("gone", "#000000"),
    ("placed (LED green)", "#2ca02c"),
    ("loose (LED flashing yellow)", "#f2c500"),
    ("carried", "#ff7f0e"),
    ("offline (LED red)", "#d62728"),
    ("scaffold", "#7f7fbf"),
)
"""(name, colour) of each block state of a run scene, indexed by state code."""
PLACED, LOOSE, CARRIED, OFFLINE, SCAFFOLD = 1, 2, 3, 4, 5
LED_STATES = {"green": PLACED, "flashing yellow": LOOSE, "flashing red": OFFLINE}
EVENT_KINDS = ("picked", "placed", "handed-off", "removed", "returned", "robot-stopped", "step-failed")
"""Robot events listed for "jump to the next event", by kind code."""
OVERLAP = 0.94
"""Two blocks whose centres are nearer than this (L, on every axis) would be drawn in one another
(the viewer's boxes are 0.94 L): `Scene.drawn_at` hides the resting one under a carried one."""
ROBOT_COLOURS = ("#1f77b4", "#9467bd", "#e377c2", "#17becf", "#8c564b", "#bcbd22", "#7f7f7f", "#ff9896")


@dataclass(frozen=True, eq=False)
class Scene:
    """What the viewer and the video draw (see the module docstring); lengths in L, times in s.

    ``blocks``: block ids (B,); ``changes``: ``t`` (C,) s sorted, ``block`` (C,) index into
    ``blocks``, ``state`` (C,) palette code, ``cell`` (C, 3), ``carrier`` (C,) robot * 2 + foot - 1
    while carried (else -1); ``palette``: (name, colour) per state; ``floor``: (x0, y0, x1, y1)
    inclusive columns or None; ``feeds``: columns; ``events``: per robot (t, kind code, block id)
    arrays; ``paths``: polylines (name, colour, (n, 3) points in L); ``info``: per-block
    (placed_t s or nan, placed_by robot or -1); ``labels``: optional per-block hover text.
    """

    title: str
    t_end: float
    blocks: np.ndarray
    changes: dict[str, np.ndarray]
    palette: tuple[tuple[str, str], ...]
    robots: tuple[RobotTrack, ...] = ()
    floor: tuple[int, int, int, int] | None = None
    feeds: tuple[tuple[int, int], ...] = ()
    events: tuple[dict[str, np.ndarray], ...] = ()
    paths: tuple[tuple[str, str, np.ndarray], ...] = ()
    info: dict[str, np.ndarray] = field(default_factory=dict)
    labels: tuple[str, ...] | None = None
    time_label: str = "time"
    kind: str = "run"
    verdict: tuple[str, str] | None = None
    """A run's outcome: (``"success"`` | ``"failed"`` | ``"unknown"``, one line of text); `verdict_of`."""

    def states_at(self, time: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Every block's (state (B,), cell (B, 3), carrier (B,)) after all changes with t <= ``time``."""
        n = len(self.blocks)
        state = np.zeros(n, dtype=np.int64)
        cell = np.zeros((n, 3), dtype=np.int64)
        carrier = np.full(n, -1, dtype=np.int64)
        c = self.changes
        k = int(np.searchsorted(c["t"], time + 1e-9, side="right"))
        # the last change of each block among the first k
        idx = c["block"][:k]
        last = np.full(n, -1, dtype=np.int64)
        last[idx] = np.arange(k)  # later indices overwrite earlier ones
        has = last >= 0
        state[has] = c["state"][last[has]]
        cell[has] = c["cell"][last[has]]
        carrier[has] = c["carrier"][last[has]]
        return state, cell, carrier

    def block_positions_at(self, time: float) -> tuple[np.ndarray, np.ndarray]:
        """(centres (B, 3) in L, state (B,)) at ``time``; carried blocks hang under their foot's sole."""
        state, cell, carrier = self.states_at(time)
        return self._centres(time, cell, carrier), state

    def _centres(self, time: float, cell: np.ndarray, carrier: np.ndarray) -> np.ndarray:
        centre = cell.astype(float) + 0.5
        for i in np.flatnonzero(carrier >= 0):
            rid, foot = divmod(int(carrier[i]), 2)
            pts, axes = self.robots[rid].at(time)
            sole = pts[0] if foot == 0 else pts[POINTS - 1]
            centre[i] = sole - 0.5 * axes[foot, 1]
        return centre

    def drawn_at(self, time: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(centres (B, 3) in L, state (B,), drawn (B,) bool) at ``time``: `block_positions_at`, with a
        block lying in a cell that a carried block still overlaps (the next block fed into a feed cell
        the carrier has not yet lifted out of, a block lying where a deadlocked carrier holds one)
        not drawn, so that no two boxes share a cell. The viewer applies the same rule."""
        state, cell, carrier = self.states_at(time)
        centre = self._centres(time, cell, carrier)
        drawn = state != GONE
        carried = np.flatnonzero(drawn & (carrier >= 0))
        if len(carried):
            resting = np.flatnonzero(drawn & (carrier < 0))
            for i in carried:
                near = np.abs(centre[resting] - centre[i]).max(axis=1) < OVERLAP
                drawn[resting[near]] = False
        return centre, state, drawn

    def structure_bounds(self, headroom: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
        """(lo, hi) corners (L) of the floor, the feeds and every cell a block rests in, ``headroom``
        (L) above the top for the robots standing there: what a renderer's first view frames."""
        cells = self.changes["cell"][self.changes["carrier"] < 0].astype(float)
        pts = [cells, cells + 1]
        if self.floor is not None:
            x0, y0, x1, y1 = self.floor
            pts.append(np.array([[x0, y0, 0.0], [x1 + 1, y1 + 1, 0.0]]))
        if self.feeds:
            f = np.array([[x, y, 0.0] for x, y in self.feeds])
            pts += [f, f + [1.0, 1.0, 0.0]]
        pts = [p for p in pts if len(p)]
        if not pts:
            return self.bounds()
        allp = np.vstack(pts)
        return allp.min(axis=0), allp.max(axis=0) + [0.0, 0.0, headroom]

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """(lo, hi) corners (L) of everything drawn: floor, every cell any block visits, robot samples."""
        pts = [self.changes["cell"].astype(float), self.changes["cell"].astype(float) + 1]
        if self.floor is not None:
            x0, y0, x1, y1 = self.floor
            pts.append(np.array([[x0, y0, 0.0], [x1 + 1, y1 + 1, 0.0]]))
        pts += [r.points.reshape(-1, 3) for r in self.robots]
        pts += [p for _, _, p in self.paths]
        allp = np.vstack([p for p in pts if len(p)]) if any(len(p) for p in pts) else np.zeros((1, 3))
        return allp.min(axis=0), allp.max(axis=0)


# ---- from a run's event log ------------------------------------------------------------------------

def read_events(path: str | Path) -> list[dict]:
    """The events of a JSON Lines log (blank lines skipped); a bad line is `InvalidInputError`."""
    p = Path(path)
    events = []
    with p.open(encoding="utf-8") as fh:
        for n, line in enumerate(fh, start=1):
            if line.strip():
                try:
                    events.append(json.loads(line))
                except json.JSONDecodeError as exc:
                    raise InvalidInputError(f"{p}: line {n} is not JSON ({exc.msg})") from None
    return events


def auto_substeps(steps: int) -> int:
    """Joint-space samples inside each swing for a log of ``steps`` steps: 3, then 1 over 200,000
    steps and 0 over 1,000,000 (a 17,000-block log of 134,000 steps makes a 12.5 MB page with 3)."""
    return 3 if steps <= 200_000 else 1 if steps <= 1_000_000 else 0


def verdict_of(summary: dict | None, events: Sequence[dict]) -> tuple[str, str]:
    """A run's outcome for the viewer and the video: (``"success"`` | ``"failed"`` | ``"unknown"``, text).

    From the run's ``summary`` (summary.json: ``success``, ``failure``, ``blocks_placed``,
    ``blocks_required``) when there is one; else from the log alone: fewer blueprint cells filled at
    its end than the site header names is "did not finish: N/M blocks placed", all filled is unknown
    (only the summary knows whether the run broke a rule)."""
    header = events[0] if events and isinstance(events[0], dict) else {}
    blueprint = {_cell(c) for c in header.get("blueprint", ())}
    filled: set[Cell] = set()
    for e in events[1:]:
        if isinstance(e, dict) and e.get("event") in ("placed", "picked", "removed") and "cell" in e:
            cell = _cell(e["cell"])
            (filled.add if e["event"] == "placed" else filled.discard)(cell)
    placed, required = len(filled & blueprint), len(blueprint)
    if isinstance(summary, dict) and isinstance(summary.get("success"), bool):
        n, m = summary.get("blocks_placed", placed), summary.get("blocks_required", required)
        if summary["success"]:
            return "success", f"success: {n}/{m} blocks placed"
        return "failed", f"FAILED ({n}/{m} blocks placed): {summary.get('failure') or 'see summary.json'}"
    if placed < required:
        return "failed", f"did not finish: {placed}/{required} blocks placed (no summary.json)"
    return "unknown", f"verdict unknown (no summary.json): {placed}/{required} blocks placed"


def legend(scene: Scene) -> tuple[list[tuple[str, str, tuple[int, ...]]], str]:
    """The legend both renderers show: entries (label, colour, palette states it counts) and a note.

    A run lists placed, loose and carried always (0 included), offline and scaffold when the run has
    any; other scenes list each palette entry the scene uses, a robot's shades (plan view) as one
    entry, with the note saying what the shades mean."""
    used = {int(v) for v in np.unique(scene.changes["state"])}
    groups: dict[str, list[int]] = {}
    colour: dict[str, str] = {}
    for k, (name, col) in enumerate(scene.palette):
        if k == GONE:
            continue
        always = scene.kind == "run" and k in (PLACED, LOOSE, CARRIED)
        if not (always or k in used):
            continue
        base = name.split(" (shade")[0]
        groups.setdefault(base, []).append(k)
        colour.setdefault(base, col)
    shaded = any("(shade" in name for name, _ in scene.palette)
    note = "shades of a robot's colour tell its neighbouring divisions apart" if shaded else ""
    return [(name, colour[name], tuple(codes)) for name, codes in groups.items()], note


def run_scene(events: Sequence[dict], *, title: str = "run", substeps: int | None = None,
              standoff: float = DEFAULT_STANDOFF, summary: dict | None = None) -> Scene:
    """The `Scene` of a run's event log (schema v1, `sim.replay`): block changes, FK robot tracks,
    robot events, and the verdict (`verdict_of` the run's ``summary``, summary.json, or of the log
    alone without one). ``substeps``: joint-space samples inside each swing (None: `auto_substeps`);
    ``standoff`` in L."""
    if not events or not isinstance(events[0], dict) or events[0].get("event") != "site":
        raise InvalidInputError("the event log must start with a site header (event 'site', "
                                "as `smac simulate --out` writes)")
    if substeps is None:
        substeps = auto_substeps(sum(1 for e in events if isinstance(e, dict) and e.get("event") == "step"))
    header = events[0]
    try:
        g = dict(header["geometry"])
        g["joint_limits"] = tuple(tuple(float(v) for v in p) for p in g.get("joint_limits", ()))
        geometry = InchwormGeometry(**g)
        x0, y0, x1, y1 = (int(v) for v in header["floor"])
        feeds = tuple((int(f[0]), int(f[1])) for f in header.get("feeds", ()))
        scaffold = {_cell(c) for c in header.get("scaffold", ())}
        specs = [(int(s["id"]), face_of(s["anchor"]), int(s["anchor_foot"])) for s in header["robots"]]
        timing = header.get("timing", {})
        engage, disengage = float(timing.get("engage_s", 20.0)), float(timing.get("disengage_s", 10.0))
    except (KeyError, TypeError, ValueError) as exc:
        raise InvalidInputError(f"unreadable site header: {exc}") from None
    index: dict[int, int] = {}
    ids: list[int] = []
    ch_t: list[float] = []
    ch_b: list[int] = []
    ch_s: list[int] = []
    ch_c: list[Cell] = []
    ch_r: list[int] = []
    placed_t: dict[int, float] = {}
    placed_by: dict[int, int] = {}
    cell_block: dict[Cell, int] = {}
    rid_index = {rid: k for k, (rid, _, _) in enumerate(specs)}
    cache: dict[tuple, np.ndarray] = {}  # IK branches by relative pose, shared by the robots
    poser = {rid: RobotPoser(geometry, anchor, foot, standoff, substeps, engage, disengage, cache)
             for rid, anchor, foot in specs}
    robot_events: dict[int, list[tuple[float, int, int]]] = {rid: [] for rid, _, _ in specs}
    stopped: dict[int, float] = {}

    def change(t, block, state, cell=(0, 0, 0), carrier=-1):
        if block not in index:
            index[block] = len(ids)
            ids.append(block)
        ch_t.append(t)
        ch_b.append(index[block])
        ch_s.append(state)
        ch_c.append(cell)
        ch_r.append(carrier)

    t_end = float(header.get("t", 0.0))
    for n, ev in enumerate(events[1:], start=2):
        if not isinstance(ev, dict):
            raise InvalidInputError(f"event log line {n}: not a JSON object")
        name = ev.get("event")
        try:
            t = float(ev["t"])
            t_end = max(t_end, t)
            rid = ev.get("robot")
            if name == "fed":
                change(t, int(ev["block"]), LOOSE, _cell(ev["cell"]))
            elif name == "unfed":
                change(t, int(ev["block"]), GONE)
            elif name == "led":
                cell = _cell(ev["cell"])
                if cell in cell_block and ev.get("led") in LED_STATES:
                    change(t, cell_block[cell], LED_STATES[ev["led"]], cell)
            elif name in ("block-offline",):
                cell = _cell(ev["cell"])
                if cell in cell_block:
                    change(t, cell_block[cell], OFFLINE, cell)
            elif rid in poser:
                p = poser[rid]
                carrier = 2 * rid_index[rid]
                if name in ("step", "step-failed"):
                    p.step(ev, failed=name == "step-failed")
                elif name == "lifted":
                    p.lift(ev)
                elif name in ("picked", "removed"):
                    b, cell, foot = int(ev["block"]), _cell(ev["cell"]), int(ev["foot"])
                    attach = (face_of(ev["attach"]) if name == "removed"
                              else Face((cell[0], cell[1], cell[2] - 1), Direction.PZ))
                    p.reach(ev, attach, holding=False)
                    p.held[foot] = b
                    change(t, b, CARRIED, cell, carrier + foot - 1)
                    cell_block.pop(cell, None)
                elif name in ("placed", "handed-off"):
                    b, cell, foot = int(ev["block"]), _cell(ev["cell"]), int(ev["foot"])
                    p.reach(ev, face_of(ev["attach"]), holding=True)
                    p.held[foot] = None
                    if name == "placed":
                        change(t, b, SCAFFOLD if cell in scaffold else PLACED, cell)
                        cell_block[cell] = b
                        placed_t[b], placed_by[b] = t, int(rid)
                    else:
                        change(t, b, LOOSE, cell)
                elif name == "returned":
                    b, cell, foot = int(ev["block"]), _cell(ev["cell"]), int(ev["foot"])
                    p.reach(ev, Face((cell[0], cell[1], cell[2] - 1), Direction.PZ), holding=True)
                    p.held[foot] = None
                    change(t, b, GONE)
                elif name == "robot-stopped":
                    for foot, b in list(p.held.items()):
                        if b is not None:
                            change(t, b, GONE)
                            p.held[foot] = None
                    stopped[rid] = t
                else:
                    continue
                if name in EVENT_KINDS:
                    robot_events[rid].append((float(ev.get("start", t)), EVENT_KINDS.index(name),
                                              int(ev.get("block", -1) if ev.get("block") is not None else -1)))
        except (KeyError, TypeError, ValueError) as exc:
            raise InvalidInputError(f"event log line {n}: unreadable {name!r} event ({exc})") from None
    order = np.argsort(np.asarray(ch_t, dtype=float), kind="stable")
    changes = {"t": np.asarray(ch_t, dtype=float)[order].reshape(-1),
               "block": np.asarray(ch_b, dtype=np.int64)[order].reshape(-1),
               "state": np.asarray(ch_s, dtype=np.int64)[order].reshape(-1),
               "cell": np.asarray(ch_c, dtype=np.int64).reshape(-1, 3)[order],
               "carrier": np.asarray(ch_r, dtype=np.int64)[order].reshape(-1)}
    tracks = tuple(poser[rid].track(rid, t_end, stopped.get(rid, float("inf"))) for rid, _, _ in specs)
    events_out = tuple({"t": np.array([e[0] for e in robot_events[rid]], dtype=float),
                        "kind": np.array([e[1] for e in robot_events[rid]], dtype=np.int64),
                        "block": np.array([e[2] for e in robot_events[rid]], dtype=np.int64)}
                       for rid, _, _ in specs)
    info = {"placed_t": np.array([placed_t.get(b, np.nan) for b in ids], dtype=float),
            "placed_by": np.array([placed_by.get(b, -1) for b in ids], dtype=np.int64)}
    return Scene(title=title, t_end=t_end, blocks=np.asarray(ids, dtype=np.int64), changes=changes,
                 palette=RUN_PALETTE, robots=tracks, floor=(x0, y0, x1, y1), feeds=feeds, events=events_out,
                 info=info, verdict=verdict_of(summary, events))


def load_run(run_dir: str | Path, **kwargs) -> Scene:
    """`run_scene` of ``RUN_DIR/events.jsonl`` (or of a log file given directly), titled by the folder,
    its verdict from the summary.json beside the log (if there is one and it reads)."""
    p = Path(run_dir)
    path = p / "events.jsonl" if p.is_dir() else p
    if not p.exists():
        raise InvalidInputError(f"no run at {p}: give the folder `smac simulate --out` wrote")
    if not path.is_file():
        raise InvalidInputError(f"no event log at {path}: run `smac simulate STRUCTURE --robots N --out {p}`")
    title = kwargs.pop("title", None) or (p.name if p.is_dir() else p.parent.name) or "run"
    try:
        summary = json.loads((path.parent / "summary.json").read_text(encoding="utf-8"))
    except (OSError, ValueError):
        summary = None
    return run_scene(read_events(path), title=title, summary=summary, **kwargs)


def _cell(value) -> Cell:
    x, y, z = (int(v) for v in value)
    return (x, y, z)


def blocks_scene(cells: Iterable[Cell], state: Iterable[int], palette: Sequence[tuple[str, str]], *,
                 title: str, t: Iterable[float] | None = None, labels: Sequence[str] | None = None,
                 floor=None, feeds=(), robots: Sequence[RobotTrack] = (), paths=(), t_end: float | None = None,
                 time_label: str = "time", kind: str = "static") -> Scene:
    """A `Scene` of blocks that each appear once, at ``t`` (default 0), in a palette state: for plan
    and navigation views. ``labels`` gives each block's hover text."""
    cells = [tuple(int(v) for v in c) for c in cells]
    state = [int(s) for s in state]
    times = [0.0] * len(cells) if t is None else [float(v) for v in t]
    if not (len(cells) == len(state) == len(times)):
        raise InvalidInputError("blocks_scene: cells, state and t must have the same length")
    order = np.argsort(np.asarray(times, dtype=float), kind="stable")
    n = len(cells)
    changes = {"t": np.asarray(times, dtype=float)[order].reshape(-1),
               "block": order.astype(np.int64).reshape(-1),
               "state": np.asarray(state, dtype=np.int64)[order].reshape(-1),
               "cell": np.asarray(cells, dtype=np.int64).reshape(-1, 3)[order],
               "carrier": np.full(n, -1, dtype=np.int64)}
    end = float(t_end if t_end is not None else (max(times) if times else 0.0))
    for r in robots:
        end = max(end, float(r.t[-1]))
    return Scene(title=title, t_end=end, blocks=np.arange(n, dtype=np.int64), changes=changes,
                 palette=tuple(palette), robots=tuple(robots), floor=floor, feeds=tuple(feeds),
                 events=tuple({"t": np.zeros(0), "kind": np.zeros(0, dtype=np.int64),
                               "block": np.zeros(0, dtype=np.int64)} for _ in robots),
                 paths=tuple(paths), info={"placed_t": np.asarray(times, dtype=float),
                                           "placed_by": np.full(n, -1, dtype=np.int64)},
                 labels=None if labels is None else tuple(labels), time_label=time_label, kind=kind)
