"""irl.ile and irl.discounted against exact policy evaluation and brute force over policies."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from irl import MDP, ile
from irl.discounted import (
    discounted_optimal_policy,
    optimal_q,
    policy_evaluation,
    value_iteration,
)
from irl.domains import uav


def random_mdp(seed, S=4, A=2, K=3, horizon=3):
    rng = np.random.default_rng(seed)
    T = rng.random((S, A, S)) ** 3
    T /= T.sum(axis=2, keepdims=True)
    phi = rng.normal(size=(S, A, K))
    return MDP(T, phi, np.full(S, 1.0 / S), horizon), rng


def exact_value(mdp, w, policy, g):
    """Re-derived with explicit loops: solve (I - g P_pi) V = r_pi."""
    S = mdp.n_states
    T, phi = mdp.transition, mdp.features
    P = np.zeros((S, S))
    r = np.zeros(S)
    for s in range(S):
        P[s] = T[s, policy[s]]
        r[s] = phi[s, policy[s]] @ w
    return np.linalg.solve(np.eye(S) - g * P, r)


def all_policies(mdp):
    return [np.array(p) for p in itertools.product(range(mdp.n_actions), repeat=mdp.n_states)]


@pytest.mark.parametrize("seed", range(6))
def test_discounted_ile_matches_brute_force(seed):
    mdp, rng = random_mdp(seed)
    g = 0.9
    w_true, w_learned = rng.normal(size=3), rng.normal(size=3)
    values = {tuple(p): exact_value(mdp, w_true, p, g) for p in all_policies(mdp)}
    v_star = np.max(np.stack(list(values.values())), axis=0)  # optimal in every state at once
    best_learned = max(all_policies(mdp), key=lambda p: exact_value(mdp, w_learned, p, g).sum())
    gap = v_star - values[tuple(best_learned)]
    assert np.all(gap >= -1e-9)
    assert ile(mdp, w_true, w_learned, discount=g) == pytest.approx(np.abs(gap).sum(), abs=1e-8)
    assert ile(mdp, w_true, w_learned, discount=g, start="uniform") == pytest.approx(
        gap.mean(), abs=1e-8
    )
    p0 = rng.dirichlet(np.ones(mdp.n_states))
    assert ile(mdp, w_true, w_learned, discount=g, start=p0) == pytest.approx(p0 @ gap, abs=1e-8)
    assert ile(mdp, w_true, w_true, discount=g) == 0.0


@pytest.mark.parametrize("seed", range(4))
def test_value_iteration_policy_iteration_and_exact_evaluation_agree(seed):
    mdp, rng = random_mdp(seed, S=5, A=3)
    w = rng.normal(size=3)
    g = 0.95
    Q, V = value_iteration(mdp, w, g)
    Q2, V2 = optimal_q(mdp, w, g)
    best = max(exact_value(mdp, w, p, g)[0] for p in all_policies(mdp))
    assert V[0] == pytest.approx(best, abs=1e-9)
    np.testing.assert_allclose(V, V2, atol=1e-9)
    np.testing.assert_allclose(Q, Q2, atol=1e-9)
    pi = discounted_optimal_policy(mdp, w, g)
    np.testing.assert_allclose(policy_evaluation(mdp, w, pi, g), exact_value(mdp, w, pi, g))
    np.testing.assert_allclose(policy_evaluation(mdp, w, pi, g), V, atol=1e-9)
    # a stochastic policy: the mixture's value solves the same linear system
    mix = rng.dirichlet(np.ones(3), size=5)
    T, phi = mdp.transition, mdp.features
    P = np.einsum("sa,san->sn", mix, T)
    r = np.einsum("sa,sak,k->s", mix, phi, w)
    np.testing.assert_allclose(
        policy_evaluation(mdp, w, mix, g), np.linalg.solve(np.eye(5) - g * P, r)
    )


def test_ties_go_to_the_lowest_action():
    mdp, _ = random_mdp(0)
    pi = discounted_optimal_policy(mdp, np.zeros(3), 0.9)  # every action ties
    np.testing.assert_array_equal(pi, 0)


def test_default_is_the_finite_horizon_l1_form():
    mdp, rng = random_mdp(1)
    w_true, w_learned = rng.normal(size=3), rng.normal(size=3)
    from irl import optimal_policy, policy_value, q_values

    _, V = q_values(mdp, w_true)
    gap = V[0] - policy_value(mdp, w_true, optimal_policy(mdp, w_learned))
    assert ile(mdp, w_true, w_learned) == pytest.approx(np.abs(gap).sum(), abs=1e-12)
    assert ile(mdp, w_true, w_learned, start="uniform") == pytest.approx(gap.mean(), abs=1e-12)


def test_authors_uav_numbers():
    """The authors' code prints V* . p0 = 132.52 and 266.53 for the all-penalty policy; ours
    are within 0.03 (their value iteration stops earlier)."""
    mdp = uav.make_mdp(setting="authors")
    st = uav.get_setting("authors")
    _, V = value_iteration(mdp, st.true_weights, uav.DISCOUNT)
    assert V.mean() == pytest.approx(132.52, abs=0.03)
    assert st.ile(mdp, [0.1, -10.0, 10.0]) == pytest.approx(266.53, abs=0.05)
    assert st.ile(mdp, st.true_weights) == 0.0


def test_bad_arguments():
    mdp, _ = random_mdp(0)
    w = np.ones(3)
    with pytest.raises(ValueError, match="discount"):
        ile(mdp, w, w, discount=1.0)
    with pytest.raises(TypeError, match="discount"):
        ile(mdp, w, w, discount="0.9")
    with pytest.raises(ValueError, match="start"):
        ile(mdp, w, w, start="everywhere")
    with pytest.raises(TypeError, match="start"):
        ile(mdp, w, w, start=3)
    with pytest.raises(ValueError, match="initial"):
        ile(mdp, w, w, discount=0.9, start=np.ones(4))
    with pytest.raises(ValueError, match="shape"):
        policy_evaluation(mdp, w, np.zeros(3, dtype=int), 0.9)
