"""The 2D articulated-body algorithm unrolled for a base and two revolute links in series.

The paper's chaser (a satellite and a two-link arm in its plane) spends most of its planning
time in forward dynamics. :func:`ffplan.dynamics._aba_planar.aba` is written for any tree of
bodies and keeps its intermediate quantities in scratch arrays; here the same algorithm is
unrolled for bodies 0 (the base), 1 (parent 0) and 2 (parent 1), both revolute, with every
quantity a local scalar (the compiler keeps them in registers). Every floating-point operation
of the general kernel is kept, in its order, products by the zero entries of the joint axes
included: the results are the general kernel's to the last bit
(``tests/dynamics/test_aba_kernels.py``).
"""

from __future__ import annotations

import math

from ffplan._jit import cached_njit

REVOLUTE = 1  # as ffplan.dynamics.rigid_body.REVOLUTE


@cached_njit()
def applies(parent, joint):
    """Whether bodies (parent, joint) are a base and two revolute links in series."""
    return (parent.shape[0] == 3 and parent[1] == 0 and parent[2] == 1
            and joint[1] == REVOLUTE and joint[2] == REVOLUTE)


@cached_njit(boundscheck=False, error_model="numpy", inline="always")
def angle(frame, b, q):
    """The turn of revolute body b in its parent at joint position q (rad)."""
    return frame[b, 0] + frame[b, 5] * q


@cached_njit(boundscheck=False, error_model="numpy", inline="always")
def _link(w, tx, ty, c, s, qd, s0, px, py):
    """Transform, velocity and velocity product c = v × (S q̇) of a revolute body.

    ``c``, ``s``: cos and sin of its :func:`angle`; ``s0``: its axis (±1 about z); ``px``,
    ``py``: its joint's position in the parent.
    """
    s1, s2 = 0.0, 0.0
    r0, r1 = s * px - c * py, c * px + s * py
    w1 = w + s0 * qd
    v1x = r0 * w + c * tx + s * ty + s1 * qd
    v1y = r1 * w - s * tx + c * ty + s2 * qd
    cb1 = -w1 * s2 * qd + s0 * qd * v1y
    cb2 = w1 * s1 * qd - s0 * qd * v1x
    return r0, r1, w1, v1x, v1y, cb1, cb2


@cached_njit(boundscheck=False, error_model="numpy", inline="always")
def _bias(inertia, w1, v1x, v1y):
    """The bias force p = v ×* (I v) of a body of inertia (9, row-major)."""
    hx = inertia[3] * w1 + inertia[4] * v1x + inertia[5] * v1y
    hy = inertia[6] * w1 + inertia[7] * v1x + inertia[8] * v1y
    return v1x * hy - v1y * hx, -w1 * hy, w1 * hx


@cached_njit(boundscheck=False, error_model="numpy", inline="always")
def _articulate(IA, pA, cb1, cb2, S0, tau):
    """Body b's articulated inertia IA (9, row-major) and bias pA less its joint.

    Returns U, 1/D, u, the inertia and bias handed to the parent before the transform
    (IA − U·Uᵀ/D and pA + U·u/D + IA·c), in the order of the general kernel.
    """
    S1, S2 = 0.0, 0.0
    a00, a01, a02, a10, a11, a12, a20, a21, a22 = IA
    U0 = a00 * S0 + a01 * S1 + a02 * S2
    U1 = a10 * S0 + a11 * S1 + a12 * S2
    U2 = a20 * S0 + a21 * S1 + a22 * S2
    D = 1.0 / (S0 * U0 + S1 * U1 + S2 * U2)
    u = tau - (S0 * pA[0] + S1 * pA[1] + S2 * pA[2])
    ud = u * D
    a00 -= U0 * U0 * D
    a01 -= U0 * U1 * D
    a02 -= U0 * U2 * D
    a11 -= U1 * U1 * D
    a12 -= U1 * U2 * D
    a22 -= U2 * U2 * D
    a10, a20, a21 = a01, a02, a12
    r0 = pA[0] + U0 * ud
    r0 += a00 * 0.0
    r0 += a01 * cb1
    r0 += a02 * cb2
    r1 = pA[1] + U1 * ud
    r1 += a10 * 0.0
    r1 += a11 * cb1
    r1 += a12 * cb2
    r2 = pA[2] + U2 * ud
    r2 += a20 * 0.0
    r2 += a21 * cb1
    r2 += a22 * cb2
    return (U0, U1, U2), D, u, (a00, a01, a02, a10, a11, a12, a20, a21, a22), (r0, r1, r2)


@cached_njit(boundscheck=False, error_model="numpy", inline="always")
def _to_parent(P, pP, IA, r, c, s, r0, r1):
    """The parent's IA and pA after adding Xᵀ·IA·X and Xᵀ·r (upper triangle, mirrored)."""
    a00, a01, a02, a10, a11, a12, a20, a21, a22 = IA
    m00 = a00 + a01 * r0 + a02 * r1
    m01 = a01 * c - a02 * s
    m02 = a01 * s + a02 * c
    m10 = a10 + a11 * r0 + a12 * r1
    m11 = a11 * c - a12 * s
    m12 = a11 * s + a12 * c
    m20 = a20 + a21 * r0 + a22 * r1
    m21 = a21 * c - a22 * s
    m22 = a21 * s + a22 * c
    p00, p01, p02, _, p11, p12, _, _, p22 = P
    p00 += m00 + r0 * m10 + r1 * m20
    p01 += m01 + r0 * m11 + r1 * m21
    p02 += m02 + r0 * m12 + r1 * m22
    p11 += c * m11 - s * m21
    p12 += c * m12 - s * m22
    p22 += s * m12 + c * m22
    q0 = pP[0] + (r[0] + r0 * r[1] + r1 * r[2])
    q1 = pP[1] + (c * r[1] - s * r[2])
    q2 = pP[2] + (s * r[1] + c * r[2])
    return (p00, p01, p02, p01, p11, p12, p02, p12, p22), (q0, q1, q2)


