"""Sweeps on dask (issue 13): the grid, a real LocalCluster, the store and resuming, the tidy table,
failed runs as rows, `smac study scalability` with several structures and feed configurations."""

from __future__ import annotations

import json
import math
import socket
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from typer.testing import CliRunner

from smac_opt import structures
from smac_opt.cli import app
from smac_opt.errors import InvalidInputError, UnknownNameError
from smac_opt.sim import SimConfig, replay
from smac_opt.sim.study import RunSpec, StudyResult, StudyRun, execute
from smac_opt.sim.sweep import (RUNS_FOLDER, TABLE_COLUMNS, SweepResult, feed_config, grid, read_table,
                                record_path, speedups, sweep)

runner = CliRunner()
STRUCTURES = {"stairs": structures.stairs(), "upside-down-l": structures.upside_down_l()}
"""A small buildable shape and one the planner refuses (an upside-down L overhang)."""
FEEDS = ("corner", "sides")
WALL = ["wall_s", "planner_wall_s"]
"""The only columns two sweeps of the same grid may differ in."""


@pytest.fixture(scope="module")
def client():
    """A real local cluster: two single-threaded worker processes, as on this 2-core machine."""
    from distributed import Client, LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0",
                      silence_logs=40) as cluster, Client(cluster, set_as_default=False) as c:
        yield c


@pytest.fixture(scope="module")
def tiny(client, tmp_path_factory):
    """stairs and the upside-down L, 1-2 robots, corner and sides feeds, seed 0, on the cluster."""
    out = tmp_path_factory.mktemp("sweep")
    calls = []
    result = sweep(STRUCTURES, robots=(1, 2), feeds=FEEDS, seeds=1, out=out, client=client,
                   progress=lambda done, total, record: calls.append((done, total, record and record["key"])))
    return result, out, calls


def test_the_grid_is_structures_then_feeds_then_robots_then_seeds():
    specs = grid(STRUCTURES, robots=(2, 1), feeds=("sides", "3,-1;-1,3"), seeds=(7, 5))
    assert [(s.name, s.feeds, s.robots, s.seed) for s in specs][:5] == [
        ("stairs", "sides", 2, 7), ("stairs", "sides", 2, 5), ("stairs", "sides", 1, 7), ("stairs", "sides", 1, 5),
        ("stairs", "3,-1;-1,3", 2, 7)]
    assert len(specs) == 2 * 2 * 2 * 2 and len({s.key for s in specs}) == 16
    stairs = structures.stairs()  # floor x -1..4, y -1..2: 'sides' puts a feed in the middle of each side
    assert specs[0].feed_columns == ((1, -1), (4, 0), (1, 2), (-1, 0))
    assert specs[4].feed_columns == ((3, -1), (-1, 3))
    assert grid(stairs, robots=(1,), seeds=2, config=SimConfig(seed=4))[1].seed == 5  # a count starts at config.seed


def test_a_run_key_covers_every_parameter_and_nothing_else():
    base = RunSpec("s", structures.stairs(), 2, 0)
    assert base.key == RunSpec("s", structures.stairs(), 2, 0).key
    others = [RunSpec("s", structures.stairs(3), 2, 0), RunSpec("s", structures.stairs(), 3, 0),
              RunSpec("s", structures.stairs(), 2, 1), RunSpec("t", structures.stairs(), 2, 0),
              RunSpec("s", structures.stairs(), 2, 0, "x", ((4, 0),)), RunSpec("s", structures.stairs(), 2, 0, claim="optimal"),
              RunSpec("s", structures.stairs(), 2, 0, config=SimConfig(step_s=41.0)),
              RunSpec("s", structures.stairs(), 2, 0, margin=2), RunSpec("s", structures.stairs(), 2, 0, repair=False)]
    assert len({base.key, *(o.key for o in others)}) == 1 + len(others)
    # the config's own seed is not a parameter: the run's seed replaces it
    assert RunSpec("s", structures.stairs(), 2, 0, config=SimConfig(seed=9)).key == base.key


