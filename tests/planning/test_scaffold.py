"""Smart scaffolding (`smac_opt.planning.scaffold`) against oracles written here.

The oracles use neither the module nor `achievability`:

* `grounded`: 6-connectivity BFS from the layer-0 blocks (the removal support model: blocks
  sharing a face hold each other, so a block stands while a face chain leads to the floor);
* `buildable`: the bottom-up rule layer by layer: layer 0 rests on the floor; a 4-connected
  component of layer z is buildable when one of its cells stands on a buildable cell of layer z-1;
* `replay_removal`: takes the scaffold out in the planned order, checking after every removal;
* `brute_force_minimum`: the smallest set of candidate cells that makes the structure buildable.

``pulls="any"`` (the default): a scaffold block comes out upwards or sideways into an empty cell;
``pulls="up"``: only upwards, so no scaffold block may sit right under a block of the structure.
"""

from __future__ import annotations

import itertools
from collections import deque

import pytest
from conftest import blueprint_entries
from hypothesis import HealthCheck, assume, event, given, settings
from hypothesis import strategies as st
from lattice_strategies import structures as random_structures

from smac_opt import structures as builtins
from smac_opt.errors import InvalidInputError
from smac_opt.formats import load_structure
from smac_opt.lattice import Structure
from smac_opt.planning.scaffold import (
    FloatingStructureError,
    ScaffoldError,
    Scaffold,
    milp_scaffold,
    monotone_bound,
    plan_scaffold,
    removable,
    removal_order,
)

UP = (0, 0, 1)
SIDES = ((1, 0, 0), (-1, 0, 0), (0, 1, 0), (0, -1, 0))
PULLS = {"any": (UP, *SIDES), "up": (UP,)}      # never down
SIX = (UP, *SIDES, (0, 0, -1))
METHODS = ("milp", "greedy")
REACH = 2            # the MILP's documented candidate columns (Chebyshev) around a refused cell
MARGIN = 1           # ... inside the bounding box grown by one column, from the floor up


def shift(c, d):
    return (c[0] + d[0], c[1] + d[1], c[2] + d[2])


# ---- oracles ------------------------------------------------------------------------------------
def grounded(cells) -> set:
    """The cells joined to a layer-0 block by a chain of shared faces."""
    cells = set(cells)
    seen = {c for c in cells if c[2] == 0}
    queue = deque(seen)
    while queue:
        c = queue.popleft()
        for d in SIX:
            n = shift(c, d)
            if n in cells and n not in seen:
                seen.add(n)
                queue.append(n)
    return seen


def all_grounded(cells) -> bool:
    return grounded(cells) == set(cells)


def buildable(cells) -> set:
    """Cells the bottom-up rule accepts, layer by layer."""
    cells = set(cells)
    ok: set = set()
    for z in sorted({c[2] for c in cells}):
        layer = {c for c in cells if c[2] == z}
        while layer:                                      # one 4-connected component at a time
            start = layer.pop()
            comp, queue = {start}, deque([start])
            while queue:
                c = queue.popleft()
                for d in SIDES:
                    n = shift(c, d)
                    if n in layer:
                        layer.discard(n)
                        comp.add(n)
                        queue.append(n)
            if z == 0 or any((x, y, z - 1) in ok for x, y, _ in comp):
                ok |= comp
    return ok


def achievable(cells) -> bool:
    return buildable(cells) == set(cells)


def replay_removal(blueprint: set, sc, pulls: str) -> None:
    """Take the scaffold out in ``sc.removal`` order: each removed block is a temporary scaffold
    block still standing, pulled along an allowed direction into a cell that is empty at that
    moment, and after every removal each block left holds to the floor."""
    cells, props = set(sc.cells), set(sc.props)
    standing = blueprint | cells
    assert all_grounded(standing), "structure + scaffold must stand before anything comes out"
    for cell, pull in sc.removal:
        assert cell in cells and cell not in props, f"{cell} is no temporary scaffold block"
        assert cell in standing, f"{cell} removed twice"
        assert tuple(pull) in PULLS[pulls], f"pull {pull} not allowed with pulls={pulls!r}"
        assert shift(cell, pull) not in standing, f"{cell} pulled along {pull} into a standing block"
        standing.discard(cell)
        assert all_grounded(standing), f"after removing {cell} something no longer holds to the floor"
    removed = [c for c, _ in sc.removal]
    assert len(removed) == len(set(removed)) and set(removed) == cells - props
    assert standing == blueprint | props


