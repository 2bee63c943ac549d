"""Ball-sorting domain (paper Sec. 4.1): vocabulary shared with ``sim/``.

This module must stay free of MuJoCo: ``sim/`` imports the state factors and
the seven actions from here, so that the simulator and the MDPs speak the same
language.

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

The MDPs (paper Sec. 4.1)
-------------------------
:func:`human_mdp` and :func:`robot_mdp` come from one builder, :func:`sorting_mdp`:
480 states (:func:`encode` / :func:`decode`), the 7 actions with the applicability rules of
:func:`applicable_actions` (release applies to a ball held over a bin, our reading of the
paper), horizon 4 (one ball: grab, move to center, move to a bin, release), terminal states
absorbing through :data:`ABSORBING_ACTION` with zero features, and the 12 features of
:func:`sorting_features` (phi_9..12 fire on the gentle grab and the gentle release).
The force of a grab or release is hidden from the learner (:func:`hide_grasp`); the time
bin of the *next* state shows it, because the human's gentle actions are slower
(:data:`HUMAN_DURATIONS`). The robot's durations do not depend on the grasp; its gentle grab
drops the ball more often (``drop_soft`` vs ``drop_hard``, charged at the grab).

The synthetic human (:func:`human_demonstrations`) is optimal for :data:`TRUE_WEIGHTS`.
:func:`policy_table` and :func:`policy_callback` read a learned reward's robot policy.
"""

from __future__ import annotations

import json
from enum import IntEnum
from pathlib import Path
from typing import NamedTuple

import numpy as np
import scipy.sparse

from irl import MDP, Trajectory, optimal_policy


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


# =============================================================================
# State encoding
# =============================================================================
#: Number of states: positions x types x holding x time bins (DROPPED included in both MDPs).
N_STATES = N_POSITIONS * N_TYPES * 2 * N_TIME_BINS
N_FEATURES = 12

#: Names of the 12 features phi_1..phi_12 (paper Sec. 4.1 and Table 2).
FEATURE_NAMES = (
    tuple(f"bin1_type{x}" for x in range(1, 5))
    + tuple(f"bin2_type{x}" for x in range(1, 5))
    + tuple(f"gentle_type{x}" for x in range(1, 5))
)

#: The human's true reward (our synthetic stand-in for the paper's subject): +1 for a ball of
#: type 1 or 2 released in bin 1 and of type 3 or 4 in bin 2 (sort by colour), +0.5 for each
#: gentle grab/release of a soft ball, -0.5 for each gentle grab/release of a hard ball (the
#: gentle grasp is slower, so it is a cost where it is not needed). Wrong bins earn 0.
TRUE_WEIGHTS = np.array([1.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 1.0, -0.5, 0.5, -0.5, 0.5])


class SortingState(NamedTuple):
    """The four state factors of paper Sec. 4.1 (the simulator reports the same tuple)."""

    ball_position: BallPosition
    ball_type: BallType
    holding_ball: bool
    time_bin: int


def _check_range(name: str, value, low: int, high: int, allow_bool: bool = False) -> np.ndarray:
    """``value`` as an int array in ``[low, high]``; integral floats pass, bools only if allowed."""
    arr = np.asarray(value)
    if arr.dtype == bool:
        integral = allow_bool
    else:
        integral = np.issubdtype(arr.dtype, np.integer) or (
            np.issubdtype(arr.dtype, np.floating)
            and np.all(np.isfinite(arr))
            and np.all(np.mod(arr, 1) == 0)
        )
    if not integral:
        raise ValueError(f"{name} must be an integer, got {value!r}")
    arr = arr.astype(int)
    if np.any(arr < low) or np.any(arr > high):
        raise ValueError(f"{name} must lie in [{low}, {high}], got {value!r}")
    return arr


