"""Compiled (numba) recursions over sparse transitions: the soft planning pass and the E-step.

numpy pays ~10 us per call, and a pass over a small MDP is hundreds of calls; these kernels fuse
each time step into loops over the non-zero transitions. One reward vector: padded rows (ELL,
``uint32`` indices, so no wrap-around test), a block of states gathered and then its
log-sum-exp taken while in L1; or, where a state's actions share their successors (grids), the
successor-union form (:func:`irl.planning.union_arrays`), which gathers each successor's value
once per state and then does every action's multiply-adds contiguously, four rows a sweep,
and, over runs of states that share their probabilities, with the probabilities as
constants (:func:`_mix`). A batch of restarts:
CSR (rows ``a*S + s``) with the batch ``B`` innermost. They are compiled on first use and
cached on disk (``cache=True``; numba falls back to compiling in memory when its cache
directory is not writable, and ``NUMBA_CACHE_DIR`` moves it).

The single-reward passes are cooperative: ``n_threads`` threads run the same call on the same
arrays (they release the GIL), each with its number ``me``, and each block of states of each
time step is computed by the one thread that claims it (:func:`_claim`) through atomic
counters in ``sync`` (zeros, :func:`sync_words` long); a thread starts a step once
every block of the previous one is finished. A block's arithmetic does not depend on which
thread runs it, so the results are the same bit for bit with any number of threads; a thread
that starts late, or is descheduled, only leaves more blocks to the others. No threading
layer is involved (nothing to break in a forked process); :mod:`irl.planning` starts the
threads.
"""

from __future__ import annotations

import os

import numpy as np
from llvmlite import ir
from numba import njit, types
from numba.core import cgutils
from numba.extending import intrinsic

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


@intrinsic
def _atomic_add(typingctx, arr, i, v):
    """``arr[i] += v`` as one atomic read-modify-write (sequentially consistent) on an
    ``int64`` array; returns the old value."""
    sig = types.int64(arr, i, v)

    def codegen(context, builder, signature, args):
        ary = context.make_array(signature.args[0])(context, builder, args[0])
        ptr = cgutils.get_item_pointer(context, builder, signature.args[0], ary, [args[1]])
        val = context.cast(builder, args[2], signature.args[2], types.int64)
        return builder.atomic_rmw("add", ptr, val, "seq_cst")

    return sig, codegen


@intrinsic
def _atomic_load(typingctx, arr, i):
    """``arr[i]`` of an ``int64`` array, read atomically (acquire: the writes made before the
    matching :func:`_atomic_add` are visible after it)."""
    sig = types.int64(arr, i)

    def codegen(context, builder, signature, args):
        ary = context.make_array(signature.args[0])(context, builder, args[0])
        ptr = cgutils.get_item_pointer(context, builder, signature.args[0], ary, [args[1]])
        return builder.load_atomic(ptr, "acquire", 8)

    return sig, codegen


#: the C library's "let another thread run" (both return an ``int``)
_YIELD = "SwitchToThread" if os.name == "nt" else "sched_yield"


@intrinsic
def _sched_yield(typingctx):
    """``sched_yield()`` (POSIX; ``SwitchToThread()`` on Windows): give the core to another
    runnable thread."""
    sig = types.int32()

    def codegen(context, builder, signature, args):
        fnty = ir.FunctionType(ir.IntType(32), [])
        return builder.call(cgutils.get_or_insert_function(builder.module, fnty, _YIELD), [])

    return sig, codegen


#: spins on a step's counters before a waiting thread yields its core
_SPINS = 256

#: ``int64`` words per cache line: each counter has a line of its own, so that a thread's
#: claims on its own run do not take the line from the thread working on the next
_LINE = 8

_LOW = (1 << 32) - 1


@_compiled()
def sync_words(steps, n_threads):  # pragma: no cover - compiled
    """Length of the ``sync`` array (zeros) of a cooperative pass of ``steps`` steps."""
    return steps * 2 * n_threads * _LINE


@_compiled(inline=True)
def _claim(sync, k, me, n, nblocks, taken):  # pragma: no cover - compiled
    """The next block of step ``k`` for thread ``me`` of ``n``, which has taken ``taken``
    blocks of it so far, or -1 when none is left (alone: block ``taken``).

    Thread ``i`` owns the ``i``-th of ``n`` equal runs of blocks and takes them from the
    front, so that it keeps its states (and their rows of the tables, in its cache) from step
    to step; once its run is done it takes blocks from the back of the others' runs. Run
    ``i``'s word counts blocks taken from its front (low 32 bits) and from its back (high 32
    bits); one atomic add both reads and bumps them, so no block is taken twice."""
    if n == 1:  # alone: no counters
        return taken if taken < nblocks else -1
    row = k * 2 * n * _LINE
    for j in range(n):
        i = me + j - n if me + j >= n else me + j
        lo = nblocks * i // n
        hi = nblocks * (i + 1) // n
        if j == 0:
            old = _atomic_add(sync, row + i * _LINE, 1)
            if lo + (old & _LOW) < hi - (old >> 32):
                return lo + (old & _LOW)
        else:
            old = _atomic_add(sync, row + i * _LINE, 1 << 32)
            if hi - 1 - (old >> 32) >= lo + (old & _LOW):
                return hi - 1 - (old >> 32)
    return -1


@_compiled(inline=True)
def _finish(sync, k, me, n):  # pragma: no cover - compiled
    """Count one block of step ``k`` as done by thread ``me`` (after its results are
    written)."""
    if n > 1:
        _atomic_add(sync, (k * 2 * n + n + me) * _LINE, 1)


