"""The scalability study (paper §V): runs, the quadratic fit, the CSV, figures and `smac study`."""

from __future__ import annotations

import dataclasses
import json
import re
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from smac_opt import structures
from smac_opt.cli import app
from smac_opt.cli.study import parse_robot_counts
from smac_opt.errors import InvalidInputError
from smac_opt.sim import BEHAVIOURS, replay
from smac_opt.sim.study import (SMAC_PYRAMID_PLACED, SMAC_PYRAMID_STEPS, RobotTimes, StudyResult, StudyRun,
                                fit_description, fit_makespan, scalability)

from sim.eventlog import PAPER_HOP_S, action_seconds, idle_gaps

runner = CliRunner()
ENGAGE_S, DISENGAGE_S = 20.0, 10.0
"""The gripper's average engage and disengage (paper §V-B)."""
DESIGN = Path(__file__).resolve().parents[2].parent / "shared" / "DESIGN.md"
"""Where the SMAC authors' reference numbers are transcribed (§8, "Reference data"), when ../shared exists."""


def logged(monkeypatch, logs: dict):
    """Keep the event log of every run a study makes, by (robots, seed): the study keeps only numbers."""
    import smac_opt.sim.study as study_module

    real = study_module.simulate

    def keep(plan, *args, config, **kwargs):
        result = real(plan, *args, config=config, **kwargs)
        logs[(len(plan.site.robot_starts), config.seed)] = result.events
        return result

    monkeypatch.setattr(study_module, "simulate", keep)


@pytest.fixture(scope="module")
def small_logs():
    """A 4x4 plane with 1 and 2 robots, two seeds each, and the event log of each run."""
    logs: dict = {}
    with pytest.MonkeyPatch.context() as mp:
        logged(mp, logs)
        study = scalability(structures.plane(4, 4), robots=(1, 2), seeds=2, name="plane4")
    return study, logs


@pytest.fixture(scope="module")
def small(small_logs):
    return small_logs[0]


def _synthetic(failure: str | None = "deadlock: robot 1 waits for face 1,2,0,+z; robot 2, too") -> StudyResult:
    def run(n, makespan, ok=True):
        robots = tuple(RobotTimes(i, (1.5, 2.25, 0.0, makespan - 3.75, 0.0), 3 + i, i) for i in range(n))
        return StudyRun(n, 0, ok, None if ok else failure, 9 if ok else 4, 9, makespan, 3 * n, 0.125, robots)

    return StudyResult("synthetic", 9, "auction", "paper",
                       (run(1, 900.0), run(2, 500.0), run(3, 400.0), run(4, 123.0, ok=False)))


def test_fit_is_exact_on_a_quadratic():
    n = np.array([1, 2, 3, 4, 6, 8])
    fit = fit_makespan(n, 3.0 * n**2 - 40.0 * n + 500.0)
    assert fit.degree == 2 and fit.points == 6
    assert fit.coefficients == pytest.approx((3.0, -40.0, 500.0), abs=1e-9)
    assert fit.r2 == pytest.approx(1.0)
    assert fit(5) == pytest.approx(75 - 200 + 500)
    assert fit.formula() == "+3 n² -40 n +500"


def test_fit_degree_drops_with_few_counts_and_rejects_nothing():
    line = fit_makespan([1, 1, 2], [10.0, 12.0, 7.0])
    assert line.degree == 1 and line.coefficients == pytest.approx((-4.0, 15.0))
    assert fit_makespan([3], [42.0]).coefficients == pytest.approx((42.0,))
    with pytest.raises(InvalidInputError):
        fit_makespan([], [])


