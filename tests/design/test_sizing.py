"""Worst-case torque search, motor selection with the mass fixed point, interface loads."""

import json
import math
from dataclasses import replace

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import minimize

from smac_opt.design.dynamics import GRAVITY, chain_params, interface_wrench, joint_torques
from smac_opt.design.geometry import InchwormGeometry
from smac_opt.design.interface import SCREW_PROOF_LOAD_N, interface_loads
from smac_opt.design.mass import MassBudget
from smac_opt.design.motors import load_catalog, select_motor, size_motor
from smac_opt.design.torque import ALL_CASES, LoadCase, TrapezoidalProfile, worst_case_torque
from smac_opt.errors import InfeasibleDesignError, InvalidInputError
from smac_opt.units import KGCM_IN_NM

G = InchwormGeometry.paper()
CATALOG = load_catalog()


@pytest.fixture(scope="module")
def sizing():
    return worst_case_torque(G, MassBudget(), starts=2)


def test_profile_default_acceleration():
    p = TrapezoidalProfile()
    assert p.peak_acceleration == pytest.approx(math.radians(20.0), rel=1e-12)  # 2 v^2 / 90 deg
    t = np.linspace(0, p.move / p.speed + p.ramp_time, 2001)
    dist = np.trapezoid(p.velocity(t), t)
    assert dist == pytest.approx(p.move, rel=1e-4)          # the profile covers its move (trapezoid rule)
    assert p.velocity(np.array([p.ramp_time * 0.5]))[0] == pytest.approx(p.speed / 2, rel=1e-12)
    assert TrapezoidalProfile(acceleration=1.0).peak_acceleration == 1.0
    with pytest.raises(InvalidInputError):
        TrapezoidalProfile(speed=0.0)


G0 = 9.80665
"""Standard gravity (m/s^2): the kg-cm's own, so torques in N*m and kg-cm convert exactly."""
GRAVITY_OF = {"floor": (0.0, 0.0, -G0), "wall": (-G0, 0.0, 0.0), "ceiling": (0.0, 0.0, G0)}
"""Gravity in the anchored foot's frame (z = the face's outward normal), written out here on purpose."""


def pinocchio_point_mass_chain(lengths, block_side, m: MassBudget, carrying: bool, gravity):
    """The sizing robot built from scratch in Pinocchio: RZ, RY, RY, RY, RZ along the face normal
    with the point masses of `MassBudget`'s docstring (servo at J2..J5, links at their midpoints,
    electronics at J3, the free foot at its dock, a carried block L/2 beyond it)."""
    a, b, c, d = lengths
    point = lambda mass, z: pin.Inertia(mass, np.array([0.0, 0.0, z]), np.zeros((3, 3)))  # noqa: E731
    bodies = [point(m.link_per_m * a, a / 2) + point(m.servo, a),
              point(m.link_per_m * b, b / 2) + point(m.servo + m.electronics, b),
              point(m.link_per_m * c, c / 2) + point(m.servo, c),
              point(m.link_per_m * d, d / 2) + point(m.servo, d),
              point(m.foot, 0.0) + point(m.block if carrying else 0.0, block_side / 2)]
    joints = (pin.JointModelRZ(), pin.JointModelRY(), pin.JointModelRY(), pin.JointModelRY(), pin.JointModelRZ())
    model, parent = pin.Model(), 0
    for k, (jm, offset, body) in enumerate(zip(joints, (0.0, a, b, c, d), bodies)):
        parent = model.addJoint(parent, jm, pin.SE3(np.eye(3), np.array([0.0, 0.0, offset])), f"j{k + 1}")
        model.appendBodyToJoint(parent, body, pin.SE3.Identity())
    model.gravity.linear = np.array(gravity)
    return model


def pinocchio_torque(geometry, masses, case: LoadCase, profile: TrapezoidalProfile):
    """max_j |tau_j| (N*m) by Pinocchio RNEA at +speed, +acceleration on every joint, as a function
    of q; 0 outside the feasible set (joint limits; J3, J4, J5 on the outer side of the anchored
    face; a carried block wholly above it), the set the sizing search maximises over (torque.py)."""
    lengths = (geometry.a, geometry.b, geometry.c, geometry.d)
    if case.base_foot == "d":
        lengths = lengths[::-1]
    L = geometry.block_side
    model = pinocchio_point_mass_chain(lengths, L, masses, case.carrying_block, GRAVITY_OF[case.gravity])
    data = model.createData()
    lo, hi = np.asarray(geometry.joint_limits).T
    qd, qdd = np.full(5, profile.speed), np.full(5, profile.peak_acceleration)

    def value(q) -> float:
        q = np.asarray(q, dtype=float)
        if np.any(q < lo) or np.any(q > hi):
            return 0.0
        pin.forwardKinematics(model, data, q)
        if min(data.oMi[k].translation[2] for k in (3, 4, 5)) < 0.0:
            return 0.0
        if case.carrying_block and data.oMi[5].act(np.array([0.0, 0.0, L / 2]))[2] < L / 2:
            return 0.0
        return float(np.abs(pin.rnea(model, data, q, qd, qdd)).max())

    return value


