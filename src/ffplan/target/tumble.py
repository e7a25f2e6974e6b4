"""Torque-free rotation of a rigid body (Euler's equations), integrated on a fixed time grid.

State: the body rate ω_b (rad/s, in the body frame) and the unit quaternion q (x, y, z, w) of the
body's rotation since t = 0, so that its attitude is R(t) = R0·R(q(t)). Equations:

    I ω̇_b + ω_b × I ω_b = 0        (Euler, no torque)
    q̇ = ½ q ⊗ (ω_b, 0)             (Ṙ = R·[ω_b]×)

Integrator: classical RK4 with a fixed step h from t = 0, the quaternion normalised after every
step. The nodes t_k = k·h are computed once, in order, as far as a query reaches, so a node's
value never depends on which times were asked before; a time between t_k and t_(k+1) is one RK4
step of length t − t_k from node k (an answer depends on t alone, bit for bit). The arithmetic
is written out per component (no matrix product or reduction whose rounding could depend on
a batch's size): a time asked alone or in a batch gives the same bits.

Step: h = STEP_RAD / ω_max, where ω_max = √(2E / I_min) is the largest |ω_b| the motion can
reach (kinetic energy E, smallest principal moment I_min). The principal moments of a rigid body
keep the triangle inequality |I_j − I_k| ≤ I_i, so |ω̇_b| ≤ |ω_b|² and a step turns the body
rate by at most STEP_RAD of its own size.

Accuracy (``python benchmarks/target_accuracy.py``: a 5°/s spin about an oblique axis, 60 s, 718
nodes at the default step): the attitude is within 1.7e-11 rad of an axisymmetric body's closed
form, the body rate within 3.2e-13 rad/s; a triaxial body's inertial angular momentum R·I·ω_b
and kinetic energy drift by 4.5e-12 and 3.2e-13 relative. Halving the step cuts these 16×
(RK4's order).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from ffplan._types import FloatArray

#: largest body-rate turn (rad) of one integration step
STEP_RAD = 1e-2
#: longest step (s), for a body that barely turns
MAX_STEP_S = 0.5
#: most nodes one motion computes (a query beyond them is refused)
MAX_STEPS = 2_000_000

#: (q_x, q_y, q_z, q_w, ω_x, ω_y, ω_z): floats for the nodes, arrays for a batch of times
State = tuple[Any, ...]


def _derivative(J: Sequence[float], I_inv: Sequence[float], s: State) -> State:
    """(q̇, ω̇_b) of the module's equations, written out per component."""
    x, y, z, w, a, b, c = s
    Lx = J[0] * a + J[1] * b + J[2] * c
    Ly = J[3] * a + J[4] * b + J[5] * c
    Lz = J[6] * a + J[7] * b + J[8] * c
    tx, ty, tz = b * Lz - c * Ly, c * Lx - a * Lz, a * Ly - b * Lx  # ω_b × I ω_b
    return (0.5 * (w * a + y * c - z * b), 0.5 * (w * b + z * a - x * c),
            0.5 * (w * c + x * b - y * a), -0.5 * (x * a + y * b + z * c),
            -(I_inv[0] * tx + I_inv[1] * ty + I_inv[2] * tz),
            -(I_inv[3] * tx + I_inv[4] * ty + I_inv[5] * tz),
            -(I_inv[6] * tx + I_inv[7] * ty + I_inv[8] * tz))


def _rk4_step(J: Sequence[float], I_inv: Sequence[float], s: State, h: Any) -> State:
    """One RK4 step of length h (s; a float or one per state), the quaternion normalised."""
    k1 = _derivative(J, I_inv, s)
    k2 = _derivative(J, I_inv, tuple(v + 0.5 * h * d for v, d in zip(s, k1, strict=True)))
    k3 = _derivative(J, I_inv, tuple(v + 0.5 * h * d for v, d in zip(s, k2, strict=True)))
    k4 = _derivative(J, I_inv, tuple(v + h * d for v, d in zip(s, k3, strict=True)))
    out = tuple(v + h / 6.0 * (d1 + 2.0 * d2 + 2.0 * d3 + d4)
                for v, d1, d2, d3, d4 in zip(s, k1, k2, k3, k4, strict=True))
    norm = (out[0] * out[0] + out[1] * out[1] + out[2] * out[2] + out[3] * out[3]) ** 0.5
    return (out[0] / norm, out[1] / norm, out[2] / norm, out[3] / norm, *out[4:])


class Tumble:
    """The torque-free rotation of one body from a body rate at t = 0.

    Args:
        inertia: (3, 3) inertia tensor about the CoM in the body frame (kg·m²), symmetric
            positive definite with principal moments that keep the triangle inequality.
        omega_b0: (3,) body rate at t = 0 (rad/s, body frame).
        step_rad: largest body-rate turn (rad) of one step (the step h, module docstring).
    """

    def __init__(self, inertia: FloatArray, omega_b0: FloatArray, step_rad: float = STEP_RAD
                 ) -> None:
        self._I = tuple(float(v) for v in np.asarray(inertia, dtype=float).reshape(9))
        self._I_inv = tuple(float(v) for v in np.linalg.inv(inertia).reshape(9))
        w0 = tuple(float(v) for v in omega_b0)
        energy2 = float(w0 @ np.asarray(inertia) @ np.asarray(w0))  # 2E (kg·m²/s²)
        omega_max = math.sqrt(energy2 / float(np.linalg.eigvalsh(inertia)[0]))
        self.h = MAX_STEP_S if omega_max == 0.0 else min(MAX_STEP_S, step_rad / omega_max)
        self._nodes: list[State] = [(0.0, 0.0, 0.0, 1.0, *w0)]
        self._array: FloatArray = np.array(self._nodes)

    def _extend(self, k: int) -> None:
        """Compute the nodes up to index k (each from the one before, in order)."""
        if k >= MAX_STEPS:
            raise ValueError(f"t = {k * self.h:.6g} s needs {k} steps of {self.h:.3g} s; the "
                             f"target's rotation is integrated for at most {MAX_STEPS} steps "
                             f"({MAX_STEPS * self.h:.6g} s at this spin)")
        if k < len(self._nodes):
            return
        while len(self._nodes) <= k:
            self._nodes.append(_rk4_step(self._I, self._I_inv, self._nodes[-1], self.h))
        self._array = np.array(self._nodes)

    def state(self, t: FloatArray) -> tuple[FloatArray, FloatArray]:
        """The rotation since t = 0 as quaternions (T, 4) and the body rates (T, 3) at t (s).

        Args:
            t: (T,) times, ≥ 0 s.
        """
        k = np.floor(t / self.h).astype(np.int64)
        k = np.where(k * self.h > t, k - 1, k)  # t just below a node rounds down correctly
        self._extend(int(k.max(initial=0)))
        start = self._array[k]
        s = _rk4_step(self._I, self._I_inv, tuple(start.T), t - k * self.h)
        out = np.stack(s, axis=-1)
        return out[:, :4], out[:, 4:]
