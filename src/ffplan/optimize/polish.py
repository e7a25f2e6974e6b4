"""The output samples of a steered path: their spacing, the exact polish, the clearance check.

The optimiser works on a few hundred constraint samples; trajectory.csv holds many more. On
exactly those output samples (the replay's own integration scheme) the final residuals are
polished by minimum-norm Newton steps to ~1e-12, and the continuous motion through them is
certified to keep the hard clearances (:func:`unproven_samples`).
"""

from __future__ import annotations

import numpy as np

from ffplan._types import FloatArray
from ffplan.optimize.problem import SteerProblem
from ffplan.simulation.certify import MotionCertifier
from ffplan.simulation.replay import attitude_along, final_attitude
from ffplan.trajectory.arrival_newton import (
    EnergyMetric,
    NewtonOptions,
    energy_hessian,
    free_variables,
    max_norm,
    newton,
)


def output_parameters(theta_path: FloatArray, sample_dt: float, max_joint_step_rad: float
                      ) -> tuple[FloatArray, float]:
    """(u of the output samples, nominal duration T0) for a path given on a fine grid.

    The output spacing keeps every joint's change between rows below ``max_joint_step_rad``
    (so linear interpolation between rows stays near the path), with at least 501 rows.
    """
    from ffplan.trajectory.timing import sample_times

    rate = np.max(np.abs(np.diff(theta_path, axis=0))) * (theta_path.shape[0] - 1)  # per u
    n = int(np.clip(np.ceil(rate / max_joint_step_rad), 500, 40000))
    T0 = n * sample_dt
    s = sample_times(np.array([0.0, T0]), sample_dt)
    return s / s[-1], T0


def polish(prob: SteerProblem, X: FloatArray, u_out: FloatArray, tol: float
           ) -> tuple[FloatArray, bool]:
    """Newton steps (minimum norm in the energy metric) on the output samples' residual.

    The engine is exact arrival's (:func:`ffplan.trajectory.arrival_newton.newton`), with the
    Jacobian of the optimiser's last linearisation kept.

    Returns:
        The polished variables, and whether the largest residual fell below ``tol`` (or
        within 1e3·tol after ten steps).
    """
    fine = prob.path.sample(u_out)
    J_att, J_ee, _ = prob.linearise(prob.evaluate(X, proximity=False))
    Q, _ = prob.path.energy_matrices()
    K, n = X.shape
    idx = free_variables(K, n, prob.free_goal)
    kind = prob.kind

    def variables(x: FloatArray) -> FloatArray:
        out = X.copy()
        out.reshape(-1)[idx] = x
        return out

    def residual(x: FloatArray) -> FloatArray:
        Xi = variables(x)
        att = final_attitude(prob.kin, fine.theta(Xi)[None], prob.att0)
        return np.concatenate([prob.attitude_residual(kind.element(np.asarray(att).reshape(-1))),
                               prob.ee_residual(Xi)])

    found = newton(X.reshape(-1)[idx], residual, np.vstack([J_att, J_ee])[:, idx],
                   EnergyMetric(H=energy_hessian(Q, n, idx)),
                   NewtonOptions(tol, 10, accept_tol=1e3 * tol, norm=max_norm))
    return variables(found.x), found.converged


def unproven_samples(certifier: MotionCertifier | None, prob: SteerProblem,
                     theta: FloatArray, u: FloatArray) -> FloatArray:
    """Path parameters to add where the hard clearances are not proven along the output path.

    The output samples theta (at parameters u) are replayed (the attitude by the replay's
    scheme) and the continuous motion through them certified; for every segment where the
    proof fails, its two ends and its middle are returned (empty: proven).
    """
    if certifier is None:
        return np.zeros(0)
    att = attitude_along(prob.kin, theta, prob.att0)
    # a capture's rows are uniform in time on [0, t_c] (obstacles on the target move, also
    # while the chaser waits at u = 0)
    t = None if prob.capture is None else np.linspace(0.0, prob.capture.timing.T, u.size)
    verdict = certifier.certify(theta, att, prob.task.r_cm) if t is None else \
        certifier.certify(theta, att, prob.task.r_cm, t)
    if verdict.collision_free:
        return np.zeros(0)
    seg = verdict.failed_segments
    seg = seg[seg < u.size - 1]
    return np.unique(np.concatenate([u[seg], u[seg + 1], 0.5 * (u[seg] + u[seg + 1])]))


def filled(u: FloatArray, theta: FloatArray, step: float) -> tuple[FloatArray, FloatArray]:
    """(u, θ) with rows inserted linearly so that no joint moves more than ``step`` between two."""
    per = np.maximum(1, np.ceil(np.max(np.abs(np.diff(theta, axis=0)), axis=1) / step))
    s = np.concatenate([[0.0], np.cumsum(per)])  # fine index of every coarse row
    fine = np.arange(int(s[-1]) + 1, dtype=float)
    u_f = np.interp(fine, s, u)
    th_f = np.column_stack([np.interp(fine, s, theta[:, j]) for j in range(theta.shape[1])])
    return u_f, th_f
