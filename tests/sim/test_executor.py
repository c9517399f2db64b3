"""The executor: exact traces on tiny builds, seeds, faults with every invariant, deadlock reports."""

from __future__ import annotations

import dataclasses
from collections import Counter

import pytest

from smac_opt import structures
from smac_opt.errors import InvalidInputError, NoPathError
from smac_opt.lattice import Face
from smac_opt.navigation import FaceGraph, FaceStar
from smac_opt.planning import plan_construction
from smac_opt.sim import Faults, SimConfig, Simulation, replay, simulate
from smac_opt.sim.ledger import Whereabouts
from smac_opt.site import Site

from sim.eventlog import PAPER_HOP_S, action_seconds, idle_gaps

ENGAGE_S, DISENGAGE_S = 20.0, 10.0
"""The gripper's average engage and disengage (paper §V-B, "Inching and gripping test")."""


def plan_for(structure, robots, seed=0):
    return plan_construction(structure, site=Site.default(structure, robots, seed=seed))


def replayed(result):
    """The run's event log replayed on its own (`replay` shares no code with the executor): it must be
    clean, and it is what the counts below are read from, not the executor's own bookkeeping.
    (tests/conftest.py replays every run too; this makes the oracle visible in the test.)"""
    report = replay(result.events)
    assert report.ok, report.first()
    return report


def test_one_block_trace_is_exact():
    plan = plan_for(structures.plane(1, 1), 1)
    (start,) = plan.site.robot_starts
    assert start == Face.parse("1,0,-1,+z") and plan.site.homes == ((-1, -1, -1),)
    r = simulate(plan)
    # the log starts with the site; Update: query + reply over 3 floor hops to the home block at
    # 0.5 s each = 3 s; pick and place from the start face: one 20 s engage and one 10 s disengage each
    assert r.events[0]["event"] == "site" and r.events[0]["blueprint"] == [[0, 0, 0]]
    assert [(e["t"], e["event"]) for e in r.events[1:]] == [(0.0, "fed"), (33.0, "picked"), (66.0, "placed"),
                                                            (66.0, "done")]
    picked, placed = r.events[2], r.events[3]
    assert (picked["start"], picked["cell"], picked["stance"], picked["foot"]) == (3.0, [-1, -1, 0], "1,0,-1,+z", 2)
    assert (placed["start"], placed["attach"], placed["foot"]) == (36.0, "0,0,-1,+z", 2)
    assert r.robots[0]["Update"] == 6.0 and r.robots[0]["Build"] == 60.0 and r.makespan_s == 66.0
    assert r.success and r.lower_bound_s == 66.0  # the feed-aware bound (`sim.bounds`) is this run: tight
    assert replayed(r).placed == 1


def test_steps_are_timed_by_the_paper_and_walks_end_on_one_foot():
    s = structures.plane(3, 1)
    r = simulate(plan_for(s, 1))
    steps = [e for e in r.events if e["event"] == "step"]
    assert steps and r.steps == len(steps)
    for e in steps:  # 40 s a step; 30 s when the moving foot starts free (nothing to disengage)
        assert e["t"] - e["start"] == (30.0 if e["from"] is None else 40.0), e
    lifts = [e for e in r.events if e["event"] == "lifted"]
    walks = [e for e in r.events if e["event"] == "moved"]
    assert len(lifts) == len(walks) > 0 and all(e["t"] - e["start"] == 10.0 for e in lifts)
    # the first walk happens before anything is built: Face* on the bare floor, checked independently
    first = walks[0]
    path = FaceStar(FaceGraph(None, plan_for(s, 1).site.floor)).path(plan_for(s, 1).site.robot_starts[0],
                                                                      Face.parse(first["to"]))
    assert first["steps"] == path.inching
    # every pick and place lasts one engage and one disengage (paper §V-B)
    work = [e for e in r.events if e["event"] in ("picked", "placed")]
    assert len(work) == 2 * 3 and all(e["t"] - e["start"] == ENGAGE_S + DISENGAGE_S for e in work)
    # the executor books Move and Build itself; the log's action times, added up here, must agree
    # (to 1e-6 s per action: the log rounds times to 1 us)
    robot = r.robots[0]
    assert robot["Move"] + robot["Build"] == pytest.approx(action_seconds(r.events, 0), abs=1e-6 * r.steps * 3)
    assert replayed(r).steps == r.steps


