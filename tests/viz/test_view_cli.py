"""`smac view`, and the --html pages of `smac simulate`, `smac plan` and `smac navigate`."""

from __future__ import annotations

import shutil

import pytest
from typer.testing import CliRunner

import smac_opt.viz.web as web
from smac_opt.cli import app

runner = CliRunner()


def one_error_line(r, code: int = 2) -> str:
    assert r.exit_code == code, r.output
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("smac: error: "), r.stderr
    return lines[0]


def test_simulate_out_writes_the_viewer_beside_the_log(cube_run):
    html = (cube_run / "run.html").read_text()
    assert html.startswith("<!doctype html>") and 'id="smac-data"' in html
    assert not [p.name for p in cube_run.iterdir() if p.name.startswith(".")]     # no staging folder left


def test_view_writes_run_html_into_the_run_folder_or_where_out_says(cube_run, tmp_path):
    run = tmp_path / "run"
    shutil.copytree(cube_run, run)
    (run / "run.html").unlink()
    r = runner.invoke(app, ["view", str(run)])
    assert r.exit_code == 0, r.output
    assert (run / "run.html").read_text() == (cube_run / "run.html").read_text()   # the same page, same title
    r = runner.invoke(app, ["view", str(run / "events.jsonl"), "--out", str(tmp_path / "elsewhere" / "v.html")])
    assert r.exit_code == 0, r.output
    assert (tmp_path / "elsewhere" / "v.html").stat().st_size > 100_000


def test_a_bad_run_dir_is_one_error_line_and_exit_2(tmp_path):
    assert "no run at" in one_error_line(runner.invoke(app, ["view", str(tmp_path / "nowhere")]))
    assert "no event log at" in one_error_line(runner.invoke(app, ["view", str(tmp_path)]))
    (tmp_path / "events.jsonl").write_text('{"t": 0, "event": "fed"}\n')
    assert "site header" in one_error_line(runner.invoke(app, ["view", str(tmp_path)]))
    (tmp_path / "events.jsonl").write_text("{\n")
    assert "line 1 is not JSON" in one_error_line(runner.invoke(app, ["view", str(tmp_path)]))
    assert sorted(p.name for p in tmp_path.iterdir()) == ["events.jsonl"]


@pytest.mark.parametrize("args, message", [
    (["--out", "page.txt"], ".html"), (["--video", "v.gif"], ".mp4"), (["--video", "v.mp4", "--size", "big"], "WIDTHx"),
    (["--video", "v.mp4", "--fps", "0"], "--fps"), (["--video", "v.mp4", "--frames", "0"], "--frames"),
    (["--out", "same.mp4", "--video", "same.mp4"], "both name")])
def test_bad_options_are_one_error_line_and_write_nothing(cube_run, tmp_path, monkeypatch, args, message):
    monkeypatch.chdir(tmp_path)
    assert message in one_error_line(runner.invoke(app, ["view", str(cube_run), *args]))
    assert list(tmp_path.iterdir()) == []


def test_a_failure_while_writing_the_page_leaves_no_file(cube_run, tmp_path, monkeypatch):
    def broken(scene):
        raise KeyboardInterrupt

    monkeypatch.setattr(web, "scene_html", broken)
    out = tmp_path / "new" / "run.html"
    r = runner.invoke(app, ["view", str(cube_run), "--out", str(out)])
    assert r.exit_code == 130
    assert list(tmp_path.iterdir()) == []                                   # not even the folder it made


def test_plan_and_navigate_write_their_pages(tmp_path):
    plan, nav = tmp_path / "plan.html", tmp_path / "nav.html"
    r = runner.invoke(app, ["plan", "stairs", "--robots", "2", "--html", str(plan)])
    assert r.exit_code == 0 and "claimed by R1" in plan.read_text(), r.output
    r = runner.invoke(app, ["navigate", "stairs", "--from=-1,0,-1,+z", "--to", "3,0,3,+z", "--html", str(nav)])
    assert r.exit_code == 0 and "Face* footsteps" in nav.read_text(), r.output
    assert "the 3-D view is an .html file" in one_error_line(
        runner.invoke(app, ["plan", "stairs", "--robots", "2", "--html", str(tmp_path / "p.png")]))


def test_the_readme_viewer_commands_run_as_written(cube_run, tmp_path, monkeypatch):
    """The README's Viewer block: `smac view` on a run folder (the cube's, as run/; the video cut to
    four frames to keep the test short); the simulate line is the CLI tour's and is run there."""
    import re
    import shlex
    from pathlib import Path

    readme = (Path(__file__).resolve().parents[2] / "README.md").read_text()
    block = re.search(r"## Viewer\n.*?```bash\n(.*?)```", readme, re.S).group(1)
    lines = [shlex.split(line, comments=True) for line in block.splitlines() if line.strip()]
    assert [a[:2] for a in lines] == [["smac", "simulate"], ["smac", "view"], ["smac", "view"]]
    assert lines[0][lines[0].index("--out") + 1] == "run/"
    shutil.copytree(cube_run, tmp_path / "run")
    monkeypatch.chdir(tmp_path)
    for argv in lines[1:]:
        fast = ["--frames", "4", "--size", "320x240"] if "--video" in argv else []
        r = runner.invoke(app, argv[1:] + fast)
        assert r.exit_code == 0, r.output
    assert (tmp_path / "pyramid.html").read_text() == (cube_run / "run.html").read_text()
    assert (tmp_path / "run.mp4").stat().st_size > 1000


def page_data(html) -> dict:
    import json
    import re

    return json.loads(re.search(r'id="smac-data">(.*?)</script>', html.read_text(), re.S).group(1))


def test_the_page_gives_the_runs_verdict_from_its_summary_or_else_from_the_log(cube_run, failed_run, tmp_path):
    assert page_data(cube_run / "run.html")["verdict"] == ["success", "success: 27/27 blocks placed"]
    failed = ["failed", "FAILED (0/2 blocks placed): t=105.0 s: robot 0 picks block 1 while holding block 0"]
    assert page_data(failed_run / "run.html")["verdict"] == failed               # as simulate --out wrote it
    run = tmp_path / "run"
    shutil.copytree(failed_run, run)
    (run / "run.html").unlink()
    assert runner.invoke(app, ["view", str(run)]).exit_code == 0
    assert page_data(run / "run.html")["verdict"] == failed                      # smac view reads summary.json
    (run / "summary.json").unlink()
    assert runner.invoke(app, ["view", str(run)]).exit_code == 0
    assert page_data(run / "run.html")["verdict"] == ["failed", "did not finish: 0/2 blocks placed (no summary.json)"]
