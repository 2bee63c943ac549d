"""Property-based checks of the core's invariants over random small MDPs and observations.

Random MDPs (dense or sparse, deterministic or stochastic, with zeros in the transitions and
the initial distribution, with or without an applicability mask) and random observation
patterns (hidden steps, sets, soft evidence of any scale), checked against enumeration of
every complete trajectory.
"""

import itertools

import numpy as np
import pytest
import scipy.sparse as sp
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from irl import (
    MDP,
    Trajectory,
    causal_entropy,
    expected_features,
    hidden_data_em,
    irl_star,
    maxent_irl,
    observed_log_likelihood,
    optimal_policy,
    policy_value,
    posterior,
    q_values,
    soft_policy,
)

FAST = settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
LEARNERS = {
    "maxent_irl": lambda mdp, trajs: maxent_irl(mdp, trajs, maxiter=20),
    "hidden_data_em": lambda mdp, trajs: hidden_data_em(mdp, trajs, restarts=1, max_iter=2),
    "irl_star": lambda mdp, trajs: irl_star(mdp, trajs, maxiter=5, restarts=1),
}


@st.composite
def problems(draw, deterministic=None, max_states=3, max_actions=2, max_horizon=3):
    """``(mdp, T [S, A, S], F, p0, applicable)`` of a random small MDP."""
    S = draw(st.integers(1, max_states))
    A = draw(st.integers(1, max_actions))
    K = draw(st.integers(1, 3))
    H = draw(st.integers(1, max_horizon))
    det = draw(st.booleans()) if deterministic is None else deterministic
    sparse, masked = draw(st.booleans()), draw(st.booleans())
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    if det:
        T = np.zeros((S, A, S))
        T[np.arange(S)[:, None], np.arange(A)[None, :], rng.integers(0, S, (S, A))] = 1.0
    else:
        T = rng.random((S, A, S)) * (rng.random((S, A, S)) < 0.6)  # zeros in the rows
        T[np.arange(S)[:, None], np.arange(A)[None, :], rng.integers(0, S, (S, A))] += 0.1
        T /= T.sum(axis=-1, keepdims=True)
    F = rng.normal(size=(S, A, K))
    p0 = rng.random(S) * (rng.random(S) < 0.7)
    p0[rng.integers(S)] += 0.1
    p0 /= p0.sum()
    applicable = None
    if masked:
        applicable = rng.random((S, A)) < 0.6
        applicable[np.arange(S), rng.integers(0, A, S)] = True
    trans = sp.csr_matrix(T.reshape(S * A, S)) if sparse else T
    return MDP(trans, F, p0, H, applicable=applicable), T, F, p0, applicable


def enumerate_completions(T, p0, pi, state_ev, action_ev):
    """``(states, actions, P(Z) * P(Y | Z))`` for every complete trajectory ``Z``."""
    S, A, _ = T.shape
    H = len(action_ev)
    for states in itertools.product(range(S), repeat=H + 1):
        for actions in itertools.product(range(A), repeat=H):
            p = p0[states[0]] * state_ev[0, states[0]]
            for t in range(H):
                s, a, s2 = states[t], actions[t], states[t + 1]
                p *= pi[t, s, a] * action_ev[t, a] * T[s, a, s2] * state_ev[t + 1, s2]
            yield states, actions, p


def posterior_by_enumeration(T, F, p0, pi, state_ev, action_ev):
    """``(P(Y), E[phi(Z) | Y], P(s_0 | Y))`` by enumeration (``nan`` when ``P(Y) = 0``)."""
    S, _, K = F.shape
    z, mu, first = 0.0, np.zeros(K), np.zeros(S)
    for states, actions, p in enumerate_completions(T, p0, pi, state_ev, action_ev):
        z += p
        mu += p * sum((F[s, a] for s, a in zip(states, actions, strict=False)), np.zeros(K))
        first[states[0]] += p
    with np.errstate(invalid="ignore", divide="ignore"):
        return z, mu / z, first / z


def sample_complete(rng, T, p0, pi):
    """One complete trajectory drawn from ``p0``, ``pi [H, S, A]`` and ``T``."""
    S, A, _ = T.shape
    states, actions = [int(rng.choice(S, p=p0))], []
    for t in range(len(pi)):
        a = int(rng.choice(A, p=pi[t, states[-1]]))
        actions.append(a)
        states.append(int(rng.choice(S, p=T[states[-1], a])))
    return states, actions


