"""`plan_repaired`: a refused plan is planned again with temporary blocks, cheapest rung first.

Oracles: the event log's replay (`sim.replay`, which shares no executor state) for the runs,
the log alone for the final structure, and the bottom-up rule's own refusal for what the
ladder starts from.
"""

from __future__ import annotations

import json

import pytest

from smac_opt import structures
from smac_opt.errors import InfeasiblePlanError, InvalidInputError, UnachievableStructureError
from smac_opt.lattice import Structure
from smac_opt.planning import plan_construction
from smac_opt.planning.repair import RUNGS, plan_repaired, rung_scaffold, site_for
from smac_opt.sim import replay, simulate
from smac_opt.site import Site

from sim.eventlog import final_cells


@pytest.fixture(scope="module")
def arch():
    return structures.arch(), plan_repaired(structures.arch(), 2, name="arch", divisions="graph")


def test_a_structure_the_robot_builds_is_planned_as_before():
    s = structures.get("stairs")
    repaired = plan_repaired(s, 2, name="stairs", divisions="graph")
    assert repaired.rung == "none" and repaired.scaffold is None and len(repaired.attempts) == 1
    plain = plan_construction(s, 2, name="stairs", divisions="graph")
    assert [t.to_dict() for t in repaired.plan.tasks()] == [t.to_dict() for t in plain.tasks()]


def test_the_arch_is_refused_plain_and_built_with_landings_beside_its_pillars(arch):
    s, repaired = arch
    with pytest.raises(InfeasiblePlanError, match=r"at \[0, 0, 2\]"):  # the third block of a 1x1 pillar
        plan_construction(s, 2, name="arch", divisions="graph")
    assert [a.rung for a in repaired.attempts] == ["none", "stairs"]
    assert "[0, 0, 2]" in repaired.attempts[0].refused and repaired.attempts[1].refused is None
    pillars = {(x, y) for x, y, z in s.cells if z < 3}
    columns = {c[:2] for c in repaired.scaffold.cells}
    assert columns and all(any(max(abs(c[0] - p[0]), abs(c[1] - p[1])) == 1 for p in pillars) for c in columns)
    result = simulate(repaired.plan)
    assert result.success, result.failure
    report = replay(result.events)
    assert report.ok, report.first()
    assert final_cells(result.events) == set(s.cells)              # the stairs came out again
    assert result.scaffold_placed == result.scaffold_removed == len(repaired.scaffold.cells)


def test_a_tall_pillar_is_built_with_gentle_stairs_where_steep_ones_fail():
    """A 6-high 1 x 1 pillar: its landing cannot be climbed onto with a block from a step 3 lower
    (the steep stairs are refused at plan time); stairs rising one block per column build it."""
    pillar = Structure.from_cells([(0, 0, z) for z in range(6)])
    repaired = plan_repaired(pillar, 2, name="pillar", divisions="graph")
    assert [a.rung for a in repaired.attempts] == ["none", "stairs", "gentle stairs"]
    assert "no stance that grips it" in repaired.attempts[1].refused
    result = simulate(repaired.plan)
    assert result.success, result.failure
    report = replay(result.events)
    assert report.ok, report.first()
    assert final_cells(result.events) == set(pillar.cells)


@pytest.mark.parametrize("name, rung", [("arch", None), ("bridge", "falsework")])
def test_eight_robots_on_a_small_site_build_and_take_the_scaffold_out_one_block_after_the_other(name, rung):
    """8 robots around an 11- or 32-block structure (the bridge, which builds without help, on
    falsework all the same). The plan checked each scaffold block's return
    walk with the next block still standing (it can be the way down), so the run takes the next
    one out only once the one before is back at its feed: it deadlocked when a robot still on the
    stairs lost the block under its next step. Robots that have finished make way for a stance or
    a route (the bridge's deadlocked around the feed)."""
    s = structures.get(name)
    if rung is None:
        repaired = plan_repaired(s, 8, name=name, divisions="graph")
        plan, scaffold = repaired.plan, repaired.scaffold
    else:
        scaffold = rung_scaffold(s, rung, name=name)
        plan = plan_construction(s, site=site_for(s, 8, scaffold=scaffold), scaffold=scaffold, name=name,
                                 divisions="graph")
    result = simulate(plan)
    assert result.success, result.failure
    report = replay(result.events)
    assert report.ok, report.first()
    assert final_cells(result.events) == set(s.cells)
    removed = [e for e in result.events if e["event"] == "removed"]
    returned = {e["block"]: e["t"] for e in result.events if e["event"] == "returned"}
    assert len(removed) == len(returned) == len(scaffold.cells)
    assert all(b["start"] >= returned[a["block"]] for a, b in zip(removed, removed[1:]))


