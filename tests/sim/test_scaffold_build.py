"""Building with a scaffold end to end: plan, simulate, take the scaffold out, replay the log.

The oracle is the replay checker (`sim.replay`, which shares no code with the planner or the
executor) plus facts read straight from the event log: which cells hold a block at the end,
when each scaffold block came out, and that everything still held to the floor then.
"""

from __future__ import annotations

import json

import pytest
from typer.testing import CliRunner

from smac_opt.cli import app
from smac_opt.formats import save_structure
from smac_opt.lattice import Face, Structure
from smac_opt.planning.plan import ConstructionPlan, plan_construction
from smac_opt.planning.scaffold import plan_scaffold
from smac_opt.sim import replay, simulate

from sim.eventlog import final_cells

# A column, an arm on top, and a cell hanging under the arm's end: the upside-down L.
UPSIDE_DOWN_L = [(0, 0, 0), (0, 0, 1), (0, 0, 2), (1, 0, 2), (2, 0, 2), (2, 0, 1)]
# The same two blocks wide, on a 2 x 2 tower, the hanging cells two columns out.
WIDE_L = ([(x, y, z) for x in range(2) for y in range(2) for z in range(3)]
          + [(x, y, 2) for x in range(2, 5) for y in range(2)] + [(4, 0, 1), (4, 1, 1)])
# A deck between two 2 x 2 towers with a 2 x 2 block hanging two deep under its middle.
HANGING_DECK = ([(x, y, z) for x in (0, 1, 6, 7) for y in range(2) for z in range(4)]
                + [(x, y, 3) for x in range(2, 6) for y in range(2)]
                + [(x, y, z) for x in (3, 4) for y in range(2) for z in (1, 2)])


def _grounded(cells: set) -> bool:
    seen = {c for c in cells if c[2] == 0}
    todo = list(seen)
    while todo:
        x, y, z = todo.pop()
        for n in ((x + 1, y, z), (x - 1, y, z), (x, y + 1, z), (x, y - 1, z), (x, y, z + 1), (x, y, z - 1)):
            if n in cells and n not in seen:
                seen.add(n)
                todo.append(n)
    return seen == cells


@pytest.fixture(scope="module", params=[("L", UPSIDE_DOWN_L, "milp", 2), ("L", UPSIDE_DOWN_L, "greedy", 1),
                                        ("wide", WIDE_L, "milp", 2), ("deck", HANGING_DECK, "columns", 4)],
                ids=lambda p: f"{p[0]}-{p[2]}-x{p[3]}")
def run(request):
    name, cells, method, robots = request.param
    structure = Structure.from_cells(cells)
    scaffold = plan_scaffold(structure, method=method)
    plan = plan_construction(structure, robots, scaffold=scaffold, divisions="graph", name=name)
    return structure, scaffold, plan, simulate(plan)


def test_a_block_with_something_on_it_comes_out_sideways_into_an_empty_cell(run):
    *_, result = run
    standing: set = set()
    for e in result.events:
        if e["event"] == "placed":
            standing.add(tuple(e["cell"]))
        elif e["event"] == "removed":
            cell = tuple(e["cell"])
            pull = tuple(b - a for a, b in zip(Face.parse(e["attach"]).cell, cell))
            assert sorted(map(abs, pull)) == [0, 0, 1]
            assert tuple(c + d for c, d in zip(cell, pull)) not in standing
            if (cell[0], cell[1], cell[2] + 1) in standing:
                assert pull[2] == 0, (cell, pull)
            standing.discard(cell)


def test_columns_put_a_block_under_every_hanging_cell():
    scaffold = plan_scaffold(Structure.from_cells(HANGING_DECK), method="columns")
    assert scaffold.cells == ((3, 0, 0), (4, 0, 0), (3, 1, 0), (4, 1, 0))
    assert all(pull[2] == 0 for _, pull in scaffold.removal)     # the deck sits on each


def test_the_build_ends_as_the_blueprint_with_no_scaffold_left(run):
    structure, scaffold, plan, result = run
    assert len(scaffold.cells) >= 1 and not scaffold.props
    assert result.success, result.failure
    assert final_cells(list(result.events)) == set(structure.cells)
    assert result.scaffold_placed == result.scaffold_removed == len(scaffold.cells)
    assert plan.blocks == len(structure) + len(scaffold.cells)


def test_the_log_replays_clean(run):
    *_, result = run
    report = replay(result.events)
    assert report.ok, report.violations
    assert report.placed == report.required


def test_scaffold_comes_out_after_the_last_block_and_nothing_falls(run):
    structure, scaffold, _, result = run
    events = list(result.events)
    last_build = max(e["t"] for e in events if e["event"] == "placed" and tuple(e["cell"]) in structure)
    standing: set = set()
    removals = []
    for e in events:
        if e["event"] == "placed":
            standing.add(tuple(e["cell"]))
        elif e["event"] == "removed":
            cell = tuple(e["cell"])
            assert cell in scaffold.cells
            assert e["start"] >= last_build - 1e-6
            standing.discard(cell)
            assert _grounded(standing), f"blocks fall when {cell} comes out"
            removals.append(cell)
    assert removals == [c for c, _ in scaffold.removal]


