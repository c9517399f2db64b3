"""Face*'s distance-field heuristic (FaceIndex.distances_to) and the searches that use it.

Oracles: networkx Dijkstra over the relaxed step graph rebuilt face by face from
`FaceGraph.steps` (the Face-based API, not the id tables the field is built from), and Face*
without the field (`FIELD_AFTER` out of reach): the same optimal cost on every query.
"""

from __future__ import annotations

import math

import networkx as nx
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import smac_opt.navigation.facestar as facestar
from smac_opt import structures
from smac_opt.errors import NoPathError
from smac_opt.kinematics.docking import Carry, Foot
from smac_opt.kinematics.reachability import max_step_offset
from smac_opt.lattice import Direction, Face, Structure
from smac_opt.navigation import FaceGraph, FaceStar
from smac_opt.site import FloorExtent
from smac_opt.navigation.facestar import face_distance

from lattice_strategies import structures as lattice_structures

MODES = ((Carry.NONE, Foot.TWO), (Carry.NONE, Foot.ONE))


def _relaxed_distances(fs: FaceStar, goal) -> dict:
    g = nx.DiGraph()
    for face in fs.graph.faces:
        for carry, foot in MODES:
            for target in fs.graph.steps(face, fs.geometry, base_foot=foot, carrying=carry):
                g.add_edge(face, target, weight=max(1.0, face_distance(face, target)))
    return nx.single_source_dijkstra_path_length(g.reverse(), goal)


@pytest.mark.parametrize("name", ["stairs", "arch"])
def test_the_field_is_dijkstra_over_every_mapped_step(name):
    fs = FaceStar(structures.get(name))
    index = fs.graph.index(max_step_offset(fs.geometry))
    goal = max(fs.graph.faces, key=lambda f: (f.cell[2], f.cell))
    field = index.distances_to(goal, fs.geometry, MODES)
    expected = _relaxed_distances(fs, goal)
    for face in fs.graph.faces:
        assert field[index.id(face)] == pytest.approx(expected.get(face, math.inf)), face


@settings(max_examples=25, deadline=None)
@given(lattice_structures(max_side=4), st.data())
def test_searches_with_the_field_find_the_same_optimal_cost(s, data):
    fs = FaceStar(s)
    tops = sorted(f for f in fs.graph.faces if f.direction is Direction.PZ)
    start, goal = (data.draw(st.sampled_from(tops), label=w) for w in ("start", "goal"))
    outcomes = []
    for after in (10**9, 1):  # without the field; with it from the first expansion
        with pytest.MonkeyPatch.context() as mp:
            mp.setattr(facestar, "FIELD_AFTER", after)
            try:
                path = fs.path(start, goal, max_expansions=5_000)
            except NoPathError:
                outcomes.append(None)
                continue
        outcomes.append(path.cost)
        # the field never overestimates: it is at most the cost of the path found
        index = fs.graph.index(max_step_offset(fs.geometry))
        assert index.distances_to(goal, fs.geometry, MODES)[index.id(start)] <= path.cost + 1e-9
    assert outcomes[0] == outcomes[1]


def test_a_goal_no_mapped_step_reaches_is_refused_at_once(monkeypatch):
    # a block 10 cells from a 2 x 2 floor: beyond any step, checked or not
    monkeypatch.setattr(facestar, "FIELD_AFTER", 1)
    graph = FaceGraph(Structure.from_cells([(10, 10, 0)]), FloorExtent(0, 0, 1, 1))
    with pytest.raises(NoPathError, match="even with every step in reach allowed") as err:
        FaceStar(graph).path(Face((0, 0, -1), Direction.PZ), Face((10, 10, 0), Direction.PZ))
    assert "1 stances explored" in str(err.value)


def test_field_costs_are_in_steps_with_unit_steps():
    fs = FaceStar(structures.get("stairs"), cost="steps")
    index = fs.graph.index(max_step_offset(fs.geometry))
    goal = max(fs.graph.faces, key=lambda f: (f.cell[2], f.cell))
    field = index.distances_to(goal, fs.geometry, MODES, unit_steps=True)
    finite = field[np.isfinite(field)]
    assert np.all(finite == np.round(finite))  # whole steps