def test_a_lid_over_a_closed_cavity_is_set_from_the_walls_outer_sides():
    """A closed 5 x 5 x 5 box: the lid's inner blocks go over open space, set sideways by robots
    anchored on the walls' outer side faces (no column top reaches them; refused on every rung
    when plans stood robots on column tops only). Stairs outside carry the blocks up; nothing is
    left inside the cavity (falsework there could never come out), and the run replays clean."""
    box = Structure.from_cells([(x, y, z) for x in range(5) for y in range(5) for z in range(5)
                                if x in (0, 4) or y in (0, 4) or z in (0, 4)])
    repaired = plan_repaired(box, 2, name="box", divisions="graph")
    assert repaired.rung == "stairs"                                      # measured
    assert not any(0 < x < 4 and 0 < y < 4 for x, y, _ in repaired.scaffold.cells)
    sideways = [t for t in repaired.plan.tasks() if t.kind == "place" and t.stance.direction.vector[2] == 0]
    assert any(0 < t.cell[0] < 4 and 0 < t.cell[1] < 4 and t.cell[2] == 4 for t in sideways)
    result = simulate(repaired.plan)
    report = replay(result.events)
    assert result.success and report.ok, report.first()
    assert final_cells(result.events) == set(box.cells)


def test_a_feed_the_stairs_would_cover_refuses_that_rung_not_the_input():
    """tower with its feed where the stairs go: the plain site is good input, so the stairs rung is
    refused with the reason (and the ladder goes on), not the command."""
    tower = structures.get("tower")
    stairs = {c[:2] for c in plan_repaired(tower, 2, name="tower", divisions="graph").scaffold.cells}
    floor = Site.default(tower, 2).floor                      # the plain site's
    feed = next(c for c in sorted(stairs) if c in floor)
    with pytest.raises(InfeasiblePlanError, match=r"stairs: its temporary blocks do not fit the site: feed"):
        plan_repaired(tower, 2, feeds=[feed], name="tower", divisions="graph")



def test_the_ladder_may_start_higher_and_names_an_unknown_rung(arch):
    """``rungs``: where the cheaper rungs are known to be refused (a large blueprint), the ladder
    starts higher and plans as the full one does from there."""
    s, full = arch
    part = plan_repaired(s, 2, name="arch", divisions="graph", rungs=RUNGS[RUNGS.index(full.rung):])
    assert [a.rung for a in part.attempts] == [full.rung]
    assert [t.to_dict() for t in part.plan.tasks()] == [t.to_dict() for t in full.plan.tasks()]
    with pytest.raises(InfeasiblePlanError, match=r"at \[0, 0, 2\]"):     # the plain rung alone: refused
        plan_repaired(s, 2, name="arch", divisions="graph", rungs=["none"])
    with pytest.raises(InvalidInputError, match="rungs \\['scaffold'\\]: choose among none, stairs"):
        plan_repaired(s, 2, name="arch", rungs=["scaffold"])


def test_a_roof_over_a_groove_builds_on_falsework_at_its_open_ends_only():
    """The temple's pediment in small (`scaffold._falsework`): falsework only where the groove
    under the roof opens, the roof's middle set sideways, both columns pulled out along the
    groove from the floor; the run replays clean and leaves exactly the blueprint."""
    from smac_opt.planning.scaffold import plan_scaffold

    s = Structure.from_cells([(x, y, 0) for x in range(5) for y in range(3)]
                             + [(x, y, 1) for x in range(5) for y in (0, 2)]
                             + [(x, y, 2) for x in range(5) for y in range(3)])
    scaffold = plan_scaffold(s, method="falsework")
    assert set(scaffold.cells) == {(0, 1, 1), (4, 1, 1)}
    plan = plan_construction(s, site=site_for(s, 1, scaffold=scaffold), scaffold=scaffold, name="groove",
                             divisions="graph")
    sideways = [t for t in plan.tasks() if t.purpose == "build" and t.cell[2] == 2 and t.attach.cell[2] == 2]
    assert {t.cell for t in sideways} >= {(x, 1, 2) for x in (1, 2, 3)}        # nothing under them
    result = simulate(plan)
    report = replay(result.events)
    assert result.success and report.ok, report.first()
    assert final_cells(result.events) == set(s.cells)

def test_what_the_bottom_up_rule_refuses_is_not_repaired():
    """Its scaffold is the user's choice (`plan_scaffold`, --scaffold): refused as before."""
    with pytest.raises(UnachievableStructureError, match=r"\[3, 0, 1\]"):
        plan_repaired(structures.get("upside-down-l"), 2, name="upside-down-l")


def test_the_cli_repairs_by_default_and_says_so(tmp_path):
    from typer.testing import CliRunner

    from smac_opt.cli import app

    runner = CliRunner()
    done = runner.invoke(app, ["simulate", "arch", "--robots", "2", "--json"])
    assert done.exit_code == 0, done.output
    summary = json.loads(done.stdout)
    plain = summary["repair"]["attempts"][0]
    assert summary["repair"]["rung"] == "stairs" and plain["rung"] == "none" and "[0, 0, 2]" in plain["refused"]
    assert summary["replay"]["ok"] and summary["scaffold"]["cells"]
    refused = runner.invoke(app, ["simulate", "arch", "--robots", "2", "--no-repair"])
    assert refused.exit_code == 1 and "[0, 0, 2]" in refused.output
    planned = runner.invoke(app, ["plan", "arch", "--robots", "2"])
    assert planned.exit_code == 0 and "repaired with stairs" in planned.output
