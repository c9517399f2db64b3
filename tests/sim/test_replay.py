"""The replay checker: hand-written logs, one clean, and one mutation per rule with its exact message."""

from __future__ import annotations

import json
import time
from dataclasses import asdict

from smac_opt.design.geometry import InchwormGeometry
from smac_opt.sim.replay import ReplayReport, replay, replay_file

START = "1,0,-1,+z"


def header(robots=((0, START, 1),), floor=(-1, -1, 1, 1), blueprint=((0, 0, 0),), mode="paper") -> dict:
    """A site for a 1-block plane on a 3 x 3 floor, feed at [-1, -1], paper robot and timing."""
    return {"t": 0.0, "robot": None, "event": "site", "version": 1, "floor": list(floor),
            "feeds": [[-1, -1]], "homes": [[-1, -1, -1]], "blueprint": [list(c) for c in blueprint],
            "robots": [{"id": i, "anchor": a, "anchor_foot": f} for i, a, f in robots],
            "geometry": asdict(InchwormGeometry.paper()),
            "timing": {"mode": mode, "step_s": 40.0, "engage_s": 20.0, "disengage_s": 10.0}}


def fed(t, block, cell=(-1, -1, 0)) -> dict:
    return {"t": t, "robot": None, "event": "fed", "block": block, "cell": list(cell)}


def picked(start, t, block, cell=(-1, -1, 0), robot=0, stance=START, foot=2) -> dict:
    return {"t": t, "robot": robot, "event": "picked", "start": start, "block": block, "cell": list(cell),
            "stance": stance, "foot": foot}


def placed(start, t, block, cell=(0, 0, 0), attach="0,0,-1,+z", robot=0, stance=START, foot=2,
           event="placed") -> dict:
    ev = {"t": t, "robot": robot, "event": event, "start": start, "block": block, "cell": list(cell),
          "attach": attach, "stance": stance, "foot": foot}
    return ev | ({"purpose": "build"} if event == "placed" else {})


def step(start, t, anchor, to, src=None, robot=0, anchor_foot=1, carrying=None, carry_foot=None) -> dict:
    return {"t": t, "robot": robot, "event": "step", "start": start, "anchor": anchor, "anchor_foot": anchor_foot,
            "foot": 3 - anchor_foot, "from": src, "to": to, "carrying": carrying, "carry_foot": carry_foot}


def one_block_log() -> list[dict]:
    """Feed, pick at the feed, place at [0, 0, 0]: 30 s per pick or place, as the executor times them."""
    return [header(), fed(0.0, 0), picked(3.0, 33.0, 0), placed(33.0, 66.0, 0),
            {"t": 66.0, "robot": 0, "event": "done"}]


def violations(events, **kw) -> tuple[str, ...]:
    return replay(events, **kw).violations


def test_a_clean_one_block_log_replays_ok():
    r = replay(one_block_log())
    assert r == ReplayReport(ok=True, violations=(), placed=1, required=1, makespan_s=66.0, steps=0)
    assert r.first() is None


def test_walking_steps_alternate_feet_and_are_counted():
    log = [header(), step(0.0, 30.0, START, "0,0,-1,+z"),                  # free foot 2 docks: 40 - 10 s
           step(30.0, 70.0, "0,0,-1,+z", "0,1,-1,+z", src=START, anchor_foot=2),
           fed(70.0, 0), picked(70.0, 100.0, 0, stance="0,1,-1,+z", foot=2),
           placed(100.0, 130.0, 0, stance="0,1,-1,+z", foot=2)]
    # after the second step foot 1 is anchored on 0,1,-1,+z and foot 2 is docked on 0,0,-1,+z,
    # so foot 2 must pick, freeing 0,0,-1,+z which the placed block then covers
    r = replay(log)
    assert r.ok, r.violations
    assert (r.steps, r.placed, r.makespan_s) == (2, 1, 130.0)


def test_a_pick_where_the_block_is_not_is_named():
    log = one_block_log()
    log[2] = picked(3.0, 33.0, 0, cell=(0, -1, 0))
    assert violations(log)[0] == "t=33.0 s: robot 0 picks block 0 at [0, -1, 0], but it lies at [-1, -1, 0]"


