"""The data the viewer and the video are drawn from (`viz.scene`): block states and FK robot poses.

Block states are checked against a ledger rebuilt here from the log (a few lines that share no code
with `viz.scene`); robot poses against the faces the log names and the robot's link lengths.
"""

from __future__ import annotations

import numpy as np
import pytest

from smac_opt.design import InchwormGeometry
from smac_opt.errors import InvalidInputError
from smac_opt.lattice import Face
from smac_opt.viz.scene import (CARRIED, EVENT_KINDS, GONE, LOOSE, OFFLINE, PLACED, RUN_PALETTE, legend, load_run,
                             run_scene, verdict_of)

G = InchwormGeometry.paper()


def ledger(events):
    """(t, {block: ("loose" | "placed", cell) | ("held", robot, foot)}) after each time step of the log."""
    where, out = {}, []
    for e in events[1:]:
        name, b = e["event"], e.get("block")
        if name == "fed":
            where[b] = ("loose", tuple(e["cell"]))
        elif name in ("picked", "removed"):
            where[b] = ("held", e["robot"], e["foot"])
        elif name == "placed":
            where[b] = ("placed", tuple(e["cell"]))
        elif name == "handed-off":
            where[b] = ("loose", tuple(e["cell"]))
        elif name in ("returned", "unfed"):
            where.pop(b, None)
        else:
            continue
        if out and out[-1][0] == e["t"]:
            out[-1] = (e["t"], dict(where))
        else:
            out.append((e["t"], dict(where)))
    return out


def as_ledger(scene, t):
    state, cell, carrier = scene.states_at(t)
    got = {}
    for i, b in enumerate(scene.blocks):
        if state[i] in (LOOSE, PLACED):
            got[int(b)] = ("loose" if state[i] == LOOSE else "placed", tuple(int(v) for v in cell[i]))
        elif state[i] == CARRIED:
            rid, foot = divmod(int(carrier[i]), 2)
            got[int(b)] = ("held", scene.robots[rid].id, foot + 1)
    return got


def face_centre(face: Face) -> np.ndarray:
    return np.array(face.cell) + 0.5 + 0.5 * np.array(face.direction.vector)


def test_block_states_after_every_event_match_a_ledger_rebuilt_from_the_log(cube_events):
    scene = run_scene(cube_events)
    checked = ledger(cube_events)
    assert len(checked) > 50
    for t, where in checked:
        assert as_ledger(scene, t) == where, f"t={t}"
    assert as_ledger(scene, scene.t_end) == {b: w for b, w in checked[-1][1].items()}
    assert sorted(w for w in checked[-1][1].values()) == sorted(
        ("placed", tuple(c)) for c in cube_events[0]["blueprint"])


def one_block_log() -> list[dict]:
    """The smallest log: one robot on the floor picks the block fed at (-1, -1) and places it at the origin."""
    header = {"t": 0, "robot": None, "event": "site", "version": 1, "floor": [-1, -1, 2, 2], "feeds": [[-1, -1]],
              "homes": [[-1, -1, -1]], "blueprint": [[0, 0, 0]],
              "robots": [{"id": 0, "anchor": "-1,0,-1,+z", "anchor_foot": 1}],
              "geometry": {"block_side": G.block_side, "a": G.a, "b": G.b, "c": G.c, "d": G.d,
                           "foot_offset": G.foot_offset, "foot_thickness": G.foot_thickness,
                           "foot_radius": G.foot_radius, "link_radius": G.link_radius,
                           "joint_limits": [list(p) for p in G.joint_limits]},
              "timing": {"mode": "paper", "step_s": 40.0, "engage_s": 20.0, "disengage_s": 10.0}}
    events = [header,
              {"t": 0.0, "robot": None, "event": "fed", "block": 7, "cell": [-1, -1, 0]},
              {"t": 30.0, "robot": 0, "event": "picked", "start": 0.0, "block": 7, "cell": [-1, -1, 0],
               "stance": "-1,0,-1,+z", "foot": 2},
              {"t": 60.0, "robot": 0, "event": "placed", "purpose": "build", "start": 30.0, "block": 7,
               "cell": [0, 0, 0], "attach": "0,0,-1,+z", "stance": "-1,0,-1,+z", "foot": 2}]
    return events


