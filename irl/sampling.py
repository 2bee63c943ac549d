"""Sampling complete trajectories from an MDP and a policy."""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from .mdp import MDP
from .trajectory import Trajectory
from .validation import check_policy


def sample_trajectories(mdp: MDP, policy, starts, rng: np.random.Generator) -> list[Trajectory]:
    """Roll out ``policy`` from each state of ``starts``: one complete :class:`Trajectory` each.

    ``policy`` is deterministic ``[H, S]`` (action indices) or stochastic ``[H, S, A]``
    (rows are normalised). The trajectories advance together, one step at a time; at step
    ``t`` the generator gives, in this order, one uniform per trajectory for its action (only
    for a stochastic policy) and then one per trajectory for its next state. Each draw picks
    from the policy row (all actions) or the transition row's entries (the stored ones of a
    sparse row, the non-zero ones of a dense row), in index order, exactly as
    ``rng.choice(entries, p=p / p.sum())`` would; with a single start per call the draws
    therefore come trajectory by trajectory.
    """
    H, S, A = mdp.horizon, mdp.n_states, mdp.n_actions
    # finite, non-negative, no all-zero row; actions in range (applicability: on the path)
    check_policy(mdp, policy, normalised=False, applicable=False)
    policy = np.asarray(policy)
    T = mdp.transition
    T = T.tocsr() if sp.issparse(T) else T.reshape(S * A, S)
    states = [[int(s)] for s in starts]
    for s in states:
        if not 0 <= s[0] < S:
            raise ValueError(f"start state {s[0]} is out of range [0, {S})")
    actions: list[list[int]] = [[] for _ in states]
    for t in range(H):
        now = [path[-1] for path in states]
        if policy.ndim == 2:
            acts = [int(policy[t, s]) for s in now]
        else:
            u = rng.random(len(now))
            acts = [_pick(np.arange(A), policy[t, s], x) for s, x in zip(now, u, strict=True)]
        for s, a in zip(now, acts, strict=True):
            if not mdp.applicable[s, a]:
                raise ValueError(f"policy takes inapplicable action {a} in state {s} at t={t}")
        u = rng.random(len(now))
        for n, (s, a, x) in enumerate(zip(now, acts, u, strict=True)):
            row = T[s * A + a]
            if sp.issparse(row):
                nxt, p = row.indices, row.data
            else:
                nxt = np.flatnonzero(row)
                p = row[nxt]
            states[n].append(_pick(nxt, p, x))
            actions[n].append(a)
    return [Trajectory(st, ac) for st, ac in zip(states, actions, strict=True)]


def _pick(values: np.ndarray, p: np.ndarray, u: float) -> int:
    """``values[i]`` for the uniform ``u``, as ``Generator.choice(values, p=p / p.sum())``."""
    p = np.asarray(p, dtype=float)
    cdf = (p / p.sum()).cumsum()
    cdf /= cdf[-1]
    return int(values[cdf.searchsorted(u, side="right")])