def encode(position, ball_type, holding, time_bin) -> int | np.ndarray:
    """State index of the factors (scalars or broadcastable arrays).

    ``index = ((position * 4 + (ball_type - 1)) * 2 + holding) * 12 + time_bin``.
    """
    pos = _check_range("position", position, 0, N_POSITIONS - 1)
    typ = _check_range("ball_type", ball_type, 1, N_TYPES)
    hold = _check_range("holding", holding, 0, 1, allow_bool=True)
    tb = _check_range("time_bin", time_bin, 0, N_TIME_BINS - 1)
    idx = ((pos * N_TYPES + (typ - 1)) * 2 + hold) * N_TIME_BINS + tb
    return int(idx) if idx.ndim == 0 else idx


def decode(state: int) -> SortingState:
    """Factors of a state index (inverse of :func:`encode`)."""
    if isinstance(state, bool) or not isinstance(state, (int, np.integer)):
        raise ValueError(f"state must be an int, got {state!r}")
    if not 0 <= state < N_STATES:
        raise ValueError(f"state {state} is out of range [0, {N_STATES})")
    rest, tb = divmod(int(state), N_TIME_BINS)
    rest, hold = divmod(rest, 2)
    pos, typ = divmod(rest, N_TYPES)
    return SortingState(BallPosition(pos), BallType(typ + 1), bool(hold), tb)