def observe(rng, states, actions, S, A, soft, hide=0.3, setify=0.2):
    """Hide, set-ify or (``soft``) soften the entries of a complete trajectory.

    Soft rows keep the true entry positive and get a random scale ``10^k``, ``k`` in
    ``[-300, 300]``.
    """
    if soft:
        sev = rng.random((len(states), S)) * (rng.random((len(states), S)) < 0.6)
        aev = rng.random((len(actions), A)) * (rng.random((len(actions), A)) < 0.6)
        sev[np.arange(len(states)), states] += 0.2
        aev[np.arange(len(actions)), actions] += 0.2
        sev *= 10.0 ** rng.integers(-300, 300, (len(states), 1))
        aev *= 10.0 ** rng.integers(-300, 300, (len(actions), 1))
        return Trajectory.from_likelihoods(sev, aev)

    def entry(x, n):
        u = rng.random()
        return None if u < hide else {x, int(rng.integers(n))} if u < hide + setify else x

    return Trajectory([entry(s, S) for s in states], [entry(a, A) for a in actions])


def arbitrary(rng, S, A, H):
    """An observation drawn without regard to the MDP (possible or not)."""

    def entry(n):
        u = rng.random()
        if u < 0.2:
            return None
        if u < 0.4:
            return {int(rng.integers(n)), int(rng.integers(n))}
        return int(rng.integers(n))

    return Trajectory([entry(S) for _ in range(H + 1)], [entry(A) for _ in range(H)])


weights_st = st.lists(st.floats(-3, 3), min_size=3, max_size=3).map(np.array)


@FAST
@given(problem=problems(), w=weights_st)
def test_soft_policy_is_a_distribution_on_applicable_actions(problem, w):
    mdp, *_, applicable = problem
    pi = soft_policy(mdp, w[: mdp.n_features])
    assert np.all(np.isfinite(pi)) and np.all(pi >= 0)
    np.testing.assert_allclose(pi.sum(axis=-1), 1.0, atol=1e-12)
    if applicable is not None:
        assert np.all(pi[:, ~applicable] == 0)


@FAST
@given(problem=problems(), w=weights_st, seed=st.integers(0, 2**32 - 1), soft=st.booleans())
def test_e_step_equals_enumeration_of_completions(problem, w, seed, soft):
    """Posterior features, initial marginal and log-likelihood = brute force; marginals sum
    to one (the constant feature's posterior count is exactly ``H``)."""
    mdp, T, F, p0, _ = problem
    w = w[: mdp.n_features]
    S, A, H = mdp.n_states, mdp.n_actions, mdp.horizon
    rng = np.random.default_rng(seed)
    pi = soft_policy(mdp, w)
    trajs = [observe(rng, *sample_complete(rng, T, p0, pi), S, A, soft) for _ in range(2)]
    post = posterior(mdp, w, trajs)
    mus, lls = [], []
    for traj, ll in zip(trajs, post.log_likelihood, strict=True):
        z, mu, first = posterior_by_enumeration(T, F, p0, pi, *traj.evidence(S, A))
        assert z > 0
        np.testing.assert_allclose(ll, np.log(z), rtol=1e-9, atol=1e-9)
        np.testing.assert_allclose(posterior(mdp, w, [traj]).initial, first, atol=1e-10)
        mus.append(mu)
        lls.append(np.log(z))
    np.testing.assert_allclose(post.features, np.mean(mus, axis=0), atol=1e-10)
    np.testing.assert_allclose(post.initial.sum(), 1.0, atol=1e-12)
    ones = mdp.with_features(np.concatenate([F, np.ones((S, A, 1))], axis=2))
    counts = expected_features(ones, np.append(w, 0.0), trajs)
    assert counts[-1] == pytest.approx(H, abs=1e-10)
    assert observed_log_likelihood(mdp, w, trajs) == pytest.approx(sum(lls), abs=1e-8)


