"""The block ledger: each move of a block is checked, and a broken rule names the block and the cell."""

from __future__ import annotations

import pytest

from smac_opt.sim.ledger import BlockLedger, LedgerError


FEED = (-1, -1, 0)


def fed_ledger() -> BlockLedger:
    ledger = BlockLedger()
    ledger.fed(0, (-1, -1, 0))
    return ledger


def test_a_block_goes_feed_gripper_handoff_gripper_placed():
    ledger = fed_ledger()
    ledger.pick(1, 0, (-1, -1, 0))
    assert str(ledger.where[0]) == "in robot 1's gripper" and not ledger.loose
    ledger.release(1, 0, (3, 3, 0), placed=False)
    assert ledger.loose == {(3, 3, 0): 0} and str(ledger.where[0]) == "lies loose at [3, 3, 0]"
    ledger.pick(2, 0, (3, 3, 0))
    ledger.release(2, 0, (5, 5, 0), placed=True)
    assert ledger.placed == {(5, 5, 0): 0} and ledger.problems([(5, 5, 0)]) == []


@pytest.mark.parametrize("move, message", [
    (lambda g: g.pick(1, 0, (7, 4, 1)), "robot 1 picks block 0 at [7, 4, 1], but it lies loose at [-1, -1, 0]"),
    (lambda g: g.pick(1, 5, (-1, -1, 0)), "picks block 5 at [-1, -1, 0], but it was never fed"),
    (lambda g: g.release(1, 0, (0, 0, 0), placed=True), "robot 1 sets block 0 into [0, 0, 0], but it lies loose"),
    (lambda g: g.fed(1, (-1, -1, 0)), "block 1 is fed into [-1, -1, 0], which holds block 0"),
    (lambda g: g.fed(0, (-2, -1, 0)), "block 0 is fed again"),
])
def test_illegal_moves_raise_naming_block_and_cell(move, message):
    with pytest.raises(LedgerError, match=message.replace("[", r"\[").replace("]", r"\]")):
        move(fed_ledger())


def test_a_full_gripper_and_an_occupied_cell_are_refused():
    ledger = fed_ledger()
    ledger.pick(1, 0, (-1, -1, 0))
    ledger.fed(1, (-1, -1, 0))
    with pytest.raises(LedgerError, match="while holding block 0"):
        ledger.pick(1, 1, (-1, -1, 0))
    ledger.pick(2, 1, (-1, -1, 0))
    ledger.release(2, 1, (2, 2, 1), placed=False)
    with pytest.raises(LedgerError, match=r"into \[2, 2, 1\], which holds block 1 \(lies loose"):
        ledger.release(1, 0, (2, 2, 1), placed=False)  # a hand-off cell holds one block at most


def test_the_end_of_a_run_lists_what_is_left():
    ledger = fed_ledger()
    ledger.fed(1, (9, 9, 0))
    ledger.pick(3, 1, (9, 9, 0))
    problems = ledger.problems([(0, 0, 0), (1, 0, 0)])
    assert problems == ["block 0 left loose at [-1, -1, 0]", "robot 3 still holds block 1",
                        "2 blueprint cells never placed: [0, 0, 0], [1, 0, 0]"]


def test_the_operator_takes_blocks_back_and_feeds_them_again():
    ledger = BlockLedger()
    ledger.fed(0, FEED)
    ledger.pick(1, 0, FEED)
    ledger.fed(1, FEED)
    ledger.recover(1, 0)                      # robot 1 stopped holding block 0
    ledger.unfeed(1, FEED)                    # the next block goes back too: block 0 is fed first
    assert str(ledger.where[0]) == str(ledger.where[1]) == "is with the operator, to be fed again"
    assert ledger.problems([]) == ["block 0 was never fed again", "block 1 was never fed again"]
    ledger.fed(0, FEED)
    ledger.pick(2, 0, FEED)
    ledger.fed(1, FEED)
    with pytest.raises(LedgerError, match="fed again, but it lies loose"):
        ledger.fed(1, (5, 5, 0))
    with pytest.raises(LedgerError, match="takes block 0 from robot 1"):
        ledger.recover(1, 0)
    with pytest.raises(LedgerError, match="takes block 0 back"):
        ledger.unfeed(0, FEED)


def test_a_failed_block_is_taken_out_and_collected_for_good():
    ledger = BlockLedger()
    ledger.fed(0, FEED)
    ledger.pick(1, 0, FEED)
    ledger.release(1, 0, (0, 0, 0), placed=True)
    with pytest.raises(LedgerError, match="removes block 0 from \\[1, 0, 0\\], but it is placed at \\[0, 0, 0\\]"):
        ledger.remove(1, 0, (1, 0, 0))
    ledger.remove(1, 0, (0, 0, 0))
    assert ledger.occupant((0, 0, 0)) is None and ledger.held == {1: 0}
    with pytest.raises(LedgerError, match="collects block 0 from robot 2"):
        ledger.collect(2, 0)
    ledger.collect(1, 0)
    assert str(ledger.where[0]) == "was collected by the operator"
    with pytest.raises(LedgerError, match="fed again, but it was collected"):
        ledger.fed(0, FEED)
    assert ledger.problems([(0, 0, 0)]) == ["1 blueprint cells never placed: [0, 0, 0]"]
