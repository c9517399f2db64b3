"""Routed queries and counted floods in the block network (sim.network).

Oracles: networkx breadth-first distances over the online blocks (for the gradient kept up to
date block by block), and the stepping flood `BlockNetwork.flood` run on a twin network (for the
messages `announce` counts without stepping).
"""

from __future__ import annotations

import networkx as nx
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from smac_opt import structures
from smac_opt.sim.network import BlockNetwork

cells = st.tuples(st.integers(0, 4), st.integers(0, 4), st.integers(0, 3))


def _bfs(net: BlockNetwork, origin) -> dict:
    online = net.graph.subgraph(c for c, up in net.online.items() if up)
    return dict(nx.single_source_shortest_path_length(online, origin)) if net.online.get(origin) else {}


@settings(max_examples=80, deadline=None)
@given(st.lists(cells, min_size=2, max_size=40, unique=True), st.data())
def test_the_kept_gradient_equals_a_fresh_breadth_first_search(order, data):
    home = order[0]
    net = BlockNetwork.from_cells([home])
    assert net.hops_from(home, home) == 0
    for k, cell in enumerate(order[1:], 1):
        net.add_block(cell)
        if data.draw(st.booleans(), label="fail or take out one"):
            gone = data.draw(st.sampled_from(order[1:k + 1]), label="which")
            if gone in net.graph:
                net.fail(gone) if data.draw(st.booleans(), label="fail") else net.remove_block(gone)
        expected = _bfs(net, home)
        assert {c: net.hops_from(home, c) for c in net.graph.nodes} == {c: expected.get(c) for c in net.graph.nodes}


@settings(max_examples=60, deadline=None)
@given(st.lists(cells, min_size=1, max_size=30, unique=True), st.sets(st.integers(0, 29), max_size=5))
def test_an_announcement_counts_the_messages_of_the_stepping_flood(blocks, offline):
    counted, stepped = BlockNetwork.from_cells(blocks), BlockNetwork.from_cells(blocks)
    for k in offline:
        if 0 < k < len(blocks):  # the origin, blocks[0], stays online
            counted.fail(blocks[k])
            stepped.fail(blocks[k])
    home = blocks[-1]
    hops = counted.announce(blocks[0], home)
    delivery = stepped.env.run(stepped.flood(blocks[0]))
    assert counted.messages == stepped.messages and counted.bytes == stepped.bytes
    assert hops == delivery.hops.get(home)
    assert counted.sent == {"announcement": stepped.messages}


def test_announcements_stay_exact_as_blocks_join_one_by_one():
    plane = structures.plane(6, 6).cells
    counted, stepped = BlockNetwork.from_cells(plane[:1]), BlockNetwork.from_cells(plane[:1])
    for cell in plane[1:]:
        for net in (counted, stepped):
            net.add_block(cell)
        counted.announce(cell, plane[0])
        stepped.env.run(stepped.flood(cell))
        assert counted.messages == stepped.messages


def test_a_query_is_two_messages_a_hop_and_lost_ones_are_sent_again():
    net = BlockNetwork(structures.plane(10, 1))
    assert net.route((9, 0, 0), (0, 0, 0)) == 9 and net.messages == 18 and net.bytes == 18 * 62
    assert net.route((9, 0, 0), (0, 0, 0), tries=[1] * 17 + [3]) == 9 and net.messages == 18 + 20
    assert net.sent == {"query": 38}
    net.fail((5, 0, 0))
    assert net.route((9, 0, 0), (0, 0, 0)) is None and net.messages == 38  # nothing to route over


def test_a_build_reports_its_messages_by_kind():
    from smac_opt.planning import plan_construction
    from smac_opt.sim import simulate
    from smac_opt.site import Site

    s = structures.plane(4, 4)
    r = simulate(plan_construction(s, site=Site.default(s, 2), name="plane4"))
    assert r.success and set(r.messages_by_kind) == {"announcement", "query"}
    assert sum(r.messages_by_kind.values()) == r.messages and r.bytes == 62 * r.messages
    assert r.messages_by_kind["query"] % 2 == 0  # no loss: one message per hop there and one back
    assert r.to_dict()["messages_by_kind"] == r.messages_by_kind
    # the paper's route: 2 x hops a query, within issue 12's 2 x (mean hops + 1)
    q = r.to_dict()["queries"]
    assert q["count"] > 0 and q["messages_per_query"] == pytest.approx(2 * q["mean_hops"], abs=1e-3)
    assert q["count"] * q["messages_per_query"] == pytest.approx(r.messages_by_kind["query"], rel=1e-3)


def test_a_robot_queries_the_nearest_of_several_home_blocks():
    import dataclasses

    from smac_opt import plan_construction, replay, simulate
    from smac_opt.site import Site, feed_layout

    s = structures.plane(8, 8)
    site = Site.default(s, 2, feeds=feed_layout("sides", s))          # a home block under each feed
    assert len(site.homes) == 4
    plan = plan_construction(s, site=site)
    many = simulate(plan)
    one = simulate(dataclasses.replace(plan, site=dataclasses.replace(site, homes=site.homes[:1])))
    for r in (many, one):
        assert r.success and replay(r.events).ok
    # the same plan, so the same Updates; each asks no further than the one home, and some ask less
    assert many.messages_by_kind["query"] < one.messages_by_kind["query"]