def test_smac_authors_reference_numbers_are_the_ones_transcribed_in_the_design_notes():
    """The constants against their source: ../shared/DESIGN.md §8 transcribes the SMAC authors' CSVs
    (pyramid 316 blocks, simulator time steps by robot count; the CSVs themselves are not shipped)."""
    if not DESIGN.is_file():
        pytest.skip("../shared/DESIGN.md not present")
    text = " ".join(DESIGN.read_text().split())
    steps = re.search(r"pyramid 316 blocks, 1/2/3/4 robots: ([\d,]+) / ([\d,]+) / ([\d,]+) / ([\d,]+) steps", text)
    short = re.search(r"the 3- and 4-robot runs placed only (\d+) and (\d+) blocks", text)
    assert steps and short, "DESIGN.md §8 no longer states the SMAC authors' pyramid runs"
    assert SMAC_PYRAMID_STEPS == {n: int(v.replace(",", "")) for n, v in zip((1, 2, 3, 4), steps.groups())}
    assert SMAC_PYRAMID_PLACED == {1: 316, 2: 316, 3: int(short.group(1)), 4: int(short.group(2))}


def test_study_runs_every_count_and_seed_and_completes(small_logs):
    small, logs = small_logs
    # each run's log replayed here, apart from the study's own use of `replay` (the module fixture is
    # made before tests/conftest.py's per-test replay hook is in place)
    for (robots, seed), events in logs.items():
        report = replay(events)
        assert report.ok and report.placed == 16, ((robots, seed), report.first())
    assert sorted(logs) == [(r.robots, r.seed) for r in small.runs]
    assert [(r.robots, r.seed) for r in small.runs] == [(1, 0), (1, 1), (2, 0), (2, 1)]
    assert small.structure == "plane4" and small.blocks == 16 and small.timing == "paper"
    assert small.all_completed and small.robot_counts == (1, 2)
    for run in small.runs:
        assert run.blocks_placed == run.blocks_required == 16
        assert len(run.per_robot) == run.robots == len({r.id for r in run.per_robot})
        assert run.steps == sum(r.steps for r in run.per_robot) > 0
        assert all(r.total_s <= run.makespan_s + 1e-6 for r in run.per_robot)


@pytest.mark.parametrize("robots, seed", [(1, 0), (2, 1)])
def test_booked_behaviour_times_are_recomputed_from_the_log(small_logs, robots, seed):
    """The study keeps the executor's booking per robot and behaviour; the run's event log gives the
    same numbers without it: busy time (Move, Build, Ferry) is the sum of the robot's logged
    actions, and the rest up to its 'done' is Update and Wait. Each action lasts what paper §V-B
    says: a step 40 s (30 s when the moving foot starts free), a pick or a place 20 + 10 s."""
    small, logs = small_logs
    run = next(r for r in small.runs if (r.robots, r.seed) == (robots, seed))
    events = logs[(robots, seed)]
    for e in events:
        if e["event"] == "step":
            assert e["t"] - e["start"] == (30.0 if e["from"] is None else 40.0), e
        elif e["event"] in ("picked", "placed", "handed-off"):
            assert e["t"] - e["start"] == ENGAGE_S + DISENGAGE_S, e
        elif e["event"] == "lifted":
            assert e["t"] - e["start"] == DISENGAGE_S, e
    for rt in run.per_robot:
        tol = 1e-6 * len(events)                           # the log rounds every time to 1 us
        busy = rt["Move"] + rt["Build"] + rt["Ferry"]
        assert busy == pytest.approx(action_seconds(events, rt.id), abs=tol)
        assert rt.steps == sum(1 for e in events if e["event"] == "step" and e["robot"] == rt.id)
        done = [e["t"] for e in events if e["event"] == "done" and e["robot"] == rt.id]
        assert len(done) == 1 and rt.total_s == pytest.approx(done[0], abs=tol)
    assert run.makespan_s == max(e["t"] for e in events)
    if robots == 1:  # a lone robot never waits: its idle time is its Updates, by the hop model (§V-B)
        (rt,) = run.per_robot
        gaps = idle_gaps(events)
        assert rt["Wait"] == 0.0 and all(g == pytest.approx(2 * h * PAPER_HOP_S, abs=1e-6) for g, h in gaps)
        assert rt["Update"] == pytest.approx(sum(g for g, _ in gaps), abs=1e-6 * len(gaps))


def test_study_is_deterministic(small):
    calls = []
    again = scalability(structures.plane(4, 4), robots=(2,), seeds=2, name="plane4",
                        progress=lambda done, total, run: calls.append((done, total, run.robots, run.seed)))
    assert calls == [(1, 2, 2, 0), (2, 2, 2, 1)]
    strip = [(r.makespan_s, r.steps, r.per_robot) for r in again.runs]
    assert strip == [(r.makespan_s, r.steps, r.per_robot) for r in small.runs if r.robots == 2]