@pytest.mark.parametrize("text, label, parts", [
    ("corner", "corner", ("corner",)), (" sides ", "sides", ("sides",)), ("3,-1", "3,-1", ((3, -1),)),
    ("3,-1; -1,3", "3,-1;-1,3", ((3, -1), (-1, 3))), ("sides;5,-1", "sides;5,-1", ("sides", (5, -1))),
    (None, "corner", ("corner",)), ([(3, -1), (-1, 3)], "3,-1;-1,3", ((3, -1), (-1, 3)))])
def test_feed_configurations(text, label, parts):
    fc = feed_config(text)
    assert (fc.label, fc.parts) == (label, parts)


@pytest.mark.parametrize("bad", ["", "middle", "3", "3,x", "1,2,3", "sides;", ";", [], [(1, 2, 3)]])
def test_bad_feed_configurations_are_refused(bad):
    with pytest.raises(InvalidInputError):
        feed_config(bad)


@pytest.mark.parametrize("kwargs, message", [
    ({"structures": ["no-such-shape"]}, "unknown structure"),
    ({"structures": []}, "at least one structure"),
    ({"feeds": ("sides", " sides")}, "feed configuration repeated"),
    ({"feeds": ()}, "at least one feed configuration"),
    ({"seeds": (1, 1)}, "seed repeated"), ({"seeds": 0}, "positive count"), ({"seeds": (-1,)}, "0 to 2**63"),
    ({"robots": (0,)}, "positive integers"), ({"claim": "greedy"}, "unknown claim rule"),
    ({"margin": -1}, "margin"), ({"workers": -1}, "workers"), ({"connect_timeout": 0}, "connect_timeout"),
])
def test_bad_sweeps_are_refused_before_any_run(kwargs, message, tmp_path):
    args = {"structures": {"stairs": structures.stairs()}, "robots": (1,), "workers": 0, **kwargs}
    with pytest.raises(InvalidInputError, match=message.replace("*", r"\*")):
        sweep(args.pop("structures"), out=tmp_path / "o", **args)
    assert not (tmp_path / "o").exists()
    assert issubclass(UnknownNameError, InvalidInputError)


def test_a_tiny_sweep_runs_every_point_on_the_cluster(tiny, client):
    result, out, calls = tiny
    assert (result.reused, result.ran) == (0, 8) and client.scheduler.address in result.engine
    rows = result.rows()
    assert [(r["structure"], r["feeds"], r["robots"], r["seed"]) for r in rows] == [
        (s, f, n, 0) for s in STRUCTURES for f in FEEDS for n in (1, 2)]
    for r in rows[:4]:  # stairs: built, every block, and the log replayed clean (the study replays it itself)
        assert r["success"] and r["replay"] == "clean" and r["stage"] == "" and r["failure"] == "", r
        assert r["blocks_placed"] == r["blocks_required"] == 20
        assert r["makespan_s"] >= r["lower_bound_s"] > 0 and r["ratio_to_lower_bound"] >= 1
        assert 0 < r["busy_min"] <= r["busy_mean"] <= r["busy_max"] <= 1
        assert r["steps"] > 0 and r["messages"] > 0 and r["wall_s"] > 0
    assert [r["feed_count"] for r in rows[:4]] == [1, 1, 4, 4]
    # progress: once with the reused count, then once per run, each run once
    assert calls[0] == (0, 8, None) and [c[0] for c in calls[1:]] == list(range(1, 9))
    assert sorted(c[2] for c in calls[1:]) == sorted(r["key"] for r in rows)


def test_a_run_refused_at_plan_time_is_a_failed_row_and_the_sweep_goes_on(tiny):
    result, _, _ = tiny
    refused = [r for r in result.rows() if r["structure"] == "upside-down-l"]
    assert len(refused) == 4 and not result.all_completed
    for r in refused:
        assert not r["success"] and r["stage"] == "plan" and r["replay"] == "not run"
        assert "not achievable" in r["failure"] and "[3, 0, 1]" in r["failure"]
        assert math.isnan(r["makespan_s"]) and r["steps"] == 0 and r["blocks_placed"] == 0
    study = result.studies()[2]
    assert (study.structure, study.feeds, study.fit) == ("upside-down-l", "corner", None)
    assert all(not run.per_robot and not run.success for run in study.runs)


