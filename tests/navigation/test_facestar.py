"""Face*: every path re-validated from scratch, optimality against brute force, no path where none exists."""

from __future__ import annotations

import heapq
from collections import deque

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from smac_opt import structures
from smac_opt.design import InchwormGeometry
from smac_opt.errors import InvalidInputError, NoPathError
from smac_opt.kinematics import CollisionChecker, CollisionWorld, Dock, Stance, forward_kinematics
from smac_opt.kinematics.docking import Carry, Foot
from smac_opt.lattice import Direction as D
from smac_opt.lattice import Face, Structure
from smac_opt.navigation.facegraph import FaceGraph
from smac_opt.navigation.facestar import FaceStar, face_distance
from smac_opt.site import FloorExtent
from smac_opt.navigation.steps import StepChecker, StepQuery

G = InchwormGeometry.paper()
L = G.block_side
FLOOR = lambda x, y: Face((x, y, -1), D.PZ)  # noqa: E731


def revalidate(structure: Structure, path, standoff: float = 0.25 * L) -> None:
    """Check each step with kinematics primitives only: a fresh world, FK, joint limits, collisions."""
    world = CollisionWorld(structure, L, floor=True)
    lo, hi = np.asarray(G.joint_limits).T
    prev = None
    for k, s in enumerate(path.steps):
        if prev is not None:
            assert s.anchor == prev.target and s.source == prev.anchor and s.base_foot is prev.base_foot.other
            assert s.q_disengaged is not None
        stance = Stance(Dock(s.anchor, 0), s.base_foot, s.carrying)
        base = stance.base_sole(L)
        checker = CollisionChecker(G, world, stance)
        assert checker.stance_free
        poses = [(s.q_engaged, s.target, 0.0), (s.q_above, s.target, standoff)]
        if s.q_disengaged is not None:
            poses.append((s.q_disengaged, s.source, standoff))
        for q, face, lift in poses:
            q = np.asarray(q)
            assert np.all(q >= lo - 1e-9) and np.all(q <= hi + 1e-9), f"step {k}: joint limits"
            tip = forward_kinematics(G, q, base_pose=base, base_foot=s.base_foot).tip_sole
            extra = L if s.carrying is Carry.TIP else 0.0
            # the sole sits on (or hovers over) the face centre, z along its outward normal; 1e-9 m is
            # the IK's own tolerance
            assert np.allclose(tip[:3, 3], face.centre(L) + (lift + extra) * face.normal(), atol=1e-9), k
            assert np.allclose(tip[:3, 2], face.normal(), atol=1e-9), k
            assert checker.is_free(q), f"step {k}: collision at {face} (+{lift} m)"
        prev = s
    if path.steps:
        assert path.steps[-1].target == path.goal and path.steps[0].anchor == path.start


CASES = [
    ("plane", structures.plane(6, 6), Face((0, 0, 0), D.PZ), Face((5, 5, 0), D.PZ)),
    ("pyramid top", structures.pyramid(), FLOOR(-1, -1), Face((4, 4, 4), D.PZ)),
    ("pyramid wall", structures.pyramid(), FLOOR(-1, -1), Face((0, 5, 0), D.NX)),
    ("wall climb", structures.tower(2, 5), FLOOR(-2, 0), Face((0, 0, 4), D.PZ)),
    ("concave corner", structures.stairs(3, 2), Face((0, 0, 0), D.PZ), Face((1, 0, 1), D.NX)),
    ("upside down", structures.bridge(span=4, width=2, pier_height=3, cantilever=0), FLOOR(3, 0),
     Face((3, 1, 3), D.NZ)),
]


@pytest.mark.parametrize("name, structure, start, goal", CASES, ids=[c[0] for c in CASES])
def test_paths_revalidate_step_by_step(name, structure, start, goal):
    path = FaceStar(structure, G).path(start, goal)
    assert path.inching >= 1
    revalidate(structure, path)
    assert path.cost >= face_distance(start, goal)  # the heuristic never overestimates


