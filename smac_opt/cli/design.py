"""`smac size-links`, `smac size-motor`: link co-design and motor sizing (paper §III-B)."""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path
from typing import Annotated, Optional

import typer
from rich.table import Table

from ..errors import InfeasibleDesignError, InvalidInputError
from ..units import parse_quantity, to_kgcm
from . import app
from .output import check_count, check_number, console, emit_json, seed_option

BlockSideOpt = Annotated[str, typer.Option("--block-side", help="Block side L: in, mm, cm or m.")]
JsonOpt = Annotated[bool, typer.Option("--json", help="Print JSON.")]


def _length_or_fraction(text: str, block_side: float, what: str) -> float:
    """A bare number is a multiple of L; otherwise a length with units (m)."""
    try:
        value = float(text) * block_side
    except ValueError:
        value = parse_quantity(text, "length")
    if not math.isfinite(value):
        raise InvalidInputError(f"{what} must be finite, got {text!r}")
    return value


BLOCK_SIDE_RANGE_M = (0.005, 2.0)
"""Block sides the models are meant for: a 5 mm to 2 m cube (the paper's is 76.2 mm)."""
LINK_RANGE_OVER_L = (0.1, 10.0)
"""Link lengths A = D and B = C the models are meant for, in multiples of L (the paper's: 1.375 and 1.506)."""
FOOT_OFFSET_MAX_OVER_L = 0.5
"""Link A must stand on its face: its axis at most half a block side from the dock centre."""
MAX_SAFETY_FACTOR = 100.0
STUCK_JOINT = "middle joint J3 limit"
"""A loop whose middle joint turns past its limit folds the robot onto itself: no stance, so no design."""


def _link_ratio(value: float, option: str) -> float:
    lo, hi = LINK_RANGE_OVER_L
    return check_number(value, option, low=lo, high=hi, unit="L")


def _block_side(text: str) -> float:
    L = parse_quantity(text, "length")
    lo, hi = BLOCK_SIDE_RANGE_M
    if not lo <= L <= hi:
        raise InvalidInputError(f"block side {text!r} = {L:.4g} m is outside the supported {lo * 1000:g} mm to {hi:g} m")
    return L


def _geometry_dict(g) -> dict:
    L = g.block_side
    return {"block_side_m": L, "A_m": g.a, "B_m": g.b, "C_m": g.c, "D_m": g.d,
            "A_over_L": g.a / L, "B_over_L": g.b / L}