def test_each_finished_run_is_stored_under_its_key(tiny):
    result, out, _ = tiny
    files = sorted((out / RUNS_FOLDER).iterdir())
    assert len(files) == 8 and not [p for p in files if p.suffix != ".json"]  # no temporary file left
    for spec, record in zip(grid(STRUCTURES, (1, 2), FEEDS), result.records):
        path = record_path(out, spec)
        assert path.is_file() and path.name.endswith(f"_{spec.key}.json") and path.name.startswith(spec.name)
        assert json.loads(path.read_text()) == json.loads(json.dumps(record))
    assert {p.name for p in out.iterdir()} == {RUNS_FOLDER, "sweep.csv", "sweep.parquet"}


def test_a_second_sweep_reuses_every_run_and_gives_the_same_table(tiny, client):
    result, out, _ = tiny
    calls = []
    again = sweep(STRUCTURES, robots=(1, 2), feeds=FEEDS, out=out, client=client,
                  progress=lambda *a: calls.append(a))
    assert (again.reused, again.ran, again.engine) == (8, 0, "nothing to run")
    assert calls == [(8, 8, None)]
    pd.testing.assert_frame_equal(again.table(), result.table())   # wall times too: they are the stored ones


def test_a_sweep_cut_short_runs_only_what_is_missing(tiny, tmp_path):
    result, out, _ = tiny
    part = tmp_path / "part"
    (part / RUNS_FOLDER).mkdir(parents=True)
    specs = grid(STRUCTURES, (1, 2), FEEDS)
    for spec in specs[:5]:  # as if stopped after five runs
        record_path(part, spec).write_bytes(record_path(out, spec).read_bytes())
    record_path(part, specs[5]).write_text('{"key": "')  # a record cut off mid-write (atomic writes never leave one)
    done = sweep(STRUCTURES, robots=(1, 2), feeds=FEEDS, out=part, workers=0)
    assert (done.reused, done.ran, done.engine) == (5, 3, "this process")
    pd.testing.assert_frame_equal(done.table().drop(columns=WALL), result.table().drop(columns=WALL))
    assert json.loads(record_path(part, specs[5]).read_text())["key"] == specs[5].key


def test_results_do_not_depend_on_the_workers_or_the_order(tiny):
    """In this process, runs in another order: the same records (but wall times) as on two workers."""
    result, _, _ = tiny
    here = sweep(dict(reversed(list(STRUCTURES.items()))), robots=(2, 1), feeds=tuple(reversed(FEEDS)), workers=0)
    by_key = {r["key"]: r for r in here.rows()}
    for row in result.rows():
        other = by_key[row["key"]]
        assert {k: v for k, v in other.items() if k not in WALL} == pytest.approx(
            {k: v for k, v in row.items() if k not in WALL}, nan_ok=True)


def test_the_table_has_its_columns_and_types(tiny):
    table = tiny[0].table()
    fixed = [c for c in table.columns if c in TABLE_COLUMNS]
    assert fixed == list(TABLE_COLUMNS) and len(table) == 8
    extra = [c for c in table.columns if c not in TABLE_COLUMNS]  # the summary's further lower-bound fields
    assert extra == sorted(extra) and all(c.startswith("lower_bound_") for c in extra), extra
    for c in extra:  # integers as integers and other numbers as floats (<NA> / NaN where the run was
        # refused), texts as texts ("" there)
        assert table[c].dtype in (np.float64, pd.Int64Dtype()) or all(isinstance(v, str) for v in table[c]), \
            (c, table[c].dtype)
    at = list(table.columns).index("ratio_to_lower_bound")
    assert list(table.columns)[at + 1:at + 1 + len(extra)] == extra
    for column, dtype in TABLE_COLUMNS.items():
        if dtype == "str":
            assert all(isinstance(v, str) for v in table[column]), column
        else:
            assert table[column].dtype == np.dtype(dtype), (column, table[column].dtype)
    assert table["success"].tolist() == [True] * 4 + [False] * 4


