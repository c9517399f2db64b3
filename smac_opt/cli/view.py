"""`smac view`: the interactive 3-D replay (run.html) and a video of a run `smac simulate --out` wrote."""

from __future__ import annotations

import json
import re
import sys
from pathlib import Path
from typing import Annotated, Optional

import typer
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn, TimeRemainingColumn

from ..errors import InvalidInputError
from . import app
from .output import check_count, check_distinct, check_file_path, check_number, console

MAX_SUBSTEPS = 20


def parse_size(text: str) -> tuple[int, int]:
    """``WIDTHxHEIGHT`` in pixels, e.g. ``1280x720``."""
    m = re.fullmatch(r"\s*(\d{1,5})\s*[xX]\s*(\d{1,5})\s*", text or "")
    if not m:
        raise InvalidInputError(f"--size {text!r}: give WIDTHxHEIGHT in pixels, e.g. --size 1280x720")
    return int(m.group(1)), int(m.group(2))


def run_events_path(run_dir: Path) -> Path:
    """``RUN_DIR/events.jsonl`` (or the log file itself), or a one-line `InvalidInputError` saying what to do."""
    if not run_dir.exists():
        raise InvalidInputError(f"no run at {run_dir}: give a folder `smac simulate ... --out DIR` wrote")
    path = run_dir / "events.jsonl" if run_dir.is_dir() else run_dir
    if not path.is_file():
        raise InvalidInputError(f"no event log at {path}: write one with `smac simulate STRUCTURE --robots N "
                                f"--out {run_dir}`")
    return path


@app.command("view")
def view(
    run_dir: Annotated[Path, typer.Argument(help="Folder `smac simulate --out` wrote (or its events.jsonl).")],
    out: Annotated[Optional[Path], typer.Option(
        "--out", help="HTML file to write (default RUN_DIR/run.html unless only --video is given).")] = None,
    video: Annotated[Optional[Path], typer.Option(
        "--video", help="Render a video (.mp4); the HTML too only with --out.")] = None,
    fps: Annotated[float, typer.Option("--fps", help="Video frames per second.")] = 30.0,
    duration: Annotated[float, typer.Option("--duration", help="Video length in seconds (whole run).")] = 20.0,
    frames: Annotated[Optional[int], typer.Option(
        "--frames", help="Number of video frames (overrides --duration: the video lasts frames/fps s).")] = None,
    size: Annotated[str, typer.Option("--size", help="Video size in pixels, WIDTHxHEIGHT (even numbers).")
                    ] = "1280x720",
    substeps: Annotated[Optional[int], typer.Option(
        "--substeps", help="FK samples inside each swing (default: 3, fewer over 200,000 steps).")] = None,
) -> None:
    """Write the interactive 3-D replay of a run (one offline HTML file: scrub, play, hover a block)
    and, with --video, an MP4 rendered headlessly. Exit 2 if RUN_DIR has no event log."""
    from ..viz.scene import load_run

    path = run_events_path(run_dir)
    folder = run_dir if run_dir.is_dir() else run_dir.parent
    html = out if out is not None else (None if video is not None else folder / "run.html")
    check_distinct({"--out": html, "--video": video})
    check_file_path(html, "--out")
    if html is not None and html.suffix.lower() not in (".html", ".htm"):
        raise InvalidInputError(f"--out {html}: the viewer is an .html file")
    check_file_path(video, "--video")
    width, height = parse_size(size)
    check_number(fps, "--fps", low=0.0, high=240.0, low_open=True)
    if frames is None:
        check_number(duration, "--duration", low=0.0, high=36_000.0, low_open=True, unit="s")
    else:
        check_count(frames, "--frames", 1, 100_000)
    if substeps is not None:
        check_count(substeps, "--substeps", 0, MAX_SUBSTEPS)
    if video is not None and video.suffix.lower() not in (".mp4", ".m4v", ".mov"):
        raise InvalidInputError(f"--video {video}: write an .mp4 (or .m4v, .mov) file")
    if video is not None and (width % 2 or height % 2 or not (16 <= width <= 3840 and 16 <= height <= 3840)):
        raise InvalidInputError(f"--size {size}: width and height must be even, 16..3840 pixels")
    scene = load_run(path, title=run_title(folder), substeps=substeps)
    if html is not None:
        from ..viz.web import write_html

        write_html(scene, html)
        console.print(f"wrote {html} ({html.stat().st_size / 1e6:.1f} MB; open it in a browser, no server needed)")
    if video is not None:
        from ..viz.video import write_video

        n = frames if frames is not None else max(1, int(round(fps * duration)))
        columns = (TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn(),
                   TimeRemainingColumn())
        with Progress(*columns, console=console, transient=True, disable=not sys.stdout.isatty()) as bar:
            task = bar.add_task("rendering frames", total=n)
            write_video(scene, video, fps=fps, frames=n, size=(width, height),
                        progress=lambda done, total: bar.update(task, completed=done))
        console.print(f"wrote {video} ({n} frames, {n / fps:.1f} s at {fps:g} fps)")


def run_title(folder: Path) -> str:
    """"STRUCTURE, N robots" from the run's summary.json (as `smac simulate` titles run.html), else the folder name."""
    try:
        summary = json.loads((folder / "summary.json").read_text(encoding="utf-8"))
        return f"{summary['structure']}, {int(summary['robots_count'])} robots"
    except (OSError, ValueError, KeyError, TypeError):
        return folder.resolve().name or "run"