def check_plan(structure: Structure, sc, method: str, pulls: str = "any") -> None:
    """Everything a scaffold must satisfy, whatever the structure."""
    blueprint = set(structure.cells)
    cells, props = set(sc.cells), set(sc.props)
    assert len(sc) == len(sc.cells) == len(cells), "duplicate scaffold cells"
    assert not cells & blueprint, "scaffold on a blueprint cell"
    assert all(c[2] >= 0 for c in cells), "scaffold below the floor"
    assert list(sc.cells) == sorted(cells, key=lambda c: (c[2], c[1], c[0])), "cells not bottom-up"
    assert props <= cells
    assert achievable(blueprint | cells), "structure + scaffold refused by the bottom-up rule"
    assert set(sc.with_structure(structure).cells) == blueprint | cells
    final = sc.final(structure)
    assert set(final.cells) == blueprint | props
    if not props:
        assert final == structure
    assert all_grounded(final.cells)
    replay_removal(blueprint, sc, pulls)
    if pulls == "up":                     # nothing permanent right above a temporary block
        assert all(shift(c, UP) not in blueprint | props for c in cells - props)
    assert 0 <= sc.lower_bound <= len(sc.removal)     # a bound on the temporary blocks
    assert sc.method == method
    d = sc.to_dict()
    assert d["blocks"] == len(sc) and d["temporary"] == len(sc.removal) == len(sc) - len(props)
    assert d["props"] == [list(c) for c in sc.props]
    if method == "greedy":
        assert sc.gap is None
    if not cells:
        assert sc.status == "achievable" and sc.removal == () and sc.lower_bound == 0


def candidates(blueprint: set, pulls: str, reach: int | None = REACH) -> list:
    """Empty cells of the bounding box grown by MARGIN columns (z from 0) up to the highest refused
    cell; with ``reach``, only columns within ``reach`` (Chebyshev) of a refused cell (the MILP's
    candidate set); with pulls="up", none right under a blueprint block. Cells above the highest
    refused cell cannot help (support only runs up and sideways), nor can cells outside the box
    (a scaffold's support chains, pushed into the box, stay chains of no more blocks)."""
    bad = blueprint - buildable(blueprint)
    top = max(c[2] for c in bad)
    xs, ys = [c[0] for c in blueprint], [c[1] for c in blueprint]
    out = []
    for x, y, z in itertools.product(range(min(xs) - MARGIN, max(xs) + MARGIN + 1),
                                     range(min(ys) - MARGIN, max(ys) + MARGIN + 1), range(top + 1)):
        c = (x, y, z)
        if c in blueprint or (pulls == "up" and shift(c, UP) in blueprint):
            continue
        if reach is not None and not any(max(abs(x - b[0]), abs(y - b[1])) <= reach for b in bad):
            continue
        out.append(c)
    return out


def brute_force_minimum(blueprint: set, cands: list, cap: int):
    """(size, cells) of the smallest subset of ``cands`` that makes ``blueprint`` achievable, or
    None if none has at most ``cap`` cells."""
    for k in range(cap + 1):
        for combo in itertools.combinations(cands, k):
            if achievable(blueprint | set(combo)):
                return k, set(combo)
    return None


def all_minimum(blueprint: set, cands: list, k: int) -> list:
    return [set(c) for c in itertools.combinations(cands, k) if achievable(blueprint | set(c))]


# ---- named cases --------------------------------------------------------------------------------
def column(x, y, height):
    return [(x, y, z) for z in range(height)]


