"""A capture of a target that does not move is the point-to-point plan to its grasp frame.

With zero spin and no drift the grasp frame is a still pose and its velocity is zero: the
capture task's plan must be the point-to-point planner's plan to that pose (the target's
obstacles fixed where the target is, ``[trajectory] duration`` = t_c), which is written here
as an ordinary scenario from the target's pose.
"""

from __future__ import annotations

import copy
import tomllib
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin
import pytest

from ffplan.run.plan import PlanOutcome, plan
from ffplan.scenario import parse_scenario

CAPTURE = Path(__file__).resolve().parents[2] / "models" / "scenarios" / "capture"


def _zyx(R: np.ndarray) -> list[float]:
    """ZYX angles [yaw, pitch, roll] of a rotation (the scenario file's 3D convention)."""
    return [float(a) for a in pin.rpy.matrixToRpy(R)[::-1]]


def _rot(angles: list[float]) -> np.ndarray:
    """The rotation of planar [yaw] or 3D ZYX angles."""
    if len(angles) == 1:
        return np.asarray(pin.rpy.rpyToMatrix(0.0, 0.0, angles[0]))
    return np.asarray(pin.rpy.rpyToMatrix(angles[2], angles[1], angles[0]))


def _still_pair(name: str) -> tuple[dict[str, Any], dict[str, Any]]:
    """(capture of the still target, the point-to-point scenario to its grasp frame)."""
    data = tomllib.loads((CAPTURE / f"{name}.toml").read_text())
    target = data["target"]
    dim = len(target["position"])
    target["angular_velocity"] = [0.0] * (1 if dim == 2 else 3)
    target.pop("velocity", None)
    still = copy.deepcopy(data)
    R_t = _rot(target["attitude"])
    p_t = np.zeros(3)
    p_t[:dim] = target["position"]

    def world(center: list[float]) -> list[float]:
        c = np.zeros(3)
        c[:dim] = center
        return [float(x) for x in (p_t + R_t @ c)[:dim]]

    p2p = copy.deepcopy(data)
    t_c = float(p2p["goal"].pop("capture_time"))
    p2p["goal"]["end_effector"] = world(target["grasp_position"])
    if "grasp_attitude" in target:
        R_g = R_t @ _rot(target["grasp_attitude"])
        p2p["goal"]["end_effector_attitude"] = _zyx(R_g) if dim == 3 else \
            [float(np.arctan2(R_g[1, 0], R_g[0, 0]))]
    tol = p2p["tolerance"]
    tol["end_effector"] = tol.pop("capture_position")
    for key in ("capture_velocity", "capture_angular_velocity"):
        tol.pop(key, None)
    for ob in p2p["obstacles"]:
        if ob.pop("on", None) == "target":
            R_o = R_t @ _rot(ob.get("rotation", [0.0] * (1 if dim == 2 else 3)))
            ob["center"] = world(ob["center"])
            ob["rotation"] = _zyx(R_o) if dim == 3 else \
                [float(np.arctan2(R_o[1, 0], R_o[0, 0]))]
    del p2p["target"]
    p2p.setdefault("trajectory", {})["duration"] = t_c
    return still, p2p


def _plans(name: str) -> tuple[PlanOutcome, PlanOutcome]:
    still, p2p = _still_pair(name)
    where = CAPTURE / f"{name}.toml"
    return (plan(parse_scenario(still, where), n_threads=1),
            plan(parse_scenario(p2p, where), n_threads=1))


def test_still_planar_target_gives_the_point_to_point_plan() -> None:
    captured, direct = _plans("planar_spin_2")
    assert captured.summary.success and direct.summary.success
    # bit for bit: the same task, steered by the same code
    assert np.array_equal(captured.trajectory.t, direct.trajectory.t)
    assert np.array_equal(captured.trajectory.theta, direct.trajectory.theta)
    report = captured.summary.capture
    assert report is not None
    assert report.t_c_s == pytest.approx(20.0, abs=1e-12)
    assert report.relative_position_m < 1e-9 and report.relative_velocity_m_s < 1e-12
    # a spinning target's plan is another one: the capture path is not the still one
    spinning = plan(parse_scenario(tomllib.loads((CAPTURE / "planar_spin_2.toml").read_text()),
                                   CAPTURE / "planar_spin_2.toml"), n_threads=1)
    assert spinning.summary.success
    assert spinning.trajectory.theta.shape != captured.trajectory.theta.shape or \
        not np.allclose(spinning.trajectory.theta, captured.trajectory.theta, atol=1e-3)


def test_still_3d_target_gives_the_point_to_point_plan() -> None:
    captured, direct = _plans("ur5_spin_3")
    assert captured.summary.success and direct.summary.success
    assert captured.trajectory.theta.shape == direct.trajectory.theta.shape
    # the grasp pose comes through ZYX angles in the point-to-point file: equal to rounding
    np.testing.assert_allclose(captured.trajectory.t, direct.trajectory.t, rtol=0, atol=1e-9)
    np.testing.assert_allclose(captured.trajectory.theta, direct.trajectory.theta, rtol=0,
                               atol=1e-8)