def test_carrying_walks_end_with_the_empty_foot_anchored():
    # the issue: with one robot, 155 of 293 carrying walks had an odd number of steps and ended
    # with the block docked on the stance, yet the robot placed from there
    r = simulate(plan_for(structures.pyramid(base=6, steps=2), 1))
    carrying = [e for e in r.events if e["event"] == "step" and e["carrying"] is not None]
    assert carrying and r.success
    assert replayed(r).placed == len(structures.pyramid(base=6, steps=2))
    walks: dict = {}
    for e in carrying:
        walks.setdefault(e["carrying"], []).append(e)
    for block, steps in walks.items():
        placed = next(e for e in r.events if e["event"] in ("placed", "handed-off") and e["block"] == block
                      and e["t"] > steps[-1]["t"])
        assert placed["foot"] == steps[0]["carry_foot"] != steps[-1]["foot"]  # the last step moved the empty foot


def test_a_lone_robots_update_time_is_the_papers_hop_model_recomputed_from_the_log():
    """A lone robot never waits, so it is idle only while it updates, once per task: a query to the
    home block and its reply, 0.5 s a hop (paper §V-B) over the blocks standing then. The hops are
    counted here by a breadth-first search over the floor and the blocks the log has placed so far."""
    plan = plan_for(structures.pyramid(base=4, steps=2, floor=False), 1)
    r = simulate(plan)
    assert replayed(r).placed == 16 + 4
    (robot,) = r.robots
    gaps = idle_gaps(r.events)
    assert len(gaps) == len(plan.tasks())           # one Update per task, none anchored on the home block
    for seconds, hops in gaps:
        assert seconds == pytest.approx(2 * hops * PAPER_HOP_S, abs=1e-6), (seconds, hops)
    assert robot["Wait"] == 0.0
    assert robot["Update"] == pytest.approx(sum(g for g, _ in gaps), abs=1e-6 * len(gaps))
    # the rest of its time is the log's actions: walking, lifting, picking and placing
    busy = robot["Move"] + robot["Build"] + robot["Ferry"]
    assert busy == pytest.approx(action_seconds(r.events, 0), abs=1e-6 * len(r.events))
    done = next(e["t"] for e in r.events if e["event"] == "done")
    assert r.makespan_s == done == pytest.approx(busy + robot["Update"])


def test_same_seed_same_log_other_seed_differs():
    s = structures.plane(5, 5)
    faults = Faults(step_failure=0.2, message_loss=0.1)
    a = simulate(plan_for(s, 2, seed=1), config=SimConfig(seed=1), faults=faults)
    b = simulate(plan_for(s, 2, seed=1), config=SimConfig(seed=1), faults=faults)
    c = simulate(plan_for(s, 2, seed=1), config=SimConfig(seed=2), faults=faults)
    assert a.events == b.events
    assert a.events != c.events
    assert replayed(a).placed == replayed(c).placed == 25
    assert sum(r["failed_steps"] for r in a.robots) > 0


def faces_never_shared(result, starts) -> bool:
    where = dict(enumerate(starts))
    for e in result.events:
        if e["event"] in ("step", "moved"):          # the face a robot is anchored on after each step
            where[e["robot"]] = e["to"]
            standing = list(where.values())
            if len(standing) != len(set(standing)):
                return False
        if e["event"] == "robot-stopped":
            where.pop(e["robot"])
    return True


def test_faults_are_recovered_and_invariants_hold():
    s = structures.plane(6, 6)
    plan = plan_for(s, 3)
    # the floor is made of smart blocks too: one of them fails early
    spec = Faults.parse("step=0.2,loss=0.05,robot=2@1500,block=0:-1:-1@100")
    r = simulate(plan, faults=spec)
    assert r.success and not r.violations
    assert replayed(r).placed == len(s)
    placed = Counter(tuple(e["cell"]) for e in r.events if e["event"] == "placed")
    assert set(placed) == set(s.cells) and set(placed.values()) == {1}  # none lost, none twice
    assert faces_never_shared(r, [str(f) for f in plan.site.robot_starts])
    stopped = [e for e in r.events if e["event"] == "robot-stopped"]
    assert len(stopped) == 1 and r.robots[2]["stopped"]
    offline = next(e for e in r.events if e["event"] == "block-offline")
    found = next(e for e in r.events if e["event"] == "block-failure-detected")
    # a neighbour polls every 10 s and waits 2 s for the answer
    assert 2.0 <= found["t"] - offline["t"] <= 12.0 and found["by"]
    # a floor block cannot be replaced: it is reported, and messages route around it
    kept = [e for e in r.events if e["event"] == "failed-block-kept"]
    assert [(k["cell"], k["why"]) for k in kept] == [([0, -1, -1], "a floor block")]
    assert not any(e["event"] in ("replacement-queued", "removed") for e in r.events)