# Upside-down L: column x=0 up to z=2, arm (1,0,2),(2,0,2), (2,0,1) hangs under the arm tip.
# any: (2,0,1) is refused, so >= 1 block; (1,0,1) (joins it to the column in layer 1) or (2,0,0)
#   (under it) alone does: 1.
# up: both of those sit under a block ((1,0,2), (2,0,1)); what is left beside (2,0,1) --
#   (3,0,1), (2,+-1,1) -- has no support of its own: a 2-block column, e.g. (3,0,0),(3,0,1).
UDL = column(0, 0, 3) + [(1, 0, 2), (2, 0, 2), (2, 0, 1)]
# The paper's upside-down L (built-in): column x=0 up to z=3, arm to x=3, (3,0,1),(3,0,2) hang.
# any: only (3,0,0) supports both with one block ((2,0,1) beside them has no support of its own).
# up: (3,0,0) is under (3,0,1): 2, e.g. (2,0,0),(2,0,1) or (4,0,0),(4,0,1).
BUILTIN_UDL = list(builtins.upside_down_l().cells)
# Bridge: piers x=0 and x=6 (z 0..2), span (0..6, 0, 3) -- a legal horizontal overhang held through
# its own layer -- and (3,0,2) hanging under the middle of the span, which the rule refuses.
# any: every face neighbour of (3,0,2) in its layer and below is empty and refused on its own, so
#   1 block is not enough; 2 are: (3,0,0),(3,0,1) or (1,0,2),(2,0,2) or (4,0,2),(5,0,2).
# up: (3,0,1),(2,0,2),(4,0,2) are under blocks; (3,+-1,2) needs a 2-block column: 3, and only
#   those two columns.
BRIDGE = column(0, 0, 3) + column(6, 0, 3) + [(x, 0, 3) for x in range(7)] + [(3, 0, 2)]
# Vertical square ring in the xz plane (x 0..6, z 0..4, the bottom side on the floor) with a 2-deep
# part (3,0,3),(3,0,2) hanging from the inside of the top side: face-connected to the floor through
# the ring, refused bottom-up.
# any: the one 1-block scaffold is (3,0,1), standing on the ring's bottom side (3,0,0).
# up: (3,0,1) is under (3,0,2); (2,0,1),(2,0,2) on the bottom side, or (1,0,2),(2,0,2) from the
#   left side, ...: 2.
RING = (column(0, 0, 5) + column(6, 0, 5) + [(x, 0, 0) for x in range(1, 6)]
        + [(x, 0, 4) for x in range(1, 6)] + [(3, 0, 3), (3, 0, 2)])
# Lying ring: a post (0,0,0..1) carries a 3x3 ring in layer 2 (centre (1,1,2) empty), held only
# through (0,0,2); (2,2,1) hangs under the ring's far corner.
# any: its layer-1 neighbours (1,2,1),(2,1,1) have no support of their own: (2,2,0) is the unique
#   1-block scaffold.
# up: (2,2,0),(1,2,1),(2,1,1) are all under blocks: a 2-block column outside the ring, (3,2,0..1)
#   or (2,3,0..1).
LYING_RING = (column(0, 0, 2) + [(x, y, 2) for x in range(3) for y in range(3) if (x, y) != (1, 1)]
              + [(2, 2, 1)])
# Two stacked hanging cells under a short arm: column x=0 up to z=3, arm to x=2, (2,0,2),(2,0,1) hang.
# any: (2,0,0) under them or (1,0,1) beside the column in layer 1: 1.
# up: (2,0,0) is under (2,0,1), (1,0,1) is free above: exactly {(1,0,1)}.
DEEP = column(0, 0, 4) + [(1, 0, 3), (2, 0, 3), (2, 0, 2), (2, 0, 1)]
# A 2-deep hanging part at the end of a long arm, nowhere near a side support: column x=0 up to
# z=4, arm (1..5, 0, 4), (5,0,3),(5,0,2) hang.
# any: sideways from the column in layer 2 takes (1..4, 0, 2) = 4 blocks; the column
#   (5,0,0),(5,0,1) under it takes 2, and nothing smaller works: the scaffold is that column.
# up: (5,0,1) is under (5,0,2): a 3-block column beside it, (4,0,0..2), (6,0,0..2) or (5,+-1,0..2).
DEEP_COLUMN = column(0, 0, 5) + [(x, 0, 4) for x in range(1, 6)] + [(5, 0, 3), (5, 0, 2)]

NAMED = {
    # name: (cells, {pulls: (exact minimum, the unique minimum scaffold or None)})
    "upside_down_l": (UDL, {"any": (1, None), "up": (2, None)}),
    "builtin_upside_down_l": (BUILTIN_UDL, {"any": (1, {(3, 0, 0)}), "up": (2, None)}),
    "bridge": (BRIDGE, {"any": (2, None), "up": (3, None)}),
    "ring": (RING, {"any": (1, {(3, 0, 1)}), "up": (2, None)}),
    "lying_ring": (LYING_RING, {"any": (1, {(2, 2, 0)}), "up": (2, None)}),
    "deep_overhang": (DEEP, {"any": (1, None), "up": (1, {(1, 0, 1)})}),
    "deep_overhang_column": (DEEP_COLUMN, {"any": (2, {(5, 0, 0), (5, 0, 1)}), "up": (3, None)}),
}


