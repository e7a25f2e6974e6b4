"""Forward dynamics of a free-floating chaser in 6D spatial algebra (compiled).

Featherstone's articulated-body algorithm (RBDA, table 7.1) for a floating base with zero
wrench, on motion vectors (ω, v) and force vectors (n, f) in each body's frame: what
:func:`pinocchio.aba` computes, for chains and trees of 1-DoF revolute and prismatic joints on
a free-flyer root (or a planar root whose arm leaves the plane). Inertias are carried to the
parent by rotating the 3 × 3 blocks and shifting the origin (I_λ = Tᵀ·R·I·Rᵀ·T), not by 6 × 6
products. Body data: :func:`ffplan.dynamics.rigid_body.rigid_bodies`.

Inputs and output are in Pinocchio's coordinates: v = [base velocity (free-flyer: v, ω; planar:
vx, vy, ω; base frame), θ̇], the acceleration likewise (the base's is the derivative of its
base-frame velocity).
"""

from __future__ import annotations

import math

import numpy as np

from ffplan._jit import cached_njit
from ffplan.dynamics._spd import spd_solve

REVOLUTE = 1


@cached_njit()
def workspace(n_bodies):
    """Scratch arrays of :func:`aba` (poses, velocities, bias terms, inertias)."""
    nb = n_bodies
    return (np.empty((nb, 3, 3)), np.empty((nb, 3)), np.empty((nb, 6)), np.empty((nb, 6)),
            np.empty((nb, 6, 6)), np.empty((nb, 6)), np.empty((nb, 6)), np.empty(nb),
            np.empty(nb), np.empty((nb, 6)), np.empty((5, 3, 3)), np.empty(6),
            np.empty((6, 6)))


@cached_njit(boundscheck=False)
def _root_index(nvb, k):
    """Index in (ω, v) of the root's k-th Pinocchio velocity (free-flyer v, ω; planar vx, vy, ω)."""
    if nvb == 6:
        return k + 3 if k < 3 else k - 3
    return 3 + k if k < 2 else 2


@cached_njit(boundscheck=False)
def _sandwich(R, A, out, tmp):
    """Write R·A·Rᵀ (3 × 3) into ``out``."""
    for i in range(3):
        for j in range(3):
            tmp[i, j] = R[i, 0] * A[0, j] + R[i, 1] * A[1, j] + R[i, 2] * A[2, j]
    for i in range(3):
        for j in range(3):
            out[i, j] = tmp[i, 0] * R[j, 0] + tmp[i, 1] * R[j, 1] + tmp[i, 2] * R[j, 2]


@cached_njit(boundscheck=False)
def _pose(b, q, joint, rotation, translation, axis, R, p):
    """Pose (R[b], p[b]) of body b in its parent's frame at joint coordinate q."""
    ax, ay, az = axis[b, 0], axis[b, 1], axis[b, 2]
    P = rotation[b]
    if joint[b] == REVOLUTE:
        c, s = math.cos(q), math.sin(q)
        t = 1.0 - c
        J00, J01, J02 = c + t * ax * ax, t * ax * ay - s * az, t * ax * az + s * ay
        J10, J11, J12 = t * ax * ay + s * az, c + t * ay * ay, t * ay * az - s * ax
        J20, J21, J22 = t * ax * az - s * ay, t * ay * az + s * ax, c + t * az * az
        for i in range(3):
            R[b, i, 0] = P[i, 0] * J00 + P[i, 1] * J10 + P[i, 2] * J20
            R[b, i, 1] = P[i, 0] * J01 + P[i, 1] * J11 + P[i, 2] * J21
            R[b, i, 2] = P[i, 0] * J02 + P[i, 1] * J12 + P[i, 2] * J22
            p[b, i] = translation[b, i]
    else:
        for i in range(3):
            for j in range(3):
                R[b, i, j] = P[i, j]
            p[b, i] = translation[b, i] + (P[i, 0] * ax + P[i, 1] * ay + P[i, 2] * az) * q


