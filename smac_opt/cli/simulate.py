"""`smac simulate`: plan a structure and execute the plan with smart blocks and inchworms."""

from __future__ import annotations

import json
import os
import shutil
import signal
import sys
import tempfile
import threading
from pathlib import Path
from typing import Annotated, Optional

import typer
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn
from rich.table import Table

from ..errors import InvalidInputError, SmacError
from ..formats import atomic_write, load_structure
from ..units import parse_quantity
from . import app
from .output import check_count, check_folder_path, check_number, console, emit_json, seed_option
from .structure import (FeedingOpt, FeedOpt, PitchOpt, PropsOpt, ScaffoldMethodOpt, ScaffoldOpt, StairsOpt,
                        RepairOpt, StructureArg, UpAxisOpt, check_feeding, plan_for, repair_line, scaffold_for,
                        site_for, structure_name)

MAX_ROBOTS = 256
RUN_FILES = ("summary.json", "events.jsonl", "run.png", "run.html")
"""What `smac simulate --out` writes, all or none (run.html: the 3-D replay, `smac view`)."""


class Interrupted(SmacError):
    """Ctrl-C; the exit code is a shell's for SIGINT."""

    exit_code = 130


LINKS = {"paper": "paper", "smac-code": "smac_code"}
"""Robot geometries by name: the paper's links (B = C = 1.506 L) or the SMAC authors' code (2.143 L)."""


def geometry_named(name: str):
    from ..design import InchwormGeometry
    from ..errors import UnknownNameError

    if name not in LINKS:
        raise UnknownNameError(f"unknown --links {name!r}; choose one of {', '.join(LINKS)}")
    return getattr(InchwormGeometry, LINKS[name])()


def run_simulation(structure, robots: int, *, seed: int, claim: str, timing: str, faults: str | None,
                   show_progress: bool, feed_interval_s: float = 0.0, links: str = "paper", scaffold=None,
                   feeds=None, feeding: str = "brigade", repair: bool = False, name: str = "structure"):
    """Plan (every task checked with the real kinematics, or refused) and simulate; returns
    (plan, result, repaired). Every option is checked before the plan is made. Shared by
    `smac simulate` and `smac demo`. ``scaffold``: a `planning.scaffold.Scaffold` to build with
    and take out; ``feeds``: the ``--feed`` texts (`structure.feed_parts`), None for the default;
    ``feeding``: brigade or lean (`planning.plan.FEEDING`); ``repair``: as in `structure.plan_for`."""
    from ..planning.claims import CLAIM_RULES
    from ..sim import Faults, SimConfig, simulate

    geometry = geometry_named(links)
    config = SimConfig(timing=timing, seed=seed, feed_interval_s=feed_interval_s)
    if claim not in CLAIM_RULES:
        raise InvalidInputError(f"unknown claim rule {claim!r}; expected one of {', '.join(CLAIM_RULES)}")
    check_feeding(feeding)
    site = site_for(structure, robots, seed=seed, feeds=feeds, scaffold=scaffold)
    fault_spec = Faults.parse(faults).check(structure, robots, floor=site.floor.columns())
    columns = (TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn())
    with Progress(*columns, console=console, transient=True, disable=not show_progress) as bar:
        bar.add_task("planning (every grip and walk checked)", total=None)
        # a repaired site's floor holds the plain site's: the faults were checked on that
        plan, repaired = plan_for(structure, robots, seed=seed, feeds=feeds, scaffold=scaffold, repair=repair,
                                  name=name, claim=claim, geometry=geometry, feeding=feeding)
        bar.update(bar.task_ids[0], visible=False)
        task = bar.add_task("placing blocks", total=plan.blocks)
        result = simulate(plan, geometry, config=config, faults=fault_spec,
                          progress=lambda placed, required: bar.update(task, completed=placed, total=required))
    return plan, result, repaired


