"""Smart-block network: the paper's hop model, flooding counts, heartbeat detection time."""

from __future__ import annotations

import pytest
import simpy

from smac_opt import structures
from smac_opt.errors import InvalidInputError
from smac_opt.lattice import Structure
from smac_opt.sim import BlockNetwork, Led, NetworkConfig


def test_hop_model_on_the_papers_10_cube():
    net = BlockNetwork(structures.cube(10))
    delivery = net.env.run(net.flood((9, 9, 9)))
    # paper §V-B: a message from (x, y, z) needs x + y + z hops to a home block at (0, 0, 0)
    assert delivery.hops[(0, 0, 0)] == 27
    assert all(delivery.hops[c] == 27 - sum(c) for c in delivery.hops)
    # 27 hops x 0.5 s = 13.5 s (the paper quotes 15 s for this corner-to-corner trip)
    assert delivery.arrival[(0, 0, 0)] == pytest.approx(13.5)
    assert net.latency((9, 9, 9), (0, 0, 0)) == pytest.approx(13.5)
    assert NetworkConfig().bit_rate == pytest.approx(992.0)


def test_flooding_sends_once_per_face_link_and_direction():
    s = structures.plane(4, 3)
    net = BlockNetwork(s)
    net.env.run(net.flood((0, 0, 0)))
    assert net.messages == 2 * s.adjacent_pairs()  # every block broadcasts once on each shared face
    assert net.bytes == 62 * net.messages


def test_flooding_routes_around_an_offline_block():
    s = Structure.from_cells([(x, y, 0) for x in range(3) for y in range(3)])
    net = BlockNetwork(s)
    net.fail((1, 0, 0))
    delivery = net.env.run(net.flood((0, 0, 0)))
    assert (1, 0, 0) not in delivery.hops
    assert delivery.hops[(2, 0, 0)] == 4  # around through y = 1
    with pytest.raises(InvalidInputError, match="no block"):
        net.flood((5, 5, 5))


def test_heartbeat_detects_a_failed_block_within_one_period_plus_timeout():
    config = NetworkConfig(heartbeat_period_s=10.0, heartbeat_timeout_s=2.0)
    net = BlockNetwork(structures.tower(1, 3), config=config)
    net.start_heartbeats()
    net.env.run(until=15.0)
    net.fail((0, 0, 2))  # failed at t = 15 s; next poll at t = 20 s, declared at 22 s
    net.env.run(until=21.9)
    assert net.led[(0, 0, 1)] is Led.INCORPORATED
    net.env.run(until=22.1)
    assert net.led[(0, 0, 1)] is Led.NEIGHBOUR_FAILED
    assert net.failed_seen_by((0, 0, 1)) == ((0, 0, 2),)
    assert net.led[(0, 0, 0)] is Led.INCORPORATED  # not adjacent to the failed block


def test_new_blocks_wait_yellow_and_config_is_checked():
    net = BlockNetwork(structures.plane(2, 1))
    net.add_block((2, 0, 0))
    assert net.led[(2, 0, 0)] is Led.WAITING and net.hops((0, 0, 0), (2, 0, 0)) == 2
    with pytest.raises(InvalidInputError):
        net.add_block((2, 0, 0))
    with pytest.raises(InvalidInputError, match="shorter than its period"):
        NetworkConfig(heartbeat_period_s=1.0, heartbeat_timeout_s=2.0)


def test_a_removed_block_leaves_the_network_and_its_neighbours_turn_green_again():
    env = simpy.Environment()
    net = BlockNetwork.from_cells([(0, 0, 0), (1, 0, 0), (2, 0, 0)], env)
    net.fail((1, 0, 0))
    net.start_heartbeats([(0, 0, 0), (2, 0, 0)], until_declared=(1, 0, 0))
    env.run(until=30)
    assert net.led[(0, 0, 0)] is Led.NEIGHBOUR_FAILED and net.failed_seen_by((0, 0, 0)) == ((1, 0, 0),)
    net.remove_block((1, 0, 0))
    assert (1, 0, 0) not in net.graph and net.led[(0, 0, 0)] is net.led[(2, 0, 0)] is Led.INCORPORATED
    net.add_block((1, 0, 0))                  # the fresh block: yellow until announced, and wired in
    assert net.led[(1, 0, 0)] is Led.WAITING and net.hops((0, 0, 0), (2, 0, 0)) == 2
