"""The zero-momentum map of a 3D chaser, row by row in compiled code (numba).

What :meth:`ffplan.robot.kinematics.BatchKinematics.momentum_map` computes: the base twist per
unit joint rate that keeps the linear momentum and the angular momentum about the system CoM
zero. The attitude integration of every steered path, every loop-seed rotation and every
torque evaluation goes through it (tens of thousands of configurations per loop station),
where NumPy's per-joint loop over small batched products was most of the optimiser's time.
The joint frames and the CoM come from :func:`ffplan.robot._com_kernel._com_row`; each row's
result depends on that row alone (the same in any batch), and agrees with Pinocchio's
centroidal map to rounding (tests/robot/test_kinematics.py).
"""

from __future__ import annotations

import numpy as np

from ffplan._jit import cached_njit
from ffplan.robot._com_kernel import _com_row, _scratch


@cached_njit(boundscheck=False, error_model="numpy")
def momentum_map(theta, parents, placement_R, placement_p, axis_skew, axis, revolute, levers,
                 masses, total_mass, rot_inertias, subtree, out):
    """Write the map (B, 6, n) of joint positions ``theta`` (B, n) into ``out``.

    Rows are [v (3), ω (3)] in the base frame, as Pinocchio's free-flyer twist. ``parents`` …
    ``total_mass`` are those of :func:`ffplan.robot._com_kernel.center_of_mass`;
    ``rot_inertias``: body i's rotational inertia about its CoM in its frame (n + 1, 3, 3);
    ``subtree``: (n, n + 1), whether body i moves with arm joint k.
    """  # noqa: D417
    n = theta.shape[1]
    nb = n + 1
    R, p, Rf, Rm, KK = _scratch(n, axis_skew)
    com = np.empty((1, 3))
    ci = np.empty((nb, 3))
    r = np.empty((nb, 3))
    Iw = np.empty((nb, 3, 3))
    Kw = np.empty((3, 3))
    Kinv = np.empty((3, 3))
    L = np.empty((3, n))
    Kt = np.empty((3, n))
    a = np.empty(3)
    for b in range(theta.shape[0]):
        _com_row(theta, b, parents, placement_R, placement_p, axis_skew, axis, revolute,
                 levers, masses, total_mass, R, p, Rf, Rm, KK, com, 0)
        for i in range(3):
            for j in range(3):
                Kw[i, j] = 0.0
        for j in range(nb):
            for i in range(3):
                ci[j, i] = p[j, i] + (R[j, i, 0] * levers[j, 0] + R[j, i, 1] * levers[j, 1]
                                      + R[j, i, 2] * levers[j, 2])
                r[j, i] = ci[j, i] - com[0, i]
            rr = r[j, 0] * r[j, 0] + r[j, 1] * r[j, 1] + r[j, 2] * r[j, 2]
            for i in range(3):
                for k in range(3):
                    acc = 0.0
                    for u in range(3):
                        acc += R[j, i, u] * (rot_inertias[j, u, 0] * R[j, k, 0]
                                             + rot_inertias[j, u, 1] * R[j, k, 1]
                                             + rot_inertias[j, u, 2] * R[j, k, 2])
                    Iw[j, i, k] = acc
                    eye = rr if i == k else 0.0
                    Kw[i, k] += acc + masses[j] * (eye - r[j, i] * r[j, k])
        for k in range(n):
            f = k + 1
            for i in range(3):
                a[i] = R[f, i, 0] * axis[k, 0] + R[f, i, 1] * axis[k, 1] + R[f, i, 2] * axis[k, 2]
            lx = ly = lz = 0.0
            kx = ky = kz = 0.0
            for j in range(nb):
                if not subtree[k, j]:
                    continue
                m = masses[j]
                if revolute[k]:
                    dx, dy, dz = ci[j, 0] - p[f, 0], ci[j, 1] - p[f, 1], ci[j, 2] - p[f, 2]
                    vx = a[1] * dz - a[2] * dy
                    vy = a[2] * dx - a[0] * dz
                    vz = a[0] * dy - a[1] * dx
                    lx += m * vx
                    ly += m * vy
                    lz += m * vz
                    kx += (Iw[j, 0, 0] * a[0] + Iw[j, 0, 1] * a[1] + Iw[j, 0, 2] * a[2]
                           + m * (r[j, 1] * vz - r[j, 2] * vy))
                    ky += (Iw[j, 1, 0] * a[0] + Iw[j, 1, 1] * a[1] + Iw[j, 1, 2] * a[2]
                           + m * (r[j, 2] * vx - r[j, 0] * vz))
                    kz += (Iw[j, 2, 0] * a[0] + Iw[j, 2, 1] * a[1] + Iw[j, 2, 2] * a[2]
                           + m * (r[j, 0] * vy - r[j, 1] * vx))
                else:  # a prismatic joint moves its subtree along a: no rotation
                    lx += m * a[0]
                    ly += m * a[1]
                    lz += m * a[2]
                    kx += m * (r[j, 1] * a[2] - r[j, 2] * a[1])
                    ky += m * (r[j, 2] * a[0] - r[j, 0] * a[2])
                    kz += m * (r[j, 0] * a[1] - r[j, 1] * a[0])
            L[0, k], L[1, k], L[2, k] = lx, ly, lz
            Kt[0, k], Kt[1, k], Kt[2, k] = kx, ky, kz
        _inverse3(Kw, Kinv)
        c = com[0]
        for k in range(n):
            w0 = -(Kinv[0, 0] * Kt[0, k] + Kinv[0, 1] * Kt[1, k] + Kinv[0, 2] * Kt[2, k])
            w1 = -(Kinv[1, 0] * Kt[0, k] + Kinv[1, 1] * Kt[1, k] + Kinv[1, 2] * Kt[2, k])
            w2 = -(Kinv[2, 0] * Kt[0, k] + Kinv[2, 1] * Kt[1, k] + Kinv[2, 2] * Kt[2, k])
            out[b, 0, k] = (c[1] * w2 - c[2] * w1) - L[0, k] / total_mass
            out[b, 1, k] = (c[2] * w0 - c[0] * w2) - L[1, k] / total_mass
            out[b, 2, k] = (c[0] * w1 - c[1] * w0) - L[2, k] / total_mass
            out[b, 3, k], out[b, 4, k], out[b, 5, k] = w0, w1, w2


