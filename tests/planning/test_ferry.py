"""Ferry network: territories, division adjacency, routes from the feeding division, hand-off order."""

from __future__ import annotations

import networkx as nx
import numpy as np

from smac_opt import structures
from smac_opt.planning import Site, make_divisions, placement_reach
from smac_opt.planning.ferry import FerryNetwork
from smac_opt.navigation.surface import Surface


def network(feeds=((-1, -1),)):
    s = structures.plane()                                   # 10 x 10 -> four 5 x 5 divisions
    site = Site.default(s, 2, feeds=list(feeds))
    divs = make_divisions(s.layer(0), placement_reach(), method="graph").divisions
    surface = Surface(site.floor, np.zeros(site.floor.shape, dtype=int))
    by_id = {i: (d.cells, d.centre) for i, d in enumerate(divs)}
    feed_of = {i: 0 for i in by_id}
    return FerryNetwork(surface, by_id, site.feeds, feed_of), by_id, site


def test_territories_tile_the_floor_and_contain_their_division():
    net, divs, site = network()
    assert net.territory.shape == site.floor.shape and (net.territory >= 0).all()
    for i, (cells, _) in divs.items():
        assert all(net.territory_of(c[:2]) == i for c in cells)
    # the four quadrants: each touches two others (no diagonal adjacency on a 4-connected floor)
    assert nx.is_connected(net.graph) and sorted(d for _, d in net.graph.degree) == [2, 2, 2, 2]


def test_routes_start_at_the_feeding_division():
    net, divs, _ = network()
    feeding = net.territory_of((-1, -1))
    assert net.feeding == (feeding,)
    assert divs[feeding][1] == (2, 2, 0)                     # the quadrant at the feed's corner
    for i, route in net.routes.items():
        assert route[0] == feeding and route[-1] == i and nx.is_path(net.graph, list(route))
    far = next(i for i, (_, c) in divs.items() if c == (7, 7, 0))
    assert len(net.routes[far]) == 3                         # two hops to the opposite corner


def test_handoffs_sit_on_the_upstream_border_nearest_the_next_centre():
    net, divs, _ = network()
    u = net.feeding[0]
    s = next(i for i in net.graph.neighbors(u))
    cand = net.handoff_candidates(u, s)
    assert len(cand) == len(set(cand)) == int((net.territory == u).sum() + (net.territory == s).sum())
    first = cand[0]
    assert net.territory_of(first) == u
    assert any(net.territory_of((first[0] + dx, first[1] + dy)) == s for dx, dy in ((1, 0), (-1, 0), (0, 1), (0, -1)))
    cs = divs[s][1]
    border = [c for c in cand if net.territory_of(c) == u and any(
        0 <= c[0] + dx - net.floor.x0 < net.floor.shape[0] and 0 <= c[1] + dy - net.floor.y0 < net.floor.shape[1]
        and net.territory_of((c[0] + dx, c[1] + dy)) == s for dx, dy in ((1, 0), (-1, 0), (0, 1), (0, -1)))]
    assert cand[:len(border)] == tuple(border)
    d2 = [(c[0] - cs[0]) ** 2 + (c[1] - cs[1]) ** 2 for c in border]
    assert d2 == sorted(d2)


def test_two_feeds_give_two_feeding_divisions():
    net, _, _ = network(feeds=((-1, -1), (10, 10)))
    assert len(set(net.feeding)) == 2