@FAST
@given(problem=problems(), seed=st.integers(0, 2**32 - 1))
def test_every_learner_accepts_exactly_the_possible_data(problem, seed):
    """A learner refuses the data iff no completion has positive probability (enumeration),
    naming the trajectory; the E-step agrees."""
    mdp, T, F, p0, _ = problem
    S, A, H = mdp.n_states, mdp.n_actions, mdp.horizon
    rng = np.random.default_rng(seed)
    pi = soft_policy(mdp, np.zeros(mdp.n_features))  # positive on every applicable action
    trajs = [arbitrary(rng, S, A, H) for _ in range(2)]
    possible = [posterior_by_enumeration(T, F, p0, pi, *t.evidence(S, A))[0] > 0 for t in trajs]
    bad = [str(i) for i, ok in enumerate(possible) if not ok]
    name = f"trajectory ({'|'.join(bad)}), step" if bad else None
    for fit in (LEARNERS["maxent_irl"], LEARNERS["hidden_data_em"]):
        if name is None:
            assert np.all(np.isfinite(fit(mdp, trajs).weights))
        else:
            with pytest.raises(ValueError, match=name):
                fit(mdp, trajs)
    if name is None:
        assert np.isfinite(observed_log_likelihood(mdp, np.zeros(mdp.n_features), trajs))
    else:
        with pytest.raises(ValueError):
            observed_log_likelihood(mdp, np.zeros(mdp.n_features), trajs)


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(problem=problems(deterministic=True, max_states=4), seed=st.integers(0, 2**32 - 1))
def test_em_observed_log_likelihood_never_decreases(problem, seed):
    """With deterministic transitions the M-step maximises EM's Q exactly, so the observed
    log-likelihood is non-decreasing over iterations (every restart)."""
    mdp, T, F, p0, _ = problem
    S, A = mdp.n_states, mdp.n_actions
    rng = np.random.default_rng(seed)
    pi = soft_policy(mdp, rng.normal(size=mdp.n_features))
    trajs = [observe(rng, *sample_complete(rng, T, p0, pi), S, A, soft=False, hide=0.5)
             for _ in range(3)]  # fmt: skip
    res = hidden_data_em(mdp, trajs, restarts=2, seed=seed, max_iter=15, tol=0.0)
    ll = np.array([h["log_likelihood"] for h in res.history])
    assert np.all(np.diff(ll) >= -1e-7 * (1.0 + np.abs(ll[:-1])))


def _snapshot(x):
    if sp.issparse(x):
        return ("sparse", x.format, x.shape, x.dtype, *(np.copy(a) for a in _parts(x)))
    return np.copy(x)


def _parts(m):
    if m.format == "coo":
        return m.data, m.row, m.col
    return m.data, m.indices, m.indptr


def _same(a, b):
    if isinstance(a, tuple):
        return a[:4] == (b[0], b[1], b[2], b[3]) and all(
            np.array_equal(x, y) for x, y in zip(a[4:], b[4:], strict=True)
        )
    return a.dtype == b.dtype and np.array_equal(a, b, equal_nan=True)


