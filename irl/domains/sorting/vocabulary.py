"""The ball-sorting vocabulary shared by the MDPs and ``sim/`` (paper Sec. 4.1).

Free of numpy-heavy code and of the MDPs, so that the simulator can import it alone.

State factors
-------------
The fields of :class:`SortingState`: ``ball_position`` (:class:`BallPosition`),
``ball_type`` (:class:`BallType`), ``holding_ball`` (bool) and ``time_bin``, the paper's
``time_for_prev_action`` as a :func:`time_bin` index in ``0..N_TIME_BINS-1``.

Time bins
---------
The paper discretises the duration of the previous action into 12 segments,
"< 0.3 s, 0.3 s, 0.4 s, ..., 1.3 s, > 1.3 s". We read them as half-open
intervals: bin 0 is ``t < 0.3``; bin ``k`` for ``k = 1..10`` is
``0.3 + 0.1 (k-1) <= t < 0.3 + 0.1 k``; bin 11 is ``t >= 1.3``.

The correct sort
----------------
Balls of type 1 and 2 belong in bin 1, types 3 and 4 in bin 2 (:data:`CORRECT_BIN`), and a
ball is handled gently exactly when it is soft (:attr:`BallType.soft`).
:func:`correct_action` is that sort as a policy.
"""

from __future__ import annotations

from enum import IntEnum
from typing import NamedTuple

import numpy as np


class BallPosition(IntEnum):
    """Where the ball is. ``DROPPED`` is reachable only in the robot MDP."""

    TABLE = 0
    CENTER = 1
    BIN1 = 2
    BIN2 = 3
    DROPPED = 4


class BallType(IntEnum):
    """The four ball types of the paper (1-based, as in its tables)."""

    HARD_BLACK = 1
    SOFT_RED = 2
    HARD_WHITE = 3
    SOFT_GREEN = 4

    @property
    def soft(self) -> bool:
        """True for the clay balls that must be handled gently."""
        return self in (BallType.SOFT_RED, BallType.SOFT_GREEN)


class Action(IntEnum):
    """The seven actions of the human (and the robot), paper Sec. 4.1."""

    GRAB_DEFAULT = 0
    GRAB_GENTLE = 1
    MOVE_CENTER = 2
    MOVE_BIN1 = 3
    MOVE_BIN2 = 4
    RELEASE_DEFAULT = 5
    RELEASE_GENTLE = 6

    @property
    def gentle(self) -> bool:
        """True for the actions that apply the gentle force (the hidden factor)."""
        return self in (Action.GRAB_GENTLE, Action.RELEASE_GENTLE)


N_POSITIONS = len(BallPosition)
N_TYPES = len(BallType)
N_ACTIONS = len(Action)
N_TIME_BINS = 12
TIME_BIN_LABELS = ("<0.3s",) + tuple(f"{0.3 + 0.1 * k:.1f}s" for k in range(10)) + (">=1.3s",)

#: Actions that differ only in the hidden force component.
GRAB_ACTIONS = frozenset({Action.GRAB_DEFAULT, Action.GRAB_GENTLE})
RELEASE_ACTIONS = frozenset({Action.RELEASE_DEFAULT, Action.RELEASE_GENTLE})

#: The two grasps, as named in drop-rate dicts and calibration files.
GRASPS = ("default", "gentle")

#: The correct bin of each ball type (the sort by colour).
CORRECT_BIN: dict[BallType, BallPosition] = {
    BallType.HARD_BLACK: BallPosition.BIN1,
    BallType.SOFT_RED: BallPosition.BIN1,
    BallType.HARD_WHITE: BallPosition.BIN2,
    BallType.SOFT_GREEN: BallPosition.BIN2,
}


class SortingState(NamedTuple):
    """The four state factors of paper Sec. 4.1 (the simulator reports the same tuple)."""

    ball_position: BallPosition
    ball_type: BallType
    holding_ball: bool
    time_bin: int