def test_lower_bound_fields_of_the_summary_become_columns(tiny, tmp_path):
    """Whatever lower-bound detail a summary carries (numbers, a text naming the binding term) is
    flattened into columns, and survives both files."""
    result = tiny[0]
    records = []
    for r in result.records:
        r = json.loads(json.dumps(r))
        if r["summary"] is not None:
            r["summary"]["lower_bound"] = {"feed_s": 12.5, "binding": "feed", "robots": r["params"]["robots"]}
            r["summary"]["lower_bound_extra_s"] = 3.0
        records.append(r)
    table = SweepResult(tuple(records), 0, 8).table()
    assert {"lower_bound_binding", "lower_bound_feed_s", "lower_bound_robots", "lower_bound_extra_s"} <= set(table)
    assert table["lower_bound_binding"].tolist() == ["feed"] * 4 + [""] * 4
    assert table["lower_bound_robots"].tolist()[:4] == [1.0, 2.0, 1.0, 2.0]
    assert np.isnan(table["lower_bound_feed_s"].iloc[-1])
    files = SweepResult(tuple(records), 0, 8).write(tmp_path)
    for path in files.values():
        pd.testing.assert_frame_equal(read_table(path), table)


INTEGER_BOUNDS = ("lower_bound_blocks", "lower_bound_feeds", "lower_bound_robots")
"""Counts the summary's lower bound carries: integers, not floats, in the table and both files."""


def test_integer_lower_bound_fields_stay_integers_in_the_table_and_both_files(tiny, tmp_path):
    """Before: 20.0, 1.0, 2.0 in sweep.csv. Every run has them: int64; some run refused at plan time
    has none: pandas' nullable Int64, <NA> there (not a float NaN)."""
    result = tiny[0]
    built = SweepResult(tuple(r for r in result.records if r["success"]), 0, 4)
    for sweep_result, dtype in ((built, np.dtype("int64")), (result, pd.Int64Dtype())):
        table = sweep_result.table()
        for c in INTEGER_BOUNDS:
            assert table[c].dtype == dtype, (c, table[c].dtype)
        assert table["lower_bound_blocks"].tolist()[:4] == [20] * 4
        assert table["lower_bound_robots"].tolist()[:4] == [1, 2, 1, 2]
        assert table["lower_bound_feeds"].tolist()[:4] == [1, 1, 4, 4]
        assert table["lower_bound_feed_s"].dtype == np.float64   # seconds stay floats
        folder = tmp_path / str(dtype)
        files = sweep_result.write(folder)
        for path in files.values():
            pd.testing.assert_frame_equal(read_table(path), table)
        csv = pd.read_csv(files["csv"], dtype=str, keep_default_na=False)
        assert csv["lower_bound_blocks"].tolist()[:4] == ["20"] * 4 and csv["lower_bound_robots"][1] == "2"
        assert "." in csv["lower_bound_feed_s"][0]   # a float is written as one: 1256.0
    assert read_table(tmp_path / "Int64" / "sweep.csv")["lower_bound_blocks"].isna().tolist() == [False] * 4 + [True] * 4


def test_the_ratio_to_the_lower_bound_is_nan_unless_the_run_succeeded(tiny):
    """A run that stopped short (or whose log did not replay) has a makespan that is only when it
    stopped: its ratio to the bound would mean nothing. The bound itself is kept."""
    done = json.loads(json.dumps(tiny[0].records[1]))
    assert done["success"] and done["summary"]["ratio_to_lower_bound"] >= 1
    for stage in ("simulate", "replay"):
        failed = {**done, "success": False, "stage": stage, "failure": "deadlock: robot 1 waits"}
        row = SweepResult((done, failed), 0, 2).table().iloc[1]
        assert math.isnan(row["ratio_to_lower_bound"]) and row["lower_bound_s"] == done["summary"]["lower_bound_s"]
        assert row["makespan_s"] == done["summary"]["makespan_s"]
    table = tiny[0].table()
    assert table.loc[table["success"], "ratio_to_lower_bound"].notna().all()
    assert table.loc[~table["success"], "ratio_to_lower_bound"].isna().all()


def test_csv_and_parquet_round_trip(tiny, tmp_path):
    result, out, _ = tiny
    table = result.table()
    for path in (out / "sweep.csv", out / "sweep.parquet", *result.write(tmp_path).values()):
        pd.testing.assert_frame_equal(read_table(path), table)
    header = (out / "sweep.csv").read_text().splitlines()[0].split(",")
    assert header[:len(TABLE_COLUMNS)] == list(TABLE_COLUMNS) or set(TABLE_COLUMNS) <= set(header)
    (tmp_path / "other.csv").write_text("a,b\n1,2\n")
    with pytest.raises(InvalidInputError, match="not a sweep table"):
        read_table(tmp_path / "other.csv")


