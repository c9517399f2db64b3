"""Shared CLI output and argument checks: JSON on stdout, rich tables for people, and the
validations every command runs on its arguments before any work or any write."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import typer
from rich.console import Console

from ..errors import InvalidInputError
from ..formats import check_output_file, check_output_folder

console = Console()

MAX_SEED = 2**63 - 1
"""Seeds are 0 .. 2**63 - 1: what NumPy's generators and every seed derived from them (seed + k) accept."""
MAX_ROBOTS = 1024
"""More robots than this in one run is surely a typo."""
FIGURE_TYPES = (".png", ".pdf", ".svg")
"""The picture types `smac_opt.viz.save_figure` writes (checked against it in the tests)."""


def emit_json(data: Any) -> None:
    """Print ``data`` as indented JSON on stdout."""
    typer.echo(json.dumps(data, indent=2, sort_keys=False))


def check_seed(seed: int, option: str = "--seed", *, runs: int = 1) -> int:
    """``seed`` (and the ``runs - 1`` seeds after it) within 0 .. `MAX_SEED`."""
    if not 0 <= seed <= MAX_SEED - (runs - 1):
        top = "2**63 - 1" if runs == 1 else f"2**63 - {runs} with {runs} runs"
        raise InvalidInputError(f"{option} {seed} is out of range: seeds are 0 to {top}")
    return seed


def seed_option(help: str) -> Any:
    """The ``--seed`` option, checked while the arguments are parsed (before any work)."""
    return typer.Option("--seed", help=f"{help} (0 to 2**63 - 1)", callback=lambda value: check_seed(value))


def check_number(value: float, option: str, *, low: float | None = None, high: float | None = None,
                 low_open: bool = False, unit: str = "") -> float:
    """A finite ``value`` within [low, high] (``low_open``: low excluded); the error names the range."""
    ok = math.isfinite(value)
    if ok and low is not None:
        ok = value > low if low_open else value >= low
    if ok and high is not None:
        ok = value <= high
    if not ok:
        unit_s = f" {unit}" if unit else ""
        if low is not None and high is not None:
            want = (f"more than {low:g} and at most {high:g}{unit_s}" if low_open
                    else f"{low:g} to {high:g}{unit_s}")
        elif low is not None:
            want = f"{'greater than' if low_open else 'at least'} {low:g}{unit_s}"
        elif high is not None:
            want = f"at most {high:g}{unit_s}"
        else:
            want = "a finite number"
        raise InvalidInputError(f"{option} {value:g} is out of range: give {want}")
    return value


def check_count(value: int, option: str, low: int, high: int) -> int:
    """An integer option within [low, high]."""
    if not low <= value <= high:
        raise InvalidInputError(f"{option} {value} is out of range: give {low} to {high:,}")
    return value


def check_figure_path(path: Path | None, option: str) -> Path | None:
    """A picture path: a type `save_figure` writes, and a place it can be written; writes nothing."""
    if path is None:
        return None
    suffix = path.suffix.lower()
    if suffix not in FIGURE_TYPES:
        raise InvalidInputError(f"{option} {path}: figure type {suffix or '(none)'!r} not supported; "
                                f"use {', '.join(FIGURE_TYPES)}")
    return check_output_file(path, option)


def check_file_path(path: Path | None, option: str) -> Path | None:
    """An output file that can be written; writes nothing."""
    return None if path is None else check_output_file(path, option)


def check_folder_path(path: Path | None, option: str) -> Path | None:
    """An output folder that can be made or written in; writes nothing."""
    return None if path is None else check_output_folder(path, option)


def check_distinct(option_paths: dict[str, Path | None]) -> None:
    """Two options must not name the same output file."""
    seen: dict[Path, str] = {}
    for option, path in option_paths.items():
        if path is None:
            continue
        key = Path(path).absolute()
        if key in seen:
            raise InvalidInputError(f"{seen[key]} and {option} both name {path}; give two files")
        seen[key] = option
