"""The whole extension of one packed row in compiled code: k_RK RK4 steps under the control law.

Rows are packed states [θ (n), v (nv), attitude (1 or 4)]. Each row is integrated on its own,
start to end, by the articulated-body kernel of its model (:mod:`ffplan.dynamics._aba_planar`
or :mod:`ffplan.dynamics._aba_spatial`), so a row's result depends on that row alone: the same
on one thread or several, in any batch. RK4 is eq. 17's classical scheme with the stage
points x + c·h·k and the combination x + h/6·(k1 + 2·(k2 + k3) + k4), the quaternion
normalised after each step.
"""

from __future__ import annotations

import numpy as np
from numba import prange

from ffplan._jit import cached_njit
from ffplan.dynamics import _aba_planar, _aba_spatial


@cached_njit(boundscheck=False)
def _derivative(xt, k, b, tau_bang, damp, bang, n, nv, nvb, quat, tau, acc, bodies, ws):
    """d/dt of the packed row ``xt`` into ``k``: [θ̇, a (ABA), attitude rate]."""
    for j in range(n):
        tau[j] = tau_bang[b, j] if bang else damp[b] * xt[n + nvb + j]
    planar, parent, joint, frame, inertia3, rotation, translation, axis, inertia6 = bodies
    theta, v = xt[:n], xt[n : n + nv]
    if planar:
        _aba_planar.aba(theta, v, tau, acc, parent, joint, frame, inertia3, ws[0])
    else:
        _aba_spatial.aba(theta, v, tau, acc, parent, joint, rotation, translation, axis,
                         inertia6, nvb, ws[1])
    for j in range(n):
        k[j] = xt[n + nvb + j]
    for j in range(nv):
        k[n + j] = acc[j]
    s = n + nv
    if not quat:
        k[s] = xt[n + 2]
    else:  # ½ q ⊗ (ω, 0), ω the base-frame angular velocity
        ax, ay, az, aw = xt[s], xt[s + 1], xt[s + 2], xt[s + 3]
        bx, by, bz = xt[n + 3], xt[n + 4], xt[n + 5]
        k[s] = 0.5 * (aw * bx + ay * bz - az * by)
        k[s + 1] = 0.5 * (aw * by - ax * bz + az * bx)
        k[s + 2] = 0.5 * (aw * bz + ax * by - ay * bx)
        k[s + 3] = 0.5 * (-ax * bx - ay * by - az * bz)


@cached_njit(boundscheck=False)
def _row(b, x, h, tau_bang, damp, k_rk, nvb, quat, bodies, out, hist, record, scratch):
    """Integrate row b of ``x`` for k_RK steps into ``out`` (and ``hist`` when ``record``)."""
    xs, xt, k1, k2, k3, k4, tau, acc, ws = scratch
    n, nv = tau.shape[0], acc.shape[0]
    dim = x.shape[1]
    hb = h[b]
    for j in range(dim):
        xs[j] = x[b, j]
    for step in range(k_rk):
        bang = step < k_rk // 2
        _derivative(xs, k1, b, tau_bang, damp, bang, n, nv, nvb, quat, tau, acc, bodies, ws)
        for j in range(dim):
            xt[j] = xs[j] + (0.5 * hb) * k1[j]
        _derivative(xt, k2, b, tau_bang, damp, bang, n, nv, nvb, quat, tau, acc, bodies, ws)
        for j in range(dim):
            xt[j] = xs[j] + (0.5 * hb) * k2[j]
        _derivative(xt, k3, b, tau_bang, damp, bang, n, nv, nvb, quat, tau, acc, bodies, ws)
        for j in range(dim):
            xt[j] = xs[j] + hb * k3[j]
        _derivative(xt, k4, b, tau_bang, damp, bang, n, nv, nvb, quat, tau, acc, bodies, ws)
        w = hb / 6.0
        for j in range(dim):
            xs[j] = xs[j] + (((k1[j] + (k2[j] + k3[j]) * 2.0) + k4[j]) * w)
        if quat:
            s = n + nv
            norm = np.sqrt(xs[s] * xs[s] + xs[s + 1] * xs[s + 1] + xs[s + 2] * xs[s + 2]
                           + xs[s + 3] * xs[s + 3])
            for j in range(s, s + 4):
                xs[j] = xs[j] / norm
        if record:
            for j in range(dim):
                hist[b, step, j] = xs[j]
    for j in range(dim):
        out[b, j] = xs[j]


@cached_njit(boundscheck=False)
def _scratch(dim, n, nv, nb):
    return (np.empty(dim), np.empty(dim), np.empty(dim), np.empty(dim), np.empty(dim),
            np.empty(dim), np.empty(n), np.empty(nv),
            (_aba_planar.workspace(nb), _aba_spatial.workspace(nb)))


@cached_njit(boundscheck=False)
def propagate(x, h, tau_bang, damp, k_rk, nvb, quat, bodies, out, hist, record):
    """Rows ``x`` (B, dim) after k_RK steps of size h (B,), one after another."""
    n = tau_bang.shape[1]
    nv = x.shape[1] - n - (4 if quat else 1)
    scratch = _scratch(x.shape[1], n, nv, bodies[1].shape[0])
    for b in range(x.shape[0]):
        _row(b, x, h, tau_bang, damp, k_rk, nvb, quat, bodies, out, hist, record, scratch)


@cached_njit(boundscheck=False, parallel=True)
def propagate_parallel(x, h, tau_bang, damp, k_rk, nvb, quat, bodies, out, hist, record,
                       n_chunks):
    """:func:`propagate` with the rows split into ``n_chunks`` contiguous parts on threads."""
    n = tau_bang.shape[1]
    nv = x.shape[1] - n - (4 if quat else 1)
    rows = x.shape[0]
    for c in prange(n_chunks):
        scratch = _scratch(x.shape[1], n, nv, bodies[1].shape[0])
        for b in range(c * rows // n_chunks, (c + 1) * rows // n_chunks):
            _row(b, x, h, tau_bang, damp, k_rk, nvb, quat, bodies, out, hist, record, scratch)