@pytest.mark.parametrize("pulls", ["any", "up"])
@pytest.mark.parametrize("name", NAMED)
def test_named_cases(name, pulls):
    cells, expect = NAMED[name]
    expected, unique = expect[pulls]
    s = Structure.from_cells(cells)
    blueprint = set(s.cells)
    assert all_grounded(blueprint) and not achievable(blueprint), "case must be grounded but refused"
    # the hand-worked minimum against brute force over the whole (grown) bounding box
    box = candidates(blueprint, pulls, reach=None)
    assert brute_force_minimum(blueprint, box, expected - 1) is None
    if unique is not None:
        assert all_minimum(blueprint, box, expected) == [unique]
    if pulls == "any":
        # one hanging part: its cheapest monotone path is a scaffold, so the bound is tight here
        assert monotone_bound(s) == expected
    plans = {m: plan_scaffold(s, method=m, pulls=pulls) for m in METHODS}
    for m, sc in plans.items():
        check_plan(s, sc, m, pulls)
        assert sc.props == ()
        assert len(sc) >= expected
        if unique is not None:
            assert set(sc.cells) == unique
    milp, greedy = plans["milp"], plans["greedy"]
    assert len(milp) == expected and len(milp) <= len(greedy)
    assert milp.status == "optimal" and milp.gap == pytest.approx(0.0)
    assert greedy.status == "greedy"
    assert milp.lower_bound <= expected and greedy.lower_bound <= expected


def test_pull_directions_in_the_bridge():
    # any: the column (3,0,0),(3,0,1) under the hanging cell (the one both methods choose) comes out
    # top first, pulled sideways (up is the hanging cell), then the floor block
    s = Structure.from_cells(BRIDGE)
    for m in METHODS:
        sc = plan_scaffold(s, method=m)
        if set(sc.cells) == {(3, 0, 0), (3, 0, 1)}:
            assert [c for c, _ in sc.removal] == [(3, 0, 1), (3, 0, 0)]
            assert sc.removal[0][1] in SIDES
    # up: a 3-block column beside the hanging cell, pulled up from the top down
    for m in METHODS:
        sc = plan_scaffold(s, method=m, pulls="up")
        assert [d for _, d in sc.removal] == [UP] * 3
        assert [c[2] for c, _ in sc.removal] == [2, 1, 0]


@pytest.mark.parametrize("pulls", ["any", "up"])
def test_removal_order_keeps_every_block_grounded(pulls):
    # a minimal scaffold hardly ever needs the face-connectivity check (highest first is safe), so
    # it is exercised directly: beside the column (0,0,0..1) a layer-1 chain (1,0,1),(2,0,1),(3,0,1)
    # held only through (1,0,1). Taking (1,0,1) or (2,0,1) while the far end stands would drop it:
    # the only safe order is from the far end back, each pulled up (free above).
    s = Structure.from_cells(column(0, 0, 2))
    scaffold = {(1, 0, 1), (2, 0, 1), (3, 0, 1)}
    removal = removal_order(s, scaffold, pulls=pulls)
    sc = Scaffold(tuple(sorted(scaffold, key=lambda c: (c[2], c[1], c[0]))), removal, (), "test", "test",
                  0, None, 0.0)
    replay_removal(set(s.cells), sc, pulls)
    assert removal == (((3, 0, 1), UP), ((2, 0, 1), UP), ((1, 0, 1), UP))
    # covered on top and on every side: no way out
    s = Structure.from_cells(CAVITY)
    with pytest.raises(ScaffoldError, match=r"1 scaffold block\(s\) cannot be pulled out.*\[1, 1, 1\]"):
        removal_order(s, {(1, 1, 1)}, pulls=pulls)



def test_removable_yields_in_the_given_order_only_what_may_come_out_now():
    # the chain above: (1,0,1) and (2,0,1) would drop what lies beyond them while (3,0,1) stands
    s = Structure.from_cells(column(0, 0, 2))
    scaffold = [(1, 0, 1), (2, 0, 1), (3, 0, 1)]
    standing = set(s.cells) | set(scaffold)
    assert list(removable(standing, scaffold)) == [((3, 0, 1), UP)]
    assert list(removable(standing - {(3, 0, 1)}, scaffold[:2])) == [((2, 0, 1), UP)]
    covered = standing | {(2, 0, 2), (3, 0, 2)}                  # on top of it: only sideways
    assert list(removable(covered, [(3, 0, 1)])) == [((3, 0, 1), (1, 0, 0))]
    assert list(removable(set(CAVITY) | {(1, 1, 1)}, [(1, 1, 1)])) == []