def test_a_run_whose_log_does_not_replay_is_not_counted_a_success(monkeypatch):
    """The study's success rule: the executor's verdict *and* a clean replay of the run's log. A log
    with one pick taken out (the executor itself still says success) makes the run a failure, named
    by the replay, and it is left out of the fit and the completed counts."""
    import smac_opt.sim.study as study_module

    real, forged = study_module.simulate, {}

    def hide_a_pick(plan, *args, **kwargs):
        result = real(plan, *args, **kwargs)
        events = tuple(e for e in result.events if not (e["event"] == "picked" and e["block"] == 1))
        forged["events"], forged["success"] = events, result.success
        return dataclasses.replace(result, events=events)

    monkeypatch.setattr(study_module, "simulate", hide_a_pick)
    study = scalability(structures.plane(2, 1), robots=(1,), name="forged")
    (run,) = study.runs
    assert forged["success"] and len(forged["events"]) > 0
    assert not run.success and not study.all_completed and study.fit is None
    assert run.failure == replay(forged["events"]).first() and "places block 1" in run.failure
    assert study.summary()[0]["completed"] == 0 and study.summary()[0]["makespan_s"] is None


def test_fit_and_summary_use_completed_runs_only():
    study = _synthetic()
    assert not study.all_completed
    fit = study.fit
    assert fit.points == 3 and fit.coefficients == pytest.approx((150.0, -850.0, 1600.0))
    rows = {r["robots"]: r for r in study.summary()}
    assert rows[2]["makespan_s"] == 500.0 and rows[2]["fit_s"] == pytest.approx(500.0)
    assert rows[4]["completed"] == 0 and rows[4]["makespan_s"] is None and rows[4]["runs"] == 1
    assert rows[1]["smac_authors_steps"] is None  # not the 316-block pyramid


def test_csv_round_trip(small, tmp_path):
    for study in (small, _synthetic()):
        path = study.to_csv(tmp_path / f"{study.structure}.csv")
        back = StudyResult.from_csv(path)
        assert back == study
        assert len(path.read_text().splitlines()) == 1 + sum(r.robots for r in study.runs)
    assert StudyResult.from_csv(tmp_path / "synthetic.csv").runs[-1].failure.endswith("robot 2, too")


def test_csv_rejects_other_files(tmp_path):
    (tmp_path / "x.csv").write_text("a,b\n1,2\n")
    with pytest.raises(InvalidInputError, match="not a scalability CSV"):
        StudyResult.from_csv(tmp_path / "x.csv")


@pytest.mark.parametrize("bad", [(), (0,), (2, 2), (1.5,)])
def test_bad_robot_counts(bad):
    with pytest.raises(InvalidInputError):
        scalability(structures.plane(2, 2), robots=bad)


def test_more_robots_build_the_paper_plane_faster(monkeypatch):
    """Paper §V, "Scalability study", on its 10x10 plane: the time decreases with more robots,
    "especially when comparing a single robot and four robots", along a sublinear trend. The paper
    gives the plane only as a figure, and the SMAC authors' numbers are for the pyramid, so there is
    no speed-up to compare with; what is checked is the paper's claim (faster, sublinear) and that
    the four-robot makespan respects bounds no schedule can beat: every block picked and placed once
    (2 x (20 + 10) s, paper §V-B) shared among four robots, and the busiest robot's logged actions.
    (An earlier "four < 0.6 x one" had no source: it was the output of this simulator.)"""
    logs: dict = {}
    logged(monkeypatch, logs)
    study = scalability(structures.plane(10, 10), robots=(1, 4), name="plane")
    assert study.all_completed
    one, four = (study.makespan_s(n)[0] for n in (1, 4))
    assert 1.0 < one / four < 4.0, one / four
    handling = 100 * 2 * (ENGAGE_S + DISENGAGE_S)
    assert four >= handling / 4
    assert four >= max(action_seconds(logs[(4, 0)], k) for k in range(4))
    assert one >= handling + sum(g for g, _ in idle_gaps(logs[(1, 0)]))   # a lone robot also updates