def test_studies_and_speedups_come_from_the_completed_runs(tiny):
    result, _, _ = tiny
    studies = result.studies()
    assert [(s.structure, s.feeds) for s in studies] == [(s, f) for s in STRUCTURES for f in FEEDS]
    sides = studies[1]
    assert isinstance(sides, StudyResult) and sides.blocks == 20 and sides.all_completed
    assert sides.fit is not None and sides.fit.points == 2
    sp = speedups(result.table())
    row = sp[(sp.structure == "stairs") & (sp.feeds == "sides") & (sp.robots == 2)].iloc[0]
    assert row["speedup"] == pytest.approx(sides.makespan_s(1)[0] / sides.makespan_s(2)[0])
    assert row["ideal"] == 2.0 and row["completed"] == 1
    refused = sp[sp.structure == "upside-down-l"]
    assert (refused["completed"] == 0).all() and refused["speedup"].isna().all()


def test_lean_feeding_is_its_own_run_and_its_own_column():
    lean = sweep({"stairs": structures.stairs()}, robots=(2,), feeds=("sides",), feeding="lean", workers=0).table()
    brigade = sweep({"stairs": structures.stairs()}, robots=(2,), feeds=("sides",), workers=0).table()
    assert list(lean["feeding"]) == ["lean"] and list(brigade["feeding"]) == ["brigade"]
    assert lean["key"][0] != brigade["key"][0] and bool(lean["success"][0]) and lean["replay"][0] == "clean"
    with pytest.raises(InvalidInputError, match="feeding"):
        grid({"stairs": structures.stairs()}, feeding="fast")


def test_a_refused_plan_is_repaired_unless_asked_not_to_and_the_table_says_with_what():
    """arch: the paper robot cannot top its 1 x 1 pillars, so its plain plan is refused; the sweep
    plans it again with stairs (`planning.repair`), as `smac simulate` does."""
    repaired = sweep({"arch": structures.arch()}, robots=(2,), workers=0).table()
    plain = sweep({"arch": structures.arch()}, robots=(2,), repair=False, workers=0).table()
    assert bool(repaired["success"][0]) and repaired["replay"][0] == "clean" and repaired["repair"][0] == "stairs"
    assert not bool(plain["success"][0]) and plain["stage"][0] == "plan" and plain["repair"][0] == ""
    assert "[0, 0, 2]" in plain["failure"][0] and repaired["key"][0] != plain["key"][0]
    stairs = sweep({"stairs": structures.stairs()}, robots=(1,), workers=0).table()
    assert stairs["repair"][0] == "none"


def test_a_feed_off_the_floor_fails_that_run_only():
    result = sweep({"stairs": structures.stairs()}, robots=(1,), feeds=("corner", "30,30"), workers=0)
    ok, off = result.rows()
    assert ok["success"] and not off["success"] and off["stage"] == "plan"
    assert "feed 30,30 is off the floor" in off["failure"]


def test_a_run_that_raises_a_bug_is_a_failed_row_that_is_not_stored(monkeypatch, tmp_path):
    import smac_opt.planning.repair as planning      # the study plans through the repair ladder

    real = planning.plan_construction

    def broken(structure, **kwargs):
        if kwargs["site"].robots == 2:
            raise KeyError("oops")
        return real(structure, **kwargs)

    monkeypatch.setattr(planning, "plan_construction", broken)
    first = sweep({"tower": structures.tower(1, 2)}, robots=(1, 2), out=tmp_path, workers=0)
    one, two = first.rows()
    assert one["success"] and two["stage"] == "error" and "KeyError: 'oops'" in two["failure"]
    assert len(list((tmp_path / RUNS_FOLDER).iterdir())) == 1   # the bug's run is tried again next time
    monkeypatch.setattr(planning, "plan_construction", real)
    second = sweep({"tower": structures.tower(1, 2)}, robots=(1, 2), out=tmp_path, workers=0)
    assert (second.reused, second.ran) == (1, 1) and second.all_completed


