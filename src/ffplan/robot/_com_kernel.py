"""The system centre of mass in the base frame, row by row in compiled code (numba).

What :meth:`ffplan.robot.kinematics.BatchKinematics.center_of_mass` computes with NumPy, for
the planner's validity check, which places the base of a few candidates at a time (eq. 18):
there the NumPy version's per-call overhead was most of the check. Each
product is summed left to right in plain double arithmetic (no fused multiply-add), so a row's
result is the same on any machine and in any batch; NumPy's batched 3 × 3 products go through
the BLAS kernel of the CPU, so the two agree to rounding (a few 1e-17 m), not bit for bit.
"""

from __future__ import annotations

import math

import numpy as np

from ffplan._jit import cached_njit


@cached_njit(boundscheck=False, error_model="numpy")
def center_of_mass(theta, parents, placement_R, placement_p, axis_skew, axis, revolute,
                   levers, masses, total_mass, out):
    """Write the centre of mass (B, 3) of joint positions ``theta`` (B, n) into ``out``.

    Args:
        theta: joint positions (B, n).
        parents: Pinocchio parent of every joint (njoints,).
        placement_R: rotation of arm joint k's placement in its parent (n, 3, 3).
        placement_p: translation of that placement (n, 3).
        axis_skew: skew matrix of arm joint k's unit axis (n, 3, 3).
        axis: that unit axis (n, 3).
        revolute: whether arm joint k is revolute (n,).
        levers: CoM of body i (0 the base) in its joint frame (n + 1, 3).
        masses: mass of body i (n + 1,).
        total_mass: their sum.
        out: (B, 3), written.
    """
    n = theta.shape[1]
    R = np.empty((n + 1, 3, 3))
    p = np.empty((n + 1, 3))
    Rf = np.empty((3, 3))
    Rm = np.empty((3, 3))
    KK = np.empty((n, 3, 3))
    for k in range(n):
        for i in range(3):
            for j in range(3):
                KK[k, i, j] = (axis_skew[k, i, 0] * axis_skew[k, 0, j]
                               + axis_skew[k, i, 1] * axis_skew[k, 1, j]
                               + axis_skew[k, i, 2] * axis_skew[k, 2, j])
    for b in range(theta.shape[0]):
        for i in range(3):
            for j in range(3):
                R[0, i, j] = 1.0 if i == j else 0.0
            p[0, i] = 0.0
        for k in range(n):
            par = parents[k + 2] - 1
            for i in range(3):
                for j in range(3):
                    Rf[i, j] = (R[par, i, 0] * placement_R[k, 0, j]
                                + R[par, i, 1] * placement_R[k, 1, j]
                                + R[par, i, 2] * placement_R[k, 2, j])
                p[k + 1, i] = p[par, i] + (R[par, i, 0] * placement_p[k, 0]
                                           + R[par, i, 1] * placement_p[k, 1]
                                           + R[par, i, 2] * placement_p[k, 2])
            q = theta[b, k]
            if revolute[k]:
                s, c = math.sin(q), math.cos(q)
                for i in range(3):
                    for j in range(3):
                        eye = 1.0 if i == j else 0.0
                        Rm[i, j] = (eye + s * axis_skew[k, i, j]) + (1.0 - c) * KK[k, i, j]
                for i in range(3):
                    for j in range(3):
                        R[k + 1, i, j] = (Rf[i, 0] * Rm[0, j] + Rf[i, 1] * Rm[1, j]
                                          + Rf[i, 2] * Rm[2, j])
            else:
                for i in range(3):
                    for j in range(3):
                        R[k + 1, i, j] = Rf[i, j]
                    p[k + 1, i] += (Rf[i, 0] * axis[k, 0] + Rf[i, 1] * axis[k, 1]
                                    + Rf[i, 2] * axis[k, 2]) * q
        for i in range(3):
            acc = 0.0
            for j in range(n + 1):
                body = p[j, i] + (R[j, i, 0] * levers[j, 0] + R[j, i, 1] * levers[j, 1]
                                  + R[j, i, 2] * levers[j, 2])
                acc += body * masses[j]
            out[b, i] = acc / total_mass
