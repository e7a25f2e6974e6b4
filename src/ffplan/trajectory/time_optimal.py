"""Time-optimal timing of a joint path under joint torque and rate limits (TOPP-RA).

With zero momentum the satellite's attitude, and so the end effector, depend only on the
geometry of the joint path (section 4): every timing of the same rows arrives at the same pose.
TOPP-RA (the ``toppra`` package, seidel solver) finds the fastest timing of the path θ(σ),
σ ∈ [0, 1], within the limits. The torques are the zero-momentum inverse dynamics of eq. 13
(:func:`~ffplan.dynamics.inverse.joint_torques`), τ = H*(θ)·θ̈ + C*(θ, θ̇)·θ̇. Along the path
θ̇ = θ'·σ̇ and θ̈ = θ''·σ̇² + θ'·σ̈, and τ is linear in θ̈ and quadratic in θ̇ (no gravity), so

    τ = a(σ)·σ̈ + b(σ)·σ̇²,   a = τ(θ, 0, θ'),   b = τ(θ, θ', θ''),

the second-order constraint TOPP-RA takes, with both coefficients from ffplan's own inverse
dynamics. The path stays the rows it was sampled at; only their times change. TOPP-RA keeps
σ̈ constant between rows and checks the limits at the rows (both ends of every interval, its
interpolation scheme): the torques of the retimed rows are computed again, with each
interval's σ̈ on both sides of every row, and the whole timing is stretched uniformly when
they exceed a limit (torques scale as 1/c², rates as 1/c), so the limits hold at every row
by construction, not by the solver's tolerance.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ffplan._types import FloatArray
from ffplan.dynamics.inverse import joint_torques
from ffplan.robot.chaser import ChaserModel

#: the most uniform stretches of the check after TOPP-RA (one is enough but for rounding)
_MAX_STRETCHES = 4


@dataclass(frozen=True)
class OptimalTiming:
    """The fastest timing of a sampled path.

    Attributes:
        t: (N,) times of the rows (s), from 0, increasing (not uniform).
        dtheta, ddtheta, tau: (N, n) joint rates, accelerations (the mean of the two
            intervals' at a row) and torques at the rows.
        peak_torque_ratio: the largest |τ|/limit with either interval's acceleration at a row.
        stretch: the uniform stretch applied after TOPP-RA (1.0: none was needed).
    """

    t: FloatArray
    dtheta: FloatArray
    ddtheta: FloatArray
    tau: FloatArray
    peak_torque_ratio: float
    stretch: float

    def report(self) -> dict[str, Any]:
        """The summary's record of the solve."""
        return {"gridpoints": int(self.t.size), "stretch": float(self.stretch),
                "one_sided_torque_ratio": float(self.peak_torque_ratio)}


def time_optimal(chaser: ChaserModel, theta: FloatArray, d_theta: FloatArray,
                 dd_theta: FloatArray, torque_limits: FloatArray,
                 velocity_limits: FloatArray) -> OptimalTiming:
    """The fastest rest-to-rest timing of the rows θ(σ_k), σ_k uniform in [0, 1].

    Args:
        chaser: the system.
        theta: (N, n) rows of the path (rad).
        d_theta: (N, n) dθ/dσ at the rows.
        dd_theta: (N, n) d²θ/dσ² at the rows.
        torque_limits: (n,) |τ| limits (N·m), finite and > 0.
        velocity_limits: (n,) |θ̇| limits (rad/s), > 0; ``inf`` where a joint has none.

    Raises:
        ValueError: TOPP-RA finds no timing (it reports the path uncontrollable).
    """
    sigma = np.linspace(0.0, 1.0, theta.shape[0])
    a = joint_torques(chaser, theta, np.zeros_like(d_theta), d_theta)
    b = joint_torques(chaser, theta, d_theta, dd_theta)
    from ffplan.trajectory._toppra import squared_path_rates  # toppra imports matplotlib

    x = squared_path_rates(sigma, d_theta, a, b, torque_limits, velocity_limits)
    u = np.diff(x) / (2.0 * np.diff(sigma))  # σ̈, constant between rows
    stretch = 1.0
    for _ in range(_MAX_STRETCHES):
        sd = np.sqrt(x)
        taus = [joint_torques(chaser, theta, d_theta * sd[:, None],
                              dd_theta * x[:, None] + d_theta * side[:, None])
                for side in (np.append(u, u[-1]), np.insert(u, 0, u[0]))]
        ratio = max(float(np.max(np.abs(tau) / torque_limits)) for tau in taus)
        rate = float(np.max(np.abs(d_theta) * sd[:, None] / velocity_limits))
        c = max(np.sqrt(ratio), rate)
        if c <= 1.0:
            break
        c *= 1.0 + 1e-12  # past the limit's rounding
        x, u, stretch = x / c**2, u / c**2, stretch * c
    else:
        raise ValueError(f"the retimed torques stay {ratio:.6g} times the limits")
    mid = np.concatenate([u[:1], 0.5 * (u[1:] + u[:-1]), u[-1:]])
    dtheta = d_theta * sd[:, None]
    ddtheta = dd_theta * x[:, None] + d_theta * mid[:, None]
    return OptimalTiming(t=_times(sigma, sd), dtheta=dtheta, ddtheta=ddtheta,
                         tau=joint_torques(chaser, theta, dtheta, ddtheta),
                         peak_torque_ratio=ratio, stretch=stretch)


def _times(sigma: FloatArray, sd: FloatArray) -> FloatArray:
    """Row times (s) of σ̇ at the rows, σ̈ constant between them: Δt = 2Δσ/(σ̇_k + σ̇_k+1)."""
    return np.concatenate([[0.0], np.cumsum(2.0 * np.diff(sigma) / (sd[1:] + sd[:-1]))])