def test_walking_upside_down_uses_the_underside():
    # from one end of the deck's underside to the other: the robot hangs by both feet, and every
    # stride goes from an underside face to an underside face (a walk over the deck's top would
    # need side faces); the goal alone being a -z face would prove nothing
    s = structures.bridge(span=4, width=2, pier_height=3, cantilever=0)
    path = FaceStar(s, G).path(Face((1, 0, 3), D.NZ), Face((4, 1, 3), D.NZ))
    assert path.steps and all(st.anchor.direction is D.NZ and st.target.direction is D.NZ for st in path.steps)
    revalidate(s, path)


def brute_force_steps(structure: Structure, start: Face, goal: Face) -> int | None:
    """Breadth-first search over stances with every step checked eagerly (no laziness, no heuristic)."""
    graph = FaceGraph(structure)
    checker = StepChecker(graph, G)
    first = (None, start, Foot.ONE)
    seen = {first: None}
    queue = deque([(first, None, 0)])
    while queue:
        (source, anchor, foot), q, depth = queue.popleft()
        if anchor == goal:
            return depth
        mover = foot.other
        for target in graph.steps(anchor, G, base_foot=foot):
            if target in (source, anchor) or (anchor, target, mover) in seen:
                continue
            plan = checker.check(StepQuery(anchor, foot, source, target, Carry.NONE), q)
            if isinstance(plan, str):
                continue
            seen[(anchor, target, mover)] = plan
            queue.append(((anchor, target, mover), np.asarray(plan.q_engaged), depth + 1))
    return None


@pytest.mark.parametrize("structure, start, goal", [
    (structures.plane(5, 3), Face((0, 0, 0), D.PZ), Face((4, 2, 0), D.PZ)),
    (structures.stairs(3, 1), FLOOR(-1, 0), Face((2, 0, 2), D.PZ)),
    (structures.tower(1, 3), FLOOR(-2, 0), Face((0, 0, 2), D.PZ)),
])
def test_step_count_is_optimal(structure, start, goal):
    path = FaceStar(structure, G, cost="steps").path(start, goal)
    assert path.inching == brute_force_steps(structure, start, goal)


def brute_force_inching(structure: Structure, start: Face, goal: Face, carrying_foot: Foot | None = None) -> float | None:
    """Dijkstra over stances with the inching cost and every step checked eagerly (no heuristic,
    no partial expansion): the cheapest walk, ending with the empty foot on ``goal`` when carrying."""
    graph = FaceGraph(structure)
    checker = StepChecker(graph, G)
    first = (None, start, Foot.ONE)
    done = set()
    heap = [(0.0, 0, first, None)]
    tie = 1
    while heap:
        cost, _, state, q = heapq.heappop(heap)
        if state in done:
            continue
        done.add(state)
        source, anchor, foot = state
        if anchor == goal and (carrying_foot is None or foot is carrying_foot.other):
            return cost
        mover = foot.other
        carry = Carry.NONE if carrying_foot is None else Carry.TIP if carrying_foot is mover else Carry.BASE
        for target in graph.steps(anchor, G, base_foot=foot, carrying=carry):
            if target in (source, anchor) or (anchor, target, mover) in done:
                continue
            plan = checker.check(StepQuery(anchor, foot, source, target, carry), q)
            if not isinstance(plan, str):
                heapq.heappush(heap, (cost + max(1.0, face_distance(anchor, target)), tie, (anchor, target, mover),
                                      np.asarray(plan.q_engaged)))
                tie += 1
    return None


@pytest.mark.parametrize("structure, start, goal, carrying", [
    (structures.plane(5, 3), Face((0, 0, 0), D.PZ), Face((4, 2, 0), D.PZ), None),
    (structures.stairs(3, 1), FLOOR(-1, 0), Face((2, 0, 2), D.PZ), None),
    (structures.stairs(3, 2), FLOOR(-1, 1), Face((2, 1, 2), D.PZ), Foot.TWO),
    (structures.tower(1, 3), FLOOR(-2, 0), Face((0, 0, 2), D.PZ), None),
    (structures.pyramid(base=6, steps=3), FLOOR(-1, 2), Face((2, 2, 3), D.PZ), Foot.TWO),
])
def test_inching_cost_is_optimal(structure, start, goal, carrying):
    """Partial expansion, lazy checks and the heuristic find the cost eager Dijkstra finds."""
    path = FaceStar(structure, G).path(start, goal, carrying_foot=carrying)
    assert path.cost == pytest.approx(brute_force_inching(structure, start, goal, carrying))


