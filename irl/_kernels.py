"""Compiled (numba) recursions over sparse transitions: the soft planning pass and the E-step.

numpy pays ~10 us per call, and a pass over a small MDP is hundreds of calls; these kernels fuse
each time step into one loop over the non-zero transitions (CSR, rows ``a*S + s``), with the
batch of restarts ``B`` innermost. They are compiled on first use and cached on disk
(``cache=True``; numba falls back to compiling in memory when its cache directory is not
writable, and ``NUMBA_CACHE_DIR`` moves it).
"""

from __future__ import annotations

import numpy as np
from numba import njit

# "contract" lets LLVM fuse multiply-adds (round-off only; no assumption about inf or NaN)
_OPTIONS = dict(nogil=True, fastmath={"contract"}, error_model="numpy")


def _compiled(inline: bool = False):
    """``njit`` with an on-disk cache, or without one where numba finds no writable cache
    directory (a read-only install without a usable ``NUMBA_CACHE_DIR`` or home)."""
    options = dict(_OPTIONS, inline="always") if inline else _OPTIONS

    def wrap(fn):
        try:
            return njit(cache=True, **options)(fn)
        except RuntimeError:  # "cannot cache function ...: no locator available"
            return njit(cache=False, **options)(fn)

    return wrap


#: E-step status codes
OK, UNDERFLOW, IMPOSSIBLE_ACTION, IMPOSSIBLE_STATE = 0, 1, 2, 3


@_compiled(inline=True)
def _pow2(k):  # pragma: no cover - compiled
    return np.int64((k + 1023) << 52).view(np.float64)


@_compiled(inline=True)
def _exp_poly(x):  # pragma: no cover - compiled
    """``exp(x)`` for ``-708 <= x <= 0`` within 1 ulp of libm, without a branch, so that
    LLVM vectorises loops over it (numba's ``np.exp`` is a scalar libm call): Cody-Waite
    reduction by ``ln 2`` (split in two), Taylor polynomial of degree 13, ``2^n`` from the
    exponent bits."""
    n = np.floor(x * 1.4426950408889634 + 0.5)
    r = x - n * 0.6931471803691238
    r = r - n * 1.9082149292705877e-10
    p = 1.0 + r * (1.0 + r * (0.5 + r * (1.0 / 6 + r * (1.0 / 24 + r * (1.0 / 120 + r * (
        1.0 / 720 + r * (1.0 / 5040 + r * (1.0 / 40320 + r * (1.0 / 362880 + r * (
            1.0 / 3628800 + r * (1.0 / 39916800 + r * (1.0 / 479001600 + r / 6227020800.0)
        )))))))))))  # fmt: skip
    return p * _pow2(np.int64(n))


@_compiled(inline=True)
def _log_normal(x):  # pragma: no cover - compiled
    """``log(x)`` for positive normal ``x`` without a branch (vectorisable, unlike numba's
    libm call): ``x = 2^e f`` with ``f`` in ``[sqrt(1/2), sqrt(2))``, then
    ``log f = 2 atanh((f - 1) / (f + 1))`` by its series."""
    bits = np.float64(x).view(np.int64)
    # shift by sqrt(1/2)'s mantissa so that f lands in [sqrt(1/2), sqrt(2))
    k = (bits - np.int64(0x3FE6A09E667F3BCD)) >> 52
    f = np.int64(bits - (k << 52)).view(np.float64)
    z = (f - 1.0) / (f + 1.0)
    z2 = z * z
    p = 1.0 / 25 + z2 / 27
    p = 1.0 / 23 + z2 * p
    p = 1.0 / 21 + z2 * p
    p = 1.0 / 19 + z2 * p
    p = 1.0 / 17 + z2 * p
    p = 1.0 / 15 + z2 * p
    p = 1.0 / 13 + z2 * p
    p = 1.0 / 11 + z2 * p
    p = 1.0 / 9 + z2 * p
    p = 1.0 / 7 + z2 * p
    p = 1.0 / 5 + z2 * p
    p = 1.0 / 3 + z2 * p
    e = np.float64(k)
    return e * 0.6931471803691238 + (2.0 * z + (2.0 * z * z2 * p + e * 1.9082149292705877e-10))


