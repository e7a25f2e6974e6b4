"""The run summary (``summary.json``): a typed record of one plan, to and from JSON.

The keys, their units and meaning are documented in docs/run-directory.md. A summary is built
once, when a plan is finished (:func:`ffplan.run.plan.finish`), and read back by ``verify``,
``replay``, ``figures`` and campaigns through :meth:`RunSummary.from_json`.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any

from ffplan.errors import OutputError
from ffplan.run.capture_record import CaptureReport
from ffplan.run.records import (
    ApfReport,
    ArrivalReport,
    ClearanceReport,
    GoalBranches,
    JSONObject,
    JSONValue,
    ModelSource,
    PathQuality,
    Record,
    StageTimings,
    SteeringReport,
    TimingReport,
    Versions,
    stage_from_json,
    stage_to_json,
)

#: version of the summary.json layout; 1 is every summary written before the field existed
SUMMARY_VERSION = 2

#: optional blocks that are left out of summary.json when a run has none
_OMIT_WHEN_NONE = ("apf", "model_source", "clearance", "path_quality", "timing",
                   "goal_branches", "capture")
#: the blocks and their records (:mod:`ffplan.run.records`)
_RECORDS: dict[str, type[Record]] = {
    "timings_s": StageTimings, "versions": Versions, "apf": ApfReport,
    "model_source": ModelSource, "clearance": ClearanceReport, "path_quality": PathQuality,
    "timing": TimingReport, "goal_branches": GoalBranches, "capture": CaptureReport}
#: the stages' blocks: ``{"enabled": false}`` (None) when the stage did not run
_STAGES: dict[str, type[Record]] = {"exact_arrival": ArrivalReport, "steering": SteeringReport}


@dataclass(frozen=True)
class RunSummary:
    """One plan's outcome, as summary.json holds it (units in the field names).

    Attributes:
        success: the plan is within the scenario's tolerances, collision-free, within limits.
        reason: why not ("" on success); several reasons are joined by "; ".
        planner: the planner's registry name.
        seed: the seed of every random draw.
        n_vertices: vertices per tree as configured.
        d_ab: closest distance between the two trees (eq. 21); None for one-tree planners.
        n_ab: vertices of a tree when d_AB was obtained.
        planning_time_s: time of the planner itself.
        total_time_s: loading, planning, connecting, timing and replaying.
        final_end_effector: replayed final end-effector position (m, CS_ine).
        final_base_attitude: replayed final attitude, as in the scenario (rad).
        final_end_effector_error_m: eq. 26.
        final_base_attitude_error_deg: eq. 27 (3D: the geodesic angle).
        max_abs_torque_nm: largest joint torque along the trajectory.
        duration_s: duration of the trajectory.
        collision_free: the continuous motion keeps every hard clearance (``clearance``,
            ``self_clearance``, the obstacles' own), proven between the rows
            (:mod:`ffplan.simulation.certify`).
        within_joint_limits: every sample within the joint limits.
        model_urdf: the URDF planned with, relative to the run directory.
        joint_names: the order of the theta columns.
        end_effector_frame: the end-effector frame of the URDF.
        goal_end_effector: the goal position (m, CS_ine).
        goal_base_attitude: the goal attitude as planned for (rad).
        goal_joints: the goal joints the path ends at (rad).
        start_joints: the start joints (rad).
        base: the base kind's name.
        system_com: the fixed system CoM in CS_ine (m).
        t_connect_s: time of the connection of the two trees (None: no connection).
        tree_sizes: vertices of each tree.
        timings_s: time of each part (s): dynamics, collision, nearest_neighbours,
            tree_growth, and exact_arrival / steering when they ran.
        versions: versions of ffplan and its libraries.
        uncorrected_end_effector_error_m: eq. 26 before the exact-arrival correction.
        uncorrected_base_attitude_error_deg: eq. 27 before the exact-arrival correction.
        exact_arrival: the correction's report (None: it did not run).
        straight_path_gap_deg: goal attitude's distance from what the straight joint path leaves.
        steering: the optimiser's report (None: it did not run).
        apf: the APF baseline's report (escapes, simulated steps, distances), APF runs only.
        model_source: the model and overrides model.urdf was made from (run directories).
        clearance: the continuous verdict's report: proven, the minimum distance per
            obstacle and over the self pairs (pair, time), evaluations (None in summaries
            written before it existed).
        path_quality: what the plan costs: joint path length against the straight path's,
            the largest joint excursion from it, the closest approach's time and pair.
        timing: the timing (``uniform`` or ``time-optimal``), the joint torque and rate limits
            and where they come from, the largest ratios of the rows to them, whether the
            limits the timing keeps hold (None in summaries written before it existed).
        capture: a capture task's end effector against the grasp frame at t_c (relative
            position, velocity, angular velocity; the momentum the target brings), else None.
        goal_branches: the end-effector goal's inverse-kinematics branches (joints, travel,
            clearance), the one chosen and the one planned to (None for a joint goal).
        summary_version: :data:`SUMMARY_VERSION` of the layout.
        extra: keys this version does not know (kept when a summary is read and rewritten).
    """

    success: bool
    reason: str
    planner: str
    seed: int
    n_vertices: int
    d_ab: float | None
    n_ab: int
    planning_time_s: float
    total_time_s: float
    final_end_effector: list[float]
    final_base_attitude: list[float]
    final_end_effector_error_m: float
    final_base_attitude_error_deg: float
    max_abs_torque_nm: float
    duration_s: float
    collision_free: bool
    within_joint_limits: bool
    model_urdf: str
    joint_names: list[str]
    end_effector_frame: str
    goal_end_effector: list[float]
    goal_base_attitude: list[float]
    goal_joints: list[float]
    start_joints: list[float]
    base: str
    system_com: list[float]
    t_connect_s: float | None
    tree_sizes: list[int]
    timings_s: StageTimings
    versions: Versions
    uncorrected_end_effector_error_m: float
    uncorrected_base_attitude_error_deg: float
    exact_arrival: ArrivalReport | None
    straight_path_gap_deg: float
    steering: SteeringReport | None
    apf: ApfReport | None = None
    model_source: ModelSource | None = None
    clearance: ClearanceReport | None = None
    path_quality: PathQuality | None = None
    timing: TimingReport | None = None
    goal_branches: GoalBranches | None = None
    capture: CaptureReport | None = None
    summary_version: int = SUMMARY_VERSION
    extra: JSONObject = field(default_factory=dict)

    def to_json(self) -> dict[str, JSONValue]:
        """The summary.json object (keys in the order of the fields)."""
        out: dict[str, JSONValue] = {}
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            if f.name == "extra" or (f.name in _OMIT_WHEN_NONE and value is None):
                continue
            out[f.name] = _block_json(f.name, value)
        out.update(self.extra)
        return out

    @classmethod
    def from_json(cls, data: object, where: str = "summary.json") -> RunSummary:
        """Read a summary.json object.

        Raises:
            OutputError: not an ffplan summary (not an object, keys missing, a newer layout,
                a block that does not hold its keys).
        """
        if not isinstance(data, dict):
            raise OutputError(f"{where}: not an ffplan run summary (a JSON object)")
        version = data.get("summary_version", 1)
        if isinstance(version, bool) or not isinstance(version, int) or version > SUMMARY_VERSION:
            raise OutputError(f"{where}: summary_version {version!r} is newer than this ffplan "
                              f"reads ({SUMMARY_VERSION}); upgrade ffplan")
        names = [f.name for f in dataclasses.fields(cls) if f.name != "extra"]
        required = [f.name for f in dataclasses.fields(cls)
                    if f.default is dataclasses.MISSING and f.default_factory is
                    dataclasses.MISSING]
        missing = [k for k in required if k not in data]
        if missing:
            raise OutputError(f"{where}: not an ffplan run summary (missing "
                              f"{', '.join(missing[:5])}{', ...' if len(missing) > 5 else ''})")
        known = {k: _block(k, data[k], f"{where}: {k}") for k in names if k in data}
        known["summary_version"] = version
        extra = {k: v for k, v in data.items() if k not in names}
        return cls(**known, extra=extra)

    def get(self, key: str, default: JSONValue = None) -> JSONValue:
        """A value by its summary.json key, as summary.json holds it (tables, CSV columns).

        ``default`` for a key the summary does not hold, or holds as null.
        """
        if key in self.extra:
            return self.extra[key]
        names = {f.name for f in dataclasses.fields(self)} - {"extra"}
        value = _block_json(key, getattr(self, key)) if key in names else None
        return default if value is None else value


def _block(key: str, value: Any, where: str) -> Any:
    """A top-level value of summary.json as its field holds it (a record for a block)."""
    if key in _STAGES:
        return stage_from_json(_STAGES[key], value, where)
    if key in _RECORDS:
        return None if value is None and key in _OMIT_WHEN_NONE else \
            _RECORDS[key].from_json(value, where)
    return value


def _block_json(key: str, value: Any) -> JSONValue:
    """A field's value as summary.json holds it."""
    if key in _STAGES:
        return stage_to_json(value)
    return value.to_json() if isinstance(value, Record) else value