@_compiled(inline=True)
def _await(sync, k, n, S):  # pragma: no cover - compiled
    """Wait until the blocks of step ``k`` over ``S`` states are done: spin a little, then
    yield (alone, its own blocks are done)."""
    if n == 1:
        return
    nblocks = _blocks(S)[1]
    spins = 0
    row = (k * 2 * n + n) * _LINE
    while True:
        done = 0
        for i in range(n):
            done += _atomic_load(sync, row + i * _LINE)
        if done >= nblocks:
            return
        spins += 1
        if spins > _SPINS:
            _sched_yield()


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
            1.0 / 3628800 + r * (1.0 / 39916800 + r * (1.0 / 479001600 + r * (1.0 / 6227020800))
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
def softmax_block(q, A, n, qs, pi, ps, p0, V, v0, log_pi, m, lt, want_log):  # pragma: no cover
    """Log-sum-exp over the actions of ``n`` states, entry ``(a, j)`` of the Q-values at
    ``q[a*qs + j]``: ``pi[a*ps + p0 + j]``, ``V[v0 + j]`` and, if ``want_log``,
    ``log_pi[a*ps + p0 + j]`` (``m, lt``: work arrays of ``n``). The exp loop has no branch,
    so LLVM vectorises it; results below the normal range (other than from ``-inf``, rare)
    are redone with libm afterwards."""
    mj = m[:n]
    tj = lt[:n]
    Vj = V[v0 : v0 + n]
    for j in range(n):
        mj[j] = q[j]
    for a in range(1, A):
        qa = q[a * qs : a * qs + n]
        for j in range(n):
            mj[j] = max(mj[j], qa[j])
    for j in range(n):
        tj[j] = 0.0
    low = 0
    for a in range(A):
        qa = q[a * qs : a * qs + n]
        pa = pi[a * ps + p0 : a * ps + p0 + n]
        for j in range(n):
            x = qa[j] - mj[j]
            tiny = x < -708.0
            low += tiny & (x > -np.inf)
            e = _exp_poly(max(x, -708.0))
            e = 0.0 if tiny else e
            pa[j] = e
            tj[j] += e
    if low:
        for j in range(n):
            tj[j] = 0.0
        for a in range(A):
            qa = q[a * qs : a * qs + n]
            pa = pi[a * ps + p0 : a * ps + p0 + n]
            for j in range(n):
                x = qa[j] - mj[j]
                if x < -708.0:
                    pa[j] = np.exp(x)
                tj[j] += pa[j]
    if want_log:
        for j in range(n):
            Vj[j] = _log_normal(tj[j])
        for a in range(A):
            qa = q[a * qs : a * qs + n]
            la = log_pi[a * ps + p0 : a * ps + p0 + n]
            for j in range(n):
                la[j] = (qa[j] - mj[j]) - Vj[j]
    for j in range(n):
        tot = tj[j]
        tj[j] = 1.0 / tot
        Vj[j] = mj[j] + _log_normal(tot)
    for a in range(A):
        pa = pi[a * ps + p0 : a * ps + p0 + n]
        for j in range(n):
            pa[j] *= tj[j]


#: states per block of the ELL passes: the block's Q-values (``A * BLOCK`` doubles) stay in
#: L1 between the gather and the log-sum-exp
BLOCK = 256


@_compiled()
def _ell_rows(idx, dat, lo, n, x, base, out):  # pragma: no cover - compiled
    """``out[j] = base[j] + sum_k dat[lo+j, k] x[idx[lo+j, k]]`` for ``j < n``: rows of an
    ELL matrix ``idx [., W]`` (``uint32``: no wrap-around test), ``dat [., W]`` (padding
    weight 0); two accumulators, so that two loads are in flight."""
    W = idx.shape[1]
    ib = idx[lo : lo + n]
    db = dat[lo : lo + n]
    for j in range(n):
        u = base[j]
        v = 0.0
        for h in range(W // 2):
            u += db[j, 2 * h] * x[ib[j, 2 * h]]
            v += db[j, 2 * h + 1] * x[ib[j, 2 * h + 1]]
        if W % 2:
            u += db[j, W - 1] * x[ib[j, W - 1]]
        out[j] = u + v


@_compiled()
def _q_block(idx, dat, base, Vn, last, S, s0, n, nb, q):  # pragma: no cover - compiled
    """Q-values of states ``s0 .. s0+n`` into ``q[a*nb + j]``: ``base + T V_{t+1}`` (rows
    ``a*S + s`` of the ELL transitions), only ``base`` at the last step."""
    A = base.shape[0] // S
    for a in range(A):
        ba = base[a * S + s0 : a * S + s0 + n]
        qa = q[a * nb : a * nb + n]
        if last:
            qa[:] = ba
        else:  # V is finite: every state has an applicable action
            _ell_rows(idx, dat, a * S + s0, n, Vn, ba, qa)


@_compiled(inline=True)
def _blocks(S):  # pragma: no cover - compiled
    """States per block and blocks per step of the ELL passes over ``S`` states."""
    nb = min(S, BLOCK)
    return nb, (S + nb - 1) // nb


@_compiled(inline=True)
def _dims(V, base):  # pragma: no cover - compiled
    """``H``, ``S``, ``A`` and the states per block of a pass with values ``V [H+1, S]``
    and masked rewards ``base [A*S]``."""
    S = V.shape[1]
    return V.shape[0] - 1, S, base.shape[0] // S, _blocks(S)[0]


@_compiled(inline=True)
def _take(sync, k, me, n_threads, S, taken):  # pragma: no cover - compiled
    """The first state and the size of the next block of step ``k`` for thread ``me``
    (:func:`_claim`); size 0 when none is left."""
    nb, nblocks = _blocks(S)
    b = _claim(sync, k, me, n_threads, nblocks, taken)
    return (b * nb, min(nb, S - b * nb)) if b >= 0 else (0, 0)


@_compiled()
def _masked(r, applicable):  # pragma: no cover - compiled
    """The rewards, ``-inf`` where inapplicable."""
    base = np.empty(r.shape[0])
    for i in range(r.shape[0]):
        base[i] = r[i] if applicable[i] else -np.inf
    return base


@_compiled()
def soft_backward_ell(idx, dat, r, applicable, pi, log_pi, V, want_log):  # pragma: no cover
    """:func:`soft_backward` for one reward vector ``r [A*S]`` (``applicable [A*S]``), the
    transitions in padded-row (ELL) form ``idx [A*S, W]`` (``uint32``), ``dat [A*S, W]``
    (rows ``a*S + s``, padding weight 0). Fills ``pi [H, A*S]``, ``log_pi`` (``[H, A*S]`` if
    ``want_log``) and ``V [H+1, S]``. One thread (:func:`_backward_ell` for more)."""
    H = V.shape[0] - 1
    V[H] = 0.0
    _backward_ell(idx, dat, _masked(r, applicable), pi, log_pi, V, want_log, True,
                  np.zeros(sync_words(H, 1), dtype=np.int64), 0, 1)  # fmt: skip


@_compiled(inline=True)
def _block_softmax(q, n, nb, pi, log_pi, V, t, s0, m, lt, scratch, want_log, store):  # noqa
    """The log-sum-exp of one block's Q-values ``q [A*nb]`` (states ``s0 .. s0+n``) at step
    ``t`` of a backward pass: into ``pi[t]`` (and ``log_pi[t]`` if ``want_log``) and
    ``V[t]``, or with ``store`` false into ``V[t]`` only (``scratch [A*nb]`` takes the
    policy)."""
    A, S = q.shape[0] // nb, V.shape[1]
    if store:
        lp = log_pi[t] if want_log else q
        softmax_block(q, A, n, nb, pi[t], S, s0, V[t], s0, lp, m, lt, want_log)
    else:
        softmax_block(q, A, n, nb, scratch, nb, 0, V[t], s0, q, m, lt, False)


@_compiled()
def _backward_ell(idx, dat, base, pi, log_pi, V, want_log, store, sync, me, n_threads):  # noqa
    """The recursion of :func:`soft_backward_ell` from the masked rewards ``base`` and
    ``V[H] = 0``, cooperative (module docstring; ``H`` steps): each block of states is
    gathered, then its log-sum-exp taken while its Q-values are in L1. With ``store`` false,
    ``pi`` is not written (give ``[0, A*S]``) and only ``V`` is kept."""
    H, S, A, nb = _dims(V, base)
    q = np.empty(A * nb)
    m = np.empty(nb)
    lt = np.empty(nb)
    scratch = np.empty(0 if store else A * nb)
    for t in range(H - 1, -1, -1):
        k = H - 1 - t
        for taken in range(S + 1):
            s0, n = _take(sync, k, me, n_threads, S, taken)
            if n == 0:
                break
            _q_block(idx, dat, base, V[t + 1], t == H - 1, S, s0, n, nb, q)
            _block_softmax(q, n, nb, pi, log_pi, V, t, s0, m, lt, scratch, want_log, store)
            _finish(sync, k, me, n_threads)
        _await(sync, k, n_threads, S)


@_compiled()
def soft_pass_ell(idx, dat, idx_t, dat_t, r, applicable, d0, V):  # pragma: no cover
    """One soft backward pass and one forward pass without storing the ``[H, A*S]`` policy:
    the backward keeps only ``V [H+1, S]`` (filled here); the forward rebuilds each step's
    policy ``pi_t = exp(r + T V_{t+1} - V_t)`` block by block, then gathers the next state
    distribution over ``T^T`` (``idx_t, dat_t [S, W]``, columns ``a*S + s``). Returns the
    occupancy ``[A*S]`` (what :func:`soft_backward_ell` then :func:`forward_ell` give). One
    thread (:func:`_backward_ell` with ``store`` false, then :func:`_rebuilt_forward`, for
    more)."""
    H = V.shape[0] - 1
    AS = r.shape[0]
    base = _masked(r, applicable)
    V[H] = 0.0
    _backward_ell(idx, dat, base, np.empty((0, AS)), np.empty((0, AS)), V, False, False,
                  np.zeros(sync_words(H, 1), dtype=np.int64), 0, 1)  # fmt: skip
    occ = np.zeros(AS)
    _rebuilt_forward(idx, dat, idx_t, dat_t, base, V, d0.copy(), np.empty((2, AS)), occ,
                     np.zeros(sync_words(H, 1), dtype=np.int64), 0, 1)  # fmt: skip
    return occ


@_compiled()
def _occupy(q, nb, vb, db, x, x0, xs, occ, S, s0, n):  # pragma: no cover - compiled
    """The rebuilt policy's share of a block: ``x[x0 + a*xs + j] = exp(q[a*nb + j] - vb[j])
    db[j]`` (``pi_t = exp(Q_t - V_t)`` times ``d_t``), added to ``occ[a*S + s0 + j]``;
    branch-free as in :func:`softmax_block`, results below the normal range redone with
    libm."""
    A = occ.shape[0] // S
    for a in range(A):
        low = 0
        qa = q[a * nb : a * nb + n]
        xa = x[x0 + a * xs : x0 + a * xs + n]
        oa = occ[a * S + s0 : a * S + s0 + n]
        for j in range(n):
            y = qa[j] - vb[j]
            tiny = y < -708.0
            low += tiny & (y > -np.inf)
            e = _exp_poly(max(y, -708.0))
            e = (0.0 if tiny else e) * db[j]
            xa[j] = e
            oa[j] += e
        if low:
            for j in range(n):
                y = qa[j] - vb[j]
                if y < -708.0:
                    oa[j] -= xa[j]
                    xa[j] = np.exp(y) * db[j]
                    oa[j] += xa[j]


@_compiled()
def _rebuilt_forward(idx, dat, idx_t, dat_t, base, V, d, xs, occ, sync, me, n_threads):  # noqa
    """The forward pass of :func:`soft_pass_ell`, cooperative (``H`` steps): at step ``t``
    a block first gathers its states' ``d_t`` (``d [S]``, holding ``d_0``) from the previous
    step's ``x_{t-1}(a, s) = pi_{t-1}(a|s) d_{t-1}(s)``, then rebuilds its policy and adds
    ``x_t`` (``xs [2, A*S]``, by the parity of ``t``) to ``occ [A*S]`` (zeros)."""
    H, S, A, nb = _dims(V, base)
    q = np.empty(A * nb)
    zero = np.zeros(nb)
    for t in range(H):
        Vt = V[t]
        x = xs[t % 2]
        for taken in range(S + 1):
            s0, n = _take(sync, t, me, n_threads, S, taken)
            if n == 0:
                break
            db = d[s0 : s0 + n]
            if t > 0:
                _ell_rows(idx_t, dat_t, s0, n, xs[(t - 1) % 2], zero, db)
            _q_block(idx, dat, base, V[t + 1], t == H - 1, S, s0, n, nb, q)
            _occupy(q, nb, Vt[s0 : s0 + n], db, x, s0, S, occ, S, s0, n)
            _finish(sync, t, me, n_threads)
        _await(sync, t, n_threads, S)


@_compiled()
def forward_ell(idx_t, dat_t, pi, d0):  # pragma: no cover - compiled
    """:func:`forward_occupancy` ``[A*S]`` for one policy ``pi [H, A*S]`` from ``d0 [S]``,
    with the transposed transitions in ELL form ``idx_t, dat_t [S, W]`` (rows ``s'``,
    columns ``a*S + s``): each next state gathers from its predecessors, instead of a
    scatter. One thread (:func:`_forward_ell` for more)."""
    H, AS = pi.shape
    occ = np.zeros(AS)
    sync = np.zeros(sync_words(H, 1), dtype=np.int64)
    _forward_ell(idx_t, dat_t, pi, d0.reshape(1, -1).copy(), np.empty((2, AS)), occ, sync, 0, 1)
    return occ


@_compiled()
def _forward_ell(idx_t, dat_t, pi, dt, xs, occ, sync, me, n_threads):  # pragma: no cover
    """The recursion of :func:`forward_ell` from ``dt[0]``, cooperative (``H`` steps): at
    step ``t`` a block gathers its states' ``d_t`` into ``dt [H, S]`` (or, keeping only the
    current step's, into ``dt [1, S]``) from the previous step's ``x_{t-1}(a, s) =
    pi_{t-1}(a|s) d_{t-1}(s)``, then adds ``x_t`` (``xs [2, A*S]``, by the parity of ``t``)
    to the occupancy ``occ [A*S]`` (zeros)."""
    H, AS = pi.shape
    S = dt.shape[1]
    rows = dt.shape[0]
    A = AS // S
    nb = _blocks(S)[0]
    zero = np.zeros(nb)
    for t in range(H):
        pt = pi[t]
        x = xs[t % 2]
        for taken in range(S + 1):
            s0, n = _take(sync, t, me, n_threads, S, taken)
            if n == 0:
                break
            db = dt[t % rows, s0 : s0 + n]
            if t > 0:
                _ell_rows(idx_t, dat_t, s0, n, xs[(t - 1) % 2], zero, db)
            for a in range(A):
                pa = pt[a * S + s0 : a * S + s0 + n]
                xa = x[a * S + s0 : a * S + s0 + n]
                oa = occ[a * S + s0 : a * S + s0 + n]
                for j in range(n):
                    v = pa[j] * db[j]
                    xa[j] = v
                    oa[j] += v
            _finish(sync, t, me, n_threads)
        _await(sync, t, n_threads, S)


@_compiled(inline=True)
def _add_products4(acc, p0, p1, p2, p3, x0, x1, x2, x3):  # pragma: no cover - compiled
    """``acc[j] += p0[j] x0[j]``, then ``+= p1[j] x1[j]`` and so on: four rows in one sweep
    of ``acc`` (loaded and stored once, not four times), the same multiply-adds in the same
    order as one row at a time, so the same round-off."""
    for j in range(acc.shape[0]):
        acc[j] = (((acc[j] + p0[j] * x0[j]) + p1[j] * x1[j]) + p2[j] * x2[j]) + p3[j] * x3[j]


@_compiled(inline=True)
def _add_scaled4(acc, p0, p1, p2, p3, x0, x1, x2, x3):  # pragma: no cover - compiled
    """:func:`_add_products4` with one probability per row (scalars ``p0 .. p3``)."""
    for j in range(acc.shape[0]):
        acc[j] = (((acc[j] + p0 * x0[j]) + p1 * x1[j]) + p2 * x2[j]) + p3 * x3[j]


@_compiled(inline=True)
def _tile4(o0, o1, o2, o3, i0, i1, i2, i3, x0, x1, x2, x3, C):  # pragma: no cover - compiled
    """``o_i[j] = i_i[j] + C[i, 0] x0[j] + ... + C[i, 3] x3[j]`` for ``i < 4``, added in that
    order (:func:`_add_scaled4` on four outputs at once: each ``x`` row loaded once, not
    four times); ``C`` a ``4 x 4`` view (``i_i`` may be ``o_i``)."""
    c00, c01, c02, c03 = C[0, 0], C[0, 1], C[0, 2], C[0, 3]
    c10, c11, c12, c13 = C[1, 0], C[1, 1], C[1, 2], C[1, 3]
    c20, c21, c22, c23 = C[2, 0], C[2, 1], C[2, 2], C[2, 3]
    c30, c31, c32, c33 = C[3, 0], C[3, 1], C[3, 2], C[3, 3]
    for j in range(o0.shape[0]):
        y0, y1, y2, y3 = x0[j], x1[j], x2[j], x3[j]
        o0[j] = (((i0[j] + c00 * y0) + c01 * y1) + c02 * y2) + c03 * y3
        o1[j] = (((i1[j] + c10 * y0) + c11 * y1) + c12 * y2) + c13 * y3
        o2[j] = (((i2[j] + c20 * y0) + c21 * y1) + c22 * y2) + c23 * y3
        o3[j] = (((i3[j] + c30 * y0) + c31 * y1) + c32 * y2) + c33 * y3


@_compiled(inline=True)
def _mix(out, o0, inp, C, lo, hi):  # pragma: no cover - compiled
    """``out[i, o0 + j] += sum_m C[i, m] inp[m, j]`` for ``lo <= j < hi``, every ``i``, ``m``
    ascending (one multiply-add each, so the round-off of one row at a time): four outputs
    from four inputs a sweep (:func:`_tile4`), then the leftovers."""
    I, M = C.shape
    for i in range(0, I - I % 4, 4):
        r0, r1 = out[i, o0 + lo : o0 + hi], out[i + 1, o0 + lo : o0 + hi]
        r2, r3 = out[i + 2, o0 + lo : o0 + hi], out[i + 3, o0 + lo : o0 + hi]
        for m in range(0, M - M % 4, 4):
            _tile4(r0, r1, r2, r3, r0, r1, r2, r3, inp[m, lo:hi], inp[m + 1, lo:hi],
                   inp[m + 2, lo:hi], inp[m + 3, lo:hi], C[i : i + 4, m : m + 4])  # fmt: skip
    for i in range(I):
        ri = out[i, o0 + lo : o0 + hi]
        swept = M - M % 4 if i < I - I % 4 else 0  # the inputs the sweeps above took
        for m in range(swept, M - M % 4, 4):
            _add_scaled4(ri, C[i, m], C[i, m + 1], C[i, m + 2], C[i, m + 3], inp[m, lo:hi],
                         inp[m + 1, lo:hi], inp[m + 2, lo:hi], inp[m + 3, lo:hi])  # fmt: skip
        for m in range(M - M % 4, M):
            c = C[i, m]
            xm = inp[m, lo:hi]
            for j in range(hi - lo):
                ri[j] += c * xm[j]


@_compiled(inline=True)
def _first_run(starts, s0):  # pragma: no cover - compiled
    """The run of states (``starts [R+1]``, ascending, from 0 to ``S``) holding state ``s0``."""
    return np.searchsorted(starts, s0, side="right") - 1


@_compiled()
def _q_union(uidx, uP, runs, base, Vn, last, S, s0, n, nb, q, g):  # pragma: no cover
    """:func:`_q_block` from the successor-union form (:func:`irl.planning.union_arrays`):
    ``V_{t+1}`` is gathered once per successor of each state (``uidx [Wu, S]`` into ``g [Wu,
    nb]``), then every action's Q-value is ``base + sum_k uP[a, k] g[k]``, contiguous
    multiply-adds over the block's states (no gather per action), four successors a sweep.
    With ``runs = (starts, pattern, patterns)`` (not empty), the block is taken run by run of
    states sharing their probabilities ``patterns[pattern[r]]`` ``[A, Wu]``: the same
    multiply-adds with the probabilities as constants, ``uP`` not read."""
    A, Wu = uP.shape[0], uP.shape[1]
    for a in range(A):
        ba = base[a * S + s0 : a * S + s0 + n]
        qa = q[a * nb : a * nb + n]
        for j in range(n):
            qa[j] = ba[j]
    if last:
        return
    for k in range(Wu):
        ik = uidx[k, s0 : s0 + n]
        gk = g[k, :n]
        for j in range(n):
            gk[j] = Vn[ik[j]]
    starts, pattern, patterns = runs
    if starts.shape[0] == 0:
        for a in range(A):
            qa = q[a * nb : a * nb + n]
            for k in range(0, Wu - Wu % 4, 4):
                _add_products4(qa, uP[a, k, s0 : s0 + n], uP[a, k + 1, s0 : s0 + n],
                               uP[a, k + 2, s0 : s0 + n], uP[a, k + 3, s0 : s0 + n],
                               g[k, :n], g[k + 1, :n], g[k + 2, :n], g[k + 3, :n])  # fmt: skip
            for k in range(Wu - Wu % 4, Wu):
                pk = uP[a, k, s0 : s0 + n]
                gk = g[k, :n]
                for j in range(n):
                    qa[j] += pk[j] * gk[j]
        return
    q2 = q.reshape(A, nb)
    r = _first_run(starts, s0)
    lo = 0
    while lo < n:
        hi = min(starts[r + 1] - s0, n)
        _mix(q2, 0, g, patterns[pattern[r]], lo, hi)
        lo = hi
        r += 1


@_compiled()
def _backward_union(uidx, uP, runs, base, pi, log_pi, V, want_log, store, sync, me, n_threads):  # noqa
    """:func:`_backward_ell` on the successor-union form, cooperative (``runs``:
    :func:`_q_union`)."""
    H, S, A, nb = _dims(V, base)
    q = np.empty(A * nb)
    g = np.empty((uP.shape[1], nb))
    m = np.empty(nb)
    lt = np.empty(nb)
    scratch = np.empty(0 if store else A * nb)
    for t in range(H - 1, -1, -1):
        k = H - 1 - t
        for taken in range(S + 1):
            s0, n = _take(sync, k, me, n_threads, S, taken)
            if n == 0:
                break
            _q_union(uidx, uP, runs, base, V[t + 1], t == H - 1, S, s0, n, nb, q, g)
            _block_softmax(q, n, nb, pi, log_pi, V, t, s0, m, lt, scratch, want_log, store)
            _finish(sync, k, me, n_threads)
        _await(sync, k, n_threads, S)


@_compiled()
def _sends(uP, runs, x, S, s0, n, nb, cn):  # pragma: no cover - compiled
    """What each state of the block sends to its ``k``-th successor, ``cn[k*S + s0 + j] =
    sum_a x[a*nb + j] uP[a, k, s0 + j]``, four actions a sweep; run by run with ``runs``
    (:func:`_q_union`)."""
    A, Wu = uP.shape[0], uP.shape[1]
    for k in range(Wu):
        ck = cn[k * S + s0 : k * S + s0 + n]
        for j in range(n):
            ck[j] = 0.0
    starts, pattern, patterns = runs
    if starts.shape[0] == 0:
        for k in range(Wu):
            ck = cn[k * S + s0 : k * S + s0 + n]
            for a in range(0, A - A % 4, 4):
                _add_products4(ck, uP[a, k, s0 : s0 + n], uP[a + 1, k, s0 : s0 + n],
                               uP[a + 2, k, s0 : s0 + n], uP[a + 3, k, s0 : s0 + n],
                               x[a * nb : a * nb + n], x[(a + 1) * nb : (a + 1) * nb + n],
                               x[(a + 2) * nb : (a + 2) * nb + n],
                               x[(a + 3) * nb : (a + 3) * nb + n])  # fmt: skip
            for a in range(A - A % 4, A):
                pk = uP[a, k, s0 : s0 + n]
                xa = x[a * nb : a * nb + n]
                for j in range(n):
                    ck[j] += pk[j] * xa[j]
        return
    c2 = cn[: Wu * S].reshape(Wu, S)
    x2 = x.reshape(A, nb)
    r = _first_run(starts, s0)
    lo = 0
    while lo < n:
        hi = min(starts[r + 1] - s0, n)
        _mix(c2, s0, x2, patterns[pattern[r]].T, lo, hi)
        lo = hi
        r += 1


@_compiled(inline=True)
def _receive(tidx, cp, s0, n, db):  # pragma: no cover - compiled
    """``db[j] = sum_h cp[tidx[h, s0 + j]]``: what the block's states receive from their
    predecessors (the previous step's ``c``), four predecessors a sweep of ``db``."""
    Wt = tidx.shape[0]
    for j in range(n):
        db[j] = 0.0
    for h in range(0, Wt - Wt % 4, 4):
        i0, i1 = tidx[h, s0 : s0 + n], tidx[h + 1, s0 : s0 + n]
        i2, i3 = tidx[h + 2, s0 : s0 + n], tidx[h + 3, s0 : s0 + n]
        for j in range(n):
            db[j] = (((db[j] + cp[i0[j]]) + cp[i1[j]]) + cp[i2[j]]) + cp[i3[j]]
    for h in range(Wt - Wt % 4, Wt):
        ih = tidx[h, s0 : s0 + n]
        for j in range(n):
            db[j] += cp[ih[j]]


@_compiled()
def _forward_union(uP, runs, tidx, pi, dt, c, occ, sync, me, n_threads):  # pragma: no cover
    """:func:`_forward_ell` on the successor-union form, cooperative (``H`` steps): a block
    gathers its states' ``d_t`` from the previous step's ``c_{t-1}`` (``tidx [Wt, S]``:
    each state's entries of ``c``, padded with the zero slot ``Wu*S``), adds ``x_t(a, s) =
    pi_t(a|s) d_t(s)`` to ``occ`` and, but at the last step, stores ``c_t(k, s) = sum_a
    x_t(a, s) uP[a, k, s]`` (``c [2, Wu*S + 1]``, zeros, by the parity of ``t``), what state
    ``s`` sends to its ``k``-th successor (:func:`_sends`)."""
    H, AS = pi.shape
    A, Wu, S = uP.shape
    rows = dt.shape[0]
    nb = _blocks(S)[0]
    x = np.empty(A * nb)
    for t in range(H):
        pt = pi[t]
        cn = c[t % 2]
        cp = c[(t - 1) % 2]
        for taken in range(S + 1):
            s0, n = _take(sync, t, me, n_threads, S, taken)
            if n == 0:
                break
            db = dt[t % rows, s0 : s0 + n]
            if t > 0:
                _receive(tidx, cp, s0, n, db)
            for a in range(A):
                pa = pt[a * S + s0 : a * S + s0 + n]
                xa = x[a * nb : a * nb + n]
                oa = occ[a * S + s0 : a * S + s0 + n]
                for j in range(n):
                    v = pa[j] * db[j]
                    xa[j] = v
                    oa[j] += v
            if t < H - 1:
                _sends(uP, runs, x, S, s0, n, nb, cn)
            _finish(sync, t, me, n_threads)
        _await(sync, t, n_threads, S)


@_compiled()
def _rebuilt_union(uidx, uP, runs, tidx, base, V, d, c, occ, sync, me, n_threads):  # noqa
    """:func:`_rebuilt_forward` on the successor-union form, cooperative (``H`` steps): a
    block receives its states' ``d_t`` (``d [S]``, holding ``d_0``) from the previous step's
    ``c`` (:func:`_receive`), rebuilds its policy ``exp(Q_t - V_t)`` (:func:`_q_union`),
    adds ``x_t`` to ``occ`` and, but at the last step, stores what it sends (:func:`_sends`;
    ``c [2, Wu*S + 1]``, zeros, by the parity of ``t``)."""
    H, S, A, nb = _dims(V, base)
    q = np.empty(A * nb)
    g = np.empty((uP.shape[1], nb))
    x = np.empty(A * nb)
    for t in range(H):
        Vt = V[t]
        for taken in range(S + 1):
            s0, n = _take(sync, t, me, n_threads, S, taken)
            if n == 0:
                break
            db = d[s0 : s0 + n]
            if t > 0:
                _receive(tidx, c[(t - 1) % 2], s0, n, db)
            _q_union(uidx, uP, runs, base, V[t + 1], t == H - 1, S, s0, n, nb, q, g)
            _occupy(q, nb, Vt[s0 : s0 + n], db, x, 0, nb, occ, S, s0, n)
            if t < H - 1:
                _sends(uP, runs, x, S, s0, n, nb, c[t % 2])
            _finish(sync, t, me, n_threads)
        _await(sync, t, n_threads, S)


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
        pt = pi[t].reshape(A * SB)
        softmax_block(qf, A, SB, SB, pt, SB, 0, V[t], 0, lp, m, tot, want_log)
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



@_compiled()
def _dual_work(S, AS, H, K):  # pragma: no cover - compiled
    """Work arrays of :func:`_dual_value`: ``pi [H, AS]``, ``V [H+1, S]``, ``r [AS]``,
    ``xs [2, AS]``, ``occ [AS]``, ``dt [H, S]``, ``G [AS, K]``, ``m_next, m_t [S, K]``,
    ``sync`` (:func:`sync_words`)."""
    return (np.empty((H, AS)), np.empty((H + 1, S)), np.empty(AS), np.empty((2, AS)),
            np.empty(AS), np.empty((H, S)), np.empty((AS, K)), np.empty((S, K)),
            np.empty((S, K)), np.zeros(sync_words(H, 1), dtype=np.int64))  # fmt: skip


@_compiled()
def _dual_value(idx, dat, idx_t, dat_t, F, applicable, w, q0, work, mu):  # pragma: no cover
    """``q0 . V_0`` for weights ``w [K]`` (returned) and the soft policy's feature counts from
    ``q0 [S]`` into ``mu [K]``: :func:`soft_backward_ell`, then :func:`forward_ell`, keeping
    the policy and the state distributions ``d_t`` in ``work`` for :func:`_dual_jacobian`."""
    pi, V, r, xs, occ, dt, sync = work[0], work[1], work[2], work[3], work[4], work[5], work[9]
    H, AS = pi.shape
    S = V.shape[1]
    K = F.shape[1]
    for i in range(AS):
        u = 0.0
        for k in range(K):
            u += F[i, k] * w[k]
        r[i] = u if applicable[i] else -np.inf
    V[H] = 0.0
    _backward_ell(idx, dat, r, pi, pi[:0], V, False, True, sync, 0, 1)  # alone: sync unused
    value = 0.0
    for s in range(S):
        value += q0[s] * V[0, s]
        dt[0, s] = q0[s]
    occ[:] = 0.0
    _forward_ell(idx_t, dat_t, pi, dt, xs, occ, sync, 0, 1)
    mu[:] = 0.0
    for i in range(AS):
        for k in range(K):
            mu[k] += occ[i] * F[i, k]
    return value


@_compiled()
def _dual_jacobian(idx, dat, F, work, jac):  # pragma: no cover - compiled
    """``d mu / d w`` ``[K, K]`` into ``jac`` for the policy of the last :func:`_dual_value`:
    ``sum_t E[psi_t psi_t^T]`` with ``psi_t = G_t(s_t, a_t) - m_t(s_t)``, where ``G_t(s, a) =
    phi(s, a) + E[m_{t+1}(s')]`` are the expected features from ``(s, a)`` on and ``m_t(s) =
    sum_a pi_t(a|s) G_t(s, a)`` (``psi_t`` is the score of ``log pi_t(a_t|s_t)``)."""
    pi, dt, G, m_next, m_t = work[0], work[5], work[6], work[7], work[8]
    H, AS = pi.shape
    S = dt.shape[1]
    A = AS // S
    K = F.shape[1]
    Wd = idx.shape[1]
    jac[:] = 0.0
    for t in range(H - 1, -1, -1):
        pt = pi[t]
        m_t[:] = 0.0
        for a in range(A):
            for s in range(S):
                i = a * S + s
                for k in range(K):
                    G[i, k] = F[i, k]
                if t < H - 1:
                    for h in range(Wd):
                        p = dat[i, h]
                        sn = idx[i, h]
                        for k in range(K):
                            G[i, k] += p * m_next[sn, k]
                for k in range(K):
                    m_t[s, k] += pt[i] * G[i, k]
        for a in range(A):
            for s in range(S):
                i = a * S + s
                c = pt[i] * dt[t, s]
                if c == 0.0:
                    continue
                for k in range(K):
                    G[i, k] -= m_t[s, k]
                for k in range(K):
                    ck = c * G[i, k]
                    for l in range(k + 1):
                        jac[k, l] += ck * G[i, l]
        for s in range(S):
            for k in range(K):
                m_next[s, k] = m_t[s, k]
    for k in range(K):
        for l in range(k):
            jac[l, k] = jac[k, l]


@_compiled()
def soft_dual_ell(idx, dat, idx_t, dat_t, F, applicable, W, q0, H, hess):  # pragma: no cover
    """The MaxEnt dual's terms for a batch of weights ``W [B, K]``, restart by restart over
    the ELL transitions (``idx, dat [A*S, W]``; ``idx_t, dat_t [S, W]`` of ``T^T``), features
    ``F [A*S, K]``, starts ``q0 [S, B]``: ``value [B]`` (``q0 . V_0``), the feature counts
    ``mu [B, K]`` and, if ``hess``, ``d mu / d w`` ``[B, K, K]`` (:func:`_dual_jacobian`)."""
    AS, K = F.shape
    S = q0.shape[0]
    B = W.shape[0]
    work = _dual_work(S, AS, H, K)
    value = np.empty(B)
    mu = np.empty((B, K))
    jac = np.empty((B if hess else 0, K, K))
    q = np.empty(S)
    for b in range(B):
        for s in range(S):
            q[s] = q0[s, b]
        value[b] = _dual_value(idx, dat, idx_t, dat_t, F, applicable, W[b], q, work, mu[b])
        if hess:
            _dual_jacobian(idx, dat, F, work, jac[b])
    return value, mu, jac


@_compiled()
def _dual_terms_one(idx, dat, idx_t, dat_t, F, applicable, w, q, target, l2, work, g):  # noqa
    """The dual ``f = q . V_0 - w . target + l2/2 |w|^2`` (returned) and its gradient ``g``."""
    f = _dual_value(idx, dat, idx_t, dat_t, F, applicable, w, q, work, g)
    for k in range(w.shape[0]):
        f += w[k] * (0.5 * l2 * w[k] - target[k])
        g[k] += l2 * w[k] - target[k]
    return f


@_compiled()
def _projected_max(w, g, bound):  # pragma: no cover - compiled
    """``max_k |clip(w - g, -bound, bound) - w|`` (L-BFGS-B's measure of optimality)."""
    out = 0.0
    for k in range(w.shape[0]):
        out = max(out, abs(min(max(w[k] - g[k], -bound), bound) - w[k]))
    return out


@_compiled()
def newton_dual_ell(idx, dat, idx_t, dat_t, F, applicable, W0, target, q0, H, l2, tol,
                    bound, maxiter, halvings):  # fmt: skip  # pragma: no cover - compiled
    """Projected Newton (Bertsekas 1982) on each restart's MaxEnt dual, from ``W0 [B, K]``
    (inside the box ``|w_k| <= bound``) to the counts ``target [B, K]`` from ``q0 [S, B]``.
    Weights on the box whose gradient points out are held; the others take the Newton step
    of the reduced Hessian on its range (a null direction, e.g. a feature whose total is the
    same on every trajectory, has no gradient when the counts are attainable), projected onto
    the box and halved until the Armijo condition holds along that arc, or, where ``f``
    changes by no more than its round-off, the projected gradient shrinks. Returns ``W``,
    ``done [B]`` (projected gradient at most ``tol``: L-BFGS-B's ``gtol``), iterations and
    evaluations ``[B]``. A restart whose gradient has a component off the Hessian's range,
    or whose step finds no decrease, stops with ``done`` false."""
    AS, K = F.shape
    S = q0.shape[0]
    B = W0.shape[0]
    work = _dual_work(S, AS, H, K)
    W = W0.copy()
    done = np.zeros(B, dtype=np.bool_)
    nit = np.zeros(B, dtype=np.int64)
    nfev = np.zeros(B, dtype=np.int64)
    q = np.empty(S)
    g = np.empty(K)
    gt = np.empty(K)
    wt = np.empty(K)
    step = np.empty(K)
    jac = np.empty((K, K))
    Hr = np.empty((K, K))
    held = np.empty(K, dtype=np.bool_)
    for b in range(B):
        for s in range(S):
            q[s] = q0[s, b]
        w, mu = W[b], target[b]
        f = _dual_terms_one(idx, dat, idx_t, dat_t, F, applicable, w, q, mu, l2, work, g)
        nfev[b] = 1
        pg = _projected_max(w, g, bound)
        while pg > tol and nit[b] < maxiter:
            nit[b] += 1
            _dual_jacobian(idx, dat, F, work, jac)  # at w: the last evaluation's policy
            for k in range(K):
                held[k] = (w[k] <= -bound and g[k] > 0) or (w[k] >= bound and g[k] < 0)
            for k in range(K):
                for j in range(K):
                    Hr[k, j] = 0.0 if held[k] or held[j] else jac[k, j] + (l2 if k == j else 0.0)
                if held[k]:
                    Hr[k, k] = 1.0
            if not np.all(np.isfinite(Hr)):
                break
            lam, vec = np.linalg.eigh(Hr)  # ascending
            if not lam[K - 1] > 0:
                break
            ok = True
            step[:] = 0.0
            for j in range(K):
                c = 0.0
                for k in range(K):
                    if not held[k]:
                        c += vec[k, j] * g[k]
                if lam[j] > 1e-12 * lam[K - 1]:
                    for k in range(K):
                        step[k] += vec[k, j] * (c / lam[j])
                elif abs(c) > tol:
                    ok = False
            if not ok:
                break
            alpha = 1.0
            accepted = False
            for _ in range(halvings):
                decrease = 0.0
                for k in range(K):
                    wt[k] = min(max(w[k] - alpha * step[k], -bound), bound)
                    decrease += g[k] * (wt[k] - w[k])
                ft = _dual_terms_one(idx, dat, idx_t, dat_t, F, applicable, wt, q, mu, l2,
                                     work, gt)  # fmt: skip
                nfev[b] += 1
                pgt = _projected_max(wt, gt, bound)
                if ft <= f + 1e-4 * decrease or (ft <= f + 1e-13 * (1 + abs(f)) and pgt < pg):
                    accepted = True
                    break
                alpha *= 0.5
            if not accepted:  # the work arrays now hold the last trial's policy
                break
            w[:] = wt
            g[:] = gt
            f, pg = ft, pgt
        done[b] = pg <= tol
    return W, done, nit, nfev
