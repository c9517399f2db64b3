"""Convex-corner vector loop (modes a, b): CasADi rootfinder against closed-form numpy."""

import math

import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from smac_opt.design.geometry import InchwormGeometry
from smac_opt.design.vector_loop import LoopAssumptions, solve_convex_corner
from smac_opt.errors import InfeasibleDesignError, InvalidInputError

L = InchwormGeometry().block_side


def closed_form_b(a, clearance, f=0.0, r=0.0):
    """Symmetric loop in units of L: feet at (-1/2 + f, 0) and (0, -1/2 + f), middle
    joint on the 45 deg line at distance clearance + r from the corner."""
    t = (clearance + r) / math.sqrt(2)
    return math.hypot(0.5 - f + t, a - t)


def geom(a=1.375, b=1.506, f=0.0, **kw):
    from dataclasses import replace
    return replace(InchwormGeometry.scaled(L, a, b), foot_offset=f * L, **kw)


# Newton converges to ~1e-12; 1e-9 L leaves room for the branch/angle bookkeeping.
TOL = 1e-9


def test_plain_reading_gives_1_376_not_paper_1_506():
    sol = solve_convex_corner(geom(), 0.25 * L)
    assert sol.b_over_l == pytest.approx(closed_form_b(1.375, 0.25), abs=TOL)
    assert sol.b_over_l == pytest.approx(1.3761, abs=1e-4)
    assert abs(sol.b_over_l - 1.506) > 0.1            # the known gap (README, Assumptions), not hidden
    assert sol.solver.success and sol.solver.name == "newton" and sol.solver.iterations > 0
    # middle joint exactly 0.25 L from the corner on the bisector
    assert math.hypot(*sol.middle_joint) == pytest.approx(0.25 * L, abs=TOL * L)


@settings(max_examples=40, deadline=None)
@given(a=st.floats(1.0, 2.0), cl=st.floats(0.02, 0.4), f=st.floats(-0.3, 0.2),
       plate=st.booleans(), surface=st.booleans())
def test_mode_a_matches_closed_form(a, cl, f, plate, surface):
    ass = LoopAssumptions("plate" if plate else "face", "surface" if surface else "joint")
    g = geom(a=a, f=f)
    a_eff = a + (g.foot_thickness / L if plate else 0.0)
    r = g.link_radius / L if surface else 0.0
    sol = solve_convex_corner(g, cl * L, assumptions=ass, strict=False)
    assert sol.b_over_l == pytest.approx(closed_form_b(a_eff, cl, f, r), abs=TOL)


@settings(max_examples=25, deadline=None)
@given(cl=st.floats(0.05, 0.5), a=st.floats(1.1, 1.8))
def test_mode_b_inverts_mode_a(cl, a):
    """Solving for the clearance (or A) with B from mode (a) gives the input back
    (inward branch: the clearance must be short of the straight-leg point)."""
    assume(cl < (a - 0.5) / math.sqrt(2) - 0.02)
    b = solve_convex_corner(geom(a=a), cl * L, strict=False).b_over_l
    g = geom(a=a, b=b)
    assert solve_convex_corner(g, unknown="clearance", strict=False).clearance_over_l == pytest.approx(cl, abs=1e-8)
    assert solve_convex_corner(g, cl * L, unknown="a", strict=False).value_over_l == pytest.approx(a, abs=1e-8)


def test_what_reproduces_the_paper_and_the_smac_code():
    """Mode (b) answers, each checked against the closed form."""
    for target in (1.506, 2.143):
        g = geom(b=target)
        f = solve_convex_corner(g, 0.25 * L, unknown="foot_offset").value_over_l
        assert closed_form_b(1.375, 0.25, f) == pytest.approx(target, abs=TOL)
        a = solve_convex_corner(g, 0.25 * L, unknown="a").value_over_l
        assert closed_form_b(a, 0.25) == pytest.approx(target, abs=TOL)
        out = solve_convex_corner(g, unknown="clearance", assumptions=LoopAssumptions(elbow="outward"))
        t = out.clearance_over_l / math.sqrt(2)
        assert math.hypot(0.5 + t, 1.375 - t) == pytest.approx(target, abs=TOL)
    # paper's 1.506 L: foot 0.2355 L further from the edge, or A = 1.522 L
    assert solve_convex_corner(geom(), 0.25 * L, unknown="foot_offset").value_over_l == pytest.approx(-0.2355, abs=1e-4)


def test_inward_clearance_for_paper_b_is_inside_the_block():
    with pytest.raises(InfeasibleDesignError, match="inside the block"):
        solve_convex_corner(geom(), unknown="clearance")
    sol = solve_convex_corner(geom(), unknown="clearance", strict=False)
    assert not sol.valid and any("clearance of link" in v for v in sol.violations)


def test_clearance_beyond_straight_legs_is_infeasible():
    reach = math.hypot((1.375 - 0.5) / 2, (1.375 - 0.5) / 2)   # corner to the ankle midpoint
    with pytest.raises(InfeasibleDesignError, match=f"at most {reach:.3f} L"):
        solve_convex_corner(geom(), (reach + 0.05) * L)
    assert solve_convex_corner(geom(), (reach - 0.01) * L).valid


def test_bad_inputs():
    with pytest.raises(InvalidInputError):
        solve_convex_corner(geom(), -0.1 * L)
    with pytest.raises(InvalidInputError):
        solve_convex_corner(geom(), unknown="colour")
    with pytest.raises(InvalidInputError, match="a_datum='plate'"):
        solve_convex_corner(geom(), unknown="foot_thickness")
    with pytest.raises(InvalidInputError):
        LoopAssumptions(elbow="sideways")
