"""Divisions (paper §IV-A "Division creation"): MILP against brute force, graph method properties.

Every check here is independent of the implementation: networkx for contiguity and layer
distances, a direct enumeration of set partitions for the optimum.
"""

from __future__ import annotations

import math

import networkx as nx
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from smac_opt import structures
from smac_opt.errors import InvalidInputError, SolverError
from smac_opt.lattice import Structure
from smac_opt.planning import PlacementReach, make_divisions, placement_reach
from smac_opt.planning.divisions import (LayerGraph, division_violations, graph_divisions, merge_lids,
                                         milp_divisions)


def grid_graph(cells) -> nx.Graph:
    g = nx.Graph()
    g.add_nodes_from(cells)
    s = set(cells)
    for x, y, z in cells:
        for n in ((x + 1, y, z), (x, y + 1, z)):
            if n in s:
                g.add_edge((x, y, z), n)
    return g


def block_cost(g: nx.Graph, dist, block, centre, radius, max_size):
    """Sum of layer distances to ``centre`` if ``block`` is a valid division about it, else None."""
    if len(block) > max_size:
        return None
    inside = nx.single_source_shortest_path_length(g.subgraph(block), centre)
    for c in block:
        if math.hypot(c[0] - centre[0], c[1] - centre[1]) > radius + 1e-9:
            return None
        if c not in dist[centre] or inside.get(c) != dist[centre][c]:   # star-shaped: shortest path inside
            return None
    return sum(dist[centre][c] for c in block)


def check_divisions(cells, divisions, radius, max_size):
    g = grid_graph(cells)
    dist = dict(nx.all_pairs_shortest_path_length(g))
    seen = [c for d in divisions for c in d.cells]
    assert sorted(seen) == sorted(cells)                 # every cell in exactly one division
    for d in divisions:
        assert 1 <= d.size <= max_size
        assert nx.is_connected(g.subgraph(d.cells))
        assert block_cost(g, dist, d.cells, d.centre, radius, max_size) == d.cost


def set_partitions(items):
    if not items:
        yield []
        return
    first, rest = items[0], items[1:]
    for part in set_partitions(rest):
        for k in range(len(part)):
            yield part[:k] + [[first] + part[k]] + part[k + 1:]
        yield [[first]] + part


def brute_force(cells, radius, max_size):
    g = grid_graph(cells)
    dist = dict(nx.all_pairs_shortest_path_length(g))
    best = None
    for part in set_partitions(list(cells)):
        total = 0
        for block in part:
            costs = [c for j in block if (c := block_cost(g, dist, block, j, radius, max_size)) is not None]
            if not costs:
                break
            total += min(costs)
        else:
            key = (len(part), total)
            best = key if best is None or key < best else best
    return best


tiny_layers = arrays(bool, (3, 3)).filter(lambda a: 1 <= a.sum() <= 7)
small_layers = st.tuples(st.integers(2, 9), st.integers(2, 9)).flatmap(lambda s: arrays(bool, s)).filter(
    lambda a: a.sum() >= 1)


def cells_of(mask, dx=0, dy=0):
    return [(int(x) + dx, int(y) + dy, 0) for x, y in np.argwhere(mask)]


@settings(max_examples=25)
@given(tiny_layers, st.sampled_from([(1.0, 3), (1.0, 5), (1.5, 4), (1.5, 9), (2.0, 6)]))
def test_milp_equals_brute_force_on_tiny_layers(mask, reach_and_size):
    radius, max_size = reach_and_size
    cells = cells_of(mask)
    ld = make_divisions(cells, PlacementReach(radius), method="milp", max_size=max_size)
    assert ld.solve.status == "optimal" and ld.solve.gap == pytest.approx(0.0, abs=1e-9)
    assert (ld.solve.count, ld.solve.cost) == brute_force(cells, radius, max_size)
    check_divisions(cells, ld.divisions, radius, max_size)


@settings(max_examples=40)
@given(small_layers, st.sampled_from([1.0, 1.5, 2.5, 3.012]), st.integers(-5, 5), st.integers(-5, 5))
def test_graph_divisions_are_contiguous_reachable_and_within_size(mask, radius, dx, dy):
    cells = cells_of(mask, dx, dy)
    reach = PlacementReach(radius)
    ld = make_divisions(cells, reach, method="graph")
    check_divisions(cells, ld.divisions, radius, reach.capacity)
    assert ld.solve.count >= math.ceil(len(cells) / reach.capacity)
    assert division_violations(LayerGraph(cells), ld.divisions, reach, reach.capacity) == []


