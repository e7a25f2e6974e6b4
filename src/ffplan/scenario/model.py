"""The typed scenario: robot, start, goal, tolerances, obstacles and the planner's options.

:class:`Scenario` is what ``scenario.toml`` says, validated (:mod:`ffplan.scenario.reader`);
its ``planner`` holds the modules' own options (:mod:`ffplan.scenario.settings`), and
:func:`scenario_toml` writes it back as the resolved scenario of a run directory
(docs/scenario.md).
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

from ffplan._types import FloatArray
from ffplan.bases import BaseKind
from ffplan.collision.obstacles import PLANAR_PRISM_HEIGHT, Obstacle
from ffplan.errors import ScenarioError
from ffplan.planning.registry import names, traits
from ffplan.robot.bundled import BUNDLED_MODELS
from ffplan.scenario.fields import BOUNDS
from ffplan.scenario.settings import PlannerSettings
from ffplan.scenario.target import TargetSettings
from ffplan.task import CaptureTolerances


@dataclass(frozen=True)
class Scenario:
    """A planning problem: robot, start, goal, tolerances, obstacles, planner settings."""

    path: Path | None
    name: str
    model: str
    base: str | None
    end_effector: str | None
    base_mass: float | None
    base_inertia: float | list[float] | None
    base_mass_scale: float
    start_joints: FloatArray
    start_attitude: FloatArray
    goal_end_effector: FloatArray | None
    goal_end_effector_attitude: FloatArray | None
    goal_joints: FloatArray | None
    goal_attitude: FloatArray
    tol_end_effector_m: float
    tol_attitude_deg: float
    obstacles: list[Obstacle]
    planner: PlannerSettings
    kind: BaseKind  # what [robot] resolves to: the given base, the bundled model's or the URDF's
    torque_limits: FloatArray | None = None
    duration_s: float | None = None
    sample_dt_s: float = 0.0025
    description: str = ""
    timing: str = "uniform"
    joint_velocity_limits: FloatArray | None = None
    goal_attitude_unwrapped: bool = False  # planar: the goal yaw as written, not wrapped
    # a capture without [goal] base_attitude: the satellite's attitude at t_c is free (the
    # problem chooses it; goal_attitude is then the start's, unused)
    goal_attitude_free: bool = False
    # a capture ([target]): the target, t_c and the tolerances at t_c (tol_end_effector_m is
    # then their position's)
    target: TargetSettings | None = None
    capture_time_s: float | None = None
    capture_tolerances: CaptureTolerances | None = None
    # [goal] capture_window: t_c is chosen in it (capture_time_s is then a candidate's)
    capture_window_s: tuple[float, float] | None = None

    def __post_init__(self) -> None:
        """A scenario built or copied through the API meets the file's bounds too."""
        for name, key in _BOUNDED.items():
            try:
                object.__setattr__(self, name, BOUNDS[key].accept(getattr(self, name)))
            except ValueError as err:
                where = str(self.path) if self.path else "<scenario>"
                raise ScenarioError(f"{where}: {key}: {err}") from None
        if self.timing == "time-optimal" and self.duration_s is not None:
            where = str(self.path) if self.path else "<scenario>"
            raise ScenarioError(f"{where}: [trajectory] duration: the time-optimal timing is "
                                "the shortest within [limits]; leave duration out, or use "
                                "timing = \"uniform\"")
        self._check_capture()

    def _check_capture(self) -> None:
        """A target, its capture time and tolerances come together, with a planner in time.

        The planner's traits say whether it plans to a moving goal.
        """
        where = str(self.path) if self.path else "<scenario>"
        if (self.target is None) != (self.capture_time_s is None) or \
                (self.target is None) != (self.capture_tolerances is None):
            raise ScenarioError(f"{where}: [goal] capture_time: a [target] needs its capture "
                                "time and tolerances, and they need a [target]")
        if self.target is None or traits(self.planner.algorithm).moving_goals:
            return
        movers = [name for name in names() if traits(name).moving_goals]
        still = [name for name in names() if not traits(name).moving_goals]
        raise ScenarioError(f"{where}: [planner] algorithm: moving targets are planned by "
                            f"{_joined(movers)} ({_joined(still)} plan to a still goal)")

    def with_overrides(self, **planner: Any) -> Scenario:
        """A copy with ``[planner]`` keys replaced (scenario names and units; None ignored).

        Each value meets the checks of the scenario file's key (its options' bounds).

        Raises:
            KeyError: not a ``[planner]`` key.
            OptionError: a value the key does not allow (``err.field`` names the key).
        """
        return replace(self, planner=self.planner.with_values(**planner))





