"""`smac demo`: the main job, every stage of the pipeline on the paper's robot and pyramid."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from .. import structures
from ..planning.achievability import unsupported_cells
from ..units import to_kgcm
from . import app
from .output import console
from .structure import FeedOpt


@app.command("demo")
def demo(out: Annotated[Path, typer.Option("--out", help="Folder for figures.")] = Path("smac_demo"),
         feed: FeedOpt = None) -> None:
    """The main job: size the robot, walk it up the pyramid, plan and simulate the pyramid with 4 robots."""
    from ..design import InchwormGeometry, size_motor, solve_convex_corner
    from ..lattice import Direction, Face
    from ..navigation import Navigator
    from ..viz import plot_navigation, plot_plan, plot_run, plot_structure, save_figure
    from .simulate import robots_table, run_simulation

    from .output import check_folder_path

    check_folder_path(out, "--out")
    console.print("[bold]smac demo[/bold]: design -> kinematics -> navigation -> planning -> simulation\n")
    geometry = InchwormGeometry.paper()
    loop = solve_convex_corner(geometry, 0.25 * geometry.block_side)
    console.print(f"[bold]links[/bold] (convex-corner vector loop, A = D = 1.375 L, clearance 0.25 L): "
                  f"B = C = {loop.b_over_l:.3f} L (paper 1.506 L, SMAC code 2.143 L)")
    sizing = size_motor(geometry, starts=2)
    console.print(f"[bold]motor[/bold]: worst dynamic joint torque {to_kgcm(sizing.torque.worst.value):.2f} kg-cm "
                  f"(paper 17.5) -> {sizing.motor.name}, {sizing.motor.rated_torque_kgcm:.0f} kg-cm; "
                  f"interface {to_kgcm(sizing.interface.max_torque):.2f} kg-cm (paper 26.21), "
                  f"screw {sizing.interface.screw_load:.1f} N (paper 67.6)\n")
    for name in ("plane", "pyramid", "temple", "castle", "arch", "upside-down-l"):
        s = structures.get(name)
        bad = unsupported_cells(s)
        verdict = "achievable" if not bad else f"NOT achievable ({len(bad)} unsupported cells)"
        console.print(f"  {name:14s} {len(s):5d} blocks  {verdict}")
    pyramid = structures.get("pyramid")
    written = [save_figure(plot_structure(pyramid, title="pyramid: 316 blocks (paper §V)"), out / "pyramid.png")]
    plan, result, _ = run_simulation(pyramid, 4, seed=0, claim="auction", timing="paper", faults=None,
                                     show_progress=console.is_terminal, feeds=feed)
    console.print(f"\n[bold]plan[/bold]: pyramid, 4 robots: {sum(len(layer.divisions) for layer in plan.layers)} "
                  f"divisions over {len(plan.layers)} layers, {len(plan.tasks())} tasks, {plan.wall_time:.2f} s")
    written.append(save_figure(plot_plan(plan), out / "pyramid_plan.png"))
    nav = Navigator(pyramid, geometry).navigate(Face((-1, -1, -1), Direction.PZ), Face((4, 4, 4), Direction.PZ))
    console.print(f"[bold]navigate[/bold]: floor -> summit in {nav.path.inching} steps, {nav.total_time_s:.0f} s "
                  f"({nav.motion_time_s:.0f} s of OMPL motions + 20 s engage per step + 10 s disengage per docked foot), "
                  f"peak torque "
                  f"{to_kgcm(max(nav.peak_torque)):.2f} kg-cm")
    written.append(save_figure(plot_navigation(pyramid, nav, geometry), out / "pyramid_climb.png"))
    from ..sim import replay

    console.print()
    console.print(robots_table(result))
    report = replay(result.events)
    console.print(f"replay of the event log alone: {'clean' if report.ok else report.first()} "
                  f"({report.placed}/{report.required} blocks placed, {report.steps} steps re-checked)")
    written.append(save_figure(plot_run(result, title="pyramid, 4 robots (paper §V)"), out / "pyramid_run.png"))
    console.print("\nwrote " + ", ".join(str(p) for p in written))
