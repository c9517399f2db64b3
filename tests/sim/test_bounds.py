"""The feed-aware lower bound (`smac_opt.sim.bounds`): never above an exhaustive optimum, never above
a real run, each part moving the right way with its input."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from hypothesis import given, reject, settings
from hypothesis import strategies as st

import smac_opt
from smac_opt import structures
from smac_opt.kinematics.docking import Dock
from smac_opt.kinematics.reachability import RelativeFace, to_relative
from smac_opt.lattice import Direction, Face
from smac_opt.site import FloorExtent, Site, feed_layout
from smac_opt.sim import LowerBound, MoveSet, SimConfig, lower_bound, lower_bound_s
from smac_opt.sim.bounds import _unique

from sim.bruteforce import Rules, cube_rules, optimum, top_rules

TICKS = dict(engage_s=1.0, disengage_s=1.0, step_s=2.0)
"""Whole-second timing for the exhaustive search: a grip 2 s, a step 2 s (1 s from a free foot);
Updates 1 s per hop (the default 0.5 s each way)."""


def moves_of(rules: Rules) -> MoveSet:
    return MoveSet(pick=rules.pick, place=rules.place, carry=rules.carry, empty=rules.empty)


def floor_face(x: int, y: int) -> Face:
    return Face((x, y, -1), Direction.PZ)


def line_site(length: int, starts, feeds=((0, 0),), width: int = 1) -> Site:
    return Site(FloorExtent(0, 0, length - 1, width - 1), tuple(feeds), ((feeds[0][0], feeds[0][1], -1),),
                tuple(floor_face(*s) for s in starts))


# ---- (1) against the exhaustive optimum of the abstract model (tests/sim/bruteforce.py) ------------

def test_one_block_one_step_away_is_tight():
    # robot at column 1, feed (and home) at column 0, the block goes to column 3; top-face robot
    # reaching one column: Update at the start (1 hop: 1 s), pick the fed block from where it
    # stands (2 s, done at 3), Update (1 s, 4), one carried step from a free foot (1 s, 5),
    # place (2 s): 7 s, and no schedule does better
    site, config, rules = line_site(4, [(1, 0)]), SimConfig(**TICKS), top_rules()
    b = lower_bound([(3, 0, 0)], site, config=config, moves=moves_of(rules))
    assert optimum([(3, 0, 0)], site, config, rules) == 7
    assert b.total_s == 7.0 and b.binding == "feed" and b.critical_path_s == 7.0 and b.work_s == 6.0


def test_two_robots_share_a_feed_tightly():
    # (b): the first block is taken at 3 (1 s Update, 2 s pick), the second is set down then and
    # taken at 5, and still needs its Update (1 s) and a placement (2 s): 8 s, which two robots achieve
    site, config, rules = line_site(4, [(1, 0), (2, 0)]), SimConfig(**TICKS), top_rules()
    cells = [(2, 0, 0), (3, 0, 0)]
    b = lower_bound(cells, site, config=config, moves=moves_of(rules))
    assert b.total_s == optimum(cells, site, config, rules) == 8


@st.composite
def tiny_builds(draw):
    length, width = draw(st.sampled_from([(3, 1), (4, 1), (5, 1), (3, 2)]))
    columns = [(x, y) for x in range(1, length) for y in range(width)]
    robots = draw(st.integers(1, min(2, len(columns) - 1)))
    most = min(3 if robots == 1 else 2, len(columns) - robots)
    footprint = draw(st.lists(st.sampled_from(columns), min_size=1, max_size=most, unique=True))
    cells = [(x, y, 0) for x, y in footprint]
    if len(cells) < most and draw(st.booleans()):
        cells.append((*footprint[0], 1))                                # one block stacked on another
    free = [c for c in columns if c not in footprint]
    starts = draw(st.lists(st.sampled_from(free), min_size=robots, max_size=robots, unique=True))
    feeds = [(0, 0)] + ([(0, width - 1)] if width > 1 and draw(st.booleans()) else [])
    config = SimConfig(engage_s=draw(st.sampled_from([1.0, 2.0])), disengage_s=1.0,
                       step_s=draw(st.sampled_from([2.0, 3.0])), feed_interval_s=draw(st.sampled_from([0.0, 1.0, 4.0])))
    rules = top_rules(pick=draw(st.integers(1, 2)), place=draw(st.integers(1, 2)))
    return cells, line_site(length, starts, feeds, width), config, rules


@settings(max_examples=25, deadline=None)
@given(tiny_builds())
def test_the_bound_never_exceeds_the_exhaustive_optimum(build):
    cells, site, config, rules = build
    try:
        best = optimum(cells, site, config, rules, max_states=150_000)
    except RuntimeError:
        reject()
    b = lower_bound(cells, site, config=config, moves=moves_of(rules))
    assert best is not None
    assert b.total_s <= best, (b.to_dict(), best)


@pytest.mark.parametrize("cells, starts", [
    ([(3, 0, 0)], [(1, 0), (2, 0)]),
    ([(2, 0, 0), (3, 0, 0)], [(1, 0), (2, 0)]),
])
def test_the_bound_never_exceeds_the_optimum_of_a_robot_that_docks_on_side_faces(cells, starts):
    site, config, rules = line_site(4, starts), SimConfig(**TICKS), cube_rules(norm=1)
    best = optimum(cells, site, config, rules)
    assert lower_bound(cells, site, config=config, moves=moves_of(rules)).total_s <= best


# ---- (2) against real runs ---------------------------------------------------------------------------

def rel(anchor: Face, face: Face) -> RelativeFace:
    r = to_relative(face, Dock(anchor, 0))
    return RelativeFace(tuple(int(v) for v in r.offset), r.direction)


def assert_the_relaxation_holds(result, site, moves: MoveSet, cells) -> None:
    """Every stance, step, pick and placement of the run is one the bound's relaxed graph has."""
    built = set(cells)
    stances = {floor_face(x, y) for x, y in site.floor.columns()} | {
        Face(c, d) for c in built for d in Direction if not (d is Direction.NZ and c[2] == 0)}
    for e in result.events:
        if e["event"] == "step":
            anchor, to = Face.parse(e["anchor"]), Face.parse(e["to"])
            assert anchor in stances and to in stances, e
            assert rel(anchor, to) in (moves.empty if e["carrying"] is None else moves.carry), e
        elif e["event"] == "picked":
            stance = Face.parse(e["stance"])
            assert stance in stances and rel(stance, Face(tuple(e["cell"]), Direction.PZ)) in moves.pick, e
        elif e["event"] in ("placed", "handed-off"):
            stance, attach = Face.parse(e["stance"]), Face.parse(e["attach"])
            assert stance in stances and attach.facing_cell == tuple(e["cell"]), e
            assert attach.cell[2] < 0 or attach.cell in built, e       # set against the ground or a built cell
            assert rel(stance, attach) in moves.place, e


