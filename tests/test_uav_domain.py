"""The UAV grid (irl/domains/uav.py): transitions, features, occlusion, demonstrations."""

from __future__ import annotations

import numpy as np
import pytest

from irl import irl_star, optimal_policy
from irl.domains import uav


def S(x, y):
    return uav.state_index(x, y)


def test_grid_layout():
    assert uav.N_STATES == 11 and uav.N_ACTIONS == 4
    assert (2, 2) not in uav.SECTORS
    assert set(uav.SECTORS) == {(x, y) for x in range(1, 5) for y in range(1, 4)} - {(2, 2)}
    with pytest.raises(ValueError, match="not a sector"):
        uav.state_index(2, 2)
    with pytest.raises(ValueError, match="not a sector"):
        uav.state_index(5, 1)
    with pytest.raises(ValueError, match="not a sector"):
        uav.state_index(1.5, 1)  # no silent truncation to (1, 1)


def test_transition_rows_are_distributions():
    T = uav.transition_matrix()
    assert T.shape == (11, 4, 11)
    assert np.all(T >= 0)
    np.testing.assert_allclose(T.sum(axis=2), 1.0, atol=1e-12)


def brute_force_next(s, a, p=0.9):
    """Re-derived: each actual direction; stay if it leaves the grid or hits the wall."""
    x, y = uav.SECTORS[s]
    out = np.zeros(uav.N_STATES)
    for d, (dx, dy) in enumerate([(0, 1), (1, 0), (0, -1), (-1, 0)]):
        nx, ny = x + dx, y + dy
        ok = 1 <= nx <= 4 and 1 <= ny <= 3 and (nx, ny) != (2, 2)
        out[S(nx, ny) if ok else s] += p if d == a else (1 - p) / 3
    return out


@pytest.mark.parametrize("s", [s for s in range(11) if s not in uav.ABSORBING])
def test_transitions_match_brute_force(s):
    T = uav.transition_matrix()
    for a in range(4):
        np.testing.assert_allclose(T[s, a], brute_force_next(s, a), atol=1e-12)


def test_wall_edge_and_absorbing():
    T = uav.transition_matrix()
    N, E, Sth, W = range(4)
    # (1,2) moving E hits the wall at (2,2): stays w.p. 0.9, + the W slip off the edge
    assert T[S(1, 2), E, S(1, 2)] == pytest.approx(0.9 + 0.1 / 3)
    assert T[S(1, 2), E, S(1, 3)] == pytest.approx(0.1 / 3)
    # (1,1) moving S hits the edge: stays w.p. 0.9 + the W slip (also an edge) = 0.9333
    assert T[S(1, 1), Sth, S(1, 1)] == pytest.approx(0.9 + 0.1 / 3)
    assert T[S(1, 1), Sth, S(1, 2)] == pytest.approx(0.1 / 3)
    assert T[S(1, 1), Sth, S(2, 1)] == pytest.approx(0.1 / 3)
    # intended move
    assert T[S(3, 3), E, S(4, 3)] == pytest.approx(0.9)
    assert T[S(3, 2), E, S(4, 2)] == pytest.approx(0.9)
    # slips: from (3,2) going N the fugitive slips E into the penalty with 0.1/3
    assert T[S(3, 2), N, S(4, 2)] == pytest.approx(0.1 / 3)
    for s in uav.ABSORBING:
        np.testing.assert_array_equal(T[s, :, s], 1.0)


def test_features():
    phi = uav.feature_matrix()
    assert phi.shape == (11, 4, 3)
    assert set(np.unique(phi)) == {0.0, 1.0}
    np.testing.assert_array_equal(phi[:, :, 0], 1.0)  # movement: every state and action
    assert np.all(phi[uav.GOAL_STATE, :, 1] == 1) and phi[:, :, 1].sum() == 4
    assert np.all(phi[uav.PENALTY_STATE, :, 2] == 1) and phi[:, :, 2].sum() == 4


def test_movement_weight_changes_no_policy():
    mdp = uav.make_mdp()
    pi = optimal_policy(mdp, uav.TRUE_WEIGHTS)
    for w_move in (-50.0, 0.0, 0.1, 50.0):
        w = np.array([w_move, *uav.TRUE_WEIGHTS[1:]])
        np.testing.assert_array_equal(optimal_policy(mdp, w), pi)


def test_true_policy_heads_for_goal_and_avoids_penalty():
    mdp = uav.make_mdp()
    pi = optimal_policy(mdp, uav.TRUE_WEIGHTS)
    N, E = 0, 1
    assert pi[0, S(3, 3)] == E  # one step from the safe sector
    assert pi[0, S(3, 2)] == N  # not E into the penalty
    assert pi[0, S(2, 3)] == E
    T = uav.transition_matrix()
    # no non-absorbing state aims for the penalty sector while it still matters (the last
    # action's outcome s_H earns no reward, so there every action ties and N is chosen)
    for t in range(mdp.horizon - 1):
        for s in uav.NON_ABSORBING:
            assert T[s, pi[t, s], uav.PENALTY_STATE] < 0.5


def test_fixed_forest_is_goal_column():
    assert uav.FOREST == {S(4, 1), S(4, 2), S(4, 3)}
    assert uav.GOAL_STATE in uav.FOREST and uav.PENALTY_STATE in uav.FOREST