def test_the_scalability_study_is_the_same_runs_as_a_sweep():
    from smac_opt.sim.study import scalability

    study = scalability(structures.stairs(), robots=(1, 2), name="stairs")
    (same,) = [s for s in sweep({"stairs": structures.stairs()}, robots=(1, 2), workers=0).studies()]
    strip = [(r.robots, r.seed, r.success, r.makespan_s, r.steps, r.per_robot) for r in study.runs]
    assert strip == [(r.robots, r.seed, r.success, r.makespan_s, r.steps, r.per_robot) for r in same.runs]


def test_a_record_is_json_and_replays_the_executor_verdict():
    record = execute(RunSpec("stairs", structures.stairs(), 1, 0))
    assert json.loads(json.dumps(record)) == record
    assert record["success"] and record["replay"] == "clean" and record["stage"] is None
    assert set(record["summary"]) >= {"makespan_s", "lower_bound_s", "ratio_to_lower_bound", "messages"}
    run = StudyRun.from_record(record)
    assert run.makespan_s == record["summary"]["makespan_s"] and len(run.per_robot) == 1


def test_an_unreachable_scheduler_is_bad_input_and_does_not_hang():
    with socket.socket() as s:  # a port nobody listens on
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    with pytest.raises(InvalidInputError, match="did not answer"):
        sweep({"tower": structures.tower(1, 2)}, robots=(1,), client=f"tcp://127.0.0.1:{port}", connect_timeout=1)
    with pytest.raises(InvalidInputError, match="missing port"):
        sweep({"tower": structures.tower(1, 2)}, robots=(1,), client="not an address", connect_timeout=1)


def test_speedup_figure_draws_each_feed_configuration_against_ideal(tiny):
    from smac_opt.viz import plot_speedup

    studies = [s for s in tiny[0].studies() if s.structure == "stairs"]
    fig = plot_speedup(studies)
    assert [ax.get_title() for ax in fig.axes] == ["feeds corner", "feeds sides"]
    for ax, st in zip(fig.axes, studies):
        measured, ideal = ax.lines[0], ax.lines[1]
        assert list(measured.get_xdata()) == [1, 2]
        assert list(measured.get_ydata()) == pytest.approx([1.0, st.makespan_s(1)[0] / st.makespan_s(2)[0]])
        assert list(ideal.get_ydata()) == [1.0, 2.0] and ideal.get_linestyle() == "--"


def _legend_entry(ax, label: str):
    legend = ax.get_legend()
    texts = [t.get_text() for t in legend.get_texts()]
    return legend.legend_handles[texts.index(label)]


def test_speedup_ideal_line_is_drawn_as_its_legend_shows_it(tiny):
    """Before: one ideal line per structure in the structure's colour, a grey legend entry for none of them."""
    from matplotlib.colors import to_rgba

    from smac_opt.viz import plot_speedup

    fig = plot_speedup([s for s in tiny[0].studies() if s.structure == "stairs"] + [_twin(tiny, "corner")])
    for ax in fig.axes:
        ideal = [line for line in ax.lines if line.get_label().startswith("ideal")]
        dashed = [line for line in ax.lines if line.get_linestyle() == "--"]
        assert len(ideal) == 1 and dashed == ideal   # one ideal per baseline, and nothing else dashed
        entry = _legend_entry(ax, "ideal: n / baseline robots")
        assert to_rgba(entry.get_color()) == to_rgba(ideal[0].get_color()) == to_rgba("0.45")
        assert entry.get_linestyle() == ideal[0].get_linestyle() == "--"


def _twin(tiny, feeds: str) -> StudyResult:
    """The stairs study with ``feeds`` under another name: a second structure with the same numbers,
    so its line and its value labels fall exactly on the first's."""
    import dataclasses

    (st,) = [s for s in tiny[0].studies() if (s.structure, s.feeds) == ("stairs", feeds)]
    return dataclasses.replace(st, structure="stairs-twin")


