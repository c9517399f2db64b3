"""A robot stopping while it carries a block, and a relay of a brigade stopping between hand-offs.

An 8x8 plane with 4 robots (site seed 0) is the smallest plan found where blocks cross a relay: a
robot picks a block another robot handed off and hands it off again. The stop fault takes effect at
the robot's next task boundary (`smac_opt.sim.executor`), so a stop asked for during the relay's pick
leaves it holding the relayed block (the operator takes it and feeds it again), and one asked for
during its carrying walk leaves it empty-handed after the hand-off. Each run must complete, or fail
with a named reason; its log must replay clean (`replay`: the block the robot held is accounted for,
fed again and set into the structure, none lost or placed twice).
"""

from __future__ import annotations

from collections import Counter
from functools import lru_cache

import pytest

from smac_opt import structures
from smac_opt.planning import plan_construction
from smac_opt.sim import Faults, replay, simulate
from smac_opt.site import Site

STRUCTURE = structures.plane(8, 8)


@lru_cache(maxsize=None)
def brigade():
    """The plan, its fault-free run, and its relays: (the relay's pick from a hand-off cell, the
    hand-off it then makes), in log order."""
    plan = plan_construction(STRUCTURE, site=Site.default(STRUCTURE, 4))
    free = simulate(plan)
    feeds = {tuple(f) for f in plan.site.feeds}
    relays = []
    for i, e in enumerate(free.events):
        if e["event"] == "picked" and tuple(e["cell"][:2]) not in feeds:
            then = next(x for x in free.events[i + 1:] if x["robot"] == e["robot"]
                        and x["event"] in ("placed", "handed-off"))
            if then["event"] == "handed-off":
                relays.append((e, then))
    return plan, free, relays


def stopped_run(at: float, robot: int):
    plan, free, _ = brigade()
    r = simulate(plan, faults=Faults(robot_stops=((robot, at),)))
    report = replay(r.events)
    assert report.ok, report.first()
    (stop,) = [e for e in r.events if e["event"] == "robot-stopped"]
    assert stop["robot"] == robot and stop["t"] >= at and stop["reassigned_to"] not in (None, robot)
    # every blueprint cell placed exactly once, by the log alone
    placed = Counter(tuple(e["cell"]) for e in r.events if e["event"] == "placed")
    assert set(placed) == set(STRUCTURE.cells) and set(placed.values()) == {1}
    assert not [e for e in r.events if e["robot"] == robot and e["t"] > stop["t"]]   # it never acts again
    return r, stop


def test_the_plan_has_relays():
    _, free, relays = brigade()
    assert len(relays) >= 6 and free.success


def test_a_relay_stopped_holding_a_relayed_block_completes_and_the_block_is_fed_again():
    _, free, relays = brigade()
    pick, _ = relays[0]
    r, stop = stopped_run((pick["start"] + pick["t"]) / 2, pick["robot"])
    assert r.success, r.failure
    held = pick["block"]
    assert stop["recovered"] == held                    # it held the relayed block when lifted off
    later = r.events[r.events.index(stop):]
    fed = next(e for e in later if e["event"] == "fed" and e["block"] == held)
    final = [e for e in later if e["event"] == "placed" and e["block"] == held]
    assert len(final) == 1 and final[0]["t"] > fed["t"]     # fed again, then set into the structure
    assert r.makespan_s > free.makespan_s


def test_a_relay_stopped_between_hand_offs_completes():
    _, free, relays = brigade()
    pick, handoff = relays[0]
    at = (pick["t"] + handoff["start"]) / 2                  # during its carrying walk
    r, stop = stopped_run(at, pick["robot"])
    assert r.success, r.failure
    assert stop["recovered"] is None and stop["t"] >= handoff["t"]   # it stopped after the hand-off
    # the block it left goes on along the brigade: another robot picks it where it was left
    left = next(e for e in r.events if e["event"] == "handed-off" and e["block"] == pick["block"]
                and e["robot"] == pick["robot"])
    taken = next(e for e in r.events if e["event"] == "picked" and e["block"] == pick["block"] and e["t"] > left["t"])
    assert taken["cell"] == left["cell"] and taken["robot"] != pick["robot"]


def test_a_relay_stopped_holding_a_block_later_in_the_build_completes():
    _, _, relays = brigade()
    pick, _ = relays[5]
    # the re-fed block lies at the feed, the heir waits for the feed stance, and the robot standing
    # there waits for the next block, which cannot be fed: that robot takes the re-fed one instead
    r, _ = stopped_run((pick["start"] + pick["t"]) / 2, pick["robot"])
    assert any(e["event"] == "took-instead" for e in r.events)

def test_a_stop_that_leaves_robots_waiting_for_each_other_at_rest_completes():
    # robot 1 stops at 7,712 s (a relayed pick): the robots left wait for each other with nothing
    # else to happen; a waiting robot takes the block lying where it waits instead of its own
    r, _ = stopped_run(7712.0, 1)
    assert r.success and any(e["event"] == "took-instead" for e in r.events)


def test_an_heir_holding_a_block_it_may_not_set_yet_hands_it_back_first(blueprint_dir):
    # bed, 2 robots, robot 0 stops a third of the way in. Robot 1 holds block 97 for a hand-off
    # cell that robot 0 was still to empty (task 252, now robot 1's own): it hands 97 back to the
    # operator, is fed it again, and picks it once 252 is done (before: a deadlock at 96/222)
    from smac_opt.formats import read_npy

    bed = read_npy(blueprint_dir / "bed.npy", up_axis=2)
    plan = plan_construction(bed, site=Site.default(bed, 2), divisions="graph", name="bed")
    free = simulate(plan)
    r = simulate(plan, faults=Faults(robot_stops=((0, free.makespan_s / 3),)))
    assert r.success, r.failure
    report = replay(r.events)
    assert report.ok and report.placed == len(bed) == 222, report.first()
    (queued,) = [e for e in r.events if e["event"] == "set-down-queued"]
    back = next(e for e in r.events if e["event"] == "returned" and e["block"] == queued["block"])
    assert back.get("again") and back["robot"] == queued["robot"] == 1
    # fed twice, the second time after it was handed back, then picked from the feed again
    fed = [e for e in r.events if e["event"] == "fed" and e["block"] == queued["block"]]
    picks = [e for e in r.events if e["event"] == "picked" and e["block"] == queued["block"]]
    assert len(fed) == 2 and fed[1]["t"] >= back["t"] and picks[-1]["t"] > fed[1]["t"]
    assert picks[-1]["cell"] == fed[1]["cell"]