def pinocchio_worst_case(geometry, masses, profile, *, samples=1500, seed=0):
    """Independent worst case: seeded uniform samples of the feasible set for every load case, then
    scipy Nelder-Mead from the two best samples of each case. Returns (N*m, q, case)."""
    rng = np.random.default_rng(seed)
    lo, hi = np.asarray(geometry.joint_limits).T
    best = (0.0, None, None)
    for case in ALL_CASES:
        f = pinocchio_torque(geometry, masses, case, profile)
        qs = rng.uniform(lo, hi, (samples, 5))
        vals = np.array([f(q) for q in qs])
        for k in np.argsort(vals)[-2:]:
            res = minimize(lambda q: -f(q), qs[k], method="Nelder-Mead",
                           options={"xatol": 1e-6, "fatol": 1e-10, "maxiter": 4000})
            if -res.fun > best[0]:
                best = (-res.fun, res.x, case)
    return best


def test_worst_case_is_a_maximum(sizing):
    """An independent search (Pinocchio RNEA, random samples + Nelder-Mead) never beats the ipopt
    answer and lands on it: the optimizer found the maximum, not a local bump."""
    w = sizing.worst
    oracle, _, case = pinocchio_worst_case(G, MassBudget(), sizing.profile)
    assert oracle <= w.value * (1 + 1e-9)              # a maximum: nothing feasible lies above it
    # Nelder-Mead stops within ~1e-4 of a smooth maximum (measured 4e-5 here); 1e-3 leaves room
    # for the seeded start points, yet a local optimum 1 % low would fail
    assert w.value == pytest.approx(oracle, rel=1e-3)
    # the reported value is Pinocchio's torque at the reported, feasible configuration
    at_w = pinocchio_torque(G, MassBudget(), w.case, sizing.profile)(w.q)
    assert at_w == pytest.approx(w.value, rel=1e-9)    # round-off only: both models are exact
    # both find it carrying a block, stretched out sideways to gravity (the longest lever)
    assert w.case.carrying_block and case.carrying_block


PAPER_WORST_KGCM = 17.5
"""Paper §III-B: "the worst-case dynamic joint torque resulted in 17.5 kg-cm"."""
ESTIMATED = ("link_per_m", "foot", "block", "electronics")
"""The `MassBudget` items that are estimates (mass.py); the servo's 59 g comes from the catalog."""
ESTIMATE_ACCURACY = 0.25
"""Stated accuracy of those estimates: none was weighed (hand sums of printed shells, boards and
hardware), so +-25 % each; an input of the comparison below, not a fit to its result."""


def test_worst_case_against_the_papers_17_5_kgcm(sizing):
    """Paper §III-B: 17.5 kg-cm from a point-mass model whose masses it does not give. Torque is
    linear in the masses at a fixed motion, so the band around 17.5 is what +-25 % on each
    estimated mass moves the worst torque by, and the gap is stated as the mass it takes."""
    w = sizing.worst
    qd, qdd = np.full(5, sizing.profile.speed), np.full(5, sizing.profile.peak_acceleration)
    j = w.joint - 1

    def tau_with(**masses):                       # torque at the worst motion with only these masses
        zero = MassBudget(servo=0.0, link_per_m=0.0, foot=0.0, block=0.0, electronics=0.0)
        cp_ = chain_params(G, replace(zero, **masses), carrying_block=True, base_foot=w.case.base_foot)
        return abs(joint_torques(np.array(w.q), qd, qdd, cp_, GRAVITY[w.case.gravity])[j])

    estimated = tau_with(**{k: getattr(MassBudget(), k) for k in ESTIMATED})
    servo = tau_with(servo=MassBudget().servo)
    assert servo + estimated == pytest.approx(w.value, rel=1e-9)   # linearity in the masses
    band = ESTIMATE_ACCURACY * estimated / KGCM_IN_NM              # kg-cm: 3.0 with the defaults
    kgcm = w.value / KGCM_IN_NM
    assert abs(kgcm - PAPER_WORST_KGCM) <= band, (kgcm, band)
    # what the gap is: the estimated masses 10.8 % heavier close it (or ~38 g more at the free foot,
    # a bracket or horn the budget leaves out). At the old worst pose the scaled budget gives 17.5
    # exactly (linearity), so re-optimising can only find more; it finds the same pose (measured
    # 2e-8 above), so 1e-4 says the gap is the masses, not a different worst case
    scale = 1 + (PAPER_WORST_KGCM * KGCM_IN_NM - w.value) / estimated
    heavier = replace(MassBudget(), **{k: scale * getattr(MassBudget(), k) for k in ESTIMATED})
    again = worst_case_torque(G, heavier, cases=(w.case,), starts=1).worst.value / KGCM_IN_NM
    assert PAPER_WORST_KGCM * (1 - 1e-9) <= again <= PAPER_WORST_KGCM * (1 + 1e-4)