def test_plan_json_round_trip_keeps_the_scaffold(run):
    _, scaffold, plan, _ = run
    back = ConstructionPlan.from_json(plan.to_json())
    assert back == plan
    assert back.scaffold.cells == scaffold.cells
    assert [t.purpose for t in back.scaffold.tasks if t.kind != "move"] == ["remove", "return"] * len(scaffold.cells)


def test_replay_catches_a_scaffold_left_standing(run):
    *_, result = run
    # drop the removals and the hand-overs of the removed blocks
    removed_blocks = {e["block"] for e in result.events if e["event"] == "removed"}
    kept = [e for e in result.events if not (e["event"] in ("removed", "returned") and e["block"] in removed_blocks)]
    report = replay(kept, check_reach=False)
    assert not report.ok
    assert any("scaffold block(s) still stand" in v for v in report.violations)


def test_replay_catches_a_scaffold_taken_out_too_early():
    """Move the scaffold's removal to just before the arm joins the hanging cell to the column:
    the hanging cell then holds to nothing, and the replay says so."""
    structure = Structure.from_cells(UPSIDE_DOWN_L)
    plan = plan_construction(structure, 1, scaffold=plan_scaffold(structure), name="L")
    events = list(simulate(plan).events)
    removal = next(i for i, e in enumerate(events) if e["event"] == "removed")
    arm = next(i for i, e in enumerate(events) if e["event"] == "placed" and tuple(e["cell"]) == (1, 0, 2))
    moved = events[:arm] + [dict(events[removal], t=events[arm - 1]["t"], start=events[arm - 1]["t"])] \
        + [e for k, e in enumerate(events[arm:], arm) if k != removal]
    report = replay(moved, check_reach=False, max_violations=200)
    assert any("no longer hold to the floor" in v for v in report.violations), report.violations


def test_replay_refuses_a_removal_of_a_block_not_listed_as_scaffold(run):
    *_, result = run
    header = dict(result.events[0])
    header.pop("scaffold")
    report = replay([header, *result.events[1:]], check_reach=False, max_violations=200)
    assert any("not in the blueprint" in v for v in report.violations)


# ---- the command line ---------------------------------------------------------------------------
@pytest.fixture(scope="module")
def l_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("scaffold") / "L.json"
    save_structure(Structure.from_cells(UPSIDE_DOWN_L), path, name="L")
    return path


def test_check_scaffold_reports_the_blocks_and_exits_0(l_file):
    runner = CliRunner()
    plain = runner.invoke(app, ["check", str(l_file)])
    assert plain.exit_code == 1
    result = runner.invoke(app, ["check", str(l_file), "--scaffold", "--json"])
    assert result.exit_code == 0, result.output
    info = json.loads(result.output)
    sc = info["scaffold"]
    assert (sc["temporary"], sc["props"], sc["status"], sc["gap"]) == (1, [], "optimal", 0.0)
    assert sc["lower_bound"] == 1


def test_simulate_scaffold_summary_counts_placements_and_removals(l_file, tmp_path):
    out = tmp_path / "run"
    result = CliRunner().invoke(app, ["simulate", str(l_file), "--robots", "2", "--scaffold", "--json",
                                      "--out", str(out)])
    assert result.exit_code == 0, result.output
    summary = json.loads(result.output)
    assert summary["success"] and summary["replay"]["ok"]
    assert summary["scaffold_placed"] == summary["scaffold_removed"] == summary["scaffold"]["temporary"] == 1
    assert json.loads((out / "summary.json").read_text())["scaffold_removed"] == 1


def test_floating_parts_are_refused_with_one_line(tmp_path):
    path = tmp_path / "float.json"
    save_structure(Structure.from_cells([(0, 0, 0), (0, 0, 1), (2, 0, 1)]), path, name="float")
    result = CliRunner().invoke(app, ["check", str(path), "--scaffold"])
    assert result.exit_code == 1
    assert "touch no block that reaches the floor" in result.output
    kept = CliRunner().invoke(app, ["check", str(path), "--scaffold", "--props", "--json"])
    assert kept.exit_code == 0, kept.output
    props = json.loads(kept.output)["scaffold"]["props"]
    assert len(props) == 1            # one block joins it: beside it at (1, 0, 1) or under it at (2, 0, 0)
    assert props[0] in ([1, 0, 1], [2, 0, 0])


def test_neighbours_report_each_removal_to_the_home_block(run):
    """Paper §III-C: a block flashes red when a neighbour is removed. Each scaffold removal is
    reported by the blocks that touched it, after the removal and no later than the end."""
    _, scaffold, _, result = run
    events = list(result.events)
    removed = {tuple(e["cell"]): e["t"] for e in events if e["event"] == "removed"}
    reported = {tuple(e["cell"]): e for e in events if e["event"] == "removal-reported"}
    assert set(reported) == set(removed) == set(scaffold.cells)
    for cell, e in reported.items():
        assert e["t"] >= removed[cell]
        assert e["by"] and all(sum(abs(a - b) for a, b in zip(n, cell)) == 1 for n in e["by"])


