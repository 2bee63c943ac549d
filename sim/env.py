"""The sorting task as a ``dm_env.Environment`` (the dm_control convention).

Actions are the seven MDP actions (``int`` in ``0..6``); an episode is one ball. An action
that is not applicable in the current state is a no-op here (it costs no time and
``reward`` is 0), so RL agents can explore freely; :class:`sim.pincher_sim.PincherSim`
itself raises ValueError. Observations: the MDP state factors and the ball and tool poses.
The reward is left to the caller (``reward_fn(prev_state, action, outcome_state, sim)``);
by default it is 0.
"""

from __future__ import annotations

from collections.abc import Callable

import dm_env
import numpy as np
from dm_env import specs

from irl.domains.sorting.vocabulary import (
    N_ACTIONS,
    N_POSITIONS,
    N_TIME_BINS,
    N_TYPES,
    BallPosition,
    BallType,
    SortingState,
    applicable_actions,
)
from sim.pincher_sim import PincherSim, SimConfig


class SortingEnv(dm_env.Environment):
    """One ball per episode: reset puts a seeded ball on the pick spot."""

    def __init__(self, seed: int = 0, config: SimConfig | None = None,
                 ball_types: tuple[BallType, ...] = tuple(BallType), max_steps: int = 12,
                 reward_fn: Callable | None = None):
        self.sim = PincherSim(config)
        self._rng = np.random.default_rng(seed)
        self._types = tuple(BallType(t) for t in ball_types)
        self._max_steps = int(max_steps)
        self._reward_fn = reward_fn
        self._state: SortingState | None = None
        self._steps = 0

    def _observation(self) -> dict[str, np.ndarray]:
        s, sim = self._state, self.sim
        d = sim.data
        return {
            "ball_position": np.int64(s.ball_position),
            "ball_type": np.int64(s.ball_type),
            "holding_ball": np.int64(s.holding_ball),
            "time_bin": np.int64(s.time_bin),
            "ball_pos": sim.ball_pos,
            "ball_quat": sim.ball_quat,
            "tool_pos": sim.tool_pos,
            "gripper_opening": np.float64(d.qpos[sim.scene.finger_qpos].sum()),
        }

    def reset(self) -> dm_env.TimeStep:
        self._steps = 0
        t = self._types[self._rng.integers(len(self._types))]
        self._state = self.sim.reset_ball(t, self._rng)
        return dm_env.restart(self._observation())

    def step(self, action) -> dm_env.TimeStep:
        if self._state is None:
            return self.reset()
        a = int(action)
        if not 0 <= a < N_ACTIONS:
            raise ValueError(f"action must be in 0..{N_ACTIONS - 1}, got {action!r}")
        prev = self._state
        if a in applicable_actions(prev.ball_position, prev.holding_ball):
            self._state = self.sim.execute(a).state
        self._steps += 1
        reward = 0.0 if self._reward_fn is None else float(
            self._reward_fn(prev, a, self._state, self.sim))
        if self._state.ball_position == BallPosition.DROPPED or self.sim.released:
            obs = self._observation()
            self._state = None  # the episode is over: the next step resets
            return dm_env.termination(reward, obs)
        if self._steps >= self._max_steps:
            return dm_env.truncation(reward, self._observation())
        return dm_env.transition(reward, self._observation())

    def observation_spec(self):
        return {
            "ball_position": specs.BoundedArray((), np.int64, 0, N_POSITIONS - 1, "ball_position"),
            "ball_type": specs.BoundedArray((), np.int64, 1, N_TYPES, "ball_type"),
            "holding_ball": specs.BoundedArray((), np.int64, 0, 1, "holding_ball"),
            "time_bin": specs.BoundedArray((), np.int64, 0, N_TIME_BINS - 1, "time_bin"),
            "ball_pos": specs.Array((3,), np.float64, "ball_pos"),
            "ball_quat": specs.Array((4,), np.float64, "ball_quat"),
            "tool_pos": specs.Array((3,), np.float64, "tool_pos"),
            "gripper_opening": specs.Array((), np.float64, "gripper_opening"),
        }

    def action_spec(self):
        return specs.DiscreteArray(N_ACTIONS, np.int64, "action")