def state_factors() -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Factor arrays ``(position, ball_type, holding, time_bin)``, each ``[S]``, by index."""
    s = np.arange(N_STATES)
    tb = s % N_TIME_BINS
    hold = (s // N_TIME_BINS) % 2
    typ = (s // (2 * N_TIME_BINS)) % N_TYPES + 1
    pos = s // (2 * N_TIME_BINS * N_TYPES)
    return pos, typ, hold.astype(bool), tb


# =============================================================================
# Applicability (paper Sec. 4.1, with our reading of the release rule)
# =============================================================================
#: The single action applicable in a terminal (absorbing) state; it self-loops with zero
#: features. Releasing when nothing is held is a no-op, so RELEASE_HARD stands for "done".
ABSORBING_ACTION = Action.RELEASE_HARD


def applicable_actions(position, holding: bool) -> tuple[Action, ...]:
    """Actions the paper allows in a (position, holding) situation; ``()`` for terminal ones.

    * ball on the table, not held: grab hard, grab soft;
    * ball on the table, held: move to center;
    * ball in the center, held: move to bin 1, move to bin 2;
    * ball in a bin, held: release hard, release soft.

    The paper says the release actions apply "in the center position"; read literally, no
    episode could put a ball in a bin and release it there, so we read "center" as "after the
    move from the center", i.e. the ball is held over a bin. Everything else (a released ball
    in a bin, a dropped ball, an unheld ball in the center) is terminal.
    """
    position = BallPosition(position)
    if position == BallPosition.TABLE:
        return (Action.MOVE_CENTER,) if holding else (Action.GRAB_HARD, Action.GRAB_SOFT)
    if holding and position == BallPosition.CENTER:
        return (Action.MOVE_BIN1, Action.MOVE_BIN2)
    if holding and position in (BallPosition.BIN1, BallPosition.BIN2):
        return (Action.RELEASE_HARD, Action.RELEASE_SOFT)
    return ()


def is_terminal(position, holding: bool) -> bool:
    """True where the episode is over (released in a bin, dropped, or stranded)."""
    return not applicable_actions(position, holding)


def stage(position, holding: bool) -> int:
    """The step (0..3) at which a normal episode reaches this situation; 4 when terminal."""
    position = BallPosition(position)
    if is_terminal(position, holding):
        return 4
    if position == BallPosition.TABLE:
        return 1 if holding else 0
    return 2 if position == BallPosition.CENTER else 3


def _intended(position: BallPosition, action: Action) -> tuple[BallPosition, bool]:
    """(position, holding) that an action is meant to produce."""
    if action in GRAB_ACTIONS:
        return BallPosition.TABLE, True
    if action == Action.MOVE_CENTER:
        return BallPosition.CENTER, True
    if action == Action.MOVE_BIN1:
        return BallPosition.BIN1, True
    if action == Action.MOVE_BIN2:
        return BallPosition.BIN2, True
    return position, False  # releases


def applicable_mask() -> np.ndarray:
    """``[S, A]`` bool: the applicability rules, ``ABSORBING_ACTION`` in terminal states."""
    mask = np.zeros((N_STATES, N_ACTIONS), dtype=bool)
    pos, _, hold, _ = state_factors()
    for p in BallPosition:
        for h in (False, True):
            rows = (pos == p) & (hold == h)
            acts = applicable_actions(p, h) or (ABSORBING_ACTION,)
            mask[np.ix_(rows, [int(a) for a in acts])] = True
    return mask


# =============================================================================
# Durations (time_for_prev_action)
# =============================================================================
#: Typical human durations in seconds (our assumption; the paper gives none). Gentle actions
#: are slower: grab soft 0.95 s vs grab hard 0.55 s, release soft 1.05 s vs release hard 0.45 s.
HUMAN_DURATIONS: dict[Action, float] = {
    Action.GRAB_HARD: 0.55,
    Action.GRAB_SOFT: 0.95,
    Action.MOVE_CENTER: 0.75,
    Action.MOVE_BIN1: 0.85,
    Action.MOVE_BIN2: 0.85,
    Action.RELEASE_HARD: 0.45,
    Action.RELEASE_SOFT: 1.05,
}
#: Robot durations: "the arm took the same time ... whether it is grasping the ball gently or
#: not", so both grabs share one duration and both releases another.
ROBOT_DURATIONS: dict[Action, float] = {
    Action.GRAB_HARD: 0.75,
    Action.GRAB_SOFT: 0.75,
    Action.MOVE_CENTER: 0.95,
    Action.MOVE_BIN1: 1.15,
    Action.MOVE_BIN2: 1.15,
    Action.RELEASE_HARD: 0.55,
    Action.RELEASE_SOFT: 0.55,
}
#: time bin of the first state (nothing has been done yet).
INITIAL_TIME_BIN = 0


def time_distribution(durations: dict, p_time: float = 0.9) -> np.ndarray:
    """``[A, N_TIME_BINS]``: ``P(time bin of the next state | action)``.

    Each action lands in the bin of its typical duration with ``p_time``; the remaining mass
    is spread evenly over the other 11 bins (paper Sec. 4.1).
    """
    if not 0.0 < p_time <= 1.0:
        raise ValueError(f"p_time must lie in (0, 1], got {p_time}")
    missing = [a.name for a in Action if a not in durations]
    if missing:
        raise ValueError(f"durations lack actions {missing}")
    out = np.full((N_ACTIONS, N_TIME_BINS), (1.0 - p_time) / (N_TIME_BINS - 1))
    for a in Action:
        out[a, time_bin(float(durations[a]))] = p_time
    return out


# =============================================================================
# The MDP builder (human and robot)
# =============================================================================
def sorting_features() -> np.ndarray:
    """``[S, A, 12]`` binary features of paper Sec. 4.1.

    * phi_1..4: release (hard or soft) of a ball of type 1..4 held over bin 1;
    * phi_5..8: the same over bin 2;
    * phi_9..12: gentle handling of type 1..4, firing on the gentle grab (grab soft on the
      table) and on the gentle release (release soft over a bin): up to 2 per ball.

    Terminal states have all-zero features.
    """
    phi = np.zeros((N_STATES, N_ACTIONS, N_FEATURES))
    pos, typ, hold, _ = state_factors()
    s = np.arange(N_STATES)
    for k, binpos in enumerate((BallPosition.BIN1, BallPosition.BIN2)):
        rows = s[(pos == binpos) & hold]
        for a in RELEASE_ACTIONS:
            phi[rows, int(a), 4 * k + typ[rows] - 1] = 1.0
    grab = s[(pos == BallPosition.TABLE) & ~hold]
    phi[grab, int(Action.GRAB_SOFT), 8 + typ[grab] - 1] = 1.0
    rel = s[np.isin(pos, (BallPosition.BIN1, BallPosition.BIN2)) & hold]
    phi[rel, int(Action.RELEASE_SOFT), 8 + typ[rel] - 1] = 1.0
    return phi


def initial_distribution(types=None, time_bin: int = INITIAL_TIME_BIN) -> np.ndarray:
    """``[S]``: ball on the table, not held, the given time bin, uniform over ``types``."""
    types = tuple(BallType) if types is None else tuple(BallType(t) for t in types)
    if not types:
        raise ValueError("types must not be empty")
    p0 = np.zeros(N_STATES)
    for t in types:
        p0[encode(BallPosition.TABLE, t, False, time_bin)] += 1.0 / len(types)
    return p0


def sorting_mdp(
    durations: dict | None = None,
    *,
    drop: dict | None = None,
    p_intended: float = 0.9,
    p_time: float = 0.9,
    horizon: int = 4,
    initial: np.ndarray | None = None,
    sparse: bool = True,
) -> MDP:
    """The ball-sorting MDP (paper Sec. 4.1); :func:`human_mdp` and :func:`robot_mdp` wrap it.

    ``T(s'|s,a) = P(position', holding' | position, holding, a) * P(time bin' | a)``, the ball
    type never changes:

    * position/holding: the intended effect of ``a`` with ``p_intended``; the rest spread evenly
      over the intended effects of the *other* applicable actions (all of it on the intended
      effect when ``a`` is the only one applicable);
    * time bin: :func:`time_distribution` of ``durations``;
    * ``drop`` (robot only), ``{"hard": p, "soft": p}``: a ball grabbed with that grasp is lost
      before it is released with probability ``p``. The state has no grasp factor, so the
      risk of the whole carry is charged at the grab that chooses the grasp: the grab leads to
      ``DROPPED`` (not held) with ``p``. No reward is earned between grab and release, so a
      policy's value is the same as with the risk spread over the moves.

    Terminal states are absorbing: only :data:`ABSORBING_ACTION` applies, it self-loops and
    has zero features. ``horizon`` 4 fits table -> grab -> center -> bin -> release exactly.
    Inapplicable (state, action) rows self-loop (never used).
    """
    durations = HUMAN_DURATIONS if durations is None else durations
    if not 0.0 < p_intended <= 1.0:
        raise ValueError(f"p_intended must lie in (0, 1], got {p_intended}")
    if drop is not None:
        drop = _check_drop(drop)
    tdist = time_distribution(durations, p_time)
    mask = applicable_mask()
    rows, cols, vals = [], [], []

    def put(s: int, a: int, dest: np.ndarray, prob: np.ndarray) -> None:
        rows.append(np.full(dest.shape, s * N_ACTIONS + a))
        cols.append(dest)
        vals.append(prob)

    bins = np.arange(N_TIME_BINS)
    for s in range(N_STATES):
        st = decode(s)
        acts = applicable_actions(st.ball_position, st.holding_ball)
        for a in Action:
            if a not in acts:  # inapplicable or terminal: self-loop
                put(s, int(a), np.array([s]), np.array([1.0]))
                continue
            outcome: dict[tuple[BallPosition, bool], float] = {}
            others = [b for b in acts if b != a]
            share = [(a, p_intended if others else 1.0)]
            share += [(b, (1.0 - p_intended) / len(others)) for b in others]
            for b, q in share:
                key = _intended(st.ball_position, b)
                outcome[key] = outcome.get(key, 0.0) + q
            if drop is not None and a in GRAB_ACTIONS:
                p = drop["soft" if a.gentle else "hard"]
                outcome = {k: q * (1.0 - p) for k, q in outcome.items()}
                key = (BallPosition.DROPPED, False)
                outcome[key] = outcome.get(key, 0.0) + p
            for (pos, hold), q in outcome.items():
                if q == 0.0:
                    continue
                put(s, int(a), encode(pos, st.ball_type, hold, bins), q * tdist[a])
    T = scipy.sparse.csr_matrix(
        (np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
        shape=(N_STATES * N_ACTIONS, N_STATES),
    )
    if not sparse:
        T = T.toarray().reshape(N_STATES, N_ACTIONS, N_STATES)
    p0 = initial_distribution() if initial is None else initial
    return MDP(T, sorting_features(), p0, horizon, applicable=mask)


def _check_drop(drop) -> dict[str, float]:
    if not isinstance(drop, dict) or set(drop) != {"hard", "soft"}:
        raise ValueError(f"drop must be a dict with keys 'hard' and 'soft', got {drop!r}")
    out = {}
    for k, v in drop.items():
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not 0.0 <= v < 1.0:
            raise ValueError(f"drop['{k}'] must be a probability in [0, 1), got {v!r}")
        out[k] = float(v)
    return out


def human_mdp(**kwargs) -> MDP:
    """The human's MDP: gentle actions are slower (:data:`HUMAN_DURATIONS`), nothing drops."""
    return sorting_mdp(kwargs.pop("durations", HUMAN_DURATIONS), **kwargs)


