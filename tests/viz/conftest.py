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


@pytest.fixture(scope="session")
def failed_run(tmp_path_factory) -> Path:
    """A run that fails, written as `smac simulate --out` writes one (`write_run`): a 2x1 plane, one robot,
    its first placement cut from its tasks. It picks block 0 at the feed, never places it, and the
    executor stops it when it picks again; meanwhile the operator fed block 1 into the same feed cell."""
    from smac_opt import structures
    from smac_opt.cli.simulate import write_run
    from smac_opt.planning import plan_construction
    from smac_opt.sim import Simulation
    from smac_opt.site import Site

    s = structures.plane(2, 1)
    sim = Simulation(plan_construction(s, site=Site.default(s, 1, seed=0)))
    robot = sim.robots[0]
    robot.tasks = [t for t in robot.tasks if not (t.block == 0 and t.kind == "place")]
    result = sim.run()
    assert not result.success and result.failure == "t=105.0 s: robot 0 picks block 1 while holding block 0"
    out = tmp_path_factory.mktemp("failed-run")
    write_run(out, {"structure": "plane", "robots_count": 1, **result.to_dict()}, result, title="plane, 1 robot")
    return out
