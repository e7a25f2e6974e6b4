"""The optimiser's variables: a clamped cubic B-spline joint path from the start joints to the goal.

θ(u) = Σ_m N_m(u)·P_m on u ∈ [0, 1]. The first three control points are the start joints and
the last three the goal joints plus a shift Δg, so the path is at rest with zero acceleration at
both ends whatever the variables are. A path with a free end (``free_end``: a capture, which
arrives moving) has only its last control point at the goal: its end tangent θ'(1) is then
3·(n_ctrl − 3)·(P_last − P_last−1), set by the free control point before it. The variables are
X (K, n): the K − 1 free control points
and, as the last row, Δg (which lets a redundant arm slide along its inverse-kinematics
manifold; it is held at zero when the goal joints are fixed). The path is linear in X:
θ(u) = θ₀(u) + Φ(u)·X with one scalar basis Φ (N, K) shared by every joint.

By the convex-hull property of B-splines, control points within the joint limits keep the whole
path within them: the limits are box constraints on X, exact at every u.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from scipy.interpolate import BSpline

from ffplan._types import FloatArray

DEGREE = 3


@lru_cache(maxsize=4)
def _gauss_legendre(n: int) -> tuple[FloatArray, FloatArray]:
    """Gauss–Legendre nodes and weights on [0, 1]."""
    u, w = np.polynomial.legendre.leggauss(n)
    return 0.5 * (u + 1.0), 0.5 * w


def _knots(n_ctrl: int) -> FloatArray:
    inner = np.linspace(0.0, 1.0, n_ctrl - DEGREE + 1)
    return np.concatenate([np.zeros(DEGREE), inner, np.ones(DEGREE)])


def _design(knots: FloatArray, n_ctrl: int, u: FloatArray, order: int) -> FloatArray:
    """(N, n_ctrl) values of the basis functions' ``order``-th derivative at u."""
    spline = BSpline(knots, np.eye(n_ctrl), DEGREE, extrapolate=False)
    if order:
        spline = spline.derivative(order)
    out = np.nan_to_num(np.asarray(spline(np.clip(u, 0.0, 1.0))))
    return out


@dataclass(frozen=True)
class Sampled:
    """The basis at a set of path parameters.

    Attributes:
        u: (N,) path parameters.
        phi, dphi: (N, K) basis values and their derivatives d/du.
        theta0, dtheta0: (N, n) the fixed part (start and goal control points) and d/du.
    """

    u: FloatArray
    phi: FloatArray
    dphi: FloatArray
    theta0: FloatArray
    dtheta0: FloatArray

    def theta(self, X: FloatArray) -> FloatArray:
        """(N, n) joints of the path with variables X."""
        return self.theta0 + self.phi @ X

    def dtheta(self, X: FloatArray) -> FloatArray:
        """(N, n) joint derivatives d/du."""
        return self.dtheta0 + self.dphi @ X