def test_a_deadlock_is_reported_with_what_each_robot_waits_for():
    plan = plan_for(structures.tower(1, 2), 1)
    sim = Simulation(plan)
    robot = sim.robots[0]
    # drop the pick and place of the bottom block: its layer is never complete, so the top block's
    # round never starts (and the operator never sees block 0 picked up, so block 1 is never fed)
    robot.tasks = [t for t in robot.tasks if t.block != 0]
    r = sim.run()
    assert not r.success and r.blocks_placed == 0
    assert r.failure == "deadlock: robot 0 at task 2 waits for round built 0"


def test_fault_specs_are_checked():
    assert Faults.parse("robot=1@600,block=3:4:0@900") == Faults(0.0, 0.0, ((1, 600.0),), (((3, 4, 0), 900.0),))
    for bad in ("step=2", "wind=3", "robot=one@3", "block=1:2@5"):
        with pytest.raises(InvalidInputError):
            Faults.parse(bad)
    with pytest.raises(InvalidInputError, match="unknown timing"):
        SimConfig(timing="fast")


def test_a_slow_operator_sets_the_pace():
    plan = plan_for(structures.plane(2, 2), 2)
    r = simulate(plan, config=SimConfig(feed_interval_s=1000.0))
    fed = [e["t"] for e in r.events if e["event"] == "fed"]
    assert fed == [1000.0 * (k + 1) for k in range(4)]  # one block every 1000 s, the first after 1000 s
    assert r.lower_bound_s == 4061.0 and r.success  # the 4th block, fed at 4000: pick, Update, place
    assert replayed(r).makespan_s == r.makespan_s
    assert 4000.0 < r.makespan_s < 4000.0 + 1000.0  # the last block is placed soon after it is fed


@pytest.mark.parametrize("robots, seed, margin", [(8, 0, 1), (6, 0, 2)])
def test_rounds_wait_for_the_round_below(robots, seed, margin):
    # without the round barrier a robot with no layer-0 work parked on a face a layer-0 hand-off
    # needed (deadlock), or a layer-1 block covered a layer-0 stance
    s = structures.pyramid()           # the paper's 316 blocks (§V)
    plan = plan_construction(s, site=Site.default(s, robots, seed=seed, margin=margin))
    r = simulate(plan, config=SimConfig(seed=seed))
    assert r.success, r.failure
    assert replayed(r).placed == 316
    placed = {tuple(e["cell"]): e["t"] for e in r.events if e["event"] == "placed"}
    for z in range(1, 5):  # bottom-up: no block of a layer before the layer below is complete
        assert min(t for c, t in placed.items() if c[2] == z) >= max(t for c, t in placed.items() if c[2] == z - 1)


def test_the_bed_blueprint_is_built_by_four_robots(blueprint_dir):
    from smac_opt.formats import read_npy

    bed = read_npy(blueprint_dir / "bed.npy", up_axis=2)
    r = simulate(plan_construction(bed, site=Site.default(bed, 4), divisions="graph"))
    assert r.success and not r.violations, r.failure
    assert replayed(r).placed == len(bed) == 222   # 222: the manifest's block count for bed.npy


def test_a_broken_invariant_ends_the_run_naming_it():
    plan = plan_for(structures.plane(2, 1), 1)
    sim = Simulation(plan)
    target = next(t.cell for t in sim.tasks if t.kind == "place")
    sim.ledger.placed[target] = 99          # someone else's block is already in the first target cell
    sim.ledger.where[99] = Whereabouts("placed", target)
    r = sim.run()
    assert not r.success and r.blocks_placed == 0
    assert f"sets a block into {list(target)}, where block 99 is placed" in r.failure