def test_worst_case_is_above_static(sizing):
    # static extended with a block is one feasible pose of the search, so it cannot exceed the max
    assert sizing.static_torque_with_block <= sizing.worst.value + 1e-9
    assert sizing.worst.case.carrying_block
    assert sizing.solver.success and sizing.solver.iterations > 0


def test_base_foot_symmetry_and_seed_determinism():
    cases = (LoadCase("floor", True, "a"), LoadCase("floor", True, "d"))
    a = worst_case_torque(G, MassBudget(), cases=cases[:1], starts=2, seed=5)
    d = worst_case_torque(G, MassBudget(), cases=cases[1:], starts=2, seed=5)
    assert a.worst.value == pytest.approx(d.worst.value, rel=1e-9)    # symmetric robot
    again = worst_case_torque(G, MassBudget(), cases=cases[:1], starts=2, seed=5)
    assert again.worst.value == a.worst.value and again.worst.q == a.worst.q


def test_torque_grows_with_block_side():
    small = worst_case_torque(InchwormGeometry.paper(0.05), MassBudget(), cases=ALL_CASES[:2], starts=1)
    big = worst_case_torque(InchwormGeometry.paper(0.10), MassBudget(), cases=ALL_CASES[:2], starts=1)
    assert big.static_torque > 1.5 * small.static_torque       # lever arms double


def test_catalog_entries_cite_sources():
    names = [m.name for m in CATALOG]
    assert "JX PDI-HV5932MG" in names
    hv = CATALOG[names.index("JX PDI-HV5932MG")]
    assert hv.rated_torque_kgcm == pytest.approx(30.0)
    assert MassBudget().servo == hv.mass                       # budget uses the catalog servo
    assert all(m.source and m.mass > 0 and m.rated_torque > 0 for m in CATALOG)


@settings(max_examples=50, deadline=None)
@given(tau=st.floats(0.05, 6.0), sf=st.floats(1.0, 2.5))
def test_selection_respects_the_safety_factor(tau, sf):
    need = sf * tau
    ok = [m for m in CATALOG if m.rated_torque >= need]
    if not ok:
        with pytest.raises(InfeasibleDesignError):
            select_motor(tau, CATALOG, safety_factor=sf)
        return
    m = select_motor(tau, CATALOG, safety_factor=sf)
    assert m.rated_torque >= need
    assert m.mass == min(x.mass for x in ok)


def test_fixed_point_from_a_heavy_servo_guess():
    heavy = MassBudget(servo=0.165)
    res = size_motor(G, heavy, catalog=CATALOG, cases=ALL_CASES[4:6], starts=1)
    assert res.converged
    assert res.servo_mass_history[0] == 0.165 and res.servo_mass_history[-1] == res.motor.mass
    assert len(res.servo_mass_history) >= 2
    assert res.motor.rated_torque >= 1.5 * res.torque.worst.value
    assert res.masses.servo == res.motor.mass                  # final torque uses the chosen motor's mass


def test_bad_catalog(tmp_path):
    p = tmp_path / "bad.json"
    p.write_text(json.dumps({"motors": [{"name": "x", "rated_torque_kgcm": 5, "mass_kg": 0.01,
                                         "speed_s_per_60deg": 0.1, "voltage_V": 6, "source": ""}]}))
    with pytest.raises(InvalidInputError, match="source"):
        load_catalog(p)
    with pytest.raises(InvalidInputError):
        load_catalog(tmp_path / "missing.json")


def test_interface_loads():
    loads = interface_loads(G, MassBudget(), cases=ALL_CASES[4:8], starts=2)
    # 4-40 UNC: tensile stress area 0.7854 (D - 0.9743 / n)^2 with D = 0.112 in, n = 40 per inch
    # (0.00604 in^2), times a 55 ksi proof strength (SAE J429 grade 2), in N
    area_in2 = 0.7854 * (0.112 - 0.9743 / 40) ** 2
    # the reference table rounds the area up to 0.00604 in^2 (0.12 % above the formula): 2e-3
    assert loads.proof_load == pytest.approx(area_in2 * 55_000 * 4.4482216152605, rel=2e-3)
    assert loads.proof_load == SCREW_PROOF_LOAD_N
    # the screw load bounds the bending at the peak-moment pose (tipping about the face edge)
    w = np.array(loads.torque_at.wrench)
    assert loads.screw_load >= math.hypot(w[3], w[4]) / loads.lever - 1e-9
    assert loads.max_torque == pytest.approx(np.linalg.norm(w[3:]), rel=1e-9)
    assert loads.screw_safety_factor > 10                      # "well within the proof load"
    # static wall, q = 0: the moment is every weight times its height above the face
    cp = chain_params(G, MassBudget(), carrying_block=True)
    st = interface_wrench(np.zeros(5), np.zeros(5), np.zeros(5), cp, GRAVITY["wall"])
    assert loads.max_torque >= np.linalg.norm(st[3:]) - 1e-9
