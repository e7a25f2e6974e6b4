"""summary.json's ``capture`` block as a record (:mod:`ffplan.run.records`), for capture tasks."""

from __future__ import annotations

from dataclasses import dataclass

from ffplan.run.records import Record


@dataclass(frozen=True, kw_only=True)
class CaptureReport(Record):
    """``capture``: the end effector against the grasp frame at t_c (CS_ine, SI units).

    Written for a capture task only (:mod:`ffplan.run.capture`). ``motion_start_s``: the
    chaser rests at its start until then (the capture timing's wait). ``base_attitude_free``:
    the scenario left the satellite's attitude at t_c free (``goal_base_attitude`` is then
    the one the problem chose: the straight joint path's). ``window_s`` and
    ``tried_s``: a ``[goal] capture_window`` and the capture times tried in it, earliest
    first (the last tried is ``t_c_s``'s when the plan succeeded).
    """

    t_c_s: float
    match_attitude: bool
    relative_position_m: float
    relative_velocity_m_s: float
    relative_angular_velocity_deg_s: float
    relative_attitude_deg: float | None
    end_effector_position: tuple[float, ...]
    end_effector_velocity: tuple[float, ...]
    end_effector_angular_velocity: tuple[float, ...]
    grasp_position: tuple[float, ...]
    grasp_velocity: tuple[float, ...]
    grasp_angular_velocity: tuple[float, ...]
    linear_momentum_kg_m_s: tuple[float, ...] | None = None
    angular_momentum_kg_m2_s: tuple[float, ...] | None = None
    rate_after_grasp_deg_s: tuple[float, ...] | None = None
    motion_start_s: float = 0.0
    base_attitude_free: bool = False
    window_s: tuple[float, float] | None = None
    tried_s: tuple[float, ...] | None = None