def test_a_pick_with_a_full_gripper_is_named():
    log = one_block_log()[:3] + [fed(33.0, 1), picked(33.0, 63.0, 1)]
    assert violations(log)[0] == "t=63.0 s: robot 0 picks block 1 at [-1, -1, 0] with foot 2, " \
                                 "but that foot already holds block 0"


def test_a_place_by_a_robot_that_does_not_hold_the_block_is_named():
    two = header(robots=((0, START, 1), (1, "1,1,-1,+z", 1)))
    log = [two, fed(0.0, 0), picked(3.0, 33.0, 0), placed(33.0, 66.0, 0, robot=1, stance="1,1,-1,+z")]
    # one violation, no echo at the end: the ledger takes the log's word once it has objected
    assert violations(log) == (
        "t=66.0 s: robot 1 places block 0 at [0, 0, 0] with foot 2, but robot 0 holds it in foot 2",)


def test_a_hand_off_into_an_occupied_cell_is_named():
    log = [header(), fed(0.0, 0), picked(3.0, 33.0, 0), fed(33.0, 1),
           placed(33.0, 66.0, 0, cell=(-1, -1, 0), attach="-1,-1,-1,+z", event="handed-off")]
    assert violations(log)[0] == "t=66.0 s: robot 0 hands off block 0 at [-1, -1, 0], " \
                                 "but the cell already holds block 1 (loose)"


def test_a_block_left_loose_and_a_cell_never_built_are_named_at_the_end():
    assert violations([header(), fed(0.0, 0)]) == (
        "t=0.0 s: at the end, block 0 lies loose at [-1, -1, 0]",
        "t=0.0 s: at the end, 1 blueprint cell(s) never placed: [0, 0, 0]",
    )


def test_a_block_set_against_a_loose_block_is_not_attached():
    log = [header(blueprint=[(-1, -1, 1)]), fed(0.0, 0), picked(3.0, 33.0, 0), fed(33.0, 1),
           placed(33.0, 66.0, 0, cell=(-1, -1, 1), attach="-1,-1,0,+z")]
    assert "t=66.0 s: robot 0 places block 0 at [-1, -1, 1] against -1,-1,0,+z, but [-1, -1, 0] is not solid " \
           "(it holds block 1 (loose))" in violations(log)


def test_placing_twice_into_one_cell_is_named():
    log = one_block_log()[:4] + [fed(66.0, 1), picked(66.0, 96.0, 1), placed(96.0, 126.0, 1)]
    r = replay(log)
    assert r.violations == ("t=126.0 s: robot 0 places block 1 at [0, 0, 0], but the cell already holds "
                            "block 0 (placed)",)
    assert (r.placed, r.required) == (2, 1)


def test_a_step_from_the_wrong_anchor_is_named():
    log = [header(), step(0.0, 30.0, "0,0,-1,+z", "1,1,-1,+z")]
    assert violations(log)[0] == "t=30.0 s: robot 0 steps foot 2 from free to 1,1,-1,+z with anchor " \
                                 "0,0,-1,+z, but it is anchored on 1,0,-1,+z"


def test_with_both_feet_docked_either_may_lift_next():
    """Mid-walk both feet are docked: the next step may swing the foot that docked last, anchored
    on the trailing one (the executor re-plans a broken-off walk so); once the trailing foot has
    lifted, it may not."""
    first = step(0.0, 30.0, START, "0,0,-1,+z")                # foot 2 docks; foot 1 still on START
    back = step(30.0, 70.0, START, "0,1,-1,+z", src="0,0,-1,+z", anchor_foot=1)
    assert violations([header(), first, back]) == ("t=70.0 s: at the end, 1 blueprint cell(s) never placed: [0, 0, 0]",)
    lifted = {"t": 40.0, "robot": 0, "event": "lifted", "start": 30.0, "foot": 1, "face": START}
    late = step(40.0, 80.0, START, "0,1,-1,+z", src="0,0,-1,+z", anchor_foot=1)
    assert "but it is anchored on 0,0,-1,+z" in violations([header(), first, lifted, late])[0]


