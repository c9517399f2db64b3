"""`smac simulate`: summary JSON keys, files written, exit codes."""

from __future__ import annotations

import json

from typer.testing import CliRunner

from smac_opt.cli import app

runner = CliRunner()
KEYS = {"success", "blocks_placed", "blocks_required", "makespan_s", "steps", "robots", "messages",
        "lower_bound_s", "wall_s"}


def test_simulate_json_and_files(tmp_path):
    r = runner.invoke(app, ["simulate", "plane", "--robots", "2", "--faults", "step=0.2", "--out", str(tmp_path),
                            "--json"])
    assert r.exit_code == 0, r.output
    summary = json.loads(r.stdout)
    assert KEYS <= set(summary) and summary["success"] and summary["blocks_placed"] == 100
    assert {"id", "Update", "Move", "Wait", "Build", "Ferry"} <= set(summary["robots"][0])
    assert summary["makespan_s"] >= summary["lower_bound_s"] > 0
    assert json.loads((tmp_path / "summary.json").read_text()) == summary
    events = [json.loads(line) for line in (tmp_path / "events.jsonl").read_text().splitlines()]
    assert sum(e["event"] == "placed" for e in events) == 100
    assert (tmp_path / "run.png").read_bytes()[:4] == b"\x89PNG"


def test_bad_options_exit_2_with_one_line():
    for args, message in ((["--faults", "wind=3"], "unknown fault"), (["--timing", "fast"], "unknown timing"),
                          (["--claim", "lottery"], "unknown claim rule")):
        r = runner.invoke(app, ["simulate", "arch", "--robots", "1", *args])
        assert r.exit_code == 2 and message in r.stderr and len(r.stderr.strip().splitlines()) == 1
    r = runner.invoke(app, ["simulate", "upside-down-l", "--robots", "1"])
    assert r.exit_code == 1 and "not achievable" in r.stderr


def test_replay_re_checks_a_run_from_its_log_and_names_the_first_violation(tmp_path):
    r = runner.invoke(app, ["simulate", "stairs", "--robots", "2", "--out", str(tmp_path), "--json"])
    assert r.exit_code == 0 and json.loads(r.stdout)["replay"] == {"ok": True, "first_violation": None}
    ok = runner.invoke(app, ["replay", str(tmp_path), "--json"])
    report = json.loads(ok.stdout)
    assert ok.exit_code == 0 and report["ok"] and report["placed"] == report["required"] == 20
    lines = (tmp_path / "events.jsonl").read_text().splitlines()
    first_pick = next(k for k, line in enumerate(lines) if '"event": "picked"' in line)
    block = json.loads(lines[first_pick])["block"]
    tampered = tmp_path / "tampered.jsonl"  # the log forgets a pick: the block is then placed from a feed
    tampered.write_text("\n".join(lines[:first_pick] + lines[first_pick + 1:]) + "\n")
    bad = runner.invoke(app, ["replay", str(tampered)])
    said = " ".join(bad.stdout.split())        # rich wraps lines at the terminal width (a long tmp path)
    assert bad.exit_code == 1 and f"block {block}" in said and "NOT clean" in said


def test_a_plan_the_robot_cannot_do_exits_1_before_simulating():
    r = runner.invoke(app, ["simulate", "arch", "--robots", "1", "--no-repair"])
    assert r.exit_code == 1 and "block 4 at [0, 0, 2]" in r.stderr and "out_of_reach" in r.stderr
    assert "blocks" not in r.stdout                       # refused before anything was simulated
    r = runner.invoke(app, ["simulate", "arch", "--robots", "1", "--links", "smac-code", "--json"])
    assert r.exit_code == 0 and json.loads(r.stdout)["blocks_placed"] == 11
