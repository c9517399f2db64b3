"""`smac structures`, `smac check`, `smac show`, `smac export`: built-ins, achievability, pictures, files."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Optional

import typer
from rich.table import Table

from .. import structures
from ..errors import InvalidInputError
from ..formats import check_save, load_structure, save_structure
from ..lattice import Structure
from ..site import FEED_LAYOUTS, parse_column
from ..planning.achievability import unsupported_cells
from . import app
from .output import check_figure_path, console, emit_json

StructureArg = Annotated[str, typer.Argument(
    help="A built-in name (see `smac structures`) or a file: .npy, .json, .vox, .stl, .obj.")]
UpAxisOpt = Annotated[Optional[int], typer.Option(
    "--up-axis", help="Array/mesh axis that points up (0, 1 or 2); default 2.")]
PitchOpt = Annotated[float, typer.Option(
    "--pitch", help="Meshes only: block side in mesh units (positive).")]


def structure_name(source: str) -> str:
    return Path(source).stem if Path(source).suffix else source


def structure_summary(name: str, s: Structure) -> dict:
    """The JSON record `smac check` prints."""
    bad = unsupported_cells(s)
    return {
        "name": name,
        "blocks": len(s),
        "dims": list(s.dims),
        "layers": s.layers,
        "origin": list(s.origin),
        "exposed_faces": 6 * len(s) - 2 * s.adjacent_pairs(),
        "achievable": not bad,
        "unsupported_cells": [list(c) for c in bad],
    }


@app.command("structures")
def list_structures(json_out: Annotated[bool, typer.Option("--json", help="Print JSON.")] = False) -> None:
    """List the built-in structures with block count and dimensions."""
    rows = []
    for b in structures.BUILTINS.values():
        s = b.factory()
        rows.append({"name": b.name, "blocks": len(s), "dims": list(s.dims), "summary": b.summary})
    if json_out:
        emit_json(rows)
        return
    table = Table(title="Built-in structures")
    for col in ("name", "blocks", "dims (x, y, z)", "what"):
        table.add_column(col)
    for r in rows:
        table.add_row(r["name"], str(r["blocks"]), " x ".join(map(str, r["dims"])), r["summary"])
    console.print(table)


FeedOpt = Annotated[Optional[list[str]], typer.Option(
    "--feed", help="Feeding location X,Y on the floor beside the structure, or a layout: 'sides' (one feed at "
                   "the middle of each side) or 'corner'; repeat for several. Default: the floor's low corner.")]
FeedingOpt = Annotated[str, typer.Option(
    "--feeding", help="brigade (paper: the feeding division's robot carries blocks to the next division) or "
                      "lean (a robot at the feed hands blocks out in place; builders fetch them).")]
ScaffoldOpt = Annotated[bool, typer.Option(
    "--scaffold", help="Plan temporary blocks that make it buildable, and their removal order.")]
ScaffoldMethodOpt = Annotated[Optional[str], typer.Option(
    "--scaffold-method", help="milp (fewest blocks, HiGHS), greedy, columns (one under every hanging cell) "
                              "or falsework (one under every block with nothing below); implies --scaffold. "
                              "Default milp.")]
PropsOpt = Annotated[bool, typer.Option(
    "--props", help="Scaffold (implies --scaffold), joining floating parts to the rest with blocks that stay.")]


StairsOpt = Annotated[bool, typer.Option(
    "--stairs", help="Scaffold (implies --scaffold) with stairs, so a robot carrying a block gets up every column.")]


def scaffold_for(s: Structure, name: str, *, scaffold: bool, method: str | None, props: bool, stairs: bool,
                 time_limit: float = 10.0, geometry=None):
    """`plan_scaffold` with the CLI's defaults, or None when neither --scaffold nor an option that
    implies it was given (imported late: cvxpy is slow to import)."""
    from ..navigation.worksite import carry_climb
    from ..planning.scaffold import plan_scaffold

    if not (scaffold or method is not None or props or stairs):
        return None
    return plan_scaffold(s, method=method or "milp", props=props, time_limit=time_limit, name=name,
                         stairs=carry_climb(geometry) if stairs else None)


RepairOpt = Annotated[bool, typer.Option(
    "--repair/--no-repair", help="If the plan is refused (a block the robot cannot set or carry there), plan "
                                 "again with temporary blocks: stairs, gentle stairs, then falsework (`planning.repair`). "
                                 "Not with --scaffold and the options that imply it.")]


def repair_line(repaired) -> str:
    """One line: the temporary blocks a repaired plan needed, and why the plain plan was refused."""
    return (f"repaired with {repaired.rung} ({len(repaired.scaffold.cells)} temporary blocks); without them: "
            f"{repaired.attempts[0].refused}")


def site_for(structure, robots: int, *, seed: int, feeds=None, scaffold=None):
    """`planning.repair.site_for` with the ``--feed`` texts (`feed_parts`)."""
    from ..planning.repair import site_for as site_around

    return site_around(structure, robots, seed=seed, feeds=feed_parts(feeds), scaffold=scaffold)


def plan_for(structure, robots: int, *, seed: int, feeds, scaffold, repair: bool, name: str, **options):
    """The plan `smac plan` and `smac simulate` make: (plan, repaired). With ``scaffold`` as given;
    without one and with ``repair``, repaired if refused (`planning.repair.plan_repaired`, returned
    as ``repaired``, else None). ``feeds``: the ``--feed`` texts; ``options`` go to the planner."""
    if repair and scaffold is None:
        from ..planning.repair import plan_repaired

        repaired = plan_repaired(structure, robots, feeds=feed_parts(feeds), seed=seed, name=name, **options)
        return repaired.plan, repaired
    from ..planning import plan_construction

    site = site_for(structure, robots, seed=seed, feeds=feeds, scaffold=scaffold)
    return plan_construction(structure, site=site, name=name, scaffold=scaffold, **options), None


def check_feeding(feeding: str) -> str:
    from ..planning.plan import FEEDING

    if feeding not in FEEDING:
        raise InvalidInputError(f"--feeding {feeding!r}: choose one of {', '.join(FEEDING)}")
    return feeding


def feed_parts(texts):
    """``--feed`` values as `site.feed_columns` takes them: ``X,Y`` columns and layout names
    (`site.FEED_LAYOUTS`, e.g. ``sides``), in order; None for none given (the site's default)."""
    if not texts:
        return None
    parts = []
    for text in texts:
        if text not in FEED_LAYOUTS and "," not in text:
            raise InvalidInputError(f"--feed {text!r}: give X,Y (two integers) or a layout: {', '.join(FEED_LAYOUTS)}")
        parts.append(text if text in FEED_LAYOUTS else parse_column(text))
    return parts


@app.command("check")
def check(
    structure: StructureArg,
    up_axis: UpAxisOpt = None,
    pitch: PitchOpt = 1.0,
    scaffold: ScaffoldOpt = False,
    scaffold_method: ScaffoldMethodOpt = None,
    props: PropsOpt = False,
    stairs: StairsOpt = False,
    time_limit: Annotated[float, typer.Option("--time-limit", help="Scaffold MILP time limit (s).")] = 10.0,
    json_out: Annotated[bool, typer.Option("--json", help="Print JSON.")] = False,
) -> None:
    """Check that a structure can be built bottom-up. Exit 0 achievable, 1 not, 2 bad input.

    With --scaffold: exit 0 when a scaffold makes it buildable (and can be taken out again)."""
    s = load_structure(structure, up_axis=up_axis, pitch=pitch)
    name = structure_name(structure)
    info = structure_summary(name, s)
    sc = scaffold_for(s, name, scaffold=scaffold, method=scaffold_method, props=props, stairs=stairs,
                      time_limit=time_limit)
    if sc is not None:
        info["scaffold"] = sc.to_dict()
    if json_out:
        emit_json(info)
    else:
        verdict = "[green]achievable[/green]" if info["achievable"] else "[red]NOT achievable[/red]"
        console.print(f"{info['name']}: {info['blocks']} blocks, dims {' x '.join(map(str, info['dims']))}, "
                      f"{info['layers']} layers: {verdict}")
        bad = info["unsupported_cells"]
        if bad:
            shown = ", ".join(str(c) for c in bad[:10])
            console.print(f"{len(bad)} unsupported cell(s) (upside-down L overhangs): {shown}"
                          + (" ..." if len(bad) > 10 else ""))
        if "scaffold" in info:
            d = info["scaffold"]
            gap = "" if d["gap"] is None else f", gap {d['gap']:.1%}"
            how = d['method'] if d['status'] == d['method'] else f"{d['method']}, {d['status']}"
            bound = f"; no scaffold has fewer than {d['lower_bound']} block(s)" if d["lower_bound"] else ""
            console.print(f"scaffold ({how}{gap}, {d['solve_s']:.2f} s): {d['temporary']} "
                          f"temporary block(s), {len(d['props'])} prop(s) kept{bound}")
            temporary = [c for c in d["cells"] if c not in d["props"]]
            if temporary:
                console.print(f"temporary blocks: {', '.join(str(c) for c in temporary[:10])}"
                              + (" ..." if len(temporary) > 10 else ""))
            if d["props"]:
                console.print(f"props (stay for good: they join a floating part to the rest): "
                              f"{', '.join(str(c) for c in d['props'][:10])}")
    if not info["achievable"] and "scaffold" not in info:
        raise typer.Exit(1)


@app.command("show")
def show(
    structure: StructureArg,
    out: Annotated[Path, typer.Option("--out", help="Picture to write (.png, .pdf, .svg).")],
    up_axis: UpAxisOpt = None,
    pitch: PitchOpt = 1.0,
) -> None:
    """Draw a structure in 3-D; unsupported cells in red."""
    check_figure_path(out, "--out")
    s = load_structure(structure, up_axis=up_axis, pitch=pitch)
    from ..viz import plot_structure, save_figure

    bad = unsupported_cells(s)
    name = structure_name(structure)
    title = f"{name}: {len(s)} blocks" + (f", {len(bad)} unsupported (red)" if bad else "")
    path = save_figure(plot_structure(s, highlight=bad, title=title), out)
    console.print(f"wrote {path}")


@app.command("export")
def export(
    structure: StructureArg,
    out: Annotated[Path, typer.Argument(help="File to write: .npy, .json or .vox.")],
    up_axis: Annotated[Optional[int], typer.Option(
        "--up-axis", help="For .npy: the array axis that points up (0, 1 or 2); default 2.")] = None,
    pitch: PitchOpt = 1.0,
) -> None:
    """Write a structure (a built-in or any file `check` reads) to a .npy, .json or .vox file."""
    check_save(out, up_axis)
    s = load_structure(structure, pitch=pitch)
    path = save_structure(s, out, up_axis=up_axis, name=structure_name(structure))
    console.print(f"wrote {path}: {len(s)} blocks")
