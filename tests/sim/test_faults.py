"""Fault scenarios complete with every block accounted for (issue "Hardening", item 3).

Pyramid-316 with 4 robots under all the faults at once, and each fault on its own on a smaller
plan. The oracle is the replay of each run's event log (tests/conftest.py replays every run),
plus counts read from the log: offline blocks detected and each one replaced or kept with a
reason, the stopped robot's block fed again.
"""

from __future__ import annotations

from collections import Counter
from functools import lru_cache

import numpy as np
import pytest

from smac_opt import structures
from smac_opt.errors import InvalidInputError
from smac_opt.planning import plan_construction
from smac_opt.sim import Faults, SimConfig, replay, simulate
from smac_opt.site import Site

from sim.eventlog import PAPER_HOP_S, idle_gaps


@lru_cache(maxsize=None)
def planned(name: str, robots: int):
    s = structures.get(name)
    plan = plan_construction(s, site=Site.default(s, robots), divisions="graph", name=name)
    return s, plan, simulate(plan)


def stop_while_carrying(free, robot: int) -> Faults:
    """Robot ``robot`` stops in the middle of a pick a third of the way in: it holds that block."""
    picks = [e for e in free.events if e["event"] == "picked" and e["robot"] == robot]
    pick = picks[len(picks) // 3]
    return Faults(robot_stops=((robot, (pick["start"] + pick["t"]) / 2),))


def offline(structure, free, fraction: float, seed: int) -> Faults:
    placed = {tuple(e["cell"]): e["t"] for e in free.events if e["event"] == "placed"}
    return Faults().with_offline(structure.cells, fraction, free.makespan_s, np.random.default_rng(seed), placed)


def count(result, name: str) -> int:
    return sum(1 for e in result.events if e["event"] == name)


def every_block_once(result, structure) -> bool:
    """Every cell placed once, and once more for each time its (failed) block was taken out."""
    placed = Counter(tuple(e["cell"]) for e in result.events if e["event"] == "placed")
    removed = Counter(tuple(e["cell"]) for e in result.events if e["event"] == "removed")
    return set(placed) == set(structure.cells) and all(placed[c] == 1 + removed[c] for c in placed)


def replaced_or_kept(result) -> bool:
    """Each failed block found is replaced (taken out, handed to the operator, a fresh one set in)
    or kept with a reason (built upon, a floor block, or it stayed stood on)."""
    found = count(result, "block-failure-detected")
    replaced = count(result, "removed")
    return replaced == count(result, "returned") and replaced + count(result, "failed-block-kept") == found


@pytest.mark.parametrize("scenario", ["offline", "stop", "step", "loss"])
def test_each_fault_alone_is_survived(scenario):
    s, plan, free = planned("plane", 3)
    faults = {"offline": offline(s, free, 0.05, seed=1), "stop": stop_while_carrying(free, 1),
              "step": Faults(step_failure=0.2), "loss": Faults(message_loss=0.1)}[scenario]
    r = simulate(plan, faults=faults)
    assert r.success, r.failure
    assert replay(r.events).ok            # also done by tests/conftest.py for every run
    assert every_block_once(r, s)
    # each fault is seen doing what it does, and costs time (never saves it) where it acts
    if scenario == "offline":
        assert count(r, "block-offline") == count(r, "block-failure-detected") == len(faults.block_offline)
        assert replaced_or_kept(r) and count(r, "removed") >= 1
    elif scenario == "stop":
        (stop,) = [e for e in r.events if e["event"] == "robot-stopped"]
        assert stop["recovered"] is not None and r.makespan_s > free.makespan_s
    elif scenario == "step":
        assert sum(rb["failed_steps"] for rb in r.robots) > 0 and r.makespan_s > free.makespan_s
    else:
        assert r.makespan_s >= free.makespan_s


def test_the_pyramid_with_four_robots_survives_every_fault_at_once():
    s, plan, free = planned("pyramid", 4)
    faults = Faults(0.2, 0.1, stop_while_carrying(free, 1).robot_stops, offline(s, free, 0.05, seed=0).block_offline)
    assert len(faults.block_offline) == 16                     # 5 % of 316
    r = simulate(plan, faults=faults)
    assert r.success, r.failure
    assert replay(r.events).ok
    assert every_block_once(r, s)
    assert count(r, "block-failure-detected") == count(r, "block-offline") >= 12
    assert replaced_or_kept(r) and count(r, "removed") >= 3
    assert [e["recovered"] is not None for e in r.events if e["event"] == "robot-stopped"] == [True]
    assert free.makespan_s < r.makespan_s < 1.5 * free.makespan_s


def test_random_offline_blocks_are_seeded_and_fall_after_their_placement():
    cells = [(x, 0, 0) for x in range(40)]
    placed = {c: 100.0 * c[0] for c in cells}
    a = Faults(step_failure=0.2).with_offline(cells, 0.1, 5000.0, np.random.default_rng(3), placed)
    b = Faults(step_failure=0.2).with_offline(cells, 0.1, 5000.0, np.random.default_rng(3), placed)
    assert a == b and a.step_failure == 0.2 and len(a.block_offline) == 4
    assert len({c for c, _ in a.block_offline}) == 4
    assert all(placed[c] <= t < 5000.0 for c, t in a.block_offline)
    with pytest.raises(InvalidInputError):
        Faults().with_offline(cells, 1.5, 10.0, np.random.default_rng(0))


def _without_times(events):
    return [{k: v for k, v in e.items() if k not in ("t", "start")} for e in events]


def test_message_loss_lengthens_update_time_as_the_resend_rule_predicts():
    """Each hop of an Update's query and reply is resent until it gets through (smac_opt.sim.faults:
    "resent until confirmed"), so with loss p a hop takes Geometric(1 - p) tries of 0.5 s (paper
    §V-B): over N hops, N / (1 - p) tries on average, with variance N p / (1 - p)^2. A lone robot
    does the same work whatever the loss, and is idle only while it updates, so the lossless log
    gives N (hops counted from it, `idle_gaps`) and the lossy logs must match the prediction."""
    s = structures.plane(4, 4)
    plan = plan_construction(s, site=Site.default(s, 1))
    clean = simulate(plan)
    gaps = idle_gaps(clean.events)
    assert [g for g, _ in gaps] == pytest.approx([2 * h * PAPER_HOP_S for _, h in gaps], abs=1e-6)
    hops_per_run = sum(2 * h for _, h in gaps)             # query and reply
    assert hops_per_run > 100
    seeds = range(4)
    mean_update = {}
    for p in (0.1, 0.3):
        runs = [simulate(plan, config=SimConfig(seed=k), faults=Faults(message_loss=p)) for k in seeds]
        for r in runs:
            # the same work, only slower updates: same events in the same order, each idle stretch
            # a whole number of 0.5 s tries and never shorter than its lossless Update
            assert r.success and _without_times(r.events) == _without_times(clean.events)
            lossy = [g for g, _ in idle_gaps(r.events)]
            assert len(lossy) == len(gaps) and r.robots[0]["Wait"] == 0.0
            for g, (g0, _) in zip(lossy, gaps):
                assert g == pytest.approx(PAPER_HOP_S * round(g / PAPER_HOP_S), abs=1e-6) and g >= g0 - 1e-6
            assert r.robots[0]["Update"] == pytest.approx(sum(lossy), abs=1e-6 * len(lossy))   # booked = logged
            assert r.makespan_s - clean.makespan_s == pytest.approx(sum(lossy) - sum(g for g, _ in gaps))
        tries = sum(g for r in runs for g, _ in idle_gaps(r.events)) / PAPER_HOP_S
        n = hops_per_run * len(runs)
        # 4 standard deviations of the sum of n geometric draws: a false alarm about 1 in 16,000
        assert abs(tries - n / (1 - p)) <= 4 * np.sqrt(n * p) / (1 - p), (p, tries, n / (1 - p))
        mean_update[p] = tries * PAPER_HOP_S / len(runs)
    # more loss, more Update time: the two 4-sigma bands above do not overlap, so this follows
    assert clean.robots[0]["Update"] < mean_update[0.1] < mean_update[0.3]
