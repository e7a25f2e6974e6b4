"""Build and check the attitude-steering suite: models/scenarios/suite/*.toml.

Run from anywhere (offline, a few seconds per task):

    python models/build_suite.py            # rewrite every suite file, print the table
    python models/build_suite.py --check    # recompute every file as ffplan does, compare
                                            # with its header comment, print the table
    python models/build_suite.py --check --markdown   # the table of suite/README.md
    python models/build_suite.py --only ur5_panel_reach   # (re)build one task

With zero momentum the base attitude at the end of a joint path depends only on the path's
geometry. The *straight-path gap* of a task is the geodesic angle between its goal base
attitude and the attitude that the straight joint path start → goal joints leaves
(``ffplan info --gap FILE``, :func:`ffplan.optimize.gap.straight_path_report`). Each 3D task
here places that gap on purpose: the goal base attitude is

    goal = straight ⊗ exp(gap · axis)        (axis in the base frame at the straight end)

and since ffplan solves the goal joints by inverse kinematics with the base *at the goal
attitude* (which moves the goal joints, hence the straight end attitude), the goal attitude is
iterated to a fixed point. The planar tasks fix the start → goal turn (40°, 90°) instead and
report the gap that results.

Start joints come from fixed-base inverse kinematics of a named pre-grasp / stowed pose (the
base is at the origin of CS_ine at t = 0), rounded to 1 mrad; the goal joints are whatever
``load_problem`` solves from the written file. Every number in a file's header comment is
printed by this script (the table) from the file as ffplan loads it.
"""

from __future__ import annotations

import argparse
import math
import re
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin
from scipy.spatial.transform import Rotation

from ffplan.bases.rotations import quat_multiply, quat_to_zyx, zyx_to_quat
from ffplan.dynamics.inverse import damping_gain_limit
from ffplan.optimize.gap import straight_path_attitude, straight_path_report
from ffplan.robot import load_chaser
from ffplan.robot.ik import end_effector_pose
from ffplan.scenario import load_scenario, parse_scenario
from ffplan.scenario.problem import Problem, load_problem

HERE = Path(__file__).resolve().parent
SUITE = HERE / "scenarios" / "suite"
#: header line every suite file carries; tests/test_suite_files.py parses it
GAP_LINE = re.compile(r"^# straight-path gap: (?P<gap>[0-9]+\.[0-9]{2}) deg", re.MULTILINE)
#: joints must stay this far inside their limits at start and goal (rad)
JOINT_MARGIN = 0.05
#: obstacle clearance required at start and goal (m): the planning clearance
CLEARANCE = 0.005
T_RK = 0.01
Vec = tuple[float, ...]


@dataclass(frozen=True)
class Box:
    """A box obstacle (the suite uses boxes only: coal's cylinder depths are unreliable)."""

    name: str
    center: Vec
    size: Vec
    rotation: Vec | None = None  # ZYX Euler, rad
    note: str = ""


@dataclass(frozen=True)
class Task:
    """One suite task. Lengths m, angles rad unless the name says deg."""

    name: str
    robot: str
    story: str  # what the task is (header comment, wrapped as written)
    base_mass: float  # kg (satellite + the arm's base link, as the bundled scenarios)
    base_size: Vec  # box (m) whose uniform-density inertia is used (the URDF box is 1 m)
    mass_note: str
    start_pose: Vec  # start end-effector position, CS_ine = satellite frame at t = 0
    start_rotation: Vec | None  # ZYX of the start end-effector frame (None: position only)
    start_seed: Vec  # IK seed for the start
    goal_ee: Vec
    goal_ee_attitude: Vec | None  # ZYX, or None: position-only goal
    gap_deg: float = 0.0  # 3D: the straight-path gap placed on purpose
    axis: Vec = (0.0, 0.0, 1.0)  # 3D: gap axis in the base frame
    axes: str = "yaw"  # label of the axes the gap is about
    turn_deg: float = 0.0  # planar: start → goal base turn
    obstacles: tuple[Box, ...] = ()
    duration: float = 60.0  # s
    n_vertices: int = 4000
    u_rrt: float = 2.0
    control_subset: int = 0
    blocked: bool = False  # the straight joint path is meant to collide
    start_joints: Vec | None = None  # given directly (a stowed pose) instead of start_pose
    base_inertia: float | None = None  # planar: I_zz (kg m^2) instead of the box's
    g_rrt: float | None = None  # None: half the damping-stability bound
    notes: tuple[str, ...] = field(default_factory=tuple)

    @property
    def planar(self) -> bool:
        return self.robot == "paper_planar_2dof"

    @property
    def path(self) -> Path:
        return SUITE / f"{self.name}.toml"


def box_inertia(mass: float, size: Vec) -> list[float]:
    a, b, c = (s * s for s in size)
    return [round(mass * (b + c) / 12.0, 4), round(mass * (a + c) / 12.0, 4),
            round(mass * (a + b) / 12.0, 4)]


def unit(*v: float) -> Vec:
    a = np.asarray(v, dtype=float)
    return tuple(float(x) for x in a / np.linalg.norm(a))


def target_satellite(face_point: Vec, yaw_deg: float = 0.0, pitch_deg: float = 0.0,
                     size: Vec = (0.6, 0.6, 0.6), fixture: Vec = (0.0, 0.0),
                     panels: tuple[str, ...] = ("left", "right"), panel_length: float = 1.5,
                     prefix: str = "target") -> tuple[Box, ...]:
    """A target satellite: a box body and solar panels along its y axis, in CS_ine.

    Args:
        face_point: the point of the body's -x face in front of which the grasp fixture is (m).
        yaw_deg, pitch_deg: the body's attitude (ZYX, deg; roll 0).
        size: body edges (m).
        fixture: (y, z) of ``face_point`` on the face, from the face centre, body frame (m).
        panels: which panels ("left": +y, "right": -y); 0.3 m wide, 2 cm thick, front edges
            flush with the -x face, in the body's z = 0 plane.
    """
    rot = (math.radians(yaw_deg), math.radians(pitch_deg), 0.0)
    R = np.asarray(Rotation.from_euler("ZYX", rot).as_matrix())
    face = np.asarray(face_point, dtype=float)
    centre = face + R @ np.array([size[0] / 2, -fixture[0], -fixture[1]])
    rotation = rot if (yaw_deg or pitch_deg) else None
    angles = (f" (yawed {yaw_deg:g} deg)" if yaw_deg else "") + (
        f" (pitched {pitch_deg:g} deg)" if pitch_deg else "")
    boxes = [Box(f"{prefix}_body", tuple(np.round(centre, 4)), size, rotation,
                 note=f"the target satellite: a {' x '.join(f'{v:g}' for v in size)} m body"
                 f"{angles}, grasp fixture on its -x face ...")]
    for side in panels:
        sign = 1.0 if side == "left" else -1.0
        local = np.array([-size[0] / 2 + 0.15, sign * (size[1] / 2 + panel_length / 2), 0.0])
        boxes.append(Box(f"{prefix}_panel_{side}", tuple(np.round(centre + R @ local, 4)),
                         (0.3, panel_length, 0.02), rotation,
                         note="... and its solar panels along its y axis, front edges flush with "
                         "that face" if side == panels[0] else ""))
    return tuple(boxes)


def along(point: Vec, zyx: Vec, distance: float) -> Vec:
    """``point`` moved ``distance`` (m) along the z axis of a frame with ZYX angles ``zyx``."""
    z = np.asarray(Rotation.from_euler("ZYX", zyx).as_matrix())[:, 2]
    return tuple(float(v) for v in np.round(np.asarray(point) + distance * z, 4))


# ---------------------------------------------------------------------------------------------
# the tasks

PI = math.pi
DOWN_X = (0.0, PI / 2, 0.0)  # ZYX of a tool frame whose z axis points along +x