def test_two_robots_docking_one_face_is_named():
    two = header(robots=((0, START, 1), (1, "1,1,-1,+z", 1)))
    log = [two, step(0.0, 30.0, "1,1,-1,+z", "0,0,-1,+z", robot=1), step(0.0, 30.0, START, "0,0,-1,+z")]
    assert violations(log)[0] == "t=30.0 s: robot 0 docks foot 2 on 0,0,-1,+z, but robot 1's foot 2 is docked there"


def test_a_block_fed_under_a_docked_foot_is_named():
    log = [header(robots=((0, "-1,-1,-1,+z", 1),)), fed(0.0, 0)]
    assert violations(log)[0] == "t=0.0 s: operator feeds block 0 at [-1, -1, 0], but robot 0's foot 1 " \
                                 "docked on -1,-1,-1,+z looks into it"


def test_a_pick_out_of_reach_is_named():
    far = header(robots=((0, "4,0,-1,+z", 1),), floor=(-1, -1, 5, 1))
    log = [far, fed(0.0, 0), picked(3.0, 33.0, 0, stance="4,0,-1,+z")]
    assert violations(log)[0] == "t=33.0 s: robot 0 picks block 0 at [-1, -1, 0] from stance 4,0,-1,+z: " \
                                 "-1,-1,-1,+z is out of reach (out_of_reach)"
    assert violations(log, check_reach=False)[0].startswith("t=33.0 s: at the end, robot 0 still holds")


def test_a_stride_out_of_reach_is_named():
    far = header(floor=(-1, -1, 5, 1), blueprint=())
    assert violations([far, step(0.0, 30.0, START, "5,0,-1,+z")]) == (
        "t=30.0 s: robot 0 steps foot 2 from free to 5,0,-1,+z: out of reach from 1,0,-1,+z "
        "(out_of_reach, carry none)",
    )


def test_a_step_shorter_than_step_s_is_named():
    log = [header(blueprint=()), step(0.0, 30.0, START, "0,0,-1,+z"),
           step(30.0, 50.0, "0,0,-1,+z", "1,1,-1,+z", src=START, anchor_foot=2)]
    assert violations(log) == ("t=50.0 s: robot 0's step lasts 20.0 s, less than the minimum 40.0 s "
                               "(paper timing)",)


def test_ompl_steps_need_only_engage_and_disengage():
    log = [header(mode="ompl", blueprint=()), step(0.0, 20.0, START, "0,0,-1,+z"),
           step(20.0, 45.0, "0,0,-1,+z", "1,1,-1,+z", src=START, anchor_foot=2)]
    assert violations(log) == ("t=45.0 s: robot 0's step lasts 25.0 s, less than the minimum 30.0 s "
                               "(ompl timing)",)


def test_overlapping_actions_are_named():
    log = one_block_log()
    log[3] = placed(20.0, 66.0, 0)
    assert violations(log) == ("t=66.0 s: robot 0's placed starts at 20.0 s, before its previous action "
                               "ended at 33.0 s",)


def test_times_must_not_decrease():
    log = one_block_log()
    log[4]["t"] = 50.0
    assert violations(log) == ("t=50.0 s: event 'done' comes after t=66.0 s (times must not decrease)",)


def test_a_robot_lifted_off_with_a_block_is_named_and_then_never_acts():
    log = one_block_log()[:3] + [{"t": 40.0, "robot": 0, "event": "robot-stopped"}, placed(40.0, 70.0, 0)]
    assert violations(log) == (
        "t=40.0 s: robot 0 is lifted off holding block 0 in foot 2",
        "t=70.0 s: robot 0 acts ('placed') after it was stopped",
        "t=70.0 s: at the end, 1 blueprint cell(s) never placed: [0, 0, 0]",
    )


def test_a_log_must_start_with_the_site_header():
    r = replay(one_block_log()[1:])
    assert not r.ok and r.violations == (
        "line 1: the log must start with a site header (event 'site', version 1), got 'fed'",)


def test_violations_are_capped_with_a_count_of_the_rest():
    log = [header(blueprint=[(x, 1, 0) for x in range(-1, 2)] + [(x, 0, 0) for x in range(-1, 2)])]
    r = replay(log, max_violations=0)
    assert r.violations == ("... and 1 more violation(s)",) and r.required == 6


