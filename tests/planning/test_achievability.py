"""Achievability (paper §IV-A): fast layer labelling against an independent brute-force fixpoint."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import blueprint_entries
from hypothesis import given
from lattice_strategies import structures

from smac_opt import structures as builtins
from smac_opt.errors import UnachievableStructureError
from smac_opt.formats import read_npy
from smac_opt.lattice import Structure
from smac_opt.planning import is_achievable, require_achievable, unsupported_cells


def brute_force_unsupported(cells: set) -> set:
    """Grow the buildable set one cell at a time: a cell is placeable when it sits on
    the floor, on a placed cell, or beside a placed cell in its own layer."""
    placed: set = set()
    changed = True
    while changed:
        changed = False
        for x, y, z in cells - placed:
            beside = {(x + 1, y, z), (x - 1, y, z), (x, y + 1, z), (x, y - 1, z)}
            if z == 0 or (x, y, z - 1) in placed or beside & placed:
                placed.add((x, y, z))
                changed = True
    return cells - placed


def test_arch_and_bridge_overhangs_pass():
    for s in (builtins.arch(), builtins.bridge(), builtins.temple()):
        assert unsupported_cells(s) == ()
        require_achievable(s)


def test_upside_down_l_fails_with_exactly_the_hanging_cells():
    s = builtins.upside_down_l()
    assert unsupported_cells(s) == ((3, 0, 1), (3, 0, 2))
    with pytest.raises(UnachievableStructureError, match=r"2 unsupported cell\(s\).*\[3, 0, 1\]") as info:
        require_achievable(s, "udl")
    assert info.value.cells == ((3, 0, 1), (3, 0, 2))


def test_a_second_unsupported_component_is_found_too():
    s = builtins.upside_down_l().add((8, 8, 2), (8, 9, 2), (9, 9, 3))
    assert set(unsupported_cells(s)) == {(3, 0, 1), (3, 0, 2), (8, 8, 2), (8, 9, 2), (9, 9, 3)}


def test_a_floating_structure_is_entirely_unsupported():
    s = Structure.from_cells([(0, 0, 2), (1, 0, 2)])
    assert set(unsupported_cells(s)) == set(s.cells)
    assert not is_achievable(s)


def test_support_through_a_layer_neighbour_is_not_support_through_a_diagonal():
    s = Structure.from_cells([(0, 0, 0), (0, 0, 1), (1, 1, 1)])
    assert unsupported_cells(s) == ((1, 1, 1),)


@given(structures(max_side=5))
def test_matches_brute_force(s):
    assert set(unsupported_cells(s)) == brute_force_unsupported(set(s.cells))
    assert is_achievable(s) == (not unsupported_cells(s))


@pytest.mark.parametrize("entry", blueprint_entries() or [None], ids=lambda e: e["name"] if e else "absent")
def test_blueprints(entry, blueprint_dir):
    raw = np.load(blueprint_dir / entry["file"])
    s = read_npy(blueprint_dir / entry["file"], up_axis=entry["up_axis"])
    assert len(s) == entry["blocks"] == int(raw.sum())
    # up_axis honoured: z spans the up axis's occupied extent; the bottom layer is on the floor
    up = entry["up_axis"]
    occupied = np.flatnonzero(raw.any(axis=tuple(a for a in range(3) if a != up)))
    assert s.layers == occupied[-1] - occupied[0] + 1
    assert s.origin[2] == 0
    per_layer = raw.sum(axis=tuple(a for a in range(3) if a != up))[occupied[0] : occupied[-1] + 1]
    assert [len(s.layer(z)) for z in range(s.layers)] == per_layer.astype(int).tolist()
    assert set(unsupported_cells(s)) == brute_force_unsupported(set(s.cells))
