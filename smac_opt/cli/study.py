"""`smac study scalability`: the paper's scalability study (§V) for any structure."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Annotated

import typer
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn
from rich.table import Table

from ..errors import InvalidInputError
from ..formats import load_structure
from . import _SmacGroup, app
from .output import MAX_ROBOTS, check_count, check_folder_path, check_seed, console, emit_json, seed_option
from .structure import FeedOpt, PitchOpt, StructureArg, UpAxisOpt, structure_name

study = typer.Typer(cls=_SmacGroup, help="Studies over many runs (paper §V).", no_args_is_help=True)
app.add_typer(study, name="study")

MAX_SEEDS = 1000
"""Runs per robot count."""
MAX_MARGIN = 100
"""Floor cells around the footprint; the floor grows with the square of the margin."""
MAX_ROBOTS_TEXT = 200


def parse_robot_counts(text: str) -> tuple[int, ...]:
    """Read ``--robots``: a range ``1-4``, a list ``1,2,4``, or both ``1-4,8,16``; positive, no repeats."""
    text = str(text)
    if len(text) > MAX_ROBOTS_TEXT:
        raise InvalidInputError(f"--robots {text[:40]!r}...: longer than {MAX_ROBOTS_TEXT} characters")
    counts: list[int] = []
    for part in (p.strip() for p in text.split(",")):
        lo, dash, hi = part.partition("-")
        try:
            ends = (int(lo), int(hi)) if dash else (int(part),)
        except ValueError:
            raise InvalidInputError(f"--robots {text!r}: expected a range such as 1-4 or a list such as 1,2,4"
                                    ) from None
        bad = [n for n in ends if not 1 <= n <= MAX_ROBOTS]  # before the range is made: 1-99999999999 is not
        if bad:
            raise InvalidInputError(f"--robots {text!r}: robot counts must be 1 to {MAX_ROBOTS}, got {bad[0]}")
        values = list(range(ends[0], ends[-1] + 1))
        if not values:
            raise InvalidInputError(f"--robots {text!r}: range {part} is empty (write the low count first)")
        counts += values
    if len(set(counts)) != len(counts):
        raise InvalidInputError(f"--robots {text!r}: a robot count is repeated")
    return tuple(counts)


@study.command("scalability")
def scalability_cmd(
    structure: StructureArg,
    out: Annotated[Path, typer.Option("--out", help="Folder for scalability.csv, scalability.png, behaviours.png.")],
    robots: Annotated[str, typer.Option("--robots", help="Robot counts: a range 1-4, a list 1,2,4, or 1-4,8,16.")
                      ] = "1-4",
    seeds: Annotated[int, typer.Option(
        "--seeds", help="Runs per robot count (seeds SEED .. SEED+K-1), 1 to 1000.")] = 1,
    seed: Annotated[int, seed_option("First seed (robot starts and the run's draws).")] = 0,
    claim: Annotated[str, typer.Option("--claim", help="auction (paper) or optimal.")] = "auction",
    timing: Annotated[str, typer.Option(
        "--timing", help="paper: 40 s per step; ompl: planned motions + 20 s engage + 10 s disengage.")] = "paper",
    margin: Annotated[int, typer.Option(
        "--margin", help="Floor cells around the structure's footprint, 0 to 100.")] = 1,
    up_axis: UpAxisOpt = None,
    pitch: PitchOpt = 1.0,
    json_out: Annotated[bool, typer.Option("--json", help="Print the study as JSON.")] = False,
) -> None:
    """Build STRUCTURE with each robot count: makespan with the paper's quadratic fit, time per behaviour.

    Exit 0 every run completed, 1 some run did not (its outputs are still written), 2 bad input.
    """
    from ..planning.claims import CLAIM_RULES
    from ..sim import SimConfig
    from ..sim.study import SMAC_PYRAMID_STEPS, scalability
    from ..viz import plot_behaviours, plot_scalability, save_figure

    counts = parse_robot_counts(robots)
    check_count(seeds, "--seeds", 1, MAX_SEEDS)
    check_seed(seed, runs=seeds)
    check_count(margin, "--margin", 0, MAX_MARGIN)
    check_folder_path(out, "--out")
    if claim not in CLAIM_RULES:
        raise InvalidInputError(f"--claim {claim!r}: choose one of {', '.join(CLAIM_RULES)}")
    config = SimConfig(timing=timing, seed=seed)
    s = load_structure(structure, up_axis=up_axis, pitch=pitch)
    name = structure_name(structure)
    kwargs = {"robots": counts, "seeds": seeds, "claim": claim, "config": config, "margin": margin, "name": name}
    if json_out or not sys.stdout.isatty():
        result = scalability(s, **kwargs)
    else:
        columns = (TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn())
        with Progress(*columns, console=console, transient=True) as bar:
            task = bar.add_task(f"{name}: {counts[0]} robots", total=len(counts) * seeds)

            def advance(done: int, total: int, run) -> None:
                what = f"{name}: {counts[done // seeds]} robots" if done < total else f"{name}: done"
                bar.update(task, completed=done, description=what)

            result = scalability(s, progress=advance, **kwargs)
    reference = SMAC_PYRAMID_STEPS if any(r["smac_authors_steps"] for r in result.summary()) else None
    files = {"csv": result.to_csv(out / "scalability.csv"),
             "scalability": save_figure(plot_scalability(result, reference=reference), out / "scalability.png"),
             "behaviours": save_figure(plot_behaviours(result), out / "behaviours.png")}
    if json_out:
        emit_json({**result.to_dict(), "files": {k: str(v) for k, v in files.items()}})
    else:
        console.print(summary_table(result))
        for run in result.runs:
            if not run.success:
                console.print(f"[red]{run.robots} robots, seed {run.seed}: {run.failure}[/red]")
        console.print("wrote " + ", ".join(str(p) for p in files.values()))
    if not result.all_completed:
        raise typer.Exit(1)


def summary_table(result) -> Table:
    """One row per robot count: completed runs, makespan (h), the quadratic there, inching steps."""
    fit = result.fit
    formula = "no run completed" if fit is None else f"makespan fit {fit.formula(3600)} h"
    table = Table(title=f"{result.structure}: {result.blocks} blocks, claims by {result.claim}, "
                        f"{result.timing} timing; {formula}")
    rows = result.summary()
    with_ref = any(r["smac_authors_steps"] for r in rows)
    for col in ("robots", "completed", "makespan h", "min-max h", "fit h", "steps",
                *(("SMAC authors' ticks",) if with_ref else ())):
        table.add_column(col, justify="right")
    def hours(v):
        return "-" if v is None else f"{v / 3600:.2f}"

    for r in rows:
        spread = "-" if r["makespan_min_s"] is None else f"{hours(r['makespan_min_s'])}-{hours(r['makespan_max_s'])}"
        table.add_row(str(r["robots"]), f"{r['completed']}/{r['runs']}", hours(r["makespan_s"]), spread,
                      hours(r["fit_s"]), f"{r['steps']:.0f}",
                      *((f"{r['smac_authors_steps']:,}" if r["smac_authors_steps"] else "-",) if with_ref else ()))
    return table
