"""Construction plans (paper §IV-A): every blueprint cell placed once, every placement supported
when it happens, faces never shared or covered, ferry chains well formed, JSON round trip.

`replay` re-executes a plan with its own occupancy model, independent of the planner's
`BuildState`, and asserts the physical rules task by task.
"""

from __future__ import annotations

import json
import math
from collections import defaultdict

import networkx as nx
import pytest
from conftest import blueprint_entries
from hypothesis import HealthCheck, given, settings
from lattice_strategies import structures as random_structures

from smac_opt import structures
from smac_opt.design import InchwormGeometry
from smac_opt.errors import InfeasiblePlanError, InvalidInputError, UnachievableStructureError
from smac_opt.formats import read_npy
from smac_opt.kinematics import Dock
from smac_opt.kinematics.docking import Carry
from smac_opt.kinematics.ik import solve_ik_docks
from smac_opt.lattice import Direction, Face, Structure
from smac_opt.planning import (ConstructionPlan, Site, is_achievable, make_divisions, placement_reach,
                               plan_construction)


def ik_reaches(geometry: InchwormGeometry, stance: Face, grip: Face) -> bool:
    """Some dowel yaw docks a held block's male face on ``grip`` from ``stance`` (analytic IK)."""
    res = solve_ik_docks(geometry, Dock(stance, 0), [Dock(grip, yaw) for yaw in range(4)], carrying=Carry.TIP)
    return any(r.reachable for r in res)


