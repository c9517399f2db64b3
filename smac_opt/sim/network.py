"""The smart-block network: face-adjacent blocks flooding messages (paper §III-C, §V-B).

Each block talks to the blocks touching its six faces over NFC. A message
is flooded: a block that hears a message for the first time re-broadcasts it
on all its faces after one hop latency. The paper measured a 62-byte packet
exchanged in 0.5 s on average (992 bit/s); with a home block at (0, 0, 0) a
message from (x, y, z) takes x + y + z hops. Heartbeats (paper §III-D):
every block polls its neighbours each ``heartbeat_period_s``; a neighbour
silent for ``heartbeat_timeout_s`` is reported failed and the poller's LEDs
flash red.

Queries travel one route: from the asking block down the hop gradient to
the home block, and the reply back (`hops_from` keeps each gradient up to
date as blocks join, in time proportional to the blocks whose distance
changes). Announcements are floods, as in the paper; `announce` counts a
flood's messages and its hops to the home without stepping through it.

Time is simulated seconds on a SimPy environment, deterministic for a
given sequence of calls.
"""

from __future__ import annotations

import enum
import logging
from collections import Counter
from dataclasses import dataclass, field

import networkx as nx
import simpy

from ..errors import InvalidInputError
from ..lattice import DIRECTIONS, Cell, Structure, offset

log = logging.getLogger(__name__)

PAPER_PACKET_BYTES = 62
PAPER_HOP_LATENCY_S = 0.5
"""Average time for two blocks to exchange a 62-byte packet (paper §V-B): 992 bit/s."""


class Led(enum.Enum):
    """LED states of a block (paper §III-C)."""

    INCORPORATED = "green"
    WAITING = "flashing yellow"
    NEIGHBOUR_FAILED = "flashing red"


@dataclass(frozen=True)
class NetworkConfig:
    """Timing of the block network, in seconds and bytes."""

    hop_latency_s: float = PAPER_HOP_LATENCY_S
    packet_bytes: int = PAPER_PACKET_BYTES
    heartbeat_period_s: float = 10.0
    heartbeat_timeout_s: float = 2.0

    def __post_init__(self) -> None:
        if not self.hop_latency_s > 0 or not self.heartbeat_period_s > 0 or not self.heartbeat_timeout_s > 0:
            raise InvalidInputError("network latencies and heartbeat period/timeout must be positive seconds")
        if self.heartbeat_timeout_s >= self.heartbeat_period_s:
            raise InvalidInputError("heartbeat timeout must be shorter than its period")
        if self.packet_bytes < 1:
            raise InvalidInputError("packet_bytes must be at least 1")

    @property
    def bit_rate(self) -> float:
        """Bits per second on one face link."""
        return 8 * self.packet_bytes / self.hop_latency_s


@dataclass
class Delivery:
    """When and over how many hops one flooded message reached each block."""

    origin: Cell
    sent_at: float
    arrival: dict[Cell, float] = field(default_factory=dict)
    hops: dict[Cell, int] = field(default_factory=dict)


