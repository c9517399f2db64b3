"""Motor catalog and selection with the motor-mass fixed point (paper §III-B, "Motor selection").

Paper: "We chose a standard-form-factor JX PDI-HV5932mg 30 kg-cm servo as it
provides a safety factor of 1.5 based on the worst dynamical joint torque."
Rule here: the lightest catalog motor whose rated torque is at least
``safety_factor`` x the worst-case torque and whose no-load speed covers the
sizing speed. The servo mass is part of the torque model, so selection
iterates: budget servo mass -> worst torque -> motor -> its mass -> ... until
the chosen motor repeats (a fixed point), or a cycle is detected.
"""

from __future__ import annotations

import json
import logging
import math
from dataclasses import dataclass, replace
from importlib import resources
from pathlib import Path

from ..errors import InfeasibleDesignError, InvalidInputError
from ..units import KGCM_IN_NM
from .geometry import InchwormGeometry
from .interface import InterfaceLoads, interface_loads
from .mass import MassBudget
from ..solvers import SolverInfo
from .torque import ALL_CASES, LoadCase, TorqueSizing, TrapezoidalProfile, worst_case_torque

log = logging.getLogger(__name__)

PAPER_MOTOR = "JX PDI-HV5932MG"
PAPER_SAFETY_FACTOR = 1.5
PAPER_WORST_TORQUE_KGCM = 17.5


@dataclass(frozen=True)
class Motor:
    """A catalog entry; SI inside: ``rated_torque``/``stall_torque`` N*m,
    ``mass`` kg, ``speed`` rad/s (no load), ``voltage`` V, ``source`` citation."""

    name: str
    rated_torque: float
    stall_torque: float | None
    mass: float
    speed: float
    voltage: float
    source: str

    @property
    def rated_torque_kgcm(self) -> float:
        return self.rated_torque / KGCM_IN_NM


MAX_CATALOG_BYTES = 4 * 2**20
"""Largest motor catalog file read."""


def load_catalog(path: str | Path | None = None) -> tuple[Motor, ...]:
    """Read a motor catalog JSON (default: the packaged ``data/motors.json``).

    Each entry needs name, rated_torque_kgcm, mass_kg, speed_s_per_60deg,
    voltage_V and a non-empty source; stall_torque_kgcm is optional. Numbers
    must be finite and positive; anything else raises `InvalidInputError`
    naming the entry and the field.
    """
    from ..formats import parse_json_bytes, read_bounded

    label = f"motor catalog {path}" if path is not None else "motor catalog motors.json"
    try:
        raw = (read_bounded(path, MAX_CATALOG_BYTES, label) if path is not None
               else resources.files("smac_opt").joinpath("data/motors.json").read_bytes())
    except OSError as exc:
        raise InvalidInputError(f"cannot read {label}: {(exc.strerror or str(exc)).lower()}") from None
    data = parse_json_bytes(raw, label)
    entries = data.get("motors") if isinstance(data, dict) else data
    if not isinstance(entries, list) or not entries:
        raise InvalidInputError(f"{label} has no 'motors' list")
    motors = []
    for i, e in enumerate(entries):
        if not isinstance(e, dict):
            raise InvalidInputError(f"{label}: entry {i} is not an object with name, rated_torque_kgcm, ...")
        try:
            number = {k: _positive_number(e, k) for k in ("rated_torque_kgcm", "mass_kg", "speed_s_per_60deg",
                                                          "voltage_V")}
            stall = None if e.get("stall_torque_kgcm") is None else _positive_number(e, "stall_torque_kgcm")
            name, source = e["name"], e["source"]
        except KeyError as exc:
            raise InvalidInputError(f"{label}: entry {i} has no field {exc}") from None
        if not isinstance(name, str) or not name.strip() or not isinstance(source, str) or not source.strip():
            raise InvalidInputError(f"{label}: entry {i}: name and source must be non-empty text "
                                    "(a source must be cited)")
        motors.append(Motor(
            name=name,
            rated_torque=number["rated_torque_kgcm"] * KGCM_IN_NM,
            stall_torque=None if stall is None else stall * KGCM_IN_NM,
            mass=number["mass_kg"],
            speed=math.radians(60.0) / number["speed_s_per_60deg"],
            voltage=number["voltage_V"],
            source=source,
        ))
    return tuple(motors)


def _positive_number(entry: dict, key: str) -> float:
    """``entry[key]`` as a finite positive float (JSON numbers only, not text or true)."""
    v = entry[key]
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(float(v)) or not v > 0:
        name = entry.get("name")
        who = f"{name!r}" if isinstance(name, str) else "an entry"
        shown = repr(v) if len(repr(v)) <= 40 else repr(v)[:37] + "..."
        raise InvalidInputError(f"motor catalog: {who}: {key} must be a finite positive number, got {shown}")
    return float(v)