UP_X = (0.0, -PI / 2, 0.0)  # ZYX of a tool frame whose z axis points along -x
YAW25_X = (math.radians(25.0), PI / 2, 0.0)  # tool z along +x turned 25 deg about z
PITCH15_X = (0.0, math.radians(75.0), 0.0)  # tool z along +x tilted 15 deg up (towards +z)
#: bang-bang torque of birrt for the xArm7: its flange link (joint 7) is very light (the same
#: reason |g_rrt| must stay below 0.038, printed in each file), so keep u_rrt small
XARM_U = 0.5

TASKS: list[Task] = [
    Task(
        name="ur5_final_approach",
        robot="ur5_chaser",
        story="""A six-DoF final approach on a heavy chaser: the UR5 chaser moves its tool 0.25 m
        straight in from a pre-grasp hold to the grasp pose 0.10 m in front of a grasp fixture on
        the -x face of a target satellite (a 0.6 m body with two solar panels), tool axis along +x
        at both ends (pose goal). The goal base attitude is 1 degree (yaw) from what the straight
        joint path leaves: the smallest steering of the suite, on its heaviest base, so each
        degree costs the most joint motion.""",
        base_mass=250.0, base_size=(1.0, 1.0, 1.0),
        mass_note="""a 250 kg satellite (a small-satellite bus at the heavy end) instead of the
        bundled 174 kg root body (satellite + the UR5's 4 kg base_link); inertia of a uniform
        1 m cube, m/6. Arm/base mass ratio 0.07.""",
        start_pose=(1.10, -0.15, 0.05), start_rotation=DOWN_X,
        start_seed=(-1.475, -0.67, -1.893, -2.15, -1.571, 3.045),
        goal_ee=(1.35, -0.15, 0.05), goal_ee_attitude=DOWN_X,
        gap_deg=1.0, axis=(0.0, 0.0, 1.0), axes="yaw",
        obstacles=(
            Box("target_body", (1.75, 0.0, 0.0), (0.6, 0.6, 0.6),
                note="the target satellite: a 0.6 m body whose -x face is at x = 1.45 m ..."),
            Box("target_panel_left", (1.60, 1.05, 0.0), (0.3, 1.5, 0.02),
                note="... and its two solar panels along y, front edges flush with that face"),
            Box("target_panel_right", (1.60, -1.05, 0.0), (0.3, 1.5, 0.02)),
        ),
        duration=40.0, n_vertices=4000, control_subset=8,
    ),
    Task(
        name="ur5_stuck_panel",
        robot="ur5_chaser",
        story="""A capture behind a stuck panel: a solar panel of the target is stuck
        half-deployed and sticks 0.24 m out of the target's -x face towards the chaser. The UR5's
        tool starts at a pre-grasp hold above the panel (z = +0.25 m) and has to reach the grasp
        pose below it (z = -0.25 m, 0.15 m in front of the face), tool axis along +x at both ends
        (pose goal). The straight joint path drives the wrist through the panel: the tool has to
        go around the panel's free edge, and steer 6 degrees about a horizontal axis (pitch and
        roll) on the way.""",
        base_mass=120.0, base_size=(1.0, 1.0, 1.0),
        mass_note="""a 120 kg satellite instead of the bundled 174 kg root body (satellite + the
        UR5's 4 kg base_link); inertia of a uniform 1 m cube, m/6. Arm/base mass ratio 0.14.""",
        start_pose=(1.30, 0.10, 0.25), start_rotation=DOWN_X,
        start_seed=(0.036, -1.113, -1.333, -2.266, -1.571, 1.535),
        goal_ee=(1.30, 0.10, -0.25), goal_ee_attitude=DOWN_X,
        gap_deg=6.0, axis=unit(0.6, 0.8, 0.0), axes="pitch+roll",
        obstacles=(
            Box("target_body", (1.75, 0.15, -0.10), (0.6, 0.9, 0.8),
                note="the target satellite: a 0.6 x 0.9 x 0.8 m body, -x face at x = 1.45 m ..."),
            Box("stuck_panel", (1.33, 0.15, 0.0), (0.24, 0.7, 0.02),
                note="""... and the stuck panel (its first 0.24 m; the rest is folded against the
                body), 2 cm thick, in the plane z = 0 between the start and the goal"""),
        ),
        duration=60.0, n_vertices=4000, control_subset=8, blocked=True,
    ),
    Task(
        name="ur5_stowed_reach",
        robot="ur5_chaser",
        story="""Unstow and reach on a light chaser: the UR5 starts stowed, folded in front of the
        chaser's +x face with its tool tucked in and pointing back at the chaser, and reaches a
        capture point 0.10 m in front of the target's -x face, 0.66 m away. Position-only goal
        (the tool's attitude at the capture point is free: three redundant joint directions).
        The goal base attitude is 12 degrees from what the straight path leaves, about an axis
        with equal yaw, pitch and roll components.""",
        base_mass=60.0, base_size=(1.0, 1.0, 1.0),
        mass_note="""a 60 kg microsatellite-class bus instead of the bundled 174 kg root body
        (satellite + the UR5's 4 kg base_link); inertia of a uniform 1 m cube, m/6. Arm/base mass
        ratio 0.28: the arm turns the base a lot, so 12 degrees is within reach.""",
        start_pose=(0.642, 0.109, -0.274), start_rotation=UP_X,
        start_seed=(0.0, -1.8, 2.6, -2.4, -1.571, 0.0),
        goal_ee=(1.30, 0.15, -0.35), goal_ee_attitude=None,
        gap_deg=12.0, axis=unit(1.0, -1.0, 1.0), axes="yaw+pitch+roll",
        obstacles=(
            Box("target_body", (1.70, 0.15, -0.20), (0.6, 0.8, 0.8),
                note="the target satellite: a 0.6 x 0.8 x 0.8 m body, -x face at x = 1.40 m"),
        ),
        duration=90.0, n_vertices=4000, control_subset=8,
    ),
    Task(
        name="ur5_handle_transfer",
        robot="ur5_chaser",
        story="""Handle to handle: after a first grasp the UR5 moves its tool 0.33 m sideways along
        the target's -x face, from one grasp handle to the next (both 0.15 m in front of the face,
        tool axis along +x: pose goal). An antenna mast, 5 cm square and 20 cm long, sticks out
        of the face between the handles: the straight joint path sweeps the tool and wrist
        through it. The goal asks the chaser to end close to its start attitude; the straight
        path would leave it turned by 4 degrees, mostly in yaw (gap about -z).""",
        base_mass=180.0, base_size=(1.0, 1.0, 1.0),
        mass_note="""a 180 kg satellite instead of the bundled 174 kg root body (satellite + the
        UR5's 4 kg base_link); inertia of a uniform 1 m cube, m/6. Arm/base mass ratio 0.09.""",
        start_pose=(1.30, 0.45, -0.10), start_rotation=DOWN_X,
        start_seed=(-1.55, -1.628, -0.966, -2.119, -1.571, 3.121),
        goal_ee=(1.30, 0.12, -0.10), goal_ee_attitude=DOWN_X,
        gap_deg=4.0, axis=(0.0, 0.0, -1.0), axes="yaw",
        obstacles=(
            Box("target_body", (1.75, 0.20, -0.10), (0.6, 0.9, 0.6),
                note="the target satellite: a 0.6 x 0.9 x 0.6 m body, -x face at x = 1.45 m ..."),
            Box("antenna_mast", (1.35, 0.215, -0.10), (0.2, 0.05, 0.05),
                note="... and the antenna mast on that face, between the two handles"),
        ),
        duration=60.0, n_vertices=4000, control_subset=8, blocked=True,
    ),
    Task(
        name="panda_final_approach",
        robot="panda_chaser",
        story="""A seven-DoF final approach to a target that is not aligned with the chaser: the
        target satellite is yawed by 25 degrees, and the Panda moves its hand 0.20 m from a
        pre-grasp hold straight in to the grasp pose, approach axis normal to the target's face
        at both ends (pose goal; one redundant joint direction, the elbow). The goal base
        attitude is 2 degrees from what the straight path leaves, about a horizontal axis (pitch
        and roll), on a heavy base.""",
        base_mass=200.0, base_size=(1.0, 1.0, 1.0),
        mass_note="""a 200 kg satellite instead of the bundled 140.6 kg root body (satellite +
        panda_link0); inertia of a uniform 1 m cube, m/6. Arm/base mass ratio 0.08.""",
        start_pose=(1.25, -0.20, -0.20), start_rotation=YAW25_X,
        start_seed=(-0.122, -0.832, -0.76, -2.583, 2.153, 1.094, 1.136),
        goal_ee=along((1.25, -0.20, -0.20), YAW25_X, 0.20), goal_ee_attitude=YAW25_X,
        gap_deg=2.0, axis=unit(1.0, 1.0, 0.0), axes="pitch+roll",
        obstacles=target_satellite(along((1.25, -0.20, -0.20), YAW25_X, 0.26), yaw_deg=25.0,
                                   fixture=(-0.12, 0.0)),
        duration=40.0, n_vertices=5000, control_subset=16,
    ),
    Task(
        name="panda_position_only",
        robot="panda_chaser",
        story="""Repositioning on the large inverse-kinematics manifold of a redundant arm: the
        Panda's hand leaves a grasp fixture on the target's -x face (hand axis along +x) and
        moves 0.52 m to a hold point in front of a second fixture lower on the other side of
        the face. Position-only goal: the hand's attitude at the hold point is left free (to a
        later visual-servoing step), so the goal has four redundant joint directions. The goal
        base attitude is 8 degrees from what the straight path leaves, about an axis with equal
        yaw, pitch and roll components.""",
        base_mass=100.0, base_size=(1.0, 1.0, 1.0),
        mass_note="""a 100 kg satellite instead of the bundled 140.6 kg root body (satellite +
        panda_link0), as in panda_redundant; inertia of a uniform 1 m cube, m/6. Arm/base mass
        ratio 0.17.""",
        start_pose=(1.40, 0.25, -0.20), start_rotation=DOWN_X,
        start_seed=(2.294, -1.255, -0.682, -2.275, 2.444, 1.94, -0.968),
        goal_ee=(1.35, -0.20, -0.45), goal_ee_attitude=None,
        gap_deg=8.0, axis=unit(-1.0, 1.0, -1.0), axes="yaw+pitch+roll",
        obstacles=target_satellite((1.50, 0.0, -0.30), size=(0.6, 0.9, 0.6)),
        duration=60.0, n_vertices=5000, control_subset=16,
    ),
    Task(
        name="panda_radiator_fin",
        robot="panda_chaser",
        story="""Around a radiator fin: the Panda's hand moves 0.35 m sideways along the target's
        -x face, from a pre-grasp hold on one side of a radiator fin (0.40 m tall, 2 cm thick,
        standing 0.24 m out of the face) to the grasp pose on its other side, hand axis along +x
        at both ends (pose goal). The straight joint path drives the hand through the fin: it has
        to go around the fin's front edge (or over or under it) and steer 5 degrees in yaw.""",
        base_mass=150.0, base_size=(1.0, 1.0, 1.0),
        mass_note="""a 150 kg satellite instead of the bundled 140.6 kg root body (satellite +
        panda_link0); inertia of a uniform 1 m cube, m/6. Arm/base mass ratio 0.11.""",
        start_pose=(1.35, -0.25, -0.25), start_rotation=DOWN_X,
        start_seed=(0.789, -1.425, -0.802, -2.314, 2.249, 1.991, 0.614),
        goal_ee=(1.35, 0.10, -0.25), goal_ee_attitude=DOWN_X,
        gap_deg=5.0, axis=(0.0, 0.0, 1.0), axes="yaw",
        obstacles=target_satellite((1.41, -0.07, -0.25), size=(0.6, 0.9, 0.6)) + (
            Box("radiator_fin", (1.33, -0.07, -0.25), (0.24, 0.02, 0.40),
                note="the radiator fin on the face, between the start and the goal"),),
        duration=60.0, n_vertices=5000, control_subset=16, blocked=True,
    ),
    Task(
        name="panda_stowed_reach",
        robot="panda_chaser",
        story="""Unstow and reach on the lightest base of the suite: the Panda starts parked, folded
        down in front of the chaser's +x face (hand 0.40 m from the face, pointing along +x), and
        reaches a capture point 0.10 m in front of the target's face, 0.67 m away. Position-only
        goal (four redundant joint directions). The goal base attitude is 15 degrees from what
        the straight path leaves (the largest gap of the suite), about an axis with yaw, pitch
        and roll components; it lies against the straight path's own turn, so the chaser ends
        closer to its start attitude than the straight path leaves it.""",
        base_mass=50.0, base_size=(1.0, 1.0, 1.0),
        mass_note="""a 50 kg microsatellite bus instead of the bundled 140.6 kg root body
        (satellite + panda_link0); inertia of a uniform 1 m cube, m/6. Arm/base mass ratio 0.34:
        the arm turns the base a lot.""",
        start_pose=(0.90, 0.0, -0.45), start_rotation=DOWN_X,
        start_seed=(1.721, -1.423, -1.969, -2.345, 1.394, 1.184, -0.143),
        goal_ee=(1.40, 0.20, -0.05), goal_ee_attitude=None,
        gap_deg=15.0, axis=unit(1.0, -2.0, 1.0), axes="yaw+pitch+roll",
        obstacles=target_satellite((1.50, 0.20, -0.05)),
        duration=90.0, n_vertices=5000, control_subset=16,
    ),
    Task(
        name="xarm7_final_approach",
        robot="xarm7_chaser",
        story="""Final approach with the xArm7 (seven DoF) to a target pitched by 15 degrees: the
        flange moves 0.20 m from a pre-grasp hold straight in to the grasp pose 0.10 m in front of
        the target's face, tool axis normal to that face at both ends (pose goal). The goal base
        attitude is 3 degrees (yaw) from what the straight path leaves.""",
        base_mass=90.0, base_size=(1.0, 1.0, 1.0),
        mass_note="""the bundled xarm7_chaser's satellite (90 kg; the root body also carries the
        xArm7's 0.9 kg link_base), inertia of a uniform 1 m cube, m/6. Arm/base mass ratio
        0.11.""",
        start_pose=(1.05, -0.10, -0.25), start_rotation=PITCH15_X,
        start_seed=(-1.542, -1.113, 0.935, 0.566, -2.095, 1.775, 1.128),
        goal_ee=along((1.05, -0.10, -0.25), PITCH15_X, 0.20), goal_ee_attitude=PITCH15_X,
        gap_deg=3.0, axis=(0.0, 0.0, 1.0), axes="yaw",
        obstacles=target_satellite(along((1.05, -0.10, -0.25), PITCH15_X, 0.30),
                                   pitch_deg=-15.0, fixture=(-0.10, -0.12)),
        duration=40.0, n_vertices=5000, control_subset=16, u_rrt=XARM_U,
    ),
    Task(
        name="xarm7_thruster_pod",
        robot="xarm7_chaser",
        story="""Past a thruster pod: the xArm7's flange moves 0.45 m from a pre-grasp hold at the
        upper left of the target's -x face (tool axis along +x) to a capture point at its lower
        right, 0.20 m in front of the face; a thruster pod (0.20 m deep, 0.10 m square) stands on
        the face between them, and the straight joint path drives the wrist through it.
        Position-only goal (four redundant joint directions). The goal base attitude is 7 degrees
        from what the straight path leaves, about a horizontal axis (pitch and roll).""",
        base_mass=120.0, base_size=(1.0, 1.0, 1.0),
        mass_note="""a 120 kg satellite instead of the bundled 90.9 kg root body (satellite +
        link_base); inertia of a uniform 1 m cube, m/6. Arm/base mass ratio 0.09.""",
        start_pose=(1.20, 0.20, -0.05), start_rotation=DOWN_X,
        start_seed=(-0.212, -1.373, 0.501, 0.855, -2.557, 1.024, -0.226),
        goal_ee=(1.20, -0.20, -0.25), goal_ee_attitude=None,
        gap_deg=7.0, axis=unit(-1.0, 1.0, 0.0), axes="pitch+roll",
        obstacles=target_satellite((1.40, 0.0, -0.15), size=(0.6, 0.8, 0.6)) + (
            Box("thruster_pod", (1.30, 0.07, -0.18), (0.20, 0.10, 0.10),
                note="the thruster pod on the face, between the start and the goal"),),
        duration=60.0, n_vertices=5000, control_subset=16, u_rrt=XARM_U, blocked=True,
    ),
    Task(
        name="xarm7_stowed_reach",
        robot="xarm7_chaser",
        story="""Unstow and reach on a light chaser: the xArm7 starts stowed, folded in front of the
        chaser's +x face with its flange tucked in and pointing back at the chaser, and reaches a
        capture point 0.15 m in front of the target's face, 0.62 m away. Position-only goal
        (four redundant joint directions). The goal base attitude is 10 degrees from what the
        straight path leaves, about an axis with yaw, pitch and roll components.""",
        base_mass=60.0, base_size=(1.0, 1.0, 1.0),
        mass_note="""a 60 kg microsatellite-class bus instead of the bundled 90.9 kg root body
        (satellite + link_base); inertia of a uniform 1 m cube, m/6. Arm/base mass ratio 0.17.""",
        start_pose=(0.0, 0.0, 0.0), start_rotation=None, start_seed=(),
        start_joints=(0.0, -0.5, 0.0, 0.2, 0.0, 0.8, 0.0),
        goal_ee=(1.25, 0.15, 0.05), goal_ee_attitude=None,
        gap_deg=10.0, axis=unit(1.0, -1.5, -1.0), axes="yaw+pitch+roll",
        obstacles=target_satellite((1.40, 0.15, 0.05)),
        duration=90.0, n_vertices=5000, control_subset=16, u_rrt=XARM_U,
    ),
    Task(
        name="ur10_handle_sweep",
        robot="ur10_chaser",
        story="""Handle to handle with the larger UR10 (1.3 m reach): after a first grasp the tool
        moves 0.45 m sideways along the target's -x face, from one grasp handle to the next (both
        0.15 m in front of the face, tool axis along +x: pose goal). An 8 cm square antenna mast
        sticks 0.20 m out of the face between the handles, and the straight joint path sweeps
        the forearm past it, close but clear. The goal base attitude is 20 degrees from what
        the straight path leaves, mostly in yaw, with some pitch.""",
        base_mass=264.0, base_size=(1.0, 1.0, 1.0),
        mass_note="""the bundled ur10_chaser's root body: a 260 kg satellite + the UR10's 4 kg
        base_link; inertia of a uniform 1 m cube, m/6. Arm/base mass ratio 0.11 (on a lighter
        base the goal joints, solved at the goal attitude, and the straight path's end attitude
        have no common fixed point: each moves the other too much).""",
        start_pose=(1.40, 0.30, -0.10), start_rotation=DOWN_X,
        start_seed=(-1.475, -0.67, -1.893, -2.15, -1.571, 3.045),
        goal_ee=(1.40, -0.15, -0.10), goal_ee_attitude=DOWN_X,
        gap_deg=20.0, axis=unit(0.0, 0.3, 1.0), axes="yaw+pitch",
        obstacles=(
            Box("target_body", (1.85, 0.075, -0.10), (0.6, 1.0, 0.6),
                note="the target satellite: a 0.6 x 1.0 x 0.6 m body, -x face at x = 1.55 m ..."),
            Box("antenna_mast", (1.45, 0.075, -0.10), (0.2, 0.08, 0.08),
                note="... and the antenna mast on that face, between the two handles"),
        ),
        duration=60.0, n_vertices=4000, control_subset=8,
    ),
    Task(
        name="ur10_stowed_reach",
        robot="ur10_chaser",
        story="""Unstow and reach with the UR10: the arm starts folded in front of
        the chaser's +x face, tool pointing back at the chaser, and reaches the grasp pose
        0.12 m in front of the target's -x face, tool axis along +x (pose goal: the tool turns
        by 180 degrees). The goal base attitude is 30 degrees from what the straight path
        leaves, mostly about the chaser's x axis (the arm's mount axis), with pitch and yaw
        components.""",
        base_mass=200.0, base_size=(1.0, 1.0, 1.0),
        mass_note="""a 200 kg satellite instead of the bundled 264 kg root body (satellite + the
        UR10's 4 kg base_link); inertia of a uniform 1 m cube, m/6. Arm/base mass ratio
        0.14.""",
        start_pose=(0.85, 0.10, -0.35), start_rotation=UP_X,
        start_seed=(0.0, -1.8, 2.6, -2.4, -1.571, 0.0),
        goal_ee=(1.50, 0.15, -0.30), goal_ee_attitude=DOWN_X,
        gap_deg=30.0, axis=unit(1.0, 0.25, -0.25), axes="roll+pitch+yaw",
        obstacles=(
            Box("target_body", (1.92, 0.15, -0.20), (0.6, 0.8, 0.8),
                note="the target satellite: a 0.6 x 0.8 x 0.8 m body, -x face at x = 1.62 m"),
        ),
        duration=90.0, n_vertices=4000, control_subset=8,
    ),
    Task(
        name="z1_sample_reach",
        robot="z1_chaser",
        story="""A small arm on a very light chaser: the Unitree Z1 (six DoF, 0.7 m reach) moves its
        gripper 0.43 m from a hold at the upper left of the target's -x face (tool axis along +x)
        to a sampling point at its lower right, 0.15 m in front of the face. Position-only goal
        (three redundant joint directions). The goal base attitude is 35 degrees from what the
        straight path leaves, mostly about the chaser's x axis (the arm's mount axis), with
        pitch and yaw components.""",
        base_mass=20.0, base_size=(1.0, 1.0, 1.0),
        mass_note="""a 20 kg satellite instead of the bundled 40.5 kg root body (satellite + the
        Z1's 0.47 kg link00); inertia of a uniform 1 m cube, m/6. Arm/base mass ratio 0.24.""",
        start_pose=(0.95, 0.15, -0.20), start_rotation=DOWN_X,
        start_seed=(0.15, 1.2, -1.2, 0.0, 0.0, 0.0),
        goal_ee=(0.95, -0.20, 0.05), goal_ee_attitude=None,
        gap_deg=35.0, axis=unit(-1.0, 0.2, 0.2), axes="roll+pitch+yaw",
        obstacles=target_satellite((1.10, 0.0, -0.05), size=(0.6, 0.8, 0.6)),
        duration=90.0, n_vertices=4000, control_subset=8,
    ),
    Task(
        name="z1_fin_detour",
        robot="z1_chaser",
        story="""Around a fin with the Z1: the gripper moves 0.30 m sideways in front of the
        target's -x face, from a pre-grasp hold on one side of a fin (0.30 m tall, 2 cm thick,
        standing 0.22 m out of the face) to the grasp pose on its other side, tool axis along +x
        at both ends (pose goal). The straight joint path drives the gripper through the fin:
        it has to go around it and steer 25 degrees about the chaser's x axis (the arm's mount
        axis) on the way.""",
        base_mass=25.0, base_size=(1.0, 1.0, 1.0),
        mass_note="""a 25 kg satellite instead of the bundled 40.5 kg root body (satellite + the
        Z1's 0.47 kg link00); inertia of a uniform 1 m cube, m/6. Arm/base mass ratio 0.19.""",
        start_pose=(0.95, -0.15, -0.25), start_rotation=DOWN_X,
        start_seed=(-0.15, 1.2, -1.2, 0.0, 0.0, 0.15),
        goal_ee=(0.95, 0.15, -0.25), goal_ee_attitude=DOWN_X,
        gap_deg=25.0, axis=(1.0, 0.0, 0.0), axes="roll",
        obstacles=target_satellite((1.15, 0.0, -0.25), size=(0.6, 0.8, 0.6)) + (
            Box("fin", (1.04, 0.0, -0.25), (0.22, 0.02, 0.30),
                note="the fin on the face, between the start and the goal"),),
        duration=60.0, n_vertices=4000, control_subset=8, blocked=True,
    ),
    Task(
        name="planar_turn_40",
        robot="paper_planar_2dof",
        story="""The paper's section 5 task with twice the turn: the planar chaser of Rybus et al.
        (Tables I-II) moves its end effector from (0.7, -0.1) m to (1.2, -0.1) m past the paper's
        obstacle while the satellite turns 40 degrees (the paper: 20). The straight joint path
        (which cuts through the obstacle) turns it much less, so the rest has to be steered.""",
        base_mass=60.0, base_size=(0.5, 0.5, 0.1), base_inertia=1.875,
        mass_note="""the paper's satellite (Table I): 60 kg, 1.875 kg m^2 about z (the bundled
        values, written out).""",
        start_pose=(0.7, -0.1), start_rotation=None, start_seed=(),
        start_joints=(0.982, -2.608),
        goal_ee=(1.2, -0.1), goal_ee_attitude=None, turn_deg=40.0,
        obstacles=(Box("obstacle", (0.895, 0.025), (0.1, 0.1),
                       note="the paper's obstacle (sides parallel to the CS_ine axes)"),),
        duration=60.0, n_vertices=5000, u_rrt=0.5, g_rrt=-5.0, blocked=True,
    ),
    Task(
        name="planar_turn_90",
        robot="paper_planar_2dof",
        story="""A quarter turn with the paper's planar chaser: the end effector moves from the
        paper's start (0.7, -0.1) m to (0.9, 0.3) m past the paper's obstacle while the
        satellite turns 90 degrees, on a lighter satellite than the paper's. A two-link arm
        turns its base only by closed loops in joint space: the straight joint path (which cuts
        through the obstacle) leaves more than half of the turn to steer.""",
        base_mass=40.0, base_size=(0.5, 0.5, 0.1), base_inertia=1.25,
        mass_note="""a 40 kg satellite, 1.25 kg m^2 about z: the paper's body (Table I) scaled by
        2/3 in mass and inertia.""",
        start_pose=(0.7, -0.1), start_rotation=None, start_seed=(),
        start_joints=(0.982, -2.608),
        goal_ee=(0.9, 0.3), goal_ee_attitude=None, turn_deg=90.0,
        obstacles=(Box("obstacle", (0.895, 0.025), (0.1, 0.1),
                       note="the paper's obstacle (sides parallel to the CS_ine axes)"),),
        duration=90.0, n_vertices=5000, u_rrt=0.5, g_rrt=-5.0, blocked=True,
    ),
    Task(
        name="planar_turn_135",
        robot="paper_planar_2dof",
        story="""Three eighths of a turn with the paper's planar chaser on a light satellite: the
        end effector moves from the paper's start (0.7, -0.1) m to (0.9, 0.3) m past the paper's
        obstacle while the satellite turns 135 degrees. A second box above the satellite
        (obstacle_2) takes away much of the room a turning arm sweeps. One closed joint loop of
        this chaser turns its base by a few to about 20 degrees where the arm clears both boxes at
        every attitude of the turn, so the plan needs several loops.""",
        base_mass=30.0, base_size=(0.5, 0.5, 0.1), base_inertia=0.9375,
        mass_note="""a 30 kg satellite, 0.9375 kg m^2 about z: the paper's body (Table I) halved in
        mass and inertia.""",
        start_pose=(0.7, -0.1), start_rotation=None, start_seed=(),
        start_joints=(0.982, -2.608),
        goal_ee=(0.9, 0.3), goal_ee_attitude=None, turn_deg=135.0,
        obstacles=(Box("obstacle", (0.895, 0.025), (0.1, 0.1),
                       note="the paper's obstacle (sides parallel to the CS_ine axes)"),
                   Box("obstacle_2", (0.2, 0.75), (0.3, 0.1),
                       note="a second box above the satellite")),
        duration=120.0, n_vertices=5000, u_rrt=0.5, g_rrt=-5.0, blocked=True,
    ),
    Task(
        name="planar_turn_180",
        robot="paper_planar_2dof",
        story="""A half turn with the paper's planar chaser on a light satellite: the satellite
        turns 180 degrees while the end effector moves from the paper's start (0.7, -0.1) m to
        (-0.7, -0.22) m, about where the start pose's end effector would be after the whole chaser
        turned half round its centre of mass. The straight joint path cuts through the paper's
        obstacle and turns the base the wrong way, so the loops have to turn it by more than 180
        degrees; a second box above the satellite (obstacle_2) takes away room.""",
        base_mass=30.0, base_size=(0.5, 0.5, 0.1), base_inertia=0.9375,
        mass_note="""a 30 kg satellite, 0.9375 kg m^2 about z: the paper's body (Table I) halved in
        mass and inertia.""",
        start_pose=(0.7, -0.1), start_rotation=None, start_seed=(),
        start_joints=(0.982, -2.608),
        goal_ee=(-0.7, -0.22), goal_ee_attitude=None, turn_deg=180.0,
        obstacles=(Box("obstacle", (0.895, 0.025), (0.1, 0.1),
                       note="the paper's obstacle (sides parallel to the CS_ine axes)"),
                   Box("obstacle_2", (0.2, 0.75), (0.3, 0.1),
                       note="a second box above the satellite")),
        duration=180.0, n_vertices=5000, u_rrt=0.5, g_rrt=-5.0, blocked=True,
    ),
]