@cached_njit(boundscheck=False)
def aba(theta, v, tau, acc, parent, joint, rotation, translation, axis, inertia, nvb, ws):
    """Write into ``acc`` the accelerations of the chaser (RBDA table 7.1).

    Args:
        theta: joint positions (n,), rad or m.
        v: velocities [base velocity, θ̇] (nv,), base frame.
        tau: joint torques or forces (n,).
        acc: the accelerations (nv,), written.
        parent: parent body per body, −1 for the base (nb,).
        joint: REVOLUTE or PRISMATIC per body (nb,).
        rotation: joint placement rotations in the parent frames (nb, 3, 3).
        translation: joint placement translations in the parent frames (nb, 3), m.
        axis: joint axes in the joint frames (nb, 3).
        inertia: spatial inertias at the body origins, (ω, v) order (nb, 6, 6).
        nvb: velocity coordinates of the root (6 free-flyer, 3 planar).
        ws: scratch arrays from :func:`workspace`.
    """
    R, p, vel, cb, IA, pA, U, D, u, a, T, r, red = ws
    nb = parent.shape[0]
    for i in range(6):
        vel[0, i] = 0.0
        cb[0, i] = 0.0
    for k in range(nvb):
        vel[0, _root_index(nvb, k)] = v[k]
    for b in range(nb):
        if b > 0:
            lam = parent[b]
            qd = v[nvb + b - 1]
            _pose(b, theta[b - 1], joint, rotation, translation, axis, R, p)
            w0, w1, w2 = vel[lam, 0], vel[lam, 1], vel[lam, 2]
            # v + ω × p at the body origin, then into the body frame (Rᵀ)
            t0 = vel[lam, 3] + w1 * p[b, 2] - w2 * p[b, 1]
            t1 = vel[lam, 4] + w2 * p[b, 0] - w0 * p[b, 2]
            t2 = vel[lam, 5] + w0 * p[b, 1] - w1 * p[b, 0]
            for i in range(3):
                vel[b, i] = R[b, 0, i] * w0 + R[b, 1, i] * w1 + R[b, 2, i] * w2
                vel[b, 3 + i] = R[b, 0, i] * t0 + R[b, 1, i] * t1 + R[b, 2, i] * t2
            o = 0 if joint[b] == REVOLUTE else 3  # S = (axis, 0) or (0, axis)
            for i in range(3):
                vel[b, o + i] += axis[b, i] * qd
            # c = v × (S q̇) = (ω × ω_J, ω × v_J + v × ω_J)
            sx, sy, sz = axis[b, 0] * qd, axis[b, 1] * qd, axis[b, 2] * qd
            wx, wy, wz = vel[b, 0], vel[b, 1], vel[b, 2]
            wxs = wy * sz - wz * sy, wz * sx - wx * sz, wx * sy - wy * sx  # ω × s
            if o == 0:
                ux, uy, uz = vel[b, 3], vel[b, 4], vel[b, 5]
                cb[b, 0], cb[b, 1], cb[b, 2] = wxs
                cb[b, 3] = uy * sz - uz * sy
                cb[b, 4] = uz * sx - ux * sz
                cb[b, 5] = ux * sy - uy * sx
            else:
                cb[b, 0], cb[b, 1], cb[b, 2] = 0.0, 0.0, 0.0
                cb[b, 3], cb[b, 4], cb[b, 5] = wxs
        for i in range(6):
            e = 0.0
            for j in range(6):
                IA[b, i, j] = inertia[b, i, j]
                e += inertia[b, i, j] * vel[b, j]
            r[i] = e
        # p = v ×* (I v) = (ω × n + v × f, ω × f)
        wx, wy, wz, ux, uy, uz = vel[b, 0], vel[b, 1], vel[b, 2], vel[b, 3], vel[b, 4], vel[b, 5]
        pA[b, 0] = wy * r[2] - wz * r[1] + uy * r[5] - uz * r[4]
        pA[b, 1] = wz * r[0] - wx * r[2] + uz * r[3] - ux * r[5]
        pA[b, 2] = wx * r[1] - wy * r[0] + ux * r[4] - uy * r[3]
        pA[b, 3] = wy * r[5] - wz * r[4]
        pA[b, 4] = wz * r[3] - wx * r[5]
        pA[b, 5] = wx * r[4] - wy * r[3]
    for b in range(nb - 1, 0, -1):
        _inward(b, parent[b], joint, axis, tau, R, p, cb, IA, pA, U, D, u, T, r)
    # the base is free: I_A·a = −p_A on the root's coordinates
    for i in range(nvb):
        ri = _root_index(nvb, i)
        r[i] = -pA[0, ri]
        for j in range(nvb):
            red[i, j] = IA[0, ri, _root_index(nvb, j)]
    spd_solve(red, r, nvb)
    for i in range(6):
        a[0, i] = 0.0
    for k in range(nvb):
        a[0, _root_index(nvb, k)] = r[k]
        acc[k] = r[k]
    for b in range(1, nb):
        lam = parent[b]
        w0, w1, w2 = a[lam, 0], a[lam, 1], a[lam, 2]
        t0 = a[lam, 3] + w1 * p[b, 2] - w2 * p[b, 1]
        t1 = a[lam, 4] + w2 * p[b, 0] - w0 * p[b, 2]
        t2 = a[lam, 5] + w0 * p[b, 1] - w1 * p[b, 0]
        for i in range(3):
            a[b, i] = R[b, 0, i] * w0 + R[b, 1, i] * w1 + R[b, 2, i] * w2 + cb[b, i]
            a[b, 3 + i] = R[b, 0, i] * t0 + R[b, 1, i] * t1 + R[b, 2, i] * t2 + cb[b, 3 + i]
        e = u[b]
        for i in range(6):
            e -= U[b, i] * a[b, i]
        qdd = e / D[b]
        o = 0 if joint[b] == REVOLUTE else 3
        for i in range(3):
            a[b, o + i] += axis[b, i] * qdd
        acc[nvb + b - 1] = qdd


