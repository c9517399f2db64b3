"""The random corpus: achievable, within its limits, reproducible, and checked by a support rule written here."""

from __future__ import annotations

from collections import Counter

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from smac_opt import corpus as corpus_module
from smac_opt import structures
from smac_opt.corpus import KINDS, MAX_DIMS, corpus, random_structure
from smac_opt.errors import InvalidInputError, UnknownNameError
from smac_opt.lattice import Structure
from smac_opt.planning import is_achievable, unsupported_cells

seeds = st.integers(0, 2**32 - 1)


def brute_force_unsupported(structure: Structure) -> set[tuple[int, int, int]]:
    """Cells never supported, by the rule restated from scratch (shares no code with achievability.py).

    A cell is supported if it is on the floor (z == 0), or the block below it
    is supported, or a 4-neighbour in its own layer is supported; iterate to
    the fixpoint. ("Below is supported", not merely present: a column hanging
    from nothing is not held up by its own lower blocks.)
    """
    cells = set(structure.cells)
    supported: set[tuple[int, int, int]] = set()
    changed = True
    while changed:
        changed = False
        for x, y, z in cells - supported:
            held = z == 0 or (x, y, z - 1) in supported or any(
                (x + dx, y + dy, z) in supported for dx, dy in ((1, 0), (-1, 0), (0, 1), (0, -1))
            )
            if held:
                supported.add((x, y, z))
                changed = True
    return cells - supported


def _columns_are_solid(s: Structure) -> bool:
    g = s.grid
    top = g.sum(axis=2)
    return bool(np.all(g == (np.arange(g.shape[2])[None, None, :] < top[:, :, None])))


def _floor_cells_are_apart(s: Structure) -> bool:
    floor = s.layer_grid(0)
    return not (floor[1:] & floor[:-1]).any() and not (floor[:, 1:] & floor[:, :-1]).any()


def _has_overhang(s: Structure) -> bool:
    return bool((s.grid[:, :, 1:] & ~s.grid[:, :, :-1]).any())


SHAPE_FACTS = {
    "pillar": lambda s: _columns_are_solid(s) and _floor_cells_are_apart(s) and len(s.layer(0)) <= 4,
    "tower": lambda s: len(s) == np.prod(s.dims) and s.dims[2] >= 2,
    "stairs": lambda s: _columns_are_solid(s) and 2 <= s.dims[2] <= 8 and len(s.layer(0)) >= 2,
    "plinth": lambda s: s.dims[0] >= 2 and s.dims[1] >= 2 and s.layer_grid(0).all() and s.dims[2] >= 2,
    "hollow-box": lambda s: min(s.dims[:2]) >= 3 and not s.layer_grid(0)[1:-1, 1:-1].any(),
    "arch": lambda s: min(s.dims[:2]) <= 2 and s.dims[2] >= 2 and _has_overhang(s),
    "city": lambda s: True,
}


@pytest.mark.parametrize("kind", KINDS)
@settings(max_examples=30)
@given(seed=seeds)
def test_every_kind_is_achievable_on_the_floor_and_within_its_size_limits(kind, seed):
    s = random_structure(kind, np.random.default_rng(seed))
    assert len(s) > 0 and s.origin == (0, 0, 0)
    assert is_achievable(s) and not brute_force_unsupported(s)
    assert all(d <= m for d, m in zip(s.dims, MAX_DIMS[kind])), (s.dims, MAX_DIMS[kind])
    assert SHAPE_FACTS[kind](s)


@settings(max_examples=60)
@given(seed=seeds)
def test_a_city_fits_in_20_by_20_by_12(seed):
    s = random_structure("city", np.random.default_rng(seed))
    assert s.dims[0] <= 20 and s.dims[1] <= 20 and s.dims[2] <= 12
    assert is_achievable(s)


def test_the_brute_force_rule_agrees_with_is_achievable_on_the_corpus_and_on_damaged_copies():
    outcomes = Counter()
    for i, (name, s) in enumerate(corpus(140, seed=3)):
        assert is_achievable(s) and brute_force_unsupported(s) == set(), name
        rng = np.random.default_rng(i)
        kept = [c for c in s.cells if rng.random() < 0.8] or [s.cells[0]]
        damaged = Structure.from_cells(kept)  # holes knock out what stood on them
        bad = brute_force_unsupported(damaged)
        assert bad == set(unsupported_cells(damaged)), name
        assert is_achievable(damaged) == (not bad), name
        outcomes[bool(bad)] += 1
    assert outcomes[True] >= 20 and outcomes[False] >= 20, outcomes