def test_falsework_ends_above_a_cell_deep_in_a_slot():
    """The temple's pediment in small: a roof (layer 2) over a groove along x in layer 1 (blocks
    on both sides in y). Falsework in the groove could come out only along it, or up the shaft
    under the roof: no gripper reaches there, so only the groove's two open ends hold a column
    and the roof's middle is set sideways. Both ends come out along the groove."""
    floor = [(x, y, 0) for x in range(5) for y in range(3)]
    sides = [(x, y, 1) for x in range(5) for y in (0, 2)]
    roof = [(x, y, 2) for x in range(5) for y in range(3)]
    s = Structure.from_cells(floor + sides + roof)
    sc = plan_scaffold(s, method="falsework")
    assert set(sc.cells) == {(0, 1, 1), (4, 1, 1)}
    assert buildable(set(s.cells) | set(sc.cells)) == set(s.cells) | set(sc.cells)
    assert dict(sc.removal) == {(0, 1, 1): (-1, 0, 0), (4, 1, 1): (1, 0, 0)}
    replay_removal(set(s.cells), sc, "any")
    # a doorway one block deep is no slot to stay out of: its column stays
    door = Structure.from_cells(column(0, 0, 2) + column(2, 0, 2) + [(0, 0, 2), (1, 0, 2), (2, 0, 2)])
    assert set(plan_scaffold(door, method="falsework").cells) == {(1, 0, 0), (1, 0, 1)}

# ---- brute force on tiny random structures ------------------------------------------------------
@st.composite
def hanging_boxes(draw):
    """Structures in a footprint up to 4 x 3 at a random lateral offset: a roof (layer ``top``,
    2..4) on one full-height column, stalactites hanging from roof cells down to a random layer
    >= 1, and random floor blocks; cut down to the part that holds to the floor through faces, so
    nothing floats. (Random bits in a small box are almost always achievable once the floating part
    is dropped: a face contact from the side is bottom-up support too.)"""
    nx_, ny_, top = draw(st.integers(1, 4)), draw(st.integers(1, 3)), draw(st.integers(2, 4))
    foot = list(itertools.product(range(nx_), range(ny_)))
    px, py = draw(st.sampled_from(foot))
    cells = {(px, py, z) for z in range(top + 1)}
    for x, y in foot:
        if draw(st.integers(0, 4)):                                   # roof cell, 80 %
            cells.add((x, y, top))
            bottom = draw(st.integers(0, top - 1))                    # 0: no stalactite
            if bottom:
                cells |= {(x, y, z) for z in range(bottom, top)}
        if draw(st.integers(0, 5)) == 0:                              # floor block, 1 in 6
            cells.add((x, y, 0))
    ox, oy = draw(st.integers(-3, 3)), draw(st.integers(-3, 3))
    return Structure.from_cells(sorted((x + ox, y + oy, z) for x, y, z in grounded(cells)))


@settings(max_examples=70, suppress_health_check=[HealthCheck.filter_too_much, HealthCheck.too_slow])
@given(hanging_boxes(), st.sampled_from(["any", "up"]))
def test_milp_is_the_brute_force_minimum(s, pulls):
    """Brute force over exactly the MILP's candidate set (`candidates`: the bounding box grown by
    one column, within 2 columns of a refused cell, up to the highest refused cell, none under a
    block with pulls="up"), sizes up to 3 (2 when there are more than 30 candidates)."""
    blueprint = set(s.cells)
    assume(not achievable(blueprint))
    assert all_grounded(blueprint)
    cands = candidates(blueprint, pulls)
    cap = 3 if len(cands) <= 30 else 2
    found = brute_force_minimum(blueprint, cands, cap)
    feasible = achievable(blueprint | set(cands))
    event(f"pulls={pulls}: " + ("no candidate scaffold" if not feasible else
                                f"minimum {found[0]}" if found else f"minimum > {cap}"))
    if found is not None:
        assert monotone_bound(s) <= found[0]          # the bound holds for every scaffold
    try:
        sc = plan_scaffold(s, method="milp", pulls=pulls)
    except ScaffoldError:
        event("ScaffoldError")
        if not feasible:                              # the greedy fallback found nothing either
            return
        # the MILP's choice cannot come out (see test_milp_scaffold_can_be_taken_out): its size
        # and the bottom-up rule are still checked
        cells, res = milp_scaffold(s, pulls=pulls)
        assert achievable(blueprint | cells) and res.status == "optimal"
        assert len(cells) == found[0] if found else len(cells) > cap
        return
    check_plan(s, sc, "milp", pulls)
    if not feasible:                                  # no scaffold among its candidates: greedy
        assert sc.status.startswith("greedy (MILP")
        return
    assert sc.status == "optimal" and sc.gap == pytest.approx(0.0)
    if found is not None:
        assert len(sc) == found[0]
        assert sc.lower_bound <= found[0]
    else:
        assert len(sc) > cap
    try:
        greedy = plan_scaffold(s, method="greedy", pulls=pulls)
    except ScaffoldError:
        return
    check_plan(s, greedy, "greedy", pulls)