def assert_feeds_and_updates_are_as_assumed(result, site) -> None:
    """A feed sets its next block down only once the last one's pick has ended; every robot asks
    at least one Update per pick, from the pick stance (>= the Manhattan hops to a home block)."""
    last_taken: dict = {}
    for e in result.events:
        if e["event"] == "fed":
            assert e["t"] >= last_taken.get(tuple(e["cell"]), 0.0), e
        elif e["event"] == "picked":
            last_taken[tuple(e["cell"])] = e["t"]
    for x in result.robots:
        asked = sum(min(sum(abs(a - b) for a, b in zip(Face.parse(e["stance"]).cell, h)) for h in site.homes)
                    for e in result.events if e["event"] == "picked" and e["robot"] == x["id"])
        assert x["Update"] >= 2 * 0.5 * asked - 1e-6


RUNS = [("plane", structures.plane(4, 3)), ("stairs", structures.stairs(3, 2)),
        ("pyramid", structures.pyramid(6, 2))]


@pytest.mark.parametrize("robots", [1, 2, 4])
@pytest.mark.parametrize("name, structure", RUNS, ids=[n for n, _ in RUNS])
def test_no_real_run_beats_the_bound(name, structure, robots):
    site = Site.default(structure, robots)
    plan = smac_opt.plan_construction(structure, site=site)
    r = smac_opt.simulate(plan)
    assert r.success and smac_opt.replay(r.events).ok
    b = r.lower_bound
    assert b is not None and r.lower_bound_s == b.total_s <= r.makespan_s
    assert b.robots == robots and b.blocks == len(structure.cells)
    assert_the_relaxation_holds(r, site, MoveSet.of_geometry(), structure.cells)
    assert_feeds_and_updates_are_as_assumed(r, site)
    # (a) bounds the robots' time gripping, stepping and querying the home block
    done = sum(x["busy_s"] + x["Update"] for x in r.robots)
    assert done >= b.work_s * robots - 1e-6
    for x in r.robots:
        assert 0.0 <= x["busy_fraction"] <= 1.0 and x["busy_s"] <= r.makespan_s + 1e-6
        assert x["busy_s"] <= r.makespan_s - x["Wait"] + 1e-6     # waiting is never busy
    d = r.to_dict()
    assert d["lower_bound"] == b.to_dict() and d["ratio_to_lower_bound"] == r.makespan_s / b.total_s