@cached_njit(boundscheck=False, error_model="numpy", inline="always")
def _inertia(inertia, b):
    return (inertia[b, 0, 0], inertia[b, 0, 1], inertia[b, 0, 2], inertia[b, 1, 0],
            inertia[b, 1, 1], inertia[b, 1, 2], inertia[b, 2, 0], inertia[b, 2, 1],
            inertia[b, 2, 2])


@cached_njit(boundscheck=False, error_model="numpy", inline="always")
def constants(frame, inertia):
    """What :func:`accelerations` reads of the bodies, as one tuple of floats (registers)."""
    return ((frame[1, 5], frame[1, 1], frame[1, 2]), (frame[2, 5], frame[2, 1], frame[2, 2]),
            _inertia(inertia, 0), _inertia(inertia, 1), _inertia(inertia, 2))


@cached_njit(boundscheck=False, error_model="numpy", inline="always")
def _solve3(A, r):
    """A·x = r for symmetric positive-definite A (9, row-major): ``spd_solve``'s Cholesky."""
    a00, _, _, a10, a11, _, a20, a21, a22 = A
    l00 = math.sqrt(a00)  # A = L·Lᵀ, column by column
    l10, l20 = a10 / l00, a20 / l00
    l11 = math.sqrt(a11 - l10 * l10)
    l21 = (a21 - l20 * l10) / l11
    l22 = math.sqrt((a22 - l20 * l20) - l21 * l21)
    y0 = r[0] / l00  # L·y = r
    y1 = (r[1] - l10 * y0) / l11
    y2 = ((r[2] - l20 * y0) - l21 * y1) / l22
    x2 = y2 / l22  # Lᵀ·x = y
    x1 = (y1 - l21 * x2) / l11
    x0 = ((y0 - l10 * x1) - l20 * x2) / l00
    return x0, x1, x2


@cached_njit(boundscheck=False, error_model="numpy", inline="always")
def _accelerate(al, c, s, r0, r1, cb1, cb2, U, D, u, S0):
    """Joint acceleration and spatial acceleration of a revolute body from its parent's."""
    S1, S2 = 0.0, 0.0
    a0 = al[0]
    a1 = r0 * al[0] + c * al[1] + s * al[2] + cb1
    a2 = r1 * al[0] - s * al[1] + c * al[2] + cb2
    qdd = (u - (U[0] * a0 + U[1] * a1 + U[2] * a2)) * D
    return qdd, (a0 + S0 * qdd, a1 + S1 * qdd, a2 + S2 * qdd)


@cached_njit(boundscheck=False, error_model="numpy", inline="always")
def aba(theta, v, tau, acc, frame, inertia):
    """Write into ``acc`` the accelerations (nv = 5,) of the base and two revolute links.

    Arguments as :func:`ffplan.dynamics._aba_planar.aba` (no parents, joints or scratch: the
    bodies are those of :func:`applies`).
    """
    a1, a2 = angle(frame, 1, theta[0]), angle(frame, 2, theta[1])
    out = accelerations(math.cos(a1), math.sin(a1), math.cos(a2), math.sin(a2),
                        (v[0], v[1], v[2], v[3], v[4]), (tau[0], tau[1]),
                        constants(frame, inertia))
    for j in range(5):
        acc[j] = out[j]


@cached_njit(boundscheck=False, error_model="numpy", inline="always")
def accelerations(c1, s1, c2, s2, v, tau, bodies):
    """:func:`aba` given the cos and sin of both links' :func:`angle` (no call in it).

    Args:
        c1: cos of link 1's turn.
        s1: its sin.
        c2: cos of link 2's turn.
        s2: its sin.
        v: the velocities (5 floats).
        tau: the joint torques (2 floats).
        bodies: :func:`constants`.

    Returns:
        the accelerations (5 floats).
    """
    (ax1, px1, py1), (ax2, px2, py2), I0, I1, I2 = bodies
    w0, vx0, vy0 = v[2], v[0], v[1]
    x1, y1, w1, vx1, vy1, cb11, cb12 = _link(w0, vx0, vy0, c1, s1, v[3], ax1, px1, py1)
    x2, y2, w2, vx2, vy2, cb21, cb22 = _link(w1, vx1, vy1, c2, s2, v[4], ax2, px2, py2)
    p0 = _bias(I0, w0, vx0, vy0)
    p1 = _bias(I1, w1, vx1, vy1)
    p2 = _bias(I2, w2, vx2, vy2)
    U2, D2, u2, IA2, r2 = _articulate(I2, p2, cb21, cb22, ax2, tau[1])
    IA1, p1 = _to_parent(I1, p1, IA2, r2, c2, s2, x2, y2)
    U1, D1, u1, IA1, r1 = _articulate(IA1, p1, cb11, cb12, ax1, tau[0])
    IA0, p0 = _to_parent(I0, p0, IA1, r1, c1, s1, x1, y1)
    a0 = _solve3(IA0, (-p0[0], -p0[1], -p0[2]))
    qdd1, a1 = _accelerate(a0, c1, s1, x1, y1, cb11, cb12, U1, D1, u1, ax1)
    qdd2, _ = _accelerate(a1, c2, s2, x2, y2, cb21, cb22, U2, D2, u2, ax2)
    return a0[1], a0[2], a0[0], qdd1, qdd2