@settings(max_examples=40, suppress_health_check=[HealthCheck.too_slow])
@given(random_structures(max_side=4))
def test_random_structures_are_refused_or_planned_consistently(s):
    """Floating (by the BFS oracle) -> FloatingStructureError naming exactly those cells;
    achievable (by the rule oracle) -> an empty scaffold; otherwise a valid greedy scaffold."""
    blueprint = set(s.cells)
    floating = blueprint - grounded(blueprint)
    if floating:
        with pytest.raises(FloatingStructureError, match=rf"^structure: {len(floating)} block\(s\)") as info:
            plan_scaffold(s, method="greedy")
        assert set(info.value.cells) == floating and len(info.value.cells) == len(floating)
        return
    try:
        sc = plan_scaffold(s, method="greedy")
    except ScaffoldError:
        assume(False)                                   # see test_milp_scaffold_can_be_taken_out
    check_plan(s, sc, "greedy")
    assert (len(sc) == 0) == achievable(blueprint)


# ---- floating parts and props -------------------------------------------------------------------
# a column (0,0,0..1) and a pair (2,0,1),(3,0,1) that touches nothing: one block ((1,0,1) beside the
# column or (2,0,0)/(3,0,0) under the pair) holds both for good
FLOATING_PAIR = column(0, 0, 2) + [(2, 0, 1), (3, 0, 1)]


@pytest.mark.parametrize("method", METHODS)
def test_floating_part_is_refused_naming_the_count(method):
    s = Structure.from_cells(FLOATING_PAIR)
    assert set(s.cells) - grounded(s.cells) == {(2, 0, 1), (3, 0, 1)}
    with pytest.raises(FloatingStructureError, match=r"^pair: 2 block\(s\) touch no block") as info:
        plan_scaffold(s, method=method, name="pair")
    assert info.value.cells == ((2, 0, 1), (3, 0, 1))
    assert "[2, 0, 1]" in str(info.value) and "[3, 0, 1]" in str(info.value)


@pytest.mark.parametrize("method", METHODS)
def test_props_hold_a_floating_part_for_good(method):
    s = Structure.from_cells(FLOATING_PAIR)
    sc = plan_scaffold(s, method=method, props=True)
    check_plan(s, sc, method)
    assert len(sc) == 1 and len(sc.props) == 1 and sc.removal == ()
    final = set(sc.final(s).cells)
    assert all_grounded(final) and achievable(final)
    assert final == set(s.cells) | set(sc.props)


@pytest.mark.parametrize("method", METHODS)
def test_a_block_in_the_air_stands_on_a_column_of_props(method):
    # one block at z=2 over an empty floor: the cheapest hold is the 2-block column under it
    s = Structure.from_cells([(4, -3, 2)])
    with pytest.raises(FloatingStructureError, match=r"1 block\(s\)"):
        plan_scaffold(s, method=method)
    sc = plan_scaffold(s, method=method, props=True)
    check_plan(s, sc, method)
    assert set(sc.props) == set(sc.cells) == {(4, -3, 0), (4, -3, 1)} and sc.removal == ()
    assert achievable(sc.final(s).cells)