def test_figures(small, tmp_path):
    from smac_opt.sim.study import SMAC_PYRAMID_STEPS
    from smac_opt.viz import plot_behaviours, plot_scalability, save_figure

    fig = plot_scalability([small, _synthetic()], reference=SMAC_PYRAMID_STEPS)
    ax, twin = fig.axes
    # each legend's fit against numpy.polyfit on that study's completed runs (the synthetic 4-robot run
    # failed and is left out), in hours; the legend prints 3 significant digits: 0.5 % rounding
    fits = [t.get_text() for t in ax.get_legend().get_texts() if "fit: " in t.get_text()]
    expected = [np.polyfit([1, 1, 2, 2], small.makespan_s(1).tolist() + small.makespan_s(2).tolist(), 1) / 3600,
                np.polyfit([1, 2, 3], [900.0, 500.0, 400.0], 2) / 3600]
    assert len(fits) == len(expected)
    for text, coefficients in zip(fits, expected):
        shown = [float(v) for v in re.findall(r"[+-][\d.]+(?:e[+-]?\d+)?", text.split("fit: ")[1].removesuffix(" h"))]
        assert shown == pytest.approx(coefficients.tolist(), rel=5e-3), (text, coefficients)
    assert twin.get_ylabel().startswith("SMAC authors")
    assert save_figure(fig, tmp_path / "s.png").stat().st_size > 0
    fig = plot_behaviours(small, seeds=[0])
    bars = [p for p in fig.axes[0].patches]
    assert len(bars) == len(BEHAVIOURS) * (1 + 2)  # 3 robots over the seed-0 runs, one segment per behaviour
    save_figure(fig, tmp_path / "b.png")


def test_a_fit_says_what_it_is():
    assert [fit_makespan(range(1, k + 1), [9.0, 5.0, 4.0][:k]).kind for k in (1, 2, 3)] == [
        "constant", "linear", "quadratic"]
    quad, line = fit_makespan([1, 2, 3], [9.0, 5.0, 4.0]), fit_makespan([1, 2], [9.0, 5.0])
    assert fit_description([quad, quad]) == "quadratic least-squares fit (paper §V)"
    assert fit_description([line, None]) == "linear least-squares fit (2 robot counts; the paper's quadratic needs 3)"
    assert fit_description([line, quad]).startswith("quadratic / linear least-squares fit (linear: 2 robot counts")
    assert fit_description([None]) == "no fit (no run completed)"


def _two_feeds(small) -> list[StudyResult]:
    """The 4x4 plane study twice, as if fed two ways with the same makespans: lines on top of each other."""
    return [small, dataclasses.replace(small, feeds="sides")]


def test_scalability_with_two_robot_counts_says_its_fit_is_linear(small):
    """Before: "quadratic least-squares fit" over a straight line through 2 counts."""
    from smac_opt.viz import plot_scalability

    fig = plot_scalability(small)
    title = fig.axes[0].get_title()
    assert "quadratic least-squares" not in title and title.endswith(
        "linear least-squares fit (2 robot counts; the paper's quadratic needs 3)")
    texts = [t.get_text() for t in fig.axes[0].get_legend().get_texts()]
    assert texts[0] == "plane4 (16 blocks)" and texts[1].startswith("linear fit: ") and texts[1].endswith(" h")
    three = plot_scalability(_synthetic())   # 3 completed counts: the paper's quadratic, as the title says
    assert three.axes[0].get_title() == "makespan against robots, quadratic least-squares fit (paper §V)"
    assert [t.get_text() for t in three.axes[0].get_legend().get_texts()][1].startswith("fit: +")


