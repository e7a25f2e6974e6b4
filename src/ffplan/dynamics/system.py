"""The free-floating satellite–manipulator system in the planner's roles (ffplan.planning.roles).

One object is the state space (sampling, eq. 21 and its embedding), the control set (the 2^n
bang-bang sign vectors, or a random subset drawn from the planner's generator), the recording
propagator (RK4 under the paper's control law) and the validity checker (eq. 23 and
collisions).

A vertex state is one flat vector ``[θ (n), v (nv), att (1|4)]``: joint positions, Pinocchio's
velocity (base twist in CS_s, then θ̇) and the base attitude (planar yaw ψ, or a quaternion).
The paper's x_RRT = [ω_s, θ̇, Θ_s, θ] (eq. 20) is a view of it; r_s follows from the fixed CoM
(eq. 18). The base linear velocity rides along from the integration (it satisfies eq. 19 to
integration accuracy, and ABA needs it).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ffplan._types import BoolArray, FloatArray
from ffplan.bounds import Bound, bounded, check_fields
from ffplan.collision.scene import CollisionScene
from ffplan.dynamics import _metric_kernel as _metric
from ffplan.dynamics.propagation import BatchPropagator, BatchState, bang_bang_signs
from ffplan.errors import OptionError
from ffplan.planning.roles import EmbeddingSpec
from ffplan.robot.chaser import ChaserModel
from ffplan.robot.kinematics import BatchKinematics

#: RK4 steps per extension beyond which a plan is refused (the paper uses 10)
MAX_K_RK = 10_000
#: the largest RK4 step (s; the paper's is 0.01 s)
MAX_T_RK_S = 1.0
#: the largest eq. 21 weight (larger ones overflow the squared distances)
MAX_WEIGHT = 1e6
#: the largest sampling range of joint and satellite rates (rad/s)
MAX_RATE = 1e3


def _zeta(value: tuple[float, ...]) -> str | None:
    ok = all(z >= 0 for z in value) and any(z > 0 for z in value[2:])
    return None if ok else "weights must be ≥ 0 with ζ3 or ζ4 > 0"


@dataclass(frozen=True)
class SystemOptions:
    """Tree-extension and metric parameters of the free-floating system (section 4).

    Attributes:
        k_rk: RK4 steps per extension (even).
        t_rk_s: RK4 step (s).
        u_rrt_nm: bang-bang torque magnitude (N·m).
        g_rrt: damping gain G_RRT (N·m·s/rad, negative).
        zeta: eq. 21 weights on ‖Δω_s‖, ‖Δθ̇‖, the attitude distance and ‖Δθ‖.
        attitude_range_deg: random attitudes are uniform within this geodesic distance of the
            mid attitude between start and goal (deg; 180: all attitudes).
        joint_rate_range: random joint rates are uniform in ±this (rad/s).
        omega_range: random satellite rates are uniform in ±this per axis (rad/s).
        control_subset: when > 0 and < 2^n, try this many random bang-bang sign vectors per
            extension instead of all 2^n (drawn from the planner's generator).
    """

    k_rk: int = bounded(10, Bound(int, above=0, maximum=MAX_K_RK))
    t_rk_s: float = bounded(0.01, Bound(above=0.0, maximum=MAX_T_RK_S, unit="s"))
    u_rrt_nm: float = bounded(0.5, Bound(above=0.0, unit="N·m"))
    g_rrt: float = bounded(-5.0, Bound(below=0.0, why="a damping gain"))
    zeta: tuple[float, float, float, float] = bounded(
        (0.0, 0.0, 1.0, 1.0), Bound(length=4, maximum=MAX_WEIGHT, check=_zeta))
    attitude_range_deg: float = bounded(60.0, Bound(above=0.0, maximum=180.0, unit="deg"))
    joint_rate_range: float = bounded(1.0, Bound(above=0.0, maximum=MAX_RATE, unit="rad/s"))
    omega_range: float = bounded(0.1, Bound(above=0.0, maximum=MAX_RATE, unit="rad/s"))
    control_subset: int = bounded(0, Bound(int, minimum=0))

    def __post_init__(self) -> None:
        check_fields(self)
        if self.k_rk % 2:
            raise OptionError("k_rk", f"must be even (half bang-bang, half damping), got "
                              f"{self.k_rk}")

    @property
    def attitude_range_rad(self) -> float:
        """The attitude range in radians."""
        return math.radians(self.attitude_range_deg)


class FreeFloatingSystem:
    """Zero-momentum free-floating chaser: sampling, eq. 21 metric, propagation, validity.

    Args:
        chaser: the model.
        scene: collision scene (obstacles in CS_ine).
        r_cm: fixed system centre of mass in CS_ine (3,).
        options: extension and metric parameters.
        attitude_center: attitude coordinates (ψ or quaternion) around which to sample.
        n_threads: threads for batched Pinocchio calls and nearest-neighbour queries.
    """

    def __init__(
        self,
        chaser: ChaserModel,
        scene: CollisionScene,
        r_cm: FloatArray,
        options: SystemOptions,
        attitude_center: FloatArray,
        n_threads: int | None = None,
    ) -> None:
        self.chaser = chaser
        self.kind = chaser.kind
        self.scene = scene
        self.r_cm = np.asarray(r_cm, dtype=float)
        self.options = options
        self.propagator = BatchPropagator(chaser, n_threads)
        self.kinematics = BatchKinematics(chaser.model, chaser.kind)
        self.n = chaser.n_joints
        self.nv = chaser.model.nv
        self.na = self.kind.n_coords
        self.dim = self.n + self.nv + self.na
        self.control_dim = self.n
        self.lower = chaser.lower_limits
        self.upper = chaser.upper_limits
        self.attitude_center = np.asarray(attitude_center, dtype=float).reshape(-1)
        self.signs = bang_bang_signs(self.n)  # the control set: every bang-bang sign vector
        self._joint_span = self.upper - self.lower  # as rng.uniform(lower, upper) takes it
        self._finite_span = bool(np.all(np.isfinite(self._joint_span)))
        # planar, ≤ 2 joints, ζ1 = ζ2 = 0: eq. 21 and its embedding compiled (NumPy's bits)
        self._compiled_metric = bool(self.kind.layout.planar_root) and self.n <= 2 and \
            options.zeta[0] == 0.0 and options.zeta[1] == 0.0

    # -- layout -----------------------------------------------------------------------
    def theta(self, s: FloatArray) -> FloatArray:
        """Joint positions θ of states (…, dim)."""
        return s[..., : self.n]

    def velocity(self, s: FloatArray) -> FloatArray:
        """Pinocchio velocities (…, nv) of states."""
        return s[..., self.n : self.n + self.nv]

    def attitude(self, s: FloatArray) -> FloatArray:
        """Attitude coordinates (…, 1|4) of states."""
        return s[..., self.n + self.nv :]

    def pack(self, theta: FloatArray, v: FloatArray, att: FloatArray) -> FloatArray:
        """Join θ, v and attitude coordinates into states."""
        return np.concatenate([theta, v, att], axis=-1)

    def omega_inertial(self, s: FloatArray) -> FloatArray:
        """ω_s in CS_ine (…, 1|3)."""
        g = self.kind.element(self.attitude(s))
        return self.kind.omega_world(g, self.velocity(s)[..., self.kind.layout.omega_rows])

    def rotation(self, s: FloatArray) -> FloatArray:
        """Base rotation matrices (…, 3, 3)."""
        return self.kind.matrix(self.kind.element(self.attitude(s)))

    # -- state space ------------------------------------------------------------------
    def sample(self, rng: np.random.Generator, count: int) -> FloatArray:
        """Random states, shape (count, dim).

        θ uniform within the joint limits, θ̇ and ω uniform in their ranges, attitude uniform
        within ``attitude_range_rad`` of the mid attitude (uniform on SO(3) restricted to a
        geodesic ball in 3D).
        """
        o, kind, n, nv = self.options, self.kind, self.n, self.nv
        out = np.zeros((count, self.dim))
        # rng.uniform(lower, upper)'s numbers, without its slow checks of array bounds
        out[:, :n] = (self.lower + self._joint_span * rng.random((count, n)) if self._finite_span
                      else rng.uniform(self.lower, self.upper, size=(count, n)))
        out[:, nv : n + nv] = rng.uniform(-o.joint_rate_range, o.joint_rate_range,
                                          size=(count, n))
        g = kind.sample_ball(rng, kind.element(self.attitude_center), o.attitude_range_rad,
                             count)
        out[:, n : n + nv][:, kind.layout.omega_rows] = rng.uniform(
            -o.omega_range, o.omega_range, size=(count, kind.tangent_dim))
        out[:, n + nv :] = kind.coords(g)
        return out

    def attitude_distance(self, a: FloatArray, b: FloatArray) -> FloatArray:
        """Geodesic attitude distance (rad) between states."""
        kind = self.kind
        return kind.distance(kind.element(self.attitude(a)), kind.element(self.attitude(b)))

    def distance(self, a: FloatArray, b: FloatArray) -> FloatArray:
        """Eq. 21: ζ1‖Δω_s‖ + ζ2‖Δθ̇‖ + ζ3·angle(ΔΘ_s) + ζ4‖Δθ‖, broadcasting."""
        z1, z2, z3, z4 = self.options.zeta
        if self._compiled_metric and a.ndim == 3 and b.shape == (a.shape[0], 1, a.shape[2]):
            # the planner's candidates against each row's goal: compiled, the same bits
            out = np.empty(a.shape[:2])
            _metric.distances_to_goals(np.ascontiguousarray(a), np.ascontiguousarray(b[:, 0]),
                                       self.n, z3, z4, out)
            return out
        dth = self.theta(a) - self.theta(b)
        d = z4 * np.sqrt(np.einsum("...i,...i->...", dth, dth))
        if z3:
            d = d + z3 * self.attitude_distance(a, b)
        if z2:
            nb = self.nv - self.n
            dv = self.velocity(a)[..., nb:] - self.velocity(b)[..., nb:]
            d = d + z2 * np.sqrt(np.einsum("...i,...i->...", dv, dv))
        if z1:
            d = d + z1 * np.linalg.norm(self.omega_inertial(a) - self.omega_inertial(b), axis=-1)
        return d

    @property
    def embedding(self) -> EmbeddingSpec:
        """:meth:`embed`'s groups, one per non-zero term of eq. 21 in its order, and their kinds.

        The joint position, joint rate and angular velocity terms are the group norms
        ("euclidean"); the attitude term is the angle between the embedded ψ ("circle") or the
        embedded rotation matrices ("rotation"), so the nearest-neighbour search can compute
        eq. 21 on the embeddings alone, with the threads of the batched dynamics.
        """
        z1, z2, z3, _ = self.options.zeta
        terms = [(self.n, "euclidean")]
        if z3:
            terms.append((self.kind.embed_size, self.kind.embed_kind))
        if z2:
            terms.append((self.n, "euclidean"))
        if z1:
            terms.append((self.kind.tangent_dim, "euclidean"))
        return EmbeddingSpec(tuple(g for g, _ in terms), tuple(k for _, k in terms),
                             self.propagator.n_threads)

    def embed(self, s: FloatArray) -> FloatArray:
        """Euclidean embedding whose distances never exceed eq. 21's (for exact NN search).

        Each term's group is scaled by its ζ; the attitude is embedded as (cos ψ, sin ψ) or
        R/√2, whose chord 2·sin(Δ/2) ≤ Δ; so each group's Euclidean distance is at most its
        term (:attr:`embedding`), and √(Σ a_k²) ≤ Σ a_k for the whole.
        """
        z1, z2, z3, z4 = self.options.zeta
        if self._compiled_metric and s.ndim == 2:
            out = np.empty((s.shape[0], self.n + (2 if z3 else 0)))
            _metric.embed(np.ascontiguousarray(s, dtype=float), self.n, z3, z4, out)
            return out
        parts = [z4 * self.theta(s)]
        if z3:
            parts.append(z3 * self.kind.embed(self.kind.element(self.attitude(s))))
        if z2:
            parts.append(z2 * self.velocity(s)[..., self.nv - self.n :])
        if z1:
            parts.append(z1 * self.omega_inertial(s))
        return np.concatenate(parts, axis=-1)

    # -- control set ------------------------------------------------------------------
    @property
    def n_controls(self) -> int:
        """Candidate controls per extension (2^n, or the configured subset)."""
        k = self.options.control_subset
        return k if 0 < k < len(self.signs) else len(self.signs)

    def draw_controls(self, rng: np.random.Generator, count: int) -> FloatArray:
        """Sign vectors for ``count`` extensions: (count, n_controls, n).

        All 2^n without drawing from ``rng`` (the paper); a subset is a random choice per
        extension drawn from ``rng``, the planner's generator.
        """
        k = self.n_controls
        if k == len(self.signs):
            return np.broadcast_to(self.signs, (count, k, self.n))
        pick = np.argsort(rng.random((count, len(self.signs))), axis=1)[:, :k]
        return self.signs[pick]

    # -- propagator -------------------------------------------------------------------
    def _integrate(self, states: FloatArray, direction: FloatArray, controls: FloatArray,
                   record: bool) -> tuple[BatchState, list[BatchState]]:
        """RK4 under the control law from states (M, dim), one sign vector (M, n) each."""
        start = BatchState(self.theta(states).copy(), self.velocity(states).copy(),
                           self.attitude(states).copy())
        o = self.options
        dt = np.asarray(direction, dtype=float) * o.t_rk_s
        return self.propagator.propagate(start, controls, dt, o.k_rk, o.u_rrt_nm, o.g_rrt,
                                         record=record)

    def propagate(self, states: FloatArray, direction: FloatArray, controls: FloatArray
                  ) -> tuple[FloatArray, FloatArray]:
        """Candidates of every start state under each control (Alg. 2 l. 2–3).

        Args:
            states: (B, dim) start states.
            direction: (B,) +1 forward in time (tree A), −1 backward (tree B).
            controls: (B, k, n) sign vectors.

        Returns:
            candidates (B, k, dim) and the sign vectors (B, k, n).
        """
        B, k = controls.shape[:2]
        if self.propagator.planar_bodies is not None:  # compiled rows: packed as the states
            o = self.options
            end_rows = self.propagator.propagate_rows(
                np.repeat(states, k, axis=0), controls.reshape(B * k, self.n),
                np.asarray(np.repeat(direction, k), dtype=float) * o.t_rk_s, o.k_rk,
                o.u_rrt_nm, o.g_rrt)
            return end_rows.reshape(B, k, self.dim), np.asarray(controls)
        end, _ = self._integrate(np.repeat(states, k, axis=0), np.repeat(direction, k),
                                 controls.reshape(B * k, self.n), record=False)
        return self.pack(end.theta, end.v, end.att).reshape(B, k, self.dim), np.asarray(controls)

    @property
    def record_step_s(self) -> float:
        """Time between recorded states: the RK4 step t_RK, s."""
        return self.options.t_rk_s

    def record(self, states: FloatArray, direction: FloatArray, controls: FloatArray
               ) -> FloatArray:
        """States after each of the k_RK RK4 steps of every edge, (B, k_RK, dim).

        Args:
            states: (B, dim) start states.
            direction: (B,) time direction per edge.
            controls: (B, n) the sign vector of each edge.
        """
        _, hist = self._integrate(states, direction, controls, record=True)
        return np.stack([self.pack(h.theta, h.v, h.att) for h in hist[1:]], axis=1)

    # -- validity ---------------------------------------------------------------------
    def configurations(self, s: FloatArray) -> FloatArray:
        """Pinocchio q (M, nq) of states with the base placed by the fixed CoM (eq. 18).

        The CoM is computed row by row in compiled code (the validity check calls this for a
        few candidates at a time; each row's q is the same in any batch and on any machine).
        """
        s = np.atleast_2d(s)
        theta = self.theta(s)
        com = self.kinematics.center_of_mass_rows(theta)
        R = self.rotation(s)
        p = self.r_cm[None, :] - np.einsum("bij,bj->bi", R, com)
        base = self.kind.layout.root_q(p, self.kind.element(self.attitude(s)))
        return np.concatenate([base, theta], axis=1)

    def end_effector_positions(self, s: FloatArray) -> FloatArray:
        """End-effector positions in CS_ine (M, 3) of states (M, dim), m (the RRT's score)."""
        frame = self.chaser.model.frames[self.chaser.ee_frame_id]
        theta = self.theta(s)
        pts = self.kinematics.points(theta, [int(frame.parentJoint)],
                                     np.array([frame.placement.translation]))[:, 0]
        com = self.kinematics.center_of_mass(theta)
        return self.r_cm + np.einsum("bij,bj->bi", self.rotation(s), pts - com)

    def within_limits(self, s: FloatArray) -> BoolArray:
        """Eq. 23: θ_min < θ < θ_max for every joint."""
        th = self.theta(s)
        return np.all((th > self.lower) & (th < self.upper), axis=-1)

    def is_valid(self, s: FloatArray) -> BoolArray:
        """Joint limits (eq. 23) and no collision, for states (M, dim)."""
        s = np.atleast_2d(s)
        if self.kind.layout.planar_root:  # planar: limits and base placement compiled, row by row
            q, ok = self.kinematics.planar_configurations(
                self.theta(s), self.attitude(s)[:, 0], self.r_cm, self.lower, self.upper)
            if np.any(ok):
                ok[ok] = ~self.scene.collides(q[ok], with_margin=True)
            return ok
        ok = self.within_limits(s)
        if np.any(ok):
            idx = np.flatnonzero(ok)
            ok[idx] = ~self.scene.collides(self.configurations(s[idx]), with_margin=True)
        return ok
