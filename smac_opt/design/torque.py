"""Worst-case joint torque and interface loads by optimization (paper §III-B).

Paper: "the worst-case scenario where each joint has a positive
instantaneous velocity and acceleration ... a joint speed of 30 deg/s, while
the maximum acceleration was determined from a trapezoidal velocity profile.
Using a point mass dynamic model ... 17.5 kg-cm". Here every joint moves at
+speed and +acceleration (`TrapezoidalProfile`), and ipopt maximises each
joint's torque (both signs) over the configuration within the joint limits,
with the robot on the outer side of the anchored face (J3, J4, J5 and a
carried block above the face plane), for every `LoadCase`: gravity relative
to the anchored face (floor, wall, ceiling), carrying a block or not, and
either foot as the base. Seeded multi-start; the best converged run counts.
The same search maximises the interface moment and screw load
(`interface.py`).
"""

from __future__ import annotations

import itertools
import logging
import math
from dataclasses import dataclass
from functools import lru_cache

import casadi as ca
import numpy as np

from ..errors import InvalidInputError, SolverError
from .dynamics import GRAVITY, N_PARAMS, ChainParams, chain_params, functions
from .geometry import InchwormGeometry
from .mass import MassBudget
from ..solvers import SolverInfo
from .solve import check_starts, ipopt, run

log = logging.getLogger(__name__)

PAPER_SPEED = math.radians(30.0)
"""Joint speed for sizing, 30 deg/s (paper §III-B)."""

OBJECTIVES = ("tau1", "tau2", "tau3", "tau4", "tau5", "interface_moment", "screw_load", "screw_bending")
"""What the search can maximise (see `_solver`)."""


