"""Side-view vector loops and the paper's convex-corner link sizing (modes a, b).

Paper §III-B: "we set the length of the A and D links to 1.375 L and the
clearance vector between the middle joint and the block corner to 0.25 L.
By solving the vector loop equations ... L_B = L_C = 1.506 L".

The loop, in units of L (x right, y up, corner of the edge block at 0)::

    K1 + B e(th1) + C e(th2) = K2,     Ki = Pi + f ti + A_eff ni
    |M - corner| - r_datum = clearance, M = K1 + B e(th1),  B = C

``Pi`` dock centre, ``ni`` face normal, ``ti`` in-face direction toward the
robot's middle, ``f`` foot offset. The paper does not say where A is
measured from or what the clearance touches, so `LoopAssumptions` makes
both explicit:

- ``a_datum``: "face" (A runs from the block face; the foot plate is part of
  A, as in `InchwormGeometry`) or "plate" (A starts on top of the plate, so
  A_eff = A + foot_thickness);
- ``clearance_datum``: "joint" (to the middle-joint axis) or "surface" (to the
  link surface, r_datum = link_radius);
- ``elbow``: "inward" (middle joint on the corner side of the ankle-ankle
  line, the chain wraps the corner: the paper's reading) or "outward".

With the plain reading (face, joint, inward, f = 0) the loop gives
B = 1.376 L, not 1.506 L; `solve_convex_corner` with another ``unknown``
tells what a parameter would have to be to give 1.506 L or the SMAC code's
2.143 L (README, Assumptions).
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass, replace
from functools import lru_cache

import casadi as ca
import numpy as np

from ..errors import InfeasibleDesignError, InvalidInputError, SolverError
from .geometry import InchwormGeometry
from ..solvers import SolverInfo
from .solve import check_starts, run
from .stances import CONVEX_CORNER, Stance

log = logging.getLogger(__name__)

UNKNOWNS = ("b", "a", "clearance", "foot_offset", "foot_thickness", "link_radius")
"""Quantities `solve_convex_corner` can solve for (mode b); "b" is mode a."""

_SAMPLES_PER_LINK = 6
_CONTACT_EPS = 1e-6   # L; "touching" counts as a collision in validity checks


@dataclass(frozen=True)
class LoopAssumptions:
    """How the convex-corner loop is measured (see the module docstring)."""

    a_datum: str = "face"
    clearance_datum: str = "joint"
    elbow: str = "inward"

    def __post_init__(self) -> None:
        for name, allowed in (("a_datum", ("face", "plate")), ("clearance_datum", ("joint", "surface")),
                              ("elbow", ("inward", "outward"))):
            if getattr(self, name) not in allowed:
                raise InvalidInputError(f"LoopAssumptions.{name} must be one of {allowed}, "
                                        f"got {getattr(self, name)!r}")

    def a_eff(self, a, foot_thickness):
        """Distance from the face to the ankle axis (units of the inputs)."""
        return a + foot_thickness if self.a_datum == "plate" else a

    def radius(self, link_radius):
        """What the clearance is measured to beyond the joint axis."""
        return link_radius if self.clearance_datum == "surface" else 0 * link_radius


PAPER_READING = LoopAssumptions()
"""The plain reading of the paper: A from the face, clearance to the joint axis, elbow inward."""


# ---------------------------------------------------------------- loop geometry (CasADi or numpy)

def ankles(st: Stance, a_eff, foot_offset):
    """Ankle joints K1, K2 (J2, J4) of ``st`` for the given A_eff and foot offset (units of L)."""
    out = []
    for dock in st.docks:
        out.append(ca.vertcat(*(p + foot_offset * t + a_eff * n
                                for p, t, n in zip(dock.point, dock.toward, dock.normal))))
    return out


def _sq_dist_point_rect(p, rect):
    x0, y0, x1, y1 = rect
    dx = ca.fmax(ca.fabs(p[0] - (x0 + x1) / 2) - (x1 - x0) / 2, 0)
    dy = ca.fmax(ca.fabs(p[1] - (y0 + y1) / 2) - (y1 - y0) / 2, 0)
    return dx ** 2 + dy ** 2


def _sq_dist_point_segment(q, p0, p1):
    d = p1 - p0
    s = ca.fmin(ca.fmax(ca.dot(ca.DM(q) - p0, d) / (ca.dot(d, d) + 1e-12), 0), 1)
    e = p0 + s * d - ca.DM(q)
    return ca.dot(e, e)


def stance_constraints(st: Stance, a_eff, ell, m, clearance_eff, cos_limit, foot_offset=0.0):
    """Inequalities ``g >= 0`` that make ``st`` a valid stance for B = C = ``ell``
    with the middle joint at ``m`` (loop closure |M - Ki| = ell is separate).

    Returns (names, g). Clearance: every point of links B and C is at least
    ``clearance_eff`` from every block (sampled points against rectangles,
    plus the exact segment distance to every block corner, which is where a
    straight link passing a convex block comes closest). Joint limits:
    pitch joints J2, J3, J4 turn at most acos(``cos_limit``).
    """
    k1, k2 = ankles(st, a_eff, foot_offset)
    names, g = [], []
    ce2 = clearance_eff ** 2
    for link, (p0, p1) in (("B", (k1, m)), ("C", (m, k2))):
        for j in range(_SAMPLES_PER_LINK):
            pt = p0 + (j / (_SAMPLES_PER_LINK - 1)) * (p1 - p0)
            for rect in st.blocks:
                names.append(f"{st.name}: clearance of link {link} to the structure")
                g.append(_sq_dist_point_rect(pt, rect) - ce2)
        for corner in st.corners():
            names.append(f"{st.name}: clearance of link {link} to block corner {corner}")
            g.append(_sq_dist_point_segment(corner, p0, p1) - ce2)
    n1 = ca.DM(st.docks[0].normal)
    n2 = ca.DM(st.docks[1].normal)
    names += [f"{st.name}: middle joint J3 limit", f"{st.name}: ankle joint J2 limit",
              f"{st.name}: ankle joint J4 limit"]
    g += [ca.dot(m - k1, k2 - m) - ell ** 2 * cos_limit,
          ca.dot(n1, m - k1) - ell * cos_limit,
          ca.dot(n2, m - k2) - ell * cos_limit]
    return names, ca.vertcat(*g)


def pitch_cos_limit(geometry: InchwormGeometry) -> float:
    """cos of the smallest symmetric pitch-joint limit of J2..J4."""
    lim = min(min(-lo, hi) for lo, hi in geometry.joint_limits[1:4])
    return math.cos(min(lim, math.pi))


def elbow_side(st: Stance, k1, k2, m):
    """> 0 when the middle joint is on the corner side of the ankle line (elbow inward)."""
    mid = (k1 + k2) / 2
    return ca.dot(m - mid, ca.DM(st.corner) - mid)


# ---------------------------------------------------------------- modes (a) and (b)

@dataclass(frozen=True)
class LoopSolution:
    """A solved convex-corner loop (all lengths in m, angles in rad).

    ``unknown`` was solved for; its value is ``value`` (m) = ``value_over_l`` L.
    ``geometry`` has the solved lengths (B = C); ``clearance`` is the clearance
    used or found. ``middle_joint`` and ``ankles`` are side-view points
    relative to the block corner. ``valid`` is False when the configuration
    breaks a geometric constraint (collision, elbow branch, negative
    clearance), listed in ``violations``. The paper's loop has no joint limits,
    so pitch joints beyond `InchwormGeometry.joint_limits` are only reported,
    in ``joint_limit_warnings``.
    """

    unknown: str
    value: float
    value_over_l: float
    geometry: InchwormGeometry
    clearance: float
    assumptions: LoopAssumptions
    middle_joint: tuple[float, float]
    ankles: tuple[tuple[float, float], tuple[float, float]]
    link_angles: tuple[float, float]
    valid: bool
    violations: tuple[str, ...]
    joint_limit_warnings: tuple[str, ...]
    solver: SolverInfo

    @property
    def b_over_l(self) -> float:
        return self.geometry.b / self.geometry.block_side

    @property
    def clearance_over_l(self) -> float:
        return self.clearance / self.geometry.block_side


@lru_cache(maxsize=None)
def _corner_functions(assumptions: LoopAssumptions, unknown: str, cos_limit: float):
    """Residual rootfinder in (th1, th2, unknown) and the validity function."""
    st = CONVEX_CORNER
    syms = {k: ca.SX.sym(k) for k in ("a", "b", "clearance", "foot_offset", "foot_thickness", "link_radius")}
    th = ca.SX.sym("th", 2)
    a_eff = assumptions.a_eff(syms["a"], syms["foot_thickness"])
    ell = syms["b"]
    k1, k2 = ankles(st, a_eff, syms["foot_offset"])
    e1 = ca.vertcat(ca.cos(th[0]), ca.sin(th[0]))
    e2 = ca.vertcat(ca.cos(th[1]), ca.sin(th[1]))
    m = k1 + ell * e1
    res = ca.vertcat(m + ell * e2 - k2,
                     ca.norm_2(m - ca.DM(st.corner)) - assumptions.radius(syms["link_radius"]) - syms["clearance"])
    others = [v for k, v in syms.items() if k != unknown]
    x = ca.vertcat(th, syms[unknown])
    p = ca.vertcat(*others)
    g_fun = ca.Function("corner_loop", [x, p], [res], ["x", "p"], ["r"])
    rf = ca.rootfinder("corner_rf", "newton", g_fun, {"error_on_fail": False, "max_iter": 100})
    names, gv = stance_constraints(st, a_eff, ell, m, _CONTACT_EPS, cos_limit, syms["foot_offset"])
    if assumptions.elbow == "inward":
        names.append("convex_corner: elbow wraps the corner (middle joint on the corner side of the ankle line)")
        gv = ca.vertcat(gv, elbow_side(st, k1, k2, m))
    else:
        names.append("convex_corner: elbow points away from the corner")
        gv = ca.vertcat(gv, -elbow_side(st, k1, k2, m))
    check = ca.Function("corner_check", [x, p], [gv, m, k1, k2])
    return rf, check, tuple(names), tuple(k for k in syms if k != unknown)


def solve_convex_corner(
    geometry: InchwormGeometry | None = None,
    clearance: float | None = None,
    *,
    unknown: str = "b",
    assumptions: LoopAssumptions = PAPER_READING,
    starts: int = 8,
    seed: int = 0,
    strict: bool = True,
) -> LoopSolution:
    """Solve the convex-corner vector loop for one ``unknown`` (paper §III-B).

    Mode (a): ``unknown="b"`` finds B = C from A = D, the clearance and the
    other sizes in ``geometry`` (default `InchwormGeometry.paper`; clearance
    default 0.25 L). Mode (b): any other name in `UNKNOWNS` is solved with
    B = C = ``geometry.b`` held fixed. Newton (CasADi rootfinder) from the
    paper-like branch first, then seeded random restarts.

    With ``strict`` an invalid configuration (e.g. a clearance the inward
    elbow cannot reach) raises `InfeasibleDesignError` naming the violated
    constraint; otherwise it is returned with ``valid=False``.
    """
    g = geometry or InchwormGeometry.paper()
    L = g.block_side
    check_starts(starts, seed)
    if unknown not in UNKNOWNS:
        raise InvalidInputError(f"cannot solve for {unknown!r}; choose one of {', '.join(UNKNOWNS)}")
    if unknown == "foot_thickness" and assumptions.a_datum != "plate":
        raise InvalidInputError("foot_thickness does not enter the loop unless a_datum='plate'")
    if unknown == "link_radius" and assumptions.clearance_datum != "surface":
        raise InvalidInputError("link_radius does not enter the loop unless clearance_datum='surface'")
    cl = 0.25 * L if clearance is None else float(clearance)
    if not math.isfinite(cl) or (unknown != "clearance" and cl < 0):
        raise InvalidInputError(f"clearance must be a non-negative length, got {clearance!r}")
    if g.b != g.c:
        log.info("convex-corner loop assumes B = C; using B = %.4f m", g.b)
    values = {"a": g.a / L, "b": g.b / L, "clearance": cl / L, "foot_offset": g.foot_offset / L,
              "foot_thickness": g.foot_thickness / L, "link_radius": g.link_radius / L}
    rf, check, names, others = _corner_functions(assumptions, unknown, pitch_cos_limit(g))
    p = np.array([values[k] for k in others])
    rng = np.random.default_rng(seed)
    infos, best = [], None
    hint = np.array(CONVEX_CORNER.elbow_hint if assumptions.elbow == "inward" else (0.9, 0.9))
    for k in range(starts):
        h = hint + (rng.normal(0, 0.15, 2) if k else 0)
        x0 = _initial_guess(values, unknown, h, assumptions, rng if k else None)
        out, info = _root(rf, x0, p)
        infos.append(info)
        if not info.success:
            continue
        gv, *_ = check(out, p)
        ok = all(v >= 0 for n, v in zip(names, np.asarray(gv).ravel()) if " limit" not in n)
        if best is None or (ok and not best[1]):
            best = (out, ok)
        if ok:
            break
    solver = SolverInfo.merge(infos, "newton")
    if best is None:
        raise SolverError(f"convex-corner loop for {unknown}: rootfinder did not converge from "
                          f"{starts} starts ({infos[-1].status})")
    x, _ = best
    solver = replace(solver, success=True, status="success")
    gv, m, k1, k2 = (np.asarray(v, dtype=float).ravel() for v in check(x, p))
    broken = [n for n, v in zip(names, gv) if v < 0]
    violated = tuple(dict.fromkeys(n for n in broken if " limit" not in n))
    warnings = tuple(dict.fromkeys(n for n in broken if " limit" in n))
    value = float(x[2])
    solved = dict(values, **{unknown: value})
    if solved["clearance"] < 0 and "clearance" not in " ".join(violated):
        violated += ("clearance: negative (middle joint inside the block corner)",)
    geom = g
    try:
        if unknown != "clearance":
            scaled = {"a": {"a": value * L, "d": value * L}, "b": {"b": value * L, "c": value * L},
                      "foot_offset": {"foot_offset": value * L}, "foot_thickness": {"foot_thickness": value * L},
                      "link_radius": {"link_radius": value * L}}[unknown]
            geom = replace(g, **scaled)
    except InvalidInputError as exc:
        violated += (str(exc),)
    sol = LoopSolution(
        unknown=unknown, value=value * L, value_over_l=value, geometry=geom,
        clearance=solved["clearance"] * L, assumptions=assumptions,
        middle_joint=(m[0] * L, m[1] * L), ankles=((k1[0] * L, k1[1] * L), (k2[0] * L, k2[1] * L)),
        link_angles=(float(x[0]), float(x[1])), valid=not violated, violations=violated,
        joint_limit_warnings=warnings, solver=solver,
    )
    if strict and violated:
        raise InfeasibleDesignError(_explain(sol, values))
    return sol


def _root(rf, x0, p):
    out, info = run(rf, "newton", x0=x0, p=p)
    return out.get("x"), info


def _initial_guess(values, unknown, hint, assumptions, rng):
    """(th1, th2, unknown) guess pointing both links at ``hint``."""
    st = CONVEX_CORNER
    v = dict(values)
    if rng is not None and unknown != "b":
        v[unknown] = v[unknown] * (1 + rng.normal(0, 0.2)) + rng.normal(0, 0.05)
    k1, k2 = (np.asarray(k).ravel() for k in ankles(st, assumptions.a_eff(v["a"], v["foot_thickness"]),
                                                     v["foot_offset"]))
    th1 = math.atan2(hint[1] - k1[1], hint[0] - k1[0])
    th2 = math.atan2(k2[1] - hint[1], k2[0] - hint[0])
    if unknown == "b":
        v["b"] = 0.5 * (np.linalg.norm(hint - k1) + np.linalg.norm(k2 - hint))
    return np.array([th1, th2, v[unknown]])


def _explain(sol: LoopSolution, values: dict) -> str:
    first = sol.violations[0]
    st_corner = CONVEX_CORNER.corner
    if first.startswith("convex_corner: elbow wraps") and sol.unknown == "b":
        st = CONVEX_CORNER
        a_eff = sol.assumptions.a_eff(values["a"], values["foot_thickness"])
        k1, k2 = (np.asarray(k).ravel() for k in ankles(st, a_eff, values["foot_offset"]))
        reach = float(np.linalg.norm((k1 + k2) / 2 - np.array(st.corner)))
        reach -= values["link_radius"] if sol.assumptions.clearance_datum == "surface" else 0.0
        return (f"infeasible: {first}: a clearance of {values['clearance']:.3f} L puts the middle joint beyond "
                f"the straight-leg point; with the elbow toward the corner the clearance can be at most "
                f"{reach:.3f} L")
    x0, y0, x1, y1 = CONVEX_CORNER.blocks[0]
    mx, my = (v / sol.geometry.block_side for v in sol.middle_joint)
    if x0 < mx < x1 and y0 < my < y1:
        return (f"infeasible: {first}: solving for {sol.unknown} gives {sol.value_over_l:.4f} L with the "
                f"middle joint {math.hypot(mx - st_corner[0], my - st_corner[1]):.4f} L inside the block "
                f"(no solution with the {sol.assumptions.elbow} elbow outside the block)")
    return (f"infeasible: {first} (solving for {sol.unknown} gave {sol.value_over_l:.4f} L"
            + (f"; {len(sol.violations) - 1} more constraint(s) violated" if len(sol.violations) > 1 else "") + ")")