# ---------------------------------------------------------------------------------------------
# building


def fixed_base_ik(robot: str, pos: Vec, zyx: Vec | None, seed: Vec) -> np.ndarray:
    """Joints putting the end effector at ``pos`` (and ``zyx``) with the base at the origin."""
    chaser = load_chaser(robot, load_visuals=False)
    model, data = chaser.model, chaser.model.createData()
    lo, hi = chaser.lower_limits, chaser.upper_limits
    theta = np.clip(np.array(seed, dtype=float), lo, hi)
    target = None if zyx is None else pin.Quaternion(
        *np.roll(zyx_to_quat(np.array(zyx)), 1)).toRotationMatrix()
    fid, nvb = chaser.ee_frame_id, chaser.nv_base
    planar = chaser.base == "planar"
    err = np.inf
    for _ in range(2000):
        q = chaser.neutral_q(theta)
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacements(model, data)
        frame = data.oMf[fid]
        J = np.array(pin.getFrameJacobian(model, data, fid, pin.LOCAL_WORLD_ALIGNED))[:, nvb:]
        e = [np.array(pos, dtype=float) - frame.translation[: len(pos)]]
        rows = [J[: len(pos)]]
        if target is not None:
            e.append(frame.rotation @ pin.log3(frame.rotation.T @ target))
            rows.append(J[3:])
        e_all, Jm = np.concatenate(e), np.vstack(rows)
        if planar and target is None:
            e_all, Jm = e_all[:2], Jm[:2]
        err = float(np.linalg.norm(e_all))
        if err < 1e-12:
            break
        damping = 1e-4 if err < 1e-3 else 1e-2
        step = Jm.T @ np.linalg.solve(Jm @ Jm.T + damping * np.eye(Jm.shape[0]), e_all)
        step *= min(1.0, 0.2 / float(np.max(np.abs(step))))
        theta = np.clip(theta + step, lo, hi)
    if err > 1e-6:
        raise SystemExit(f"start pose {pos} of {robot} not reached from seed {seed}: {err:.3g}")
    # joints that turn more than once (UR5, xArm7): the same pose with |angle| <= pi
    wrapped = (theta + np.pi) % (2.0 * np.pi) - np.pi
    theta = np.where((wrapped > lo) & (wrapped < hi), wrapped, theta)
    return np.round(theta, 3)