@cached_njit(boundscheck=False)
def _inward(b, lam, joint, axis, tau, R, p, cb, IA, pA, U, D, u, T, r):
    """Articulated inertia and bias of body b, carried to its parent λ (RBDA 7.1, pass 2)."""
    o = 0 if joint[b] == REVOLUTE else 3
    for i in range(6):
        U[b, i] = IA[b, i, o] * axis[b, 0] + IA[b, i, o + 1] * axis[b, 1] \
            + IA[b, i, o + 2] * axis[b, 2]
    D[b] = U[b, o] * axis[b, 0] + U[b, o + 1] * axis[b, 1] + U[b, o + 2] * axis[b, 2]
    u[b] = tau[b - 1] - (pA[b, o] * axis[b, 0] + pA[b, o + 1] * axis[b, 1]
                         + pA[b, o + 2] * axis[b, 2])
    ud = u[b] / D[b]
    for i in range(6):
        for j in range(6):
            IA[b, i, j] -= U[b, i] * U[b, j] / D[b]
    for i in range(6):
        e = pA[b, i] + U[b, i] * ud
        for j in range(6):
            e += IA[b, i, j] * cb[b, j]
        r[i] = e
    # force to the parent: f_λ = R·f, n_λ = R·n + p × f_λ
    Rb = R[b]
    px, py, pz = p[b, 0], p[b, 1], p[b, 2]
    f0 = Rb[0, 0] * r[3] + Rb[0, 1] * r[4] + Rb[0, 2] * r[5]
    f1 = Rb[1, 0] * r[3] + Rb[1, 1] * r[4] + Rb[1, 2] * r[5]
    f2 = Rb[2, 0] * r[3] + Rb[2, 1] * r[4] + Rb[2, 2] * r[5]
    for i in range(3):
        pA[lam, i] += Rb[i, 0] * r[0] + Rb[i, 1] * r[1] + Rb[i, 2] * r[2]
    pA[lam, 0] += py * f2 - pz * f1
    pA[lam, 1] += pz * f0 - px * f2
    pA[lam, 2] += px * f1 - py * f0
    pA[lam, 3] += f0
    pA[lam, 4] += f1
    pA[lam, 5] += f2
    # inertia to the parent: rotate the blocks (A', B', C'), then shift the origin by p:
    # A = A' − B'P − (B'P)ᵀ − P C' P, B = B' + P C', C = C' (P = p×)
    A, B, C, PC, BP = T[0], T[1], T[2], T[3], T[4]
    for i in range(3):
        for j in range(3):
            A[i, j] = IA[b, i, j]
            B[i, j] = IA[b, i, 3 + j]
            C[i, j] = IA[b, 3 + i, 3 + j]
    _sandwich(Rb, A, A, PC)
    _sandwich(Rb, B, B, PC)
    _sandwich(Rb, C, C, PC)
    for j in range(3):  # P·C': p × each column of C'
        c0, c1, c2 = C[0, j], C[1, j], C[2, j]
        PC[0, j], PC[1, j], PC[2, j] = py * c2 - pz * c1, pz * c0 - px * c2, px * c1 - py * c0
    for i in range(3):  # M·P: each row of M crossed with p
        b0, b1, b2 = B[i, 0], B[i, 1], B[i, 2]
        BP[i, 0], BP[i, 1], BP[i, 2] = b1 * pz - b2 * py, b2 * px - b0 * pz, b0 * py - b1 * px
        t0, t1, t2 = PC[i, 0], PC[i, 1], PC[i, 2]
        A[i, 0] -= t1 * pz - t2 * py
        A[i, 1] -= t2 * px - t0 * pz
        A[i, 2] -= t0 * py - t1 * px
    for i in range(3):
        for j in range(3):
            A[i, j] -= BP[i, j] + BP[j, i]
            B[i, j] += PC[i, j]
    for i in range(3):
        for j in range(3):
            IA[lam, i, j] += A[i, j]
            IA[lam, i, 3 + j] += B[i, j]
            IA[lam, 3 + j, i] += B[i, j]
            IA[lam, 3 + i, 3 + j] += C[i, j]
