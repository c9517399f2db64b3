"""The `smac` CLI: structures, check, show, demo; every bad input gives exit 2 and one line."""

from __future__ import annotations

import json

import numpy as np
import pytest
from typer.testing import CliRunner

from smac_opt import structures
from smac_opt.cli import app

runner = CliRunner()


def run(*args: str):
    return runner.invoke(app, [str(a) for a in args])


def test_structures_json_lists_every_builtin():
    result = run("structures", "--json")
    assert result.exit_code == 0, result.output
    rows = {r["name"]: r for r in json.loads(result.stdout)}
    assert set(rows) == set(structures.BUILTINS)
    assert rows["pyramid"]["blocks"] == 316 and rows["pyramid"]["dims"] == [10, 10, 5]


def test_check_json_achievable_and_not():
    ok = run("check", "pyramid", "--json")
    assert ok.exit_code == 0
    info = json.loads(ok.stdout)
    assert {"name", "blocks", "dims", "layers", "achievable", "unsupported_cells"} <= set(info)
    assert info["achievable"] and info["blocks"] == 316 and info["layers"] == 5
    bad = run("check", "upside-down-l", "--json")
    assert bad.exit_code == 1
    assert json.loads(bad.stdout)["unsupported_cells"] == [[3, 0, 1], [3, 0, 2]]


def test_check_file_with_up_axis(tmp_path):
    a = np.zeros((3, 4, 2))  # axis 1 is up: a 3 x 2 footprint, 2 layers after dropping 2 empty ones
    a[:, 2, :] = 1
    a[0, 3, 0] = 1
    np.save(tmp_path / "s.npy", a)
    result = run("check", tmp_path / "s.npy", "--up-axis", "1", "--json")
    assert result.exit_code == 0, result.output
    info = json.loads(result.stdout)
    assert info["name"] == "s" and info["blocks"] == 7 and info["layers"] == 2 and info["dims"] == [2, 3, 2]


def test_export_writes_what_check_reads(tmp_path):
    for name in ("stairs.npy", "stairs.json", "stairs.vox"):
        axis = ["--up-axis", "1"] if name.endswith(".npy") else []
        result = run("export", "stairs", tmp_path / name, *axis)
        assert result.exit_code == 0, result.output
        info = json.loads(run("check", tmp_path / name, *axis, "--json").stdout)
        assert (info["blocks"], info["dims"]) == (20, [4, 2, 4]), name
    refused = run("export", "no-such-shape", tmp_path / "x.stl")
    assert refused.exit_code == 2 and "cannot write '.stl'" in refused.output     # before reading anything
    assert run("export", "arch", tmp_path / "a.json", "--up-axis", "1").exit_code == 2
    assert sorted(p.name for p in tmp_path.iterdir()) == ["stairs.json", "stairs.npy", "stairs.vox"]


def test_check_human_output_names_the_cells():
    result = run("check", "upside-down-l")
    assert result.exit_code == 1
    assert "NOT achievable" in result.stdout and "[3, 0, 1]" in result.stdout


def _npy(tmp_path, name, array):
    np.save(tmp_path / name, array)
    return tmp_path / name


@pytest.mark.parametrize(
    "make, message",
    [
        (lambda p: p / "missing.npy", "no such file"),
        (lambda p: (p / "a.txt").write_text("1") and p / "a.txt", "unsupported file type"),
        (lambda p: _npy(p, "empty.npy", np.zeros((2, 2, 2))), "no blocks"),
        (lambda p: _npy(p, "three.npy", np.full((2, 2, 2), 3)), "0 or 1"),
        (lambda p: _npy(p, "flat.npy", np.ones((4, 4))), "3-D"),
        (lambda p: _npy(p, "nan.npy", np.array([[[np.nan, 1.0]]])), "NaN"),
        (lambda p: _npy(p, "big.npy", np.lib.stride_tricks.as_strided(
            np.zeros(1, bool), shape=(500, 500, 401), strides=(0, 0, 0))), "exceeds the limit"),
        (lambda p: "pyramyd", "unknown structure 'pyramyd'"),
    ],
    ids=["missing", "extension", "empty", "non-binary", "2-D", "NaN", "absurd-dims", "unknown-name"],
)
def test_bad_input_exits_2_with_one_line(tmp_path, make, message):
    result = run("check", make(tmp_path))
    assert result.exit_code == 2, result.output
    assert result.stdout == ""
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and message in lines[0] and lines[0].startswith("smac: error:")
    assert "Traceback" not in result.output


def test_bad_up_axis_and_figure_type(tmp_path):
    bad_axis = run("check", _npy(tmp_path, "s.npy", np.ones((2, 2, 2))), "--up-axis", "3")
    assert bad_axis.exit_code == 2 and "up_axis must be 0, 1 or 2" in bad_axis.stderr
    bad_out = run("show", "arch", "--out", tmp_path / "x.gif")
    assert bad_out.exit_code == 2 and "figure type '.gif'" in bad_out.stderr
    builtin_axis = run("check", "arch", "--up-axis", "1")
    assert builtin_axis.exit_code == 2 and "z-up already" in builtin_axis.stderr


def test_demo_runs_every_stage(tmp_path):
    result = run("demo", "--out", tmp_path)
    assert result.exit_code == 0, result.output
    for stage in ("links", "motor", "plan", "navigate", "success: 316/316 blocks"):
        assert stage in result.stdout, stage
    for picture in ("pyramid.png", "pyramid_plan.png", "pyramid_climb.png", "pyramid_run.png"):
        assert (tmp_path / picture).read_bytes()[:4] == b"\x89PNG"