@_compiled()
def softmax_step(q, A, S, pi, V, log_pi, m, lt, want_log):  # pragma: no cover - compiled
    """Log-sum-exp over the actions of ``q [A*S]`` (action-major): ``pi [A*S]``, ``V [S]``
    and, if ``want_log``, ``log_pi [A*S]``. The exp loop has no branch, so LLVM
    vectorises it; results below the normal range (other than from ``-inf``, rare) are
    redone with libm afterwards."""
    for s in range(S):
        m[s] = q[s]
    for a in range(1, A):
        o = a * S
        for s in range(S):
            m[s] = max(m[s], q[o + s])
    for s in range(S):
        lt[s] = 0.0
    low = 0
    for a in range(A):
        o = a * S
        for s in range(S):
            x = q[o + s] - m[s]
            tiny = x < -708.0
            low += tiny & (x > -np.inf)
            e = _exp_poly(max(x, -708.0))
            e = 0.0 if tiny else e
            pi[o + s] = e
            lt[s] += e
    if low:
        for i in range(A * S):
            x = q[i] - m[i % S]
            if x < -708.0:
                pi[i] = np.exp(x)
        for s in range(S):
            lt[s] = 0.0
        for a in range(A):
            o = a * S
            for s in range(S):
                lt[s] += pi[o + s]
    if want_log:
        for s in range(S):
            V[s] = _log_normal(lt[s])
        for a in range(A):
            o = a * S
            for s in range(S):
                log_pi[o + s] = (q[o + s] - m[s]) - V[s]
    for s in range(S):
        tot = lt[s]
        lt[s] = 1.0 / tot
        V[s] = m[s] + _log_normal(tot)
    for a in range(A):
        o = a * S
        for s in range(S):
            pi[o + s] *= lt[s]


@_compiled()
def ell_product(idx, dat, W, x, base, out):  # pragma: no cover - compiled
    """``out = base + M x`` for ``M`` in padded-row (ELL) form: ``idx, dat [W * n]`` slot-major
    (slot ``k`` of row ``i`` at ``k * n + i``, padding ``0`` with weight ``0``). Each slot
    is a contiguous sweep over the rows, which LLVM vectorises with gathers."""
    n = out.shape[0]
    for i in range(n):
        out[i] = base[i] + dat[i] * x[idx[i]]
    for k in range(1, W):
        o = k * n
        for i in range(n):
            out[i] += dat[o + i] * x[idx[o + i]]


@_compiled()
def soft_backward1(idx, dat, W, r, applicable, S, H, want_log):  # pragma: no cover
    """:func:`soft_backward` for one reward vector ``r [A*S]`` (``applicable [A*S]``), the
    transitions in ELL form (:func:`ell_product`, rows ``a*S + s``): ``pi [H, A*S]``,
    ``log_pi`` (``[H, A*S]``, or empty) and ``V [H+1, S]``."""
    AS = r.shape[0]
    A = AS // S
    pi = np.empty((H, AS))
    log_pi = np.empty((H, AS) if want_log else (0, AS))
    V = np.zeros((H + 1, S))
    q = np.empty(AS)
    m = np.empty(S)
    lt = np.empty(S)
    base = np.empty(AS)  # the rewards, -inf where inapplicable
    for i in range(AS):
        base[i] = r[i] if applicable[i] else -np.inf
    for t in range(H - 1, -1, -1):
        if t == H - 1:
            q[:] = base
        else:  # V is finite: every state has an applicable action
            ell_product(idx, dat, W, V[t + 1], base, q)
        softmax_step(q, A, S, pi[t], V[t], log_pi[t] if want_log else q, m, lt, want_log)
    return pi, log_pi, V