def robot_mdp(drop_hard: float = 0.11, drop_soft: float = 0.17, **kwargs) -> MDP:
    """The Pincher's MDP: same states, actions, features; grasp-independent durations
    (:data:`ROBOT_DURATIONS`); a carried ball is dropped with ``drop_hard`` after the default
    grab and ``drop_soft`` after the gentle one (paper Sec. 4.1: 0.11 and 0.17; replace them
    with the simulator's measurements, see :func:`load_calibration`)."""
    drop = {"hard": drop_hard, "soft": drop_soft}
    return sorting_mdp(kwargs.pop("durations", ROBOT_DURATIONS), drop=drop, **kwargs)


def load_calibration(path) -> dict:
    """Read the simulator's calibration JSON ``{"drop": {"hard": p, "soft": p}, ...}``.

    Returns the parsed dict (extra keys kept) with ``drop`` validated; optional
    ``"durations": {ACTION_NAME: seconds}`` (names as in :class:`Action`, case-insensitive)
    is validated and converted to a ``{Action: seconds}`` dict under the same key.
    """
    path = Path(path)
    try:
        data = json.loads(path.read_text())
    except json.JSONDecodeError as exc:
        raise ValueError(f"{path}: not valid JSON ({exc})") from exc
    if not isinstance(data, dict) or "drop" not in data:
        raise ValueError(f"{path}: expected an object with a 'drop' field")
    try:
        data["drop"] = _check_drop(data["drop"])
    except ValueError as exc:
        raise ValueError(f"{path}: field 'drop': {exc}") from exc
    if "durations" in data:
        raw = data["durations"]
        if not isinstance(raw, dict):
            raise ValueError(f"{path}: field 'durations' must be an object")
        durations = dict(ROBOT_DURATIONS)
        for name, sec in raw.items():
            try:
                act = Action[str(name).upper()]
            except KeyError:
                raise ValueError(f"{path}: field 'durations': unknown action {name!r}") from None
            if isinstance(sec, bool) or not isinstance(sec, (int, float)) or sec < 0:
                raise ValueError(f"{path}: field 'durations.{name}': bad duration {sec!r}")
            durations[act] = float(sec)
        data["durations"] = durations
    return data


