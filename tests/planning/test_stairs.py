"""Stairs for robots that carry a block: every layer's cells get a stance a carrying robot reaches.

The oracle is written here from the rule (a carrying robot moves between neighbouring column
tops at most ``climb`` apart, starting from the bare floor), applied to the column tops as they
stand while each layer is built (every column cut at that layer), not to the final tops the
planner looks at.
"""

from __future__ import annotations

from collections import deque

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from smac_opt.errors import InvalidInputError
from smac_opt.lattice import Structure
from smac_opt.planning.achievability import is_achievable
from smac_opt.planning.stairs import StairsError, stairs_for
from smac_opt import structures


def _tops(cells, below: int | None = None) -> dict:
    """Column tops counting only blocks under ``below`` (the layers built so far)."""
    tops: dict = {}
    for x, y, z in cells:
        if below is None or z < below:
            tops[(x, y)] = max(tops.get((x, y), 0), z + 1)
    return tops


def _reached(tops: dict, climb: int) -> set:
    xs = [c[0] for c in tops] or [0]
    ys = [c[1] for c in tops] or [0]
    box = (min(xs) - 50, max(xs) + 50, min(ys) - 50, max(ys) + 50)
    start = (box[0], box[2])
    seen, todo = {start}, deque([start])
    while todo:
        c = todo.popleft()
        for n in ((c[0] + 1, c[1]), (c[0] - 1, c[1]), (c[0], c[1] + 1), (c[0], c[1] - 1)):
            if box[0] <= n[0] <= box[1] and box[2] <= n[1] <= box[3] and n not in seen \
                    and abs(tops.get(n, 0) - tops.get(c, 0)) <= climb:
                seen.add(n)
                todo.append(n)
    return seen


def _unserved(cells, climb: int = 3, reach: int = 2) -> list:
    """Cells with no stance within ``reach`` columns when their layer is built: another column a
    carrying robot reaches that stands at least at the layer's plane (beside the cell: at most one
    lower; the 3-cell reach sets a block 2 up from one column away), or a block of the same layer
    that has one (robots stand on a layer's blocks to set the next ones). Never the cell's own
    column: a robot does not stand where it sets a block."""
    bad = []
    for z in sorted({c[2] for c in cells}):
        tops = _tops(cells, below=z)
        near = _reached(tops, climb)
        layer = {c for c in cells if c[2] == z}
        served = {(x, y, k) for x, y, k in layer
                  if any((x + dx, y + dy) in near and tops.get((x + dx, y + dy), 0) >= z - (max(abs(dx), abs(dy)) == 1)
                         for dx in range(-reach, reach + 1) for dy in range(-reach, reach + 1) if (dx, dy) != (0, 0))}
        todo = list(served)             # a robot on a block of the layer sets those within reach
        while todo:
            x, y, _ = todo.pop()
            for c in layer - served:
                if max(abs(c[0] - x), abs(c[1] - y)) <= reach:
                    served.add(c)
                    todo.append(c)
        bad += sorted(layer - served)
    return bad


def tall_tower(side: int = 2, height: int = 8) -> Structure:
    return Structure.from_cells([(x, y, z) for x in range(side) for y in range(side) for z in range(height)])


def test_a_tower_too_tall_to_carry_up_gets_a_two_wide_flight():
    tower = tall_tower(2, 8)
    assert _unserved(set(tower.cells))              # without stairs layers 4.. cannot be served
    stairs = stairs_for(tower, climb=3, step=3)
    every = set(tower.cells) | stairs
    assert not _unserved(every)
    assert is_achievable(Structure.from_cells(every))  # the stairs rest on the floor or on blocks
    assert not stairs & set(tower.cells)
    # a flight beside the 8-high tower at step 3: columns 5 and 2 high, two wide
    assert sorted(_tops(stairs).values()) == [2, 2, 5, 5]
    assert len(stairs) == 14


def test_a_pillar_gets_a_landing_level_with_it():
    """A 1 x 1 pillar 4 high: the floor beside it is reached, but from the floor the robot's
    3-cell reach does not top its third block, and it never stands on the pillar itself. Two
    columns beside it, rising with it, make the stance."""
    pillar = tall_tower(1, 4)
    assert _unserved(set(pillar.cells)) == [(0, 0, 2), (0, 0, 3)]
    stairs = stairs_for(pillar, climb=3, step=3)
    assert not _unserved(set(pillar.cells) | stairs)
    tops = _tops(stairs)
    landing = sorted(tops, key=lambda c: -tops[c])[:2]
    assert [tops[c] for c in landing] == [4, 4]        # level with the pillar: it rises with it
    (a, b) = landing
    assert max(abs(a[0]), abs(a[1])) == max(abs(b[0]), abs(b[1])) == 1     # beside the pillar,
    assert abs(a[0] - b[0]) + abs(a[1] - b[1]) == 1                          # side by side
    assert len(stairs) <= 2 * 4 + 2                    # the landing and one step up to it (4 > climb 3)


@pytest.mark.parametrize("step", [3, 1])
def test_two_pillars_in_reach_of_each_other_get_stairs(step):
    """Columns 3, 10, 9 and 4 high, the tall two 2 columns apart (corpus pillar-56): a block of
    one is served from a stance on the other. The served set once swung between the two forever."""
    heights = {(0, 0): 3, (0, 4): 10, (2, 2): 9, (4, 4): 4}
    s = Structure.from_cells([(x, y, z) for (x, y), h in heights.items() for z in range(h)])
    stairs = stairs_for(s, climb=3, step=step)
    assert stairs and not _unserved(set(s.cells) | stairs)
    assert is_achievable(Structure.from_cells(set(s.cells) | stairs))


@settings(max_examples=40, deadline=None)
@given(st.integers(1, 3), st.integers(1, 13), st.sampled_from([1, 2, 3]))
def test_after_stairs_every_layer_is_served(side, height, step):
    tower = tall_tower(side, height)
    stairs = stairs_for(tower, climb=3, step=step)
    every = set(tower.cells) | stairs
    assert not _unserved(every)
    assert is_achievable(Structure.from_cells(every))
    if height <= 3 + 1 and side > 1:
        assert not stairs                           # carried up (3) or set from the floor beside it
    tops = _tops(stairs)
    for (x, y), h in tops.items():                  # a flight's columns stand on the floor, solid
        assert all((x, y, z) in stairs for z in range(h))


def test_structures_that_need_none_get_none():
    for name in ("pyramid", "plane", "stairs", "castle", "bridge"):
        assert stairs_for(structures.get(name)) == set(), name


def test_bad_step_and_an_unreachable_column():
    with pytest.raises(InvalidInputError, match="step"):
        stairs_for(tall_tower(), climb=3, step=4)
    # a 12-high 2 x 2 column in a moat three columns wide, ringed by a 13-high wall: every flight
    # out of the column runs into the taller wall, and no block of the wall is within reach of it
    ring = [(x, y, z) for x in range(-3, 5) for y in range(-3, 5) for z in range(13) if x in (-3, 4) or y in (-3, 4)]
    centre = [(x, y, z) for x in (0, 1) for y in (0, 1) for z in range(12)]
    with pytest.raises(StairsError, match="no straight flight"):
        stairs_for(Structure.from_cells(ring + centre), climb=3)
