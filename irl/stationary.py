"""The stationary soft policy of the discounted MDP, and the M-step that fits it.

Maximum causal entropy with a discount ``g`` and no horizon (Ziebart 2010, Sec. 6.2) gives
the soft Bellman fixed point

    Q(s, a) = r(s, a) + g sum_s' T(s'|s, a) V(s'),   V(s) = log sum_a exp Q(s, a),

and the stationary policy ``pi(a|s) = exp(Q(s, a) - V(s))``. A demonstrated trajectory of
``H`` steps then has probability ``p0(s_0) prod_t pi(a_t|s_t) T(s_{t+1}|s_t, a_t)``: the same
chain as the finite-horizon model of :mod:`irl.planning`, with one policy for every step.
This is the model of an expert who plans for ever with discount ``g`` and is observed for
``H`` steps (the authors' UAV setting, :mod:`irl.domains.uav`).

EM's M-step (paper Sec. 3.3.2) maximises the expected complete-data log-likelihood. For this
policy family that is, per trajectory,

    L(w) = sum_{s,a} n(s, a) log pi_w(a|s)  (- l2/2 |w|^2),

with ``n`` the E-step's posterior state-action counts (the transitions and ``p0`` do not
depend on ``w``). Its gradient uses the successor features ``Psi = (I - g P_pi)^-1 phi_pi``:
``d Q(s, a) = phi(s, a) + g sum_s' T(s'|s, a) Psi(s')`` and
``d log pi(a|s) = d Q(s, a) - sum_b pi(b|s) d Q(s, b)``.

The fixed point is found by Newton's method on ``V = log sum_a exp(r + g T V)``, which is
soft policy iteration: each step evaluates the current soft policy exactly, so it converges
monotonically from any start and quadratically near the fixed point.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from scipy.optimize import minimize

from .discounted import check_discount, policy_transition
from .inference import logsumexp_axis0, posterior_from_log_policy
from .mdp import MDP
from .planning import rewards

#: Newton stops when no value moves by more than this (relative to ``max(1, |V|)``).
VALUE_TOL = 1e-12
_MAX_NEWTON = 200
#: Dense MDPs up to this many states solve all restarts' linear systems in one batched call.
BATCH_DENSE_STATES = 512


class _Systems:
    """``I - g P_pi`` of every restart (``probs [A, S, B]``), ready for solves ``[S, B, ...]``."""

    def __init__(self, mdp: MDP, probs: np.ndarray, g: float):
        A, S, B = probs.shape
        self._batched = not mdp.sparse and S <= BATCH_DENSE_STATES
        if self._batched:
            T = np.asarray(mdp.transition_flat).reshape(A, S, S)
            P = np.einsum("asb,asn->bsn", probs, T)
            self._M = np.eye(S)[None] - g * P  # [B, S, S]
        else:
            eye = sp.identity(S, format="csc")
            self._lu = []
            for b in range(B):
                P = policy_transition(mdp, probs[..., b])
                if sp.issparse(P):
                    self._lu.append(spla.splu((eye - g * P).tocsc()).solve)
                else:
                    f = sla.lu_factor(np.eye(S) - g * P, check_finite=False)
                    self._lu.append(lambda x, f=f: sla.lu_solve(f, x, check_finite=False))

    def solve(self, rhs: np.ndarray) -> np.ndarray:
        """``x [S, B, ...]`` with ``(I - g P_b) x[:, b] = rhs[:, b]``."""
        S, B = rhs.shape[:2]
        flat = rhs.reshape(S, B, -1)
        if self._batched:
            out = np.linalg.solve(self._M, np.moveaxis(flat, 1, 0))  # [B, S, m]
            return np.moveaxis(out, 0, 1).reshape(rhs.shape)
        return np.stack([self._lu[b](flat[:, b]) for b in range(B)], axis=1).reshape(rhs.shape)


def _q(mdp: MDP, r: np.ndarray, g: float, V: np.ndarray) -> np.ndarray:
    Q = r + g * mdp.expect_next(V)
    if not mdp.all_applicable:
        Q = Q + mdp.log_mask[:, :, None]
    return Q


def soft_fixed_point(mdp: MDP, r: np.ndarray, discount: float, V0: np.ndarray | None = None,
                     systems: bool = True):
    """Soft values ``V [S, B]``, log-policy ``[A, S, B]`` and the systems ``I - g P_pi`` (None
    with ``systems=False``: only the gradient needs them) for action-major rewards
    ``r [A, S, B]`` (Newton, i.e. soft policy iteration, from ``V0``)."""
    g = discount
    V = np.zeros(r.shape[1:]) if V0 is None else np.array(V0, dtype=float)
    for _ in range(_MAX_NEWTON):
        Q = _q(mdp, r, g, V)
        L = logsumexp_axis0(Q)
        step = _Systems(mdp, np.exp(Q - L), g).solve(L - V)
        V = V + step
        if np.max(np.abs(step)) <= VALUE_TOL * max(1.0, float(np.max(np.abs(V)))):
            break
    else:  # pragma: no cover - soft policy iteration converges monotonically
        raise RuntimeError(f"soft policy iteration did not converge in {_MAX_NEWTON} steps")
    Q = _q(mdp, r, g, V)
    L = logsumexp_axis0(Q)
    log_pi = Q - L
    return L, log_pi, _Systems(mdp, np.exp(log_pi), g) if systems else None


def stationary_log_policy(mdp: MDP, weights, discount: float) -> np.ndarray:
    """``log pi [A, S]`` (or ``[A, S, B]`` for weights ``[B, K]``) of the discounted soft
    fixed point (module docstring); ``-inf`` at inapplicable actions."""
    g = check_discount(discount)
    W = np.atleast_2d(np.asarray(weights, dtype=float))
    log_pi = soft_fixed_point(mdp, rewards(mdp, W), g, systems=False)[1]
    return log_pi[..., 0] if np.ndim(weights) == 1 else log_pi


def log_policy_grad(mdp: MDP, log_pi: np.ndarray, systems: _Systems, discount: float):
    """``d log pi(a|s) / dw`` as ``[A, S, B, K]`` (module docstring)."""
    A, S, K = mdp.n_actions, mdp.n_states, mdp.n_features
    F = mdp.features_flat.reshape(A, S, K)
    pi = np.exp(log_pi)  # [A, S, B]
    psi = systems.solve(np.einsum("asb,ask->sbk", pi, F))  # successor features [S, B, K]
    dQ = F[:, :, None, :] + discount * mdp.expect_next(psi)  # [A, S, B, K]
    return dQ - np.einsum("asb,asbk->sbk", pi, dQ)[None]


def counts_log_likelihood(log_pi: np.ndarray, counts: np.ndarray) -> np.ndarray:
    """``sum_{s,a} counts[a, s, b] log pi[a, s, b]`` per restart (0 log 0 = 0)."""
    return np.sum(counts * np.where(counts > 0, log_pi, 0.0), axis=(0, 1))


def _minimize(fun, W0: np.ndarray, tol: float, maxiter: int, max_weight: float):
    B, K = W0.shape
    res = minimize(
        fun,
        np.clip(W0.ravel(), -max_weight, max_weight),
        jac=True,
        method="L-BFGS-B",
        bounds=[(-max_weight, max_weight)] * (B * K),
        options={"gtol": tol, "ftol": 1e-15, "maxiter": maxiter, "maxcor": 20},
    )
    return res.x.reshape(B, K), res


def fit_counts(mdp: MDP, counts: np.ndarray, W0, discount: float, l2: float = 0.0,
               tol: float = 1e-8, maxiter: int = 500, max_weight: float = 100.0):
    """The M-step: maximise ``L(w) - l2/2 |w|^2`` for every restart (L-BFGS-B within
    ``|w| <= max_weight``); ``counts`` ``[A, S, B]`` are per-trajectory posterior counts.
    Returns ``(W [B, K], OptimizeResult)``."""
    g = check_discount(discount)
    W0 = np.atleast_2d(np.asarray(W0, dtype=float))
    B, K = W0.shape
    state = {"V": None}

    def fun(x):
        W = x.reshape(B, K)
        V, log_pi, systems = soft_fixed_point(mdp, rewards(mdp, W), g, state["V"])
        state["V"] = V
        L = counts_log_likelihood(log_pi, counts)
        grad = np.einsum("asb,asbk->bk", counts, log_policy_grad(mdp, log_pi, systems, g))
        return -float(L.sum()) + 0.5 * l2 * float(np.sum(W * W)), (-grad + l2 * W).ravel()

    return _minimize(fun, W0, tol, maxiter, max_weight)


def fit_observed(mdp: MDP, obs, W0, discount: float, l2: float = 0.0, tol: float = 1e-8,
                 maxiter: int = 1000, max_weight: float = 100.0, memory_budget=None):
    """Maximise the observed-data log-likelihood (per trajectory) ``- l2/2 |w|^2`` directly.

    Its gradient is the posterior expectation of the complete-data gradient (Fisher's
    identity): ``sum_{s,a} n(s, a) d log pi(a|s)`` with ``n`` the E-step's counts, so every
    evaluation is one exact E-step; the stationary points are EM's fixed points.
    """
    g = check_discount(discount)
    W0 = np.atleast_2d(np.asarray(W0, dtype=float))
    B, K = W0.shape
    n_traj = obs.n_trajectories
    state = {"V": None}

    def fun(x):
        W = x.reshape(B, K)
        V, log_pi, systems = soft_fixed_point(mdp, rewards(mdp, W), g, state["V"])
        state["V"] = V
        post = posterior_from_log_policy(mdp, _over_horizon(mdp, log_pi), obs, memory_budget)
        L = post.log_likelihood.sum(axis=0) / n_traj
        grad = np.einsum("asb,asbk->bk", post.occupancy, log_policy_grad(mdp, log_pi, systems, g))
        return -float(L.sum()) + 0.5 * l2 * float(np.sum(W * W)), (-grad + l2 * W).ravel()

    return _minimize(fun, W0, tol, maxiter, max_weight)


def _over_horizon(mdp: MDP, log_pi: np.ndarray) -> np.ndarray:
    """The stationary ``log_pi [A, S, B]`` as the ``[H, A, S, B]`` log-policy of the chain."""
    return np.ascontiguousarray(np.broadcast_to(log_pi[None], (mdp.horizon,) + log_pi.shape))


def posterior(mdp: MDP, weights, obs, discount: float, memory_budget=None):
    """The E-step under the stationary policy (:class:`irl.inference.Posterior`), weights
    ``[B, K]``."""
    log_pi = stationary_log_policy(mdp, np.atleast_2d(weights), discount)
    return posterior_from_log_policy(mdp, _over_horizon(mdp, log_pi), obs, memory_budget)


def causal_entropy(mdp: MDP, weights, discount: float) -> float:
    """``E[-sum_{t<H} log pi(a_t|s_t)]`` of the stationary soft policy from ``mdp.initial``."""
    pi = np.exp(stationary_log_policy(mdp, weights, discount))  # [A, S]
    surprise = -(pi * np.where(pi > 0, np.log(np.where(pi > 0, pi, 1.0)), 0.0)).sum(axis=0)
    d, total = mdp.initial.copy(), 0.0
    for _ in range(mdp.horizon):  # over time steps, vectorised over states
        total += float(d @ surprise)
        d = mdp.push_forward(pi * d[None])
    return total