class BlockNetwork:
    """Blocks of a structure wired by shared faces, simulated on a SimPy environment."""

    def __init__(self, structure: Structure, env: simpy.Environment | None = None,
                 config: NetworkConfig = NetworkConfig()):
        self._setup(structure.cells, env, config)

    @classmethod
    def from_cells(cls, cells, env: simpy.Environment | None = None,
                   config: NetworkConfig = NetworkConfig()) -> BlockNetwork:
        """A network of blocks at any cells, floor blocks (z = -1) included."""
        net = cls.__new__(cls)
        net._setup(cells, env, config)
        return net

    def _setup(self, cells, env, config) -> None:
        self.env = env or simpy.Environment()
        self.config = config
        cells = [tuple(c) for c in cells]
        present = set(cells)
        self.graph = nx.Graph()
        self.graph.add_nodes_from(cells)
        self.graph.add_edges_from((c, n) for c in cells for d in DIRECTIONS[::2] if (n := offset(c, d)) in present)
        self.online: dict[Cell, bool] = {c: True for c in cells}
        self.led: dict[Cell, Led] = {c: Led.INCORPORATED for c in cells}
        self.messages = 0
        self.bytes = 0
        self.sent: Counter[str] = Counter()   # messages by kind: query, announcement, heartbeat
        self.queries = self.query_hops = 0    # queries routed, and their hops one way in all
        self._declared: set[tuple[Cell, Cell]] = set()
        self._declared_events: dict[Cell, simpy.Event] = {}
        self._fields: dict[Cell, dict[Cell, int]] = {}   # origin -> hops of every block it reaches
        self._components: _Components | None = None       # while every block is online

    # ---- structure changes ----------------------------------------------------
    def add_block(self, cell: Cell) -> None:
        """A newly placed block joins the network (LEDs yellow until it is announced)."""
        if cell in self.graph:
            raise InvalidInputError(f"block {list(cell)} is already in the network")
        self.graph.add_node(cell)
        self.graph.add_edges_from((cell, n) for d in DIRECTIONS if (n := offset(cell, d)) in self.graph)
        self.online[cell] = True
        self.led[cell] = Led.WAITING
        for field_ in self._fields.values():
            _relax(self.graph, self.online, field_, cell)
        if self._components is not None:
            self._components.add(cell, list(self.graph.neighbors(cell)))

    def remove_block(self, cell: Cell) -> None:
        """A block is taken out of the structure. Its neighbours forget it: one that saw it fail
        turns green again unless it still sees another failed neighbour."""
        self._require(cell)
        neighbours = list(self.graph.neighbors(cell))
        self.graph.remove_node(cell)
        del self.online[cell], self.led[cell]
        self._declared = {(a, b) for a, b in self._declared if cell not in (a, b)}
        self._declared_events.pop(cell, None)
        self._forget_routes()
        for n in neighbours:
            if self.led[n] is Led.NEIGHBOUR_FAILED and not self.failed_seen_by(n):
                self.led[n] = Led.INCORPORATED

    def fail(self, cell: Cell) -> None:
        """The block stops answering (dead battery, fault, removal)."""
        self._require(cell)
        self.online[cell] = False
        self._forget_routes()

    def _forget_routes(self) -> None:
        """Blocks left or went offline: gradients and components are recomputed when next asked."""
        self._fields.clear()
        self._components = None

    # ---- flooding ----------------------------------------------------------------
    def flood(self, origin: Cell) -> simpy.Process:
        """Flood one message from ``origin``; the process's value is a `Delivery`.

        Every online block that hears it re-broadcasts once on all its faces,
        so it reaches each block along a shortest path of online blocks.
        """
        self._require(origin)
        return self.env.process(self._flood(origin))

    def _flood(self, origin: Cell):
        delivery = Delivery(origin, self.env.now, {origin: self.env.now}, {origin: 0})
        frontier = [origin]
        while frontier:
            heard: list[Cell] = []
            for cell in frontier:
                for n in self.graph.neighbors(cell):
                    self._count("announcement", 1)
                    if self.online[n] and n not in delivery.hops and n not in heard:
                        heard.append(n)
            if not heard:
                break
            yield self.env.timeout(self.config.hop_latency_s)
            for n in sorted(heard):
                delivery.arrival[n] = self.env.now
                delivery.hops[n] = delivery.hops[frontier[0]] + 1
            frontier = sorted(heard)
        return delivery

    def hops(self, a: Cell, b: Cell) -> int:
        """Hops of a flooded message from ``a`` to ``b`` over online blocks."""
        online = self.graph.subgraph(c for c, up in self.online.items() if up)
        try:
            return nx.shortest_path_length(online, a, b)
        except (nx.NetworkXNoPath, nx.NodeNotFound):
            raise InvalidInputError(f"no online route from {list(a)} to {list(b)}") from None

    def hops_from(self, origin: Cell, cell: Cell) -> int | None:
        """Hops from ``origin`` to ``cell`` over online blocks (None: no route). The gradient from
        ``origin`` is kept and updated as blocks join, so asking again costs a lookup."""
        field_ = self._fields.get(origin)
        if field_ is None:
            field_ = self._fields[origin] = {}
            if self.online.get(origin):
                field_[origin] = 0
                _relax(self.graph, self.online, field_, origin)
        return field_.get(cell)

    def route(self, a: Cell, b: Cell, tries=None) -> int | None:
        """Send a query from ``a`` to ``b`` and the reply back along the hop gradient; counts the
        messages (``tries``: sends per hop, one list entry per hop there and back, default one each).
        Returns the hops one way, or None when there is no route."""
        hops = self.hops_from(b, a)
        if hops is None:
            return None
        self._count("query", 2 * hops if tries is None else sum(tries))
        self.queries += 1
        self.query_hops += hops
        return hops

    def announce(self, origin: Cell, home: Cell) -> int | None:
        """Count the messages of a flood from ``origin`` (as `flood` sends them: every block it reaches
        repeats it once on each of its faces) without stepping through it; returns its hops to
        ``home`` (None: it does not get there)."""
        self._require(origin)
        if all(self.online.values()):
            if self._components is None:
                self._components = _Components(self.graph)
            sends = 2 * self._components.edges_with(origin)
        else:
            reached = {origin}
            frontier = [origin]
            while frontier:
                frontier = [n for c in frontier for n in self.graph.neighbors(c)
                            if self.online[n] and n not in reached and not reached.add(n)]
            sends = sum(self.graph.degree(c) for c in reached)
        self._count("announcement", sends)
        return self.hops_from(home, origin)

    def _count(self, kind: str, messages: int) -> None:
        self.messages += messages
        self.bytes += messages * self.config.packet_bytes
        self.sent[kind] += messages

    def latency(self, a: Cell, b: Cell) -> float:
        """Seconds for a flooded message from ``a`` to reach ``b``."""
        return self.hops(a, b) * self.config.hop_latency_s

    # ---- heartbeats ----------------------------------------------------------------
    def start_heartbeats(self, cells=None, *, until_declared: Cell | None = None) -> None:
        """Start the neighbour polls of ``cells`` (default every block). With ``until_declared``,
        each poll ends once it has declared that block failed (so a simulation can finish)."""
        for cell in sorted(self.graph.nodes if cells is None else cells):
            self.env.process(self._heartbeat(cell, until_declared))

    def declared(self, cell: Cell) -> simpy.Event:
        """An event that fires when a neighbour first declares ``cell`` failed."""
        if cell not in self._declared_events:
            self._declared_events[cell] = self.env.event()
        return self._declared_events[cell]

    def failed_seen_by(self, cell: Cell) -> tuple[Cell, ...]:
        """Neighbours ``cell`` has declared failed."""
        return tuple(sorted(n for n in self.graph.neighbors(cell) if (cell, n) in self._declared))

    def _heartbeat(self, cell: Cell, until_declared: Cell | None = None):
        """Poll each neighbour every period; one silent past the timeout is declared failed."""
        while self.online.get(cell) and (cell, until_declared) not in self._declared:
            yield self.env.timeout(self.config.heartbeat_period_s)
            if not self.online.get(cell):  # failed, or taken out
                return
            neighbours = sorted(self.graph.neighbors(cell))
            self._count("heartbeat", len(neighbours))
            silent = [n for n in neighbours if not self.online[n] and (cell, n) not in self._declared]
            if silent:
                yield self.env.timeout(self.config.heartbeat_timeout_s)
                self._declared.update((cell, n) for n in silent)
                self.led[cell] = Led.NEIGHBOUR_FAILED
                for n in silent:
                    event = self.declared(n)
                    if not event.triggered:
                        event.succeed()
                log.info("t=%.1f s: block %s declares %s failed", self.env.now, cell, silent)

    def _require(self, cell: Cell) -> None:
        if cell not in self.graph:
            raise InvalidInputError(f"no block at {list(cell)}")


