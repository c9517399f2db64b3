"""Thin, checked wrappers around the CasADi solvers used by the design stage.

Every solve returns a `SolverInfo` (solver name, status, iterations, wall
time). A run that did not converge is never used: callers check
``info.success`` or call `require`, which raises `SolverError`.
"""

from __future__ import annotations

import logging
import time

import casadi as ca
import numpy as np

from ..errors import InvalidInputError, SolverError
from ..solvers import SolverInfo

log = logging.getLogger(__name__)

IPOPT_OPTIONS = {
    "print_time": False,
    "ipopt.print_level": 0,
    "ipopt.sb": "yes",
    "ipopt.tol": 1e-10,
    "ipopt.acceptable_tol": 1e-8,
    "ipopt.max_iter": 500,
}
"""Quiet ipopt with tight tolerances (the design problems are tiny)."""


MAX_STARTS = 100
"""Most multi-start runs per objective and case (each is an ipopt solve of a few ms to 0.5 s)."""
MAX_SEED = 2**63 - 1
"""Seeds NumPy's generators accept, with room for seed + k."""


def check_starts(starts: int, seed: int) -> None:
    """Multi-start count 1 .. `MAX_STARTS` and a seed 0 .. `MAX_SEED`, before any solve."""
    if isinstance(starts, bool) or not isinstance(starts, (int, np.integer)) or not 1 <= starts <= MAX_STARTS:
        raise InvalidInputError(f"starts must be an integer 1 to {MAX_STARTS}, got {starts!r}")
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or not 0 <= seed <= MAX_SEED:
        raise InvalidInputError(f"seed must be an integer 0 to 2**63 - 1, got {seed!r}")


def ipopt(name: str, nlp: dict) -> ca.Function:
    """An ipopt `nlpsol` for ``nlp`` (keys x, p, f, g) with quiet options."""
    return ca.nlpsol(name, "ipopt", nlp, IPOPT_OPTIONS)


def run(fn: ca.Function, plugin: str, **inputs) -> tuple[dict, SolverInfo]:
    """Call an nlpsol/rootfinder ``fn`` and read its stats.

    Returns (outputs as numpy arrays, SolverInfo). Never raises for a failed
    solve; the caller decides (see `require`).
    """
    t0 = time.perf_counter()
    try:
        out = fn(**inputs)
    except RuntimeError as exc:  # e.g. NaN in the evaluation
        log.debug("%s raised: %s", fn.name(), exc)
        return {}, SolverInfo(plugin, f"error: {str(exc).splitlines()[-1][:80]}", success=False, iterations=0,
                              wall_s=time.perf_counter() - t0)
    wall = time.perf_counter() - t0
    st = fn.stats()
    info = SolverInfo(plugin, str(st.get("return_status", st.get("success"))), success=bool(st.get("success")),
                      iterations=int(st.get("iter_count", 0)), wall_s=wall)
    return {k: np.asarray(v, dtype=float).ravel() for k, v in out.items()}, info


def require(info: SolverInfo, what: str) -> None:
    """Raise `SolverError` unless ``info`` reports success."""
    if not info.success:
        raise SolverError(f"{what}: {info.name} did not converge ({info.status})")
