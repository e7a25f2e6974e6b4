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


@cached_njit(boundscheck=False, error_model="numpy", inline="always")
def _com_row(theta, b, parents, placement_R, placement_p, axis_skew, axis, revolute, levers,
             masses, total_mass, R, p, Rf, Rm, KK, out, ob):
    """Row b of ``theta``'s centre of mass into ``out[ob]`` (scratch R, p, Rf, Rm; KK: K²)."""
    n = theta.shape[1]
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
        out[ob, i] = acc / total_mass


@cached_njit(boundscheck=False, error_model="numpy")
def _scratch(n, axis_skew):
    """R, p, Rf, Rm and K² (K: each axis' skew matrix) of :func:`_com_row`."""
    KK = np.empty((n, 3, 3))
    for k in range(n):
        for i in range(3):
            for j in range(3):
                KK[k, i, j] = (axis_skew[k, i, 0] * axis_skew[k, 0, j]
                               + axis_skew[k, i, 1] * axis_skew[k, 1, j]
                               + axis_skew[k, i, 2] * axis_skew[k, 2, j])
    return np.empty((n + 1, 3, 3)), np.empty((n + 1, 3)), np.empty((3, 3)), np.empty((3, 3)), KK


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
    R, p, Rf, Rm, KK = _scratch(theta.shape[1], axis_skew)
    for b in range(theta.shape[0]):
        _com_row(theta, b, parents, placement_R, placement_p, axis_skew, axis, revolute,
                 levers, masses, total_mass, R, p, Rf, Rm, KK, out, b)


@cached_njit(boundscheck=False, error_model="numpy")
def planar_configurations(theta, psi, r_cm, lower, upper, parents, placement_R, placement_p,
                          axis_skew, axis, revolute, levers, masses, total_mass, q, ok):
    """Eq. 23 and eq. 18 for planar states: within the limits, and q with the base placed.

    Row b: ``ok[b]`` whether lower < θ < upper for every joint; ``q[b]`` = [x, y, cos ψ,
    sin ψ, θ] with (x, y) = r_cm − R(ψ)·CoM(θ), the arithmetic of
    ``FreeFloatingSystem.configurations`` (``np.einsum("bij,bj->bi")`` sums the products of
    columns 0 and 2 first, then column 1: the same here), for the rows within the limits.

    ``parents`` … ``total_mass`` are those of :func:`center_of_mass`; θ: (B, n), ψ: (B,),
    r_cm: (3,), lower and upper: (n,); q (B, 4 + n) and ok (B,) are written.
    """  # noqa: D417
    n = theta.shape[1]
    R, p, Rf, Rm, KK = _scratch(n, axis_skew)
    com = np.empty((1, 3))
    for b in range(theta.shape[0]):
        inside = True
        for k in range(n):
            if not (theta[b, k] > lower[k] and theta[b, k] < upper[k]):
                inside = False
        ok[b] = inside
        if not inside:
            continue
        _com_row(theta, b, parents, placement_R, placement_p, axis_skew, axis, revolute,
                 levers, masses, total_mass, R, p, Rf, Rm, KK, com, 0)
        c, s = math.cos(psi[b]), math.sin(psi[b])
        q[b, 0] = r_cm[0] - ((c * com[0, 0] + 0.0 * com[0, 2]) + -s * com[0, 1])
        q[b, 1] = r_cm[1] - ((s * com[0, 0] + 0.0 * com[0, 2]) + c * com[0, 1])
        q[b, 2], q[b, 3] = c, s
        for k in range(n):
            q[b, 4 + k] = theta[b, k]