def robot_mdp_from_calibration(path, **kwargs) -> MDP:
    """:func:`robot_mdp` with the drop rates (and durations, if given) of a calibration file."""
    cal = load_calibration(path)
    if "durations" in cal:
        kwargs.setdefault("durations", cal["durations"])
    return robot_mdp(cal["drop"]["hard"], cal["drop"]["soft"], **kwargs)


# =============================================================================
# Demonstrations: sampling and hiding the grasp
# =============================================================================
def hide_grasp(trajectories) -> list[Trajectory]:
    """The learner's view (paper Sec. 3.2): every grab becomes the set {grab hard, grab soft}
    and every release {release hard, release soft}; states (time bins included) stay."""

    def hide(a):
        members = {a} if isinstance(a, int) else a  # an int, a frozenset or None
        for group in (GRAB_ACTIONS, RELEASE_ACTIONS):
            if members is not None and members <= group:
                return group  # Trajectory stores it as a frozenset of ints
        return a

    out = []
    for i, traj in enumerate(trajectories):
        if not isinstance(traj, Trajectory) or traj.soft:
            raise ValueError(f"trajectory {i} must be a Trajectory of ints/sets")
        out.append(Trajectory(traj.states, [hide(a) for a in traj.actions]))
    return out


def sample_trajectories(mdp: MDP, policy: np.ndarray, starts, rng) -> list[Trajectory]:
    """Roll out ``policy`` (``[H, S]`` ints or ``[H, S, A]`` probabilities) from each start."""
    policy = np.asarray(policy)
    H, S, A = mdp.horizon, mdp.n_states, mdp.n_actions
    if policy.shape not in ((H, S), (H, S, A)):
        raise ValueError(
            f"policy must be [H, S] or [H, S, A] with H={H}, S={S}, A={A}, got {policy.shape}"
        )
    T = mdp.transition
    T = T.tocsr() if scipy.sparse.issparse(T) else T.reshape(S * A, S)
    out = []
    for s0 in starts:
        s = int(s0)
        states, actions = [s], []
        for t in range(H):
            if policy.ndim == 2:
                a = int(policy[t, s])
            else:
                a = int(rng.choice(A, p=policy[t, s] / policy[t, s].sum()))
            if not mdp.applicable[s, a]:
                raise ValueError(f"policy takes inapplicable action {a} in state {s} at t={t}")
            row = T[s * A + a]
            if scipy.sparse.issparse(row):
                nxt, p = row.indices, row.data
            else:
                nxt = np.flatnonzero(row)
                p = row[nxt]
            s = int(rng.choice(nxt, p=p / p.sum()))
            states.append(s)
            actions.append(a)
        out.append(Trajectory(states, actions))
    return out


