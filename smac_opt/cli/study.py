"""`smac study scalability`: the paper's scalability study (§V) as a sweep over structures × robots ×
feed configurations × seeds on dask.distributed (`sim.sweep`), resumable from its output folder."""

from __future__ import annotations

import math
import time
from pathlib import Path
from typing import Annotated, Optional

import typer
from rich import box
from rich.markup import escape
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn
from rich.table import Table

from ..errors import InvalidInputError
from ..formats import load_structure
from . import _SmacGroup, app
from .output import MAX_ROBOTS, check_count, check_folder_path, check_seed, console, emit_json, seed_option
from .structure import FeedingOpt, PitchOpt, RepairOpt, UpAxisOpt, check_feeding, structure_name

study = typer.Typer(cls=_SmacGroup, help="Studies over many runs (paper §V).", no_args_is_help=True)
app.add_typer(study, name="study")

MAX_SEEDS = 1000
"""Runs per robot count."""
MAX_MARGIN = 100
"""Floor cells around the footprint; the floor grows with the square of the margin."""
MAX_ROBOTS_TEXT = 200
MAX_RUNS = 100_000
"""Runs in one sweep (structures × feed configurations × robot counts × seeds)."""
MAX_CONNECT_TIMEOUT = 3600.0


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
    structures: Annotated[list[str], typer.Argument(
        help="One or more structures: built-in names (see `smac structures`) or files (.npy, .json, .vox, .stl, .obj).",
        show_default=False, metavar="STRUCTURE")],
    out: Annotated[Path, typer.Option(
        "--out", help="Folder for runs/ (one record per finished run: a rerun reuses them), sweep.csv, "
                      "sweep.parquet, scalability.png, behaviours.png, speedup.png.")],
    robots: Annotated[str, typer.Option("--robots", help="Robot counts: a range 1-4, a list 1,2,4, or 1-4,8,16.")
                      ] = "1-4",
    feeds: Annotated[Optional[list[str]], typer.Option(
        "--feeds", help="One feed configuration to sweep; repeat for several. 'corner' (the floor's low corner, "
                        "the default), 'sides' (the middle of each side), X,Y, or parts joined by ';', e.g. "
                        "--feeds corner --feeds sides --feeds \"3,-1;-1,3\".", show_default=False)] = None,
    feed: Annotated[Optional[list[str]], typer.Option(
        "--feed", help="As on plan and simulate: X,Y or 'sides'; repeat to put several feeds in one "
                       "configuration (added to the --feeds ones).", show_default=False)] = None,
    seeds: Annotated[int, typer.Option(
        "--seeds", help="Runs per robot count and feed configuration (seeds SEED .. SEED+K-1), 1 to 1000.")] = 1,
    seed: Annotated[int, seed_option("First seed (robot starts and the run's draws).")] = 0,
    claim: Annotated[str, typer.Option("--claim", help="auction (paper) or optimal.")] = "auction",
    feeding: FeedingOpt = "brigade",
    repair: RepairOpt = True,
    timing: Annotated[str, typer.Option(
        "--timing", help="paper: 40 s per step; ompl: planned motions + 20 s engage + 10 s disengage.")] = "paper",
    margin: Annotated[int, typer.Option(
        "--margin", help="Floor cells around the structure's footprint, 0 to 100.")] = 1,
    scheduler: Annotated[Optional[str], typer.Option(
        "--scheduler", help="Address of a running dask scheduler (e.g. tcp://10.0.0.5:8786) whose workers have "
                            "smac_opt installed. Default: a local cluster for this sweep.", show_default=False)] = None,
    workers: Annotated[Optional[int], typer.Option(
        "--workers", help="Worker processes of the local cluster, 0 to 256 (0: run in this process). "
                          "Default: one per core, at most one per run to do.", show_default=False)] = None,
    connect_timeout: Annotated[float, typer.Option(
        "--connect-timeout", help="Seconds to wait for --scheduler (and for its first worker).")] = 10.0,
    fresh: Annotated[bool, typer.Option(
        "--fresh", help="Run every run again, even those stored in OUT/runs (after changing the code).")] = False,
    up_axis: UpAxisOpt = None,
    pitch: PitchOpt = 1.0,
    json_out: Annotated[bool, typer.Option("--json", help="Print the sweep as JSON.")] = False,
) -> None:
    """Build each STRUCTURE with each robot count and feed configuration: one row per run (CSV and
    Parquet), makespan with its least-squares fit (the paper's quadratic from 3 robot counts on),
    time per behaviour, speed-up against ideal.

    Runs go to a dask cluster; each finished run is stored in OUT/runs, and a rerun with the same parameters reuses it.

    Exit 0 every run completed, 1 some run did not (its row says why; the outputs are still written), 2 bad input (also when every run's site is: a feed under the structure, say; then nothing is run or written).
    """
    from ..planning.claims import CLAIM_RULES
    from ..sim import SimConfig
    from ..sim.sweep import MAX_WORKERS, check_sites, feed_config, grid, sweep

    counts = parse_robot_counts(robots)
    check_count(seeds, "--seeds", 1, MAX_SEEDS)
    check_seed(seed, runs=seeds)
    check_count(margin, "--margin", 0, MAX_MARGIN)
    check_folder_path(out, "--out")
    if claim not in CLAIM_RULES:
        raise InvalidInputError(f"--claim {claim!r}: choose one of {', '.join(CLAIM_RULES)}")
    config = SimConfig(timing=timing, seed=seed)
    configs = [feed_config(text, "--feeds") for text in feeds or ()]
    if feed:
        configs.append(feed_config(";".join(feed), "--feed"))
    labels = [c.label for c in configs]
    if len(set(labels)) != len(labels):
        raise InvalidInputError(f"--feeds: configuration {next(x for x in labels if labels.count(x) > 1)!r} "
                                "is given twice")
    if workers is not None:
        check_count(workers, "--workers", 0, MAX_WORKERS)
        if scheduler is not None:
            raise InvalidInputError("--workers sizes the local cluster; with --scheduler the scheduler's own "
                                    "workers run the sweep (leave --workers out)")
    if not (math.isfinite(connect_timeout) and 0 < connect_timeout <= MAX_CONNECT_TIMEOUT):
        raise InvalidInputError(f"--connect-timeout {connect_timeout:g}: give more than 0 and at most "
                                f"{MAX_CONNECT_TIMEOUT:g} s")
    if scheduler is not None and not scheduler.strip():
        raise InvalidInputError("--scheduler is empty: give an address such as tcp://127.0.0.1:8786")
    runs = len(structures) * max(1, len(configs)) * len(counts) * seeds
    if runs > MAX_RUNS:
        raise InvalidInputError(f"{runs:,} runs in one sweep; at most {MAX_RUNS:,} (fewer seeds or robot counts)")
    named: dict[str, object] = {}
    for source in structures:
        name = structure_name(source)
        if name in named:
            raise InvalidInputError(f"two structures are named {name!r}; give each once (rename a file)")
        named[name] = load_structure(source, up_axis=up_axis, pitch=pitch)

    t0 = time.perf_counter()
    grid_args = {"robots": counts, "feeds": configs or ("corner",), "seeds": seeds, "claim": claim,
                 "feeding": check_feeding(feeding), "config": config, "margin": margin, "repair": repair}
    check_sites(grid(named, **grid_args))   # every site bad input: exit 2, nothing run or written
    kwargs = {**grid_args, "out": out, "client": scheduler, "workers": workers,
              "connect_timeout": connect_timeout, "fresh": fresh}
    if json_out or not console.is_terminal:
        result = sweep(named, **kwargs)
    else:
        columns = (TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn())
        with Progress(*columns, console=console, transient=True) as bar:
            task = bar.add_task("starting", total=runs)

            def advance(done: int, total: int, record) -> None:
                if record is None:
                    what = f"reused {done}; running" if done else "running"
                else:
                    p = record["params"]
                    what = (f"{p['structure']} {p['robots']} robots, feeds {p['feeds']}, seed {p['seed']}: "
                            + ("done" if record["success"] else "failed"))
                bar.update(task, completed=done, total=total, description=what)

            result = sweep(named, progress=advance, **kwargs)
    files = write_figures(result, out)
    files = {"csv": out / "sweep.csv", "parquet": out / "sweep.parquet", **files}
    wall = time.perf_counter() - t0
    reuse = (f"reused {result.reused} of {len(result.records)} runs stored in {out / 'runs'}; "
             f"ran {result.ran}" + (f" on {result.engine}" if result.ran else "") + f" ({wall:.1f} s)")
    if json_out:
        emit_json(_finite({"runs": result.rows(), "studies": [st.to_dict() for st in result.studies()],
                           "speedup": _speedup_rows(result), "reused": result.reused, "ran": result.ran,
                           "engine": result.engine, "all_completed": result.all_completed,
                           "files": {k: str(v) for k, v in files.items()}}))
    else:
        console.print(summary_table(result))
        for line in failure_lines(result.rows()):
            console.print(f"[red]{escape(line)}[/red]")
        console.print(reuse, markup=False)
        console.print("wrote " + ", ".join(str(p) for p in files.values()), markup=False)
        if len(files) == 2:
            console.print("no figure: no run got past planning", markup=False)
    if not result.all_completed:
        raise typer.Exit(1)


