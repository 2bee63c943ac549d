"""Ball-by-ball runs of the sorting task (the API Table 1 calls).

:func:`run_ball` reads the MDP state from the simulator, asks a policy for an action,
executes its primitive, and repeats until the ball is released, dropped, or ``max_steps``
actions have run. Which bin is "right" is the caller's business: the outcome reports the
bin the ball ended in (or None).

Design: one scene, one active ball re-spawned on the pick spot for every ball (the paper
also introduced the balls one at a time). Sorted balls are not kept in the bins; ``emirl
bench sim`` compares this with raw ``mj_step`` on the same scene.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from irl.domains.sorting import Action, BallPosition, BallType, SortingState
from sim.pincher_sim import PincherSim, SimConfig, Trace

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
    that is not applicable raises ValueError (see :func:`irl.domains.sorting.applicable_actions`).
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


def scripted_policy(bins: dict[BallType, BallPosition] | None = None,
                    gentle: dict[BallType, bool] | None = None) -> Policy:
    """A fixed policy: grab, centre, bin, release; ``gentle[type]`` picks the soft actions.

    Defaults follow the paper's correct sort (types 1, 2 -> bin 1; 3, 4 -> bin 2; clay
    gently)."""
    bins = bins or {BallType.HARD_BLACK: BallPosition.BIN1, BallType.SOFT_RED: BallPosition.BIN1,
                    BallType.HARD_WHITE: BallPosition.BIN2, BallType.SOFT_GREEN: BallPosition.BIN2}
    gentle = gentle if gentle is not None else {t: t.soft for t in BallType}

    def policy(s: SortingState) -> Action:
        g = gentle[s.ball_type]
        if s.ball_position == BallPosition.TABLE and not s.holding_ball:
            return Action.GRAB_SOFT if g else Action.GRAB_HARD
        if s.ball_position == BallPosition.TABLE:
            return Action.MOVE_CENTER
        if s.ball_position == BallPosition.CENTER:
            return Action.MOVE_BIN1 if bins[s.ball_type] == BallPosition.BIN1 else Action.MOVE_BIN2
        if s.ball_position in (BallPosition.BIN1, BallPosition.BIN2):
            return Action.RELEASE_SOFT if g else Action.RELEASE_HARD
        raise ValueError(f"no action for state {s}")

    return policy


def ball_sequence(n_per_type: int, rng: np.random.Generator) -> list[BallType]:
    """``n_per_type`` balls of each type in a seeded random order."""
    seq = [t for t in BallType for _ in range(n_per_type)]
    return [seq[i] for i in rng.permutation(len(seq))]


def run_sort(policy: Policy, n_per_type: int = 6, seed: int = 0, sim: PincherSim | None = None,
             config: SimConfig | None = None, trace: Trace | None = None,
             max_steps: int = 12) -> list[BallOutcome]:
    """Sort ``4 * n_per_type`` balls (seeded order, placement and physics) one at a time."""
    if n_per_type < 0:
        raise ValueError(f"n_per_type must be >= 0, got {n_per_type}")
    rng = np.random.default_rng(seed)
    sim = sim or PincherSim(config)
    return [run_ball(sim, t, policy, rng, max_steps=max_steps, trace=trace)
            for t in ball_sequence(n_per_type, rng)]
