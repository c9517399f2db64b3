"""A small real run shared by the viewer tests: the 3x3x3 cube built by two robots (`smac simulate --out`)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from typer.testing import CliRunner

from smac_opt.cli import app


@pytest.fixture(scope="session")
def cube_run(tmp_path_factory) -> Path:
    """The folder `smac simulate cube --robots 2 --out` wrote (summary, events, run.png, run.html)."""
    out = tmp_path_factory.mktemp("cube-run")
    r = CliRunner().invoke(app, ["simulate", "cube", "--robots", "2", "--out", str(out), "--json"])
    assert r.exit_code == 0, r.output
    assert json.loads(r.stdout)["replay"]["ok"]
    return out


@pytest.fixture(scope="session")
def cube_events(cube_run) -> list[dict]:
    return [json.loads(line) for line in (cube_run / "events.jsonl").read_text().splitlines() if line.strip()]
