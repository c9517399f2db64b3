"""Repairing a refused plan with temporary blocks: the ladder `plan_repaired` climbs.

`plan_construction` refuses, at plan time, a block the paper's robot cannot
set (`builder`): its 3-cell reach cannot top a 1 x 1 pillar from the floor,
it carries a block over climbs of at most 3, and it cannot hold a block
sideways far enough to set most overhangs (an arch's lintel, a bridge deck).
Temporary blocks fix each of these: stairs (`planning.stairs`: landings
beside pillars, flights up tall parts) and falsework (`planning.scaffold`: a
column under every block with nothing below it, so no block is set
sideways). Stairs first rise by the carry climb per column, then, *gentle*,
by one block: the 3-block carrying climb works only where the lower step is
wide enough (a 7-high pillar's landing cannot be climbed onto from a 1 x 1
step 3 lower, nor 2 lower; 1 lower it can). `plan_repaired` plans with each
rung in turn, cheapest first, and returns the first plan that passes, with
every refusal on the way (`RUNGS`).

Each rung is planned with every grip and walk checked, as always, so a
repaired plan is as feasible as any other. A structure no rung builds is
refused with the first rung's reason and the others'. What is not repaired:
a structure the bottom-up rule refuses (`UnachievableStructureError`: its
scaffold is the user's choice, `plan_scaffold`), and a lid over a closed
cavity (its falsework could never come out; the hollow cube).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from ..design.geometry import InchwormGeometry
from ..errors import InfeasiblePlanError, InvalidInputError
from ..lattice import Structure
from ..site import Column, Site, feed_columns
from .plan import SCAFFOLD_MARGIN, ConstructionPlan, plan_construction
from .scaffold import Scaffold, ScaffoldError, plan_scaffold
from .stairs import StairsError

RUNGS = ("none", "stairs", "gentle stairs", "falsework", "falsework + stairs", "falsework + gentle stairs")
"""The rungs tried, cheapest first."""


@dataclass(frozen=True)
class Attempt:
    """One rung of the ladder: its name and why its plan was refused (None: it planned)."""

    rung: str
    refused: str | None = None

    def to_dict(self) -> dict:
        return {"rung": self.rung, "refused": self.refused}


@dataclass(frozen=True)
class Repaired:
    """The plan of the first rung that passed, its scaffold (None for none) and every attempt."""

    plan: ConstructionPlan
    scaffold: Scaffold | None
    attempts: tuple[Attempt, ...]

    @property
    def rung(self) -> str:
        return self.attempts[-1].rung

    def to_dict(self) -> dict:
        return {"rung": self.rung, "attempts": [a.to_dict() for a in self.attempts]}


def site_for(structure: Structure, robots: int, *, seed: int = 0, feeds: Sequence[str | Column] | None = None,
             scaffold: Scaffold | None = None, margin: int = 1) -> Site:
    """`Site.default` around ``structure`` with ``margin`` floor cells (and ``scaffold``, with room to
    pull its blocks out: `SCAFFOLD_MARGIN` at least); ``feeds``: columns and layout names
    (`site.feed_columns`), None for the default feed."""
    ground, margin = (structure, margin) if scaffold is None else (scaffold.with_structure(structure),
                                                                   max(margin, SCAFFOLD_MARGIN))
    columns = None if not feeds else list(feed_columns(feeds, ground, margin))
    return Site.default(ground, robots, feeds=columns, seed=seed, margin=margin)


def rung_scaffold(structure: Structure, rung: str, *, geometry: InchwormGeometry | None = None,
                  time_limit: float = 10.0, name: str = "structure") -> Scaffold | None:
    """The temporary blocks of ``rung`` (`RUNGS`) for ``structure``; None for "none"."""
    from ..navigation.worksite import carry_climb

    if rung == "none":
        return None
    if rung not in RUNGS:
        raise InvalidInputError(f"unknown repair rung {rung!r}; choose one of {', '.join(RUNGS)}")
    method = "falsework" if rung.startswith("falsework") else "milp"     # milp: no blocks, it is achievable
    stairs = carry_climb(geometry) if rung.endswith("stairs") else None
    step = 1 if rung.endswith("gentle stairs") else None
    return plan_scaffold(structure, method=method, stairs=stairs, stairs_step=step, time_limit=time_limit,
                         name=name)


def plan_repaired(structure: Structure, robots: int = 4, *, feeds: Sequence[str | Column] | None = None,
                  seed: int = 0, geometry: InchwormGeometry | None = None, name: str = "structure",
                  time_limit: float = 10.0, margin: int = 1, rungs: Sequence[str] = RUNGS, **options) -> Repaired:
    """Plan ``structure`` with ``robots``, repaired with temporary blocks if it is refused
    (module docstring), on a site with ``margin`` floor cells (`site_for`); ``rungs``: the
    rungs to try, in order (`RUNGS`, or a part of it where the cheaper ones are known to be
    refused). ``options`` go to `plan_construction`. Raises `InfeasiblePlanError` when no rung
    plans (the first rung's reason, then the others'), and `UnachievableStructureError` as
    `plan_construction` does."""
    if not rungs or any(r not in RUNGS for r in rungs):
        raise InvalidInputError(f"rungs {list(rungs)!r}: choose among {', '.join(RUNGS)}")
    attempts: list[Attempt] = []
    first: InfeasiblePlanError | None = None
    tried: set[tuple] = set()
    for rung in rungs:
        try:
            scaffold = rung_scaffold(structure, rung, geometry=geometry, time_limit=time_limit, name=name)
            cells = () if scaffold is None else scaffold.cells
            if cells in tried:                           # no blocks to add, or an earlier rung's again
                attempts.append(Attempt(rung, "the same temporary blocks as a rung before"))
                continue
            tried.add(cells)
            site = site_for(structure, robots, seed=seed, feeds=feeds, scaffold=scaffold, margin=margin)
            plan = plan_construction(structure, site=site, geometry=geometry, seed=seed, name=name,
                                     time_limit=time_limit, scaffold=scaffold, **options)
        except InfeasiblePlanError as exc:
            first = first or exc
            attempts.append(Attempt(rung, str(exc)))
        except (ScaffoldError, StairsError) as exc:      # no such scaffold (a closed cavity, a flight that
            attempts.append(Attempt(rung, str(exc)))     # runs into a taller part)
        except InvalidInputError as exc:                 # the plain site was fine: its blocks cover a feed
            if rung == "none":
                raise
            attempts.append(Attempt(rung, f"its temporary blocks do not fit the site: {exc}"))
        else:
            return Repaired(plan, scaffold, (*attempts, Attempt(rung)))
    if first is None:                                    # only rungs whose temporary blocks do not exist
        raise InfeasiblePlanError("; ".join(f"{a.rung}: {a.refused}" for a in attempts))
    others = "; ".join(f"{a.rung}: {a.refused}" for a in attempts if a.refused != str(first))
    raise InfeasiblePlanError(f"{first} (also refused with {others})", first.cells)
