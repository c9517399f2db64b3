"""`smac plan`: construction plan for a structure (divisions, claims, ferrying, placement order)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Optional

import typer
from rich.table import Table

from ..errors import InvalidInputError
from ..formats import atomic_write, load_structure
from ..planning.claims import CLAIM_RULES
from ..planning.plan import METHODS
from . import app
from .output import (
    MAX_ROBOTS, check_count, check_distinct, check_figure_path, check_file_path, check_number, console, emit_json,
    seed_option,
)
from .structure import (FeedingOpt, FeedOpt, PitchOpt, PropsOpt, ScaffoldMethodOpt, ScaffoldOpt, StairsOpt,
                        RepairOpt, StructureArg, UpAxisOpt, check_feeding, plan_for, repair_line, scaffold_for,
                        structure_name)

MAX_TIME_LIMIT_S = 86_400.0
"""A day per division MILP; anything longer is a typo."""


@app.command("plan")
def plan(
    structure: StructureArg,
    robots: Annotated[int, typer.Option("--robots", help="Number of inchworm robots.")],
    claim: Annotated[str, typer.Option("--claim", help="Claim rule: auction (paper) or optimal.")] = "auction",
    feed: FeedOpt = None,
    feeding: FeedingOpt = "brigade",
    divisions: Annotated[str, typer.Option("--divisions", help="Division method: auto, milp or graph.")] = "auto",
    time_limit: Annotated[float, typer.Option(
        "--time-limit", help="Seconds per division MILP (more than 0, at most 86400).")] = 10.0,
    seed: Annotated[int, seed_option("Seed for the robots' start faces.")] = 0,
    up_axis: UpAxisOpt = None,
    pitch: PitchOpt = 1.0,
    json_out: Annotated[bool, typer.Option("--json", help="Print the whole plan as JSON.")] = False,
    plot: Annotated[Optional[Path], typer.Option("--plot", help="Per-layer picture (.png, .pdf, .svg).")] = None,
    save: Annotated[Optional[Path], typer.Option("--save", help="Write the plan JSON to this file.")] = None,
    html: Annotated[Optional[Path], typer.Option(
        "--html", help="Interactive 3-D page: divisions per layer and their robots (.html, offline).")] = None,
    scaffold: ScaffoldOpt = False,
    scaffold_method: ScaffoldMethodOpt = None,
    props: PropsOpt = False,
    stairs: StairsOpt = False,
    repair: RepairOpt = True,
) -> None:
    """Plan the build: divisions per layer, claims, ferry routes and the ordered tasks.

    Exit 0 planned, 1 structure not achievable or a block the robot cannot set (names the cells,
    after the repairs tried) or no solver result, 2 bad input.
    """
    check_count(robots, "--robots", 1, MAX_ROBOTS)
    if claim not in CLAIM_RULES:
        raise InvalidInputError(f"--claim {claim!r}: choose one of {', '.join(CLAIM_RULES)}")
    if divisions not in METHODS:
        raise InvalidInputError(f"--divisions {divisions!r}: choose one of {', '.join(METHODS)}")
    check_feeding(feeding)
    check_number(time_limit, "--time-limit", low=0.0, high=MAX_TIME_LIMIT_S, low_open=True, unit="s")
    check_file_path(save, "--save")
    check_figure_path(plot, "--plot")
    check_file_path(html, "--html")
    if html is not None and html.suffix.lower() not in (".html", ".htm"):
        raise InvalidInputError(f"--html {html}: the 3-D view is an .html file")
    check_distinct({"--save": save, "--plot": plot, "--html": html})
    s = load_structure(structure, up_axis=up_axis, pitch=pitch)
    name = structure_name(structure)
    temporary = scaffold_for(s, name, scaffold=scaffold, method=scaffold_method, props=props, stairs=stairs,
                             time_limit=time_limit)
    result, repaired = plan_for(s, robots, seed=seed, feeds=feed, scaffold=temporary, repair=repair, name=name,
                                claim=claim, divisions=divisions, time_limit=time_limit, feeding=feeding)
    if save is not None:
        with atomic_write(save) as fh:
            fh.write(result.to_json())
    if plot is not None:
        from ..viz import plot_plan, save_figure

        save_figure(plot_plan(result), plot)
    if html is not None:
        from ..viz.web import plan_scene, write_html

        write_html(plan_scene(result), html)
    if json_out:
        emit_json({**result.to_dict(), "summary": result.summary(),
                   **({} if repaired is None else {"repair": repaired.to_dict()})})
        return
    _print_summary(result)
    if repaired is not None and repaired.rung != "none":
        console.print(repair_line(repaired))
    for path in (save, plot, html):
        if path is not None:
            console.print(f"wrote {path}")


def _print_summary(result) -> None:
    blocks = f"{result.blocks} blocks" if result.scaffold is None else \
        f"{result.blocks - len(result.scaffold.cells)} blocks + {len(result.scaffold.cells)} scaffold"
    table = Table(title=f"{result.name}: {blocks}, {result.robots} robots, claims by {result.claim_rule}")
    for col in ("z", "cells", "div", "method", "status", "gap", "solve s", "rounds",
                "auction max/sum", "optimal max/sum"):
        table.add_column(col, justify="right")
    for layer in result.layers:
        s = layer.solve
        a = (sum(r.auction.max_cost for r in layer.rounds), sum(r.auction.total_cost for r in layer.rounds))
        o = (sum(r.optimal.max_cost for r in layer.rounds), sum(r.optimal.total_cost for r in layer.rounds))
        table.add_row(str(layer.z), str(sum(len(d.cells) for d in layer.divisions)), str(len(layer.divisions)), s.method, s.status, "-" if s.gap is None else f"{s.gap:.2g}",
                      f"{s.wall_time:.3f}", str(len(layer.rounds)), f"{a[0]:g}/{a[1]:g}", f"{o[0]:g}/{o[1]:g}")
    console.print(table)
    sm = result.summary()
    console.print(f"{sm['tasks']} tasks: {sm['handoffs']} hand-offs, {sm['step_asides']} step-asides, "
                  f"{sm['out_of_reach']} out of fixed-base reach; travel per robot (cells) "
                  f"{sm['travel_per_robot']}; planned in {sm['wall_time']:.2f} s")
    if sm["scaffold"] is not None:
        sc = sm["scaffold"]
        console.print(f"scaffold: {sc['placed']} temporary block(s) placed and {sc['removed']} taken out; "
                      f"{sc['props']} prop(s) stay")
