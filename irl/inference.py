"""Exact posterior inference over what was hidden (the E-step, paper Sec. 3.3.1).

The trajectory distribution is ``p0(s_0) prod_t pi_t(a_t|s_t) T(s_{t+1}|s_t,a_t)``
with ``pi`` the soft policy of the current weights. Forward-backward over the
evidence of each step gives the exact posterior marginals ``P(s_t, a_t | Y)``,
hence the posterior feature expectation of Eq. 5, in time linear in ``H`` and in
the number of non-zero transitions, for all trajectories at once.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from .mdp import MDP, check_weights
from .planning import feature_counts, model_expected_features, rewards, soft_backward
from .trajectory import Observations, as_observations

_LOG_FLOOR = np.log(1e-300)


@dataclass(frozen=True)
class Posterior:
    """Result of :func:`posterior`.

    ``features``: mean posterior feature counts ``[K]`` (or ``[B, K]``);
    ``initial``: mean posterior of ``s_0`` ``[S]`` (or ``[S, B]``);
    ``log_likelihood``: per trajectory ``[N]`` (or ``[N, B]``).
    """

    features: np.ndarray
    initial: np.ndarray
    log_likelihood: np.ndarray


def _impossible(scale: np.ndarray, step: int, what: str):
    bad = np.argwhere(~(scale > 0))
    n = int(bad[0][0])
    return ValueError(
        f"trajectory {n}: the observation at step {step} ({what}) has zero probability "
        "under the MDP and the current policy"
    )


def posterior_from_log_policy(mdp: MDP, log_pi: np.ndarray, obs: Observations) -> Posterior:
    """Forward-backward for a log-policy ``[H, A, S, ...]`` (trailing batch optional)."""
    H, A, S = mdp.horizon, mdp.n_actions, mdp.n_states
    extra = log_pi.shape[3:]
    nb = len(extra)
    N = obs.n_trajectories
    # Floor probabilities that underflow (huge weights) so that only the MDP's structure
    # (transitions, initial state, inapplicable actions) can make an observation impossible.
    pi = np.exp(np.maximum(log_pi, _LOG_FLOOR))
    if not mdp.all_applicable:
        pi *= mdp.applicable.T.reshape((1, A, S) + (1,) * len(log_pi.shape[3:]))
    # broadcast shapes: states [S, N, *B], joint [A, S, N, *B]
    Es = obs.state_ev.reshape(obs.state_ev.shape + (1,) * nb)  # [H+1, S, N, 1..]
    Ga = obs.action_ev.reshape((H, A, 1, N) + (1,) * nb)  # [H, A, 1, N, 1..]
    pit = pi.reshape((H, A, S, 1) + extra)  # [H, A, S, 1, *B]

    alpha = np.empty((H + 1, S, N) + extra)
    log_c = np.zeros((N,) + extra)
    a0 = mdp.initial.reshape((S, 1) + (1,) * nb) * Es[0]
    a0 = np.broadcast_to(a0, (S, N) + extra)
    c = a0.sum(axis=0)
    if not np.all(c > 0):
        raise _impossible(c, 0, "state")
    alpha[0] = a0 / c
    log_c += np.log(c)
    for t in range(H):
        joint = pit[t] * Ga[t]
        joint *= alpha[t][None]  # P(s_t, a_t, evidence so far), [A, S, N, *B]
        nxt = mdp.push_forward(joint)
        nxt *= Es[t + 1]
        c = nxt.sum(axis=0)
        if not np.all(c > 0):
            c_action = joint.sum(axis=(0, 1))
            if not np.all(c_action > 0):
                raise _impossible(c_action, t, "action")
            raise _impossible(c, t + 1, "state")
        alpha[t + 1] = nxt / c
        log_c += np.log(c)

    # backward: X = pi * evidence(a) * E_T[evidence(s') beta'] ; beta = sum_a X ;
    # posterior P(s_t, a_t | Y) = alpha_t(s) X(a, s) / sum_s alpha_t(s) beta_t(s)
    occupancy = np.zeros((A, S) + extra)
    beta = np.ones((S, N) + extra)
    for t in range(H - 1, -1, -1):
        X = mdp.expect_next(Es[t + 1] * beta)  # [A, S, N, *B]
        X *= pit[t]
        X *= Ga[t]
        beta = X.sum(axis=0)
        z = (alpha[t] * beta).sum(axis=0)
        if not np.all(z > 0):
            # the scaled messages underflowed (extreme weights): redo it in log space
            return _log_space_posterior(mdp, log_pi, obs)
        occupancy += np.einsum("asn...,sn...->as...", X, alpha[t] / z)
        beta /= beta.max(axis=0)
    occupancy /= N
    initial = _smoothed_initial(alpha[0], beta)  # beta is now beta_0
    return Posterior(feature_counts(mdp, occupancy), initial, log_c)


def _segment_logsumexp(values: np.ndarray, starts: np.ndarray) -> np.ndarray:
    """``logsumexp`` of consecutive row segments of ``values`` beginning at ``starts``."""
    m = np.maximum.reduceat(values, starts, axis=0)
    seg = np.repeat(np.arange(len(starts)), np.diff(np.append(starts, len(values))))
    shift = np.where(np.isfinite(m), m, 0.0)
    with np.errstate(divide="ignore"):
        return shift + np.log(np.add.reduceat(np.exp(values - shift[seg]), starts, axis=0))


def _log_space_posterior(mdp: MDP, log_pi: np.ndarray, obs: Observations) -> Posterior:
    """Forward-backward entirely in log space, over the non-zero transitions.

    Slower than the scaled recursion (memory ``nnz x N x B``); used only when the
    scaled messages underflow, which happens for weights of extreme magnitude.
    """
    H, A, S = mdp.horizon, mdp.n_actions, mdp.n_states
    extra = log_pi.shape[3:]
    N = obs.n_trajectories
    lp = log_pi.reshape(H, A * S, 1, -1)  # [H, R, 1, B]
    B = lp.shape[-1]
    T = sp.coo_matrix(mdp.transition_flat)
    rows, cols, logv = T.row, T.col, np.log(T.data)[:, None, None]
    by_row = np.lexsort((cols, rows))
    by_col = np.lexsort((rows, cols))
    row_starts = np.flatnonzero(np.diff(np.append(-1, rows[by_row])))
    col_ids, col_starts = np.unique(cols[by_col], return_index=True)
    with np.errstate(divide="ignore"):
        lE = np.log(obs.state_ev)[..., None]  # [H+1, S, N, 1]
        lG = np.log(obs.action_ev)  # [H, A, N]
        lp0 = np.log(mdp.initial)[:, None, None]
    lG = np.repeat(lG, S, axis=1)[..., None]  # [H, R, N, 1]

    la = np.empty((H + 1, S, N, B))
    la[0] = lp0 + lE[0]
    for t in range(H):
        joint = la[t][None] + lp[t].reshape(A, S, 1, B) + lG[t].reshape(A, S, N, 1)
        joint = joint.reshape(A * S, N, B)
        vals = joint[rows[by_col]] + logv[by_col]
        nxt = np.full((S, N, B), -np.inf)
        nxt[col_ids] = _segment_logsumexp(vals, col_starts)
        la[t + 1] = nxt + lE[t + 1]
    log_lik = _logsumexp0(la[H])
    if not np.all(np.isfinite(log_lik)):
        raise ValueError("an observation has zero probability under the MDP and the policy")

    occupancy = np.zeros((A * S, B))
    lb = np.zeros((S, N, B))
    for t in range(H - 1, -1, -1):
        inner = lE[t + 1] + lb  # [S, N, B]
        vals = inner[cols[by_row]] + logv[by_row]
        ahead = _segment_logsumexp(vals, row_starts)  # [R, N, B] (every row has an entry)
        lX = ahead + lp[t] + lG[t]
        gamma = lX.reshape(A, S, N, B) + la[t][None] - log_lik[None, None]
        occupancy += np.exp(gamma).sum(axis=2).reshape(A * S, B)
        lb = _logsumexp0(lX.reshape(A, S, N, B))
    post0 = np.exp(la[0] + lb - log_lik[None])
    occupancy = (occupancy / N).reshape((A, S) + extra)
    initial = post0.mean(axis=1).reshape((S,) + extra)
    return Posterior(feature_counts(mdp, occupancy), initial, log_lik.reshape((N,) + extra))


def _logsumexp0(x: np.ndarray) -> np.ndarray:
    m = x.max(axis=0)
    shift = np.where(np.isfinite(m), m, 0.0)
    with np.errstate(divide="ignore"):
        return shift + np.log(np.exp(x - shift).sum(axis=0))


def _smoothed_initial(alpha0: np.ndarray, beta0: np.ndarray) -> np.ndarray:
    post = alpha0 * beta0
    post /= post.sum(axis=0, keepdims=True)
    return post.mean(axis=1)


def posterior(mdp: MDP, weights, trajectories) -> Posterior:
    """Exact posterior feature expectations, initial-state posterior and log-likelihoods.

    ``weights`` may be ``[K]`` or a batch ``[B, K]`` (e.g. EM restarts).
    """
    w = check_weights(mdp, weights, batch=True)
    obs = as_observations(mdp, trajectories)
    log_pi, _ = soft_backward(mdp, rewards(mdp, w))
    return posterior_from_log_policy(mdp, log_pi, obs)


def expected_features(mdp: MDP, weights, trajectories=None) -> np.ndarray:
    """Expected feature counts ``[K]``.

    Without ``trajectories``: ``sum_t E[phi(s_t, a_t)]`` under ``mdp.initial``, the
    soft policy of ``weights`` and ``T``. With ``trajectories``: the E-step of
    Sec. 3.3.1 (Eq. 5) — the mean over trajectories of the exact posterior
    expectation of the feature counts given what was observed.
    """
    if trajectories is None:
        return model_expected_features(mdp, weights)
    return posterior(mdp, weights, trajectories).features


def observed_log_likelihood(mdp: MDP, weights, trajectories) -> float:
    """``sum_n log P(Y_n; w)``: log-probability of what was observed (forward algorithm)."""
    return float(posterior(mdp, weights, trajectories).log_likelihood.sum(axis=0))


def empirical_initial(mdp: MDP, obs: Observations) -> np.ndarray:
    """Mean over trajectories of ``p0(s) e_0(s)`` normalised: the data's start distribution."""
    prior = mdp.initial[:, None] * obs.state_ev[0]
    z = prior.sum(axis=0)
    if not np.all(z > 0):
        raise _impossible(z, 0, "state")
    return (prior / z).mean(axis=1)


__all__ = [
    "Posterior",
    "empirical_initial",
    "expected_features",
    "observed_log_likelihood",
    "posterior",
]