def _relax(graph: nx.Graph, online: dict[Cell, bool], field_: dict[Cell, int], cell: Cell) -> None:
    """Bring the hop field ``field_`` up to date after ``cell`` joined (or was seeded): give it its
    distance from its neighbours', then shorten the distances it shortens, breadth first."""
    if not online.get(cell):
        return
    if cell not in field_:
        known = [field_[n] for n in graph.neighbors(cell) if n in field_]
        if not known:
            return
        field_[cell] = min(known) + 1
    frontier = [cell]
    while frontier:
        nxt = []
        for c in frontier:
            d = field_[c] + 1
            for n in graph.neighbors(c):
                if online[n] and field_.get(n, d + 1) > d:
                    field_[n] = d
                    nxt.append(n)
        frontier = nxt


class _Components:
    """Connected components of an all-online network and the links inside each (union-find)."""

    def __init__(self, graph: nx.Graph):
        self._parent: dict[Cell, Cell] = {}
        self._edges: dict[Cell, int] = {}
        for cell in graph.nodes:
            self._parent[cell], self._edges[cell] = cell, 0
        for a, b in graph.edges:
            self._link(a, b)

    def add(self, cell: Cell, neighbours: list[Cell]) -> None:
        self._parent[cell], self._edges[cell] = cell, 0
        for n in neighbours:
            self._link(cell, n)

    def edges_with(self, cell: Cell) -> int:
        """Links in the component of ``cell``."""
        return self._edges[self._find(cell)]

    def _find(self, cell: Cell) -> Cell:
        root = cell
        while self._parent[root] != root:
            root = self._parent[root]
        while self._parent[cell] != root:
            self._parent[cell], cell = root, self._parent[cell]
        return root

    def _link(self, a: Cell, b: Cell) -> None:
        """One more link, between ``a`` and ``b``: their components merge."""
        ra, rb = self._find(a), self._find(b)
        if ra != rb:
            self._parent[rb] = ra
            self._edges[ra] += self._edges.pop(rb)
        self._edges[ra] += 1