def test_work_is_never_done_out_of_reach():
    # the issue: tasks marked out of reach were carried out from 3.16 L away. Here the plan is
    # tampered so the pick's stance is out of reach: the robot goes there, finds the grip fails
    # and picks from the nearest stance the IK and collision model accept instead
    plan = plan_for(structures.plane(1, 1), 1)
    sim = Simulation(plan)
    robot = sim.robots[0]
    # (1, 1) is 2.83 cells across from the fed block at (-1, -1); its top face is 1 up: the ankles
    # would be 3.2 cells apart, beyond B + C = 3.01 cells
    far = Face.parse("1,1,-1,+z")
    robot.tasks[0] = dataclasses.replace(robot.tasks[0], stance=far)
    r = sim.run()
    assert r.success
    assert replayed(r).placed == 1
    regrip = next(e for e in r.events if e["event"] == "regrip")
    picked = next(e for e in r.events if e["event"] == "picked")
    assert regrip["planned"] == str(far) and picked["stance"] == regrip["stance"] != str(far)


@pytest.mark.parametrize("structure, robots, stop", [("pyramid", 4, "robot=1@600"), ("pyramid", 4, "robot=0@40000"),
                                                     ("plane", 2, "robot=1@3000")])
def test_a_stopped_robot_is_replaced_and_the_build_completes(structure, robots, stop):
    # the issue: each of these deadlocked (orphaned tasks went behind the heir's later-round tasks)
    s = structures.get(structure)
    faults = Faults.parse(stop)
    r = simulate(plan_for(s, robots), faults=faults)
    assert r.success, r.failure
    assert replayed(r).placed == len(s)
    (rid, at), = faults.robot_stops
    stopped = next(e for e in r.events if e["event"] == "robot-stopped")
    assert stopped["robot"] == rid and stopped["t"] >= at and stopped["tasks"] > 0
    assert not [e for e in r.events if e["robot"] == rid and e["t"] > stopped["t"] and e["event"] != "done"]
    heir = stopped["reassigned_to"]
    assert any(e["robot"] == heir and e["event"] == "placed" and e["t"] > stopped["t"] for e in r.events)
    if structure == "pyramid":  # blocks cross two or more hand-offs, each picked where it was left
        handed = Counter(e["block"] for e in r.events if e["event"] == "handed-off")
        assert max(handed.values()) >= 2


def test_a_robot_holding_a_block_sets_it_down_before_merged_earlier_work():
    # tasks merged in from a stopped robot can come before the carried block's placement in plan
    # order; picking one of them first would take a second block into a full gripper
    plan = plan_for(structures.plane(2, 1), 1)
    pick, place = plan.tasks()[:2]
    sim = Simulation(plan)
    robot = sim.robots[0]
    robot.carrying = place.block
    robot.tasks = [dataclasses.replace(pick, seq=0, block=7), dataclasses.replace(place, seq=5)]
    assert sim._next_task(robot) == 1
    robot.carrying = None
    assert sim._next_task(robot) == 0
    # a pick of a block handed back waits for the task it was handed back for, while that is queued
    sim._held_until[0] = 5
    assert sim._next_task(robot) == 1


def test_bed_with_faults_and_a_robot_stopped_mid_run(blueprint_dir):
    # found by benchmarks: the heir of a stopped robot picked a merged block with a full gripper
    from smac_opt.formats import read_npy

    bed = read_npy(blueprint_dir / "bed.npy", up_axis=2)
    plan = plan_construction(bed, site=Site.default(bed, 2), divisions="graph")
    free = simulate(plan)
    r = simulate(plan, faults=Faults(0.2, 0.05, ((0, free.makespan_s / 3),)))
    assert r.success, r.failure
    assert replayed(r).placed == 222