def robots_table(result) -> Table:
    """Per-robot hours by behaviour, steps, blocks ferried and busy share (moving or gripping, see
    `sim.metrics`); the title gives the makespan, the feed-aware lower bound, what binds it and the ratio."""
    bound = result.lower_bound
    binds = f", {bound.binding.replace('_', ' ')}" if bound is not None else ""
    table = Table(title=f"{'success' if result.success else 'FAILED'}: {result.blocks_placed}/"
                        f"{result.blocks_required} blocks, makespan {result.makespan_s / 3600:.2f} h, "
                        f"{result.steps} steps (lower bound {result.lower_bound_s / 3600:.2f} h{binds}; "
                        f"ratio {result.ratio_to_lower_bound:.2f})")
    for col in ("robot", "Update h", "Move h", "Wait h", "Build h", "Ferry h", "steps", "ferried", "busy"):
        table.add_column(col, justify="right")
    for r in result.robots:
        table.add_row(f"R{r['id']}" + (" (stopped)" if r["stopped"] else ""),
                      *(f"{r[b] / 3600:.2f}" for b in ("Update", "Move", "Wait", "Build", "Ferry")),
                      str(r["steps"]), str(r["ferried"]), f"{r.get('busy_fraction', 0.0):.0%}")
    return table


@app.command("simulate")
def simulate_cmd(
    structure: StructureArg,
    robots: Annotated[int, typer.Option("--robots", help="Number of inchworm robots.")],
    seed: Annotated[int, seed_option("Seed of robot starts, faults and motion planning.")] = 0,
    claim: Annotated[str, typer.Option("--claim", help="auction (paper) or optimal.")] = "auction",
    timing: Annotated[str, typer.Option(
        "--timing", help="paper: 40 s per step; ompl: planned motions + 20 s engage + 10 s disengage.")] = "paper",
    faults: Annotated[Optional[str], typer.Option(
        "--faults", help="e.g. step=0.2,loss=0.05,robot=1@600,block=3:4:0@900")] = None,
    feed: FeedOpt = None,
    feeding: FeedingOpt = "brigade",
    feed_interval: Annotated[str, typer.Option(
        "--feed-interval", help="Time between the operator's blocks at a feed (e.g. 30s; 0: at once).")] = "0s",
    out: Annotated[Optional[Path], typer.Option(
        "--out", help="Folder for summary.json, events.jsonl, run.png and run.html (3-D replay).")] = None,
    links: Annotated[str, typer.Option(
        "--links", help="Robot links: paper (B = C = 1.506 L) or smac-code (2.143 L, the SMAC authors' robot).")
                     ] = "paper",
    up_axis: UpAxisOpt = None,
    pitch: PitchOpt = 1.0,
    scaffold: ScaffoldOpt = False,
    scaffold_method: ScaffoldMethodOpt = None,
    props: PropsOpt = False,
    stairs: StairsOpt = False,
    repair: RepairOpt = True,
    json_out: Annotated[bool, typer.Option("--json", help="Print the summary JSON.")] = False,
) -> None:
    """Build STRUCTURE in simulation with N robots. Exit 1 if the plan is refused (a block the robot
    cannot grip or carry there, named, after the repairs tried) or the build does not complete (the
    first broken rule, named)."""
    from ..sim import replay

    check_count(robots, "--robots", 1, MAX_ROBOTS)
    check_folder_path(out, "--out")
    interval = check_number(parse_quantity(feed_interval, "time", default_unit="s"), "--feed-interval",
                            low=0.0, high=1e7, unit="s")
    try:
        s = load_structure(structure, up_axis=up_axis, pitch=pitch)
        name = structure_name(structure)
        temporary = scaffold_for(s, name, scaffold=scaffold, method=scaffold_method, props=props, stairs=stairs,
                                 geometry=geometry_named(links))
        show = not json_out and sys.stdout.isatty()
        plan, result, repaired = run_simulation(s, robots, seed=seed, claim=claim, timing=timing, faults=faults,
                                                show_progress=show, feed_interval_s=interval, links=links,
                                                scaffold=temporary, feeds=feed, feeding=feeding, repair=repair,
                                                name=name)
        if repaired is not None:
            temporary = repaired.scaffold
        report = replay(result.events)
        summary = {"structure": name, "robots_count": robots, "seed": seed, "claim": claim, "feeding": plan.feeding,
                   "timing": timing, "links": links, **result.to_dict(),
                   **({} if temporary is None else {"scaffold": temporary.to_dict()}),
                   **({} if repaired is None else {"repair": repaired.to_dict()}),
                   "replay": {"ok": report.ok, "first_violation": report.first()}}
        if out is not None:
            write_run(out, summary, result, title=f"{structure_name(structure)}, {robots} robots")
    except KeyboardInterrupt:
        if out is None:
            raise
        raise Interrupted(f"interrupted: nothing written to {out}") from None
    if json_out:
        emit_json(summary)
    else:
        console.print(robots_table(result))
        if repaired is not None and repaired.rung != "none":
            console.print(repair_line(repaired))
        if temporary is not None:
            console.print(f"scaffold: {result.scaffold_placed} temporary block(s) placed and "
                          f"{result.scaffold_removed} taken out; {len(temporary.props)} prop(s) stay")
        if result.failure:
            console.print(f"[red]{result.failure}[/red]")
        console.print("replay of the event log: " + ("clean" if report.ok else f"[red]{report.first()}[/red]"))
        if out is not None:
            console.print("wrote " + ", ".join(str(out / name) for name in RUN_FILES))
    if not result.success:
        raise typer.Exit(1)