def time_bin(seconds: float | np.ndarray) -> int | np.ndarray:
    """Index of the ``time_for_prev_action`` bin that a duration falls in."""
    t = np.asarray(seconds, dtype=float)
    if np.any(~np.isfinite(t)) or np.any(t < 0):
        raise ValueError(f"durations must be finite and non-negative, got {seconds!r}")
    # edges 0.3, 0.4, ..., 1.3 (11 edges -> 12 bins); small epsilon against 0.1*k rounding
    edges = 0.3 + 0.1 * np.arange(11)
    idx = np.searchsorted(edges, t + 1e-12, side="right")
    return int(idx) if idx.ndim == 0 else idx


# =============================================================================
# Applicability (paper Sec. 4.1, with our reading of the release rule)
# =============================================================================
#: The single action applicable in a terminal (absorbing) state; it self-loops with zero
#: features. Releasing when nothing is held is a no-op, so RELEASE_DEFAULT stands for "done".
ABSORBING_ACTION = Action.RELEASE_DEFAULT


def applicable_actions(position, holding: bool) -> tuple[Action, ...]:
    """Actions the paper allows in a (position, holding) situation; ``()`` for terminal ones.

    * ball on the table, not held: grab default, grab gentle;
    * ball on the table, held: move to center;
    * ball in the center, held: move to bin 1, move to bin 2;
    * ball in a bin, held: release default, release gentle.

    The paper says the release actions apply "in the center position"; read literally, no
    episode could put a ball in a bin and release it there, so we read "center" as "after the
    move from the center", i.e. the ball is held over a bin. Everything else (a released ball
    in a bin, a dropped ball, an unheld ball in the center) is terminal.
    """
    position = BallPosition(position)
    if position == BallPosition.TABLE:
        return (Action.MOVE_CENTER,) if holding else (Action.GRAB_DEFAULT, Action.GRAB_GENTLE)
    if holding and position == BallPosition.CENTER:
        return (Action.MOVE_BIN1, Action.MOVE_BIN2)
    if holding and position in (BallPosition.BIN1, BallPosition.BIN2):
        return (Action.RELEASE_DEFAULT, Action.RELEASE_GENTLE)
    return ()


def is_terminal(position, holding: bool) -> bool:
    """True where the episode is over (released in a bin, dropped, or stranded)."""
    return not applicable_actions(position, holding)


def intended_outcome(position, action) -> tuple[BallPosition, bool]:
    """(position, holding) that ``action`` is meant to produce from ``position``."""
    action = Action(action)
    if action in GRAB_ACTIONS:
        return BallPosition.TABLE, True
    if action == Action.MOVE_CENTER:
        return BallPosition.CENTER, True
    if action == Action.MOVE_BIN1:
        return BallPosition.BIN1, True
    if action == Action.MOVE_BIN2:
        return BallPosition.BIN2, True
    return BallPosition(position), False  # releases


def correct_action(state, gentle: bool | None = None) -> Action:
    """The correct sort as a policy: grab, move to the centre, move to the correct bin, release.

    ``state`` is any 4-tuple (position, type, holding, time bin), e.g. a :class:`SortingState`.
    Grab and release are gentle for soft balls (``gentle=None``) or, with ``gentle`` True or
    False, with that grasp for every ball. A ball held over the wrong bin is released there.
    ValueError for a terminal state (nothing left to do).
    """
    position, ball_type, holding, _ = state
    position, ball_type, holding = BallPosition(position), BallType(ball_type), bool(holding)
    soft = ball_type.soft if gentle is None else bool(gentle)
    if is_terminal(position, holding):
        raise ValueError(f"no action for the terminal state {tuple(state)}")
    if position == BallPosition.TABLE:
        if holding:
            return Action.MOVE_CENTER
        return Action.GRAB_GENTLE if soft else Action.GRAB_DEFAULT
    if position == BallPosition.CENTER:
        return Action.MOVE_BIN1 if CORRECT_BIN[ball_type] == BallPosition.BIN1 else Action.MOVE_BIN2
    return Action.RELEASE_GENTLE if soft else Action.RELEASE_DEFAULT