@app.command("size-links")
def size_links(
    block_side: BlockSideOpt = "3in",
    clearance: Annotated[str, typer.Option(
        "--clearance", help="Clearance: a multiple of L (0.25) or a length (0.75in).")] = "0.25",
    solve_for: Annotated[str, typer.Option(
        "--solve-for", help="Unknown: b (mode a), or a, clearance, foot_offset, foot_thickness, link_radius "
                            "(mode b, B = --b-over-l held fixed).")] = "b",
    a_over_l: Annotated[float, typer.Option("--a-over-l", help="A = D as a multiple of L.")] = 1.375,
    b_over_l: Annotated[float, typer.Option(
        "--b-over-l", help="B = C (multiple of L) held fixed when solving for another unknown.")] = 1.506,
    foot_offset: Annotated[str, typer.Option(
        "--foot-offset", help="Link A axis offset from the dock centre toward the robot's middle "
                              "(multiple of L or a length).")] = "0",
    a_datum: Annotated[str, typer.Option("--a-datum", help="A measured from the face or from the plate top.")
                       ] = "face",
    clearance_datum: Annotated[str, typer.Option(
        "--clearance-datum", help="Clearance to the joint axis or to the link surface.")] = "joint",
    elbow: Annotated[str, typer.Option("--elbow", help="Middle joint inward (wraps the corner) or outward.")
                     ] = "inward",
    optimize: Annotated[bool, typer.Option(
        "--optimize", help="Mode c: shortest B = C feasible for every fundamental motion.")] = False,
    json_out: JsonOpt = False,
) -> None:
    """Size links B = C by the convex-corner vector loop (paper §III-B), or optimize over all motions."""
    from ..design.codesign import optimize_links
    from ..design.geometry import PAPER_AD_OVER_L, PAPER_BC_OVER_L, SMAC_CODE_BC_OVER_L, InchwormGeometry
    from ..design.vector_loop import LoopAssumptions, pitch_cos_limit, solve_convex_corner

    L = _block_side(block_side)
    cl = _length_or_fraction(clearance, L, "clearance")
    f = _length_or_fraction(foot_offset, L, "foot offset")
    _link_ratio(a_over_l, "--a-over-l")
    _link_ratio(b_over_l, "--b-over-l")
    if abs(f) > FOOT_OFFSET_MAX_OVER_L * L:
        raise InvalidInputError(f"--foot-offset {foot_offset!r} = {f / L:.3g} L is off the face: give at most "
                                f"{FOOT_OFFSET_MAX_OVER_L:g} L either way")
    assumptions = LoopAssumptions(a_datum, clearance_datum, elbow)
    geom = replace(InchwormGeometry.scaled(L, a_over_l, b_over_l), foot_offset=f)
    paper = {"A_over_L": PAPER_AD_OVER_L, "B_over_L": PAPER_BC_OVER_L, "clearance_over_L": 0.25}
    if optimize:
        res = optimize_links(geom, cl, assumptions=assumptions)
        out = {**_geometry_dict(res.geometry), "mode": "c", "clearance_m": cl, "clearance_over_L": cl / L,
               "active_constraints": list(res.active)}
        solver = res.solver
    else:
        sol = solve_convex_corner(geom, cl, unknown=solve_for, assumptions=assumptions)
        stuck = [w for w in sol.joint_limit_warnings if STUCK_JOINT in w]
        if stuck:
            raise InfeasibleDesignError(
                f"infeasible: {stuck[0]}: the loop closes only with the middle joint folded past its "
                f"{math.degrees(math.acos(pitch_cos_limit(geom))):.0f} deg limit (B = C = {sol.b_over_l:.3g} L, "
                f"clearance {sol.clearance_over_l:.3g} L); the robot could not take this stance")
        out = {**_geometry_dict(sol.geometry), "mode": "a" if solve_for == "b" else "b",
               "solved_for": solve_for, "solved_value_m": sol.value, "solved_value_over_L": sol.value_over_l,
               "clearance_m": sol.clearance, "clearance_over_L": sol.clearance_over_l,
               "middle_joint_m": list(sol.middle_joint), "joint_limit_warnings": list(sol.joint_limit_warnings)}
        solver = sol.solver
    out.update({
        "assumptions": {"a_datum": a_datum, "clearance_datum": clearance_datum, "elbow": elbow,
                        "foot_offset_m": f},
        "paper": paper, "smac_code": {"B_over_L": SMAC_CODE_BC_OVER_L},
        "solver": {k: v for k, v in solver.to_dict().items() if k != "success"},
    })
    if json_out:
        emit_json(out)
        return
    table = Table(title=f"link sizing, mode {out['mode']} (L = {L * 1000:.1f} mm)")
    for col in ("quantity", "computed", "paper", "SMAC code"):
        table.add_column(col)
    table.add_row("A = D / L", f"{out['A_over_L']:.4f}", f"{PAPER_AD_OVER_L}", "")
    table.add_row("B = C / L", f"{out['B_over_L']:.4f}", f"{PAPER_BC_OVER_L}", f"{SMAC_CODE_BC_OVER_L}")
    table.add_row("clearance / L", f"{out['clearance_over_L']:.4f}", "0.25", "")
    if "solved_for" in out:
        table.add_row(f"solved: {solve_for} / L", f"{out['solved_value_over_L']:.4f}", "", "")
    console.print(table)
    console.print(f"solver {solver.name}: {solver.status}, {solver.iterations} iterations, {solver.wall_s * 1e3:.1f} ms")
    for w in out.get("joint_limit_warnings", []):
        console.print(f"[yellow]warning[/yellow]: {w} exceeded (the paper's loop has no joint limits)")


