"""The whole extension of one packed row in compiled code: k_RK RK4 steps under the control law.

For a planar chaser whose arm moves in the plane. Rows are packed states [θ (n), v (nv =
3 + n: vx, vy, ω, θ̇), ψ]. Each row is integrated on its own, start to end, by the 2D
articulated-body kernel (:mod:`ffplan.dynamics._aba_planar`), so a row's result depends on that
row alone: the same on one thread or several, in any batch. RK4 is eq. 17's classical scheme
with the stage points x + c·h·k and the combination x + h/6·(k1 + 2·(k2 + k3) + k4), in the
order of :mod:`ffplan.dynamics._rk4_kernel`.
"""

from __future__ import annotations

import numpy as np
from numba import prange, types
from numba.extending import overload

from ffplan._jit import cached_njit
from ffplan.dynamics import _aba_chain, _aba_planar

NVB = 3  # the planar root's velocity coordinates (vx, vy, ω)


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
def _rows(first, end, x, h, tau_bang, damp, k_rk, bodies, out, hist, record):
    """Rows [first, end) of :func:`propagate`, on the unrolled kernel where it applies."""
    if _aba_chain.applies(bodies[0], bodies[1]):
        chain = _scratch_chain(x.shape[1], tau_bang.shape[1])
        for b in range(first, end):
            _row(b, x, h, tau_bang, damp, k_rk, bodies, out, hist, record, chain)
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
