"""Benchmark of the tabular core (not a test): planning passes and E-steps on gridworlds.

``emirl bench irl`` times, on square gridworlds with 4 actions:

* one soft backward pass plus one forward (occupancy) pass, ``H = 100``, with
  sparse transitions and, where they fit in memory, dense ones;
* the same pass written the textbook way (``[S, A]`` layout, dense einsum,
  reductions over the short last axis) as a side-by-side reference;
* one E-step (:func:`irl.posterior`) over 50 trajectories with half the steps hidden.
"""

from __future__ import annotations

import time

import numpy as np
import scipy.sparse as sp

from irl import MDP, Trajectory, posterior
from irl.planning import forward_occupancy, rewards, soft_backward

DENSE_LIMIT = 1_000  # states; a dense [S, A, S] grid of 10 000 states needs 3.2 GB


def gridworld(n_states: int, horizon: int, n_features: int = 8, dense: bool = False, seed=0):
    """A side x side grid (side = sqrt(S)), N/E/S/W moves, 0.9 intended, 0.1 spread."""
    side = int(round(np.sqrt(n_states)))
    S, A = side * side, 4
    x, y = np.divmod(np.arange(S), side)
    rows, cols, vals = [], [], []
    moves = [(0, 1), (1, 0), (0, -1), (-1, 0)]
    for a in range(A):
        for b, (dx, dy) in enumerate(moves):
            nx = np.clip(x + dx, 0, side - 1)
            ny = np.clip(y + dy, 0, side - 1)
            rows.append(np.arange(S) * A + a)
            cols.append(nx * side + ny)
            vals.append(np.full(S, 0.9 if a == b else 0.1 / 3))
    T = sp.csr_matrix(
        (np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(S * A, S)
    )
    rng = np.random.default_rng(seed)
    F = (rng.random((S, A, n_features)) < 0.2).astype(float)
    p0 = np.full(S, 1.0 / S)
    trans = T.toarray().reshape(S, A, S) if dense else T
    return MDP(trans, F, p0, horizon)


def textbook_pass(T_dense: np.ndarray, F: np.ndarray, w, p0, H: int) -> np.ndarray:
    """Reference: the same soft backward + forward pass in the common [S, A] layout."""
    r = F @ w
    V = np.zeros(T_dense.shape[0])
    pis = []
    for _ in range(H):
        Q = r + np.einsum("sat,t->sa", T_dense, V)
        m = Q.max(axis=1, keepdims=True)
        V = (m + np.log(np.exp(Q - m).sum(axis=1, keepdims=True)))[:, 0]
        pis.append(np.exp(Q - V[:, None]))
    d, occ = p0, np.zeros_like(r)
    for pi in reversed(pis):
        x = d[:, None] * pi
        occ += x
        d = np.einsum("sa,sat->t", x, T_dense)
    return occ


def best_time(fn, repeat: int = 5, budget: float = 10.0) -> float:
    """Best wall time of ``fn()`` over up to ``repeat`` runs (fewer if slow)."""
    times = []
    start = time.perf_counter()
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
        if time.perf_counter() - start > budget:
            break
    return min(times)


def one_pass(mdp: MDP, w) -> None:
    log_pi, _ = soft_backward(mdp, rewards(mdp, w))
    forward_occupancy(mdp, np.exp(log_pi), mdp.initial)


def half_hidden(mdp: MDP, n: int, seed: int = 0) -> list[Trajectory]:
    """n random walks from the MDP with every other step (state and action) hidden."""
    rng = np.random.default_rng(seed)
    T = mdp.transition
    out = []
    for _ in range(n):
        s = int(rng.integers(mdp.n_states))
        states, actions = [s], []
        for _t in range(mdp.horizon):
            a = int(rng.integers(mdp.n_actions))
            row = T[s * mdp.n_actions + a]
            s = int(rng.choice(row.indices, p=row.data))
            states.append(s)
            actions.append(a)
        hide = np.arange(mdp.horizon + 1) % 2 == 1
        out.append(
            Trajectory(
                [None if h else x for h, x in zip(hide, states, strict=True)],
                [None if h else x for h, x in zip(hide[:-1], actions, strict=True)],
            )
        )
    return out


def add_arguments(parser) -> None:
    parser.add_argument(
        "--sizes", type=int, nargs="+", default=[100, 1_000, 10_000, 100_000], help="state counts"
    )
    parser.add_argument("--horizon", type=int, default=100, help="H of the planning passes")
    parser.add_argument("--estep-horizon", type=int, default=50, help="H of the E-step")
    parser.add_argument("--trajectories", type=int, default=50, help="trajectories per E-step")


def run(args) -> int:
    w = np.linspace(-1, 1, 8)
    print(f"one soft backward + forward pass, 4 actions, H = {args.horizon}, K = 8")
    print(f"{'states':>8} {'sparse ms':>10} {'dense ms':>10} {'textbook ms':>12} {'speed-up':>9}")
    for n in args.sizes:
        mdp = gridworld(n, args.horizon)
        t_sparse = best_time(lambda m=mdp: one_pass(m, w))
        t_dense = t_ref = None
        if n <= DENSE_LIMIT:
            dense = gridworld(n, args.horizon, dense=True)
            t_dense = best_time(lambda m=dense: one_pass(m, w))
            T = dense.transition
            t_ref = best_time(
                lambda m=dense, T=T: textbook_pass(T, m.features, w, m.initial, m.horizon)
            )
        fmt = lambda t: f"{t * 1e3:10.2f}" if t is not None else f"{'-':>10}"  # noqa: E731
        ratio = f"{t_ref / t_sparse:8.1f}x" if t_ref else f"{'-':>9}"
        print(f"{mdp.n_states:>8} {fmt(t_sparse)} {fmt(t_dense)} {fmt(t_ref):>12} {ratio}")

    H = args.estep_horizon
    print(f"\nE-step: {args.trajectories} trajectories, every other step hidden, H = {H}")
    print(f"{'states':>8} {'ms':>10}")
    for n in [s for s in args.sizes if s <= 10_000]:
        mdp = gridworld(n, H)
        trajs = half_hidden(mdp, args.trajectories)
        t = best_time(lambda m=mdp, tr=trajs: posterior(m, w, tr))
        print(f"{mdp.n_states:>8} {t * 1e3:10.2f}")
    return 0
