"""Exact finite-horizon planning: soft (maximum causal entropy) and hard-max.

All internal arrays are action-major ``[A, S, ...]``; the trailing ``...`` is an
optional batch of weight vectors, so that several restarts plan in one pass.
Public functions return the conventional ``[H, S, A]`` / ``[H, S]`` layouts.
"""

from __future__ import annotations

import numpy as np

from .mdp import MDP, check_weights


def rewards(mdp: MDP, weights: np.ndarray) -> np.ndarray:
    """Action-major rewards ``r[a, s]`` for weights ``[K]``, ``r[a, s, b]`` for ``[B, K]``.

    Unvalidated (the input of :func:`soft_backward` / :func:`hard_backward`); use
    :meth:`MDP.reward` for a checked ``[S, A]`` reward.
    """
    w = np.asarray(weights, dtype=float)
    r = mdp.features_flat @ w.T  # [A*S] or [A*S, B]
    return r.reshape((mdp.n_actions, mdp.n_states) + w.shape[:-1])


def _mask(mdp: MDP, ndim_extra: int) -> np.ndarray | None:
    if mdp.all_applicable:
        return None
    return mdp.log_mask.reshape(mdp.log_mask.shape + (1,) * ndim_extra)


def soft_backward(mdp: MDP, rewards: np.ndarray):
    """Soft value iteration on rewards ``[A, S, ...]``.

    ``V_H = 0``; ``Q_t = r + T V_{t+1}``; ``V_t = logsumexp_a Q_t``;
    ``log pi_t = Q_t - V_t`` (Ziebart 2010, maximum causal entropy).
    Returns ``log_pi`` ``[H, A, S, ...]`` and ``V`` ``[H+1, S, ...]``.
    """
    H = mdp.horizon
    extra = rewards.shape[2:]
    mask = _mask(mdp, len(extra))
    log_pi = np.empty((H,) + rewards.shape)
    V = np.zeros((H + 1, mdp.n_states) + extra)
    for t in range(H - 1, -1, -1):
        Q = rewards + mdp.expect_next(V[t + 1]) if t < H - 1 else rewards.copy()
        if mask is not None:
            Q += mask
        m = Q.max(axis=0)
        np.subtract(Q, m, out=log_pi[t])
        lse = np.log(np.exp(log_pi[t]).sum(axis=0))
        log_pi[t] -= lse
        V[t] = m + lse
    return log_pi, V


def forward_occupancy(mdp: MDP, policy: np.ndarray, initial: np.ndarray) -> np.ndarray:
    """Expected state-action visitation counts ``sum_t P(s_t=s, a_t=a)`` as ``[A, S, ...]``.

    ``policy`` is ``pi[t, a, s, ...]`` (probabilities), ``initial`` ``[S, ...]``.
    """
    d = np.asarray(initial, dtype=float)
    occupancy = np.zeros(policy.shape[1:])
    for t in range(mdp.horizon):
        x = policy[t] * d[None]
        occupancy += x
        if t < mdp.horizon - 1:
            d = mdp.push_forward(x)
    return occupancy


def feature_counts(mdp: MDP, occupancy: np.ndarray) -> np.ndarray:
    """``sum_{s,a} occupancy[a, s, ...] phi(s, a)`` as ``[K]`` or ``[..., K]``."""
    flat = occupancy.reshape(mdp.n_actions * mdp.n_states, -1)
    out = flat.T @ mdp.features_flat  # [B, K]
    return out.reshape(occupancy.shape[2:] + (mdp.n_features,))


def soft_policy(mdp: MDP, weights) -> np.ndarray:
    """Maximum causal entropy policy ``pi[t, s, a]``, shape ``[H, S, A]``.

    Computed in log space; finite for large weights and long horizons.
    """
    w = check_weights(mdp, weights)
    log_pi, _ = soft_backward(mdp, rewards(mdp, w))
    return np.exp(log_pi).transpose(0, 2, 1)


def soft_values(mdp: MDP, weights) -> np.ndarray:
    """Soft values ``V[t, s]``, shape ``[H+1, S]`` (``V[H] = 0``)."""
    w = check_weights(mdp, weights)
    return soft_backward(mdp, rewards(mdp, w))[1]


def soft_solution(mdp: MDP, weights: np.ndarray, initial: np.ndarray):
    """Soft values ``V [H+1, S, ...]`` and the soft policy's feature counts from ``initial``.

    ``weights`` ``[K]`` (``initial`` ``[S]``) or a batch ``[B, K]`` (``initial`` ``[S, B]``);
    the counts are ``[K]`` or ``[B, K]``. Unvalidated: the public functions check first.
    """
    log_pi, V = soft_backward(mdp, rewards(mdp, weights))
    return V, feature_counts(mdp, forward_occupancy(mdp, np.exp(log_pi), initial))


