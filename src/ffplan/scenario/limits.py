"""The joint torque and rate limits a timing keeps: ``[limits]``, else the URDF's.

``[limits] torque`` and ``[limits] joint_velocity`` give them per joint; without them the
URDF's ``<limit effort=... velocity=...>`` do, where a joint has a positive, finite one (an
absent limit, or 0, is none). The uniform timing keeps the rate limits always and the torque
limits when ``[limits] torque`` gives them (as before this module: published plans stay); the
time-optimal timing keeps both, and needs a torque limit on every joint.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ffplan._types import FloatArray
from ffplan.errors import ScenarioError
from ffplan.robot.chaser import ChaserModel
from ffplan.scenario.model import Scenario

#: relative excess over a limit that still counts as within it (the rounding of a scaled
#: timing: a rate scaled to its limit comes out 1 ulp above it)
LIMIT_SLACK = 1e-9
#: a URDF limit at or beyond this is Pinocchio's "none" (it writes 1.8e308 for no limit)
_NO_LIMIT = 1e300


@dataclass(frozen=True)
class JointLimits:
    """Per-joint limits and where they come from.

    Attributes:
        torque_nm: (n,) |τ| limits (N·m), ``inf`` where none.
        torque_from: ``"[limits] torque"``, ``"URDF effort"`` or ``"none"``.
        velocity: (n,) |θ̇| limits (rad/s, m/s for prismatic joints), ``inf`` where none.
        velocity_from: ``"[limits] joint_velocity"``, ``"URDF velocity"`` or ``"none"``.
        timing: the scenario's ``[trajectory] timing``.
        torque_enforced: the timing keeps the torque limits (time-optimal, or uniform with
            ``[limits] torque``); otherwise the torque ratio is reported only.
    """

    torque_nm: FloatArray
    torque_from: str
    velocity: FloatArray
    velocity_from: str
    timing: str
    torque_enforced: bool

    @property
    def timing_torque(self) -> FloatArray | None:
        """The torque limits the timing is given (None: the uniform timing keeps none)."""
        return self.torque_nm if self.torque_enforced else None

    def torque_ratio(self, tau: FloatArray) -> float | None:
        """The largest |τ|/limit over the rows (None: no joint has a limit)."""
        return _ratio(tau, self.torque_nm)

    def velocity_ratio(self, dtheta: FloatArray) -> float | None:
        """The largest |θ̇|/limit over the rows (None: no joint has a limit)."""
        return _ratio(dtheta, self.velocity)

    def report(self, dtheta: FloatArray, tau: FloatArray) -> dict[str, Any]:
        """The ratios of a trajectory's rows and whether the kept limits hold (summary, verify)."""
        torque, rate = self.torque_ratio(tau), self.velocity_ratio(dtheta)
        within = within_limit(rate) and (not self.torque_enforced or within_limit(torque))
        return {"max_torque_ratio": torque, "max_joint_velocity_ratio": rate,
                "torque_limits_enforced": self.torque_enforced, "within_timing_limits": within}

    def to_json(self) -> dict[str, Any]:
        """The limits as summary.json writes them (``null`` for a joint without one)."""
        return {"torque_limits_nm": _listed(self.torque_nm), "torque_limits_from": self.torque_from,
                "joint_velocity_limits": _listed(self.velocity),
                "joint_velocity_limits_from": self.velocity_from}


def joint_limits(scenario: Scenario, chaser: ChaserModel) -> JointLimits:
    """The limits of the scenario's joints (``[limits]``, else the URDF's).

    Raises:
        ScenarioError: a time-optimal timing and a joint without a torque limit.
    """
    nvb = chaser.nv_base
    torque, torque_from = _limits(scenario.torque_limits, chaser.model.effortLimit[nvb:],
                                  "[limits] torque", "URDF effort")
    velocity, velocity_from = _limits(scenario.joint_velocity_limits,
                                      chaser.model.velocityLimit[nvb:],
                                      "[limits] joint_velocity", "URDF velocity")
    optimal = scenario.timing == "time-optimal"
    if optimal and not np.all(np.isfinite(torque)):
        where = str(scenario.path) if scenario.path else "<scenario>"
        missing = [name for name, x in zip(chaser.joint_names, torque, strict=True)
                   if not np.isfinite(x)]
        raise ScenarioError(
            f"{where}: [limits] torque: the time-optimal timing needs a torque limit on every "
            f"joint, and the URDF gives none (effort 0 or absent) for {', '.join(missing)}; "
            "set [limits] torque")
    return JointLimits(torque, torque_from, velocity, velocity_from, scenario.timing,
                       optimal or scenario.torque_limits is not None)


def within_limit(ratio: float | None) -> bool:
    """A ratio to a limit within it (up to :data:`LIMIT_SLACK`); no limit is within."""
    return ratio is None or ratio <= 1.0 + LIMIT_SLACK


def _limits(given: FloatArray | None, urdf: Any, key: str, tag: str) -> tuple[FloatArray, str]:
    if given is not None:
        return np.asarray(given, dtype=float), key
    values = np.asarray(urdf, dtype=float)
    has = (values > 0.0) & (values < _NO_LIMIT)
    return np.where(has, values, np.inf), tag if np.any(has) else "none"


def _ratio(values: FloatArray, limits: FloatArray) -> float | None:
    finite = np.isfinite(limits)
    if not np.any(finite):
        return None
    return float(np.max(np.abs(np.asarray(values))[:, finite] / limits[finite]))


def _listed(limits: FloatArray) -> list[float | None]:
    return [float(x) if np.isfinite(x) else None for x in limits]
