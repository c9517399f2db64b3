"""Travel over the column tops: wavefront distances, carrying climbs, routes."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from smac_opt.planning import FloorExtent
from smac_opt.navigation.surface import Surface, column_heights


def test_flat_floor_is_manhattan_distance():
    fl = FloorExtent(-2, -1, 5, 4)
    s = Surface(fl, np.zeros(fl.shape, dtype=int))
    d = s.distances([(0, 0)])[0]
    xs, ys = np.meshgrid(np.arange(-2, 6), np.arange(-1, 5), indexing="ij")
    assert np.array_equal(d, np.abs(xs) + np.abs(ys))


def test_climbing_costs_one_inch_per_block():
    fl = FloorExtent(0, 0, 4, 0)
    h = column_heights(fl, [(2, 0, 0), (2, 0, 1), (2, 0, 2)])      # a 3-high wall at x = 2
    assert h.tolist() == [[0], [0], [3], [0], [0]]
    d = Surface(fl, h).distances([(0, 0)])[0][:, 0]
    assert d.tolist() == [0, 1, 5, 9, 10]                          # up 3 and down 3


def test_a_carried_block_goes_round_a_wall_it_cannot_climb():
    # a 4-high wall across x = 2 with a gap of height 3 at y = 2: climb 3 takes the gap
    fl = FloorExtent(0, 0, 4, 2)
    h = np.zeros(fl.shape, dtype=int)
    h[2, :] = 4
    h[2, 2] = 3
    any_climb, carried = Surface(fl, h), Surface(fl, h, climb=3)
    assert any_climb.route((0, 0), (4, 0)) == [(0, 0), (1, 0), (2, 0), (3, 0), (4, 0)]
    route = carried.route((0, 0), (4, 0))
    assert route[0] == (0, 0) and route[-1] == (4, 0) and len(route) == 9 and (2, 2) in route
    assert all(abs(a[0] - b[0]) + abs(a[1] - b[1]) == 1 for a, b in zip(route, route[1:]))
    assert carried.distances([(0, 0)])[0][4, 0] == 8 + 6                   # 8 steps, up 3 and down 3
    assert Surface(fl, h, climb=2).route((0, 0), (4, 0)) is None
    assert not np.isfinite(Surface(fl, h, climb=2).distances([(0, 0)])[0][4, 0])


def test_blocked_columns_are_not_entered():
    fl = FloorExtent(0, 0, 2, 1)
    blocked = np.zeros(fl.shape, dtype=bool)
    blocked[1, 0] = True
    s = Surface(fl, np.zeros(fl.shape, dtype=int), blocked=blocked)
    assert s.route((0, 0), (2, 0)) == [(0, 0), (0, 1), (1, 1), (2, 1), (2, 0)]
    blocked[1, 1] = True
    assert Surface(fl, np.zeros(fl.shape, dtype=int), blocked=blocked).route((0, 0), (2, 0)) is None


def test_multi_source_wavefront_labels_the_nearest_feed():
    fl = FloorExtent(0, 0, 6, 0)
    dist, lab = Surface(fl, np.zeros(fl.shape, int)).wavefront([(0, 0), (6, 0)])
    assert dist[:, 0].tolist() == [0, 1, 2, 3, 2, 1, 0]
    assert lab[:2, 0].tolist() == [0, 0] and lab[-2:, 0].tolist() == [1, 1]


@settings(max_examples=30)
@given(st.lists(st.integers(0, 3), min_size=9, max_size=9), st.integers(0, 8), st.integers(0, 8))
def test_distance_is_symmetric_and_at_least_manhattan(heights, a, b):
    fl = FloorExtent(0, 0, 2, 2)
    s = Surface(fl, np.array(heights).reshape(3, 3))
    ca, cb = s.column(a), s.column(b)
    d = s.distances([ca, cb])
    assert d[0][cb[0], cb[1]] == d[1][ca[0], ca[1]]
    manhattan = abs(ca[0] - cb[0]) + abs(ca[1] - cb[1]) + abs(s.height(ca) - s.height(cb))
    assert d[0][cb[0], cb[1]] >= manhattan
