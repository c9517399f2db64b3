"""A graph's occupancy and face index after block edits equal the ones built from scratch.

`FaceGraph.with_block` and `without_block` carry the parent's caches over, edited in place of a
rebuild (`Occupancy.edited`, `FaceIndex.edited`); these tests rebuild them and compare.
"""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from smac_opt.lattice import Structure
from smac_opt.navigation import FaceGraph
from smac_opt.site import FloorExtent

from lattice_strategies import structures as lattice_structures

PAD = 3
FLOOR = FloorExtent(-24, -24, 30, 30)


def _nodes(index) -> set:
    return {index.face(int(i)) for i in np.flatnonzero(index.nodes)}


@settings(max_examples=40, deadline=None)
@given(lattice_structures(max_side=5), st.lists(st.tuples(st.integers(-2, 6), st.integers(-2, 6), st.integers(0, 6)),
                                                min_size=1, max_size=12))
def test_edited_caches_match_rebuilt_ones(s, edits):
    g = FaceGraph(s, FLOOR)
    g.index(PAD), g.occupancy(PAD)
    ox, oy, _ = s.origin
    for x, y, z in edits:
        cell = (ox + x, oy + y, z)
        in_structure = g.structure is not None and cell in g.structure
        if in_structure and len(g.structure) > 1:
            g = g.without_block(cell)
        elif not in_structure:
            g = g.with_block(cell)
        index, occupancy = g.index(PAD), g.occupancy(PAD)   # edited when the edit allowed it
        fresh = FaceGraph._from(g.structure, g.floor, g.faces)   # no caches: built from scratch
        assert _nodes(index) == set(g.faces) == _nodes(fresh.index(PAD))
        probe = np.array([(cx + dx, cy + dy, cz + dz) for cx, cy, cz in g.structure.cells
                          for dx in (-1, 0, 1) for dy in (-1, 0, 1) for dz in (-1, 0, 1)], dtype=np.int64)
        for cell_ in probe[:200]:
            assert occupancy.around(tuple(cell_), np.zeros((1, 3), np.int64))[0] == g.occupied(cell_[None])[0]


def test_an_edit_inside_the_margin_reuses_the_step_tables():
    g = FaceGraph(Structure.from_cells([(0, 0, 0), (1, 0, 0)]), FLOOR)
    index = g.index(PAD)
    edited = g.with_block((2, 0, 0)).index(PAD)
    assert edited is not index and edited._tables is index._tables
