"""emirl's tabular core: exact planning, maximum causal entropy IRL and Hidden Data EM.

Everything here is numpy/scipy only (no MuJoCo). The main entry points::

    from irl import MDP, Trajectory, maxent_irl, hidden_data_em, irl_star, ile

Paper: Bogert, Lin, Doshi, Kulic, "Expectation-Maximization for Inverse
Reinforcement Learning with Hidden Data", AAMAS 2016.
"""

from .em import EMResult, hidden_data_em
from .inference import Posterior, expected_features, observed_log_likelihood, posterior
from .irl_star import irl_star
from .maxent import IRLResult, maxent_irl
from .mdp import MDP
from .metrics import ile
from .planning import (
    causal_entropy,
    one_hot_policy,
    optimal_policy,
    policy_value,
    q_values,
    soft_policy,
    soft_values,
)
from .sampling import sample_trajectories
from .trajectory import Observations, Trajectory, as_observations

__all__ = [
    "MDP",
    "EMResult",
    "IRLResult",
    "Observations",
    "Posterior",
    "Trajectory",
    "as_observations",
    "causal_entropy",
    "expected_features",
    "hidden_data_em",
    "ile",
    "irl_star",
    "maxent_irl",
    "observed_log_likelihood",
    "one_hot_policy",
    "optimal_policy",
    "policy_value",
    "posterior",
    "q_values",
    "sample_trajectories",
    "soft_policy",
    "soft_values",
]
