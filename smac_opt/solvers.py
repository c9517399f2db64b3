"""`SolverInfo`: what every optimization result records about its solver run."""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import asdict, dataclass


@dataclass(frozen=True)
class SolverInfo:
    """Solver ``name``, its final ``status``, ``success``, ``iterations``, ``objective``,
    relative ``gap`` (MILP) and wall time ``wall_s`` (s). Unknown values are None."""

    name: str
    status: str
    success: bool = True
    iterations: int | None = None
    objective: float | None = None
    gap: float | None = None
    wall_s: float = 0.0

    def to_dict(self) -> dict:
        """JSON-ready: non-finite numbers become None, wall time rounded to the microsecond."""
        d = {k: (None if isinstance(v, float) and not math.isfinite(v) else v) for k, v in asdict(self).items()}
        d["wall_s"] = round(self.wall_s, 6)
        return d

    @staticmethod
    def merge(infos: Iterable[SolverInfo], name: str | None = None) -> SolverInfo:
        """One record for a batch of runs: iterations and wall time summed; the first
        failing run's status, or the last run's when all succeeded."""
        infos = list(infos)
        if not infos:
            raise ValueError("no solver runs to merge")
        failed = [i for i in infos if not i.success]
        iterations = [i.iterations for i in infos if i.iterations is not None]
        return SolverInfo(
            name=name or infos[0].name,
            status=(failed[0] if failed else infos[-1]).status,
            success=not failed,
            iterations=sum(iterations) if iterations else None,
            wall_s=sum(i.wall_s for i in infos),
        )
