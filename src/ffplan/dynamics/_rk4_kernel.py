"""Compiled RK4 arithmetic around the batched ABA calls of :mod:`ffplan.dynamics.propagation`.

Rows are packed states [θ (n), v (nv), attitude (1 or 4)]. Each function does in one pass what
the NumPy version did in several array operations, in the same floating-point order (so the
trees grown are the same to the last bit): stage points x + c·h·k, the ABA inputs, the
derivative rows and the RK4 combination.
"""

from __future__ import annotations

import math

import numpy as np

from ffplan._jit import cached_njit


@cached_njit(boundscheck=False)
def stage(x, h, c, k):
    """X + (c·h)·k, row-wise step h (B, 1)."""
    out = np.empty_like(x)
    for b in range(x.shape[0]):
        ch = c * h[b, 0]
        for j in range(x.shape[1]):
            out[b, j] = x[b, j] + ch * k[b, j]
    return out


@cached_njit(boundscheck=False)
def aba_inputs(x, n, nv, nqb, nvb, q, vc, tau, tau_bang, damp, bang):
    """Fill the ABA inputs: q's joints = θ, vc = v (contiguous), joint torques.

    Torques are ``tau_bang`` (B, n) when ``bang``, else damp·θ̇ with damp (B, 1).
    """
    for b in range(x.shape[0]):
        for j in range(n):
            q[b, nqb + j] = x[b, j]
        for j in range(nv):
            vc[b, j] = x[b, n + j]
        for j in range(n):
            if bang:
                tau[b, nvb + j] = tau_bang[b, j]
            else:
                tau[b, nvb + j] = damp[b, 0] * x[b, n + nvb + j]


@cached_njit(boundscheck=False)
def derivative_rows(x, a, n, nv, nvb, planar):
    """d/dt of packed rows: [θ̇, v̇ = a, attitude rate] (ψ̇ = ω_z, or ½ q ⊗ (ω, 0))."""
    out = np.empty_like(x)
    for b in range(x.shape[0]):
        for j in range(n):
            out[b, j] = x[b, n + nvb + j]
        for j in range(nv):
            out[b, n + j] = a[b, j]
        s = n + nv
        if planar:
            out[b, s] = x[b, n + 2]
        else:
            ax, ay, az, aw = x[b, s], x[b, s + 1], x[b, s + 2], x[b, s + 3]
            bx, by, bz, bw = x[b, n + 3], x[b, n + 4], x[b, n + 5], 0.0
            out[b, s] = 0.5 * (aw * bx + ax * bw + ay * bz - az * by)
            out[b, s + 1] = 0.5 * (aw * by - ax * bz + ay * bw + az * bx)
            out[b, s + 2] = 0.5 * (aw * bz + ax * by - ay * bx + az * bw)
            out[b, s + 3] = 0.5 * (aw * bw - ax * bx - ay * by - az * bz)
    return out


@cached_njit(boundscheck=False)
def combine(x, h, k1, k2, k3, k4, att_start, planar):
    """X + h/6·(k1 + 2·(k2 + k3) + k4), the quaternion part normalised."""
    out = np.empty_like(x)
    for b in range(x.shape[0]):
        w = h[b, 0] / 6.0
        for j in range(x.shape[1]):
            out[b, j] = x[b, j] + (((k1[b, j] + (k2[b, j] + k3[b, j]) * 2.0) + k4[b, j]) * w)
        if not planar:
            s = att_start
            norm = math.sqrt(out[b, s] * out[b, s] + out[b, s + 1] * out[b, s + 1]
                             + out[b, s + 2] * out[b, s + 2] + out[b, s + 3] * out[b, s + 3])
            for j in range(s, s + 4):
                out[b, j] = out[b, j] / norm
    return out