def test_pyramid_layers_milp_and_graph():
    """The paper's pyramid: the 10 x 10 layer splits into four 5 x 5 squares (the optimum) either way."""
    reach = placement_reach()
    base = structures.pyramid().layer(0)
    exact = make_divisions(base, reach, method="milp")
    fast = make_divisions(base, reach, method="graph")
    assert (exact.solve.status, exact.solve.count, exact.solve.cost) == ("optimal", 4, 240)
    assert exact.solve.gap == pytest.approx(0.0, abs=1e-9) and exact.solve.bound == pytest.approx(exact.solve.objective)
    assert (fast.solve.count, fast.solve.cost) == (4, 240)
    assert sorted(d.size for d in fast.divisions) == [25] * 4
    eight = structures.pyramid().layer(2)                              # 8 x 8
    assert (make_divisions(eight, reach, method="milp").solve.count, make_divisions(eight, reach, method="milp").solve.cost) == (4, 120)
    auto = make_divisions(eight, reach)                                # small enough: both run, best kept
    assert auto.solve.method == "milp" and [c.method for c in auto.compared] == ["graph"]
    assert auto.compared[0].count == 4 and auto.compared[0].cost >= 120


def test_a_ring_layer_never_crosses_its_hole():
    mask = np.ones((9, 9), bool)
    mask[2:7, 2:7] = False
    cells = cells_of(mask)
    for method in ("graph", "milp"):
        ld = make_divisions(cells, placement_reach(), method=method)
        check_divisions(cells, ld.divisions, placement_reach().radius, 29)


def test_two_components_are_never_mixed():
    cells = [(0, 0, 3), (1, 0, 3), (5, 0, 3), (6, 0, 3)]
    ld = make_divisions(cells, placement_reach(), method="milp")
    assert ld.solve.count == 2 and {frozenset(d.cells) for d in ld.divisions} == {
        frozenset(cells[:2]), frozenset(cells[2:])}


def test_big_layer_uses_the_graph_method():
    cells = [(x, y, 0) for x in range(20) for y in range(20)]
    ld = make_divisions(cells, placement_reach(), milp_max_cells=100)
    assert ld.solve.method == "graph" and ld.solve.count == 16    # 400 / 25: a perfect 5 x 5 tiling


def test_no_incumbent_is_an_error_and_auto_falls_back():
    cells = structures.pyramid().layer(0)
    with pytest.raises(SolverError, match="no incumbent"):
        milp_divisions(LayerGraph(cells), placement_reach(), 29, time_limit=1e-6)
    ld = make_divisions(cells, placement_reach(), time_limit=1e-6)
    assert ld.solve.method == "graph" and "no incumbent" in ld.solve.note


def test_bad_options():
    cells = [(0, 0, 0)]
    with pytest.raises(InvalidInputError, match="unknown division method"):
        make_divisions(cells, placement_reach(), method="kmeans")
    with pytest.raises(InvalidInputError, match="max division size"):
        make_divisions(cells, placement_reach(), max_size=30)
    with pytest.raises(InvalidInputError, match="one layer"):
        graph_divisions(LayerGraph([(0, 0, 0), (0, 0, 1)]), placement_reach(), 29)


def test_a_lid_over_a_closed_cavity_is_one_division_and_an_open_overhang_is_not():
    """The top of a closed box (its middle over the cavity, every side of it closed by the layer)
    becomes one division with the rim it rests on (`merge_lids`); a pillar beside it keeps its own.
    The bridge's deck (over open space, but open at its sides) keeps the divisions it had."""
    w = 8
    box = {(x, y, z) for x in range(w) for y in range(w) for z in range(3)
           if z != 1 or x in (0, w - 1) or y in (0, w - 1)}
    pillar = {(10, 0, z) for z in range(3)}
    s = Structure.from_cells(box | pillar)
    rests = lambda c: c[2] == 0 or (c[0], c[1], c[2] - 1) in s        # noqa: E731
    reach = placement_reach()
    top = make_divisions(s.layer(2), reach, method="graph")
    assert len(top.divisions) > 2                                      # reach-sized: several over the lid
    merged = merge_lids(top, rests)
    lid = [d for d in merged.divisions if len(d.cells) > 1]
    assert len(merged.divisions) == 2 and len(lid) == 1 and set(lid[0].cells) == {c for c in box if c[2] == 2}
    assert lid[0].centre in lid[0].cells and "1 lid(s) over a closed cavity" in merged.solve.note
    assert merged.solve.count == len(top.divisions)                   # the solver's record, as it was
    bridge = structures.get("bridge")
    for z in range(bridge.layers):
        ld = make_divisions(bridge.layer(z), reach, method="graph")
        assert merge_lids(ld, lambda c: c[2] == 0 or (c[0], c[1], c[2] - 1) in bridge) == ld
