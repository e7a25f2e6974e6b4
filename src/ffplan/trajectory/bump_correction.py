"""The correction exact arrival adds to a joint path: smooth bumps and their coefficients.

The perturbation Σ c_kj φ_k(u) e_j is built from overlapping cos⁴ bumps φ_k on the path
parameter u ∈ [0, 1], which vanish with zero slope and curvature at both ends, so the corrected
path keeps its end points and stays at rest there. Its coefficients are solved for by
Gauss–Newton with minimum-norm (optionally weighted) steps on a coarse copy of the path, so
that the replayed final attitude equals the goal. The Jacobian is the first variation of the
attitude ODE (the momentum map's derivative by finite differences, all joints in one batched
call, :class:`AttitudeResidual`); the residual of every output sample then polishes the
coefficients. The procedure around it (ramps, rounds, checks) is :mod:`exact_arrival`'s.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.interpolate import CubicSpline

from ffplan._types import BoolArray, FloatArray, IntArray
from ffplan.trajectory.attitude_residual import AttitudeResidual


@dataclass(frozen=True)
class ArrivalOptions:
    """Settings of the exact-arrival correction.

    Attributes:
        bump_counts: bumps per joint of the first round of each attempt; the minimum-norm
            correction of another basis is another path, which may clear what one hit.
        max_rounds: rounds per attempt; each doubles the bumps and drops those that took the
            path into a collision or past a joint limit in an earlier round.
        max_iterations: Gauss–Newton iterations per round.
        tol_rad: attitude residual (rad) at which the correction has converged.
        max_step_rad: largest change of one bump coefficient per iteration (rad).
        max_correction_rad: largest joint deviation (rad) the correction may reach.
        coarse_samples: samples of the coarse path used for the Jacobian.
        fd_step_rad: finite-difference step of the momentum map's derivative (rad).
        clearance_weight_m: "near an obstacle" for the fallbacks of the plain minimum-norm
            corrections: (a) only bumps after the uncorrected path's last sample closer than
            this to an obstacle (the path up to it, and so the attitude along it, stays as
            planned); (b) steps weighted so that bumps whose support passes closer than this
            move less: weight 1 + max over the support of φ·(this / distance)². 0 turns both
            off.
        weighted_first: try the weighted steps first.
    """

    bump_counts: tuple[int, ...] = (4, 6, 3, 5)
    max_rounds: int = 4
    max_iterations: int = 30
    tol_rad: float = 1e-11
    max_step_rad: float = 0.2
    max_correction_rad: float = 2.0
    coarse_samples: int = 600
    fd_step_rad: float = 1e-6
    clearance_weight_m: float = 0.05
    weighted_first: bool = False


def smoothstep5(u: FloatArray) -> FloatArray:
    """Quintic ramp 0 → 1 on [0, 1] with zero slope and curvature at both ends."""
    u = np.clip(u, 0.0, 1.0)
    return u**3 * (10.0 + u * (-15.0 + 6.0 * u))


def bumps(u: FloatArray, count: int) -> tuple[FloatArray, FloatArray]:
    """``count`` overlapping cos⁴ bumps on [0, 1] and their slopes d/du, each (N, count).

    Bump k is centred at (k+1)/(count+1) with half-width 1/(count+1); every bump vanishes to
    third order at the ends of its support, so at both ends of the path.
    """
    u = np.asarray(u, dtype=float)
    h = 1.0 / (count + 1)
    x = (u[:, None] - h * np.arange(1, count + 1)[None, :]) / h
    inside = np.abs(x) < 1.0 - 1e-12  # exactly zero at the ends of the support
    c, sn = np.cos(0.5 * np.pi * x), np.sin(0.5 * np.pi * x)
    value = np.where(inside, c**4, 0.0)
    slope = np.where(inside, -2.0 * np.pi / h * c**3 * sn, 0.0)
    return value, slope


def spline_at(t_path: FloatArray, values: FloatArray, s: FloatArray) -> FloatArray:
    """The clamped spline of :func:`time_parametrize`, sampled at ``s`` (linear in values)."""
    return np.asarray(CubicSpline(t_path, values, axis=0, bc_type="clamped")(s))


def active_bumps(phi_fine: FloatArray, bad: BoolArray) -> BoolArray:
    """(K, n) bumps whose support touches no bad sample of their joint.

    A collision marks every joint of its sample, a joint-limit violation only that joint.
    """
    support = (phi_fine > 1e-12).astype(float)  # (N, K)
    return np.asarray(np.einsum("nk,nj->kj", support, bad.astype(float)) == 0.0)


def solve_coefficients(res: AttitudeResidual, base_fine: FloatArray, phi_fine: FloatArray,
                       u_coarse: FloatArray, dphi_coarse: FloatArray, active: BoolArray,
                       coarse: IntArray, opts: ArrivalOptions, weight: FloatArray
                       ) -> tuple[FloatArray, int, bool, str]:
    """Bump coefficients that cancel the attitude residual of base + Φ·C.

    Gauss–Newton on the coarse path, then polishing with the residual of every sample. Steps
    are the minimum of Σ (weight_k·ΔC_kj)² that cancel the linearised residual.

    Args:
        res: the attitude residual of a path.
        base_fine: (N, n) path to correct, on the output samples, rad.
        phi_fine: (N, K) bumps on the output samples (through the spline).
        u_coarse: path parameter of the coarse samples.
        dphi_coarse: (M, K) bump slopes d/du at the coarse samples.
        active: (K, n) bumps that may move.
        coarse: indices of the coarse samples among the output samples.
        opts: solver settings.
        weight: (K,) step weight of each bump.

    Returns:
        coefficients (K, n), iterations, success, reason.
    """
    solver = _MinNormSolver(res, base_fine[coarse], phi_fine[coarse], u_coarse, dphi_coarse,
                            active, opts, weight)
    C, J, it, why = solver.gauss_newton()
    if why:
        return C, it, False, why
    return solver.polish(C, J, it, base_fine, phi_fine)


class _MinNormSolver:
    """Gauss–Newton with weighted minimum-norm steps on the active bump coefficients."""

    def __init__(self, res: AttitudeResidual, base_c: FloatArray, phi_c: FloatArray,
                 u_coarse: FloatArray, dphi_coarse: FloatArray, active: BoolArray,
                 opts: ArrivalOptions, weight: FloatArray) -> None:
        self.res, self.opts = res, opts
        self.base_c, self.phi_c, self.u_coarse, self.dphi_coarse = (base_c, phi_c, u_coarse,
                                                                    dphi_coarse)
        self.shape = active.shape
        self.idx = np.flatnonzero(active.reshape(-1))
        self.w = np.repeat(weight, self.shape[1])[self.idx]  # C is (K, n), flattened row-major

    def min_norm(self, J: FloatArray, r: FloatArray) -> FloatArray:
        """The step of least weighted norm with J·step = r."""
        return np.asarray(np.linalg.lstsq(J / self.w, r, rcond=None)[0] / self.w)

    def coarse_path(self, C: FloatArray) -> FloatArray:
        """The corrected coarse path (M, n)."""
        return self.base_c + self.phi_c @ C

    def jac(self, C: FloatArray, r: FloatArray) -> FloatArray:
        """Jacobian (dim, active) of the residual in the active coefficients."""
        res = self.res
        G = res.jacobian(self.coarse_path(C), self.u_coarse, self.phi_c, self.dphi_coarse, r,
                         self.opts.fd_step_rad)
        return G.reshape(res.dim, -1)[:, self.idx]

    def gauss_newton(self) -> tuple[FloatArray, FloatArray, int, str]:
        """Coefficients, their Jacobian, iterations, and why it failed (empty: it did not)."""
        opts, idx = self.opts, self.idx
        C = np.zeros(self.shape)
        r = self.res(self.coarse_path(C)[None])[0]
        J = self.jac(C, r)
        it = 0
        for it in range(1, opts.max_iterations + 1):  # noqa: B007
            if np.linalg.norm(r) < 0.1 * opts.tol_rad:
                break
            step = -self.min_norm(J, r)
            big = np.max(np.abs(step))
            if big > opts.max_step_rad:
                step *= opts.max_step_rad / big
            for _ in range(12):
                trial = C.copy()
                trial.reshape(-1)[idx] += step
                r_t = self.res(self.coarse_path(trial)[None])[0]
                if np.linalg.norm(r_t) < np.linalg.norm(r):
                    C, r = trial, r_t
                    J = self.jac(C, r)
                    break
                step *= 0.5
            else:
                return C, J, it, f"no descent (attitude residual {np.linalg.norm(r):.3g} rad)"
            dev = float(np.max(np.abs(self.phi_c @ C)))
            if dev > opts.max_correction_rad:
                return C, J, it, (f"the correction would move a joint by more than "
                                  f"{opts.max_correction_rad:g} rad (attitude residual "
                                  f"{np.rad2deg(np.linalg.norm(r)):.3g}° left)")
        return C, J, it, ""

    def polish(self, C: FloatArray, J: FloatArray, it: int, base_fine: FloatArray,
               phi_fine: FloatArray) -> tuple[FloatArray, int, bool, str]:
        """Newton steps against every output sample (the coarse J is accurate to its spacing²)."""
        tol = self.opts.tol_rad
        fine = base_fine + phi_fine @ C
        for _ in range(8):
            r_f = self.res(fine[None])[0]
            if np.linalg.norm(r_f) < tol:
                return C, it, True, ""
            C.reshape(-1)[self.idx] -= self.min_norm(J, r_f)
            fine = base_fine + phi_fine @ C
            it += 1
        r_f = self.res(fine[None])[0]
        ok = bool(np.linalg.norm(r_f) < 10 * tol)
        return C, it, ok, "" if ok else f"attitude residual {np.linalg.norm(r_f):.3g} rad remains"