@FAST
@given(problem=problems(), seed=st.integers(0, 2**32 - 1), fmt=st.sampled_from(["csr", "coo"]))
def test_no_function_changes_its_inputs(problem, seed, fmt):
    """Arrays and sparse matrices (with duplicate, unsorted entries) are left as passed."""
    _, T, F, p0, applicable = problem
    S, A, K = F.shape
    rng = np.random.default_rng(seed)
    # the same transitions as a sparse matrix whose entries are split in two and shuffled
    r, c = np.nonzero(T.reshape(S * A, S))
    v = T.reshape(S * A, S)[r, c]
    order = rng.permutation(2 * len(v))
    rows, cols = np.concatenate([r, r])[order], np.concatenate([c, c])[order]
    data = np.concatenate([v / 2, v / 2])[order]
    if fmt == "coo":
        trans = sp.coo_matrix((data, (rows, cols)), shape=(S * A, S))
    else:  # CSR arrays given directly keep the duplicates and the unsorted columns
        idx = np.argsort(rows, kind="stable")
        indptr = np.searchsorted(rows[idx], np.arange(S * A + 1))
        trans = sp.csr_matrix((data[idx], cols[idx], indptr), shape=(S * A, S))
    applicable = np.ones((S, A), dtype=bool) if applicable is None else applicable
    w = rng.normal(size=K)
    init = rng.normal(size=K)
    inputs = [T, trans, F, p0, applicable, w, init]
    before = [_snapshot(x) for x in inputs]
    mdp_dense = MDP(T, F, p0, 2, applicable=applicable)
    mdp = MDP(trans, F, p0, 2, applicable=applicable)
    np.testing.assert_allclose(mdp.transition.toarray().reshape(S, A, S), T, atol=1e-12)
    pi = soft_policy(mdp_dense, w)
    sev, aev = rng.random((3, S)) + 0.1, rng.random((2, A)) + 0.1
    before += [_snapshot(x) for x in (pi, sev, aev)]
    greedy = optimal_policy(mdp, w)
    before.append(_snapshot(greedy))
    trajs = [Trajectory.from_likelihoods(sev, aev), Trajectory([None] * 3, [None] * 2)]
    for m in (mdp, mdp_dense):
        policy_value(m, w, pi)
        policy_value(m, w, greedy)
        causal_entropy(m, w)
        q_values(m, w)
        expected_features(m, w, trajs)
        maxent_irl(m, trajs, init=init, maxiter=5)
        hidden_data_em(m, trajs, init=init, restarts=1, max_iter=2)
        m.reward(w)
    after = inputs + [pi, sev, aev, greedy]
    for i, (b, a) in enumerate(zip(before, after, strict=True)):
        assert _same(b, _snapshot(a)), f"input {i} was changed"


@FAST
@given(problem=problems(), w=weights_st, exponent=st.integers(0, 300))
def test_causal_entropy_stays_within_its_bounds_at_any_scale(problem, w, exponent):
    """``0 <= H(pi) <= H log A`` for weights of any size; at moderate size it equals the
    closed form ``p0 . V_0 - w . mu``."""
    mdp, *_ = problem
    w = w[: mdp.n_features] * 10.0**exponent
    try:
        ent = causal_entropy(mdp, w)
    except ValueError as exc:  # rewards beyond the float range are refused, never NaN
        assert "overflow" in str(exc)
        return
    assert -1e-12 <= ent <= mdp.horizon * np.log(mdp.n_actions) + 1e-9
    if exponent == 0:
        from irl.planning import soft_solution

        V, mu = soft_solution(mdp, w, mdp.initial)
        assert ent == pytest.approx(mdp.initial @ V[0] - w @ mu, abs=1e-9)


@FAST
@given(problem=problems(), w=weights_st, seed=st.integers(0, 2**32 - 1))
def test_soft_evidence_is_scale_free(problem, w, seed):
    """Rescaling each likelihood row by any ``10^k`` (``1e-300`` to ``1e300``) changes neither
    the posterior nor the log-likelihood beyond ``log_scale``."""
    mdp, T, F, p0, _ = problem
    S, A, H = mdp.n_states, mdp.n_actions, mdp.horizon
    w = w[: mdp.n_features]
    rng = np.random.default_rng(seed)
    states, actions = sample_complete(rng, T, p0, soft_policy(mdp, w))
    sev = rng.random((H + 1, S)) * (rng.random((H + 1, S)) < 0.6)
    aev = rng.random((H, A)) * (rng.random((H, A)) < 0.6)
    sev[np.arange(H + 1), states] += 0.5
    aev[np.arange(H), actions] += 0.5
    k_s, k_a = rng.integers(-300, 300, (H + 1, 1)), rng.integers(-300, 300, (H, 1))
    plain = Trajectory.from_likelihoods(sev, aev)
    scaled = Trajectory.from_likelihoods(sev * 10.0**k_s, aev * 10.0**k_a)
    a, b = posterior(mdp, w, [plain]), posterior(mdp, w, [scaled])
    assert np.all(np.isfinite(b.features))
    np.testing.assert_allclose(b.features, a.features, rtol=1e-6, atol=1e-9)
    np.testing.assert_allclose(b.initial, a.initial, rtol=1e-6, atol=1e-9)
    np.testing.assert_allclose(b.log_likelihood, a.log_likelihood, atol=1e-6)
    shift = np.log(10.0) * (k_s.sum() + k_a.sum())
    assert scaled.log_scale - plain.log_scale == pytest.approx(shift, rel=1e-6, abs=1e-3)