@pytest.mark.parametrize("method", METHODS)
def test_props_and_temporary_blocks_together(method):
    # the upside-down L (1 temporary block) and, far away, a floating single (6,0,1) (1 prop:
    # it has no neighbour in the structure, so the block that holds it touches it and stays)
    s = Structure.from_cells(UDL + [(6, 0, 1)])
    sc = plan_scaffold(s, method=method, props=True)
    check_plan(s, sc, method)
    assert len(sc.props) == 1 and len(sc.removal) == 1
    (prop,) = sc.props
    assert any(shift(prop, d) == (6, 0, 1) for d in SIX)
    assert all_grounded(sc.final(s).cells)
    if method == "milp":
        assert sc.status == "optimal"


# ---- achievable structures, bad input -----------------------------------------------------------
ACHIEVABLE = {
    "single": [(0, 0, 0)],
    "column": column(2, 3, 4),
    "cantilever": column(0, 0, 2) + [(1, 0, 1), (2, 0, 1), (3, 0, 1)],
    "arch": list(builtins.arch().cells),
    "bridge": list(builtins.bridge().cells),
}


@pytest.mark.parametrize("pulls", ["any", "up"])
@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("name", ACHIEVABLE)
def test_achievable_structures_need_no_scaffold(name, method, pulls):
    s = Structure.from_cells(ACHIEVABLE[name])
    assert achievable(s.cells)
    sc = plan_scaffold(s, method=method, pulls=pulls)
    assert sc.cells == () and sc.removal == () and sc.props == () and len(sc) == 0
    assert sc.status == "achievable" and sc.lower_bound == 0 and sc.gap is None
    assert sc.with_structure(s) == s and sc.final(s) == s
    assert monotone_bound(s) == 0


def test_unknown_method_or_pulls_is_refused():
    for s in (Structure.from_cells(UDL), Structure.from_cells([(0, 0, 0)])):
        with pytest.raises(InvalidInputError, match=r"unknown scaffold method 'lp'.*milp.*greedy"):
            plan_scaffold(s, method="lp")
        with pytest.raises(InvalidInputError, match=r"unknown pulls 'down'"):
            plan_scaffold(s, pulls="down")
    with pytest.raises(InvalidInputError):           # checked before the floating part is refused
        plan_scaffold(Structure.from_cells(FLOATING_PAIR), method="MILP")


# ---- bugs ---------------------------------------------------------------------------------------
# A hanging cell at z=5 under the tip of a 4-long arm: column x=0 up to z=6, arm (1..4, 0, 6),
# (4,0,5) hangs. Three blocks (1,0,5),(2,0,5),(3,0,5) join it to the column in layer 5; the column
# under it takes 5. The 3-block scaffold uses x=1, three columns from the refused cell: outside the
# MILP's candidate set (CANDIDATE_REACH = 2).
FAR_ARM = column(0, 0, 7) + [(x, 0, 6) for x in range(1, 5)] + [(4, 0, 5)]


def test_far_arm_has_a_three_block_scaffold():
    s = Structure.from_cells(FAR_ARM)
    blueprint = set(s.cells)
    three = {(1, 0, 5), (2, 0, 5), (3, 0, 5)}
    assert achievable(blueprint | three)
    assert brute_force_minimum(blueprint, candidates(blueprint, "any", reach=None), 2) is None
    assert monotone_bound(s) == 3
    greedy = plan_scaffold(s, method="greedy")
    check_plan(s, greedy, "greedy")
    assert set(greedy.cells) == three


def test_milp_is_no_worse_than_greedy_far_from_support():
    """The MILP's candidates include the greedy's cells (found when its candidates were only the
    columns near the refused cell: 5 blocks, reported optimal)."""
    s = Structure.from_cells(FAR_ARM)
    milp = plan_scaffold(s, method="milp")
    check_plan(s, milp, "milp")
    assert len(milp) <= len(plan_scaffold(s, method="greedy")) == 3


# A cavity open only downwards: layer 1 holds (1,0,1) (on the floor block (1,0,0)) and three
# cells (0,1,1),(2,1,1),(1,2,1) around the empty (1,1,1); layer 2 is a plus over them, held through
# (1,0,2). The three layer-1 cells are refused. The 1-block minimum (1,1,1) joins them all to
# (1,0,1), but it is covered on top and on every side, so it cannot be pulled out; columns under
# the three cells (3 blocks, greedy's choice) come out sideways, and with pulls="up" 3 blocks
# beside the cells ((0,0,1),(2,0,1),(0,2,1) ...) come out upwards.
CAVITY = [(1, 0, 0), (1, 0, 1), (0, 1, 1), (2, 1, 1), (1, 2, 1),
          (1, 1, 2), (0, 1, 2), (2, 1, 2), (1, 2, 2), (1, 0, 2)]


