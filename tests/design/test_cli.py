"""`smac size-links` and `smac size-motor` through Typer's CliRunner."""

import json
import math
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from smac_opt.cli import app
from smac_opt.design.dynamics import GRAVITY, chain_params, joint_torques
from smac_opt.design.geometry import InchwormGeometry
from smac_opt.design.mass import MassBudget

runner = CliRunner()
PAPER_TEXT = Path(__file__).resolve().parents[3] / "shared" / "seed" / "000_a9ba351a9c16808c.txt"


def paper_text() -> str:
    """The SMAC paper's LaTeX source (../shared), the source of the numbers the CLI quotes."""
    if not PAPER_TEXT.is_file():
        pytest.skip("../shared/seed (the paper's text) not present")
    return " ".join(PAPER_TEXT.read_text().split())


def run(*args):
    return runner.invoke(app, list(args))


def test_size_links_json_mode_a():
    r = run("size-links", "--json")
    assert r.exit_code == 0, r.stderr
    out = json.loads(r.stdout)
    for key in ("block_side_m", "A_m", "B_m", "C_m", "D_m", "A_over_L", "B_over_L"):
        assert key in out
    assert set(out["paper"]) == {"A_over_L", "B_over_L", "clearance_over_L"}
    assert {"name", "status", "iterations", "wall_s"} <= set(out["solver"])
    assert out["block_side_m"] == pytest.approx(0.0762)
    t = 0.25 / math.sqrt(2)
    assert out["B_over_L"] == pytest.approx(math.hypot(0.5 + t, 1.375 - t), abs=1e-9)
    assert out["B_m"] == pytest.approx(out["B_over_L"] * 0.0762, rel=1e-12)


def test_size_links_units_and_solve_for():
    r = run("size-links", "--block-side", "76.2mm", "--clearance", "0.75in", "--solve-for", "foot_offset", "--json")
    assert r.exit_code == 0, r.stderr
    out = json.loads(r.stdout)
    assert out["clearance_over_L"] == pytest.approx(0.25, abs=1e-12)
    # closed form of the convex-corner loop with a foot offset f (feet at face centres otherwise):
    # B = hypot(0.5 - f + t, A - t), t = clearance / sqrt 2, solved for f at the paper's B = 1.506 L
    t = 0.25 / math.sqrt(2)
    f = 0.5 + t - math.sqrt(1.506 ** 2 - (1.375 - t) ** 2)
    assert out["B_over_L"] == pytest.approx(1.506) and out["solved_value_over_L"] == pytest.approx(f, abs=1e-9)


def test_size_links_optimize():
    r = run("size-links", "--optimize", "--json")
    assert r.exit_code == 0, r.stderr
    out = json.loads(r.stdout)
    assert out["mode"] == "c" and out["B_over_L"] == pytest.approx(math.hypot(1.875, 1.875) / 2, abs=1e-6)


@pytest.mark.parametrize("args", [("--block-side", "3kg"), ("--clearance", "fast"), ("--solve-for", "colour"),
                                  ("--block-side", "-3in"), ("--clearance", "-0.1")])
def test_size_links_bad_input_exit_2(args):
    r = run("size-links", *args)
    assert r.exit_code == 2
    assert r.stderr.count("\n") == 1 and r.stderr.startswith("smac: error:")


@pytest.mark.parametrize("args,constraint", [
    (("--clearance", "0.8"), "elbow wraps the corner"),
    (("--clearance", "0.7", "--optimize"), "concave_corner: clearance of link C"),
    (("--solve-for", "clearance"), "inside the block"),
])
def test_size_links_infeasible_exit_1(args, constraint):
    r = run("size-links", *args)
    assert r.exit_code == 1
    assert constraint in r.stderr and r.stderr.count("\n") == 1


@pytest.fixture(scope="module")
def motor_json() -> dict:
    r = run("size-motor", "--starts", "1", "--json")
    assert r.exit_code == 0, r.stderr
    return json.loads(r.stdout)