def replay(plan: ConstructionPlan, blueprint: Structure, geometry: InchwormGeometry | None = None) -> dict:
    """Execute ``plan`` in ``seq`` order, asserting every rule; returns counts."""
    geometry = geometry or InchwormGeometry.paper()
    fl = plan.site.floor
    cells = set(blueprint.cells)
    built: set = set()
    loose: dict = {}
    stance = dict(enumerate(plan.site.robot_starts))
    holding: dict = {}                       # robot -> block it carries
    journey = defaultdict(list)
    builds = defaultdict(int)
    counts = defaultdict(int)
    layer_of = {}

    def solid(c):
        return c in built or (c[2] < 0 and fl.x0 <= c[0] <= fl.x1 and fl.y0 <= c[1] <= fl.y1)

    def occupied(c):
        return solid(c) or c in loose

    tasks = plan.tasks()
    assert [t.seq for t in tasks] == list(range(len(tasks)))
    for t in tasks:
        f = t.stance
        assert f.direction is Direction.PZ and solid(f.cell), t
        assert not occupied(f.facing_cell), f"stance covered: {t}"
        assert all(g != f for r, g in stance.items() if r != t.robot), f"shared face: {t}"
        if t.cell is not None:  # the grip, by the closed-form IK alone (no planner code)
            grip = t.attach if t.kind == "place" else Face((t.cell[0], t.cell[1], t.cell[2] - 1), Direction.PZ)
            assert t.in_reach and ik_reaches(geometry, f, grip), f"grip out of reach: {t}"
        stance[t.robot] = f
        counts[(t.kind, t.purpose)] += 1
        if t.kind == "move":
            continue
        c = t.cell
        journey[t.block].append((t.kind, t.purpose, t.robot, c))
        if t.kind == "pick":
            assert t.robot not in holding, t
            if t.purpose == "feed":
                assert (c[0], c[1]) in plan.site.feeds and not occupied(c) and solid((c[0], c[1], c[2] - 1)), t
            else:
                assert loose.pop(c) == t.block, t
            holding[t.robot] = t.block
            continue
        assert holding.pop(t.robot) == t.block, t
        assert not occupied(c), f"target occupied: {t}"
        assert solid(t.attach.cell) and t.attach.facing_cell == c, f"unsupported: {t}"
        assert all((g.cell[0], g.cell[1]) != (c[0], c[1]) for g in stance.values()), f"robot under block: {t}"
        if t.purpose == "handoff":
            # never on a cell still to build in the current layer or below
            assert not (c in cells and c not in built and c[2] <= t.layer), f"hand-off blocks a cell: {t}"
            loose[c] = t.block
        else:
            assert c in cells, t
            builds[c] += 1
            built.add(c)
            layer_of[c] = t.layer
    assert not loose and not holding
    assert built == cells and set(builds.values()) == {1}        # every cell exactly once
    assert all(layer_of[c] == c[2] for c in cells)
    for legs in journey.values():                                # feed -> (hand-off)* -> build, paired legs
        kinds = [(k, p) for k, p, _, _ in legs]
        assert kinds[0] == ("pick", "feed") and kinds[-1] == ("place", "build")
        assert kinds[1:-1] == [("place", "handoff"), ("pick", "handoff")] * ((len(legs) - 2) // 2)
        for (_, _, r1, _), (_, _, r2, _) in zip(legs[::2], legs[1::2]):
            assert r1 == r2                                      # one robot carries each leg
    return dict(counts)


def check_structure_of_plan(plan: ConstructionPlan):
    for layer in plan.layers:
        ids = [d.id for d in layer.divisions]
        assert [d.rank for d in layer.divisions] == list(range(len(ids)))
        assert [d.priority for d in layer.divisions] == sorted(d.priority for d in layer.divisions)
        g = nx.Graph(layer.adjacency)
        g.add_nodes_from(ids)
        cellset = {c for d in layer.divisions for c in d.cells}
        lg = nx.Graph()
        lg.add_nodes_from(cellset)
        lg.add_edges_from((c, n) for c in cellset for n in [(c[0] + 1, c[1], c[2]), (c[0], c[1] + 1, c[2])]
                          if n in cellset)
        for d in layer.divisions:
            assert 1 <= len(d.cells) <= plan.max_division_size and d.centre in d.cells
            assert nx.is_connected(lg.subgraph(d.cells))
            assert all(math.hypot(c[0] - d.centre[0], c[1] - d.centre[1]) <= plan.reach_radius + 1e-9
                       for c in d.cells)
            assert d.route[-1] == d.id and nx.is_path(g, list(d.route))
            assert all(t.division == d.id and t.robot == d.robot for t in d.tasks)
        starts = {}
        for d in layer.divisions:                 # one feeding division per feed: routes share their start
            assert starts.setdefault(d.feed, d.route[0]) == d.route[0]
        for rnd in layer.rounds:
            k = len(rnd.divisions)
            assert len(rnd.auction.pairs) == len(rnd.optimal.pairs) == k <= plan.robots
            assert rnd.optimal.key <= rnd.auction.key
            assert len(rnd.idle) == plan.robots - k


def test_pyramid_plan_with_the_paper_numbers():
    s = structures.pyramid()
    plan = plan_construction(s, 4, name="pyramid")
    assert plan.blocks == 316 and len(plan.layers) == 5
    counts = [len(layer.divisions) for layer in plan.layers]
    assert counts == [4, 4, 4, 3, 1]                                               # MILP optima
    assert all(layer.solve.method == "milp" and layer.solve.status == "optimal" for layer in plan.layers)
    # 29 = cells within 3.012 of a centre; the 10 x 10 layers meet the capacity bound ceil(100 / 29) = 4,
    # so there the optimum holds without the MILP; no layer is below its bound
    assert plan.max_division_size == disk_cells(plan.reach_radius) == 29
    bounds = [math.ceil(len(s.layer(z)) / 29) for z in range(5)]
    assert all(k >= b for k, b in zip(counts, bounds)) and counts[:2] == bounds[:2]
    assert [len(layer.rounds) for layer in plan.layers] == [1, 1, 1, 1, 1]
    counts = replay(plan, s)
    assert counts[("place", "build")] == 316 and counts[("pick", "feed")] == 316
    assert counts[("place", "handoff")] == counts[("pick", "handoff")] > 0          # ferrying happens
    check_structure_of_plan(plan)
    assert plan.summary()["out_of_reach"] == 0


@pytest.mark.parametrize("name", ["plane", "castle", "stairs", "cube"])
@pytest.mark.parametrize("feeding", ["brigade", "lean"])
def test_builtin_plans_replay(name, feeding):
    s = structures.get(name)
    plan = plan_construction(s, 3, claim="optimal", divisions="graph", name=name, feeding=feeding)
    replay(plan, s)
    check_structure_of_plan(plan)


# The paper's robot (B = C = 1.506 L, 3.0-cell reach) cannot set the third block of a 1x1 pillar
# from the floor (3.16 L between the ankles), nor carry a block up a sheer wall 4 blocks high:
# refused at plan time (`planning.repair` then plans them with temporary blocks), naming the block.
@pytest.mark.parametrize("name, cell", [("arch", (0, 0, 2)), ("tower", (1, 1, 4))])
def test_builtins_the_paper_robot_cannot_build_are_refused_at_plan_time(name, cell):
    with pytest.raises(InfeasiblePlanError) as info:
        plan_construction(structures.get(name), 3, claim="optimal", divisions="graph", name=name)
    (refused,) = info.value.cells
    assert refused == cell and f"at {list(refused)}" in str(info.value)
    assert "out_of_reach" in str(info.value) or "outside_leg_plane" in str(info.value)


def test_the_temple_is_built_by_one_robot_its_last_pillar_top_slid_in_from_the_front():
    """Each way onto the roof is a climb from the plinth between two columns onto one of them, and
    it is open only while the roof over both is: so the last roof block over a column cannot be set
    from the roof (measured: no carrying walk reaches it). It is slid in sideways instead, against
    its neighbour in the roof, from the front faces of the columns and the roof edge, its bottom
    over the column's top (`BuildState.attach_faces`, ``sideways``). The simulated build replays
    clean from its log; measured: 13.6 h, 1 sideways placement over a column."""
    from smac_opt.sim import replay as replay_log
    from smac_opt.sim import simulate

    s = structures.get("temple")
    plan = plan_construction(s, 1, divisions="graph", name="temple")     # robots on sides: the log
    cells = set(s.cells)                                                   # replay checks it, not `replay`
    slid = [t for t in plan.tasks() if t.kind == "place" and t.purpose == "build"
            and t.attach.direction is not Direction.PZ and (*t.cell[:2], t.cell[2] - 1) in cells]
    assert slid and all(t.cell[2] == 4 and t.stance.direction is not Direction.PZ for t in slid)
    result = simulate(plan)
    report = replay_log(result.events)
    assert result.success and result.blocks_placed == len(s) and report.ok, report.first()


@pytest.mark.parametrize("robots", [1, 3])
def test_a_deck_over_open_space_goes_in_an_order_that_leaves_each_block_a_grip(robots):
    """The bridge's deck between the piers is set sideways, each block held by the face opposite
    the one it goes against (paper §III-C): the order is searched so that no gap two cells wide
    (no room for the foot and its link) and no enclosed block is left. No temporary blocks."""
    s = structures.get("bridge")
    plan = plan_construction(s, robots, claim="optimal", divisions="graph", name="bridge")
    replay(plan, s)
    check_structure_of_plan(plan)
    builds = [t for t in plan.tasks() if t.kind == "place" and t.purpose == "build"]
    when = {t.cell: k for k, t in enumerate(builds)}
    sideways = [(k, t) for k, t in enumerate(builds) if t.attach.direction is not Direction.PZ]
    assert len(sideways) >= 8                                   # the span's 8 blocks at least
    for k, t in sideways:                                       # the cell its foot held it from was free
        held_from = tuple(2 * c - a for c, a in zip(t.cell, t.attach.cell))
        assert when.get(held_from, k + 1) > k, t


def test_a_layer_is_built_so_that_its_first_blocks_do_not_wall_in_its_last():
    """Steps 3, 6, 9 and 9 high, two deep, with a tenth layer on the 9s: a robot carrying a block
    climbs 3 at most, so the step up from the 6 must stay 9 until the rest of the tenth layer is
    set (from a stance on the 10s, reached over it), and is set last. Planned without stairs."""
    heights = {0: 3, 1: 6, 2: 10, 3: 10}
    s = Structure.from_cells([(x, y, z) for x, h in heights.items() for y in range(2) for z in range(h)])
    plan = plan_construction(s, 1, divisions="graph", name="wall")
    replay(plan, s)
    check_structure_of_plan(plan)
    top = [t.cell for t in plan.tasks() if t.kind == "place" and t.purpose == "build" and t.cell[2] == 9]
    assert top[-1][0] == 2 and top[0][0] == 3              # the step up (x = 2) goes last


@pytest.mark.parametrize("name", ["arch", "temple"])
def test_the_smac_code_robot_builds_them(name):
    """B = C = 2.143 L (the SMAC authors' robot code) reaches the pillar tops and the roof overhangs."""
    s, g = structures.get(name), InchwormGeometry.smac_code()
    plan = plan_construction(s, 3, claim="optimal", divisions="graph", name=name, geometry=g)
    replay(plan, s, g)


def test_the_smac_code_robot_climbs_the_sheer_tower_and_sets_its_top_from_the_sides():
    """It carries a block over climbs of up to 6 blocks between column tops (the paper's robot: 3),
    so the 2x2 tower's top two layers are out of reach from any top a carrying robot can get to;
    they are set from the tower's side faces (paper §V-A: the inchworm climbs vertically),
    and the simulated build replays clean from its log."""
    from smac_opt.sim import replay as replay_log
    from smac_opt.sim import simulate

    g = InchwormGeometry.smac_code()
    plan = plan_construction(structures.tower(), 3, divisions="graph", geometry=g)
    sideways = [t.cell for t in plan.tasks() if t.kind == "place" and t.stance.direction is not Direction.PZ]
    assert sideways and min(c[2] for c in sideways) >= 6         # measured: 5 placements, layers 6 and 7
    result = simulate(plan, g)
    report = replay_log(result.events)
    assert result.success and result.blocks_placed == 32 and report.ok, report.first()


def disk_cells(radius: float) -> int:
    """Lattice cells within ``radius`` (cells) of a centre cell, counted directly (Gauss circle)."""
    r = int(radius) + 1
    return sum(1 for dx in range(-r, r + 1) for dy in range(-r, r + 1) if dx * dx + dy * dy <= radius ** 2 + 1e-9)


def test_longer_links_give_fewer_divisions():
    """B = C = 2.143 L (the SMAC authors' code): reach B + C = 4.286 cells, 61-cell divisions, and the
    four nearest neighbours of a centre are too close to fold onto (placed from another block).
    Fewer divisions than the paper's links can have at all: each layer needs at least its MILP
    optimum (proven, gap 0; the MILP equals brute force on tiny layers in test_divisions.py), and
    the paper robot's optima sum to more than this plan's count."""
    s = structures.pyramid()
    g = InchwormGeometry.smac_code()
    plan = plan_construction(s, 3, geometry=g, divisions="graph")
    assert plan.reach_radius == pytest.approx(2 * 2.143, abs=1e-3)                    # (B + C) / L
    assert plan.max_division_size == disk_cells(plan.reach_radius) == 61
    counts = [len(layer.divisions) for layer in plan.layers]
    sizes = [len(s.layer(z)) for z in range(len(plan.layers))]
    longer, paper = placement_reach(g), placement_reach()
    optimum = [make_divisions(s.layer(z), longer, method="milp").solve for z in range(len(plan.layers))]
    paper_optimum = [make_divisions(s.layer(z), paper, method="milp").solve for z in range(len(plan.layers))]
    assert all(o.status == "optimal" and o.gap == pytest.approx(0.0, abs=1e-9) for o in optimum + paper_optimum)
    for n, k, best in zip(sizes, counts, optimum):
        assert k >= best.count >= math.ceil(n / 61)       # no partition beats the optimum or the capacity
        assert k <= best.count + 1                        # the graph method: within one of it on every layer
    assert sum(counts) < sum(o.count for o in paper_optimum)
    replay(plan, s, g)
    check_structure_of_plan(plan)


def test_fewer_robots_than_divisions_and_the_reverse():
    s = structures.pyramid()
    one = plan_construction(s, 1, divisions="graph")
    assert [len(layer.rounds) for layer in one.layers] == [4, 4, 4, 3, 1]            # one division per round
    replay(one, s)
    small = structures.plane(5, 5)                                                   # a single division
    many = plan_construction(small, 6, divisions="graph")
    (rnd,) = many.layers[0].rounds
    assert len(rnd.divisions) == 1 and len(rnd.idle) == 5
    assert rnd.optimal.max_cost == min(row[0] for row in rnd.costs)                  # nearest robot goes
    assert rnd.auction.max_cost == max(row[0] for row in rnd.costs)                  # the paper: farthest bids most
    replay(many, small)


def test_several_feeds_share_the_work():
    s = structures.plane(12, 12)
    site = Site.default(s, 4, feeds=[(-1, -1), (12, 12)])
    plan = plan_construction(s, site=site, divisions="graph")
    replay(plan, s)
    feeds_used = {t.cell[:2] for t in plan.tasks() if t.purpose == "feed"}
    assert feeds_used == {(-1, -1), (12, 12)}
    for d in plan.layers[0].divisions:          # fed from the nearer feed (flat floor: Manhattan)
        dist = [min(abs(c[0] - fx) + abs(c[1] - fy) for c in d.cells) for fx, fy in site.feeds]
        assert dist[d.feed] == min(dist)


def test_json_round_trip_and_determinism():
    s = structures.pyramid(base=6, steps=2)
    a = plan_construction(s, 3, divisions="graph", seed=7)
    back = ConstructionPlan.from_json(a.to_json())
    assert back == a
    b = plan_construction(s, 3, divisions="graph", seed=7)
    assert a.tasks() == b.tasks() and [layer.divisions for layer in a.layers] == [layer.divisions for layer in b.layers]
    c = plan_construction(s, 3, divisions="graph", seed=8)
    assert c.site.robot_starts != a.site.robot_starts
    with pytest.raises(InvalidInputError):
        ConstructionPlan.from_json("{not json")
    with pytest.raises(InvalidInputError):
        ConstructionPlan.from_json(json.dumps({"format": "other"}))


def test_unachievable_structure_names_its_cells():
    with pytest.raises(UnachievableStructureError, match=r"\[3, 0, 1\]") as info:
        plan_construction(structures.upside_down_l(), 2)
    assert info.value.cells == ((3, 0, 1), (3, 0, 2))


def test_bad_options():
    s = structures.plane(3, 3)
    with pytest.raises(InvalidInputError, match="claim"):
        plan_construction(s, 2, claim="lottery")
    with pytest.raises(InvalidInputError, match="division method"):
        plan_construction(s, 2, divisions="random")
    with pytest.raises(InvalidInputError, match="robot starts"):
        plan_construction(s, 3, site=Site.default(s, 2))


@settings(max_examples=20, suppress_health_check=[HealthCheck.filter_too_much, HealthCheck.too_slow])
@given(random_structures(max_side=5).filter(is_achievable))
def test_random_achievable_structures_plan_and_replay(s):
    """Each achievable structure is planned and replays, or is refused naming one of its cells."""
    try:
        plan = plan_construction(s, 2, divisions="graph")
    except InfeasiblePlanError as exc:
        assert len(exc.cells) == 1 and exc.cells[0] in s and ("grip" in str(exc) or "walk" in str(exc))
        return
    replay(plan, s)
    check_structure_of_plan(plan)


# the rest of the blueprints (StairwayToHeaven, sofa, temple: 30-40 s each) are in benchmarks/buildable.py
@pytest.mark.parametrize("name", ["bed", "empire", "castle"])
def test_blueprint_plans(name, blueprint_dir):
    entry = next(e for e in blueprint_entries() if e["name"] == name)
    s = read_npy(blueprint_dir / entry["file"], up_axis=entry["up_axis"])
    if not is_achievable(s):
        with pytest.raises(UnachievableStructureError):
            plan_construction(s, 4, name=entry["name"])
        return
    if name == "empire":  # a 13-block sheer wall (column heights 6 -> 19): no robot carries a block up it
        with pytest.raises(InfeasiblePlanError, match="no carrying route"):
            plan_construction(s, 4, divisions="graph", name=entry["name"])
        return
    plan = plan_construction(s, 4, divisions="graph", name=entry["name"])
    assert plan.blocks == entry["blocks"]
    replay(plan, s)
    check_structure_of_plan(plan)


class _Remover:
    """A stand-in for `TaskBuilder.take_out`: refuses ``cell`` while any of ``until`` is still in."""

    def __init__(self, cell, until=()):
        self.cell, self.until, self.tried, self.out = cell, set(until), [], []

    def take_out(self, cell, pull):
        self.tried.append(cell)
        if cell == self.cell and (not self.until or self.until - set(self.out)):
            raise InfeasiblePlanError(f"no stance pulls {list(cell)}", [cell])
        self.out.append(cell)


def test_scaffold_that_cannot_come_out_yet_goes_after_what_can():
    """`plan._take_out`: when no robot can pull the next block of the removal order out, the
    nearest ones that may come out now go first, and it is tried again after them; a removal
    that would drop something (the `scaffold.removable` rule) is never tried."""
    from smac_opt.planning.plan import _take_out
    from smac_opt.planning.scaffold import Scaffold, removal_order

    def scaffold(s, cells):
        return Scaffold(tuple(cells), removal_order(s, cells), (), "test", "test", 0, None, 0.0)

    s = Structure.from_cells([(0, 0, 0), (0, 0, 1)])
    two = scaffold(s, [(1, 0, 1), (0, 1, 1)])                 # each held by the column alone
    assert [c for c, _ in two.removal] == [(1, 0, 1), (0, 1, 1)]
    builder = _Remover((1, 0, 1), until=[(0, 1, 1)])
    _take_out(builder, s, two)
    assert builder.out == [(0, 1, 1), (1, 0, 1)]
    # a chain held through its near end: only the far end may go first; refused, nothing else is tried
    chain = scaffold(s, [(1, 0, 1), (2, 0, 1), (3, 0, 1)])
    builder = _Remover((3, 0, 1))
    with pytest.raises(InfeasiblePlanError, match=r"no stance pulls \[3, 0, 1\]"):
        _take_out(builder, s, chain)
    assert builder.tried == [(3, 0, 1)] and builder.out == []
