"""The free motion of a target body: its pose and twist in CS_ine, and those of frames fixed in it.

Conventions: the target's body frame has its origin at the target's CoM; R(t) turns body
coordinates into CS_ine coordinates (x_ine = p(t) + R(t)·x_body). The angular velocity ω is
given and returned in CS_ine (Ṙ = [ω]×·R); the body rate is ω_b = Rᵀω (Ṙ = R·[ω_b]×). No force
or torque acts on the target:

- the CoM drifts at its constant velocity: p(t) = p0 + v·t;
- without an inertia tensor, the body spins at the constant ω0 about a fixed axis:
  R(t) = exp([ω0]× t)·R0 (closed form);
- with one, it tumbles by Euler's equations (:mod:`ffplan.target.tumble`): a spin about a
  principal axis stays a constant spin, any other precesses.

Products of rotations are written out per component, so a time asked alone or in a batch gives
the same bits.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

from ffplan._types import FloatArray
from ffplan.bases.rotations import quat_to_matrix
from ffplan.errors import OptionError
from ffplan.target.tumble import STEP_RAD, Tumble

#: how far from orthonormal (max |RᵀR − I|) a rotation may be
_ROTATION_TOL = 1e-9
#: relative asymmetry, and relative slack of the triangle inequality, an inertia may have
_INERTIA_TOL = 1e-9


def _compose(A: FloatArray, B: FloatArray) -> FloatArray:
    """A·B for rotations (…, 3, 3), per component."""
    return (A[..., :, 0, None] * B[..., None, 0, :] + A[..., :, 1, None] * B[..., None, 1, :]
            + A[..., :, 2, None] * B[..., None, 2, :])


def _rotate(R: FloatArray, x: FloatArray) -> FloatArray:
    """R·x for rotations (…, 3, 3) and vectors (…, 3), per component."""
    return R[..., :, 0] * x[..., None, 0] + R[..., :, 1] * x[..., None, 1] \
        + R[..., :, 2] * x[..., None, 2]


def _spin(omega: FloatArray, t: FloatArray) -> FloatArray:
    """exp([ω]× t) for the times t (T,): Rodrigues' formula (T, 3, 3)."""
    rate = float(np.linalg.norm(omega))
    out = np.broadcast_to(np.eye(3), (t.size, 3, 3)).copy()
    if rate == 0.0:
        return out
    u = omega / rate
    K = np.array([[0.0, -u[2], u[1]], [u[2], 0.0, -u[0]], [-u[1], u[0], 0.0]])
    angle = rate * t
    return out + np.sin(angle)[:, None, None] * K \
        + (1.0 - np.cos(angle))[:, None, None] * _compose(K, K)


def _times(t: FloatArray | float) -> FloatArray:
    """Times as a (T,) array, checked finite and ≥ 0 s."""
    out = np.atleast_1d(np.asarray(t, dtype=float)).reshape(-1)
    if not np.all(np.isfinite(out)) or np.any(out < 0.0):
        raise ValueError(f"the target's motion starts at t = 0 s; times must be finite and "
                         f"≥ 0, got min {out.min(initial=0.0):g} s")
    return out


def _vector(name: str, value: npt.ArrayLike) -> FloatArray:
    out = np.asarray(value, dtype=float)
    if out.shape != (3,) or not np.all(np.isfinite(out)):
        raise OptionError(name, f"expected 3 finite numbers, got {np.shape(value)}")
    return out


def _rotation(name: str, value: npt.ArrayLike) -> FloatArray:
    R = np.asarray(value, dtype=float)
    if R.shape != (3, 3) or not np.all(np.isfinite(R)):
        raise OptionError(name, f"expected a 3×3 rotation matrix, got shape {np.shape(value)}")
    off = float(np.abs(R.T @ R - np.eye(3)).max())
    if off > _ROTATION_TOL or np.linalg.det(R) < 0.0:
        raise OptionError(name, f"not a rotation (max |RᵀR − I| = {off:.3g}, "
                          f"det = {np.linalg.det(R):.6g}; a rotation has 0 and 1)")
    return R


def _inertia(value: npt.ArrayLike) -> FloatArray:
    J = np.asarray(value, dtype=float)
    if J.shape != (3, 3) or not np.all(np.isfinite(J)):
        raise OptionError("inertia", f"expected a 3×3 tensor (kg·m²), got shape "
                          f"{np.shape(value)}")
    scale = float(np.abs(J).max())
    if float(np.abs(J - J.T).max()) > _INERTIA_TOL * scale:
        raise OptionError("inertia", "not symmetric")
    moments = np.linalg.eigvalsh(J)
    if not moments[0] > 0.0:
        raise OptionError("inertia", f"not positive definite (principal moments "
                          f"{np.round(moments, 9).tolist()} kg·m²)")
    if moments[2] > (moments[0] + moments[1]) * (1.0 + _INERTIA_TOL):
        raise OptionError("inertia", f"principal moments {np.round(moments, 9).tolist()} "
                          "kg·m² break the triangle inequality I_3 ≤ I_1 + I_2 that every "
                          "rigid body keeps")
    return J


