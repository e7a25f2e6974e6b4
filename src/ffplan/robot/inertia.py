"""The satellite's mass and inertia: the scenario's overrides (Table V), applied in place."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

from ffplan._types import FloatArray
from ffplan.errors import ModelError

if TYPE_CHECKING:
    from ffplan.robot.chaser import ChaserModel


def set_base_inertia(
    chaser: ChaserModel,
    mass: float | None = None,
    inertia: float | FloatArray | None = None,
) -> None:
    """Replace the satellite's mass and/or rotational inertia about its CoM, in place.

    Args:
        chaser: model to modify.
        mass: new mass (kg), > 0.
        inertia: planar: scalar I_zz; 3D: three principal moments or a 3×3 matrix (kg·m²).
    """
    body = chaser.model.inertias[1]
    new_mass = float(body.mass if mass is None else mass)
    if not new_mass > 0.0:
        raise ModelError(f"base_mass must be > 0, got {mass}")
    rot = np.array(body.inertia, dtype=float)
    if inertia is not None:
        arr = np.asarray(inertia, dtype=float)
        if arr.ndim == 0:  # the moment about the one axis the base turns about
            axis = chaser.kind.turn_axis
            if axis is None:
                raise ModelError("base_inertia: a 3D base needs [Ixx, Iyy, Izz] or a 3×3 matrix")
            rot[axis, axis] = float(arr)
        elif arr.shape == (3,):
            rot = np.diag(arr)
        elif arr.shape == (3, 3):
            rot = arr
        else:
            raise ModelError(f"base_inertia: expected a scalar, 3 values or 3×3, got {arr.shape}")
        if np.any(np.linalg.eigvalsh(0.5 * (rot + rot.T)) <= 0.0):
            raise ModelError("base_inertia must be positive definite")
    chaser.model.inertias[1] = pin.Inertia(new_mass, np.array(body.lever), rot)


def apply_base_overrides(
    chaser: ChaserModel,
    mass: float | None = None,
    inertia: float | FloatArray | list[float] | None = None,
    scale: float = 1.0,
) -> None:
    """A scenario's ``[robot] base_mass`` / ``base_inertia`` / ``base_mass_scale``, in place.

    The mass and inertia replace the satellite's first, then the scale multiplies both
    (Table V).
    """
    if mass is not None or inertia is not None:
        set_base_inertia(chaser, mass, None if inertia is None
                         else np.asarray(inertia, dtype=float))
    if scale != 1.0:
        set_base_inertia(chaser, chaser.base_mass * scale, chaser.base_inertia * scale)