def test_cavity_has_a_removable_scaffold():
    s = Structure.from_cells(CAVITY)
    blueprint = set(s.cells)
    assert all_grounded(blueprint) and not achievable(blueprint)
    assert brute_force_minimum(blueprint, candidates(blueprint, "any", reach=None), 1) == (1, {(1, 1, 1)})
    greedy = plan_scaffold(s, method="greedy")
    check_plan(s, greedy, "greedy")                    # removable, every removal checked
    assert len(greedy) == 3
    for m in ("milp", "greedy"):
        up = plan_scaffold(s, method=m, pulls="up")
        check_plan(s, up, m, "up")
        assert len(up) == 3


def test_milp_scaffold_can_be_taken_out():
    """Cells shut in on every side a block can be pulled along are no candidates (the MILP
    picked (1,1,1) before, and plan_scaffold then raised ScaffoldError)."""
    s = Structure.from_cells(CAVITY)
    sc = plan_scaffold(s, method="milp")
    check_plan(s, sc, "milp")
    assert len(sc) <= 3


# ---- the SMAC authors' blueprints ---------------------------------------------------------------
def blueprint(blueprint_dir, name) -> Structure:
    entry = next((e for e in blueprint_entries() if e["name"] == name), None)
    if entry is None:
        pytest.skip(f"{name} is not in the manifest")
    return load_structure(blueprint_dir / entry["file"], up_axis=entry["up_axis"])


def test_tower_centre_pillar_stands_on_one_prop(blueprint_dir):
    s = blueprint(blueprint_dir, "tower")
    cells = set(s.cells)
    pillar = cells - grounded(cells)
    assert pillar == {(2, 2, 6), (2, 2, 7)}
    with pytest.raises(FloatingStructureError, match=r"^tower: 2 block\(s\)") as info:
        plan_scaffold(s, name="tower")
    assert set(info.value.cells) == pillar
    # the pillar's layer-6 neighbours are all empty, and so are (2,2,5) and (2,2,8); each of
    # (2,1,6),(1,2,6),(3,2,6),(2,3,6) stands on a block of layer 5: one prop, nothing temporary
    assert all(shift(c, d) not in cells for c in pillar for d in SIX if shift(c, d) not in pillar)
    assert all(shift(c, (0, 0, -1)) in cells for c in [(2, 1, 6), (1, 2, 6), (3, 2, 6), (2, 3, 6)])
    for m in METHODS:
        sc = plan_scaffold(s, method=m, props=True)
        check_plan(s, sc, m)
        assert len(sc.props) == 1 and len(sc) == 1 and sc.removal == ()
        assert sc.props[0] in {(2, 1, 6), (1, 2, 6), (3, 2, 6), (2, 3, 6)}
        assert achievable(sc.final(s).cells)


def test_castle_floating_singles_and_temporary_blocks(blueprint_dir):
    s = blueprint(blueprint_dir, "castle")
    cells = set(s.cells)
    floating = cells - grounded(cells)
    # floating singles: no face neighbour at all in the blueprint
    assert len(floating) == 5 and all(shift(c, d) not in cells for c in floating for d in SIX)
    # pairwise more than 2 apart (Manhattan), so no one block touches two: >= one prop each
    assert all(sum(abs(a - b) for a, b in zip(p, q)) > 2 for p, q in itertools.combinations(floating, 2))
    with pytest.raises(FloatingStructureError, match=r"^castle: 5 block\(s\)") as info:
        plan_scaffold(s, name="castle")
    assert set(info.value.cells) == floating and str(info.value).count("[") == 3 and " ..." in str(info.value)
    # refused cells that do hold to the floor: the temporary blocks' job
    refused = cells - buildable(cells) - floating
    assert refused
    plans = {m: plan_scaffold(s, method=m, props=True, name="castle") for m in METHODS}
    for m, sc in plans.items():
        check_plan(s, sc, m)
        assert len(sc.props) >= len(floating)
        assert all(any(shift(c, d) in set(sc.props) for d in SIX) for c in floating)
        if not achievable(cells | set(sc.props)):
            assert sc.removal
    milp, greedy = plans["milp"], plans["greedy"]
    assert milp.props == greedy.props                 # props do not depend on the method
    assert len(milp.removal) <= len(greedy.removal)
    assert milp.status == "optimal" and milp.gap == pytest.approx(0.0)