@_compiled()
def forward_occupancy1(idx_t, dat_t, W, pi, d0):  # pragma: no cover - compiled
    """:func:`forward_occupancy` for one policy ``pi [H, A*S]`` from ``d0 [S]``, with the
    transposed transitions in ELL form (rows ``s'``, columns ``a*S + s``): each next state
    gathers from its predecessors, instead of a scatter."""
    H, AS = pi.shape
    S = d0.shape[0]
    occ = np.zeros(AS)
    x = np.empty(AS)
    d = d0.copy()
    zero = np.zeros(S)
    for t in range(H):
        pt = pi[t]
        for o in range(0, AS, S):
            for s in range(S):
                xi = pt[o + s] * d[s]
                x[o + s] = xi
                occ[o + s] += xi
        if t < H - 1:
            ell_product(idx_t, dat_t, W, x, zero, d)
    return occ


@_compiled()
def soft_backward(indptr, indices, data, r, applicable, H, want_log):  # pragma: no cover
    """Soft value iteration from rewards ``r [A, S, B]``: ``pi [H, A, S, B]`` (probabilities,
    0 where inapplicable), ``log_pi`` (same shape if ``want_log``, else empty) and
    ``V [H+1, S, B]``. The recursion of :func:`irl.planning.soft_backward_numpy`."""
    A, S, B = r.shape
    SB = S * B
    pi = np.empty((H, A, SB))
    log_pi = np.empty((H, A, SB) if want_log else (0, 0, 0))
    V = np.zeros((H + 1, SB))
    q = np.empty((A, SB))
    qf = q.reshape(A * SB)
    m = np.empty(SB)
    tot = np.empty(SB)
    rf = r.reshape(A, SB)
    for t in range(H - 1, -1, -1):
        # Q = r + T V_{t+1} (gather over each row's non-zeros), -inf where inapplicable
        Vn = V[t + 1]
        for a in range(A):
            qa, ra = q[a], rf[a]
            for s in range(S):
                row = a * S + s
                o = s * B
                if B == 1:  # the common single-restart case, without the inner loops
                    acc = 0.0
                    if t < H - 1:
                        for k in range(indptr[row], indptr[row + 1]):
                            acc += data[k] * Vn[indices[k]]
                    qa[s] = ra[s] + acc if applicable[a, s] else -np.inf
                    continue
                for b in range(B):
                    qa[o + b] = 0.0
                if t < H - 1:
                    for k in range(indptr[row], indptr[row + 1]):
                        p = data[k]
                        on = indices[k] * B
                        for b in range(B):
                            qa[o + b] += p * Vn[on + b]
                if applicable[a, s]:
                    for b in range(B):
                        qa[o + b] = ra[o + b] + qa[o + b]
                else:
                    for b in range(B):
                        qa[o + b] = -np.inf
        lp = log_pi[t].reshape(A * SB) if want_log else qf
        softmax_step(qf, A, SB, pi[t].reshape(A * SB), V[t], lp, m, tot, want_log)
    return pi.reshape(H, A, S, B), log_pi, V.reshape(H + 1, S, B)


@_compiled()
def forward_occupancy(indptr, indices, data, pi, d0):  # pragma: no cover - compiled
    """``sum_t P(s_t, a_t)`` ``[A, S, B]`` for the policy ``pi [H, A, S, B]`` from ``d0 [S, B]``."""
    H, A, S, B = pi.shape
    occ = np.zeros((A, S, B))
    d = d0.copy()
    nxt = np.zeros((S, B))
    x = np.empty(B)
    for t in range(H):
        last = t == H - 1
        for a in range(A):
            for s in range(S):
                row = a * S + s
                if B == 1:  # the common single-restart case, without the inner loops
                    x0 = pi[t, a, s, 0] * d[s, 0]
                    occ[a, s, 0] += x0
                    if not last:
                        for k in range(indptr[row], indptr[row + 1]):
                            nxt[indices[k], 0] += x0 * data[k]
                    continue
                for b in range(B):
                    x[b] = pi[t, a, s, b] * d[s, b]
                    occ[a, s, b] += x[b]
                if last:
                    continue
                for k in range(indptr[row], indptr[row + 1]):
                    p = data[k]
                    sn = indices[k]
                    for b in range(B):
                        nxt[sn, b] += x[b] * p
        if not last:
            d, nxt = nxt, d
            nxt[:] = 0.0
    return occ


