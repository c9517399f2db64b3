"""Ctrl-C during `smac simulate --out DIR`: exit 130, one line, nothing half-written, no folder left behind."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest
from typer.testing import CliRunner

import smac_opt.sim
import smac_opt.viz
from smac_opt.cli import app
from smac_opt.cli import simulate as simulate_cli

runner = CliRunner()
TINY = '{"cells": [[0, 0, 0], [1, 0, 0], [0, 1, 0]]}'
"""Three blocks: the run takes well under a second once the kinematics are warm."""


@pytest.fixture
def tiny(tmp_path) -> Path:
    path = tmp_path / "tiny.json"
    path.write_text(TINY)
    return path


def simulate(structure: Path, out: Path):
    return runner.invoke(app, ["simulate", str(structure), "--robots", "1", "--out", str(out)])


def assert_interrupted(r, out: Path) -> None:
    assert r.exit_code == 130, r.output
    assert r.stderr.strip().splitlines() == [f"smac: error: interrupted: nothing written to {out}"]


def test_ctrl_c_inside_the_simulation_writes_nothing_and_removes_no_folder_of_the_users(monkeypatch, tiny, tmp_path):
    real = smac_opt.sim.simulate

    def interrupted_after_one_block(plan, geometry, *, progress, **kwargs):
        def tick(placed, required):
            progress(placed, required)
            if placed >= 1:
                raise KeyboardInterrupt

        return real(plan, geometry, progress=tick, **kwargs)

    monkeypatch.setattr(smac_opt.sim, "simulate", interrupted_after_one_block)
    out = tmp_path / "runs" / "one"
    assert_interrupted(simulate(tiny, out), out)
    assert not (tmp_path / "runs").exists()
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "notes.txt").write_text("kept")
    assert_interrupted(simulate(tiny, mine), mine)
    assert [p.name for p in mine.iterdir()] == ["notes.txt"]


def test_ctrl_c_while_writing_leaves_no_file_and_no_folder_it_made(monkeypatch, tiny, tmp_path):
    def interrupted_plot(fig, path, **kwargs):
        assert {p.name for p in Path(path).parent.iterdir()} == {"summary.json", "events.jsonl"}  # staged only
        raise KeyboardInterrupt

    monkeypatch.setattr(smac_opt.viz, "save_figure", interrupted_plot)
    out = tmp_path / "new" / "run"
    assert_interrupted(simulate(tiny, out), out)
    assert [p.name for p in tmp_path.iterdir()] == ["tiny.json"]
    out.mkdir(parents=True)
    (out / "summary.json").write_text("{}")  # an earlier run's file stays as it was
    assert_interrupted(simulate(tiny, out), out)
    assert [p.name for p in out.iterdir()] == ["summary.json"] and (out / "summary.json").read_text() == "{}"


@pytest.fixture
def terminal_sigint():
    """SIGINT raises KeyboardInterrupt, as in a terminal (a run started with nohup inherits it ignored)."""
    before = signal.signal(signal.SIGINT, signal.default_int_handler)
    yield
    signal.signal(signal.SIGINT, before)


def test_ctrl_c_during_the_final_renames_is_held_until_all_three_are_in(monkeypatch, tiny, tmp_path, terminal_sigint):
    out = tmp_path / "run"
    real = os.replace

    def replace_then_ctrl_c(src, dst):
        real(src, dst)
        if Path(dst) == out / "summary.json":
            signal.raise_signal(signal.SIGINT)

    monkeypatch.setattr(simulate_cli.os, "replace", replace_then_ctrl_c)
    r = simulate(tiny, out)
    assert r.exit_code == 130, r.output
    assert r.stderr.strip().splitlines() == [
        f"smac: error: interrupted after summary.json, events.jsonl, run.png, run.html were written to {out}"]
    assert sorted(p.name for p in out.iterdir()) == ["events.jsonl", "run.html", "run.png", "summary.json"]
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler     # restored after the renames


ANNOUNCED = """
import signal, sys
from smac_opt.cli import main, simulate

signal.signal(signal.SIGINT, signal.default_int_handler)  # as in a terminal, even when started with nohup

real = simulate.run_simulation

def announced(*args, **kwargs):
    print("simulating", file=sys.stderr, flush=True)
    return real(*args, **kwargs)

simulate.run_simulation = announced
sys.argv[0] = "smac"
main()
"""
"""The real CLI, saying on stderr when the simulation starts (planning it takes seconds in a fresh process)."""


def test_sigint_to_a_running_smac_simulate_exits_130_with_nothing_written(tmp_path):
    out = tmp_path / "run"
    proc = subprocess.Popen([sys.executable, "-c", ANNOUNCED, "simulate", "cube", "--robots", "1", "--out", str(out)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        assert proc.stderr.readline() == "simulating\n"
        proc.send_signal(signal.SIGINT)
        stdout, stderr = proc.communicate(timeout=120)
    finally:
        proc.kill()
    assert proc.returncode == 130, stderr
    assert stderr.strip().splitlines() == [f"smac: error: interrupted: nothing written to {out}"]
    assert "Traceback" not in stdout + stderr and not out.exists()