def select_motor(required_torque: float, catalog: tuple[Motor, ...], *, safety_factor: float = PAPER_SAFETY_FACTOR,
                 min_speed: float = 0.0) -> Motor:
    """The lightest motor with rated torque >= ``safety_factor`` x ``required_torque``
    (N*m) and no-load speed >= ``min_speed`` (rad/s); ties go to the stronger one."""
    if not (math.isfinite(safety_factor) and safety_factor >= 1):
        raise InvalidInputError(f"safety factor must be >= 1, got {safety_factor!r}")
    need = safety_factor * required_torque
    ok = [m for m in catalog if m.rated_torque >= need and m.speed >= min_speed]
    if not ok:
        strongest = max(catalog, key=lambda m: m.rated_torque)
        raise InfeasibleDesignError(
            f"infeasible: rated torque >= {safety_factor:g} x {required_torque / KGCM_IN_NM:.2f} kg-cm = "
            f"{need / KGCM_IN_NM:.2f} kg-cm at >= {math.degrees(min_speed):.0f} deg/s: no catalog motor qualifies "
            f"(strongest: {strongest.name}, {strongest.rated_torque_kgcm:.1f} kg-cm)")
    return min(ok, key=lambda m: (m.mass, -m.rated_torque))


@dataclass(frozen=True)
class MotorSizing:
    """Result of `size_motor`: the motor, the torque sizing and interface loads
    with that motor's mass, and the fixed-point history (servo mass per iteration, kg)."""

    motor: Motor
    safety_factor: float
    torque: TorqueSizing
    interface: InterfaceLoads
    masses: MassBudget
    servo_mass_history: tuple[float, ...]
    motor_history: tuple[str, ...]
    converged: bool
    solver: SolverInfo


def size_motor(
    geometry: InchwormGeometry | None = None,
    masses: MassBudget | None = None,
    profile: TrapezoidalProfile = TrapezoidalProfile(),
    *,
    catalog: tuple[Motor, ...] | None = None,
    safety_factor: float = PAPER_SAFETY_FACTOR,
    cases: tuple[LoadCase, ...] = ALL_CASES,
    max_iterations: int = 6,
    starts: int = 3,
    seed: int = 0,
) -> MotorSizing:
    """Worst-case torque -> lightest adequate motor -> re-run with its mass, to a fixed point."""
    geometry = geometry or InchwormGeometry.paper()
    masses = masses or MassBudget()
    catalog = catalog if catalog is not None else load_catalog()
    history, names, infos = [masses.servo], [], []
    converged = False
    for it in range(max_iterations):
        sizing = worst_case_torque(geometry, masses, profile, cases, starts=starts, seed=seed)
        infos.append(sizing.solver)
        motor = select_motor(sizing.worst.value, catalog, safety_factor=safety_factor, min_speed=profile.speed)
        log.info("iteration %d: servo %.3f kg -> worst %.2f kg-cm -> %s", it, masses.servo,
                 sizing.worst.value / KGCM_IN_NM, motor.name)
        if motor.mass == masses.servo:
            names.append(motor.name)
            converged = True
            break
        if motor.name in names:       # a 2-cycle between motors: take the heavier, stronger one
            names.append(motor.name)
            log.warning("motor selection cycles (%s); keeping %s", " -> ".join(names), motor.name)
            break
        names.append(motor.name)
        masses = replace(masses, servo=motor.mass)
        history.append(motor.mass)
    else:
        raise InfeasibleDesignError(f"infeasible: motor selection did not reach a fixed point in "
                                    f"{max_iterations} iterations ({' -> '.join(names)})")
    if not converged:
        motor = max((m for m in catalog if m.name in names), key=lambda m: m.mass)
        masses = replace(masses, servo=motor.mass)
        sizing = worst_case_torque(geometry, masses, profile, cases, starts=starts, seed=seed)
        select_motor(sizing.worst.value, (motor,), safety_factor=safety_factor)  # still adequate, or raise
    loads = interface_loads(geometry, masses, profile, cases, starts=starts, seed=seed)
    infos.append(loads.solver)
    info = SolverInfo.merge(infos, "ipopt")
    return MotorSizing(motor, safety_factor, sizing, loads, masses, tuple(history), tuple(names), converged,
                       replace(info, status=f"{len(names)} selection iteration(s); "
                                            f"{'fixed point' if converged else 'cycle'}"))