@_compiled()
def _grow(arr, need):  # pragma: no cover - compiled
    if need <= arr.shape[0]:
        return arr
    cap = max(need, 2 * arr.shape[0])
    out = np.empty((cap,) + arr.shape[1:], dtype=arr.dtype)
    out[: arr.shape[0]] = arr
    return out


@_compiled()
def segment_posterior(
    indptr, indices, data, pi, p0, state_ev, action_ev, weight, known, state,
    seg_r, seg_i, seg_j,
):  # fmt: skip  # pragma: no cover - compiled
    """Scaled forward-backward over each piece ``seg_i -> seg_j`` of row ``seg_r``.

    ``pi [H, A, S, B]`` probabilities (inapplicable 0), ``state_ev [H+1, S, R]``,
    ``action_ev [H, A, R]``, ``weight [R]``; a piece starts at a known state
    (``known[r, i]``, ``state[r, i]``) or at ``i = 0`` from ``p0 * e_0`` and ends with the
    evidence of step ``j``. Messages live on their support only (a sparse accumulator), so a
    piece costs what its reachable states cost. Returns ``(status, where, step, occupancy
    [A, S, B], initial [S, B], ll [R, B])``: the weighted sums over rows (not yet divided by
    the number of trajectories) and the log-likelihood of each row's pieces; ``status`` is
    :data:`OK`, :data:`UNDERFLOW` (redo in log space) or an impossible observation of row
    ``where`` at ``step``.
    """
    H, A, S, B = pi.shape
    R = state_ev.shape[0]
    occ = np.zeros((A, S, B))
    init = np.zeros((S, B))
    ll = np.zeros((R, B))
    acc = np.zeros((S, B))
    bnext = np.zeros((S, B))
    pos = np.full(S, -1, dtype=np.int64)
    # supports of the forward messages: states, offsets per step, values
    sup = np.empty(max(16, S), dtype=np.int64)
    val = np.empty((max(16, S), B))
    ptr = np.empty(H + 2, dtype=np.int64)
    c = np.empty(B)
    j_ = np.empty(B)
    z = np.empty(B)
    X = np.empty((max(16, S), A, B))
    beta = np.empty((max(16, S), B))
    beta_new = np.empty((max(16, S), B))
    for g in range(seg_r.shape[0]):
        r, i, jj = seg_r[g], seg_i[g], seg_j[g]
        L = jj - i
        w = weight[r]
        # ---------------- start message
        n = 0
        if known[r, i]:
            sup[0] = state[r, i]
            for b in range(B):
                val[0, b] = 1.0
            n = 1
            for b in range(B):
                c[b] = 1.0
        else:  # i == 0, a free first state
            for b in range(B):
                c[b] = 0.0
            for s in range(S):
                e = p0[s] * state_ev[r, 0, s]
                if e > 0:
                    sup[n] = s
                    for b in range(B):
                        val[n, b] = e
                        c[b] += e
                    n += 1
            if n == 0:
                return IMPOSSIBLE_STATE, r, 0, occ, init, ll
            for k in range(n):
                for b in range(B):
                    val[k, b] /= c[b]
            for b in range(B):
                ll[r, b] += np.log(c[b])
        ptr[0] = 0
        ptr[1] = n
        # ---------------- forward
        for k in range(L):
            t = i + k
            lo, hi = ptr[k], ptr[k + 1]
            start = hi
            m = 0
            acted = False
            for q in range(lo, hi):
                s = sup[q]
                for a in range(A):
                    ga = action_ev[r, t, a]
                    if ga == 0 or pi[t, a, s, 0] == 0:
                        continue
                    acted = True
                    for b in range(B):
                        j_[b] = pi[t, a, s, b] * ga * val[q, b]
                    row = a * S + s
                    for kk in range(indptr[row], indptr[row + 1]):
                        sn = indices[kk]
                        e = state_ev[r, t + 1, sn]
                        if e == 0:
                            continue
                        p = data[kk] * e
                        if pos[sn] < 0:
                            pos[sn] = m
                            sup = _grow(sup, start + m + 1)
                            sup[start + m] = sn
                            m += 1
                            for b in range(B):
                                acc[sn, b] = 0.0
                        for b in range(B):
                            acc[sn, b] += j_[b] * p
            if m == 0:
                for q in range(start, start + m):
                    pos[sup[q]] = -1
                status = IMPOSSIBLE_STATE if acted else IMPOSSIBLE_ACTION
                return status, r, t + 1 if acted else t, occ, init, ll
            val = _grow(val, start + m)
            for b in range(B):
                c[b] = 0.0
            for q in range(start, start + m):
                sn = sup[q]
                pos[sn] = -1
                for b in range(B):
                    c[b] += acc[sn, b]
            for b in range(B):
                if not c[b] > 0:
                    return UNDERFLOW, r, t + 1, occ, init, ll
            for q in range(start, start + m):
                sn = sup[q]
                for b in range(B):
                    val[q, b] = acc[sn, b] / c[b]
                    acc[sn, b] = 0.0
            for b in range(B):
                ll[r, b] += np.log(c[b])
            ptr[k + 2] = start + m
        # ---------------- backward (only over the forward supports)
        lo, hi = ptr[L], ptr[L + 1]
        beta = _grow(beta, hi - lo)
        for q in range(hi - lo):
            for b in range(B):
                beta[q, b] = 1.0
        for k in range(L - 1, -1, -1):
            t = i + k
            nlo, nhi = ptr[k + 1], ptr[k + 2]
            for q in range(nlo, nhi):
                sn = sup[q]
                e = state_ev[r, t + 1, sn]
                for b in range(B):
                    bnext[sn, b] = e * beta[q - nlo, b]
            lo, hi = ptr[k], ptr[k + 1]
            X = _grow(X, hi - lo)
            beta_new = _grow(beta_new, hi - lo)
            for b in range(B):
                z[b] = 0.0
            for q in range(lo, hi):
                s = sup[q]
                for b in range(B):
                    beta_new[q - lo, b] = 0.0
                for a in range(A):
                    ga = action_ev[r, t, a]
                    if ga == 0 or pi[t, a, s, 0] == 0:
                        for b in range(B):
                            X[q - lo, a, b] = 0.0
                        continue
                    for b in range(B):
                        j_[b] = 0.0
                    row = a * S + s
                    for kk in range(indptr[row], indptr[row + 1]):
                        p = data[kk]
                        sn = indices[kk]
                        for b in range(B):
                            j_[b] += p * bnext[sn, b]
                    for b in range(B):
                        x = j_[b] * pi[t, a, s, b] * ga
                        X[q - lo, a, b] = x
                        beta_new[q - lo, b] += x
                for b in range(B):
                    z[b] += val[q, b] * beta_new[q - lo, b]
            for q in range(nlo, nhi):
                sn = sup[q]
                for b in range(B):
                    bnext[sn, b] = 0.0
            for b in range(B):
                if not z[b] > 0:
                    return UNDERFLOW, r, t, occ, init, ll
            for q in range(lo, hi):
                s = sup[q]
                for a in range(A):
                    for b in range(B):
                        occ[a, s, b] += X[q - lo, a, b] * (val[q, b] * (w / z[b]))
            for b in range(B):
                j_[b] = 0.0
            for q in range(hi - lo):
                for b in range(B):
                    if beta_new[q, b] > j_[b]:
                        j_[b] = beta_new[q, b]
            beta = _grow(beta, hi - lo)
            for q in range(hi - lo):
                for b in range(B):
                    beta[q, b] = beta_new[q, b] / j_[b]
        if i == 0 and not known[r, 0]:
            lo, hi = ptr[0], ptr[1]
            for b in range(B):
                z[b] = 0.0
            for q in range(lo, hi):
                for b in range(B):
                    z[b] += val[q, b] * beta[q - lo, b]
            for q in range(lo, hi):
                s = sup[q]
                for b in range(B):
                    init[s, b] += w * val[q, b] * beta[q - lo, b] / z[b]
    return OK, -1, -1, occ, init, ll
