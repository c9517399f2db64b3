"""Lean feeding (`plan_construction(feeding="lean")`): the robot at the feed hands blocks out in
place and builders fetch them; a robot left without a division feeds. Checked by the simulator's
event log replayed on its own (`replay`), the feed-aware lower bound, and against the brigade.
"""

from __future__ import annotations

import pytest
from hypothesis import HealthCheck, given, settings
from lattice_strategies import structures as random_structures

import smac_opt.planning.builder as builder_module
from smac_opt import structures
from smac_opt.errors import InfeasiblePlanError, InvalidInputError
from smac_opt.planning import ConstructionPlan, Site, is_achievable, plan_construction
from smac_opt.sim import replay, simulate
from smac_opt.site import feed_layout

PYRAMID = structures.pyramid()          # the paper's 316 blocks (§V)


@pytest.fixture(scope="module")
def corner4():
    site = Site.default(PYRAMID, 4)
    return {f: plan_construction(PYRAMID, site=site, feeding=f) for f in ("brigade", "lean")}


def in_place_handoffs(plan: ConstructionPlan) -> int:
    """Hand-offs set down from the stance the same robot picked the block at, without a step."""
    tasks = plan.tasks()
    return sum(1 for a, b in zip(tasks, tasks[1:])
               if a.purpose == "feed" and b.purpose == "handoff" and b.kind == "place" and b.robot == a.robot
               and b.block == a.block and b.stance == a.stance and b.travel == 0)


def test_the_feeder_hands_blocks_out_in_place_and_the_run_is_faster(corner4):
    brigade, lean = corner4["brigade"], corner4["lean"]
    assert brigade.feeding == "brigade" and lean.feeding == "lean"
    assert in_place_handoffs(lean) > 100 > in_place_handoffs(brigade)
    slow, fast = simulate(brigade), simulate(lean)
    for r in (slow, fast):
        report = replay(r.events)
        assert r.success and report.ok, report.first()
        assert report.placed == 316 and r.lower_bound_s <= r.makespan_s
    # measured 24.98 h (brigade) and 16.08 h (lean), paper timing; the margin keeps the claim, not the digits
    assert fast.makespan_s < 0.75 * slow.makespan_s


def test_a_robot_without_a_division_stays_at_the_feed_and_feeds():
    s = PYRAMID
    site = Site.default(s, 8, feeds=feed_layout("sides", s))
    plan = plan_construction(s, site=site, feeding="lean")
    assert plan.feeding == "lean"
    feeders = {t.robot for t in plan.tasks() if t.purpose == "feed" and t.division is None}
    assert feeders                                           # 4 divisions a layer, 8 robots, 4 feeds
    for r in feeders:                                        # a feeder never builds in a round it feeds
        mine = [t for t in plan.tasks() if t.robot == r and t.division is None and t.kind == "place"]
        assert mine and all(t.purpose == "handoff" for t in mine)
    result = simulate(plan)
    report = replay(result.events)
    assert result.success and report.ok, report.first()
    brigade = simulate(plan_construction(s, site=site))
    assert result.makespan_s < 0.8 * brigade.makespan_s       # measured 4.26 h against 8.57 h


def test_a_lean_plan_that_walls_a_robot_in_is_made_again_as_a_brigade(monkeypatch):
    site = Site.default(PYRAMID, 16)
    assert plan_construction(PYRAMID, site=site, feeding="lean").feeding == "lean"
    # two kept hand-off cells per builder wall in the corner feed of the pyramid with 16 robots
    monkeypatch.setattr(builder_module, "LEAN_CELLS", 2)
    plan = plan_construction(PYRAMID, site=site, feeding="lean")
    assert plan.feeding == "brigade"
    assert plan.tasks() == plan_construction(PYRAMID, site=site).tasks()


def test_robots_without_a_division_or_a_feed_relay_blocks_up_to_the_top(corner4):
    top = corner4["lean"].layers[-1]                     # pyramid-316's top, 16 blocks, one division
    assert len(top.divisions) == 1
    tasks = [t for d in top.divisions for t in d.tasks] + list(top.idle_tasks)
    hands: dict[int, list] = {}
    for t in sorted(tasks, key=lambda t: t.seq):
        if t.kind == "pick":
            hands.setdefault(t.block, []).append(t)
    relays = {t.robot for t in tasks if t.division is None and t.purpose == "handoff"}
    assert len(relays) == 3                              # the feeder and two relays, one builder
    # most blocks go through every robot's hands, the relays never taking a step (measured 11 of 16)
    chained = [b for b, picks in hands.items() if len({t.robot for t in picks}) == 4
               and all(t.travel == 0 for t in picks[1:-1])]
    assert len(chained) >= 8