def test_every_block_is_green_at_the_end():
    from smac_opt.sim.executor import Simulation
    from smac_opt.sim.network import Led

    structure = Structure.from_cells(UPSIDE_DOWN_L)
    sim = Simulation(plan_construction(structure, 1, scaffold=plan_scaffold(structure), name="L"))
    assert sim.run().success
    leds = {c: sim.network.led[c] for c in structure.cells}
    assert set(leds.values()) == {Led.INCORPORATED}, leds


def test_stairs_let_four_robots_build_the_tower_they_could_not():
    """The built-in 2 x 2 tower, 8 high: no robot can carry a block above layer 3, so the plan is
    refused; with stairs (temporary flights built with it) it completes and the stairs come out."""
    from smac_opt import structures
    from smac_opt.errors import InfeasiblePlanError
    from smac_opt.navigation.worksite import carry_climb

    tower = structures.tower()
    with pytest.raises(InfeasiblePlanError):
        plan_construction(tower, 4, name="tower")
    scaffold = plan_scaffold(tower, stairs=carry_climb())
    assert scaffold.status == "achievable + stairs" and len(scaffold.cells) == 14
    result = simulate(plan_construction(tower, 4, scaffold=scaffold, name="tower"))
    assert result.success, result.failure
    assert result.scaffold_placed == result.scaffold_removed == 14
    assert final_cells(list(result.events)) == set(tower.cells)
    report = replay(result.events)
    assert report.ok, report.violations


def test_falsework_lets_the_papers_robot_build_the_arch():
    """The arch's lintel is set sideways, which the paper's links cannot do (refused at plan
    time); falsework under it (a column under every block with nothing below) makes every
    placement a set-down, and the falsework comes out sideways afterwards."""
    from smac_opt import structures
    from smac_opt.errors import InfeasiblePlanError

    arch = structures.arch()
    with pytest.raises(InfeasiblePlanError):
        plan_construction(arch, 2, name="arch")
    scaffold = plan_scaffold(arch, method="falsework")
    below = {(x, y, z - 1) for x, y, z in arch.cells if z > 0 and (x, y, z - 1) not in arch}
    assert set(c[:2] for c in scaffold.cells) == set(c[:2] for c in below)   # the opening, filled
    assert len(scaffold.cells) == 9
    result = simulate(plan_construction(arch, 2, scaffold=scaffold, name="arch"))
    assert result.success, result.failure
    assert result.scaffold_placed == result.scaffold_removed == 9
    assert final_cells(list(result.events)) == set(arch.cells)
    assert replay(result.events).ok


def test_scaffold_sealed_in_a_closed_box_is_refused():
    """A block hanging under the lid of a closed box: any scaffold for it would be trapped inside
    (found by a new user: it used to be accepted, pulled into the cavity)."""
    from smac_opt.planning.scaffold import ScaffoldError

    walls = [(x, y, z) for x in range(5) for y in range(5) for z in range(4) if x in (0, 4) or y in (0, 4)]
    lid = [(x, y, 4) for x in range(5) for y in range(5)]
    for method in ("milp", "greedy", "columns"):
        with pytest.raises(ScaffoldError):
            plan_scaffold(Structure.from_cells(walls + lid + [(2, 2, 3)]), method=method)


def test_the_plan_reports_the_pulls_its_robots_make(run):
    _, _, plan, _ = run
    pulls = [(tuple(r["cell"]), tuple(r["pull"])) for r in plan.scaffold.solve["removal"]]
    made = [(t.cell, tuple(c - a for c, a in zip(t.cell, t.attach.cell)))
            for t in plan.scaffold.tasks if t.purpose == "remove"]
    assert pulls == made


def test_the_smac_authors_tower_builds_with_four_robots(blueprint_dir):
    """The SMAC authors' tower (117 blocks, 9 high): its centre pillar holds to nothing that
    reaches the floor, so one prop joins it for good, and no robot carries a block above layer
    3, so stairs go up with it. Four robots build it, take every stair block out again, and the
    log replays clean to the blueprint plus its prop (about 80 s; thor, 443 blocks, takes 4 min
    and is measured by hand: `smac simulate thor.npy --up-axis 1 --robots 4 --props --stairs`)."""
    from conftest import blueprint_entries
    from smac_opt.formats import load_structure
    from smac_opt.navigation.worksite import carry_climb

    entry = next(e for e in blueprint_entries() if e["name"] == "tower")
    tower = load_structure(blueprint_dir / entry["file"], up_axis=entry["up_axis"])
    scaffold = plan_scaffold(tower, props=True, stairs=carry_climb(), name="tower")
    assert len(scaffold.props) == 1 and len(scaffold.cells) - len(scaffold.props) == 18
    result = simulate(plan_construction(tower, 4, scaffold=scaffold, name="tower"))
    assert result.success, result.failure
    assert result.blocks_placed == result.blocks_required == len(tower) + 1
    assert result.scaffold_placed == result.scaffold_removed == 18
    assert final_cells(list(result.events)) == set(tower.cells) | set(scaffold.props)
    report = replay(result.events)
    assert report.ok, report.violations