@settings(max_examples=12, deadline=None)
@given(st.integers(0, 5), st.integers(0, 5), st.integers(0, 5), st.integers(0, 5))
def test_planar_paths_on_a_plane_are_valid_and_bounded(x0, y0, x1, y1):
    s = structures.plane(6, 6)
    start, goal = Face((x0, y0, 0), D.PZ), Face((x1, y1, 0), D.PZ)
    path = FaceStar(s, G).path(start, goal)
    revalidate(s, path)
    assert path.cost >= face_distance(start, goal)
    assert (path.inching == 0) == (start == goal)


def test_no_path_into_a_deep_shaft():
    # the bottom of a one-cell shaft 6 blocks deep is out of reach from its rim (reach 5.76 L)
    ring = [(x, y, z) for x in range(3) for y in range(3) for z in range(7) if (x, y) != (1, 1)]
    s = Structure.from_cells(ring + [(1, 1, 0)])
    with pytest.raises(NoPathError, match=r"no face can step onto it"):
        FaceStar(s, G).path(FLOOR(-1, -1), Face((1, 1, 0), D.PZ))


def test_the_goal_precheck_counts_only_the_foot_the_walk_must_end_with(monkeypatch):
    # a goal only foot TWO can step onto (a check stubbed to refuse foot ONE there), asked with
    # foot ONE on it: refused at the precheck, not after a search of every stance. Asked with
    # foot TWO, the precheck passes and the walk is found
    s = structures.plane(8, 1)
    fs = FaceStar(s, G)
    real = fs.checker.check
    start, goal = Face((0, 0, 0), D.PZ), Face((7, 0, 0), D.PZ)

    def one_cannot_step_on_the_goal(query, q):
        moves_one = query.base_foot is Foot.TWO
        return "goal out_of_reach" if moves_one and query.target == goal else real(query, q)

    monkeypatch.setattr(fs.checker, "check", one_cannot_step_on_the_goal)
    with pytest.raises(NoPathError, match=r"no face can step onto it \(\d+ goal out_of_reach\)"):
        fs.path(start, goal, start_foot=Foot.TWO, goal_foot=Foot.ONE)
    fs._refused.clear()
    assert fs.path(start, goal, start_foot=Foot.ONE, goal_foot=Foot.TWO).steps


def test_no_path_between_separated_regions_exhausts_the_search():
    # inside a closed hollow cube the robot could step onto the bottom, but it cannot get in:
    # the search explores every outside stance and says so
    s = structures.cube(5, hollow=True)
    fs = FaceStar(s, G, floor=FloorExtent(-1, -1, 5, 5))
    with pytest.raises(NoPathError, match=r"no path from .*stances explored"):
        fs.path(FLOOR(-1, -1), Face((2, 2, 0), D.PZ))


def test_a_failed_search_is_not_run_again_until_the_structure_changes():
    """Searches are deterministic: the same question on the same graph fails the same way, at once
    (no step is checked); once a block is added the search runs again."""
    s = structures.cube(5, hollow=True)
    fs = FaceStar(s, G, floor=FloorExtent(-1, -1, 5, 5))
    start, goal = FLOOR(-1, -1), Face((2, 2, 4), D.NZ)           # the lid's underside, inside
    with pytest.raises(NoPathError) as first:
        fs.path(start, goal)
    checks = fs.checker.checks
    with pytest.raises(NoPathError) as again:
        fs.path(start, goal)
    assert str(again.value) == str(first.value) and fs.checker.checks == checks
    with pytest.raises(NoPathError):                              # another question is searched
        fs.path(start, goal, max_expansions=50)
    assert fs.checker.checks > checks
    checks = fs.checker.checks
    fs.update(fs.graph.with_block((4, 4, 5)))                     # a block on the lid
    with pytest.raises(NoPathError):
        fs.path(start, goal)
    assert fs.checker.checks > checks


