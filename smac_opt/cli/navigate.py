"""`smac navigate`: Face* footsteps and timed OMPL motions between two faces."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated, Optional

import typer
from rich.table import Table

from ..formats import atomic_write, load_structure
from ..lattice import Face
from ..units import parse_quantity, to_kgcm
from . import app
from .output import (
    check_distinct, check_figure_path, check_file_path, check_number, console, emit_json, seed_option,
)
from .structure import PitchOpt, StructureArg, UpAxisOpt

MAX_WEIGHT = 1000.0
"""Heuristic weights above this make Face* a greedy search; no cost bound worth the name is left."""


@app.command("navigate")
def navigate(
    structure: StructureArg,
    start: Annotated[str, typer.Option("--from", help="Start face X,Y,Z,DIR (e.g. -1,-1,-1,+z: the floor).")],
    goal: Annotated[str, typer.Option("--to", help="Goal face X,Y,Z,DIR.")],
    planner: Annotated[str, typer.Option("--planner", help="OMPL planner.")] = "RRTConnect",
    cost: Annotated[str, typer.Option("--cost", help="inching (Manhattan, the paper's) or steps.")] = "inching",
    weight: Annotated[float, typer.Option(
        "--weight", help="Heuristic weight 1 to 1000: faster search, cost at most weight x optimal.")] = 1.0,
    engage: Annotated[str, typer.Option("--engage", help="Gripper engage time per step.")] = "20s",
    disengage: Annotated[str, typer.Option("--disengage", help="Gripper disengage time per step.")] = "10s",
    seed: Annotated[int, seed_option("Seed of the motion planner.")] = 0,
    out: Annotated[Optional[Path], typer.Option("--out", help="Write the trajectories (JSON).")] = None,
    plot: Annotated[Optional[Path], typer.Option("--plot", help="Picture of the footsteps (.png, .pdf, .svg).")
                    ] = None,
    up_axis: UpAxisOpt = None,
    pitch: PitchOpt = 1.0,
    json_out: Annotated[bool, typer.Option("--json", help="Print JSON.")] = False,
    html: Annotated[Optional[Path], typer.Option(
        "--html", help="Interactive 3-D page of the footsteps and OMPL motions (.html, offline).")] = None,
) -> None:
    """Walk a foot from one face to another: steps, motion times, peak torques. Exit 1 if no path."""
    from ..design.motors import PAPER_MOTOR, load_catalog
    from ..errors import InvalidInputError
    from ..navigation.facestar import COSTS
    from ..navigation.motion import MotionConfig
    from ..navigation.navigator import Navigator

    a, b = Face.parse(start), Face.parse(goal)
    if cost not in COSTS:
        raise InvalidInputError(f"--cost {cost!r}: choose one of {', '.join(COSTS)}")
    check_number(weight, "--weight", low=1.0, high=MAX_WEIGHT)
    engage_s, disengage_s = _seconds(engage, "--engage"), _seconds(disengage, "--disengage")
    motion = MotionConfig(planner=planner)
    check_file_path(out, "--out")
    check_figure_path(plot, "--plot")
    check_file_path(html, "--html")
    if html is not None and html.suffix.lower() not in (".html", ".htm"):
        raise InvalidInputError(f"--html {html}: the 3-D view is an .html file")
    check_distinct({"--out": out, "--plot": plot, "--html": html})
    s = load_structure(structure, up_axis=up_axis, pitch=pitch)
    nav = Navigator(s, motion=motion, cost=cost, seed=seed, engage_s=engage_s, disengage_s=disengage_s)
    result = nav.navigate(a, b, weight=weight)
    motor = next(m for m in load_catalog() if m.name == PAPER_MOTOR)
    report = _report(result, motor, nav.checker)
    if out is not None:
        with atomic_write(out) as fh:
            json.dump({"steps": [_step(m) | {"trajectory": m.trajectory.to_json()} for m in result.motions]}, fh)
    if plot is not None:
        from ..viz import plot_navigation, save_figure

        save_figure(plot_navigation(s, result, nav.geometry), plot)
    if html is not None:
        from ..viz.web import navigation_scene, write_html

        write_html(navigation_scene(s, result, nav.geometry, title=f"{start} -> {goal}"), html)
    if json_out:
        emit_json(report)
        return
    table = Table(title=f"{start} -> {goal}: {result.path.inching} steps, {result.total_time_s:.0f} s")
    for col in ("#", "anchor", "foot from", "foot to", "motion s"):
        table.add_column(col)
    for k, m in enumerate(result.motions, 1):
        s_ = m.step
        table.add_row(str(k), str(s_.anchor), str(s_.source or "(free)"), str(s_.target),
                      f"{m.trajectory.duration:.1f}")
    console.print(table)
    docked = sum(1 for m in result.motions if m.step.source is not None)
    console.print(f"motion {result.motion_time_s:.1f} s + {result.path.inching} x {result.engage_s:.0f} s engage + "
                  f"{docked} x {result.disengage_s:.0f} s disengage (the first foot starts free) "
                  f"= {result.total_time_s:.1f} s; "
                  f"peak torque {max(report['peak_torque_kgcm']):.2f} kg-cm (servo {motor.rated_torque_kgcm:.0f})")


def _seconds(text: str, what: str) -> float:
    from ..errors import InvalidInputError

    value = parse_quantity(text, "time", default_unit="s")
    if value < 0:
        raise InvalidInputError(f"{what} must not be negative, got {text!r}")
    if value > MAX_GRIPPER_S:
        raise InvalidInputError(f"{what} {text!r} is over the limit of {MAX_GRIPPER_S:g} s")
    return value


MAX_GRIPPER_S = 3600.0
"""An hour to engage or disengage a gripper is surely a typo."""


def _step(m) -> dict:
    s = m.step
    return {"anchor": str(s.anchor), "base_foot": int(s.base_foot), "from": str(s.source) if s.source else None,
            "to": str(s.target), "carrying": s.carrying.value, "motion_s": m.trajectory.duration,
            "planned": m.planned}


def _joints(m) -> dict:
    """The step's timed joint configurations, as `--out` has them: times (s) and J1..J5 (rad)."""
    return {"t_s": m.trajectory.t.tolist(), "q_rad": m.trajectory.q.tolist()}


def _report(result, motor, checker) -> dict:
    path = result.path
    return {
        "start": str(path.start), "goal": str(path.goal),
        "inching": path.inching, "cost": path.cost,
        "steps": [_step(m) | _joints(m) for m in result.motions],
        "motion_time_s": result.motion_time_s,
        "engage_s": result.engage_s, "disengage_s": result.disengage_s,
        "total_time_s": result.total_time_s,
        "peak_torque_Nm": list(result.peak_torque),
        "peak_torque_kgcm": [to_kgcm(t) for t in result.peak_torque],
        "motor": {"name": motor.name, "rated_torque_kgcm": motor.rated_torque_kgcm,
                  "within_rating": max(result.peak_torque) <= motor.rated_torque},
        "planner": {"expansions": path.expansions, "step_checks": path.checks,
                    "step_cache_hits": path.cache_hits, "ompl_calls": result.ompl_calls,
                    "motion_cache_hits": result.motion_cache_hits, "wall_s": result.wall_s},
    }
