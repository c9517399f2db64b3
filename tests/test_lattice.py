"""Lattice: directions, faces, Structure invariants and conversions."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from lattice_strategies import cells, structures, voxel_arrays

from smac_opt.errors import InvalidStructureError
from smac_opt.formats import structure_from_json, structure_to_json
from smac_opt.lattice import DIRECTIONS, MAX_CELLS, Direction, Face, Structure, offset

L = 0.0762  # 3 in block (paper)


def test_directions_are_the_six_unit_normals():
    vectors = {d.vector for d in DIRECTIONS}
    assert len(vectors) == 6
    for d in DIRECTIONS:
        assert sum(abs(v) for v in d.vector) == 1
        assert np.array_equal(np.add(d.vector, d.opposite.vector), [0, 0, 0])
        assert Direction.parse(d.label) is d
    assert Direction.parse("z") is Direction.PZ
    with pytest.raises(InvalidStructureError, match="unknown face direction"):
        Direction.parse("+w")


def test_face_centre_and_normal_in_metres():
    top = Face((2, 0, 1), Direction.PZ)
    assert np.allclose(top.centre(L), [2.5 * L, 0.5 * L, 2.0 * L])
    assert np.allclose(Face((0, 0, 0), Direction.NX).centre(L), [0.0, 0.5 * L, 0.5 * L])
    assert np.array_equal(top.normal(), [0, 0, 1])
    floor = Face((4, 4, -1), Direction.PZ)
    assert floor.on_floor and np.isclose(floor.centre(L)[2], 0.0)
    assert Face.parse(str(top)) == top
    with pytest.raises(InvalidStructureError):
        Face.parse("1,2,+z")


@given(voxel_arrays())
def test_numpy_round_trip(a):
    s = Structure.from_array(a, drop_empty_bottom=False)
    back = np.zeros_like(a)
    lo = np.asarray(s.origin)
    sx, sy, sz = s.dims
    back[lo[0] : lo[0] + sx, lo[1] : lo[1] + sy, lo[2] : lo[2] + sz] = s.to_array()
    assert np.array_equal(back, a)
    assert len(s) == int(a.sum())
    assert Structure.from_array(s.to_array(), origin=s.origin, drop_empty_bottom=False) == s


@given(voxel_arrays(), st.sampled_from([0, 1, 2]))
def test_up_axis_is_a_proper_rotation_putting_that_axis_up(a, up):
    s = Structure.from_array(a, up_axis=up, drop_empty_bottom=False)
    turned = np.transpose(a, ((up + 1) % 3, (up + 2) % 3, up))
    assert set(map(tuple, np.argwhere(turned))) == set(s.cells)
    # a cyclic permutation of axes has determinant +1: handedness is kept
    perm = np.eye(3)[[(up + 1) % 3, (up + 2) % 3, up]]
    assert np.isclose(np.linalg.det(perm), 1.0)


def test_empty_bottom_layers_are_dropped():
    a = np.zeros((2, 2, 5), dtype=bool)
    a[0, 0, 3] = a[1, 1, 4] = True
    s = Structure.from_array(a)
    assert s.cells == ((0, 0, 0), (1, 1, 1))
    assert s.layers == 2


@given(structures())
def test_json_round_trip(s):
    assert structure_from_json(structure_to_json(s, "x")) == s


@given(structures())
def test_exposed_faces_count(s):
    faces = s.exposed_faces()
    assert len(faces) == 6 * len(s) - 2 * s.adjacent_pairs()
    assert len(set(faces)) == len(faces)
    for f in faces:
        assert f.cell in s and f.facing_cell not in s
    floorless = s.exposed_faces(include_floor_contact=False)
    assert len(faces) - len(floorless) == len(s.layer(0))


@given(structures())
def test_adjacent_pairs_matches_brute_force(s):
    brute = sum(1 for c in s.cells for d in (Direction.PX, Direction.PY, Direction.PZ) if offset(c, d) in s)
    assert s.adjacent_pairs() == brute


@given(structures(), cells)
def test_add_remove_inverse(s, c):
    if c not in s:
        t = s.add(c)
        assert c in t and len(t) == len(s) + 1
        assert t.remove(c) == s
        assert hash(t.remove(c)) == hash(s)
    elif len(s) > 1:  # removing the only block would leave no structure
        assert s.remove(c).add(c) == s


def test_structure_is_immutable_and_hashable():
    s = Structure.from_cells([(0, 0, 0), (1, 0, 0)])
    with pytest.raises(ValueError):
        s.grid[0, 0, 0] = False
    assert {s: 1}[Structure.from_cells([(1, 0, 0), (0, 0, 0), (0, 0, 0)])] == 1
    assert s != Structure.from_cells([(0, 0, 0)])
    assert s.neighbours((0, 0, 0)) == ((1, 0, 0),)
    assert s.bounding_box == ((0, 0, 0), (1, 0, 0))


@pytest.mark.parametrize(
    "build, message",
    [
        (lambda: Structure.from_cells([]), "no blocks"),
        (lambda: Structure.from_cells([(0, 0, -1)]), "below the floor"),
        (lambda: Structure.from_cells([(0.5, 0, 0)]), "integers"),
        (lambda: Structure.from_cells([(0, 0)]), "triples"),
        (lambda: Structure.from_array(np.zeros((2, 2))), "3-D"),
        (lambda: Structure.from_array(np.zeros((2, 2, 2))), "no blocks"),
        (lambda: Structure.from_array(np.full((2, 2, 2), 2.0)), "0 or 1"),
        (lambda: Structure.from_array(np.full((2, 2, 2), np.nan)), "NaN"),
        (lambda: Structure.from_cells([(0, 0, 0), (10**5, 10**4, 0)]), "exceeds the limit"),
        (lambda: Structure.from_cells([(0, 0, 0)]).add((0, 0, 0)), "already occupied"),
        (lambda: Structure.from_cells([(0, 0, 0)]).remove((1, 0, 0)), "no block"),
    ],
)
def test_invalid_structures_raise_with_reason(build, message):
    with pytest.raises(InvalidStructureError, match=message):
        build()


def test_size_limit_is_checked_before_allocating():
    huge = np.lib.stride_tricks.as_strided(np.zeros(1, dtype=bool), shape=(1000, 1000, 101), strides=(0, 0, 0))
    assert huge.size > MAX_CELLS
    with pytest.raises(InvalidStructureError, match="exceeds the limit"):
        Structure.from_array(huge)


@given(structures())
def test_layers_partition_the_cells_in_y_then_x_order(s):
    for z in range(s.layers + 1):
        expected = sorted((c for c in s.cells if c[2] == z), key=lambda c: (c[1], c[0]))
        assert list(s.layer(z)) == expected
        assert int(s.layer_grid(z).sum()) == len(expected)
    assert sum(len(s.layer(z)) for z in range(s.layers)) == len(s)


@settings(max_examples=80, deadline=None)
@given(structures(max_side=5), st.lists(cells, max_size=6, unique=True), st.data())
def test_add_and_remove_equal_a_structure_built_from_the_cells(s, extra, data):
    new = [c for c in extra if c not in s]
    grown = s.add(*new)
    assert grown == Structure.from_cells(list(s.cells) + new)  # oracle: built from scratch from cells
    gone = data.draw(st.lists(st.sampled_from(grown.cells), max_size=len(grown) - 1, unique=True))
    kept = [c for c in grown.cells if c not in set(gone)]
    assert grown.remove(*gone) == Structure.from_cells(kept)