@pytest.mark.parametrize("center", range(11))
def test_window_is_3x3_around_observer(center):
    cx, cy = uav.SECTORS[center]
    hidden = uav.window_hidden(center)
    visible = {s for s in range(11) if s not in hidden}
    expect = {s for s, (x, y) in enumerate(uav.SECTORS) if abs(x - cx) <= 1 and abs(y - cy) <= 1}
    assert visible == expect and center in visible
    assert 3 <= len(visible) <= 8


def test_bad_observer_and_policy_are_value_errors():
    with pytest.raises(ValueError, match="observer"):
        uav.window_hidden(1.5)
    mdp = uav.make_mdp()
    with pytest.raises(ValueError, match="policy"):
        uav.sample_paths(mdp, np.zeros((mdp.horizon, 11)), 3, np.random.default_rng(0))


def test_random_occlusion_changes_between_trajectories():
    rng = np.random.default_rng(0)
    sets = uav.hidden_sets("random", 200, rng)
    assert len(set(sets)) > 5
    assert all(s == uav.FOREST for s in uav.hidden_sets("fixed", 3, rng))
    assert all(not s for s in uav.hidden_sets("none", 3, rng))
    with pytest.raises(ValueError, match="occlusion"):
        uav.hidden_sets("fog", 1, rng)


def test_observe_hides_state_as_set_and_action():
    hidden = uav.FOREST
    st = [S(3, 3), S(4, 3), S(4, 3), S(4, 3), S(4, 3), S(4, 3)]
    traj = uav.observe(st, [1, 0, 0, 0, 0], hidden)
    assert traj.states[0] == S(3, 3) and traj.actions[0] == 1  # visible: action seen
    assert all(s == hidden for s in traj.states[1:])
    assert all(a is None for a in traj.actions[1:])


def test_demonstrations_are_feasible_and_reproducible():
    trajs, states, actions, hidden = uav.demonstrations(40, "random", seed=3)
    T = uav.transition_matrix()
    pi = optimal_policy(uav.make_mdp(), uav.TRUE_WEIGHTS)
    assert states.shape == (40, 6) and actions.shape == (40, 5)
    assert not set(states[:, 0]) & uav.ABSORBING
    for s, a in zip(states, actions, strict=True):
        for t in range(5):
            assert a[t] == pi[t, s[t]]  # hard-optimal expert
            assert T[s[t], a[t], s[t + 1]] > 0
    for tr, s, h in zip(trajs, states, hidden, strict=True):
        for t in range(6):
            assert tr.states[t] == (h if s[t] in h else s[t])
    again = uav.demonstrations(40, "random", seed=3)
    np.testing.assert_array_equal(again[1], states)
    assert again[3] == hidden
    soft = uav.demonstrations(5, "none", seed=3, expert="soft")
    assert soft[1].shape == (5, 6)


def test_irl_star_not_applicable_to_random_occlusion():
    trajs, *_ = uav.demonstrations(30, "random", seed=1)
    with pytest.raises(ValueError, match="not applicable"):
        irl_star(uav.make_mdp(), trajs)


# ------------------------------------------------------------------ the authors' setting
def test_authors_features_fire_on_a_legal_intended_move():
    phi = uav.feature_matrix("authors")
    N, E, Sth, W = range(4)
    assert phi[S(1, 1), N, 0] == 1 and phi[S(1, 1), Sth, 0] == 0 and phi[S(1, 1), W, 0] == 0
    assert phi[S(1, 2), E, 0] == 0  # into the wall
    assert phi[uav.GOAL_STATE, W, 0] == 1 and phi[uav.GOAL_STATE, N, 0] == 0
    np.testing.assert_array_equal(phi[:, :, 1:], uav.feature_matrix("ours")[:, :, 1:])
    with pytest.raises(ValueError, match="setting"):
        uav.feature_matrix("paper")


def test_authors_setting():
    st = uav.get_setting("authors")
    np.testing.assert_array_equal(st.true_weights, [0.1, 10.0, -10.0])
    assert st.discount == 0.95 and st.ile_start == "uniform" and st.maxent_init == "simplex"
    mdp = uav.make_mdp(setting="authors")
    np.testing.assert_allclose(mdp.initial, 1.0 / 11)
    pi = uav.expert_policy(mdp, setting="authors")  # stationary: the same at every step
    assert pi.shape == (5, 11, 4)
    np.testing.assert_array_equal(pi, np.broadcast_to(pi[0], pi.shape))
    from irl.discounted import value_iteration

    Q, _ = value_iteration(mdp, st.true_weights, 0.95)
    np.testing.assert_array_equal(pi[0].argmax(axis=1), Q.argmax(axis=1))
    N, E = 0, 1
    assert pi[0, S(3, 3), E] == 1 and pi[0, S(3, 2), N] == 1


def test_authors_demonstrations_start_everywhere():
    _, states, _, _ = uav.demonstrations(400, "none", seed=0, setting="authors")
    assert set(states[:, 0]) == set(range(11))
    for s in uav.ABSORBING:  # a start in an absorbing sector stays there (the padding)
        rows = states[states[:, 0] == s]
        assert np.all(rows == s)
    # our setting starts only in the 9 non-absorbing sectors
    ours = uav.demonstrations(5, "none", seed=3)
    assert not set(ours[1][:, 0]) & uav.ABSORBING
