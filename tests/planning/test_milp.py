"""HiGHS through cvxpy: statuses, incumbents, gaps against brute force, the banner (COOKBOOK §6)."""

from __future__ import annotations

import itertools

import cvxpy as cp
import numpy as np
import pytest

from smac_opt.errors import SolverError
from smac_opt.planning.milp import solve_milp


def test_optimal_solve_is_recorded():
    x = cp.Variable(3, boolean=True)
    prob = cp.Problem(cp.Minimize(np.array([3.0, 1.0, 2.0]) @ x), [cp.sum(x) >= 2])
    res = solve_milp(prob, time_limit=5.0, mip_rel_gap=0.0)
    assert res.status == "optimal" and res.objective == pytest.approx(3.0) and res.gap == pytest.approx(0.0)
    assert res.bound == pytest.approx(3.0) and res.wall_time > 0


def test_infeasible_raises():
    x = cp.Variable(2, boolean=True)
    prob = cp.Problem(cp.Minimize(cp.sum(x)), [cp.sum(x) >= 3])
    with pytest.raises(SolverError, match="infeasible"):
        solve_milp(prob, time_limit=5.0, mip_rel_gap=0.0)


def test_time_limited_solve_keeps_its_incumbent_and_gap():
    """COOKBOOK §6.1's hard partition: HiGHS finds an incumbent at once but cannot close the gap in
    0.3 s on this machine, so the status is user_limit; if it ever proves optimality the record
    must still be consistent, hence the two branches."""
    w = np.random.default_rng(0).integers(100, 10000, 60).astype(float)
    y = cp.Variable((60, 4), boolean=True)
    t = cp.Variable()
    prob = cp.Problem(cp.Minimize(t), [cp.sum(y, axis=1) == 1, w @ y <= t])
    res = solve_milp(prob, time_limit=0.3, mip_rel_gap=0.0)
    assert res.status in ("user_limit", "optimal")
    assert res.objective >= w.sum() / 4 - 1e-6 and res.bound <= res.objective + 1e-6
    # the record's gap is the relative distance between incumbent and bound, on either branch
    assert res.gap == pytest.approx((res.objective - res.bound) / res.objective, abs=1e-9)
    if res.status == "user_limit":
        assert res.gap >= 0.0
    else:                   # proven optimal with mip_rel_gap 0: only HiGHS's mip_abs_gap (1e-6) is left
        assert res.gap <= 1e-6 / res.objective


HIGHS_ABS_GAP = 1e-6
"""HiGHS's default ``mip_abs_gap``: it may call a solve optimal this far above the bound."""


def partition_problem(w, bins):
    y = cp.Variable((len(w), bins), boolean=True)
    t = cp.Variable()
    return cp.Problem(cp.Minimize(t), [cp.sum(y, axis=1) == 1, w @ y <= t])


def brute_force_partition(w, bins) -> float:
    """The least heaviest bin over every assignment of items to bins (bins ** items of them)."""
    assign = np.array(list(itertools.product(range(bins), repeat=len(w))))
    loads = np.stack([(assign == b) @ w for b in range(bins)], axis=1)
    return float(loads.max(axis=1).min())


def knapsack_problem(value, weight, capacity):
    x = cp.Variable(len(value), boolean=True)
    return cp.Problem(cp.Minimize(-value @ x), [weight @ x <= capacity])


def brute_force_knapsack(value, weight, capacity) -> float:
    """-(best value) over all 2 ** n subsets within the capacity."""
    pick = np.array(list(itertools.product((0, 1), repeat=len(value))))
    ok = pick @ weight <= capacity
    return -float((pick @ value)[ok].max())


@pytest.mark.parametrize("seed", range(4))
def test_optimal_solves_close_the_gap_on_the_brute_force_optimum(seed):
    rng = np.random.default_rng(seed)
    w = rng.integers(1, 60, 9).astype(float)
    cases = [(partition_problem(w, 3), brute_force_partition(w, 3))]
    value, weight = rng.integers(1, 40, 12).astype(float), rng.integers(1, 30, 12).astype(float)
    cap = float(weight.sum() // 2)
    cases.append((knapsack_problem(value, weight, cap), brute_force_knapsack(value, weight, cap)))
    for prob, best in cases:
        res = solve_milp(prob, time_limit=10.0, mip_rel_gap=0.0)
        assert res.status == "optimal"
        assert res.objective == pytest.approx(best, abs=HIGHS_ABS_GAP)
        assert res.bound <= best + HIGHS_ABS_GAP               # the dual bound is a true lower bound
        assert 0.0 <= res.gap <= HIGHS_ABS_GAP / abs(best)


def test_a_loose_gap_is_honoured_and_reported():
    """mip_rel_gap 0.25: HiGHS may stop early, but the incumbent is within the reported gap of the
    brute-force optimum, the reported gap within 0.25, and the bound below the optimum."""
    w = np.random.default_rng(7).integers(1, 60, 10).astype(float)
    best = brute_force_partition(w, 3)
    res = solve_milp(partition_problem(w, 3), time_limit=10.0, mip_rel_gap=0.25)
    # HiGHS 1.16 stops at 136 against the brute-force 119 (bound 118, gap 0.13): an early stop
    assert res.status == "optimal" and 0.0 <= res.gap <= 0.25 + 1e-12
    assert res.gap == pytest.approx((res.objective - res.bound) / res.objective, abs=1e-9)
    assert res.bound <= best + HIGHS_ABS_GAP <= res.objective + 2 * HIGHS_ABS_GAP
    # incumbent - bound <= gap x incumbent, and the optimum lies between them
    assert res.objective - best <= res.gap * res.objective + HIGHS_ABS_GAP


def test_no_banner_on_stdout(capfd):
    x = cp.Variable(boolean=True)
    solve_milp(cp.Problem(cp.Minimize(x), [x >= 0.5]), time_limit=1.0, mip_rel_gap=0.0)
    assert "HiGHS" not in capfd.readouterr().out