def test_a_robot_stopped_holding_a_block_hands_it_to_the_operator_who_feeds_it_first():
    plan = plan_for(structures.plane(6, 6), 3)
    free = simulate(plan)
    pick = [e for e in free.events if e["event"] == "picked" and e["robot"] == 2][3]
    # the stop comes during a pick: at the end of that task the robot holds the block
    r = simulate(plan, faults=Faults(robot_stops=((2, (pick["start"] + pick["t"]) / 2),)))
    assert r.success, r.failure
    (stop,) = [e for e in r.events if e["event"] == "robot-stopped"]
    held = stop["recovered"]
    assert held == pick["block"] and stop["reassigned_to"] is not None
    later = r.events[r.events.index(stop):]
    fed = [e["block"] for e in later if e["event"] == "fed"]
    unfed = [e["block"] for e in later if e["event"] == "unfed"]
    # the block lying at the feed was taken back so the recovered one goes first, in plan order
    assert len(unfed) == 1 and unfed[0] > held and fed[:2] == [held, unfed[0]]
    picked = [e for e in later if e["event"] == "picked" and e["block"] == held]
    assert [e["robot"] for e in picked] == [stop["reassigned_to"]]
    placed = Counter(e["block"] for e in r.events if e["event"] == "placed")
    assert set(placed.values()) == {1} and len(placed) == 36          # none lost, none twice
    assert r.makespan_s > free.makespan_s
    # the replay knows the operator's moves; a log that hides them is caught
    assert replayed(r).placed == 36
    hidden = [{k: v for k, v in e.items() if k != "recovered"} for e in r.events]
    assert "lifted off holding block" in replay(hidden).first()
    refeed = next(e for e in later if e["event"] == "fed" and e["block"] == held)
    assert "but the operator has it" in replay([e for e in r.events if e is not refeed]).first()


def test_a_walk_broken_off_with_both_feet_docked_goes_on_from_the_trailing_foot():
    """Mid-walk, foot 1 is anchored on (0, 1) and foot 2 docked on (2, 1); other feet (stand-ins)
    take every floor face within 3.5 cells of (0, 1) but those two, so no step lifts foot 2. The
    walk to (7, 1) then goes on anchored on foot 2: its first step moves foot 1 off (0, 1)."""
    from smac_opt.kinematics.docking import Foot

    s = structures.plane(8, 3)
    sim = Simulation(plan_for(s, 1))
    r = sim.robots[0]
    anchor, trailing, goal = Face.parse("0,1,-1,+z"), Face.parse("2,1,-1,+z"), Face.parse("7,1,-1,+z")
    del sim.docked[r.face]
    r.face, r.foot, r.trailing = anchor, Foot.ONE, trailing
    sim.docked[anchor] = sim.docked[trailing] = r.id
    for x, y in sim.plan.site.floor.columns():
        f = Face((x, y, -1), anchor.direction)
        if f not in (anchor, trailing) and x * x + (y - 1) ** 2 <= 3.5 ** 2:
            sim.docked[f] = 99
    arrived = []

    def walk():
        arrived.append((yield from sim._walk_to(r, goal)))

    sim.env.process(walk())
    sim.env.run(until=10_000)
    steps = [e for e in sim.events if e["event"] == "step"]
    assert arrived == [True] and r.face == goal
    assert (steps[0]["anchor"], steps[0]["anchor_foot"], steps[0]["from"]) == (str(trailing), 2, str(anchor))


def test_waiting_for_robots_at_work_to_clear_the_way_uses_no_retry():
    """Robot 0 on (0, 1) is walled in by robot 1's feet (stand-ins on every floor face within
    3.5 cells): no walk to (7, 1) now, but one without them. While robot 1 is at work, waiting for
    it is no failed attempt (sofa x4 with faults ran out of retries so, with a route through a
    corridor other robots kept crossing); once robot 1 is done it is one (`_clear_route` asks it
    to step off)."""
    s = structures.plane(8, 3)
    sim = Simulation(plan_for(s, 2))
    r, other = sim.robots
    here, goal = Face.parse("0,1,-1,+z"), Face.parse("7,1,-1,+z")
    sim.docked = {here: r.id}
    r.face = here
    for x, y in sim.plan.site.floor.columns():
        f = Face((x, y, -1), here.direction)
        if f != here and x * x + (y - 1) ** 2 <= 3.5 ** 2:
            sim.docked[f] = other.id
    with pytest.raises(NoPathError):
        sim.work.walk(here, goal, occupied=sim._others(r))
    assert sim._busy_in_the_way(r, goal)
    other.done = True
    assert not sim._busy_in_the_way(r, goal)