def relay_picks(plan: ConstructionPlan) -> list:
    """Picks from a hand-off cell by a robot with no division (a relay)."""
    return [t for t in plan.tasks() if t.kind == "pick" and t.purpose == "handoff" and t.division is None]


def test_a_division_near_its_feed_gets_no_relays(corner4):
    # the cube's layers are 2-4 wavefront steps from the feed: relays would cost more than they
    # save (0.78 h without, 1.49 h with, 4 robots); the pyramid's top, 12 steps out, gets two
    cube = structures.cube()
    plan = plan_construction(cube, site=Site.default(cube, 4), feeding="lean")
    assert plan.feeding == "lean" and not relay_picks(plan)
    assert relay_picks(corner4["lean"])


def test_a_builder_free_before_another_relays_its_blocks_in_place(corner4):
    # the brigade's stations: the robot of a division on the block's route takes it and hands it
    # on without a step, when the estimate has it free before the block's builder
    tasks = corner4["lean"].tasks()
    built_by = {t.block: t.division for t in tasks if t.kind == "place" and t.purpose == "build"}
    in_place = [a for x, a, b in zip(tasks, tasks[1:], tasks[2:])
                if x.purpose == a.purpose == b.purpose == "handoff" and x.travel == b.travel == 0
                and x.block == a.block == b.block and a.kind == "pick" and b.robot == a.robot
                and a.division is not None and built_by[a.block] != a.division]
    assert len(in_place) >= 3          # measured 5; none without the stations


def test_builders_share_a_hand_off_cell_when_the_feed_has_no_free_one(corner4):
    # pyramid-316, one feed, 4 robots: around the corner feed there is room for cells kept
    # apart for two builders; the third shares one (measured: [-1, 2, 0], every layer but the top)
    for layer in corner4["lean"].layers[:-1]:
        takers: dict = {}
        for d in layer.divisions:
            for t in d.tasks:
                if t.kind == "pick" and t.purpose == "handoff":
                    takers.setdefault(t.cell, set()).add(t.robot)
        assert any(len(robots) > 1 for robots in takers.values())


def test_feeding_is_kept_by_the_json_round_trip_and_checked(corner4):
    lean = corner4["lean"]
    again = ConstructionPlan.from_json(lean.to_json())
    assert again.feeding == "lean" and again.tasks() == lean.tasks() and lean.summary()["feeding"] == "lean"
    old = lean.to_dict()
    del old["feeding"]                                       # a plan written before lean feeding existed
    assert ConstructionPlan.from_dict(old).feeding == "brigade"
    with pytest.raises(InvalidInputError, match="feeding"):
        plan_construction(structures.plane(2, 2), 1, feeding="fast")


def built_clean(plan: ConstructionPlan) -> None:
    result = simulate(plan)
    report = replay(result.events)
    assert result.success and report.ok, result.failure or report.first()
    assert report.placed == plan.blocks


@pytest.mark.parametrize("robots", [2, 4])
@pytest.mark.parametrize("layout", ["corner", "sides"])
@pytest.mark.parametrize("name", ["plane", "stairs", "cube"])
def test_lean_builds_replay_clean(name, layout, robots):
    # stairs, 2 robots, a feed per side: a kept hand-off cell once fell on a feed (the operator's
    # next block lay there: deadlock at 0/20)
    s = structures.get(name)
    built_clean(plan_construction(s, site=Site.default(s, robots, feeds=feed_layout(layout, s)), feeding="lean"))


@settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.filter_too_much, HealthCheck.too_slow])
@given(random_structures(max_side=4).filter(is_achievable))
def test_random_structures_built_lean_replay_clean_or_are_refused_naming_a_cell(s):
    try:
        plan = plan_construction(s, site=Site.default(s, 3, feeds=feed_layout("sides", s)), feeding="lean")
    except InfeasiblePlanError as exc:
        assert len(exc.cells) == 1 and exc.cells[0] in s
        return
    built_clean(plan)
