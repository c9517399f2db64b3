"""The README runs as written on a fresh clone: its Python example and every command of its CLI tour."""

from __future__ import annotations

import ast
import re
import shlex
import subprocess
import sys
from pathlib import Path

import pytest
from typer.testing import CliRunner

from smac_opt.cli import app

README = Path(__file__).resolve().parents[1] / "README.md"


def _block(heading: str, language: str) -> str:
    return re.search(rf"## {heading}\n\n```{language}\n(.*?)```", README.read_text(), re.S).group(1)


def test_readme_library_example(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    namespace: dict = {}
    exec(compile(_block("Library", "python"), str(README), "exec"), namespace)
    assert (len(namespace["pyramid"]), namespace["pyramid"].dims) == (316, (10, 10, 5))
    assert namespace["arch"] == namespace["structures"].arch()       # the file round trip
    climb, run = namespace["climb"], namespace["run"]
    assert namespace["motor"].name == "JX PDI-HV5932MG"      # the paper's servo (§III-B)
    assert climb.path.inching == 4
    # every value the README states in a comment (`expression   # value`) is what the expression
    # gives on a fresh run, so the README cannot drift from the code (its 25.0 h makespan included)
    stated = _stated_values(_block("Library", "python"))
    assert "round(run.makespan_s / 3600, 1)" in " ".join(stated) and "replay(run.events).ok" in stated
    for expression, value in stated.items():
        assert eval(expression, namespace) == value, expression
    # and that makespan is one no schedule could beat: all 316 blocks picked and placed once at
    # 20 + 10 s each (paper §V-B), shared by the 4 robots; and the busiest robot's logged actions
    actions = ("step", "step-failed", "lifted", "picked", "placed", "handed-off")
    busiest = max(sum(e["t"] - e["start"] for e in run.events if e["robot"] == k and e["event"] in actions)
                  for k in range(4))
    assert run.makespan_s >= max(316 * 2 * (20.0 + 10.0) / 4, busiest)


def _stated_values(code: str) -> dict:
    """``{expression: value}`` for each line ``expression  # value`` (or ``# value: words``) whose
    comment starts with a Python literal."""
    stated = {}
    for line in code.splitlines():
        expression, sep, comment = line.partition("  # ")
        if not sep:
            continue
        try:
            ast.parse(expression.strip(), mode="eval")
            value = ast.literal_eval(comment.split(":")[0].strip())
        except (SyntaxError, ValueError):
            continue
        stated[expression.strip()] = value
    return stated


TOUR = [shlex.split(line, comments=True) for line in _block("CLI tour", "bash").splitlines()]


@pytest.fixture(scope="module")
def tour_dir(tmp_path_factory) -> Path:
    """One folder for the whole tour: later commands read what earlier ones wrote."""
    return tmp_path_factory.mktemp("tour")


@pytest.mark.parametrize("argv", [a for a in TOUR if a and a[0] != "source"], ids=lambda a: " ".join(a)[:60])
def test_readme_tour_command_runs_as_written(argv, tour_dir, monkeypatch):
    monkeypatch.chdir(tour_dir)
    if argv[0] == "python":
        done = subprocess.run([sys.executable, *argv[1:]], capture_output=True, text=True, timeout=120)
        assert done.returncode == 0, done.stderr
        return
    assert argv[0] == "smac", argv
    result = CliRunner().invoke(app, argv[1:])
    assert result.exit_code == 0, result.output


def test_readme_commands_are_the_ci_commands():
    ci = (README.parent / ".ci" / "run").read_text()
    first_lines = README.read_text().split("```bash\n", 1)[1].splitlines()[:2]
    assert "smac demo" in first_lines[0]
    for step in first_lines[1].split(" && ")[1:]:
        assert step in ci, step