def test_one_block_fed_picked_and_placed_is_loose_then_held_then_placed():
    scene = run_scene(one_block_log(), title="one block")
    assert [as_ledger(scene, t) for t in (0.0, 29.0, 30.0, 59.0, 60.0)] == [
        {7: ("loose", (-1, -1, 0))}, {7: ("loose", (-1, -1, 0))}, {7: ("held", 0, 2)}, {7: ("held", 0, 2)},
        {7: ("placed", (0, 0, 0))}]
    # while held, the block hangs under foot 2's sole: its centre half a block beyond the sole
    pts, axes = scene.robots[0].at(30.0)
    centre, state = scene.block_positions_at(30.0)
    assert state[0] == CARRIED
    assert np.allclose(centre[0], pts[-1] - 0.5 * axes[1, 1])
    assert np.allclose(centre[0], [-0.5, -0.5, 0.5], atol=1e-9)   # docked on the block's top at the pick
    assert np.allclose(scene.block_positions_at(60.0)[0][0], [0.5, 0.5, 0.5])
    assert scene.info["placed_t"][0] == 60.0 and scene.info["placed_by"][0] == 0
    assert [RUN_PALETTE[s][0].split(" ")[0] for s in scene.changes["state"]] == ["loose", "carried", "placed"]
    assert scene.states_at(-1.0)[0][0] == GONE


def test_an_offline_block_turns_red_and_a_stopped_robot_leaves_the_scene():
    events = one_block_log() + [
        {"t": 90.0, "robot": None, "event": "block-offline", "cell": [0, 0, 0]},
        {"t": 95.0, "robot": None, "event": "led", "cell": [0, 0, 0], "led": "green"},
        {"t": 100.0, "robot": 0, "event": "robot-stopped", "reassigned_to": None, "tasks": 0, "recovered": None}]
    scene = run_scene(events)
    assert [int(scene.states_at(t)[0][0]) for t in (60.0, 90.0, 95.0)] == [PLACED, OFFLINE, PLACED]
    assert scene.robots[0].stopped_at == 100.0 and scene.t_end == 100.0
    e = scene.events[0]
    assert [EVENT_KINDS[k] for k in e["kind"]] == ["picked", "placed", "robot-stopped"]
    assert e["t"].tolist() == [0.0, 30.0, 100.0] and e["block"].tolist() == [7, 7, -1]   # action starts


def test_fk_puts_both_feet_on_the_faces_each_step_names(cube_events):
    scene = run_scene(cube_events)
    steps = [e for e in cube_events if e["event"] == "step"]
    assert len(steps) > 20
    for e in steps:
        pts, axes = scene.robots[e["robot"]].at(e["t"])
        to, anchor = Face.parse(e["to"]), Face.parse(e["anchor"])
        moved, fixed = e["foot"] - 1, e["anchor_foot"] - 1
        # a foot carrying the block docks the block's male face: its sole is one block further out
        out_to = 1.0 if e["carry_foot"] == e["foot"] else 0.0
        out_anchor = 1.0 if e["carry_foot"] == e["anchor_foot"] else 0.0
        sole = {0: pts[0], 1: pts[-1]}
        assert np.allclose(sole[moved], face_centre(to) + out_to * np.array(to.direction.vector), atol=1e-9)
        assert np.allclose(sole[fixed], face_centre(anchor) + out_anchor * np.array(anchor.direction.vector),
                           atol=1e-9)
        assert np.allclose(axes[moved, 1], to.direction.vector, atol=1e-9)       # sole z = face normal
        assert np.allclose(axes[fixed, 1], anchor.direction.vector, atol=1e-9)


def test_every_sample_keeps_the_link_lengths_of_the_robot(cube_events):
    scene = run_scene(cube_events, substeps=5)
    L = G.block_side
    for track in scene.robots:
        p = track.points
        assert len(p) > 100
        for (i, j), length in {(1, 2): G.a, (2, 3): G.b, (3, 4): G.c, (4, 5): G.d}.items():
            assert np.allclose(np.linalg.norm(p[:, j] - p[:, i], axis=1), length / L, atol=1e-9)
        assert np.all(np.diff(track.t) >= 0)


def test_a_log_without_a_site_header_is_one_clear_error(tmp_path):
    with pytest.raises(InvalidInputError, match="site header"):
        run_scene([{"t": 0, "event": "fed"}])
    bad = tmp_path / "events.jsonl"
    bad.write_text('{"t": 0, "event": "site"}\nnot json\n')
    with pytest.raises(InvalidInputError, match="line 2 is not JSON"):
        load_run(tmp_path)
    with pytest.raises(InvalidInputError, match="no run at"):
        load_run(tmp_path / "missing")