def test_a_pyramid_fed_from_every_side_does_not_beat_its_bound():
    s = structures.pyramid()
    site = Site.default(s, 4, feeds=feed_layout("sides", s))
    r = smac_opt.simulate(smac_opt.plan_construction(s, site=site))
    assert r.success and smac_opt.replay(r.events).ok
    assert r.lower_bound.feeds == 4 and r.lower_bound_s <= r.makespan_s
    assert_the_relaxation_holds(r, site, MoveSet.of_geometry(), s.cells)


def test_a_single_block_run_is_as_fast_as_the_bound():
    # one robot beside the feed: Update 3 s (3 floor hops to the home block and back, 0.5 s each),
    # pick 30 s, Update 3 s from the same face, place 30 s: 66 s, the makespan itself
    s = structures.plane(1, 1)
    site = Site.default(s, 1)
    assert site.robot_starts == (Face.parse("1,0,-1,+z"),) and site.homes == ((-1, -1, -1),)
    r = smac_opt.simulate(smac_opt.plan_construction(s, site=site))
    assert r.success and r.makespan_s == 66.0 == r.lower_bound_s and r.lower_bound.binding == "feed"


# ---- (3) each part reacts to its input ----------------------------------------------------------------

def test_more_feeds_lower_the_feed_part():
    s = structures.pyramid()
    one = lower_bound(s.cells, Site.default(s, 8))
    four = lower_bound(s.cells, Site.default(s, 8, feeds=feed_layout("sides", s)))
    assert four.feed_s < one.feed_s / 3 and one.binding == "feed"
    # one feed: every block is picked there one at a time, 30 s each
    assert one.feed_s >= len(s.cells) * 30.0


def test_more_robots_lower_the_work_part():
    s = structures.pyramid(6, 2)
    work = [lower_bound(s.cells, Site.default(s, n)).work_s for n in (1, 2, 4)]
    assert work[0] > work[1] > work[2] and work[0] > 3.5 * work[2]   # shared, less the walks back a robot may skip
    # one robot also needs a placement between two picks at the feed
    solo, pair = (lower_bound(s.cells, Site.default(s, n)).feed_s for n in (1, 2))
    assert solo > 1.9 * pair


def test_a_taller_structure_has_a_longer_critical_path():
    short, tall = structures.tower(2, 3), structures.tower(2, 8)
    paths = [lower_bound(t.cells, Site.default(t, 8)).critical_path_s for t in (short, tall)]
    assert paths[1] >= paths[0] + 5 * 30.0          # five more layers, one placement (30 s) each at least


def test_a_slow_operator_raises_the_feed_part():
    s = structures.plane(3, 3)
    site = Site.default(s, 4)
    slow = lower_bound(s.cells, site, config=SimConfig(feed_interval_s=1000.0))
    assert slow.binding == "feed" and slow.feed_s >= 9 * 1000.0
    assert slow.feed_s > lower_bound(s.cells, site).feed_s + 8 * 900.0


def test_the_new_bound_is_never_below_the_old_one():
    for s in (structures.plane(3, 3), structures.pyramid(6, 2)):
        for n in (1, 3):
            for interval in (0.0, 500.0):
                c = SimConfig(feed_interval_s=interval)
                new = lower_bound(s.cells, Site.default(s, n), config=c)
                old = lower_bound_s(len(s.cells), n, engage_s=c.engage_s, disengage_s=c.disengage_s,
                                    feed_interval_s=interval)
                assert new.total_s >= old


def test_the_bound_is_a_small_frozen_record():
    b = lower_bound(structures.plane(2, 2).cells, Site.default(structures.plane(2, 2), 2))
    assert isinstance(b, LowerBound) and b.total_s == max(b.work_s, b.feed_s, b.critical_path_s)
    assert set(b.to_dict()) == {"total_s", "binding", "work_s", "feed_s", "critical_path_s", "blocks", "robots",
                                "feeds"}
    with pytest.raises(dataclasses.FrozenInstanceError):
        b.work_s = 0.0  # type: ignore[misc]


@settings(max_examples=30, deadline=None)
@given(st.lists(st.integers(-(2**40), 2**40), max_size=60))
def test_the_sort_based_unique_is_numpys(values):
    keys = np.array(values, dtype=np.int64)
    assert np.array_equal(_unique(keys), np.unique(keys))