def ball_types_for(n_balls: int, rng) -> np.ndarray:
    """``n_balls`` types, as balanced as possible (6 of each for 24), in a random order."""
    if isinstance(n_balls, bool) or not isinstance(n_balls, (int, np.integer)) or n_balls < 1:
        raise ValueError(f"n_balls must be a positive integer, got {n_balls!r}")
    types = np.resize(np.arange(1, N_TYPES + 1), n_balls)
    return rng.permutation(types)


def human_demonstrations(
    n_balls: int = 24, seed: int = 0, weights=None, mdp: MDP | None = None
) -> list[Trajectory]:
    """Complete demonstrations of the synthetic human: one episode per ball.

    The human follows the optimal policy of ``weights`` (default :data:`TRUE_WEIGHTS`) in the
    human MDP, so it always sorts by colour and handles exactly the soft types gently;
    outcomes are random (a move to a bin goes to the other bin with 0.1, durations vary).
    """
    mdp = human_mdp() if mdp is None else mdp
    weights = TRUE_WEIGHTS if weights is None else np.asarray(weights, dtype=float)
    rng = np.random.default_rng(seed)
    types = ball_types_for(n_balls, rng)
    starts = [encode(BallPosition.TABLE, int(t), False, INITIAL_TIME_BIN) for t in types]
    return sample_trajectories(mdp, optimal_policy(mdp, weights), starts, rng)


