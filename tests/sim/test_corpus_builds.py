"""The generated corpus: every structure is built, or refused at plan time with a reason; no
simulation stops half-built (the issue's criterion). Plans are made as `smac simulate` makes them:
a refused plan is planned again with temporary blocks (`planning.repair`). Every run is replayed
from its log alone (the autouse fixture in conftest). The full 200-structure run is
`benchmarks/buildable.py corpus`."""

from __future__ import annotations

import pytest

from smac_opt.corpus import corpus
from smac_opt.errors import InfeasiblePlanError
from smac_opt.planning.repair import plan_repaired
from smac_opt.sim import simulate

# the small ones of the first 21 (three of each kind), to keep the test under a minute
SMALL = [(name, s) for name, s in corpus(21, seed=0) if len(s) <= 40]


def test_the_subset_covers_several_kinds():
    assert len({name.rsplit("-", 1)[0] for name, _ in SMALL}) >= 4 and len(SMALL) >= 8


@pytest.mark.parametrize("name, structure", SMALL, ids=[name for name, _ in SMALL])
def test_built_or_refused_at_plan_time(name, structure):
    try:
        plan = plan_repaired(structure, 2, divisions="graph", name=name).plan
    except InfeasiblePlanError as exc:  # the reason names the block and why no stance works
        assert exc.cells and exc.cells[0] in structure and ("grip" in str(exc) or "carrying" in str(exc))
        return
    result = simulate(plan)
    assert result.success, result.failure
    assert result.blocks_placed == len(structure)
