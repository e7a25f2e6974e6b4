"""The whole extension of one packed row in compiled code: k_RK RK4 steps under the control law.

For a planar chaser whose arm moves in the plane. Rows are packed states [θ (n), v (nv =
3 + n: vx, vy, ω, θ̇), ψ]. Each row is integrated on its own, start to end, by the 2D
articulated-body kernel (:mod:`ffplan.dynamics._aba_planar`), so a row's result depends on that
row alone: the same on one thread or several, in any batch. RK4 is eq. 17's classical scheme
with the stage points x + c·h·k and the combination x + h/6·(k1 + 2·(k2 + k3) + k4), in the
order of :mod:`ffplan.dynamics._rk4_kernel`.
"""

from __future__ import annotations

import math

import numpy as np
from numba import prange, types
from numba.extending import overload

from ffplan._jit import cached_njit
from ffplan.dynamics import _aba_chain, _aba_planar

NVB = 3  # the planar root's velocity coordinates (vx, vy, ω)
LANES = 8  # rows integrated in lock step by the two-link kernel
# offsets of the lane blocks in the kernel's one scratch array (constant: the compiler sees
# that the blocks do not overlap)
XS, XT, KS, TQ, CS, HB, DB = 0, 8 * LANES, 16 * LANES, 48 * LANES, 50 * LANES, 54 * LANES, \
    55 * LANES


def _aba(theta, v, tau, acc, bodies, ws):  # pragma: no cover - compiled via the overload
    """The planar ABA of the bodies: unrolled when ``ws`` is None, else the general one."""


@overload(_aba, inline="always")
def _aba_overload(theta, v, tau, acc, bodies, ws):  # noqa: D103
    if isinstance(ws, types.NoneType):  # chosen when compiling: no branch per call
        def chain(theta, v, tau, acc, bodies, ws):
            _aba_chain.aba(theta, v, tau, acc, bodies[2], bodies[3])
        return chain

    def general(theta, v, tau, acc, bodies, ws):
        _aba_planar.aba(theta, v, tau, acc, bodies[0], bodies[1], bodies[2], bodies[3], ws)
    return general


@cached_njit(boundscheck=False, error_model="numpy", inline="always")
def _derivative(xt, k, b, tau_bang, damp, bang, n, nv, tau, acc, bodies, ws):
    """d/dt of the packed row ``xt`` into ``k``: [θ̇, a (ABA), ψ̇ = ω].

    ``ws`` None: the bodies are a base and two revolute links in series, for the unrolled
    kernel of :mod:`ffplan.dynamics._aba_chain` (the same bits as the general one).
    """
    for j in range(n):
        tau[j] = tau_bang[b, j] if bang else damp[b] * xt[n + NVB + j]
    _aba(xt[:n], xt[n : n + nv], tau, acc, bodies, ws)
    for j in range(n):
        k[j] = xt[n + NVB + j]
    for j in range(nv):
        k[n + j] = acc[j]
    k[n + nv] = xt[n + 2]


@cached_njit(boundscheck=False, error_model="numpy")
def _row(b, x, h, tau_bang, damp, k_rk, bodies, out, hist, record, scratch):
    """Integrate row b of ``x`` for k_RK steps into ``out`` (and ``hist`` when ``record``)."""
    xs, xt, ks, tau, acc, ws = scratch
    n, nv = tau.shape[0], acc.shape[0]
    dim = x.shape[1]
    hb = h[b]
    for j in range(dim):
        xs[j] = x[b, j]
    for step in range(k_rk):
        bang = step < k_rk // 2
        # stages at x, x + h/2·k1, x + h/2·k2, x + h·k3 (one call site: compiled once)
        for st in range(4):
            if st == 0:
                for j in range(dim):
                    xt[j] = xs[j]
            else:
                ch = (1.0 if st == 3 else 0.5) * hb
                for j in range(dim):
                    xt[j] = xs[j] + ch * ks[st - 1, j]
            _derivative(xt, ks[st], b, tau_bang, damp, bang, n, nv, tau, acc, bodies, ws)
        w = hb / 6.0
        for j in range(dim):
            xs[j] = xs[j] + (((ks[0, j] + (ks[1, j] + ks[2, j]) * 2.0) + ks[3, j]) * w)
        if record:
            for j in range(dim):
                hist[b, step, j] = xs[j]
    for j in range(dim):
        out[b, j] = xs[j]


@cached_njit(boundscheck=False, error_model="numpy")
def _scratch(dim, n, nb):
    return (np.empty(dim), np.empty(dim), np.empty((4, dim)), np.empty(n), np.empty(NVB + n),
            _aba_planar.workspace(nb))


@cached_njit(boundscheck=False, error_model="numpy")
def _scratch_chain(dim, n):
    """:func:`_scratch` without the general kernel's workspace (None: the unrolled kernel)."""
    return (np.empty(dim), np.empty(dim), np.empty((4, dim)), np.empty(n), np.empty(NVB + n),
            None)


