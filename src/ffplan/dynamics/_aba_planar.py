"""Forward dynamics of a planar free-floating chaser in 2D spatial algebra (compiled).

Featherstone's articulated-body algorithm (RBDA, table 7.1) for a floating base with zero
wrench, on motion vectors (ω, vx, vy) and force vectors (n_z, fx, fy) in each body's frame:
what :func:`pinocchio.aba` computes for the planar model, with 3 × 3 inertias in place of
6 × 6. The body data come from :func:`ffplan.dynamics.rigid_body.rigid_bodies`; ``ws`` is a
:class:`Workspace`-shaped tuple of scratch arrays (no allocation per call).

Inputs and output are in Pinocchio's coordinates: v = [vx, vy, ω (base frame), θ̇], the
acceleration likewise (the base's is the derivative of its base-frame velocity).
"""

from __future__ import annotations

import math

import numpy as np

from ffplan._jit import cached_njit
from ffplan.dynamics._spd import spd_solve

REVOLUTE = 1


@cached_njit()
def workspace(n_bodies):
    """Scratch arrays of :func:`aba` (transforms, velocities, bias terms, inertias)."""
    nb = n_bodies
    return (np.empty((nb, 4)), np.empty((nb, 3)), np.empty((nb, 3)), np.empty((nb, 3, 3)),
            np.empty((nb, 3)), np.empty((nb, 3)), np.empty(nb), np.empty(nb),
            np.empty((nb, 3)), np.empty((3, 3)), np.empty(3))


