"""Time-parameterization of a joint path under speed and acceleration limits, as a QP.

Along a path q(s) with arc length s (rad in joint space), the motion is
fixed by b(s) = sdot^2 at grid points. The speed limit |q'_j sqrt(b)| <= v_j
is the bound b <= v_j^2 / q'_j^2; the acceleration limit between grid
points is linear in b (see `_topp_qp`). The time-optimal profile is the
pointwise-largest feasible b (the classic convex TOPP formulation), found
as the QP min sum (b - cap)^2 with cap the speed bound. Motions go from rest
to rest. Defaults: the paper's 30 deg/s joint speed and the trapezoidal ramp
the motors were sized for (design `TrapezoidalProfile`, 20 deg/s^2), so a
timed motion never asks more of a joint than the sizing assumed.

The QP is solved by Clarabel (interior point) unless ``solver="osqp"`` is
asked. Measured on the 219 path pieces of a pyramid-316 build with OMPL
timing: Clarabel 7.0 ms a piece in 12 iterations (at most 19), OSQP 24 ms in
1,000 to 18,000 ADMM iterations (its rho and tolerance settings brought it to
16 ms at best); the durations agree to 2e-5. OSQP stays as the second route
the tests compare against.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp

from ..design.torque import PAPER_SPEED, TrapezoidalProfile
from ..errors import InvalidInputError, SolverError, UnknownNameError
from ..solvers import SolverInfo
from .motion import densify

PAPER_JOINT_SPEED = PAPER_SPEED
"""Joint speed used for sizing in the paper (§III-B), rad/s."""
DEFAULT_JOINT_ACCELERATION = TrapezoidalProfile().peak_acceleration
"""The ramp the motors were sized for (20 deg/s^2 at 30 deg/s; see `TrapezoidalProfile`), rad/s^2."""


@dataclass(frozen=True)
class TimingLimits:
    """Per-joint speed (rad/s) and acceleration (rad/s^2) limits; scalars apply to every joint."""

    velocity: float | tuple[float, ...] = PAPER_JOINT_SPEED
    acceleration: float | tuple[float, ...] = DEFAULT_JOINT_ACCELERATION

    def arrays(self, n: int) -> tuple[np.ndarray, np.ndarray]:
        v = np.broadcast_to(np.asarray(self.velocity, dtype=float), (n,)).copy()
        a = np.broadcast_to(np.asarray(self.acceleration, dtype=float), (n,)).copy()
        if not (np.all(np.isfinite(v)) and np.all(v > 0) and np.all(np.isfinite(a)) and np.all(a > 0)):
            raise InvalidInputError("joint speed and acceleration limits must be positive and finite")
        return v, a


@dataclass(frozen=True)
class JointTrajectory:
    """Timed joint motion: times ``t`` (s, from 0), positions ``q`` (rad), velocities ``qd`` (rad/s)."""

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    solver: SolverInfo | None = field(default=None, compare=False)

    @property
    def duration(self) -> float:
        return float(self.t[-1])

    def sample(self, times: np.ndarray | float) -> np.ndarray:
        """Positions at ``times`` (s), linearly interpolated between grid points."""
        ts = np.atleast_1d(np.asarray(times, dtype=float))
        return np.stack([np.interp(ts, self.t, self.q[:, j]) for j in range(self.q.shape[1])], axis=-1)

    def to_json(self) -> dict:
        return {"t": self.t.tolist(), "q": self.q.tolist(), "qd": self.qd.tolist(),
                "duration_s": self.duration, "solver": self.solver.to_dict() if self.solver else None}


SOLVERS = ("clarabel", "osqp")
"""QP solvers `time_parameterize` takes; the first is the default."""


def time_parameterize(path: np.ndarray, limits: TimingLimits = TimingLimits(), *,
                      max_step: float = 0.01, solver: str = "clarabel") -> JointTrajectory:
    """Minimum-time, rest-to-rest timing of the joint polyline ``path`` (M x n, rad).

    The motion stops at waypoints where the path turns by 90 deg or more
    (a reversal must stop; sharper corners are timed piece by piece). Each
    piece is resampled so no grid step exceeds ``max_step`` rad. Raises
    `SolverError` when the QP ``solver`` (one of `SOLVERS`) does not report it solved.
    """
    path = np.asarray(path, dtype=float)
    if path.ndim != 2 or path.shape[0] < 1 or not np.all(np.isfinite(path)):
        raise InvalidInputError(f"path must be a finite (M, n) array of joint positions, got shape {path.shape}")
    if not max_step > 0:
        raise InvalidInputError("max_step must be positive")
    if solver not in SOLVERS:
        raise UnknownNameError(f"unknown timing solver {solver!r}: use one of {', '.join(SOLVERS)}")
    vmax, amax = limits.arrays(path.shape[1])
    keep = np.concatenate([[True], np.linalg.norm(np.diff(path, axis=0), axis=1) > 0])
    path = path[keep]
    if len(path) == 1:
        n = path.shape[1]
        return JointTrajectory(np.zeros(1), path, np.zeros((1, n)), SolverInfo("none", "no motion"))
    steps = np.diff(path, axis=0)
    sharp = np.flatnonzero(np.einsum("ij,ij->i", steps[:-1], steps[1:]) <= 0) + 1
    bounds = [0, *sharp.tolist(), len(path) - 1]
    pieces = [_time_piece(_resample(path[a : b + 1], max_step), vmax, amax, solver)
              for a, b in zip(bounds[:-1], bounds[1:])]
    t, q, qd, t0 = [], [], [], 0.0
    for k, (tk, qk, qdk, _) in enumerate(pieces):
        skip = 1 if k else 0  # each piece starts where the previous one stopped
        t.append(tk[skip:] + t0)
        q.append(qk[skip:])
        qd.append(qdk[skip:])
        t0 += tk[-1]
    infos = [p[3] for p in pieces]
    info = SolverInfo.merge(infos, solver)
    return JointTrajectory(np.concatenate(t), np.concatenate(q), np.concatenate(qd), info)


def _time_piece(q: np.ndarray, vmax: np.ndarray, amax: np.ndarray, solver: str):
    """Time one piece without sharp turns: (t, q, qd, SolverInfo)."""
    ds = np.linalg.norm(np.diff(q, axis=0), axis=1)
    dq = np.gradient(q, np.concatenate([[0.0], np.cumsum(ds)]), axis=0)
    cap, D, alim = _topp_qp(ds, dq, vmax, amax)
    b, info = (_solve_clarabel if solver == "clarabel" else _solve_osqp)(cap, D, alim)
    rate = np.sqrt(np.clip(b, 0.0, cap))
    dt = 2.0 * ds / np.maximum(rate[:-1] + rate[1:], 1e-12)
    t = np.concatenate([[0.0], np.cumsum(dt)])
    return t, q, dq * rate[:, None], info


def _topp_qp(ds, dq, vmax, amax):
    """The QP in b_0 .. b_{m-1}, min sum (b - cap)^2 over 0 <= b <= cap and |D b| <= alim:
    the speed caps ``cap`` (0 at both ends: rest to rest), the acceleration rows ``D`` (sparse)
    and their limits ``alim``.

    Joint velocity at grid point i is qd_i = q'_i sqrt(b_i); the acceleration
    over interval i, (qd_{i+1} - qd_i) / dt_i with dt_i = 2 ds_i / (sqrt(b_i) + sqrt(b_{i+1})),
    is linear in b once sqrt(b_i b_{i+1}) is replaced by (b_i + b_{i+1}) / 2 (exact on
    straight segments, second order elsewhere):
    ((q'_{i+1} - 3 q'_i) b_i + (3 q'_{i+1} - q'_i) b_{i+1}) / (4 ds_i).
    The time-optimal profile is the pointwise-largest feasible b, which also minimizes
    sum (b - cap)^2: strongly convex, so a solver needs far fewer iterations than for the
    equivalent LP max sum(b) (measured with OSQP: 200 vs 16,300 on a 113-point path).
    """
    m, n = dq.shape
    with np.errstate(divide="ignore"):
        cap = np.min(np.where(np.abs(dq) > 1e-12, (vmax / np.abs(dq)) ** 2, np.inf), axis=1)
    cap[[0, -1]] = 0.0  # rest to rest
    left = (dq[1:] - 3.0 * dq[:-1]) / (4.0 * ds[:, None])
    right = (3.0 * dq[1:] - dq[:-1]) / (4.0 * ds[:, None])
    D = sp.vstack([sp.diags([left[:, j], right[:, j]], [0, 1], shape=(m - 1, m)) for j in range(n)], format="csc")
    return cap, D, np.repeat(amax, m - 1)


def _solve_clarabel(cap, D, alim):
    """The QP of `_topp_qp` with Clarabel, as A b + s = h: b at both ends = 0 (zero cone), and
    -b <= 0, b <= cap inside, D b <= alim, -D b <= alim (nonnegative cone)."""
    import clarabel

    m = len(cap)
    inner = sp.identity(m, format="csr")[1:-1]
    ends = sp.csr_matrix(([1.0, 1.0], ([0, 1], [0, m - 1])), shape=(2, m))
    A = sp.vstack([ends, -inner, inner, D, -D], format="csc")
    h = np.concatenate([np.zeros(m), cap[1:-1], alim, alim])
    settings = clarabel.DefaultSettings()
    settings.verbose = False
    cones = [clarabel.ZeroConeT(2), clarabel.NonnegativeConeT(A.shape[0] - 2)]
    res = clarabel.DefaultSolver(sp.identity(m, format="csc"), -cap, A, h, cones, settings).solve()
    if res.status != clarabel.SolverStatus.Solved:
        raise SolverError(f"Clarabel time-parameterization did not solve: {res.status}")
    info = SolverInfo("clarabel", "solved", iterations=int(res.iterations), objective=float(res.obj_val),
                      wall_s=float(res.solve_time))
    return np.asarray(res.x), info


def _solve_osqp(cap, D, alim):
    """The QP of `_topp_qp` with OSQP: bounds 0 <= b <= cap and -alim <= D b <= alim as rows."""
    import osqp

    m = len(cap)
    A = sp.vstack([sp.identity(m), D], format="csc")
    lo, hi = np.concatenate([np.zeros(m), -alim]), np.concatenate([cap, alim])
    solver = osqp.OSQP()
    solver.setup(sp.identity(m, format="csc"), -cap, A, lo, hi, verbose=False, eps_abs=1e-5, eps_rel=1e-5,
                 max_iter=100_000, polishing=True)
    started = time.perf_counter()
    res = solver.solve(raise_error=False)
    wall = time.perf_counter() - started
    if res.info.status != "solved":
        raise SolverError(f"OSQP time-parameterization did not solve: {res.info.status}")
    info = SolverInfo("osqp", res.info.status, iterations=int(res.info.iter), objective=float(res.info.obj_val),
                      wall_s=wall)
    return res.x, info


def _resample(path: np.ndarray, max_step: float) -> np.ndarray:
    """The polyline split into steps of at most ``max_step``, with at least one interior point."""
    out = densify(path, max_step)
    if len(out) == 2:  # one straight step: add a midpoint so speed can rise above zero
        out = np.stack([out[0], 0.5 * (out[0] + out[1]), out[1]])
    return out
