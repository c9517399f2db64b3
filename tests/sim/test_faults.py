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
from smac_opt.sim import Faults, simulate
from smac_opt.site import Site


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