@cached_njit(boundscheck=False, error_model="numpy", inline="always")
def aba(theta, v, tau, acc, parent, joint, frame, inertia, ws):
    """Write into ``acc`` the accelerations of the planar chaser (RBDA table 7.1).

    Args:
        theta: joint positions (n,), rad or m.
        v: velocities [vx, vy, ω, θ̇] (nv,), base frame.
        tau: joint torques or forces (n,).
        acc: the accelerations (nv,), written.
        parent: parent body per body, −1 for the base (nb,).
        joint: REVOLUTE or PRISMATIC per body (nb,).
        frame: per body [placement angle, x, y, axis x, axis y, axis z] (nb, 6).
        inertia: spatial inertias at the body origins, (ω, vx, vy) order (nb, 3, 3).
        ws: scratch arrays from :func:`workspace`.
    """
    X, vel, cb, IA, pA, U, D, u, a, M, r = ws
    nb = parent.shape[0]
    # base: velocity (ω, vx, vy) in its own frame, no joint bias
    vel[0, 0], vel[0, 1], vel[0, 2] = v[2], v[0], v[1]
    for b in range(nb):
        if b > 0:
            lam = parent[b]
            q, qd = theta[b - 1], v[2 + b]
            s0, s1, s2 = 0.0, 0.0, 0.0
            if joint[b] == REVOLUTE:
                s0 = frame[b, 5]
                ang, px, py = frame[b, 0] + s0 * q, frame[b, 1], frame[b, 2]
            else:
                s1, s2 = frame[b, 3], frame[b, 4]
                ang = frame[b, 0]
                c0, n0 = math.cos(ang), math.sin(ang)
                px = frame[b, 1] + (c0 * s1 - n0 * s2) * q
                py = frame[b, 2] + (n0 * s1 + c0 * s2) * q
            c, s = math.cos(ang), math.sin(ang)
            # motion transform parent -> b: rows (1, 0, 0), (r0, c, s), (r1, -s, c)
            r0, r1 = s * px - c * py, c * px + s * py
            X[b, 0], X[b, 1], X[b, 2], X[b, 3] = c, s, r0, r1
            w, tx, ty = vel[lam, 0], vel[lam, 1], vel[lam, 2]
            w1 = w + s0 * qd
            v1x = r0 * w + c * tx + s * ty + s1 * qd
            v1y = r1 * w - s * tx + c * ty + s2 * qd
            vel[b, 0], vel[b, 1], vel[b, 2] = w1, v1x, v1y
            # c = v × (S q̇)
            cb[b, 0] = 0.0
            cb[b, 1] = -w1 * s2 * qd + s0 * qd * v1y
            cb[b, 2] = w1 * s1 * qd - s0 * qd * v1x
        else:
            cb[0, 0], cb[0, 1], cb[0, 2] = 0.0, 0.0, 0.0
        w1, v1x, v1y = vel[b, 0], vel[b, 1], vel[b, 2]
        for i in range(3):
            for j in range(3):
                IA[b, i, j] = inertia[b, i, j]
        hx = inertia[b, 1, 0] * w1 + inertia[b, 1, 1] * v1x + inertia[b, 1, 2] * v1y
        hy = inertia[b, 2, 0] * w1 + inertia[b, 2, 1] * v1x + inertia[b, 2, 2] * v1y
        # p = v ×* (I v); the angular part's ω × n vanishes in the plane
        pA[b, 0] = v1x * hy - v1y * hx
        pA[b, 1] = -w1 * hy
        pA[b, 2] = w1 * hx
    for b in range(nb - 1, 0, -1):
        lam = parent[b]
        if joint[b] == REVOLUTE:
            S0, S1, S2 = frame[b, 5], 0.0, 0.0
        else:
            S0, S1, S2 = 0.0, frame[b, 3], frame[b, 4]
        for i in range(3):
            U[b, i] = IA[b, i, 0] * S0 + IA[b, i, 1] * S1 + IA[b, i, 2] * S2
        D[b] = 1.0 / (S0 * U[b, 0] + S1 * U[b, 1] + S2 * U[b, 2])  # kept as 1/D
        u[b] = tau[b - 1] - (S0 * pA[b, 0] + S1 * pA[b, 1] + S2 * pA[b, 2])
        ud = u[b] * D[b]
        for i in range(3):
            for j in range(i, 3):
                IA[b, i, j] -= U[b, i] * U[b, j] * D[b]
                IA[b, j, i] = IA[b, i, j]
        for i in range(3):
            r[i] = pA[b, i] + U[b, i] * ud
            for j in range(3):
                r[i] += IA[b, i, j] * cb[b, j]
        c, s, r0, r1 = X[b, 0], X[b, 1], X[b, 2], X[b, 3]
        # parent += Xᵀ·Ia·X and Xᵀ·pa
        for i in range(3):
            M[i, 0] = IA[b, i, 0] + IA[b, i, 1] * r0 + IA[b, i, 2] * r1
            M[i, 1] = IA[b, i, 1] * c - IA[b, i, 2] * s
            M[i, 2] = IA[b, i, 1] * s + IA[b, i, 2] * c
        for j in range(3):  # the upper triangle, then mirrored
            IA[lam, 0, j] += M[0, j] + r0 * M[1, j] + r1 * M[2, j]
        for j in range(1, 3):
            IA[lam, 1, j] += c * M[1, j] - s * M[2, j]
        IA[lam, 2, 2] += s * M[1, 2] + c * M[2, 2]
        IA[lam, 1, 0], IA[lam, 2, 0], IA[lam, 2, 1] = IA[lam, 0, 1], IA[lam, 0, 2], IA[lam, 1, 2]
        pA[lam, 0] += r[0] + r0 * r[1] + r1 * r[2]
        pA[lam, 1] += c * r[1] - s * r[2]
        pA[lam, 2] += s * r[1] + c * r[2]
    # the base is free: I_A·a = −p_A
    for i in range(3):
        r[i] = -pA[0, i]
    spd_solve(IA[0], r, 3)
    a[0, 0], a[0, 1], a[0, 2] = r[0], r[1], r[2]
    acc[0], acc[1], acc[2] = r[1], r[2], r[0]
    for b in range(1, nb):
        lam = parent[b]
        c, s, r0, r1 = X[b, 0], X[b, 1], X[b, 2], X[b, 3]
        a0 = a[lam, 0]
        a1 = r0 * a[lam, 0] + c * a[lam, 1] + s * a[lam, 2] + cb[b, 1]
        a2 = r1 * a[lam, 0] - s * a[lam, 1] + c * a[lam, 2] + cb[b, 2]
        if joint[b] == REVOLUTE:
            S0, S1, S2 = frame[b, 5], 0.0, 0.0
        else:
            S0, S1, S2 = 0.0, frame[b, 3], frame[b, 4]
        qdd = (u[b] - (U[b, 0] * a0 + U[b, 1] * a1 + U[b, 2] * a2)) * D[b]
        a[b, 0], a[b, 1], a[b, 2] = a0 + S0 * qdd, a1 + S1 * qdd, a2 + S2 * qdd
        acc[2 + b] = qdd
