"""The gymnasium environment ``emirl/PincherSort-v0``: registration, gymnasium's own checker,
seeding, masks, rendering, and the same episodes as the dm_env environment."""

import subprocess
import sys
import warnings

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import sim  # noqa: F401  (registers the environment)
from irl.domains.sorting.vocabulary import (
    N_ACTIONS,
    Action,
    BallPosition,
    BallType,
    applicable_actions,
    correct_action,
)
from sim.env import SortingEnv
from sim.gym_env import ENV_ID, PincherSortEnv


def test_import_registers_without_building_anything():
    code = ("import sys, sim, gymnasium; gymnasium.spec('emirl/PincherSort-v0'); "
            "assert 'sim.pincher_sim' not in sys.modules and 'mujoco' not in sys.modules")
    subprocess.run([sys.executable, "-c", code], check=True)


def test_gymnasium_check_env_passes():
    env = gymnasium.make(ENV_ID, render_mode="rgb_array")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env.unwrapped)
    # the poses are unbounded (a dropped ball can roll anywhere on the floor plane); any other
    # warning of the checker is a failure
    others = [str(w.message) for w in caught if "infinity" not in str(w.message)]
    assert others == []
    env.close()


def test_spaces_match_the_dm_env_observation():
    env = PincherSortEnv()
    obs, info = env.reset(seed=0)
    assert env.action_space == gymnasium.spaces.Discrete(N_ACTIONS)
    assert set(obs) == set(SortingEnv().observation_spec())
    assert env.observation_space.contains(obs)
    assert info["action_mask"].dtype == np.int8 and info["action_mask"].shape == (N_ACTIONS,)


def test_reset_seed_is_reproducible_and_seeds_differ():
    env = PincherSortEnv()
    a, _ = env.reset(seed=5)
    b, _ = env.reset(seed=5)
    c, _ = env.reset(seed=6)
    for k in a:
        np.testing.assert_array_equal(a[k], b[k])
    assert any(not np.array_equal(a[k], c[k]) for k in a)


def test_a_correct_sort_with_the_mask():
    env = PincherSortEnv(ball_types=(BallType.SOFT_GREEN,))
    obs, info = env.reset(seed=0)
    for _ in range(10):
        state = (obs["ball_position"], obs["ball_type"], obs["holding_ball"], obs["time_bin"])
        applicable = applicable_actions(state[0], bool(state[2]))
        assert np.flatnonzero(info["action_mask"]).tolist() == [int(a) for a in applicable]
        obs, reward, terminated, truncated, info = env.step(int(correct_action(state)))
        assert reward == 0.0
        if terminated or truncated:
            break
    assert terminated and not truncated
    assert info["action_mask"].sum() == 0
    outcome = info["outcome"]
    assert outcome["outcome"] in ("sorted", "dropped")  # the correct sort never misplaces
    assert (outcome["outcome"] == "sorted") == (obs["ball_position"] == BallPosition.BIN2)


def test_truncation_and_step_after_the_end():
    env = PincherSortEnv(max_steps=2)
    env.reset(seed=0)
    _, _, term, trunc, _ = env.step(Action.RELEASE_DEFAULT)  # not applicable: a no-op
    assert not term and not trunc
    _, _, term, trunc, _ = env.step(Action.RELEASE_DEFAULT)
    assert trunc and not term
    with pytest.raises(RuntimeError, match="reset"):
        env.step(0)


@pytest.mark.parametrize("action, exc", [(2.7, TypeError), ("1", TypeError), (True, TypeError),
                                         (np.float32(1), TypeError), (7, ValueError),
                                         (-1, ValueError)])
def test_bad_actions_are_rejected(action, exc):
    env = PincherSortEnv()
    env.reset(seed=0)
    with pytest.raises(exc, match="action"):
        env.step(action)


@pytest.mark.parametrize("kwargs, exc", [({"max_steps": 0}, ValueError),
                                         ({"max_steps": 1.5}, TypeError),
                                         ({"render_mode": "human"}, ValueError)])
def test_bad_options_are_rejected(kwargs, exc):
    with pytest.raises(exc):
        PincherSortEnv(**kwargs)


def test_render_gives_an_rgb_frame():
    env = gymnasium.make(ENV_ID, render_mode="rgb_array", width=64, height=48)
    env.reset(seed=0)
    frame = env.render()
    assert frame.shape == (48, 64, 3) and frame.dtype == np.uint8
    assert frame.std() > 0  # not a blank image
    env.close()
    env.close()


def test_gym_and_dm_env_run_the_same_episode():
    """The same ball physics and action give the same observations through either interface."""
    types = (BallType.HARD_BLACK,)
    gym_env = PincherSortEnv(ball_types=types)
    dm = SortingEnv(ball_types=types)
    obs, _ = gym_env.reset(seed=3)
    # gymnasium seeds np_random from the seed in its own way: draw the dm ball from it too
    dm._rng = gymnasium.utils.seeding.np_random(3)[0]
    ts = dm.reset()
    for a in (Action.GRAB_DEFAULT, Action.MOVE_CENTER, Action.MOVE_BIN1):
        for k in obs:
            np.testing.assert_array_equal(obs[k], ts.observation[k])
        obs, *_ = gym_env.step(a)
        ts = dm.step(a)