def test_size_motor_json(motor_json):
    out = motor_json
    for key in ("worst_case_torque_Nm", "worst_case_torque_kgcm", "static_torque_kgcm"):
        assert isinstance(out[key], float)
    assert out["worst_case_torque_kgcm"] == pytest.approx(out["worst_case_torque_Nm"] / 0.0980665, rel=1e-12)
    # the worst case is the largest joint's, and it is the torque at the reported pose and case
    per_joint = out["per_joint_torque_kgcm"]
    wc = out["worst_case"]
    assert out["worst_case_torque_kgcm"] == max(per_joint) and wc["joint"] == 1 + int(np.argmax(per_joint))
    assert wc["configuration_unit"] == "deg" and len(wc["configuration"]) == 5
    cp = chain_params(InchwormGeometry.paper(), MassBudget(servo=out["selected_motor"]["mass_kg"]),
                      carrying_block=wc["carrying_block"], base_foot=wc["base_foot"])
    q = np.radians(wc["configuration"])
    tau = joint_torques(q, np.full(5, out["speed_rad_s"]), np.full(5, out["acceleration_rad_s2"]), cp,
                        GRAVITY[wc["gravity"]])
    # JSON round trip of the angles in degrees: round-off only
    assert abs(tau[wc["joint"] - 1]) == pytest.approx(out["worst_case_torque_Nm"], rel=1e-9)
    sel = out["selected_motor"]
    assert set(sel) >= {"name", "rated_torque_kgcm", "mass_kg", "safety_factor"}
    assert sel["achieved_safety_factor"] == pytest.approx(sel["rated_torque_kgcm"] / out["worst_case_torque_kgcm"],
                                                          rel=1e-12)
    assert sel["achieved_safety_factor"] >= sel["safety_factor"] == 1.5
    # the selection lands on the paper's servo (lightest catalog motor rated >= 1.5 x the worst case)
    assert sel["name"] == out["paper"]["motor"]
    face = out["interface"]
    assert face["screw_safety_factor"] == pytest.approx(face["proof_load_N"] / face["screw_load_N"], rel=1e-12)
    # the paper's own claim: its 30 kg-cm servo gives at least 1.5 over its 17.5 kg-cm (30 / 17.5 = 1.71)
    paper = out["paper"]
    assert paper["motor_rated_torque_kgcm"] / paper["worst_case_torque_kgcm"] >= paper["safety_factor"]


def test_the_paper_numbers_the_cli_quotes_are_the_papers(motor_json):
    """Each number in the "paper" columns is found, with its unit, in the paper's text (§III-B)."""
    text = paper_text()
    paper = motor_json["paper"]
    assert f"\\unit[{paper['worst_case_torque_kgcm']:g}]{{kg-cm}}" in text
    assert f"JX PDI-HV5932mg \\unit[{paper['motor_rated_torque_kgcm']:g}]{{kg-cm}} servo" in text
    assert paper["motor"].lower() == "jx pdi-hv5932mg"
    assert f"safety factor of {paper['safety_factor']:g}" in text
    assert f"\\unit[{paper['interface_torque_kgcm']:g}]{{kg-cm}}" in text
    assert f"\\unit[{paper['screw_load_N']:g}]{{N}}" in text
    links = json.loads(run("size-links", "--json").stdout)["paper"]
    assert f"L_\\text{{A}} = L_\\text{{D}} = {links['A_over_L']:g} L" in text
    assert f"L_\\text{{B}} = L_\\text{{C}} = {links['B_over_L']:g} L" in text
    assert f"block corner to \\unit[{links['clearance_over_L']:g}$L$]" in text


@pytest.mark.parametrize("args", [("--speed", "30m/s"), ("--speed", "0deg/s"), ("--safety-factor", "0.5"),
                                  ("--catalog", "/nonexistent/motors.json")])
def test_size_motor_bad_input_exit_2(args):
    r = run("size-motor", "--starts", "1", *args)
    assert r.exit_code == 2
    assert r.stderr.count("\n") == 1 and r.stderr.startswith("smac: error:")


def test_size_motor_no_motor_strong_enough_exit_1():
    r = run("size-motor", "--starts", "1", "--safety-factor", "8")
    assert r.exit_code == 1
    assert "rated torque >= 8 x" in r.stderr and r.stderr.count("\n") == 1
