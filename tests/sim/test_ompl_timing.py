"""Simulations with ``timing="ompl"``: each step is charged its planned, time-parameterized motion plus
the gripper, the log replays clean, and the clock differs from the paper's flat 40 s a step.

The smallest build that exercises it: a 3x1 plane with one robot has two walks of two steps each,
one step from a free foot (after a pick or a place: engage only) and one from a docked foot (engage
and disengage); a 2x1 plane has a single step, from a free foot.
"""

from __future__ import annotations

import numpy as np
import pytest

from smac_opt import structures
from smac_opt.kinematics.docking import Foot
from smac_opt.lattice import Face
from smac_opt.navigation.timing import PAPER_JOINT_SPEED
from smac_opt.navigation.worksite import Worksite
from smac_opt.planning import plan_construction
from smac_opt.sim import SimConfig, replay, simulate
from smac_opt.site import Site

ENGAGE_S, DISENGAGE_S = 20.0, 10.0
"""The gripper's average engage and disengage (paper §V-B)."""
LOG_TOL_S = 1e-5
"""s: the log rounds times to 1 us; a duration is a difference of two rounded times."""


def _walks_again(events, floor):
    """Each walk of a lone robot's log, planned again on a fresh `Worksite` that follows the log's
    blocks (fed, picked, placed, handed off): (the logged steps, the fresh `Navigation`)."""
    work = Worksite(floor, seed=0, max_expansions=20_000)   # the executor's settings, SimConfig seed 0
    walk, out = [], []
    for e in events[1:]:
        kind = e["event"]
        if kind in ("fed", "handed-off"):
            work.add(tuple(e["cell"]), loose=True, block=e["block"])
        elif kind == "picked":
            work.take(tuple(e["cell"]))
        elif kind == "placed":
            work.add(tuple(e["cell"]))
        elif kind == "step":
            walk.append(e)
        elif kind == "moved" and walk:
            first = walk[0]
            nav = work.walk(Face.parse(first["anchor"]), Face.parse(e["to"]), start_foot=Foot(first["anchor_foot"]),
                            carry_foot=None if first["carry_foot"] is None else Foot(first["carry_foot"]),
                            start_source=None if first["from"] is None else Face.parse(first["from"]), motions=True)
            out.append((walk, nav))
            walk = []
    return out


def test_ompl_steps_are_the_planned_motions_plus_the_gripper_and_differ_from_the_paper_clock():
    plan = plan_construction(structures.plane(3, 1), site=Site.default(structures.plane(3, 1), 1))
    r = simulate(plan, config=SimConfig(timing="ompl"))
    report = replay(r.events)                 # the independent checker, in its ompl mode
    assert report.ok and report.placed == 3, report.first()
    assert r.events[0]["timing"]["mode"] == "ompl"
    steps = [e for e in r.events if e["event"] == "step"]
    assert len(steps) == 4 and {e["from"] is None for e in steps} == {True, False}   # both kinds of step
    walks = _walks_again(r.events, plan.site.floor)
    assert sum(len(w) for w, _ in walks) == len(steps)
    for logged, nav in walks:
        assert [e["to"] for e in logged] == [str(s.target) for s in nav.path.steps]
        for e, step, motion in zip(logged, nav.path.steps, nav.motions):
            gripper = ENGAGE_S + (DISENGAGE_S if e["from"] is not None else 0.0)
            # the executor charges the navigator's timed motion plus the gripper, nothing else
            assert e["t"] - e["start"] == pytest.approx(motion.trajectory.duration + gripper, abs=LOG_TOL_S), e
            # and that motion obeys the paper's 30 deg/s joint speed (§III-B): no joint path can be
            # run faster than its largest joint excursion at full speed, segment by segment (closed
            # form, independent of the OSQP timing); 1 % slack for OSQP's tolerance (eps 1e-5)
            q = motion.trajectory.q
            fastest = float(np.sum(np.max(np.abs(np.diff(q, axis=0)), axis=1))) / PAPER_JOINT_SPEED
            assert 0.0 < fastest <= motion.trajectory.duration * 1.01, (fastest, motion.trajectory.duration)
    lifts = [e["t"] - e["start"] for e in r.events if e["event"] == "lifted"]
    assert lifts and lifts == pytest.approx([DISENGAGE_S] * len(lifts), abs=LOG_TOL_S)
    # not the paper's clock: 40 s a step (30 s from a free foot, §V-B) is not what is charged
    paper = simulate(plan)
    assert [e["to"] for e in paper.events if e["event"] == "step"] == [e["to"] for e in steps]  # same walks
    assert all(abs((e["t"] - e["start"]) - (40.0 if e["from"] else 30.0)) > 0.1 for e in steps)
    assert r.makespan_s != pytest.approx(paper.makespan_s, abs=1.0)


def test_ompl_steps_charge_the_gripper_times_of_the_config():
    # the navigator's own 20 s / 10 s were charged whatever SimConfig said, and the replay, which
    # reads the config from the log's header, found every step of a slower gripper too short
    s = structures.plane(2, 1)
    plan = plan_construction(s, site=Site.default(s, 1))
    config = SimConfig(timing="ompl", step_s=60.0, engage_s=35.0, disengage_s=15.0)
    r = simulate(plan, config=config)
    report = replay(r.events)
    assert r.success and report.ok, report.first()
    walks = _walks_again(r.events, plan.site.floor)
    assert walks
    for logged, nav in walks:
        for e, motion in zip(logged, nav.motions):
            gripper = 35.0 + (15.0 if e["from"] is not None else 0.0)
            assert e["t"] - e["start"] == pytest.approx(motion.trajectory.duration + gripper, abs=LOG_TOL_S), e