def failure_lines(rows: list[dict]) -> list[str]:
    """One line per structure and distinct failure, naming the runs it stopped."""
    groups: dict[tuple[str, str, str], list[dict]] = {}
    for row in rows:
        if not row["success"]:
            groups.setdefault((row["structure"], row["stage"], row["failure"]), []).append(row)
    lines = []
    for (name, stage, failure), rs in groups.items():
        def values(k):
            return ",".join(dict.fromkeys(str(r[k]) for r in rs))
        which = (f"robots {values('robots')}, feeds {values('feeds')}, seed {values('seed')}" if len(rs) > 1
                 else f"{rs[0]['robots']} robots, feeds {rs[0]['feeds']}, seed {rs[0]['seed']}")
        lines.append(f"{name} ({len(rs)} run{'s' * (len(rs) > 1)}: {which}): failed at {stage}: {failure}")
    return lines


def write_figures(result, out: Path) -> dict[str, Path]:
    """scalability.png (every structure and feed configuration, their least-squares fits),
    behaviours.png (the first seed's runs, one panel per study) and speedup.png (one panel per feed
    configuration). None when no run got past planning: there would be nothing to draw (the table
    and the failure lines say why)."""
    from ..sim.study import SMAC_PYRAMID_STEPS
    from ..viz import plot_behaviours, plot_scalability, plot_speedup, save_figure

    if not any(r["robots"] for r in result.records):
        return {}
    studies = list(result.studies())
    pyramid = any(st.blocks == 316 and st.structure.startswith("pyramid") for st in studies)
    first_seed = min(r["params"]["seed"] for r in result.records)
    return {"scalability": save_figure(plot_scalability(studies, reference=SMAC_PYRAMID_STEPS if pyramid else None),
                                       out / "scalability.png"),
            "behaviours": save_figure(plot_behaviours(studies, seeds=[first_seed]), out / "behaviours.png"),
            "speedup": save_figure(plot_speedup(studies), out / "speedup.png")}


