"""The successor-union form of the single-policy passes (irl/planning.py ``union_arrays``,
irl/_kernels.py ``_backward_union``, ``_forward_union``): the tables hold exactly the MDP's
transitions; the passes match the numpy references on shared-successor MDPs (padded slots,
masks, ragged blocks, the libm exp fallback); threads change no bit; MDPs whose actions do
not share successors keep the ELL form."""

import numpy as np
import pytest
import scipy.sparse as sp

from irl import MDP, _kernels, planning
from irl.planning import (
    ell_arrays,
    forward_occupancy,
    forward_occupancy_numpy,
    rewards,
    set_threads,
    soft_backward,
    soft_backward_numpy,
    soft_backward_probs,
    union_arrays,
)

from .test_irl_kernels import mdp_around, sparse_mdp


def shared_mdp(seed, S, A=4, H=7, K=5, mask=False, scale=1.0, gaps=0.15):
    """Each state has 3 or 4 successors among its neighbours on a ring; every action spreads
    over them with its own probabilities, and with probability ``gaps`` an action gives a
    successor none (a zero slot of the union form)."""
    rng = np.random.default_rng(seed)
    rows, cols, vals = [], [], []
    for s in range(S):
        nxt = (s + rng.choice(np.arange(-2, 3), size=rng.integers(3, 5), replace=False)) % S
        for a in range(A):
            p = rng.random(nxt.size) + 0.05
            p[rng.random(nxt.size) < gaps] = 0.0
            if not p.any():
                p[rng.integers(nxt.size)] = 1.0
            rows += [s * A + a] * nxt.size
            cols += list(nxt)
            vals += list(p / p.sum())
    T = sp.csr_matrix((vals, (rows, cols)), shape=(S * A, S))
    T.eliminate_zeros()
    return mdp_around(rng, T, H, K, mask, scale)


SETUPS = [
    dict(S=_kernels.BLOCK * 2 + 37),
    dict(S=_kernels.BLOCK + 1, mask=True),
    dict(S=9, mask=True),
    dict(S=300, scale=60.0),  # action gaps beyond exp(-708): the libm fallback
    dict(S=40, H=1),
]