def model_expected_features(mdp: MDP, weights, initial=None) -> np.ndarray:
    """``sum_t E[phi(s_t, a_t)]`` under the soft policy, from ``initial`` (default the MDP's)."""
    w = check_weights(mdp, weights, batch=True)
    p0 = mdp.initial if initial is None else initial
    if w.ndim == 2 and np.ndim(p0) == 1:
        p0 = np.repeat(np.asarray(p0)[:, None], w.shape[0], axis=1)
    return soft_solution(mdp, w, p0)[1]


def causal_entropy(mdp: MDP, weights) -> float:
    """Causal entropy ``E[-sum_t log pi_t(a_t|s_t)]`` of the soft policy from ``mdp.initial``.

    Closed form ``p0 . V_0 - w . mu(w)`` (telescoping the soft Bellman equation).
    """
    w = check_weights(mdp, weights)
    V, mu = soft_solution(mdp, w, mdp.initial)
    return float(mdp.initial @ V[0] - w @ mu)


def hard_backward(mdp: MDP, rewards: np.ndarray):
    """Finite-horizon value iteration with a hard max. Returns ``Q [H, A, S]``, ``V [H+1, S]``."""
    H = mdp.horizon
    mask = _mask(mdp, 0)
    Q = np.empty((H,) + rewards.shape)
    V = np.zeros((H + 1, mdp.n_states))
    for t in range(H - 1, -1, -1):
        Q[t] = rewards + mdp.expect_next(V[t + 1]) if t < H - 1 else rewards
        if mask is not None:
            Q[t] += mask
        V[t] = Q[t].max(axis=0)
    return Q, V


def q_values(mdp: MDP, weights):
    """Hard-max ``Q[t, s, a]`` ``[H, S, A]`` and ``V[t, s]`` ``[H+1, S]`` (inapplicable: -inf)."""
    w = check_weights(mdp, weights)
    Q, V = hard_backward(mdp, rewards(mdp, w))
    return Q.transpose(0, 2, 1), V


def greedy_actions(Q: np.ndarray, atol: float = 1e-9) -> np.ndarray:
    """Best action ``[H, S]`` of hard-max ``Q [H, A, S]``; ties within ``atol`` to the lowest."""
    V = Q.max(axis=1, keepdims=True)
    return (Q >= V - atol * np.maximum(1.0, np.abs(V))).argmax(axis=1)


def one_hot_policy(actions, n_actions: int, axis: int = -1) -> np.ndarray:
    """Deterministic policy ``actions`` (ints, e.g. ``[H, S]``) as 0/1 probabilities.

    The action axis is appended (``[H, S, A]``) or, with ``axis``, put there (``axis=1``
    gives the action-major ``[H, A, S]`` of the internal passes).
    """
    actions = np.asarray(actions)
    out = np.zeros(actions.shape + (n_actions,))
    np.put_along_axis(out, actions[..., None], 1.0, axis=-1)
    return np.ascontiguousarray(np.moveaxis(out, -1, axis))


def optimal_policy(mdp: MDP, weights, atol: float = 1e-9) -> np.ndarray:
    """Deterministic optimal policy ``[H, S]`` (action indices).

    Ties within ``atol`` go to the lowest action index, so that a reward that does
    not distinguish two actions picks the same one every time.
    """
    w = check_weights(mdp, weights)
    Q, _ = hard_backward(mdp, rewards(mdp, w))
    return greedy_actions(Q, atol)


def policy_value(mdp: MDP, weights, policy) -> np.ndarray:
    """Value ``V_0[s]`` of a policy under reward ``weights``.

    ``policy`` is deterministic ``[H, S]`` (action indices) or stochastic ``[H, S, A]``.
    """
    w = check_weights(mdp, weights)
    H, S, A = mdp.horizon, mdp.n_states, mdp.n_actions
    policy = np.asarray(policy)
    if policy.shape == (H, S):
        if not np.issubdtype(policy.dtype, np.integer):
            raise ValueError("a deterministic policy must hold integer action indices")
        if policy.min() < 0 or policy.max() >= A:
            raise ValueError(f"policy actions must be in [0, {A})")
        probs = one_hot_policy(policy, A, axis=1)
    elif policy.shape == (H, S, A):
        probs = policy.transpose(0, 2, 1).astype(float)
        if np.any(probs < 0) or np.any(np.abs(probs.sum(axis=1) - 1) > 1e-8):
            raise ValueError("stochastic policy rows must be distributions over actions")
    else:
        raise ValueError(
            f"policy must have shape [H, S]=({H}, {S}) or [H, S, A], got {policy.shape}"
        )
    if not mdp.all_applicable:
        used = probs.sum(axis=0) > 0
        bad = np.argwhere(used & ~mdp.applicable.T)
        if bad.size:
            a, s = bad[0]
            raise ValueError(f"policy takes inapplicable action {a} in state {s}")
    r = rewards(mdp, w)
    V = np.zeros(S)
    for t in range(H - 1, -1, -1):
        Q = r + mdp.expect_next(V) if t < H - 1 else r
        V = (probs[t] * Q).sum(axis=0)
    return V
