"""The correct sort, written once: CORRECT_BIN, correct_action and TRUE_WEIGHTS agree."""

import pytest

import irl.domains.sorting.vocabulary as vocab
from irl import optimal_policy
from irl.domains import sorting as so
from irl.domains.sorting import Action, BallPosition, BallType


def _situations():
    """Every (position, holding) pair, with or without actions."""
    return [(p, h) for p in BallPosition for h in (False, True)]


def test_true_weights_are_the_correct_sort():
    assert so.TRUE_WEIGHTS.tolist() == [1, 1, 0, 0, 0, 0, 1, 1, -0.5, 0.5, -0.5, 0.5]
    for bt in BallType:
        right = 0 if so.CORRECT_BIN[bt] == BallPosition.BIN1 else 1
        assert so.TRUE_WEIGHTS[4 * right + bt - 1] == 1.0
        assert so.TRUE_WEIGHTS[4 * (1 - right) + bt - 1] == 0.0
        assert (so.TRUE_WEIGHTS[8 + bt - 1] > 0) == bt.soft
    assert set(so.CORRECT_BIN) == set(BallType)
    assert [so.CORRECT_BIN[bt] for bt in BallType] == [BallPosition.BIN1] * 2 + [
        BallPosition.BIN2
    ] * 2


@pytest.mark.parametrize("gentle", [None, True, False])
def test_correct_action_covers_every_non_terminal_situation(gentle):
    for bt in BallType:
        for pos, hold in _situations():
            state = so.SortingState(pos, bt, hold, 3)
            if so.is_terminal(pos, hold):
                with pytest.raises(ValueError, match="terminal"):
                    so.correct_action(state, gentle)
                continue
            a = so.correct_action(state, gentle)
            assert a in so.applicable_actions(pos, hold)
            if a in so.GRAB_ACTIONS | so.RELEASE_ACTIONS:
                assert a.gentle == (bt.soft if gentle is None else gentle)
            if pos == BallPosition.CENTER:
                assert so.intended_outcome(pos, a)[0] == so.CORRECT_BIN[bt]


def test_correct_action_accepts_any_four_tuple():
    assert so.correct_action((0, 2, False, 0)) == Action.GRAB_GENTLE
    assert so.correct_action([BallPosition.CENTER, 3, True, 5]) == Action.MOVE_BIN2


def test_correct_action_is_optimal_for_the_true_weights(human):
    """Along the intended outcomes from every start, the optimal policy of TRUE_WEIGHTS in the
    human MDP takes the scripted action, and so does it over a wrong bin."""
    pi = optimal_policy(human, so.TRUE_WEIGHTS)
    for bt in BallType:
        for tb in range(so.N_TIME_BINS):
            pos, hold = BallPosition.TABLE, False
            for t in range(human.horizon):
                state = so.SortingState(pos, bt, hold, tb)
                a = Action(int(pi[t, so.encode(*state)]))
                assert a == so.correct_action(state)
                pos, hold = so.intended_outcome(pos, a)
            assert so.is_terminal(pos, hold) and pos == so.CORRECT_BIN[bt]
        for wrong in (BallPosition.BIN1, BallPosition.BIN2):
            state = so.SortingState(wrong, bt, True, 0)
            assert Action(int(pi[3, so.encode(*state)])) == so.correct_action(state)


def test_vocabulary_stays_light():
    """sim/ imports the vocabulary alone: it must not pull in the MDPs."""
    src = open(vocab.__file__).read()
    assert "import irl" not in src and "from irl" not in src and "from ." not in src
    assert so.GRASPS == ("default", "gentle")
    assert not hasattr(BallType.SOFT_RED, "color")