# =============================================================================
# Reading policies: Table 3 and the simulator's callback
# =============================================================================
def policy_table(mdp: MDP, weights) -> dict[BallType, dict]:
    """For each ball type, what the optimal policy of ``weights`` in ``mdp`` does (Table 3).

    Follows the intended outcome of each action from (table, not held, initial time bin):
    ``{"bin": 1|2|None, "gentle": bool (the grasp chosen at the grab), "grab": Action,
    "release": Action|None}``. ``gentle`` is the grasp the ball is carried with, which is what
    decides damage and drop risk; the release force is reported separately.
    """
    policy = optimal_policy(mdp, weights)
    out = {}
    for bt in BallType:
        pos, hold, tb = BallPosition.TABLE, False, INITIAL_TIME_BIN
        grab = release = None
        chosen_bin = None
        for t in range(mdp.horizon):
            if is_terminal(pos, hold):
                break
            a = Action(int(policy[t, encode(pos, bt, hold, tb)]))
            if a in GRAB_ACTIONS:
                grab = a
            elif a in RELEASE_ACTIONS:
                release = a
            elif a in (Action.MOVE_BIN1, Action.MOVE_BIN2):
                chosen_bin = 1 if a == Action.MOVE_BIN1 else 2
            pos, hold = _intended(pos, a)
        out[bt] = {
            "bin": chosen_bin,
            "gentle": bool(grab is not None and grab.gentle),
            "grab": grab,
            "release": release,
        }
    return out


def policy_callback(mdp: MDP, weights=None, policy: np.ndarray | None = None):
    """A simulator callback ``(ball_position, ball_type, holding, time_bin, t) -> Action``.

    It also accepts a single state argument, a 4-tuple such as the simulator's
    ``SortingState``, so it can be passed to ``sim.runner.run_ball`` as ``policy`` directly.

    Built from ``policy`` (``[H, S]``) or the optimal policy of ``weights`` in ``mdp`` (use
    :func:`robot_mdp`). The action is read at the state's :func:`stage`, which equals ``t`` in
    every episode of the MDP; this keeps the robot sensible if the simulator repeats a step.
    ``t`` is checked (non-negative int) but otherwise unused. Terminal states return
    :data:`ABSORBING_ACTION` (nothing left to do).
    """
    if policy is None:
        if weights is None:
            raise ValueError("give weights or a policy")
        policy = optimal_policy(mdp, weights)
    policy = np.asarray(policy)
    if policy.shape != (mdp.horizon, N_STATES):
        raise ValueError(f"policy must have shape ({mdp.horizon}, {N_STATES}), got {policy.shape}")

    def act(ball_position, ball_type=None, holding=None, time_bin=None, t: int = 0) -> Action:
        if ball_type is None and holding is None and time_bin is None:
            # one state argument: any 4-tuple (position, type, holding, time bin), e.g. a
            # SortingState, as the simulator reports it
            ball_position, ball_type, holding, time_bin = ball_position
        if isinstance(t, bool) or not isinstance(t, (int, np.integer)) or t < 0:
            raise ValueError(f"t must be a non-negative int, got {t!r}")
        if is_terminal(ball_position, bool(holding)):
            return ABSORBING_ACTION
        s = encode(int(ball_position), int(ball_type), bool(holding), int(time_bin))
        k = min(stage(ball_position, bool(holding)), mdp.horizon - 1)
        return Action(int(policy[k, s]))

    return act


def grasp_visibility(mdp: MDP) -> np.ndarray:
    """``[S, A, K]`` bool: what an observer who cannot see the force sees of each feature.

    ``False`` exactly where a feature's value differs between the members of the hidden
    action set ({grab hard, grab soft} or {release hard, release soft}) in that state, i.e.
    the gentle-handling features phi_9..12 at grabs and releases; ``True`` elsewhere. Pass it
    as ``visible`` to :func:`irl.maxent_irl` for the paper's "MaxEnt IRL" baseline (hidden
    parts ignored in the model's expectation as well as in the empirical counts).
    """
    vis = np.ones(mdp.features.shape, dtype=bool)
    for group in (GRAB_ACTIONS, RELEASE_ACTIONS):
        idx = sorted(int(a) for a in group)
        differs = mdp.features[:, idx].max(axis=1) != mdp.features[:, idx].min(axis=1)  # [S, K]
        for a in idx:
            vis[:, a][differs] = False
    return vis