@cached_njit(boundscheck=False, error_model="numpy")
def _chain_block(b0, end, x, h, tau_bang, damp, k_rk, frame, inertia, out, hist, record, S):
    """Rows [b0, min(b0 + LANES, end)) of a base and two links, in lock step (:func:`_row`).

    Every quantity is a block of LANES values, one per row (lane ln of quantity j at
    ``S[offset + j·LANES + ln]``), each lane computed with the operations of :func:`_row`, in
    their order. The loop over the lanes of the articulated-body algorithm has no call (the
    cosines and sines come first) and reads and writes one array at constant offsets, so the
    compiler runs the lanes in vector registers: IEEE operations lane by lane, the same bits
    as one row at a time (``tests/dynamics/test_aba_kernels.py``). A block past ``end`` is
    padded with row end − 1, whose extra lanes are not written.
    """
    L, dim = LANES, 8
    bodies = _aba_chain.constants(frame, inertia)  # in registers: the lanes' loop only
    # reads and writes S
    for ln in range(L):
        b = min(b0 + ln, end - 1)
        S[HB + ln], S[DB + ln] = h[b], damp[b]
        for j in range(dim):
            S[XS + j * L + ln] = x[b, j]
    for step in range(k_rk):
        bang = step < k_rk // 2
        for st in range(4):
            for ln in range(L):
                b = min(b0 + ln, end - 1)
                if st == 0:
                    for j in range(dim):
                        S[XT + j * L + ln] = S[XS + j * L + ln]
                else:
                    ch = (1.0 if st == 3 else 0.5) * S[HB + ln]
                    for j in range(dim):
                        S[XT + j * L + ln] = (S[XS + j * L + ln]
                                              + ch * S[KS + ((st - 1) * dim + j) * L + ln])
                for j in range(2):
                    S[TQ + j * L + ln] = (tau_bang[b, j] if bang
                                          else S[DB + ln] * S[XT + (5 + j) * L + ln])
                a1 = _aba_chain.angle(frame, 1, S[XT + ln])
                a2 = _aba_chain.angle(frame, 2, S[XT + L + ln])
                S[CS + ln], S[CS + L + ln] = math.cos(a1), math.sin(a1)
                S[CS + 2 * L + ln], S[CS + 3 * L + ln] = math.cos(a2), math.sin(a2)
            k = st * dim * L
            for ln in range(L):  # no call
                acc = _aba_chain.accelerations(
                    S[CS + ln], S[CS + L + ln], S[CS + 2 * L + ln], S[CS + 3 * L + ln],
                    (S[XT + 2 * L + ln], S[XT + 3 * L + ln], S[XT + 4 * L + ln], S[XT + 5 * L + ln],
                     S[XT + 6 * L + ln]), (S[TQ + ln], S[TQ + L + ln]), bodies)
                S[KS + k + ln], S[KS + k + L + ln] = S[XT + 5 * L + ln], S[XT + 6 * L + ln]
                for j in range(5):
                    S[KS + k + (2 + j) * L + ln] = acc[j]
                S[KS + k + 7 * L + ln] = S[XT + 4 * L + ln]
        for ln in range(L):
            w = S[HB + ln] / 6.0
            for j in range(dim):
                q = j * L + ln
                k1, k2 = S[KS + q], S[KS + dim * L + q]
                k3, k4 = S[KS + 2 * dim * L + q], S[KS + 3 * dim * L + q]
                S[XS + q] = S[XS + q] + (((k1 + (k2 + k3) * 2.0) + k4) * w)
        if record:
            for ln in range(min(L, end - b0)):
                for j in range(dim):
                    hist[b0 + ln, step, j] = S[XS + j * L + ln]
    for ln in range(min(L, end - b0)):
        for j in range(dim):
            out[b0 + ln, j] = S[XS + j * L + ln]


@cached_njit(boundscheck=False, error_model="numpy")
def _rows(first, end, x, h, tau_bang, damp, k_rk, bodies, out, hist, record):
    """Rows [first, end) of :func:`propagate`, on the unrolled kernel where it applies."""
    if _aba_chain.applies(bodies[0], bodies[1]):
        L = LANES
        S = np.empty(56 * L)
        for b0 in range(first, end, L):
            _chain_block(b0, end, x, h, tau_bang, damp, k_rk, bodies[2], bodies[3], out, hist,
                         record, S)
    else:
        scratch = _scratch(x.shape[1], tau_bang.shape[1], bodies[0].shape[0])
        for b in range(first, end):
            _row(b, x, h, tau_bang, damp, k_rk, bodies, out, hist, record, scratch)


@cached_njit(boundscheck=False, error_model="numpy")
def propagate(x, h, tau_bang, damp, k_rk, bodies, out, hist, record):
    """Rows ``x`` (B, dim) after k_RK steps of size h (B,), one after another.

    Args:
        x: start rows (B, dim).
        h: step per row (B,), s; negative integrates backward in time.
        tau_bang: bang-bang torques per row (B, n).
        damp: damping gain per row (B,), sign(h)·G_RRT.
        k_rk: RK4 steps (the first half bang-bang, the second damping).
        bodies: (parent, joint, frame, inertia) of :func:`ffplan.dynamics.rigid_body.rigid_bodies`.
        out: the end rows (B, dim), written.
        hist: every step's rows (B, k_rk, dim), written when ``record``.
        record: whether to write ``hist``.
    """
    _rows(0, x.shape[0], x, h, tau_bang, damp, k_rk, bodies, out, hist, record)


@cached_njit(boundscheck=False, error_model="numpy", parallel=True)
def propagate_parallel(x, h, tau_bang, damp, k_rk, bodies, out, hist, record, n_chunks):
    """:func:`propagate` with the rows split into ``n_chunks`` contiguous parts on threads."""
    rows = x.shape[0]
    for c in prange(n_chunks):
        _rows(c * rows // n_chunks, (c + 1) * rows // n_chunks, x, h, tau_bang, damp, k_rk,
              bodies, out, hist, record)
