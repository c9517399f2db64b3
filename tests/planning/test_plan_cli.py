"""`smac plan`: JSON, pictures, saved plans, and one-line errors with the right exit codes."""

from __future__ import annotations

import json

from typer.testing import CliRunner

from smac_opt.cli import app
from smac_opt.planning import ConstructionPlan

runner = CliRunner()


def run(*args):
    return runner.invoke(app, [str(a) for a in args])


def test_plan_json_is_a_loadable_plan():
    result = run("plan", "pyramid", "--robots", "3", "--claim", "optimal", "--divisions", "graph", "--json")
    assert result.exit_code == 0, result.output
    data = json.loads(result.stdout)
    plan = ConstructionPlan.from_dict(data)
    assert plan.blocks == 316 and plan.robots == 3 and plan.claim_rule == "optimal"
    assert data["summary"]["blocks"] == 316 and data["summary"]["tasks"] == len(plan.tasks())
    assert sum(t.purpose == "build" for t in plan.tasks()) == 316


def test_plan_table_plot_and_save(tmp_path):
    png, saved = tmp_path / "p" / "plan.png", tmp_path / "plan.json"
    result = run("plan", "castle", "--robots", "2", "--feed", "-1,-1", "--feed", "9,9",
                 "--plot", png, "--save", saved)
    assert result.exit_code == 0, result.output
    assert "castle: 152 blocks, 2 robots" in result.stdout and "tasks" in result.stdout
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    plan = ConstructionPlan.from_json(saved.read_text())
    assert plan.site.feeds == ((-1, -1), (9, 9))


def test_a_structure_the_robot_cannot_build_is_refused_at_plan_time_with_exit_1():
    result = run("plan", "tower", "--robots", "2", "--no-repair")
    assert result.exit_code == 1 and len(result.stderr.strip().splitlines()) == 1
    assert "block 16 at [1, 1, 4]" in result.stderr or "at [0, 0, 4]" in result.stderr
    repaired = run("plan", "tower", "--robots", "2")      # by default: planned again with stairs
    assert repaired.exit_code == 0 and "repaired with stairs" in repaired.stdout
    assert "block 16 at [1, 1, 4]" in repaired.stdout or "at [0, 0, 4]" in repaired.stdout


def test_unachievable_structure_exits_1_naming_the_cells():
    result = run("plan", "upside-down-l", "--robots", "2")
    assert result.exit_code == 1
    assert "[3, 0, 1]" in result.stderr and "[3, 0, 2]" in result.stderr
    assert len(result.stderr.strip().splitlines()) == 1


def test_feed_sides_puts_one_feed_at_the_middle_of_each_side_of_the_floor(tmp_path):
    saved = tmp_path / "plan.json"
    result = run("plan", "plane", "--robots", "2", "--feed", "sides", "--feed", "-1,-1", "--save", saved)
    assert result.exit_code == 0, result.output
    # plane: 10 x 10 at x, y = 0..9, the floor one column wider on each side (-1..10), middle 4
    assert ConstructionPlan.from_json(saved.read_text()).site.feeds == ((4, -1), (10, 4), (4, 10), (-1, 4), (-1, -1))


def test_bad_feed_exits_2_with_one_line():
    for feed, words in (("3", "X,Y"), ("middle", "sides"), ("a,b", "integers"), ("4,4", "footprint"), ("99,0", "off the floor")):
        result = run("plan", "pyramid", "--robots", "2", "--feed", feed)
        assert result.exit_code == 2, (feed, result.output)
        assert words in result.stderr and len(result.stderr.strip().splitlines()) == 1


def test_other_bad_options_exit_2():
    for args in (("--robots", "0"), ("--robots", "2", "--claim", "vote"), ("--robots", "2", "--divisions", "x")):
        result = run("plan", "plane", *args)
        assert result.exit_code == 2 and len(result.stderr.strip().splitlines()) == 1