def test_scalability_tells_feed_configurations_apart_and_its_legend_shows_what_is_drawn(small):
    """Before: both configurations drawn as the same circles and line, and a legend of circles
    beside square means."""
    from smac_opt.viz import plot_scalability

    fig = plot_scalability(_two_feeds(small))
    ax = fig.axes[0]
    runs = [line for line in ax.lines if line.get_alpha() == 0.5]
    means = [line for line in ax.lines if line.get_markerfacecolor() == "none"]
    fits = [line for line in ax.lines if len(line.get_xdata()) == 200]
    assert len(runs) == len(means) == len(fits) == 2
    assert runs[0].get_marker() != runs[1].get_marker()
    assert [m.get_marker() for m in means] == [r.get_marker() for r in runs]   # a mean rings its runs' marker
    assert fits[0].get_linestyle() != fits[1].get_linestyle()
    legend = ax.get_legend()
    texts, handles = [t.get_text() for t in legend.get_texts()], legend.legend_handles
    assert texts[0::2] == ["plane4 (16 blocks), feeds corner", "plane4 (16 blocks), feeds sides"]
    for k, (run, fit) in enumerate(zip(runs, fits)):   # each entry is drawn as what it names
        assert (handles[2 * k].get_marker(), handles[2 * k].get_color(), handles[2 * k].get_alpha()) == (
            run.get_marker(), run.get_color(), run.get_alpha())
        assert texts[2 * k + 1].startswith("linear fit: ")
        assert (handles[2 * k + 1].get_linestyle(), handles[2 * k + 1].get_color()) == (
            fit.get_linestyle(), fit.get_color())


def test_scalability_legend_covers_no_data_point(small):
    """Before: the legend box sat on the axes over a mean. Now it is outside, below them."""
    from smac_opt.viz import plot_scalability

    fig = plot_scalability([*_two_feeds(small), _synthetic()], reference=SMAC_PYRAMID_STEPS)
    fig.canvas.draw()
    box = fig.axes[0].get_legend().get_window_extent()
    assert not box.overlaps(fig.axes[0].xaxis.label.get_window_extent())
    for axes in fig.axes:
        assert not box.overlaps(axes.get_window_extent())
        for line in axes.lines:
            xy = axes.transData.transform(np.column_stack([line.get_xdata(), line.get_ydata()]).astype(float))
            assert not any(box.contains(x, y) for x, y in xy), line


def test_scalability_axes_span_the_robot_counts_even_with_no_completed_run():
    """Before: an all-failed study drew an empty axis from -0.045 to 0.045 robots."""
    from smac_opt.viz import plot_scalability

    study = _synthetic()
    failed = dataclasses.replace(study, runs=tuple(dataclasses.replace(r, success=False) for r in study.runs))
    ax = plot_scalability(failed).axes[0]
    lo, hi = ax.get_xlim()
    assert lo < 1 and hi > 4 and hi - lo < 5
    assert sum(line.get_marker() == "x" for line in ax.lines) == 4


def test_help_paragraphs_wrap_at_the_terminal_width():
    """Before: the later paragraphs kept the docstring's own line breaks inside rich's wrapping
    ("... and a rerun with the same" / "parameters reuses it")."""
    for width in (60, 80, 140):
        result = runner.invoke(app, ["study", "scalability", "--help"], env={"COLUMNS": str(width)})
        assert result.exit_code == 0
        lines = [line.rstrip() for line in result.output.split("╭")[0].splitlines()]
        for this, after in zip(lines, lines[1:]):
            if this.strip() and after.strip():   # inside a paragraph a line ends where the next word would not fit
                assert len(this) + 1 + len(after.split()[0]) > width - 1, (width, this, after)
        assert "a rerun with the same parameters reuses it." in " ".join(" ".join(lines).split())


@pytest.mark.parametrize("text, counts", [("1-4", (1, 2, 3, 4)), ("1,2,4", (1, 2, 4)), (" 1-3, 8,16", (1, 2, 3, 8, 16)),
                                          ("7", (7,))])
def test_parse_robot_counts(text, counts):
    assert parse_robot_counts(text) == counts


