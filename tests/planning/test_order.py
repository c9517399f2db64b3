"""`BlockOrder`: the order a lid over a closed cavity is set in (strips out to its open rim)."""

from __future__ import annotations

from contextlib import ExitStack

import pytest

from smac_opt.lattice import Structure
from smac_opt.planning import Site, placement_reach
from smac_opt.planning import order as order_module
from smac_opt.planning.builder import TaskBuilder
from smac_opt.planning.placement import beside, placement_order


def closed_box(w: int, h: int) -> Structure:
    return Structure.from_cells([(x, y, z) for x in range(w) for y in range(w) for z in range(h)
                                 if z in (0, h - 1) or x in (0, w - 1) or y in (0, w - 1)])


def held_from(cell, against, k: int):
    """The cell ``k`` cells in front of the face of ``cell`` opposite ``against``."""
    return tuple(a + k * (a - b) for a, b in zip(cell, against))


@pytest.mark.parametrize("w", [5, 8])
def test_a_lid_goes_in_strips_each_block_held_through_the_strip_still_open(w, monkeypatch):
    """The walls of a closed box stand; its lid's middle is over the cavity, so each of those blocks
    is set sideways against a neighbour already set, held by the face opposite (paper §III-C) with
    the two cells in front of that face free (the foot and its link). The last of them needs a side
    the layer leaves open: the rim in front of the strips goes after them. The order is not searched
    for (a lid of more blocks than the search visits states, `ORDER_NODES`, would have none): with
    the search cut to 10 states it is the same."""
    monkeypatch.setattr(order_module, "ORDER_NODES", 10)
    s = closed_box(w, 4)
    builder = TaskBuilder(Site.default(s, 1), placement_reach(), s.cells)
    lid = s.layer(3)
    with ExitStack() as stack:
        for c in sorted((c for c in s.cells if c[2] < 3), key=lambda c: c[2]):
            stack.enter_context(builder.order._supposing(c))
        builder.begin_layer(3, lid)
        queue = list(reversed(placement_order(lid, lid[len(lid) // 2], builder.state.built)))
        order = builder.order._hanging_order(0, queue)
        assert len(builder.order._search(0, queue, tops_only=False)) < len(lid)
    assert sorted(order) == sorted(lid)
    when = {c: k for k, c in enumerate(order)}
    hanging = [c for c in lid if 0 < c[0] < w - 1 and 0 < c[1] < w - 1]
    for c in hanging:
        against = [n for n in beside(c) if when[n] < when[c]
                   and all(when.get(held_from(c, n, k), len(order)) > when[c] for k in (1, 2))]
        assert against, f"{c}: no neighbour set before it with the two cells opposite still free"
    last = max(when[c] for c in hanging)
    assert any(when[n] > last for n in beside(max(hanging, key=when.get)) if n in when)
