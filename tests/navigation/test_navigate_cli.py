"""`smac navigate`: JSON report, trajectory file, picture; bad faces exit 2, no path exits 1."""

from __future__ import annotations

import json
import math

import pytest

from typer.testing import CliRunner

from smac_opt.cli import app
from smac_opt.design import InchwormGeometry

runner = CliRunner()
ENGAGE_S, DISENGAGE_S = 20.0, 10.0
"""Paper §V-B: about 20 s to engage the gripper and 10 s to disengage it, per step."""


def recount_seconds(rep, engage, disengage):
    """Total time from the JSON's own steps: each step's motion (last minus first sample time), one
    engage, and one disengage when the moving foot stood on a face (foot 1 starts on --from, foot 2
    free), tracked from the step list alone."""
    where = {1: rep["start"], 2: None}
    total = 0.0
    for s in rep["steps"]:
        assert where[s["base_foot"]] == s["anchor"] and where[3 - s["base_foot"]] == s["from"]
        total += s["t_s"][-1] - s["t_s"][0] + engage + (disengage if s["from"] is not None else 0.0)
        where[3 - s["base_foot"]] = s["to"]
    return total


def run(*args):
    return runner.invoke(app, [str(a) for a in args])


def test_navigate_json_trajectories_and_plot(tmp_path):
    out, plot = tmp_path / "traj.json", tmp_path / "nav.png"
    r = run("navigate", "plane", "--from", "0,0,0,+z", "--to", "9,9,0,+z", "--json", "--out", out, "--plot", plot)
    assert r.exit_code == 0, r.output
    rep = json.loads(r.stdout)
    assert rep["inching"] == len(rep["steps"]) == 5
    # five engages; four disengages: the first step swings the free foot, docked nowhere
    assert rep["steps"][0]["from"] is None and all(s["from"] for s in rep["steps"][1:])
    assert rep["total_time_s"] == pytest.approx(recount_seconds(rep, ENGAGE_S, DISENGAGE_S), rel=1e-12)
    assert {"ompl_calls", "step_cache_hits", "motion_cache_hits", "wall_s"} <= set(rep["planner"])
    assert rep["motor"]["within_rating"] is True
    traj = json.loads(out.read_text())["steps"]
    assert len(traj) == 5 and traj[-1]["trajectory"]["duration_s"] > 0
    assert plot.read_bytes()[:4] == b"\x89PNG"


def test_json_has_each_steps_joint_configurations_as_out_writes_them(tmp_path):
    out = tmp_path / "traj.json"
    r = run("navigate", "plane", "--from", "0,0,0,+z", "--to", "2,0,0,+z", "--json", "--out", out)
    assert r.exit_code == 0, r.output
    steps = json.loads(r.stdout)["steps"]
    written = json.loads(out.read_text())["steps"]
    joints = len(InchwormGeometry.paper().joint_limits)
    assert joints == 5 and len(steps) == len(written) >= 1
    for step, file_step in zip(steps, written):
        assert step["q_rad"] and all(len(q) == joints and all(map(math.isfinite, q)) for q in step["q_rad"])
        assert step["q_rad"] == file_step["trajectory"]["q"] and step["t_s"] == file_step["trajectory"]["t"]
    assert steps[0]["q_rad"][0] == written[0]["trajectory"]["q"][0]


def test_engage_times_are_configurable():
    r = run("navigate", "plane", "--from", "0,0,0,+z", "--to", "4,0,0,+z", "--engage", "5s", "--disengage",
            "0.5min", "--json")
    rep = json.loads(r.stdout)
    assert rep["engage_s"] == 5.0 and rep["disengage_s"] == 30.0        # units parsed: 0.5 min = 30 s
    assert rep["inching"] >= 2                                          # so a docked foot disengages
    assert rep["total_time_s"] == pytest.approx(recount_seconds(rep, 5.0, 30.0), rel=1e-12)


def test_bad_faces_exit_2_and_no_path_exits_1(tmp_path):
    for face, message in (("0,0,0,+x", "not an exposed face"), ("0,0,+z", "must be X,Y,Z,DIR"),
                          ("0,0,0,+w", "unknown face direction")):
        r = run("navigate", "plane", "--from", face, "--to", "2,0,0,+z")
        assert r.exit_code == 2 and message in r.stderr and len(r.stderr.strip().splitlines()) == 1
    r = run("navigate", "plane", "--from", "0,0,0,+z", "--to", "2,0,0,+z", "--engage", "-3s")
    assert r.exit_code == 2 and "must not be negative" in r.stderr
    r = run("navigate", "plane", "--from", "0,0,0,+z", "--to", "2,0,0,+z", "--planner", "Dijkstra")
    assert r.exit_code == 2 and "unknown planner" in r.stderr
    # a one-cell shaft 6 blocks deep: its bottom is out of reach from the rim (reach 5.76 L)
    shaft = [[x, y, z] for x in range(3) for y in range(3) for z in range(7) if (x, y) != (1, 1)] + [[1, 1, 0]]
    (tmp_path / "shaft.json").write_text(json.dumps({"cells": shaft}))
    r = run("navigate", tmp_path / "shaft.json", "--from", "-1,-1,-1,+z", "--to", "1,1,0,+z")
    assert r.exit_code == 1 and "no path" in r.stderr
