"""IRL* (irl/irl_star.py): the authors' advantage objective, re-derived, and our regret variant."""

from __future__ import annotations

import importlib

import numpy as np
import pytest

from irl import irl_star
from irl.discounted import value_iteration
from irl.domains import uav
from irl.irl_star import irl_star_objective
from irl.planning import feature_counts, forward_occupancy, one_hot_policy


def authors_objective_by_hand(mdp, trajs, w, visible, g=0.95):
    """-sum A n + ||(mu_pi - mu_E)(1 + exp(sum A n))||, with loops over the observed steps."""
    Q, V = value_iteration(mdp, w, g)
    score, mu_e = 0.0, np.zeros(mdp.n_features)
    for tr in trajs:
        for s, a in zip(tr.states[:-1], tr.actions, strict=True):
            if isinstance(s, int) and isinstance(a, int):
                score += Q[s, a] - V[s]
            if isinstance(s, int) and isinstance(a, int) and visible[s, a]:
                mu_e += mdp.features[s, a]
    mu_e /= len(trajs)
    pi = np.array([int(np.flatnonzero(Q[s] >= Q[s].max() - 1e-9)[0]) for s in range(11)])
    masked = mdp.with_features(mdp.features * visible[:, :, None])
    q0 = np.zeros(11)
    for tr in trajs:  # starts here are always seen in these tests
        q0[tr.states[0]] += 1.0 / len(trajs)
    policy = np.repeat(one_hot_policy(pi, 4, axis=0)[None], mdp.horizon, axis=0)
    mu_pi = feature_counts(masked, forward_occupancy(masked, policy, q0))
    return -score + np.linalg.norm((mu_pi - mu_e) * (1 + np.exp(score)))


@pytest.fixture(scope="module")
def data():
    mdp = uav.make_mdp(setting="authors")
    trajs, states, *_ = uav.demonstrations(20, "fixed", seed=4, setting="authors")
    keep = [t for t, s in zip(trajs, states, strict=True) if s[0] not in uav.FOREST]
    visible = np.ones((11, 4), dtype=bool)
    visible[list(uav.FOREST)] = False
    return mdp, keep, visible


@pytest.mark.parametrize("w", [[0.1, 10.0, -10.0], [1.0, -2.0, 3.0], [0.3, 0.2, 0.9]])
def test_authors_objective_matches_its_formula(data, w):
    mdp, trajs, visible = data
    got = irl_star_objective(mdp, trajs, w, visible)
    assert got == pytest.approx(authors_objective_by_hand(mdp, trajs, np.array(w), visible))


def test_authors_objective_is_bounded_and_does_not_reward_scale(data):
    mdp, trajs, visible = data
    w = np.array([0.1, 10.0, -10.0])
    values = [irl_star_objective(mdp, trajs, c * w, visible) for c in (1.0, 10.0, 1000.0)]
    assert min(values) >= 0.0  # -sum A n >= 0 and a norm
    # the true reward makes every observed action optimal (A = 0), at any scale: same policy,
    # same value -- inflating the weights gains nothing
    np.testing.assert_allclose(values, values[0], rtol=1e-6)


def test_default_objective_is_the_authors(data):
    mdp, trajs, visible = data
    a = irl_star(mdp, trajs, visible, seed=1, restarts=1)
    b = irl_star(mdp, trajs, visible, seed=1, restarts=1, objective="authors")
    c = irl_star(mdp, trajs, visible, seed=1, restarts=1, objective="regret")
    np.testing.assert_array_equal(a.weights, b.weights)
    assert not np.array_equal(a.weights, c.weights)


def test_learns_the_uav_policy_fully_observed():
    mdp = uav.make_mdp(setting="authors")
    st = uav.get_setting("authors")
    trajs, *_ = uav.demonstrations(50, "none", seed=2, setting="authors")
    w = irl_star(mdp, trajs, seed=0).weights
    assert st.ile(mdp, w) < 0.05 * st.ile(mdp, [0.1, -10.0, 10.0])


def test_bad_objective_and_discount(data):
    mdp, trajs, visible = data
    with pytest.raises(ValueError, match="objective"):
        irl_star(mdp, trajs, objective="regrets")
    with pytest.raises(ValueError, match="discount"):
        irl_star(mdp, trajs, discount=1.5)
    with pytest.raises(ValueError, match="objective"):
        irl_star_objective(mdp, trajs, [1, 1, 1], objective="x")


@pytest.mark.parametrize("objective", ["authors", "regret"])
def test_repeated_trajectories_are_evaluated_once(data, objective, monkeypatch):
    """The evidence holds one weighted row per distinct trajectory (memory follows the
    distinct ones), and the objective is the same as over every copy (by hand above)."""
    module = importlib.import_module("irl.irl_star")  # not the function irl.irl_star
    mdp, trajs, visible = data
    many = trajs * 50
    rows = []
    build = module.check_demonstrations
    monkeypatch.setattr(module, "check_demonstrations",
                        lambda m, t: rows.append(build(m, t).n_rows) or build(m, t))  # fmt: skip
    w = np.array([1.0, -2.0, 3.0])
    got = irl_star_objective(mdp, many, w, visible, objective=objective)
    assert rows == [len({(t.states, t.actions) for t in trajs})]
    if objective == "authors":  # a sum over the observed pairs: every copy counts
        np.testing.assert_allclose(got, authors_objective_by_hand(mdp, many, w, visible),
                                   rtol=1e-9)  # fmt: skip
    else:  # means over the pairs and trajectories: the copies change nothing
        once = irl_star_objective(mdp, trajs, w, visible, objective=objective)
        np.testing.assert_allclose(got, once, rtol=1e-12)
