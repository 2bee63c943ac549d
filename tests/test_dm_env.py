"""dm_env's own conformance tests on :class:`sim.env.SortingEnv`, plus its input checks."""

import dm_env
import numpy as np
import pytest
from absl.testing import absltest
from dm_env import test_utils

from irl.domains.sorting.vocabulary import Action, BallPosition, BallType
from sim.env import SortingEnv
from sim.pincher_sim import SimConfig, Variability

NOOP = Action.RELEASE_DEFAULT  # not applicable with the ball on the table: costs no physics
SORT_WHITE = (Action.GRAB_DEFAULT, Action.MOVE_CENTER, Action.MOVE_BIN2, Action.RELEASE_DEFAULT)


def make_env(max_steps=3):
    return SortingEnv(seed=0, ball_types=(BallType.HARD_WHITE,), max_steps=max_steps,
                      config=SimConfig(variability=Variability.none()))


class SortingEnvConformance(test_utils.EnvironmentTestMixin, absltest.TestCase):
    """The mixin, with an action sequence that ends episodes by max_steps and by a sort."""

    def make_object_under_test(self):
        return make_env(max_steps=3)

    def make_action_sequence(self):
        # 3 no-ops: LAST by max_steps; then a FIRST; then the sort ends by termination
        yield from [NOOP] * 4
        yield from SORT_WHITE
        yield NOOP


def test_step_after_truncation_starts_a_new_episode():
    env = make_env(max_steps=2)
    assert env.reset().first()
    assert env.step(NOOP).mid()
    ts = env.step(NOOP)
    assert ts.last() and ts.discount == 1.0  # truncated, not terminated
    assert env.step(NOOP).first()
    assert env.step(NOOP).mid()


def test_step_after_termination_starts_a_new_episode():
    env = make_env(max_steps=12)
    env.reset()
    for a in SORT_WHITE:
        ts = env.step(a)
    assert ts.last() and ts.discount == 0.0
    assert ts.observation["ball_position"] == BallPosition.BIN2
    assert env.step(NOOP).first()


@pytest.mark.parametrize("action", [2.7, 2.0, "1", True, np.bool_(True), None, [1],
                                    np.array([1]), np.float64(1.0)])
def test_non_integer_actions_are_rejected(action):
    env = make_env()
    env.reset()
    with pytest.raises(TypeError, match="action"):
        env.step(action)


@pytest.mark.parametrize("action", [-1, 7, np.int64(9)])
def test_out_of_range_actions_are_rejected(action):
    env = make_env()
    env.reset()
    with pytest.raises(ValueError, match="action"):
        env.step(action)


@pytest.mark.parametrize("action", [1, np.int64(1), np.int32(1), np.uint8(1), np.array(1),
                                    Action.GRAB_GENTLE])
def test_integer_actions_are_accepted(action):
    env = make_env()
    env.reset()
    assert env.step(action).observation["holding_ball"] in (0, 1)


@pytest.mark.parametrize("max_steps, exc", [(0, ValueError), (-1, ValueError),
                                            (2.5, TypeError), ("3", TypeError),
                                            (True, TypeError)])
def test_bad_max_steps_is_rejected(max_steps, exc):
    with pytest.raises(exc, match="max_steps"):
        make_env(max_steps=max_steps)


def test_step_on_a_fresh_env_validates_the_action_too():
    with pytest.raises(TypeError):
        make_env().step(2.7)
    assert isinstance(make_env().step(0), dm_env.TimeStep)