def _fmt(values: Any, digits: int = 4) -> str:
    """A vector for comments; -0.00 printed as 0.00 (it would flip with rounding noise)."""
    def one(v: float) -> str:
        text = f"{float(v):.{digits}f}"
        return text[1:] if text.startswith("-") and float(text) == 0.0 else text

    return "[" + ", ".join(one(v) for v in np.ravel(values)) + "]"


def _kv(key: str, value: str, comment: str = "") -> str:
    """``key = value`` with the comment aligned at column 40 (or after a long value)."""
    text = f"{key} = {value}"
    if not comment:
        return text
    return f"{text.ljust(38)}  # {comment}" if len(text) < 38 else f"{text}   # {comment}"


def _num(x: float, digits: int = 12) -> str:
    text = f"{float(x):.{digits}f}".rstrip("0")
    return text + "0" if text.endswith(".") else text


def _vec(values: Any, digits: int = 12) -> str:
    return "[" + ", ".join(_num(v, digits) for v in np.ravel(values)) + "]"


def scenario_data(task: Task, start: np.ndarray, goal_att: np.ndarray, g_rrt: float,
                  att_range: float = 60.0) -> dict[str, Any]:
    """The task as the dict ``parse_scenario`` takes (what the TOML file holds)."""
    chaser = load_chaser(task.robot, load_visuals=False)
    robot: dict[str, Any] = {"model": task.robot, "base_mass": task.base_mass}
    if task.planar:
        robot["base_inertia"] = (task.base_inertia if task.base_inertia is not None
                                 else box_inertia(task.base_mass, task.base_size)[2])
    else:
        robot["base_inertia"] = box_inertia(task.base_mass, task.base_size)
    goal: dict[str, Any] = {"end_effector": list(task.goal_ee),
                            "base_attitude": [float(a) for a in goal_att]}
    if task.goal_ee_attitude is not None:
        goal["end_effector_attitude"] = list(task.goal_ee_attitude)
    n = chaser.n_joints
    planner: dict[str, Any] = {
        "algorithm": "optimize", "n_vertices": task.n_vertices, "k_rk": 10, "t_rk": T_RK,
        "k_bi": 2, "u_rrt": task.u_rrt, "g_rrt": g_rrt, "zeta": [0.0, 0.0, 1.0, 1.0],
        "attitude_range_deg": att_range, "seed": 1,
    }
    if task.control_subset:
        planner["control_subset"] = task.control_subset
    obstacles = []
    for box in task.obstacles:
        ob: dict[str, Any] = {"name": box.name, "shape": "box", "center": list(box.center),
                              "size": list(box.size)}
        if box.rotation is not None:
            ob["rotation"] = list(box.rotation)
        obstacles.append(ob)
    effort = chaser.model.effortLimit[chaser.nv_base:]
    return {
        "name": task.name,
        "robot": robot,
        "start": {"joints": [float(x) for x in start],
                  "base_attitude": [0.0] if task.planar else [0.0, 0.0, 0.0]},
        "goal": goal,
        "tolerance": {"end_effector": 0.01, "base_attitude": 0.5},
        "obstacles": obstacles,
        "planner": planner,
        "trajectory": {"duration": task.duration},
        "limits": {"torque": [float(e) for e in effort][:n]},
    }


