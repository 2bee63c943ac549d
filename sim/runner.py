"""One ball of the sorting task, run by a policy.

:func:`run_ball` reads the MDP state from the simulator, asks a policy for an action,
executes its primitive, and repeats until the ball is released, dropped, or ``max_steps``
actions have run. Which bin is "right" is the caller's business: the outcome reports the
bin the ball ended in (or None).

Design: one scene, one active ball re-spawned on the pick spot for every ball (the paper
also introduced the balls one at a time). Sorted balls are not kept in the bins. The
correct sort is :func:`irl.domains.sorting.vocabulary.correct_action`; the ball-by-ball loop
over a whole sort lives in :mod:`experiments.pipeline`.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from irl.domains.sorting.vocabulary import Action, BallPosition, BallType, SortingState
from sim.pincher_sim import PincherSim, Trace

Policy = Callable[[SortingState], Action]


@dataclass
class BallOutcome:
    """What happened to one ball."""

    ball_type: BallType
    #: BIN1 / BIN2 where the ball came to rest after its release or drop (a dropped ball that
    #: happens to land in a bin is reported there, with ``dropped`` True), else None
    sorted_bin: BallPosition | None
    dropped: bool
    damaged: bool
    peak_force: float  # N, largest contact normal force on the ball
    actions: list[Action] = field(default_factory=list)
    durations: list[float] = field(default_factory=list)  # s, one per action
    states: list[SortingState] = field(default_factory=list)  # before each action, + last


def run_ball(sim: PincherSim, ball_type: BallType, policy: Policy,
             rng: np.random.Generator, max_steps: int = 12,
             trace: Trace | None = None) -> BallOutcome:
    """Sort one ball of ``ball_type`` with ``policy`` (state -> action).

    The policy sees :class:`SortingState` (ball_position incl. DROPPED, ball_type,
    holding_ball, time bin of the previous primitive). A policy that returns an action
    that is not applicable raises ValueError (see
    :func:`irl.domains.sorting.vocabulary.applicable_actions`).
    """
    ball_type = BallType(ball_type)
    state = sim.reset_ball(ball_type, rng, trace=trace)
    out = BallOutcome(ball_type, None, False, False, 0.0)
    for _ in range(max_steps):
        out.states.append(state)
        if state.ball_position == BallPosition.DROPPED or sim.released:
            break
        action = Action(policy(state))
        result = sim.execute(action)
        out.actions.append(action)
        out.durations.append(result.duration)
        state = result.state
    else:
        out.states.append(state)
    out.dropped = bool(sim.dropped)
    out.damaged = sim.damaged
    out.peak_force = float(sim.peak_force)
    if (sim.released or sim.dropped) and not sim.holding():
        out.sorted_bin = sim.in_bin()
    return out