class SplinePath:
    """Clamped cubic B-spline paths from ``theta_start`` to ``theta_goal`` (+ Δg).

    Args:
        theta_start, theta_goal: (n,) end joints, rad.
        n_free: free interior control points (K − 1).
        free_end: the path may arrive moving (only the last control point is the goal).
    """

    def __init__(self, theta_start: FloatArray, theta_goal: FloatArray, n_free: int,
                 free_end: bool = False) -> None:
        if n_free < 1:
            raise ValueError(f"n_free must be ≥ 1, got {n_free}")
        self.theta_start = np.asarray(theta_start, dtype=float)
        self.theta_goal = np.asarray(theta_goal, dtype=float)
        self.n_joints = self.theta_start.size
        self.n_free = n_free
        self.free_end = free_end
        self.n_goal = 1 if free_end else 3  # control points at the goal
        self.n_ctrl = n_free + 3 + self.n_goal
        self.knots = _knots(self.n_ctrl)
        self.K = n_free + 1

    def _split(self, B: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        """(start part, free columns + goal-shift column, goal part) of a design matrix."""
        g = self.n_goal
        start = B[:, :3].sum(axis=1)
        goal = B[:, -g:].sum(axis=1)
        phi = np.concatenate([B[:, 3:-g], goal[:, None]], axis=1)
        return start, phi, goal

    def sample(self, u: FloatArray) -> Sampled:
        """The basis and fixed part at path parameters u."""
        u = np.asarray(u, dtype=float)
        s0, phi, g0 = self._split(_design(self.knots, self.n_ctrl, u, 0))
        s1, dphi, g1 = self._split(_design(self.knots, self.n_ctrl, u, 1))
        theta0 = s0[:, None] * self.theta_start + g0[:, None] * self.theta_goal
        dtheta0 = s1[:, None] * self.theta_start + g1[:, None] * self.theta_goal
        return Sampled(u, phi, dphi, theta0, dtheta0)

    def control_points(self, X: FloatArray) -> FloatArray:
        """(n_ctrl, n) all control points of the path with variables X."""
        g = self.theta_goal + X[-1]
        return np.vstack([np.tile(self.theta_start, (3, 1)), X[:-1],
                          np.tile(g, (self.n_goal, 1))])

    def energy_matrices(self, smoothing: float = 1e-3, n_quad: int = 400
                        ) -> tuple[FloatArray, FloatArray]:
        """Q (K, K) and B (K, n) with ∫‖θ'‖² + s·∫‖θ''‖² du = Σ_j X_jᵀQX_j + 2·Σ_j B_jᵀX_j + c.

        The path energy ∫‖θ'‖² du is smallest for the straight joint path (at uniform speed):
        the optimiser leaves it only as far as the constraints demand. The small curvature term
        keeps Q well conditioned where control points crowd. The quadrature has at least
        ``MIN_NODES_PER_SPAN`` nodes in every knot span (more than ``n_quad`` in all when the
        spans are many): Q is then positive definite for any number of control points.
        """
        u, w = _gauss_legendre(n_quad)
        edges = np.unique(self.knots)
        while np.min(np.histogram(u, edges)[0]) < MIN_NODES_PER_SPAN:  # many control points
            n_quad *= 2  # (long loop seeds): a span without nodes would leave Q singular
            u, w = _gauss_legendre(n_quad)
        Q = np.zeros((self.K, self.K))
        B = np.zeros((self.K, self.n_joints))
        for order, weight in ((1, 1.0), (2, smoothing)):
            s, phi, g = self._split(_design(self.knots, self.n_ctrl, u, order))
            fixed = s[:, None] * self.theta_start + g[:, None] * self.theta_goal
            Q += weight * phi.T @ (w[:, None] * phi)
            B += weight * phi.T @ (w[:, None] * fixed)
        return Q, B

    def fit(self, u: FloatArray, theta: FloatArray, regularisation: float = 1e-6) -> FloatArray:
        """Variables X (goal shift 0) whose path is the least-squares fit of samples θ(u)."""
        smp = self.sample(u)
        A = smp.phi[:, :-1]
        rhs = np.asarray(theta, dtype=float) - smp.theta0
        G = A.T @ A + regularisation * np.eye(A.shape[1])
        X = np.zeros((self.K, self.n_joints))
        X[:-1] = np.linalg.solve(G, A.T @ rhs)
        return X

    def straight(self) -> FloatArray:
        """Variables of the straight joint path (control points evenly on the segment)."""
        # Greville abscissae: control points there reproduce a linear function exactly
        gre = np.array([self.knots[m + 1 : m + 1 + DEGREE].mean() for m in range(self.n_ctrl)])
        X = np.zeros((self.K, self.n_joints))
        X[:-1] = self.theta_start + gre[3 : self.n_ctrl - self.n_goal, None] * (
            self.theta_goal - self.theta_start)
        return X

    def second_derivative(self, u: FloatArray, X: FloatArray) -> FloatArray:
        """(N, n) θ''(u): the path's second derivative d²/du² at path parameters u."""
        s2, phi2, g2 = self._split(_design(self.knots, self.n_ctrl, np.asarray(u, float), 2))
        return np.asarray(s2[:, None] * self.theta_start + g2[:, None] * self.theta_goal
                          + phi2 @ X)


def resample(path: FloatArray, count: int) -> tuple[FloatArray, FloatArray]:
    """(u, samples) of a waypoint path at ``count`` points uniform in arc length."""
    seg = np.linalg.norm(np.diff(path, axis=0), axis=1)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    u = s / s[-1] if s[-1] > 0 else np.linspace(0.0, 1.0, path.shape[0])
    uu = np.linspace(0.0, 1.0, count)
    out = np.column_stack([np.interp(uu, u, path[:, j]) for j in range(path.shape[1])])
    return uu, out


#: fewest Gauss–Legendre nodes of the energy quadrature in one knot span (3 integrate the
#: squared derivative of a cubic span exactly)
MIN_NODES_PER_SPAN = 3