def attitude_range(gap_deg: float, turn_deg: float) -> float:
    """birrt's random-attitude range: about 2 x the gap + 10 deg, and at least half the start ->
    goal turn + 10 deg (the ball is centred on the mid attitude), rounded up to 5 deg."""
    need = max(2.0 * gap_deg + 10.0, 0.5 * turn_deg + 10.0)
    return float(min(180.0, 5 * math.ceil(need / 5.0)))


def expq(rotvec: np.ndarray) -> np.ndarray:
    angle = float(np.linalg.norm(rotvec))
    if angle == 0.0:
        return np.array([0.0, 0.0, 0.0, 1.0])
    axis = rotvec / angle
    return np.concatenate([axis * math.sin(angle / 2), [math.cos(angle / 2)]])


def damping_limit(problem: Problem) -> float:
    """The |g_rrt| bound ``ffplan plan`` checks (scenario.problem._check_damping, same samples)."""
    chaser = problem.chaser
    rng = np.random.default_rng(0)
    lo = np.maximum(chaser.lower_limits, -np.pi)
    hi = np.minimum(chaser.upper_limits, np.pi)
    thetas = np.vstack([problem.start_joints, problem.goal_joints,
                        rng.uniform(lo, hi, (16, lo.size))])
    return damping_gain_limit(chaser, thetas, T_RK)