def test_replay_file_reads_json_lines(tmp_path):
    path = tmp_path / "events.jsonl"
    path.write_text("\n".join(json.dumps(e) for e in one_block_log()) + "\n")
    assert replay_file(path) == replay(one_block_log())
    path.write_text(json.dumps(header()) + "\n{not json\n")
    assert replay_file(path).first().startswith("line 2: not JSON")


def test_thirty_thousand_events_replay_in_seconds():
    # a robot walking round three faces: each step's moving foot leaves the face two steps back
    cycle, log, t = [START, "0,0,-1,+z", "0,1,-1,+z"], [header()], 0.0
    for k in range(30_000):
        d = 40.0 if k else 30.0
        log.append(step(t, t + d, cycle[k % 3], cycle[(k + 1) % 3], src=cycle[(k - 1) % 3] if k else None,
                        anchor_foot=1 + k % 2))
        t += d
    wall = time.perf_counter()
    r = replay(log)
    wall = time.perf_counter() - wall
    assert r.violations == (f"t={t:.1f} s: at the end, 1 blueprint cell(s) never placed: [0, 0, 0]",)
    assert r.steps == 30_000 and r.makespan_s == t
    assert wall < 5.0, f"{wall:.1f} s"


def removed(start, t, block, cell=(0, 0, 0), attach="0,0,-1,+z", robot=0, stance=START, foot=2) -> dict:
    return placed(start, t, block, cell, attach, robot, stance, foot, event="removed")


def returned(start, t, block, robot=0, stance=START, foot=2) -> dict:
    return {"t": t, "robot": robot, "event": "returned", "start": start, "block": block, "cell": [-1, -1, 0],
            "stance": stance, "foot": foot}


def replacement_log() -> list[dict]:
    """One block placed, taken out again (it failed), handed to the operator, and a fresh one set in."""
    return one_block_log()[:-1] + [removed(66.0, 96.0, 0), returned(96.0, 106.0, 0), fed(106.0, 1),
                                   picked(106.0, 136.0, 1), placed(136.0, 166.0, 1)]


def test_a_failed_block_taken_out_returned_and_replaced_replays_ok():
    r = replay(replacement_log())
    assert r.ok, r.violations
    assert (r.placed, r.required) == (1, 1)       # block 0 left the run; block 1 stands in its cell


def test_a_removal_of_a_block_something_is_set_against_is_named():
    log = [header(blueprint=((0, 0, 0), (0, 0, 1)))] + one_block_log()[1:-1] + [
        fed(66.0, 1), picked(66.0, 96.0, 1), placed(96.0, 126.0, 1, cell=(0, 0, 1), attach="0,0,0,+z"),
        removed(126.0, 156.0, 0)]
    (first, *_) = violations(log)
    assert "takes block 0 out of [0, 0, 0], but block 1 at [0, 0, 1] is set against it" in first


def test_removing_a_block_that_is_not_there_or_returning_one_not_held_is_named():
    log = replacement_log()
    log[4] = removed(66.0, 96.0, 0, cell=(1, 1, 0), attach="1,1,-1,+z")
    assert any("takes block 0 out of [1, 1, 0], but it is placed at [0, 0, 0]" in v for v in violations(log))
    log = one_block_log()[:-1] + [returned(66.0, 76.0, 0)]
    assert "hands block 0 to the operator at [-1, -1, 0] with foot 2, but it is placed at [0, 0, 0]" in violations(log)[0]


def test_a_return_shorter_than_a_disengage_is_named():
    log = replacement_log()
    log[5] = returned(96.0, 100.0, 0)
    assert "returned lasts 4.0 s, less than the minimum 10.0 s" in violations(log)[0]


def test_a_block_handed_back_to_be_fed_again_is_the_operators_and_a_collected_one_is_gone():
    # feed, pick, hand back at the feed ("again"), feed the same block again, pick, place
    back = returned(33.0, 43.0, 0)
    log = [header(), fed(0.0, 0), picked(3.0, 33.0, 0), {**back, "again": True}, fed(43.0, 0),
           picked(43.0, 73.0, 0), placed(73.0, 106.0, 0), {"t": 106.0, "robot": 0, "event": "done"}]
    assert replay(log).ok, violations(log)
    log[3] = back  # without "again" the operator keeps it out of the run: feeding it again is named
    assert any("operator feeds block 0 at [-1, -1, 0], but block 0 already exists" in v for v in violations(log))
