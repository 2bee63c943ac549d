"""IRL* baseline (Bogert & Doshi 2014, single-expert form): gradient-free, observed parts only.

Nelder-Mead search over the weights minimising

    regret(w) / |w|_1 + disagree(w) + || mu_pi(w) - mu_E ||_2,

where ``regret`` is the mean of ``V_t(s) - Q_t(s, a)`` (hard-max values) over the
observed state-action pairs (for an action seen only as a set, its best member),
``disagree`` the share of those pairs where the optimal policy (ties to the lowest
action) takes another action -- so that a reward which makes everything tie does not win --
``mu_E`` the feature counts of what was observed and ``mu_pi`` those of the optimal
policy, counted over the observable pairs only and computed exactly from the data's
start states. It needs the same occluded set in every trajectory.

Departure from the authors' code: they minimise
``-sum Q n + || (mu_pi - mu_E)(1 + exp(sum Q n)) ||`` with raw Q-values, which rewards
inflating every weight and overflows; we score the observed actions by their regret, made
scale-free by ``|w|_1`` (the policy depends only on the direction of ``w``), and restart
Nelder-Mead from a few ``uniform(0, 1)`` points. It stays a baseline that ignores what it
cannot see.
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import minimize

from .inference import empirical_initial
from .maxent import IRLResult, masked_mdp, observed_feature_counts
from .mdp import MDP, check_weights
from .planning import (
    feature_counts,
    forward_occupancy,
    greedy_actions,
    hard_backward,
    one_hot_policy,
    rewards,
)
from .trajectory import Trajectory, as_observations


def occluded_states(trajectory: Trajectory, n_states: int) -> frozenset:
    """States that this trajectory's occluded steps could be in (empty if none is occluded)."""
    if trajectory.soft:
        raise ValueError("IRL* needs set-valued observations, not likelihoods")
    out: set[int] = set()
    for s in trajectory.states:
        if s is None:
            out.update(range(n_states))
        elif isinstance(s, frozenset):
            out.update(s)
    return frozenset(out)


def common_occlusion(trajectories, n_states: int) -> frozenset:
    """The occluded state set shared by all trajectories; ValueError if it differs."""
    seen: frozenset | None = None
    for i, traj in enumerate(trajectories):
        hidden = occluded_states(traj, n_states)
        if not hidden:
            continue
        if seen is None:
            seen, first = hidden, i
        elif hidden != seen:
            raise ValueError(
                f"IRL* is not applicable: trajectory {i} is occluded over a different set of "
                f"states than trajectory {first}; it needs the same occlusion in every trajectory"
            )
    return seen or frozenset()


def irl_star(
    mdp: MDP,
    trajectories,
    visible=None,
    *,
    seed: int = 0,
    restarts: int = 3,
    init=None,
    maxiter: int | None = None,
) -> IRLResult:
    """IRL* from partially observed trajectories.

    ``visible`` (bool ``[S, A]`` or ``[S, A, K]``) defaults to "every pair whose state
    is outside the common occluded set". Nelder-Mead starts from ``restarts``
    ``uniform(0, 1)`` points (seeded) -- or from ``init`` -- and the best end point wins.
    """
    trajectories = [trajectories] if isinstance(trajectories, Trajectory) else list(trajectories)
    hidden = common_occlusion(trajectories, mdp.n_states)
    obs = as_observations(mdp, trajectories)
    if visible is None and hidden:
        visible = np.ones((mdp.n_states, mdp.n_actions), dtype=bool)
        visible[sorted(hidden)] = False
    learn = masked_mdp(mdp, visible)
    mu_e = observed_feature_counts(learn, obs)
    q0 = empirical_initial(mdp, obs)

    # observed pairs: (t, state, candidate-action mask) for steps whose state is known
    H = mdp.horizon
    st_known = obs.state_ev[:H].sum(axis=1) == 1  # [H, N] single state
    t_idx, n_idx = np.nonzero(st_known)
    s_idx = obs.state_ev[t_idx, :, n_idx].argmax(axis=1)
    a_mask = obs.action_ev[t_idx, :, n_idx] > 0  # [P, A]

    def objective(w):
        Q, V = hard_backward(mdp, rewards(mdp, w))  # [H, A, S], [H+1, S]
        policy = one_hot_policy(greedy_actions(Q), mdp.n_actions, axis=1)  # [H, A, S]
        regret = 0.0
        if t_idx.size:
            q_obs = np.where(a_mask, Q[t_idx, :, s_idx], -np.inf).max(axis=1)
            regret = float(np.mean(V[t_idx, s_idx] - q_obs)) / max(np.abs(w).sum(), 1e-12)
            # share of observed actions the greedy policy would not take (ties count against)
            regret += float(np.mean(~(a_mask & (policy[t_idx, :, s_idx] > 0)).any(axis=1)))
        mu_pi = feature_counts(learn, forward_occupancy(learn, policy, q0))
        return regret + float(np.linalg.norm(mu_pi - mu_e))

    if restarts < 1:
        raise ValueError(f"restarts must be >= 1, got {restarts}")
    rng = np.random.default_rng(seed)
    starts = (
        [check_weights(mdp, init)]
        if init is not None
        else [rng.uniform(0.0, 1.0, mdp.n_features) for _ in range(restarts)]
    )
    options = {
        "maxiter": maxiter or 400 * mdp.n_features,
        "xatol": 1e-4,
        "fatol": 1e-8,
        "adaptive": True,
    }
    best = None
    for w0 in starts:
        res = minimize(objective, w0, method="Nelder-Mead", options=options)
        if best is None or res.fun < best.fun:
            best = res
    return IRLResult(np.asarray(best.x), bool(best.success), str(best.message), int(best.nit), mu_e)