@app.command("size-motor")
def size_motor_cmd(
    block_side: BlockSideOpt = "3in",
    speed: Annotated[str, typer.Option("--speed", help="Joint speed: deg/s or rad/s.")] = "30deg/s",
    acceleration: Annotated[Optional[str], typer.Option(
        "--acceleration", help="Ramp acceleration (deg/s**2); default: 90 deg move in thirds.")] = None,
    safety_factor: Annotated[float, typer.Option(
        "--safety-factor", help="Rated torque / worst case, 1 to 100.")] = 1.5,
    catalog: Annotated[Optional[Path], typer.Option("--catalog", help="Motor catalog JSON.")] = None,
    b_over_l: Annotated[float, typer.Option("--b-over-l", help="B = C as a multiple of L.")] = 1.506,
    starts: Annotated[int, typer.Option("--starts", help="Multi-start runs per objective and case, 1 to 100.")] = 3,
    seed: Annotated[int, seed_option("Seed of the multi-start generator.")] = 0,
    json_out: JsonOpt = False,
) -> None:
    """Worst-case joint torque, motor selection (fixed point on motor mass), interface loads."""
    from ..design.geometry import PAPER_AD_OVER_L, InchwormGeometry
    from ..design.interface import PAPER_INTERFACE_TORQUE_KGCM, PAPER_SCREW_LOAD_N
    from ..design.motors import PAPER_MOTOR, PAPER_WORST_TORQUE_KGCM, load_catalog, size_motor
    from ..design.solve import MAX_STARTS
    from ..design.torque import TrapezoidalProfile

    L = _block_side(block_side)
    v = parse_quantity(speed, "angular_speed")
    acc = None if acceleration is None else parse_quantity(acceleration, "angular_acceleration")
    if v <= 0:
        raise InvalidInputError(f"speed must be positive, got {speed!r}")
    if acc is not None and acc <= 0:
        raise InvalidInputError(f"--acceleration {acceleration!r} must be positive: a ramp of 0 never reaches "
                                f"the speed (e.g. 60deg/s**2)")
    check_number(safety_factor, "--safety-factor", low=1.0, high=MAX_SAFETY_FACTOR)
    _link_ratio(b_over_l, "--b-over-l")
    check_count(starts, "--starts", 1, MAX_STARTS)
    profile = TrapezoidalProfile(v, acc)
    motors = load_catalog(catalog)
    geom = InchwormGeometry.scaled(L, PAPER_AD_OVER_L, b_over_l)
    res = size_motor(geom, profile=profile, catalog=motors, safety_factor=safety_factor,
                     starts=starts, seed=seed)
    w, t = res.torque.worst, res.torque
    out = {
        "worst_case_torque_Nm": w.value,
        "worst_case_torque_kgcm": to_kgcm(w.value),
        "worst_case": {"joint": w.joint, "configuration": [math.degrees(x) for x in w.q],
                       "configuration_unit": "deg", "gravity": w.case.gravity,
                       "carrying_block": w.case.carrying_block, "base_foot": w.case.base_foot},
        "per_joint_torque_kgcm": [to_kgcm(e.value) for e in t.per_joint],
        "static_torque_kgcm": to_kgcm(t.static_torque),
        "static_torque_with_block_kgcm": to_kgcm(t.static_torque_with_block),
        "speed_rad_s": v, "acceleration_rad_s2": t.profile.peak_acceleration,
        "selected_motor": {"name": res.motor.name, "rated_torque_kgcm": res.motor.rated_torque_kgcm,
                           "mass_kg": res.motor.mass, "safety_factor": safety_factor,
                           "achieved_safety_factor": res.motor.rated_torque / w.value,
                           "source": res.motor.source},
        "fixed_point": {"converged": res.converged, "servo_mass_kg": list(res.servo_mass_history),
                        "motors": list(res.motor_history)},
        "interface": {"max_torque_kgcm": to_kgcm(res.interface.max_torque),
                      "screw_load_N": res.interface.screw_load, "lever_m": res.interface.lever,
                      "proof_load_N": res.interface.proof_load,
                      "screw_safety_factor": res.interface.screw_safety_factor},
        "paper": {"worst_case_torque_kgcm": PAPER_WORST_TORQUE_KGCM, "motor": PAPER_MOTOR,
                  "motor_rated_torque_kgcm": 30.0, "safety_factor": 1.5,
                  "interface_torque_kgcm": PAPER_INTERFACE_TORQUE_KGCM, "screw_load_N": PAPER_SCREW_LOAD_N},
        "solver": {k: v for k, v in res.solver.to_dict().items() if k != "success"},
    }
    if json_out:
        emit_json(out)
        return
    table = Table(title=f"motor sizing (L = {L * 1000:.1f} mm, {math.degrees(v):.0f} deg/s)")
    for col in ("quantity", "computed", "paper"):
        table.add_column(col)
    table.add_row("worst dynamic joint torque", f"{out['worst_case_torque_kgcm']:.2f} kg-cm (J{w.joint})", "17.5 kg-cm")
    table.add_row("static, fully extended", f"{out['static_torque_kgcm']:.2f} kg-cm", "")
    table.add_row("selected motor", f"{res.motor.name} ({res.motor.rated_torque_kgcm:.1f} kg-cm, "
                  f"{res.motor.mass * 1000:.0f} g)", f"{PAPER_MOTOR} (30 kg-cm)")
    table.add_row("interface torque", f"{out['interface']['max_torque_kgcm']:.2f} kg-cm", "26.21 kg-cm")
    table.add_row("screw load", f"{res.interface.screw_load:.1f} N (proof {res.interface.proof_load:.0f} N)",
                  "67.6 N")
    console.print(table)
    console.print(f"worst case: {w.case.label()}; solver {res.solver.name}: {res.solver.status}, "
                  f"{res.solver.iterations} iterations, {res.solver.wall_s:.2f} s")
