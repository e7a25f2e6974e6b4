"""How a base kind's attitude reads and writes at the interface: scenario, summary, CSV, tables.

Inside, an attitude is a group element (a yaw, a quaternion); outside it is what a user
writes: planar [ψ], 3D ZYX Euler angles [yaw, pitch, roll] (rad in the program, degrees in a
scenario file), and trajectory.csv columns. ``kind.io`` is the kind's interface.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod

import numpy as np

from ffplan._types import FloatArray
from ffplan.bases.rotations import quat_to_zyx, zyx_to_quat

_TWO_PI = 2.0 * np.pi


class BaseIO(ABC):
    """The interface values of a base kind's positions and attitudes.

    Attributes:
        n_interface: attitude values at the interface (1 yaw, 3 ZYX Euler angles).
        axis_names: the position axes at the interface (planar ``x, y``; 3D ``x, y, z``).
        attitude_labels: the interface attitude's components as tables name them.
        counts_turns: an interface attitude may carry whole turns (a planar goal yaw of 2π
            is one turn anticlockwise; a 3D attitude is a rotation, with no count of turns).
        in_plane: the motion stays in the plane z = 0: obstacles are shapes of the plane
            (centres and sizes of 2 values, a rotation of one yaw, prisms across the plane)
            and figures draw the plane.
    """

    n_interface: int
    axis_names: tuple[str, ...]
    attitude_labels: tuple[str, ...]
    counts_turns: bool
    in_plane: bool

    def __repr__(self) -> str:
        return f"{type(self).__name__}()"

    @abstractmethod
    def from_interface(self, attitude: FloatArray) -> FloatArray:
        """The element of an interface attitude ([ψ] or ZYX Euler [yaw, pitch, roll], rad)."""

    def goal_interface(self, goal: FloatArray, start: FloatArray) -> FloatArray:
        """The interface goal attitude as planned for (planar: the turn nearest the start)."""
        return np.asarray(goal, dtype=float)

    @abstractmethod
    def to_interface(self, g: FloatArray) -> list[float]:
        """Interface attitude ([ψ] or ZYX Euler) of an element."""

    @abstractmethod
    def interface_values(self, g: FloatArray) -> FloatArray:
        """Interface attitudes (…, n_interface) of elements (…): :meth:`to_interface` batched."""

    @abstractmethod
    def csv_columns(self) -> list[str]:
        """trajectory.csv columns of the base attitude."""

    @abstractmethod
    def csv_values(self, g: FloatArray) -> FloatArray:
        """trajectory.csv values (N, len(csv_columns)) of elements along a path."""


class PlanarIO(BaseIO):
    """A planar base outside: [ψ], unwrapped; positions (x, y); ``base_yaw`` in the CSV."""

    n_interface = 1
    axis_names = ("x", "y")
    attitude_labels = ("orientation",)
    counts_turns = True
    in_plane = True

    def from_interface(self, attitude: FloatArray) -> FloatArray:
        """ψ of [ψ]."""
        return np.asarray(float(np.asarray(attitude, dtype=float).reshape(-1)[0]))

    def to_interface(self, g: FloatArray) -> list[float]:
        """[ψ]."""
        return [float(np.asarray(g).reshape(-1)[0])]

    def goal_interface(self, goal: FloatArray, start: FloatArray) -> FloatArray:
        """The goal yaw as the turn nearest the start's (|ψ_goal − ψ_start| ≤ π)."""
        psi0 = float(np.asarray(start).reshape(-1)[0])
        return np.array([psi0 + math.remainder(float(np.asarray(goal).reshape(-1)[0]) - psi0,
                                               _TWO_PI)])

    def interface_values(self, g: FloatArray) -> FloatArray:
        """ψ (…, 1)."""
        return np.asarray(g, dtype=float)[..., None]

    def csv_columns(self) -> list[str]:
        """``base_yaw``."""
        return ["base_yaw"]

    def csv_values(self, g: FloatArray) -> FloatArray:
        """ψ per sample (N, 1)."""
        return np.asarray(g, dtype=float).reshape(-1, 1)


class FreeFlyerIO(BaseIO):
    """A free-flying base outside: ZYX Euler angles; quaternions (x, y, z, w) in the CSV."""

    n_interface = 3
    axis_names = ("x", "y", "z")
    attitude_labels = ("yaw", "pitch", "roll")
    counts_turns = False
    in_plane = False

    def from_interface(self, attitude: FloatArray) -> FloatArray:
        """Quaternion of ZYX Euler [yaw, pitch, roll] (R = Rz·Ry·Rx)."""
        return zyx_to_quat(np.asarray(attitude, dtype=float).reshape(3))

    def to_interface(self, g: FloatArray) -> list[float]:
        """ZYX Euler [yaw, pitch, roll] of a quaternion."""
        return [float(x) for x in quat_to_zyx(np.asarray(g, dtype=float))]

    def interface_values(self, g: FloatArray) -> FloatArray:
        """ZYX Euler [yaw, pitch, roll] (…, 3) of quaternions."""
        return quat_to_zyx(np.asarray(g, dtype=float))

    def csv_columns(self) -> list[str]:
        """``base_qx, base_qy, base_qz, base_qw``."""
        return ["base_qx", "base_qy", "base_qz", "base_qw"]

    def csv_values(self, g: FloatArray) -> FloatArray:
        """Quaternions per sample (N, 4)."""
        return np.asarray(g, dtype=float).reshape(-1, 4)