@dataclass(frozen=True, eq=False)
class TargetMotion:
    """The torque-free motion of a target body (see the module's conventions).

    Attributes:
        p0: (3,) CoM position at t = 0 in CS_ine (m).
        R0: (3, 3) attitude at t = 0 (body → CS_ine).
        omega0: (3,) angular velocity at t = 0 in CS_ine (rad/s).
        inertia: (3, 3) inertia tensor about the CoM in the body frame (kg·m²), symmetric
            positive definite; None: a constant spin about the fixed axis ω0.
        v: (3,) constant CoM velocity in CS_ine (m/s); default at rest.
        step_rad: with an inertia, the largest turn (rad) of one integration step
            (:mod:`ffplan.target.tumble`).

    Raises:
        OptionError: a field is not what it should be (the message names it).
    """

    p0: FloatArray
    R0: FloatArray
    omega0: FloatArray
    inertia: FloatArray | None = None
    v: FloatArray = field(default_factory=lambda: np.zeros(3))
    step_rad: float = STEP_RAD
    _tumble: Tumble | None = field(init=False, repr=False, default=None)

    def __post_init__(self) -> None:
        object.__setattr__(self, "p0", _vector("p0", self.p0))
        object.__setattr__(self, "R0", _rotation("R0", self.R0))
        object.__setattr__(self, "omega0", _vector("omega0", self.omega0))
        object.__setattr__(self, "v", _vector("v", self.v))
        if self.inertia is not None:
            object.__setattr__(self, "inertia", _inertia(self.inertia))
            omega_b0 = self.R0.T @ self.omega0
            if not 0.0 < self.step_rad <= 0.1:
                raise OptionError("step_rad", f"expected in (0, 0.1] rad, got {self.step_rad}")
            object.__setattr__(self, "_tumble", Tumble(self.inertia, omega_b0, self.step_rad))

    def _attitude(self, t: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Rotations (T, 3, 3) and body rates (T, 3, rad/s) at checked times t (T,)."""
        if self._tumble is None:
            R = _compose(_spin(self.omega0, t), self.R0)
            return R, np.broadcast_to(self.R0.T @ self.omega0, (t.size, 3)).copy()
        q, omega_b = self._tumble.state(t)
        return _compose(self.R0, quat_to_matrix(q)), omega_b

    @property
    def still(self) -> bool:
        """The target does not move: no angular velocity and no drift (then for all time)."""
        return not np.any(self.omega0) and not np.any(self.v)

    def pose(self, t: FloatArray | float) -> tuple[FloatArray, FloatArray]:
        """CoM positions (T, 3) in m and attitudes (T, 3, 3) in CS_ine at the times t (s)."""
        t = _times(t)
        return self.p0 + t[:, None] * self.v, self._attitude(t)[0]

    def body_rate(self, t: FloatArray | float) -> FloatArray:
        """Body rates ω_b = Rᵀω (T, 3) in rad/s, in the body frame, at the times t (s)."""
        return self._attitude(_times(t))[1]

    def twist(self, t: FloatArray | float) -> tuple[FloatArray, FloatArray]:
        """CoM velocities (T, 3) in m/s and angular velocities (T, 3) in rad/s, in CS_ine."""
        return self.pose_and_twist(t)[2:]

    def pose_and_twist(self, t: FloatArray | float
                       ) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        """:meth:`pose` and :meth:`twist` at once: p (T, 3), R (T, 3, 3), v (T, 3), ω (T, 3)."""
        t = _times(t)
        R, omega_b = self._attitude(t)
        return (self.p0 + t[:, None] * self.v, R,
                np.broadcast_to(self.v, (t.size, 3)).copy(), _rotate(R, omega_b))

    def frame(self, T_body_frame: FloatArray) -> BodyFrame:
        """The frame fixed in the target at ``T_body_frame`` (a grasp frame), as a motion."""
        return BodyFrame(self, T_body_frame)

    def frame_pose(self, t: FloatArray | float, T_body_frame: FloatArray
                   ) -> tuple[FloatArray, FloatArray]:
        """Origins (T, 3) in m and rotations (T, 3, 3) in CS_ine of a frame fixed in the target.

        Args:
            t: times (s).
            T_body_frame: (4, 4) homogeneous pose of the frame in the body frame (m).
        """
        return self.frame(T_body_frame).pose(t)

    def frame_twist(self, t: FloatArray | float, T_body_frame: FloatArray
                    ) -> tuple[FloatArray, FloatArray]:
        """The origin's velocity (T, 3) in m/s and the angular velocity (T, 3) in rad/s.

        Both in CS_ine, of a frame fixed in the target: v + ω × (p_frame − p_CoM), and ω.
        """
        return self.frame(T_body_frame).twist(t)


@dataclass(frozen=True, eq=False)
class BodyFrame:
    """A frame fixed in a moving target; plays :class:`ffplan.task.FrameMotion`.

    Attributes:
        target: the target's motion.
        T_body_frame: (4, 4) homogeneous pose of the frame in the target's body frame (origin
            at the target's CoM; m).
    """

    target: TargetMotion
    T_body_frame: FloatArray

    def __post_init__(self) -> None:
        T = np.asarray(self.T_body_frame, dtype=float)
        if T.shape != (4, 4) or not np.array_equal(T[3], [0.0, 0.0, 0.0, 1.0]):
            raise OptionError("T_body_frame", "expected a 4×4 homogeneous transform (last "
                              f"row 0 0 0 1), got shape {np.shape(self.T_body_frame)}")
        _rotation("T_body_frame", T[:3, :3])
        object.__setattr__(self, "T_body_frame", T)

    def pose(self, t: FloatArray | float) -> tuple[FloatArray, FloatArray]:
        """Origins (T, 3) in m and rotations (T, 3, 3) in CS_ine at the times t (s)."""
        p, R = self.target.pose(t)
        T = self.T_body_frame
        return p + _rotate(R, T[:3, 3]), _compose(R, T[:3, :3])

    def twist(self, t: FloatArray | float) -> tuple[FloatArray, FloatArray]:
        """Origin velocities (T, 3) in m/s and angular velocities (T, 3) in rad/s, in CS_ine."""
        _, R, v, omega = self.target.pose_and_twist(t)
        arm = _rotate(R, self.T_body_frame[:3, 3])  # p_frame − p_CoM in CS_ine
        return v + np.cross(omega, arm), omega
