"""Ball-sorting domain (paper Sec. 4.1): vocabulary shared with ``sim/``.

This module must stay free of MuJoCo: ``sim/`` imports the state factors and
the seven actions from here, so that the simulator and the MDPs speak the same
language.

State factors
-------------
``ball_position`` (:class:`BallPosition`), ``ball_type`` (:class:`BallType`),
``holding_ball`` (bool) and ``time_for_prev_action`` (a :func:`time_bin`
index in ``0..N_TIME_BINS-1``).

Time bins
---------
The paper discretises the duration of the previous action into 12 segments,
"< 0.3 s, 0.3 s, 0.4 s, ..., 1.3 s, > 1.3 s". We read them as half-open
intervals: bin 0 is ``t < 0.3``; bin ``k`` for ``k = 1..10`` is
``0.3 + 0.1 (k-1) <= t < 0.3 + 0.1 k``; bin 11 is ``t >= 1.3``.
"""

from __future__ import annotations

from enum import IntEnum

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

    @property
    def color(self) -> str:
        return _COLORS[self]


_COLORS = {
    BallType.HARD_BLACK: "black",
    BallType.SOFT_RED: "red",
    BallType.HARD_WHITE: "white",
    BallType.SOFT_GREEN: "green",
}


class Action(IntEnum):
    """The seven actions of the human (and the robot), paper Sec. 4.1."""

    GRAB_HARD = 0
    GRAB_SOFT = 1
    MOVE_CENTER = 2
    MOVE_BIN1 = 3
    MOVE_BIN2 = 4
    RELEASE_HARD = 5
    RELEASE_SOFT = 6

    @property
    def gentle(self) -> bool:
        """True for the actions that apply the gentle force (the hidden factor)."""
        return self in (Action.GRAB_SOFT, Action.RELEASE_SOFT)


N_POSITIONS = len(BallPosition)
N_TYPES = len(BallType)
N_ACTIONS = len(Action)
N_TIME_BINS = 12
TIME_BIN_LABELS = ("<0.3s",) + tuple(f"{0.3 + 0.1 * k:.1f}s" for k in range(10)) + (">=1.3s",)

#: Actions that differ only in the hidden force component.
GRAB_ACTIONS = frozenset({Action.GRAB_HARD, Action.GRAB_SOFT})
RELEASE_ACTIONS = frozenset({Action.RELEASE_HARD, Action.RELEASE_SOFT})


def time_bin(seconds: float | np.ndarray) -> int | np.ndarray:
    """Index of the ``time_for_prev_action`` bin that a duration falls in."""
    t = np.asarray(seconds, dtype=float)
    if np.any(~np.isfinite(t)) or np.any(t < 0):
        raise ValueError(f"durations must be finite and non-negative, got {seconds!r}")
    # edges 0.3, 0.4, ..., 1.3 (11 edges -> 12 bins); small epsilon against 0.1*k rounding
    edges = 0.3 + 0.1 * np.arange(11)
    idx = np.searchsorted(edges, t + 1e-12, side="right")
    return int(idx) if idx.ndim == 0 else idx