#: the fields of :class:`Scenario` that hold a numeric key outside ``[planner]``
_BOUNDED = {"base_mass": "[robot] base_mass", "base_mass_scale": "[robot] base_mass_scale",
            "tol_end_effector_m": "[tolerance] end_effector",
            "tol_attitude_deg": "[tolerance] base_attitude",
            "duration_s": "[trajectory] duration", "sample_dt_s": "[trajectory] sample_dt",
            "timing": "[trajectory] timing", "capture_time_s": "[goal] capture_time"}


def scenario_toml(sc: Scenario) -> dict[str, Any]:
    """The scenario as a TOML table: every setting as resolved, paths as given (absolute).

    Reading it back (:func:`ffplan.scenario.parse_scenario`) gives the same scenario.
    """
    robot: dict[str, Any] = {"base": sc.kind.name}
    robot["model" if sc.model in BUNDLED_MODELS else "urdf"] = sc.model
    for key, value in (("end_effector", sc.end_effector), ("base_mass", sc.base_mass),
                       ("base_inertia", sc.base_inertia)):
        if value is not None:
            robot[key] = value
    robot["base_mass_scale"] = sc.base_mass_scale
    goal: dict[str, Any] = {} if sc.goal_attitude_free else \
        {"base_attitude": _floats(sc.goal_attitude)}
    if sc.goal_attitude_unwrapped:
        goal["base_attitude_unwrapped"] = True
    for name, vector in (("end_effector", sc.goal_end_effector),
                         ("end_effector_attitude", sc.goal_end_effector_attitude),
                         ("joints", sc.goal_joints)):
        if vector is not None:
            goal[name] = _floats(vector)
    out: dict[str, Any] = {
        "name": sc.name,
        "robot": robot,
        "start": {"joints": _floats(sc.start_joints),
                  "base_attitude": _floats(sc.start_attitude)},
        "goal": goal,
        "tolerance": {"end_effector": sc.tol_end_effector_m,
                      "base_attitude": sc.tol_attitude_deg},
        "planner": sc.planner.scenario_table(),
        "trajectory": {"sample_dt": sc.sample_dt_s, "timing": sc.timing},
        "obstacles": [obstacle_table(ob, sc.kind) for ob in sc.obstacles],
    }
    if sc.target is not None:
        _capture_tables(sc, out)
    if sc.description:
        out["description"] = sc.description
    if sc.duration_s is not None:
        out["trajectory"]["duration"] = sc.duration_s
    limits = {key: _floats(v) for key, v in (("torque", sc.torque_limits),
                                             ("joint_velocity", sc.joint_velocity_limits))
              if v is not None}
    if limits:
        out["limits"] = limits
    return out


def _capture_tables(sc: Scenario, out: dict[str, Any]) -> None:
    """``[target]``, ``[goal] capture_time`` and the ``[tolerance] capture_*`` keys."""
    from ffplan.scenario.target import CAPTURE_TOLERANCE_KEYS

    assert sc.target is not None and sc.capture_tolerances is not None
    out["target"] = sc.target.table()
    if sc.capture_window_s is None:
        out["goal"]["capture_time"] = sc.capture_time_s
    else:
        out["goal"]["capture_window"] = list(sc.capture_window_s)
    del out["tolerance"]["end_effector"]  # the capture's position tolerance
    for key, name in CAPTURE_TOLERANCE_KEYS.items():
        out["tolerance"][key] = getattr(sc.capture_tolerances, name)


def obstacle_table(ob: Obstacle, kind: BaseKind) -> dict[str, Any]:
    """One ``[[obstacles]]`` table of an obstacle (the inverse of the reader's)."""
    dim = kind.workspace_dim
    item: dict[str, Any] = {"name": ob.name, "shape": ob.shape,
                            "center": _floats(ob.center[:dim])}
    item["rotation"] = _floats(ob.rotation_zyx[: kind.io.n_interface])  # planar: the yaw
    if ob.size is not None:
        item["size"] = _floats(ob.size[:dim])
    if ob.radius is not None:
        item["radius"] = float(ob.radius)
    if ob.length is not None and not (kind.io.in_plane and ob.shape == "cylinder"
                                      and ob.length == PLANAR_PRISM_HEIGHT):
        item["length"] = float(ob.length)
    if ob.file is not None:
        item["file"] = str(ob.file)
    if ob.scale is not None:
        item["scale"] = _floats(ob.scale)
    if ob.clearance_m is not None:
        item["clearance"] = float(ob.clearance_m)
    if ob.on_target:
        item["on"] = "target"
    return item


def _joined(words: list[str]) -> str:
    """``a, b and c``."""
    return " and ".join(filter(None, [", ".join(words[:-1]), words[-1]])) if words else "none"


def _floats(values: Any) -> list[float]:
    return [float(x) for x in values]