def test_a_roofed_hollow_box_is_achievable_though_its_roof_overhangs_the_courtyard():
    roofed = []
    for seed in range(40):
        s = random_structure("hollow-box", np.random.default_rng(seed))
        top = s.dims[2] - 1
        if top >= 1 and s.layer_grid(top).all():
            roofed.append(s)
            assert not s.grid[1:-1, 1:-1, top - 1].any()  # nothing under the roof's inner cells
            assert is_achievable(s) and not brute_force_unsupported(s)
    assert len(roofed) >= 5


def test_a_floating_skybridge_is_dropped_and_nothing_else():
    repaired = 0
    for seed in range(60):
        raw = Structure(corpus_module._DRAWS["city"](np.random.default_rng(seed)))
        s = random_structure("city", np.random.default_rng(seed))
        floating = brute_force_unsupported(raw)
        kept = Structure.from_cells(set(raw.cells) - floating)
        assert s == kept.translated(-kept.origin[0], -kept.origin[1])  # moved back to the origin
        repaired += bool(floating)
    assert repaired >= 3


def test_repair_drops_the_upside_down_ls_hanging_cells():
    s = structures.upside_down_l()
    assert corpus_module._repair(s) == s.remove((3, 0, 1), (3, 0, 2))


@settings(max_examples=10)
@given(seed=st.integers(0, 10**6), k=st.integers(0, 20))
def test_same_seed_same_corpus_and_a_shorter_corpus_is_a_prefix_of_a_longer_one(seed, k):
    long = corpus(20, seed)
    assert long == corpus(20, seed)
    assert long[:k] == corpus(k, seed)


def test_other_seeds_give_other_corpora():
    assert corpus(14, seed=0) != corpus(14, seed=1)


def test_structure_i_is_its_kind_drawn_from_the_ith_spawned_generator():
    kinds = ("arch", "city")
    children = np.random.SeedSequence(7).spawn(5)
    expected = [(f"{kinds[i % 2]}-{i}", random_structure(kinds[i % 2], np.random.default_rng(c)))
                for i, c in enumerate(children)]
    assert corpus(5, seed=7, kinds=kinds) == expected


def test_names_are_kind_and_index_and_kinds_take_turns():
    names = [name for name, _ in corpus(9)]
    assert names == ["pillar-0", "tower-1", "stairs-2", "plinth-3", "hollow-box-4", "arch-5", "city-6",
                     "pillar-7", "tower-8"]
    assert [name for name, _ in corpus(3, kinds="Hollow_Box")] == ["hollow-box-0", "hollow-box-1", "hollow-box-2"]


def test_the_corpus_of_200_covers_every_kind():
    counts = Counter(name.rsplit("-", 1)[0] for name, _ in corpus(200))
    assert set(counts) == set(KINDS)
    assert min(counts.values()) == 28 and max(counts.values()) == 29


def test_bad_arguments_raise_errors_that_say_what_to_pass():
    with pytest.raises(UnknownNameError, match="'dome'; choose one of pillar, tower, stairs, plinth, hollow-box"):
        random_structure("dome", np.random.default_rng(0))
    with pytest.raises(UnknownNameError, match="choose one of"):
        corpus(3, kinds=("tower", "dome"))
    with pytest.raises(UnknownNameError):
        random_structure(3, np.random.default_rng(0))  # type: ignore[arg-type]
    with pytest.raises(InvalidInputError, match="n must be >= 0, got -1"):
        corpus(-1)
    with pytest.raises(InvalidInputError, match="integers"):
        corpus(2.5)  # type: ignore[arg-type]
    with pytest.raises(InvalidInputError, match="booleans"):
        corpus(True)
    with pytest.raises(InvalidInputError, match="seed must be >= 0"):
        corpus(3, seed=-1)
    with pytest.raises(InvalidInputError, match="kinds is empty"):
        corpus(3, kinds=())
    with pytest.raises(InvalidInputError, match="default_rng"):
        random_structure("tower", 0)  # type: ignore[arg-type]
    assert corpus(0) == []