def write_run(out: Path, summary: dict, result, *, title: str) -> None:
    """`RUN_FILES` into the folder ``out``, all or none.

    They are written in a hidden folder inside ``out`` and renamed into it
    together, Ctrl-C held off for those renames. A failure or Ctrl-C before
    then leaves nothing new: the hidden folder and any folder made for
    ``out`` are removed. Ctrl-C during the renames is `Interrupted` after them.
    """
    from ..viz import plot_run, save_figure
    from ..viz.scene import run_scene
    from ..viz.web import write_html

    missing = [f for f in (out, *out.parents) if not f.exists()]  # deepest first
    stage = None
    try:
        out.mkdir(parents=True, exist_ok=True)
        stage = Path(tempfile.mkdtemp(prefix=".smac-simulate.", dir=out))
        with atomic_write(stage / "summary.json") as fh:
            json.dump(summary, fh, indent=2)
        result.write_events(stage / "events.jsonl")
        save_figure(plot_run(result, title=title), stage / "run.png")
        write_html(run_scene(result.events, title=title, summary=summary), stage / "run.html")
    except BaseException:
        _remove_written(stage, missing)
        raise
    try:
        pressed = _move_in(stage, out)
    finally:
        shutil.rmtree(stage, ignore_errors=True)
    if pressed:
        raise Interrupted(f"interrupted after {', '.join(RUN_FILES)} were written to {out}")


def _remove_written(stage: Path | None, folders: list[Path]) -> None:
    """Delete the staging folder, then ``folders`` (deepest first) while they are empty."""
    if stage is not None:
        shutil.rmtree(stage, ignore_errors=True)
    for f in folders:
        try:
            f.rmdir()
        except OSError:
            return


def _move_in(stage: Path, out: Path) -> bool:
    """Rename `RUN_FILES` from ``stage`` into ``out`` with Ctrl-C held off; True if it was pressed meanwhile."""
    pressed: list[int] = []
    hold = threading.current_thread() is threading.main_thread()  # only the main thread may set handlers
    previous = signal.signal(signal.SIGINT, lambda signum, frame: pressed.append(signum)) if hold else None
    try:
        for name in RUN_FILES:
            os.replace(stage / name, out / name)
    finally:
        if hold:
            signal.signal(signal.SIGINT, signal.SIG_DFL if previous is None else previous)
    return bool(pressed)


@app.command("replay")
def replay_cmd(
    log: Annotated[Path, typer.Argument(help="events.jsonl of a run (or the folder `smac simulate --out` wrote).")],
    no_reach: Annotated[bool, typer.Option("--no-reach", help="Skip the IK reach checks (faster).")] = False,
    json_out: Annotated[bool, typer.Option("--json", help="Print the report as JSON.")] = False,
) -> None:
    """Re-check a run from its event log alone: block ledger, feet and faces, grips, step times.
    Exit 0 when the log is clean, 1 with the first violation named."""
    from ..sim import replay_file

    path = log / "events.jsonl" if log.is_dir() else log
    if not path.is_file():
        raise InvalidInputError(f"no event log at {path}")
    report = replay_file(path, check_reach=not no_reach)
    if json_out:
        emit_json({"ok": report.ok, "placed": report.placed, "required": report.required,
                   "makespan_s": report.makespan_s, "steps": report.steps, "violations": list(report.violations)})
    else:
        console.print(f"{path}: {'clean' if report.ok else 'NOT clean'}: {report.placed}/{report.required} blocks "
                      f"placed, {report.steps} steps, {report.makespan_s / 3600:.2f} h")
        for v in report.violations[:10]:
            console.print(f"  [red]{v}[/red]")
    if not report.ok:
        raise typer.Exit(1)
