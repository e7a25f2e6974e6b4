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
from ffplan.trajectory.arrival_newton import DiagonalMetric, NewtonOptions, Stop, newton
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


@dataclass(frozen=True)
class BumpBasis:
    """The bumps of one round: on the output samples and at the coarse samples.

    Attributes:
        phi_fine: (N, K) bumps on the output samples (through the spline).
        u_coarse: path parameter of the coarse samples.
        dphi_coarse: (M, K) bump slopes d/du at the coarse samples.
        coarse: indices of the coarse samples among the output samples.
    """

    phi_fine: FloatArray
    u_coarse: FloatArray
    dphi_coarse: FloatArray
    coarse: IntArray


@dataclass(frozen=True)
class Coefficients:
    """Outcome of :func:`solve_coefficients`.

    Attributes:
        C: (K, n) the coefficients.
        iterations: Gauss–Newton iterations and polish steps.
        converged: the residual of every output sample is within the tolerance.
        reason: why not ("" when it is).
        too_far: the correction would move a joint by more than ``max_correction_rad``
            (finer bumps need about as much motion).
    """

    C: FloatArray
    iterations: int
    converged: bool
    reason: str = ""
    too_far: bool = False


def solve_coefficients(res: AttitudeResidual, base_fine: FloatArray, basis: BumpBasis,
                       active: BoolArray, opts: ArrivalOptions, weight: FloatArray
                       ) -> Coefficients:
    """Bump coefficients that cancel the attitude residual of base + Φ·C.

    Gauss–Newton on the coarse path, then polishing with the residual of every sample (the
    coarse J is accurate to its spacing²), both :func:`~.arrival_newton.newton` on the active
    coefficients. Steps are the minimum of Σ (weight_k·ΔC_kj)² that cancel the linearised
    residual.

    Args:
        res: the attitude residual of a path.
        base_fine: (N, n) path to correct, on the output samples, rad.
        basis: the bumps.
        active: (K, n) bumps that may move.
        opts: solver settings.
        weight: (K,) step weight of each bump.
    """
    phi_fine, u_coarse, dphi_coarse, coarse = (basis.phi_fine, basis.u_coarse,
                                               basis.dphi_coarse, basis.coarse)
    coarse_path = _Corrected(res, base_fine[coarse], phi_fine[coarse], active)
    fine_path = _Corrected(res, base_fine, phi_fine, active)
    idx = coarse_path.idx

    def jacobian(x: FloatArray, r: FloatArray) -> FloatArray:
        G = res.jacobian(coarse_path.path(x), u_coarse, coarse_path.phi, dphi_coarse, r,
                         opts.fd_step_rad)
        return np.asarray(G.reshape(res.dim, -1)[:, idx])

    def too_far(x: FloatArray) -> bool:
        return float(np.max(np.abs(coarse_path.correction(x)))) > opts.max_correction_rad

    metric = DiagonalMetric(np.repeat(weight, active.shape[1])[idx])
    gn = newton(np.zeros(idx.size), coarse_path.residual, jacobian, metric,
                NewtonOptions(0.1 * opts.tol_rad, opts.max_iterations,
                              max_step=opts.max_step_rad, backtracks=12), reject=too_far)
    C, size = coarse_path.coefficients(gn.x), np.linalg.norm(gn.r)
    if gn.stop is Stop.NO_DESCENT:
        return Coefficients(C, gn.iterations, False,
                            f"no descent (attitude residual {size:.3g} rad)")
    if gn.stop is Stop.REJECTED:
        return Coefficients(C, gn.iterations, False, (
            f"the correction would move a joint by more than {opts.max_correction_rad:g} rad "
            f"(attitude residual {np.rad2deg(size):.3g}° left)"), too_far=True)
    fine = newton(gn.x, fine_path.residual, gn.J, metric,
                  NewtonOptions(opts.tol_rad, 8, accept_tol=10 * opts.tol_rad))
    C, it = fine_path.coefficients(fine.x), gn.iterations + fine.steps
    if not fine.converged:
        return Coefficients(C, it, False,
                            f"attitude residual {np.linalg.norm(fine.r):.3g} rad remains")
    return Coefficients(C, it, True)


class _Corrected:
    """The path base + Φ·C on some samples, of the active coefficients x (the free C_kj)."""

    def __init__(self, res: AttitudeResidual, base: FloatArray, phi: FloatArray,
                 active: BoolArray) -> None:
        self.res, self.base, self.phi, self.shape = res, base, phi, active.shape
        self.idx = np.flatnonzero(active.reshape(-1))  # C is (K, n), flattened row-major

    def coefficients(self, x: FloatArray) -> FloatArray:
        """C (K, n): x on the active bumps, 0 elsewhere."""
        C = np.zeros(self.shape)
        C.reshape(-1)[self.idx] = x
        return C

    def correction(self, x: FloatArray) -> FloatArray:
        """Φ·C on the samples."""
        return np.asarray(self.phi @ self.coefficients(x))

    def path(self, x: FloatArray) -> FloatArray:
        """The corrected path base + Φ·C on the samples."""
        return np.asarray(self.base + self.correction(x))

    def residual(self, x: FloatArray) -> FloatArray:
        """The attitude residual at the path's end."""
        return np.asarray(self.res(self.path(x)[None])[0])