def test_speedup_value_labels_do_not_hide_each_other(tiny):
    """Two structures with the same speed-ups: before, their labels were drawn one on the other (and
    both baselines said 1.00 at the same place)."""
    from smac_opt.viz import plot_speedup

    fig = plot_speedup([_twin(tiny, "corner"), *[s for s in tiny[0].studies() if s.structure == "stairs"][:1]])
    ax = fig.axes[0]
    fig.canvas.draw()
    boxes = [t.get_window_extent() for t in ax.texts]
    assert len(boxes) == 2   # one per structure at 2 robots; none at the baseline, 1 by definition
    assert not boxes[0].overlaps(boxes[1])
    assert sorted(t.get_text() for t in ax.texts) == [f"{ax.lines[0].get_ydata()[1]:.2f}"] * 2


def test_speedup_marks_counts_that_did_not_complete_like_the_scalability_figure(tiny):
    """Before: a structure with a failed count lost its point (or its whole line) silently."""
    import dataclasses

    from smac_opt.viz import plot_scalability, plot_speedup
    from smac_opt.viz.study import FAILED_STYLE

    (st,) = [s for s in tiny[0].studies() if (s.structure, s.feeds) == ("stairs", "corner")]
    one, two = st.runs
    broken = dataclasses.replace(st, runs=(one, dataclasses.replace(two, success=False, failure="deadlock")))
    refused = [s for s in tiny[0].studies() if (s.structure, s.feeds) == ("upside-down-l", "corner")]
    for fig in (plot_speedup([broken, *refused]), plot_scalability([broken, *refused])):
        ax = fig.axes[0]
        crosses = [line for line in ax.lines if line.get_marker() == "x"]
        assert crosses and all(line.get_color() == FAILED_STYLE["color"] for line in crosses)
        points = sorted((float(x), float(y)) for line in crosses for x, y in zip(line.get_xdata(), line.get_ydata()))
        assert [x for x, _ in points] == [1.0, 2.0, 2.0]   # stairs' 2 robots, and both refused counts
        texts = [t.get_text() for t in ax.get_legend().get_texts()]
        assert "did not complete" in texts and "upside-down-l (9 blocks): no run completed" in texts, texts


# ---- the command line -----------------------------------------------------------------------------


def one_error_line(result) -> str:
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("smac: error: "), result.stderr
    return lines[0]


def test_cli_sweeps_on_a_given_scheduler_and_a_rerun_reuses_every_run(client, tmp_path):
    args = ["study", "scalability", "stairs", "upside-down-l", "--robots", "1-2", "--feeds", "corner",
            "--feeds", "sides", "--out", str(tmp_path), "--scheduler", client.scheduler.address, "--json"]
    first = runner.invoke(app, args)
    assert first.exit_code == 1, first.output   # the upside-down L is refused: its rows say why
    data = json.loads(first.stdout)
    assert (data["reused"], data["ran"], data["all_completed"]) == (0, 8, False)
    assert [(r["structure"], r["feeds"], r["robots"]) for r in data["runs"]] == [
        (s, f, n) for s in STRUCTURES for f in FEEDS for n in (1, 2)]
    assert data["runs"][4]["makespan_s"] is None and data["runs"][4]["stage"] == "plan"  # NaN is null in JSON
    assert {p.name for p in tmp_path.iterdir()} == {RUNS_FOLDER, "sweep.csv", "sweep.parquet", "scalability.png",
                                                    "behaviours.png", "speedup.png"}
    assert [s["feeds"] for s in data["studies"]] == ["corner", "sides", "corner", "sides"]
    again = runner.invoke(app, args[:-1])  # as a person reads it
    assert again.exit_code == 1
    assert f"reused 8 of 8 runs stored in {tmp_path / RUNS_FOLDER}; ran 0" in " ".join(again.stdout.split())
    assert "upside-down-l (4 runs" in again.stdout and "failed at plan" in again.stdout
    table = read_table(tmp_path / "sweep.parquet")
    assert table["key"].tolist() == [r["key"] for r in data["runs"]]