def start_joints(task: Task) -> np.ndarray:
    if task.start_joints is not None:
        return np.array(task.start_joints, dtype=float)
    return fixed_base_ik(task.robot, task.start_pose, task.start_rotation, task.start_seed)


def solve(task: Task) -> tuple[dict[str, Any], Problem]:
    """The task's scenario with the goal attitude at its fixed point, and the loaded problem."""
    start = start_joints(task)
    if task.planar:
        goal_att = np.array([math.radians(task.turn_deg)])
        data = scenario_data(task, start, goal_att, -1e-3)
        problem = load_problem(parse_scenario(data, task.path))
    else:
        goal_att = np.zeros(3)
        axis = np.asarray(task.axis, dtype=float)
        turn = expq(math.radians(task.gap_deg) * axis / np.linalg.norm(axis))
        zyx_step = np.inf
        for _ in range(100):
            data = scenario_data(task, start, goal_att, -1e-3)
            problem = load_problem(parse_scenario(data, task.path))
            end = straight_path_attitude(problem.chaser, problem.start_joints,
                                         problem.goal_joints, problem.start_att)
            new = quat_to_zyx(quat_multiply(end, turn))
            zyx_step = float(np.max(np.abs(new - goal_att)))
            goal_att = new
            if zyx_step < 1e-11:
                break
        if zyx_step > 1e-10:
            raise SystemExit(f"{task.name}: the goal attitude did not settle ({zyx_step:.2g})")
    limit = damping_limit(problem)
    g_rrt = task.g_rrt if task.g_rrt is not None else -float(f"{0.5 * limit:.2g}")
    report = straight_path_report(problem)
    att_range = attitude_range(float(report["straight_path_gap_deg"]),  # type: ignore[arg-type]
                               float(report["start_goal_attitude_deg"]))  # type: ignore[arg-type]
    data = scenario_data(task, start, goal_att, g_rrt, att_range)
    problem = load_problem(parse_scenario(data, task.path))
    return data, problem


# ---------------------------------------------------------------------------------------------
# measuring a loaded problem (what the comments and the table report)


@dataclass
class Measure:
    gap_deg: float
    turn_deg: float
    travel_m: float
    clearance_m: float  # straight_path_report's smallest clearance (any checked pair)
    closest_pair: str
    obstacle_clearance: dict[str, float]  # per obstacle along the straight path
    self_clearance_m: float  # self-collision pairs along the straight path
    start_clearance_m: float  # obstacles at the start
    goal_clearance_m: float  # obstacles at the goal
    start_self_m: float
    goal_self_m: float
    start_ee: np.ndarray
    goal_joints: np.ndarray
    joint_margin_rad: float
    damping_limit: float
    straight_att: list[float]
    axes_deg: np.ndarray  # rotation vector straight → goal in the base frame, deg
    ik_margin_rad: float  # second-nearest minus nearest IK solution's distance to the start
    ik_seed: str  # the IK seed that found the goal joints (start: the start joints)


def _clearances(problem: Problem, q: np.ndarray) -> tuple[dict[str, float], float]:
    scene = problem.scene
    obstacle_ids = set(scene.obstacle_ids)
    per: dict[str, float] = {ob.name: np.inf for ob in problem.scenario.obstacles}
    self_d = np.inf
    for a, b, d, _, _ in scene.pair_distances(q):
        if a in obstacle_ids or b in obstacle_ids:
            k = scene.obstacle_ids.index(a if a in obstacle_ids else b)
            name = problem.scenario.obstacles[k].name
            per[name] = min(per[name], d)
        else:
            self_d = min(self_d, d)
    return per, self_d


def ik_margin(problem: Problem) -> tuple[float, str]:
    """How clearly the goal joints are ffplan's pick: the joint travel (rad) from the start to
    the second-nearest usable IK branch minus that to the chosen one (``Problem.goal_branches``),
    and the seed that found the chosen one (``start``: the start joints)."""
    assert problem.goal_branches is not None
    usable = problem.goal_branches.usable()
    if len(usable) < 2:
        return math.inf, usable[0].seed
    return usable[1].travel_rad - usable[0].travel_rad, usable[0].seed


