"""Inverse learning error (paper Sec. 4.2)."""

from __future__ import annotations

import numpy as np

from .mdp import MDP, check_weights
from .planning import hard_backward, optimal_policy, policy_value, rewards


def ile(mdp: MDP, true_weights, learned_weights) -> float:
    """``ILE = || V^{pi*} - V^{pi_L} ||_1`` over all states, finite-horizon values at t = 0.

    Both values are under the true reward; ``pi*`` is optimal for it and ``pi_L``
    is the optimal (hard-max, ties to the lowest action) policy for the learned
    reward. ``ile(mdp, w, w) == 0``.
    """
    w_true = check_weights(mdp, true_weights)
    _, V = hard_backward(mdp, rewards(mdp, w_true))
    v_learned = policy_value(mdp, w_true, optimal_policy(mdp, learned_weights))
    return float(np.abs(V[0] - v_learned).sum())