def test_cli_default_is_a_local_cluster_and_feed_joins_one_configuration(tmp_path):
    result = runner.invoke(app, ["study", "scalability", "stairs", "--robots", "1", "--feed", "4,-1", "--feed", "-1,2",
                                 "--out", str(tmp_path), "--json"])
    assert result.exit_code == 0, result.output
    data = json.loads(result.stdout)
    assert data["engine"] == "a local cluster of 1 worker" and data["all_completed"]
    (row,) = data["runs"]
    assert (row["feeds"], row["feed_count"], row["replay"]) == ("4,-1;-1,2", 2, "clean")


@pytest.mark.parametrize("args, message", [
    (["no-such-shape"], "unknown structure"),
    (["plane", "--feeds", "middle"], "--feeds 'middle': each part must be X,Y"),
    (["plane", "--feeds", "3,x"], "--feeds '3,x': X and Y must be integers"),
    (["plane", "--feeds", "sides", "--feeds", "sides"], "given twice"),
    (["plane", "--feed", "1,2,3"], "--feed '1,2,3' must be X,Y"),
    (["plane", "--workers", "1", "--scheduler", "tcp://127.0.0.1:8786"], "--workers sizes the local cluster"),
    (["plane", "--workers", "999"], "--workers 999 is out of range"),
    (["plane", "--connect-timeout", "0"], "--connect-timeout 0"),
    (["plane", "--scheduler", "nowhere"], "missing port number"),
    (["plane", "plane"], "two structures are named 'plane'"),
])
def test_cli_bad_input_is_one_line_exit_2(tmp_path, args, message):
    result = runner.invoke(app, ["study", "scalability", *args, "--out", str(tmp_path / "o")])
    assert result.exit_code == 2, result.output
    assert message in one_error_line(result)
    assert not (tmp_path / "o").exists()


def test_cli_a_feed_inside_the_footprint_of_every_run_is_one_line_exit_2_and_writes_nothing(tmp_path):
    """Before: every run ran to its failure, was stored, and the figures were drawn empty (robots
    axis -0.045..0.045), exit 1."""
    result = runner.invoke(app, ["study", "scalability", "stairs", "--robots", "1,2", "--feeds", "1,1",
                                 "--out", str(tmp_path / "o"), "--workers", "0"])
    assert result.exit_code == 2, result.output
    line = one_error_line(result)
    assert "stairs, feeds 1,1, 1 robot: feed 1,1 is inside the structure's footprint" in line
    assert "put it on the floor beside the structure" in line and "none was run" in line
    assert not (tmp_path / "o").exists()


def test_cli_a_bad_feed_beside_a_good_one_is_a_failed_row_and_the_sweep_goes_on(tmp_path):
    result = runner.invoke(app, ["study", "scalability", "stairs", "--robots", "1", "--feeds", "corner",
                                 "--feeds", "1,1", "--out", str(tmp_path), "--workers", "0", "--json"])
    assert result.exit_code == 1, result.output
    ok, bad = json.loads(result.stdout)["runs"]
    assert ok["success"] and not bad["success"] and bad["stage"] == "plan" and "inside" in bad["failure"]
    assert len(list((tmp_path / RUNS_FOLDER).iterdir())) == 2
    assert {"scalability.png", "behaviours.png", "speedup.png"} <= {p.name for p in tmp_path.iterdir()}


def test_cli_a_sweep_no_run_of_which_got_past_planning_draws_no_figure(tmp_path):
    """Refused structures (not bad input: exit 1): the table and the reason, no empty figures."""
    result = runner.invoke(app, ["study", "scalability", "upside-down-l", "--robots", "1,2", "--out", str(tmp_path),
                                 "--workers", "0"])
    assert result.exit_code == 1, result.output
    assert {p.name for p in tmp_path.iterdir()} == {RUNS_FOLDER, "sweep.csv", "sweep.parquet"}
    text = " ".join(result.stdout.split())
    assert "no figure: no run got past planning" in text and "failed at plan" in text


def test_cli_unreachable_scheduler_is_one_line_exit_2_and_does_not_hang(tmp_path):
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    done = subprocess.run([sys.executable, "-m", "smac_opt", "study", "scalability", "plane", "--out",
                           str(tmp_path / "o"), "--scheduler", f"tcp://127.0.0.1:{port}", "--connect-timeout", "1"],
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 2, done.stderr
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("smac: error: dask scheduler") and "did not answer" in lines[0]
    assert not (tmp_path / "o").exists()