def test_a_block_fed_into_the_cell_a_carried_block_still_fills_is_drawn_once_that_block_clears_it():
    """The operator feeds the next block (8) into the feed cell as soon as block 7 is picked there; the
    two would be drawn in one another (z-fighting) until the carrier lifts 7 out."""
    events = one_block_log()
    events.insert(3, {"t": 30.0, "robot": None, "event": "fed", "block": 8, "cell": [-1, -1, 0]})
    scene = run_scene(events)

    def drawn(t):
        centre, state, shown = scene.drawn_at(t)
        return {int(b): RUN_PALETTE[s][0].split(" ")[0] for b, s, d in zip(scene.blocks, state, shown) if d}

    assert [drawn(t) for t in (0.0, 30.0, 60.0)] == [
        {7: "loose"}, {7: "carried"}, {7: "placed", 8: "loose"}]
    assert [int(s) for s in scene.states_at(30.0)[0]] == [CARRIED, LOOSE]      # 8 is there, only not drawn
    # the first instant the carried block no longer overlaps the feed cell, 8 is drawn
    later = [t for t in np.linspace(30.0, 60.0, 301) if 8 in drawn(float(t))]
    centre = scene.block_positions_at(later[0])[0][0]
    assert np.abs(centre - [-0.5, -0.5, 0.5]).max() >= 0.94


def test_the_verdict_is_the_summarys_or_else_what_the_log_alone_shows():
    events = one_block_log()
    assert verdict_of({"success": True, "blocks_placed": 1, "blocks_required": 1}, events) == (
        "success", "success: 1/1 blocks placed")
    assert verdict_of({"success": False, "failure": "deadlock: robot 0 waits", "blocks_placed": 0,
                       "blocks_required": 1}, events) == (
        "failed", "FAILED (0/1 blocks placed): deadlock: robot 0 waits")
    assert verdict_of(None, events[:3]) == ("failed", "did not finish: 0/1 blocks placed (no summary.json)")
    assert verdict_of(None, events) == ("unknown", "verdict unknown (no summary.json): 1/1 blocks placed")
    assert run_scene(events[:3]).verdict == verdict_of(None, events[:3])


def test_a_run_legend_lists_placed_loose_and_carried_even_at_zero_and_the_rest_when_present():
    names = [name for name, _, _ in legend(run_scene(one_block_log()[:3]))[0]]      # nothing placed yet
    assert names == ["placed (LED green)", "loose (LED flashing yellow)", "carried"]
    events = one_block_log() + [{"t": 90.0, "robot": None, "event": "block-offline", "cell": [0, 0, 0]}]
    entries, note = legend(run_scene(events))
    assert [(name, codes) for name, _, codes in entries] == [
        ("placed (LED green)", (PLACED,)), ("loose (LED flashing yellow)", (LOOSE,)), ("carried", (CARRIED,)),
        ("offline (LED red)", (OFFLINE,))]
    assert note == ""


def test_a_plan_legend_has_one_entry_per_claiming_robot_and_says_what_its_shades_mean():
    from smac_opt import structures
    from smac_opt.planning import plan_construction
    from smac_opt.site import Site
    from smac_opt.viz.web import plan_scene

    s = structures.stairs()
    scene = plan_scene(plan_construction(s, site=Site.default(s, 2, seed=0)))
    entries, note = legend(scene)
    assert [name for name, _, _ in entries] == ["claimed by R0", "claimed by R1"]
    assert sorted(k for _, _, codes in entries for k in codes) == sorted(
        int(v) for v in np.unique(scene.changes["state"]))                    # every block counted once
    assert "shade" in note and not any("shade" in name for name, _, _ in entries)


def test_the_structure_box_holds_the_floor_the_feeds_and_the_resting_cells_not_the_robots():
    scene = run_scene(one_block_log())
    lo, hi = scene.structure_bounds(headroom=1.0)
    assert lo.tolist() == [-1.0, -1.0, 0.0] and hi.tolist() == [3.0, 3.0, 2.0]
    assert scene.bounds()[1][2] > hi[2] - 1.0                                   # the robot reaches higher