@cached_njit(boundscheck=False, error_model="numpy", inline="always")
def _inverse3(A, out):
    """The inverse of a 3 × 3 matrix (the adjugate over the determinant) into ``out``."""
    c00 = A[1, 1] * A[2, 2] - A[1, 2] * A[2, 1]
    c01 = A[1, 2] * A[2, 0] - A[1, 0] * A[2, 2]
    c02 = A[1, 0] * A[2, 1] - A[1, 1] * A[2, 0]
    inv_det = 1.0 / (A[0, 0] * c00 + A[0, 1] * c01 + A[0, 2] * c02)
    out[0, 0] = c00 * inv_det
    out[1, 0] = c01 * inv_det
    out[2, 0] = c02 * inv_det
    out[0, 1] = (A[0, 2] * A[2, 1] - A[0, 1] * A[2, 2]) * inv_det
    out[1, 1] = (A[0, 0] * A[2, 2] - A[0, 2] * A[2, 0]) * inv_det
    out[2, 1] = (A[0, 1] * A[2, 0] - A[0, 0] * A[2, 1]) * inv_det
    out[0, 2] = (A[0, 1] * A[1, 2] - A[0, 2] * A[1, 1]) * inv_det
    out[1, 2] = (A[0, 2] * A[1, 0] - A[0, 0] * A[1, 2]) * inv_det
    out[2, 2] = (A[0, 0] * A[1, 1] - A[0, 1] * A[1, 0]) * inv_det


@cached_njit(boundscheck=False, error_model="numpy")
def momentum_map_about_z(theta, parents, placement_R, placement_p, axis_skew, axis, revolute,
                         levers, masses, total_mass, izz, subtree, out):
    """:func:`momentum_map` of a planar chaser whose every axis is z (B, 6, n), into ``out``.

    Only the x, y positions and the z inertias ``izz`` (n + 1,) enter; rows 2, 3, 4 are 0.
    """  # noqa: D417
    n = theta.shape[1]
    nb = n + 1
    R, p, Rf, Rm, KK = _scratch(n, axis_skew)
    com = np.empty((1, 3))
    cx = np.empty(nb)
    cy = np.empty(nb)
    out[:] = 0.0
    for b in range(theta.shape[0]):
        _com_row(theta, b, parents, placement_R, placement_p, axis_skew, axis, revolute,
                 levers, masses, total_mass, R, p, Rf, Rm, KK, com, 0)
        kw = 0.0
        for j in range(nb):
            cx[j] = p[j, 0] + (R[j, 0, 0] * levers[j, 0] + R[j, 0, 1] * levers[j, 1]
                               + R[j, 0, 2] * levers[j, 2])
            cy[j] = p[j, 1] + (R[j, 1, 0] * levers[j, 0] + R[j, 1, 1] * levers[j, 1]
                               + R[j, 1, 2] * levers[j, 2])
            rx, ry = cx[j] - com[0, 0], cy[j] - com[0, 1]
            kw += izz[j] + masses[j] * (rx * rx + ry * ry)
        for k in range(n):
            lx = ly = kt = 0.0
            for j in range(nb):
                if not subtree[k, j]:
                    continue
                m = masses[j]
                dx, dy = cx[j] - p[k + 1, 0], cy[j] - p[k + 1, 1]
                lx -= m * dy
                ly += m * dx
                kt += izz[j] + m * ((cx[j] - com[0, 0]) * dx + (cy[j] - com[0, 1]) * dy)
            w = -kt / kw
            out[b, 5, k] = w
            out[b, 0, k] = com[0, 1] * w - lx / total_mass
            out[b, 1, k] = -com[0, 0] * w - ly / total_mass