def test_cli_json_and_files(tmp_path):
    """A file structure, two robot counts, in this process (--workers 0): the sweep's JSON, one row per
    run, the study with its fit, and the files (tests/sim/test_sweep.py runs the same on dask)."""
    np.save(tmp_path / "slab.npy", np.ones((4, 4, 1)))
    out = tmp_path / "out"
    result = runner.invoke(app, ["study", "scalability", str(tmp_path / "slab.npy"), "--robots", "1,2",
                                 "--out", str(out), "--json", "--workers", "0"])
    assert result.exit_code == 0, result.output
    data = json.loads(result.stdout)
    (study,) = data["studies"]
    assert study["structure"] == "slab" and study["blocks"] == 16 and study["feeds"] == "corner"
    assert data["all_completed"] and data["engine"] == "this process" and (data["reused"], data["ran"]) == (0, 2)
    assert [(r["robots"], r["seed"]) for r in data["runs"]] == [(1, 0), (2, 0)]
    assert [(r["robots"], r["seed"]) for r in study["runs"]] == [(1, 0), (2, 0)]
    assert study["fit"]["degree"] == 1 and len(study["summary"]) == 2
    assert {p.name for p in out.iterdir()} == {"runs", "sweep.csv", "sweep.parquet", "scalability.png",
                                              "behaviours.png", "speedup.png"}
    from smac_opt.sim.sweep import read_table

    back = read_table(out / "sweep.csv")
    assert back["makespan_s"].tolist() == [r["makespan_s"] for r in data["runs"]]
    assert back["makespan_s"].tolist() == [r["makespan_s"] for r in study["runs"]]


def test_cli_table_and_exit_1_when_a_run_fails(tmp_path):
    """A structure the planner refuses beside one it builds: exit 1, its rows and reason printed, and
    every output still written."""
    result = runner.invoke(app, ["study", "scalability", "stairs", "upside-down-l", "--robots", "1",
                                 "--out", str(tmp_path), "--workers", "0"])
    assert result.exit_code == 1, result.output
    text = " ".join(result.stdout.split())
    assert "stairs corner 1 1/1" in text and "upside-down-l corner 1 0/1" in text
    # the title says what was swept and what was fitted (before: "claims by auction, ...; makespan fit ...")
    assert text.startswith("Scalability of stairs (20 blocks), upside-down-l (9 blocks); feeds corner; claims by "
                           "auction, brigade feeding, paper timing. Makespan: constant least-squares fit (1 robot "
                           "count; the paper's quadratic needs 3): stairs corner: +"), text[:300]
    assert "upside-down-l (1 run: 1 robots, feeds corner, seed 0): failed at plan: upside-down-l is not achievable" \
        in text
    assert (tmp_path / "sweep.csv").is_file() and (tmp_path / "behaviours.png").is_file()
    assert (tmp_path / "speedup.png").is_file() and (tmp_path / "sweep.parquet").is_file()


def test_cli_out_must_be_a_folder(tmp_path):
    (tmp_path / "f").write_text("")
    result = runner.invoke(app, ["study", "scalability", "plane", "--out", str(tmp_path / "f")])
    assert result.exit_code == 2 and result.stderr.strip().endswith("is a file; give a folder")


@pytest.mark.parametrize("args, message", [
    (["--robots", "4-1"], "range 4-1 is empty"),
    (["--robots", "0"], "must be 1 to"),
    (["--robots", "one"], "expected a range"),
    (["--robots", "1,1"], "repeated"),
    (["--seeds", "0"], "--seeds"),
    (["--claim", "greedy"], "--claim"),
    (["--timing", "fast"], "unknown timing"),
])
def test_cli_bad_input_is_one_line_exit_2(tmp_path, args, message):
    result = runner.invoke(app, ["study", "scalability", "plane", "--out", str(tmp_path / "o"), *args])
    assert result.exit_code == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("smac: error:") and message in lines[0]
    assert not (tmp_path / "o").exists()


def test_csv_keeps_a_run_refused_at_plan_time(tmp_path):
    """A refused run has no robots; the per-robot CSV keeps it as one row with the robot columns empty."""
    study = scalability(structures.upside_down_l(), robots=(1,), name="upside-down-l")
    (run,) = study.runs
    assert not run.success and run.per_robot == () and "not achievable" in run.failure
    assert np.isnan(run.makespan_s) and study.fit is None and study.summary()[0]["completed"] == 0
    path = study.to_csv(tmp_path / "refused.csv")
    (back,) = StudyResult.from_csv(path).runs
    assert (back.robots, back.failure, back.per_robot, back.blocks_required) == (1, run.failure, (), 9)
    assert np.isnan(back.makespan_s)