@dataclass(frozen=True)
class TrapezoidalProfile:
    """Trapezoidal joint velocity profile: cruise ``speed`` (rad/s) and ramp
    ``acceleration`` (rad/s^2).

    The paper gives only the speed. Default acceleration: a ``move`` (default
    90 deg) split in thirds (accelerate, cruise, decelerate), so the ramp
    lasts move / (2 speed) and acceleration = 2 speed^2 / move
    (20 deg/s^2 at 30 deg/s).
    """

    speed: float = PAPER_SPEED
    acceleration: float | None = None
    move: float = math.pi / 2

    def __post_init__(self) -> None:
        for name in ("speed", "move"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise InvalidInputError(f"TrapezoidalProfile.{name} must be positive, got {v!r}")
        if self.acceleration is not None and not (math.isfinite(self.acceleration) and self.acceleration > 0):
            raise InvalidInputError(f"acceleration must be positive (a ramp of 0 never reaches the speed), "
                                    f"got {self.acceleration!r} rad/s^2")

    @property
    def peak_acceleration(self) -> float:
        """The ramp acceleration (rad/s^2)."""
        return self.acceleration if self.acceleration is not None else 2 * self.speed ** 2 / self.move

    @property
    def ramp_time(self) -> float:
        a = self.peak_acceleration
        return self.speed / a if a > 0 else 0.0

    def velocity(self, t: np.ndarray) -> np.ndarray:
        """Velocity (rad/s) of the profile at times ``t`` (s) for its ``move``."""
        tr = self.ramp_time
        total = self.move / self.speed + tr
        t = np.asarray(t, dtype=float)
        up = self.speed * np.clip(t / tr, 0, 1) if tr > 0 else np.full_like(t, self.speed)
        down = self.speed * np.clip((total - t) / tr, 0, 1) if tr > 0 else np.full_like(t, self.speed)
        return np.where((t < 0) | (t > total), 0.0, np.minimum(up, down))


@dataclass(frozen=True)
class LoadCase:
    """Gravity relative to the anchored face, a carried block, the base foot."""

    gravity: str = "floor"
    carrying_block: bool = False
    base_foot: str = "a"

    def __post_init__(self) -> None:
        if self.gravity not in GRAVITY:
            raise InvalidInputError(f"gravity must be one of {', '.join(GRAVITY)}, got {self.gravity!r}")

    def label(self) -> str:
        return (f"anchored on {self.gravity}, {'carrying a block' if self.carrying_block else 'no block'}, "
                f"base foot {self.base_foot.upper()}")


ALL_CASES = tuple(LoadCase(g, b, f) for g, b, f in itertools.product(GRAVITY, (False, True), ("a", "d")))


@dataclass(frozen=True)
class Extremum:
    """The maximum of one objective: ``value`` (N*m or N), where (``q``, rad)
    and in which ``case``; ``tau`` and ``wrench`` at that point."""

    objective: str
    value: float
    q: tuple[float, ...]
    case: LoadCase
    tau: tuple[float, ...]
    wrench: tuple[float, ...]

    @property
    def joint(self) -> int | None:
        """1-based joint index for torque objectives."""
        return int(self.objective[3]) if self.objective.startswith("tau") else None


@lru_cache(maxsize=1)
def _solver():
    """max w . o(q) over q; o = [tau (5), |M|, |M_b|/lever + pull, |M_b|/lever].

    p = [chain params, g (3), qd (5), qdd (5), w (8), block flag, lever].
    """
    f = functions()
    q = ca.SX.sym("q", 5)
    pc, g, qd, qdd = ca.SX.sym("pc", N_PARAMS), ca.SX.sym("g", 3), ca.SX.sym("qd", 5), ca.SX.sym("qdd", 5)
    w, has_block, lever = ca.SX.sym("w", len(OBJECTIVES)), ca.SX.sym("hb"), ca.SX.sym("lever")
    tau = f["tau"](q, qd, qdd, pc, g)
    wr = f["wrench"](q, qd, qdd, pc, g)
    m_all = ca.sqrt(ca.sumsqr(wr[3:6]) + 1e-14)
    m_bend = ca.sqrt(wr[3] ** 2 + wr[4] ** 2 + 1e-14)
    pull = -wr[2]
    o = ca.vertcat(tau, m_all, m_bend / lever + pull, m_bend / lever)
    z = f["points"](q, pc)
    cons = ca.vertcat(z[0:3], has_block * (z[3] - pc[4] / 2))
    p = ca.vertcat(pc, g, qd, qdd, w, has_block, lever)
    solver = ipopt("worst_case", {"x": q, "p": p, "f": -ca.dot(w, o), "g": cons})
    return solver, ca.Function("objectives", [q, p], [o])


def maximize(
    objectives: tuple[str, ...],
    geometry: InchwormGeometry,
    masses: MassBudget,
    profile: TrapezoidalProfile = TrapezoidalProfile(),
    cases: tuple[LoadCase, ...] = ALL_CASES,
    *,
    starts: int = 3,
    seed: int = 0,
    lever: float | None = None,
    signs: tuple[int, ...] = (1, -1),
) -> tuple[dict[str, Extremum], SolverInfo]:
    """Maximise each of ``objectives`` (|value| for torques, both ``signs``)
    over configurations and ``cases``. ``lever`` (m) is the screw tipping
    lever (default L/2). Returns ({objective: Extremum}, merged SolverInfo).
    """
    check_starts(starts, seed)
    solver, obj_fun = _solver()
    lever = geometry.block_side / 2 if lever is None else lever
    lo = np.array([l for l, _ in geometry.joint_limits])
    hi = np.array([h for _, h in geometry.joint_limits])
    qd = np.full(5, profile.speed)
    qdd = np.full(5, profile.peak_acceleration)
    rng = np.random.default_rng(seed)
    seen: dict[tuple, LoadCase] = {}
    best: dict[str, Extremum] = {}
    infos = []
    for case in cases:
        cp = chain_params(geometry, masses, carrying_block=case.carrying_block, base_foot=case.base_foot)
        key = (case.gravity, tuple(cp.vector()))
        if key in seen:       # e.g. base foot D of a symmetric robot: identical problem
            log.debug("%s is the same problem as %s", case.label(), seen[key].label())
            continue
        seen[key] = case
        for name in objectives:
            k = OBJECTIVES.index(name)
            for sign in (signs if name.startswith("tau") else (1,)):
                w = np.zeros(len(OBJECTIVES))
                w[k] = sign
                p = np.r_[cp.vector(), GRAVITY[case.gravity], qd, qdd, w, float(case.carrying_block), lever]
                for s in range(starts):
                    q0 = _start(s, rng, lo, hi)
                    out, info = run(solver, "ipopt", x0=q0, p=p, lbx=lo, ubx=hi, lbg=0.0, ubg=np.inf)
                    infos.append(info)
                    if not info.success:
                        continue
                    q = out["x"]
                    val = sign * float(np.asarray(obj_fun(q, p)).ravel()[k])
                    if name not in best or val > best[name].value:
                        best[name] = _extremum(name, val, q, case, cp, qd, qdd)
    info = SolverInfo.merge(infos, "ipopt")
    missing = [n for n in objectives if n not in best]
    if missing:
        raise SolverError(f"worst-case search: ipopt never converged for {', '.join(missing)}")
    n_ok = sum(i.success for i in infos)
    info = SolverInfo(info.name, f"{n_ok}/{len(infos)} runs Solve_Succeeded", iterations=info.iterations,
                      wall_s=info.wall_s)
    return best, info


def _start(s: int, rng: np.random.Generator, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """Start 0: stretched out sideways from the face; others: seeded random poses."""
    if s == 0:
        return np.clip(np.array([0.0, math.pi / 2, 0.0, 0.0, 0.0]), lo, hi)
    q = rng.uniform(lo, hi)
    q[1:4] *= 0.6
    return q


def _extremum(name, value, q, case, cp: ChainParams, qd, qdd) -> Extremum:
    f = functions()
    args = (q, qd, qdd, cp.vector(), GRAVITY[case.gravity])
    tau = np.asarray(f["tau"](*args), dtype=float).ravel()
    wrench = np.asarray(f["wrench"](*args), dtype=float).ravel()
    return Extremum(name, value, tuple(float(v) for v in q), case, tuple(map(float, tau)), tuple(map(float, wrench)))


@dataclass(frozen=True)
class TorqueSizing:
    """Worst-case joint torque over every case (N*m), per joint, and static."""

    worst: Extremum
    per_joint: tuple[Extremum, ...]
    static_torque: float
    static_torque_with_block: float
    static_joint: int
    profile: TrapezoidalProfile
    solver: SolverInfo


def static_extended_torque(geometry: InchwormGeometry, masses: MassBudget, *, carrying_block: bool = False
                           ) -> tuple[float, int]:
    """Paper's static worst case: the robot fully extended perpendicular to
    gravity (anchored on a wall, q = 0). Returns (max |tau| in N*m, 1-based joint)."""
    cp = chain_params(geometry, masses, carrying_block=carrying_block)
    tau = np.abs(np.asarray(functions()["tau"](np.zeros(5), np.zeros(5), np.zeros(5), cp.vector(),
                                               GRAVITY["wall"])).ravel())
    j = int(np.argmax(tau))
    return float(tau[j]), j + 1


def worst_case_torque(
    geometry: InchwormGeometry | None = None,
    masses: MassBudget | None = None,
    profile: TrapezoidalProfile = TrapezoidalProfile(),
    cases: tuple[LoadCase, ...] = ALL_CASES,
    *,
    starts: int = 3,
    seed: int = 0,
) -> TorqueSizing:
    """The largest joint torque (N*m) at +speed, +acceleration over every case."""
    geometry = geometry or InchwormGeometry.paper()
    masses = masses or MassBudget()
    names = tuple(f"tau{j}" for j in range(1, 6))
    best, info = maximize(names, geometry, masses, profile, cases, starts=starts, seed=seed)
    per_joint = tuple(best[n] for n in names)
    worst = max(per_joint, key=lambda e: e.value)
    st, sj = static_extended_torque(geometry, masses)
    stb, _ = static_extended_torque(geometry, masses, carrying_block=True)
    return TorqueSizing(worst, per_joint, st, stb, sj, profile, info)