def measure(problem: Problem) -> Measure:
    from ffplan.optimize.gap import STRAIGHT_SAMPLES, straight_path_replay
    from ffplan.scenario.problem import (
        configuration as _configuration,  # the configuration ffplan checks
    )

    report = straight_path_report(problem)
    chaser = problem.chaser
    planar = chaser.base == "planar"
    rep = straight_path_replay(problem)
    per: dict[str, float] = {ob.name: np.inf for ob in problem.scenario.obstacles}
    self_d = np.inf
    for q in rep.q[:: max(1, STRAIGHT_SAMPLES // 400)]:
        p, s = _clearances(problem, q)
        per = {k: min(v, p[k]) for k, v in per.items()}
        self_d = min(self_d, s)
    qs = _configuration(chaser, problem.start_joints, problem.start_att, problem.r_cm)
    qg = _configuration(chaser, problem.goal_joints, problem.goal_att, problem.r_cm)
    ps, ss = _clearances(problem, qs)
    pg, sg = _clearances(problem, qg)
    lo, hi = chaser.lower_limits, chaser.upper_limits
    margin = float(min(np.min(problem.start_joints - lo), np.min(hi - problem.start_joints),
                       np.min(problem.goal_joints - lo), np.min(hi - problem.goal_joints)))
    R0 = np.eye(3)
    if planar:
        end = np.array([report["straight_path_final_base_attitude"][0]])
        axes = np.array([0.0, 0.0, math.degrees(problem.goal_att[0] - end[0])])
        R0 = pin.rpy.rpyToMatrix(0.0, 0.0, float(problem.start_att[0]))
    else:
        end_q = zyx_to_quat(np.array(report["straight_path_final_base_attitude"]))
        Re = pin.Quaternion(*np.roll(end_q, 1)).toRotationMatrix()
        Rg = pin.Quaternion(*np.roll(problem.goal_att, 1)).toRotationMatrix()
        axes = np.degrees(pin.log3(Re.T @ Rg))
    start_ee = end_effector_pose(chaser, problem.start_joints, R0, problem.r_cm)[0]
    dim = 2 if planar else 3
    travel = float(np.linalg.norm(problem.goal_ee[:dim] - start_ee[:dim]))
    clear = report["straight_path_min_clearance_m"]
    margin_ik, seed_ik = ik_margin(problem)
    return Measure(
        gap_deg=float(report["straight_path_gap_deg"]),  # type: ignore[arg-type]
        turn_deg=float(report["start_goal_attitude_deg"]),  # type: ignore[arg-type]
        travel_m=travel,
        clearance_m=float(clear) if clear is not None else math.inf,  # type: ignore[arg-type]
        closest_pair=str(report["straight_path_closest_pair"]),
        obstacle_clearance=per, self_clearance_m=self_d,
        start_clearance_m=min(ps.values(), default=math.inf),
        goal_clearance_m=min(pg.values(), default=math.inf),
        start_self_m=ss, goal_self_m=sg, start_ee=start_ee,
        goal_joints=problem.goal_joints.copy(), joint_margin_rad=margin,
        damping_limit=damping_limit(problem),
        straight_att=list(report["straight_path_final_base_attitude"]),  # type: ignore[arg-type]
        axes_deg=axes,
        ik_margin_rad=margin_ik, ik_seed=seed_ik,
    )


# ---------------------------------------------------------------------------------------------
# writing


def _wrap(text: str, width: int = 95) -> list[str]:
    import textwrap

    out: list[str] = []
    for para in text.strip().split("\n\n"):
        out += textwrap.wrap(" ".join(para.split()), width=width - 2) or [""]
        out.append("")
    return [f"# {line}".rstrip() for line in out[:-1]]


def blocked_text(task: Task, m: Measure) -> str:
    hits = sorted((d, k) for k, d in m.obstacle_clearance.items() if d < CLEARANCE)
    if hits:
        parts = [f"{k} ({100 * d:+.1f} cm)" for d, k in hits]
        verb = "collides with" if hits[0][0] < 0 else "comes closer than the 5 mm clearance to"
        return f"blocked, it {verb} " + ", ".join(parts)
    if m.obstacle_clearance:
        d, k = min((d, k) for k, d in m.obstacle_clearance.items())
        return f"free, closest obstacle {k} at {100 * d:.1f} cm"
    return "no obstacles"


def header(task: Task, data: dict[str, Any], m: Measure) -> list[str]:
    """The header comment: the story, then every number, each printed by this script."""
    dof = len(data["start"]["joints"])
    lines = _wrap(task.story)
    lines.append("#")
    if task.planar:
        gap = (f"straight-path gap: {m.gap_deg:.2f} deg (ffplan info --gap), yaw; start -> goal "
               f"base turn {m.turn_deg:.2f} deg.")
    else:
        gap = (f"straight-path gap: {m.gap_deg:.2f} deg (ffplan info --gap), about "
               f"{task.axes}: from the straight path's end attitude to the goal "
               f"{_fmt(m.axes_deg, 2)} deg about the base x, y, z axes; start -> goal base "
               f"attitude {m.turn_deg:.2f} deg.")
    goal = "position and attitude" if task.goal_ee_attitude is not None else "position only"
    lines += _wrap(gap)
    lines += _wrap(f"end-effector travel: {m.travel_m:.3f} m (start pose to goal target); "
                   f"{dof} joints; goal {goal}.")
    lines += _wrap(f"straight joint path: {blocked_text(task, m)}; smallest clearance of any "
                   f"checked pair (ffplan info --gap) {100 * m.clearance_m:+.1f} cm "
                   f"({m.closest_pair}).")
    lines += _wrap(f"goal joints (ffplan solves them): {_fmt(m.goal_joints, 3)} rad.")
    dim = 2 if task.planar else 3
    lines += _wrap(f"start end effector {_fmt(m.start_ee[:dim], 3)} m; start / goal obstacle "
                   f"clearance {100 * m.start_clearance_m:.1f} / {100 * m.goal_clearance_m:.1f} cm;"
                   f" joints at least {m.joint_margin_rad:.2f} rad inside their limits.")
    lines.append("# every number above: python models/build_suite.py --check")
    return lines


def write(task: Task, data: dict[str, Any], m: Measure) -> None:
    """Write the task's TOML file: the header comment, then the scenario."""
    out = header(task, data, m)
    out.append(f'name = "{task.name}"')
    r, st, g, p = data["robot"], data["start"], data["goal"], data["planner"]
    out += ["", "[robot]", f'model = "{r["model"]}"']
    out += _wrap(task.mass_note)
    out.append(_kv("base_mass", _num(r["base_mass"], 3), "kg"))
    if task.planar:
        out.append(_kv("base_inertia", _num(r["base_inertia"], 4), "kg m^2 about z"))
    else:
        out.append(_kv("base_inertia", _vec(r["base_inertia"], 4), "kg m^2 (Ixx, Iyy, Izz)"))
    out += ["", "[start]"]
    out.append(_kv("joints", _vec(st["joints"], 3), "rad"))
    out.append(_kv("base_attitude", _vec(st["base_attitude"], 1),
                   "rad" if task.planar else "rad, ZYX Euler (yaw, pitch, roll)"))
    out += ["", "[goal]"]
    out.append(_kv("end_effector", _vec(g["end_effector"], 4), "m, CS_ine"))
    if "end_effector_attitude" in g:
        out.append(_kv("end_effector_attitude", _vec(g["end_effector_attitude"], 16),
                       "rad, ZYX"))
    if task.planar:
        out.append(_kv("base_attitude", _vec(g["base_attitude"], 16),
                       f"rad ({task.turn_deg:g} deg)"))
    else:
        out.append("# the straight path's end attitude turned by the gap (see the header):")
        out.append(_kv("base_attitude", _vec(g["base_attitude"], 14), "rad, ZYX"))
    out += ["", "[tolerance]", _kv("end_effector", "0.01", "m"),
            _kv("base_attitude", "0.5", "deg")]
    for box, ob in zip(task.obstacles, data["obstacles"], strict=True):
        out.append("")
        if box.note:
            out += _wrap(box.note)
        out += ["[[obstacles]]", f'name = "{ob["name"]}"', 'shape = "box"',
                _kv("center", _vec(ob["center"], 4), "m"),
                _kv("size", _vec(ob["size"], 4), "m, edge lengths")]
        if "rotation" in ob:
            out.append(_kv("rotation", _vec(ob["rotation"], 16), "rad, ZYX"))
    n = len(st["joints"])
    out += ["", "[planner]",
            _kv("algorithm", '"optimize"', "--planner birrt runs on these settings too"),
            _kv("n_vertices", str(p["n_vertices"]), "per tree (birrt)"),
            "k_rk = 10",
            _kv("t_rk", _num(p["t_rk"], 3), "s"),
            "k_bi = 2",
            _kv("u_rrt", _num(p["u_rrt"], 3), "N m"),
            _kv("g_rrt", _num(p["g_rrt"], 4),
                f"RK4 needs |g_rrt| < {m.damping_limit:.3g} here at t_rk = {T_RK} s"),
            "zeta = [0.0, 0.0, 1.0, 1.0]"]
    if "control_subset" in p:
        out.append(_kv("control_subset", str(p["control_subset"]),
                       f"random {p['control_subset']} of the 2^{n} bang-bang sign vectors"))
    out += [_kv("attitude_range_deg", _num(p["attitude_range_deg"], 1),
                "birrt: ~2 x gap + 10, >= half the turn + 10"),
            "seed = 1",
            "", "[trajectory]",
            _kv("duration", _num(data["trajectory"]["duration"], 1), "s"),
            "", "[limits]",
            _kv("torque", _vec(data["limits"]["torque"], 1), "N m, the URDF's effort limits")]
    for note in task.notes:
        out += _wrap(note)
    task.path.parent.mkdir(parents=True, exist_ok=True)
    task.path.write_text("\n".join(out) + "\n", encoding="utf-8")


# ---------------------------------------------------------------------------------------------
# checking


def check_file(path: Path) -> tuple[Problem, Measure, float | None]:
    """Load a suite file as ``ffplan info --gap`` does; the gap written in its header."""
    problem = load_problem(load_scenario(path))
    text = path.read_text(encoding="utf-8")
    found = GAP_LINE.search(text)
    return problem, measure(problem), float(found.group("gap")) if found else None


def problems(task: Task, problem: Problem, m: Measure) -> list[str]:
    out = []
    if m.joint_margin_rad < JOINT_MARGIN:
        out.append(f"joints only {m.joint_margin_rad:.3f} rad inside their limits")
    if min(m.start_clearance_m, m.goal_clearance_m) < CLEARANCE:
        out.append("start or goal closer than 5 mm to an obstacle")
    if min(m.start_self_m, m.goal_self_m) <= 0.0:
        out.append("start or goal in self-collision")
    blocked = any(d < CLEARANCE for d in m.obstacle_clearance.values())
    if blocked != task.blocked:
        out.append(f"blocked is {blocked}, meant {task.blocked}")
    if not task.planar and abs(m.gap_deg - task.gap_deg) > 1e-6:
        out.append(f"gap {m.gap_deg:.6f} deg, meant {task.gap_deg}")
    rows = (3 if task.planar else 6) if task.goal_ee_attitude is not None else (
        2 if task.planar else 3)
    redundant = problem.chaser.n_joints > rows  # the choice is a self-motion family's nearest
    if not redundant and m.ik_margin_rad < 0.3:
        out.append(f"goal joints not clearly the start branch's (IK seed {m.ik_seed}, margin "
                   f"{m.ik_margin_rad:.2f} rad)")
    # a planar half turn carries the end effector across the chaser's centre of mass
    longest = 1.5 if task.planar and task.turn_deg >= 180.0 else 0.8
    if not 0.15 - 1e-9 <= m.travel_m <= longest + 1e-9:
        out.append(f"travel {m.travel_m:.3f} m outside 0.15-{longest:g} m")
    return out


def table(rows: list[tuple[Task, Measure, Problem]], markdown: bool) -> str:
    """The suite table: one row per task, every number from the loaded file."""
    head = ["task", "robot", "DoF", "gap (deg)", "axes", "start-goal turn (deg)", "travel (m)",
            "straight-path clearance (m)", "blocked", "base mass (kg)", "goal"]
    if not markdown:
        head.append("IK margin (rad), seed")
    numeric = {"DoF", "gap (deg)", "start-goal turn (deg)", "travel (m)",
               "straight-path clearance (m)", "base mass (kg)"}
    body = []
    for task, m, problem in rows:
        blocked = any(d < CLEARANCE for d in m.obstacle_clearance.values())
        body.append([task.name, task.robot, str(problem.chaser.n_joints), f"{m.gap_deg:.2f}",
                     "yaw (planar)" if task.planar else task.axes, f"{m.turn_deg:.2f}",
                     f"{m.travel_m:.3f}", f"{m.clearance_m:+.4f}",
                     "yes" if blocked else "no", f"{task.base_mass:g}",
                     "pose" if task.goal_ee_attitude is not None else "position"])
        if not markdown:
            body[-1].append(f"{m.ik_margin_rad:.2f}, {m.ik_seed}")
    if markdown:
        lines = ["| " + " | ".join(head) + " |",
                 "|" + "|".join("---:" if h in numeric else "---" for h in head) + "|"]
        return "\n".join(lines + ["| " + " | ".join(r) + " |" for r in body])
    widths = [max(len(h), *(len(r[i]) for r in body)) for i, h in enumerate(head)]
    lines = ["  ".join(h.ljust(w) for h, w in zip(head, widths, strict=True))]
    lines += ["  ".join(c.ljust(w) for c, w in zip(r, widths, strict=True)) for r in body]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--check", action="store_true",
                    help="do not write: recompute every file and compare with its comment")
    ap.add_argument("--only", nargs="*", default=None, help="task names")
    ap.add_argument("--markdown", action="store_true", help="print the table as markdown")
    ap.add_argument("--reformat", action="store_true",
                    help="rewrite the files from their own values (comments and layout only)")
    args = ap.parse_args(argv)
    tasks = [t for t in TASKS if args.only is None or t.name in args.only]
    rows = []
    failures = []
    for task in tasks:
        if args.reformat:
            import tomllib

            data = tomllib.loads(task.path.read_text(encoding="utf-8"))
            data.setdefault("obstacles", [])
            write(task, data, measure(load_problem(load_scenario(task.path))))
        if args.check or args.reformat:
            problem, m, written = check_file(task.path)
            if written is None:
                failures.append(f"{task.name}: no 'straight-path gap' line in its header")
            elif abs(written - m.gap_deg) > 0.01:
                failures.append(f"{task.name}: header says {written:.2f} deg, ffplan gives "
                                f"{m.gap_deg:.4f}")
            text = task.path.read_text(encoding="utf-8")
            if header(task, _data_of(problem), m) != text.splitlines()[: len(
                    header(task, _data_of(problem), m))]:
                failures.append(f"{task.name}: header comment differs from the recomputed one "
                                "(rebuild)")
        else:
            data, problem = solve(task)
            m = measure(problem)
            write(task, data, m)
            problem, m, _ = check_file(task.path)
        failures += [f"{task.name}: {p}" for p in problems(task, problem, m)]
        rows.append((task, m, problem))
        print(f"{task.name}: gap {m.gap_deg:.4f} deg, travel {m.travel_m:.3f} m, clearance "
              f"{m.clearance_m:+.4f} m ({m.closest_pair}); obstacles "
              + ", ".join(f"{k} {v:+.3f}" for k, v in m.obstacle_clearance.items())
              + f"; self {m.self_clearance_m:+.3f}; start/goal {m.start_clearance_m:.3f}/"
              f"{m.goal_clearance_m:.3f} self {m.start_self_m:.3f}/{m.goal_self_m:.3f}",
              file=sys.stderr)
    print(table(rows, args.markdown))
    for f in failures:
        print("FAIL", f)
    return 1 if failures else 0


def _data_of(problem: Problem) -> dict[str, Any]:
    """Enough of the scenario dict for :func:`header`."""
    return {"start": {"joints": list(problem.start_joints)}}


if __name__ == "__main__":
    raise SystemExit(main())