@pytest.mark.parametrize("setup", SETUPS)
def test_union_tables_hold_the_transitions(setup):
    mdp = shared_mdp(1, **setup)
    (uidx, uP, tidx), _ = union_arrays(mdp)
    S, A = mdp.n_states, mdp.n_actions
    Wu = uidx.shape[0]
    dense = np.zeros((A, S, S))
    for k in range(Wu):
        np.add.at(dense, (slice(None), np.arange(S), uidx[k]), uP[:, k])
    expect = mdp.transition.toarray().reshape(S, A, S).transpose(1, 0, 2)
    np.testing.assert_array_equal(dense, expect)
    # every slot of c that sends somewhere is listed once, under its destination
    sends = uP.sum(axis=0) > 0
    listed = np.sort(tidx[tidx < Wu * S])
    np.testing.assert_array_equal(listed, np.sort(np.flatnonzero(sends.reshape(-1))))
    for s_to in range(S):
        for slot in tidx[:, s_to][tidx[:, s_to] < Wu * S]:
            assert uidx[slot // S, slot % S] == s_to


@pytest.mark.parametrize("setup", SETUPS)
def test_union_passes_match_numpy(setup):
    mdp = shared_mdp(2, **setup)
    assert union_arrays(mdp) is not None
    w = np.random.default_rng(3).normal(size=mdp.n_features)
    r = rewards(mdp, w)
    log_pi, V = soft_backward(mdp, r)
    ref_log_pi, ref_V = soft_backward_numpy(mdp, r)
    np.testing.assert_allclose(V, ref_V, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(np.exp(log_pi), np.exp(ref_log_pi), rtol=1e-11, atol=1e-14)
    pi, V2 = soft_backward_probs(mdp, r)
    np.testing.assert_array_equal(V2, V)
    np.testing.assert_allclose(pi.sum(axis=1), 1.0, rtol=1e-12)
    occ = forward_occupancy(mdp, pi, mdp.initial)
    ref = forward_occupancy_numpy(mdp, pi, mdp.initial)
    np.testing.assert_allclose(occ, ref, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(occ.sum(), mdp.horizon, rtol=1e-12)


@pytest.mark.parametrize("setup", SETUPS[:3])
def test_union_passes_are_bitwise_the_same_on_any_number_of_threads(monkeypatch, setup):
    monkeypatch.setattr(planning, "THREADS_MIN_ENTRIES", 1)
    mdp = shared_mdp(4, **setup)
    w = np.random.default_rng(5).normal(size=mdp.n_features)

    def passes():
        log_pi, V = soft_backward(mdp, rewards(mdp, w))
        pi, _ = soft_backward_probs(mdp, rewards(mdp, w))
        return log_pi, V, pi, forward_occupancy(mdp, pi, mdp.initial)

    previous = set_threads(1)
    try:
        ref = passes()
        for n in (2, 3, 4):
            set_threads(n)
            for a, b in zip(passes(), ref, strict=True):
                np.testing.assert_array_equal(a, b)
    finally:
        set_threads(previous)


@pytest.mark.parametrize("me, n", [(0, 2), (1, 2), (2, 3)])
def test_a_union_thread_alone_takes_every_block(me, n):
    mdp = shared_mdp(6, S=_kernels.BLOCK * 4 + 3, H=6, mask=True)
    (uidx, uP, tidx), app = union_arrays(mdp)
    H, AS, S = mdp.horizon, mdp.n_actions * mdp.n_states, mdp.n_states
    w = np.ones(mdp.n_features)
    pi_ref, V_ref = soft_backward_probs(mdp, rewards(mdp, w))
    occ_ref = forward_occupancy(mdp, pi_ref, mdp.initial)
    base = _kernels._masked(np.ascontiguousarray(rewards(mdp, w).reshape(-1)), app)
    pi, V = np.full((H, AS), np.nan), np.full((H + 1, S), np.nan)
    V[H] = 0.0
    dt = np.full((H, S), np.nan)  # every step's state distribution kept
    dt[0] = mdp.initial
    occ = np.zeros(AS)
    c = np.zeros((2, uP.shape[1] * S + 1))
    calls = [
        (_kernels._backward_union, (uidx, uP, base, pi, np.empty((0, AS)), V, False)),
        (_kernels._forward_union, (uP, tidx, pi_ref.reshape(H, AS), dt, c, occ)),
    ]
    for kernel, args in calls:
        sync = np.zeros(_kernels.sync_words(H, n), dtype=np.int64)
        kernel(*args, sync, me, n)
        kernel(*args, sync, (me + 1) % n, n)  # late: nothing left to take
    np.testing.assert_array_equal(pi, pi_ref.reshape(H, AS))
    np.testing.assert_array_equal(V, V_ref)
    np.testing.assert_array_equal(occ, occ_ref.reshape(-1))
    assert np.all(np.isfinite(dt))
    np.testing.assert_allclose(dt.sum(axis=1), 1.0, rtol=1e-12)


def test_actions_with_their_own_successors_keep_the_ell_form():
    """Each action with its own successors (the union is A times wider than a row): the
    union form would pad too much, so the passes run on the ELL form, and still match."""
    S, A = 50, 4
    rng = np.random.default_rng(7)
    T = np.zeros((S, A, S))
    T[np.arange(S)[:, None], np.arange(A)[None], (np.arange(S)[:, None] + np.arange(A) + 1) % S] = 1
    mdp = MDP(sp.csr_matrix(T.reshape(S * A, S)), rng.normal(size=(S, A, 3)), np.full(S, 1 / S), 6)
    assert union_arrays(mdp) is None and ell_arrays(mdp) is not None
    r = rewards(mdp, np.ones(3))
    pi, V = soft_backward_probs(mdp, r)
    ref_log_pi, ref_V = soft_backward_numpy(mdp, r)
    np.testing.assert_allclose(V, ref_V, rtol=1e-12)
    np.testing.assert_allclose(forward_occupancy(mdp, pi, mdp.initial),
                               forward_occupancy_numpy(mdp, pi, mdp.initial), rtol=1e-12)


def test_the_random_sparse_mdps_of_the_ell_tests_stay_on_ell():
    """The ELL kernel tests run on MDPs whose actions rarely share successors."""
    assert union_arrays(sparse_mdp(11, S=300)) is None


def test_the_bench_profiles_the_union_pass():
    """``emirl bench irl``'s profile on a small grid: the union form's work (4 successors per
    state both ways: 800 gathers per step at 100 states), in one and in two threads."""
    from experiments.bench_irl import gridworld, roofline

    mdp = gridworld(100, 5)
    work, bounds = roofline(mdp)
    assert "800 gathers" in work and "1 thread:" in bounds and "the whole pass" in bounds
    assert "2 threads:" in roofline(mdp, 2)[1]
