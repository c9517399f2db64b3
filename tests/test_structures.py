"""Built-in structures: the counts their docstrings promise."""

from __future__ import annotations

import pytest

from smac_opt import structures
from smac_opt.errors import InvalidStructureError, UnknownNameError
from smac_opt.planning import unsupported_cells


def test_pyramid_is_the_papers_316_blocks():
    p = structures.pyramid()
    assert len(p) == 316
    assert [len(p.layer(z)) for z in range(p.layers)] == [100, 100, 64, 36, 16]


@pytest.mark.parametrize(
    "name, blocks",
    [("plane", 100), ("cube", 27), ("hollow-cube", 2168), ("stairs", 20), ("tower", 32),
     ("temple", 100), ("castle", 152), ("arch", 11), ("bridge", 32), ("upside-down-l", 9),
     ("hook", 20)],
)
def test_builtin_block_counts(name, blocks):
    assert len(structures.get(name)) == blocks


def test_parametrized_counts_follow_the_docstring_formulas():
    assert len(structures.cube(5, hollow=True)) == 5**3 - 3**3
    assert len(structures.stairs(6, 3)) == 3 * 6 * 7 // 2
    assert len(structures.arch(span=4, height=2, depth=2)) == 2 * (2 * 2 + 4 + 2)
    assert len(structures.bridge(span=3, width=1, pier_height=3, cantilever=1)) == 1 * (2 * 3 + 3 + 2 + 2)
    assert len(structures.pyramid(base=6, steps=3, floor=False)) == 36 + 16 + 4


def test_every_builtin_but_the_upside_down_ls_is_achievable():
    for name, builtin in structures.BUILTINS.items():
        assert bool(unsupported_cells(builtin.factory())) == (name in ("upside-down-l", "hook")), name
    assert unsupported_cells(structures.hook()) == ((4, 0, 1), (4, 1, 1))


def test_bad_parameters_and_names():
    with pytest.raises(InvalidStructureError, match="positive integer"):
        structures.plane(0, 3)
    with pytest.raises(InvalidStructureError, match="cannot have"):
        structures.pyramid(base=4, steps=3)
    with pytest.raises(UnknownNameError, match="unknown structure 'pyramyd'"):
        structures.get("pyramyd")