def test_occupied_faces_are_obstacles_and_bad_faces_are_refused():
    s = structures.plane(4, 1)
    fs = FaceStar(s, G)
    with pytest.raises(NoPathError, match="occupied"):
        fs.path(Face((0, 0, 0), D.PZ), Face((3, 0, 0), D.PZ), occupied=[Face((3, 0, 0), D.PZ)])
    with pytest.raises(InvalidInputError, match="not an exposed face: it touches"):
        fs.path(Face((0, 0, 0), D.PX), Face((3, 0, 0), D.PZ))
    with pytest.raises(InvalidInputError, match="no block at that cell"):
        fs.path(Face((0, 5, 0), D.PZ), Face((3, 0, 0), D.PZ))
    with pytest.raises(InvalidInputError, match="unknown cost"):
        FaceStar(s, G, cost="time")


def test_repeated_geometry_hits_the_check_cache():
    fs = FaceStar(structures.plane(10, 10), G)
    fs.path(Face((0, 0, 0), D.PZ), Face((9, 9, 0), D.PZ))
    again = fs.path(Face((0, 0, 0), D.PZ), Face((9, 9, 0), D.PZ))
    assert again.cache_hits == again.checks > 0


@settings(max_examples=20, deadline=None)
@given(st.lists(st.tuples(st.integers(0, 4), st.integers(0, 4), st.integers(0, 3)), min_size=1, max_size=6,
                unique=True))
def test_incremental_graph_equals_a_rebuild(cells):
    base = structures.plane(5, 5)
    g = FaceGraph(base)
    s = base
    for c in cells:
        if c in s:
            s, g = s.remove(c), g.without_block(c)
        else:
            s, g = s.add(c), g.with_block(c)
        assert g.faces == FaceGraph(s, g.floor).faces


def test_weighted_search_is_bounded_suboptimal():
    s = structures.pyramid()
    fs = FaceStar(s, G)
    best = fs.path(FLOOR(-1, -1), FLOOR(10, 10))
    fast = fs.path(FLOOR(-1, -1), FLOOR(10, 10), weight=2.0)
    assert best.cost <= fast.cost <= 2.0 * best.cost  # weighted A*: within the weight of the optimum
    assert fast.expansions <= best.expansions
    revalidate(s, fast)
    with pytest.raises(InvalidInputError, match="weight must be a finite number >= 1"):
        fs.path(FLOOR(-1, -1), FLOOR(10, 10), weight=0.5)


def test_a_carrying_walk_ends_with_the_empty_foot_on_the_goal():
    # the flip gait moves the block foot first, so a one-step carrying walk would end with the
    # *block* docked on the goal; the walk must take an even number of steps instead
    s = Structure.from_cells([(0, 0, 0)])
    fs = FaceStar(FaceGraph(s, FloorExtent(-3, -3, 3, 3)))
    free = fs.path(FLOOR(-2, 0), Face((0, 0, 0), D.PZ))
    carrying = fs.path(FLOOR(-2, 0), Face((0, 0, 0), D.PZ), carrying_foot=Foot.TWO)
    assert free.inching == 1
    assert carrying.inching % 2 == 0 and carrying.steps[-1].moving_foot is Foot.ONE
    assert all(st_.carrying is (Carry.TIP if st_.base_foot is Foot.ONE else Carry.BASE) for st_ in carrying.steps)
    revalidate(s, carrying)
    # a free walk may ask for a foot too; the block foot can never be asked to end a carrying walk
    assert fs.path(FLOOR(-2, 0), Face((0, 0, 0), D.PZ), goal_foot=Foot.ONE).inching % 2 == 0
    with pytest.raises(InvalidInputError, match="empty foot"):
        fs.path(FLOOR(-2, 0), FLOOR(0, 1), carrying_foot=Foot.TWO, goal_foot=Foot.TWO)


def test_a_walk_can_start_with_both_feet_docked():
    fs = FaceStar(FaceGraph(None, FloorExtent(-3, -3, 3, 3)))
    p = fs.path(FLOOR(0, 0), FLOOR(2, 0), start_source=FLOOR(-1, 0))
    assert p.steps[0].source == FLOOR(-1, 0) and p.steps[0].q_disengaged is not None
