"""Partially observed trajectories and their evidence arrays.

A step's state (or action) is *observed* (an ``int``), *unknown* (``None``),
*one of a set* (a ``set``/``frozenset`` of ints), or given as soft evidence (a
likelihood vector, via :meth:`Trajectory.from_likelihoods`). Every form becomes
an evidence vector ``e(x) = P(observation | x)`` used by forward-backward.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np


def _normalise_entry(entry, kind: str, step: int):
    if entry is None:
        return None
    if isinstance(entry, (set, frozenset)):
        if not entry:
            raise ValueError(f"{kind} at step {step} is an empty set")
        items = []
        for x in entry:
            if isinstance(x, bool) or not isinstance(x, (int, np.integer)):
                raise ValueError(f"{kind} at step {step}: set member {x!r} is not an int")
            items.append(int(x))
        return frozenset(items)
    if isinstance(entry, bool) or not isinstance(entry, (int, np.integer)):
        raise ValueError(
            f"{kind} at step {step} must be an int, None or a set of ints, got {entry!r}"
        )
    return int(entry)


class Trajectory:
    """What was seen of one trajectory: ``H + 1`` states and ``H`` actions.

    Each entry is an ``int`` (observed), ``None`` (hidden) or a set of ints
    (partially observed: "one of these"). ``Trajectory.from_likelihoods`` builds
    one from soft evidence instead.
    """

    __slots__ = ("states", "actions", "_state_lik", "_action_lik")

    def __init__(self, states: Sequence, actions: Sequence):
        states, actions = list(states), list(actions)
        if len(states) != len(actions) + 1:
            raise ValueError(
                f"a trajectory needs one more state than actions, got {len(states)} states "
                f"and {len(actions)} actions"
            )
        if not actions:
            raise ValueError("a trajectory needs at least one action")
        self.states = tuple(_normalise_entry(s, "state", t) for t, s in enumerate(states))
        self.actions = tuple(_normalise_entry(a, "action", t) for t, a in enumerate(actions))
        self._state_lik = None
        self._action_lik = None

    @classmethod
    def from_likelihoods(cls, state_lik, action_lik) -> Trajectory:
        """Soft evidence: ``state_lik[t, s] = P(obs_t | s_t = s)``, ``action_lik[t, a]`` alike.

        Shapes ``[H+1, S]`` and ``[H, A]``; entries finite, non-negative, and no row all
        zero. Rows need not sum to one (they are likelihoods, not posteriors).
        """
        state_lik = np.array(state_lik, dtype=float)
        action_lik = np.array(action_lik, dtype=float)
        if state_lik.ndim != 2 or action_lik.ndim != 2:
            raise ValueError("state_lik must be [H+1, S] and action_lik [H, A]")
        if state_lik.shape[0] != action_lik.shape[0] + 1 or action_lik.shape[0] < 1:
            raise ValueError(
                f"state_lik needs one more row than action_lik, got {state_lik.shape[0]} "
                f"and {action_lik.shape[0]}"
            )
        for name, lik in (("state_lik", state_lik), ("action_lik", action_lik)):
            if not np.all(np.isfinite(lik)) or np.any(lik < 0):
                raise ValueError(f"{name} must be finite and non-negative")
            dead = np.flatnonzero(lik.sum(axis=1) == 0)
            if dead.size:
                raise ValueError(f"{name} row {int(dead[0])} is all zero (impossible observation)")
        traj = cls([None] * state_lik.shape[0], [None] * action_lik.shape[0])
        traj._state_lik = state_lik
        traj._action_lik = action_lik
        return traj

    @property
    def horizon(self) -> int:
        return len(self.actions)

    @property
    def soft(self) -> bool:
        """True for a trajectory given by likelihoods."""
        return self._state_lik is not None

    @property
    def fully_observed(self) -> bool:
        """True when every state and action is a single known int."""
        return not self.soft and all(isinstance(x, int) for x in self.states + self.actions)

    def evidence(self, n_states: int, n_actions: int, index: int = 0):
        """Evidence arrays ``([H+1, S], [H, A])``; ``index`` names the trajectory in errors."""
        if self.soft:
            if self._state_lik.shape[1] != n_states or self._action_lik.shape[1] != n_actions:
                raise ValueError(
                    f"trajectory {index}: likelihoods have {self._state_lik.shape[1]} states and "
                    f"{self._action_lik.shape[1]} actions, the MDP has {n_states} and {n_actions}"
                )
            return self._state_lik, self._action_lik
        return (
            _evidence(self.states, n_states, "state", index),
            _evidence(self.actions, n_actions, "action", index),
        )

    def __len__(self) -> int:
        return len(self.actions)

    def __repr__(self) -> str:
        if self.soft:
            return f"Trajectory.from_likelihoods(H={self.horizon})"
        return f"Trajectory(states={list(self.states)}, actions={list(self.actions)})"


def _evidence(entries, n: int, kind: str, index: int) -> np.ndarray:
    out = np.zeros((len(entries), n))
    for t, x in enumerate(entries):
        if x is None:
            out[t] = 1.0
            continue
        members = [x] if isinstance(x, int) else sorted(x)
        bad = [m for m in members if not 0 <= m < n]
        if bad:
            raise ValueError(
                f"trajectory {index}, step {t}: {kind} {bad[0]} is out of range [0, {n})"
            )
        out[t, members] = 1.0
    return out


@dataclass(frozen=True)
class Observations:
    """Evidence of ``N`` trajectories stacked for vectorised forward-backward.

    ``state_ev`` is ``[H+1, S, N]``, ``action_ev`` ``[H, A, N]``.
    """

    state_ev: np.ndarray
    action_ev: np.ndarray
    fully_observed: bool

    @property
    def n_trajectories(self) -> int:
        return self.state_ev.shape[2]


def as_observations(mdp, trajectories) -> Observations:
    """Check ``trajectories`` against ``mdp`` and stack their evidence."""
    if isinstance(trajectories, Observations):
        obs = trajectories
        if obs.state_ev.shape[:2] != (mdp.horizon + 1, mdp.n_states):
            raise ValueError("observations were prepared for another MDP")
        return obs
    if isinstance(trajectories, Trajectory):
        trajectories = [trajectories]
    trajectories = list(trajectories) if isinstance(trajectories, Iterable) else None
    if not trajectories:
        raise ValueError("need a non-empty list of Trajectory objects")
    H = mdp.horizon
    state_ev = np.empty((H + 1, mdp.n_states, len(trajectories)))
    action_ev = np.empty((H, mdp.n_actions, len(trajectories)))
    for i, traj in enumerate(trajectories):
        if not isinstance(traj, Trajectory):
            raise ValueError(f"trajectory {i} is a {type(traj).__name__}, not a Trajectory")
        if traj.horizon != H:
            raise ValueError(f"trajectory {i} has {traj.horizon} actions, the MDP's horizon is {H}")
        state_ev[:, :, i], action_ev[:, :, i] = traj.evidence(mdp.n_states, mdp.n_actions, i)
    full = all(t.fully_observed for t in trajectories)
    return Observations(state_ev, action_ev, full)