def _speedup_rows(result) -> list[dict]:
    from ..sim.sweep import speedups

    return speedups(result.table()).to_dict("records")


def _finite(value):
    """JSON-safe: NaN and infinities become null, NumPy scalars Python ones."""
    if isinstance(value, dict):
        return {k: _finite(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_finite(v) for v in value]
    if hasattr(value, "item") and not isinstance(value, (str, bytes)):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def summary_table(result) -> Table:
    """One row per structure, feed configuration and robot count: completed runs, makespan (h), the
    fit there, speed-up over the fewest robots, the lower bound and the ratio to it, busy
    fractions, and the SMAC authors' ticks for their pyramid. The title names the structures, feed
    configurations, claim rule, feeding and timing, and what was fitted (`fit_description`)."""
    from ..sim.study import SMAC_PYRAMID_STEPS, fit_description
    from ..sim.sweep import speedups

    studies = {(st.structure, st.feeds): st for st in result.studies()}
    table_rows = result.table()
    rows = speedups(table_rows).to_dict("records")
    fits = [f"{name} {feeds}: {st.fit.formula(3600)} h" for (name, feeds), st in studies.items() if st.fit]
    first = next(iter(studies.values()))
    names = ", ".join(dict.fromkeys(f"{st.structure} ({st.blocks} blocks)" for st in studies.values()))
    feed_labels = ", ".join(dict.fromkeys(st.feeds for st in studies.values()))
    feedings = ", ".join(dict.fromkeys(table_rows["feeding"]))
    title = (f"Scalability of {names}; feeds {feed_labels}; claims by {first.claim}, {feedings} feeding, "
             f"{first.timing} timing. Makespan: {fit_description(st.fit for st in studies.values())}"
             + (": " + "; ".join(fits) if fits else ""))
    table = Table(title=title, title_justify="left", caption_justify="left", box=box.SIMPLE_HEAD, padding=(0, 1, 0, 0),
                  show_edge=False,
                  caption="hours: mean makespan of the completed runs; speed-up over the fewest robots (ideal in brackets); LB: the summary's lower bound, "
                          "ratio: makespan / LB; busy: Move + Build + Ferry over the makespan, mean / max robot")
    with_ref = any(st.blocks == 316 and st.structure.startswith("pyramid") and st.feeds == "corner"
                   for st in studies.values())
    for col in ("structure", "feeds", "robots", "done", "hours", "fit h", "speed-up", "LB h", "ratio",
                "busy%", *(("SMAC ticks",) if with_ref else ())):
        table.add_column(col, justify="left" if col in ("structure", "feeds") else "right",
                         no_wrap=col in ("structure", "feeds", "robots", "speed-up"), overflow="fold")

    def num(v, fmt):
        return "-" if v is None or not math.isfinite(v) else format(v, fmt)

    for r in rows:
        st = studies[(r["structure"], r["feeds"])]
        fit = st.fit
        theirs = st.blocks == 316 and st.structure.startswith("pyramid") and st.feeds == "corner"  # one feed
        ref = SMAC_PYRAMID_STEPS.get(r["robots"]) if theirs else None
        table.add_row(r["structure"], r["feeds"], str(r["robots"]), f"{r['completed']}/{r['runs']}",
                      num(r["makespan_s"] / 3600, ".2f"),
                      num(float(fit(r["robots"])) / 3600 if fit is not None else math.nan, ".2f"),
                      f"{num(r['speedup'], '.2f')} ({r['ideal']:.3g})", num(r["lower_bound_s"] / 3600, ".2f"),
                      num(r["ratio_to_lower_bound"], ".2f"),
                      f"{num(r['busy_mean'] * 100, '.0f')}/{num(r['busy_max'] * 100, '.0f')}",
                      *((f"{ref:,}" if ref else "-",) if with_ref else ()))
    return table
