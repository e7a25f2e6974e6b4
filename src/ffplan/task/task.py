"""The task: the chaser and its scene, the start state, the typed goals, tolerances and margins.

Every planner takes a :class:`Task`: the tree planners through the roles of
:class:`~ffplan.planning.planner.PlanningProblem` (the start and goal states, the system, a
goal score, the workspace and its target), which a task provides, and the steering optimiser
and the arrival stage through its typed goals. A scenario is turned into a task once
(:func:`ffplan.scenario.problem.load_problem`).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass
from typing import Self

import numpy as np

from ffplan._types import FloatArray
from ffplan.collision import CollisionScene
from ffplan.dynamics.system import FreeFloatingSystem
from ffplan.dynamics.workspace import ChaserWorkspace
from ffplan.robot.chaser import ChaserModel
from ffplan.robot.ik_branches import BranchSearch
from ffplan.task.goals import (
    BaseAttitudeGoal,
    CaptureGoal,
    EndEffectorGoal,
    JointGoal,
    Margins,
    Tolerances,
)


@dataclass(frozen=True)
class Task:
    """What to plan, for every planner.

    Attitudes are state coordinates of the chaser's base kind: a yaw (1,) or a quaternion (4,).

    Attributes:
        chaser: the robot.
        scene: its collision scene (the hard clearances of every pair).
        system: the free-floating system the tree planners grow their trees in.
        start_joints: the joints at t = 0 (n,), rad; the chaser starts at rest.
        start_att: the satellite's attitude at t = 0.
        r_cm: the system's centre of mass in CS_ine (3,), m (fixed: zero momentum).
        arm_goal: the arm's goal: joints, or an end-effector pose.
        base_goal: the satellite's attitude at the end.
        goal_joints: the joints the path ends at (n,), rad: the joint goal's, or the inverse
            kinematics branch chosen for an end-effector goal.
        goal_ee: the end-effector position (3,), m, CS_ine, at the goal joints and attitude.
        tolerances: the errors allowed at the end.
        margins: what the optimiser keeps beyond the hard clearances.
        goal_branches: the end-effector goal's inverse-kinematics branches, the chosen one
            first (None for a joint goal).
        capture: the capture of a moving target's grasp frame at a given time (None: a
            point-to-point task to a still goal); ``arm_goal`` is then the grasp frame's pose
            at that time.
    """

    chaser: ChaserModel
    scene: CollisionScene
    system: FreeFloatingSystem
    start_joints: FloatArray
    start_att: FloatArray
    r_cm: FloatArray
    arm_goal: JointGoal | EndEffectorGoal
    base_goal: BaseAttitudeGoal
    goal_joints: FloatArray
    goal_ee: FloatArray
    tolerances: Tolerances
    margins: Margins
    goal_branches: BranchSearch | None = None
    capture: CaptureGoal | None = None

    @property
    def goal_att(self) -> FloatArray:
        """The goal attitude (state coordinates)."""
        return self.base_goal.attitude

    @property
    def end_effector_goal(self) -> EndEffectorGoal | None:
        """The arm's goal when it is an end-effector pose (its joints are then free)."""
        return self.arm_goal if isinstance(self.arm_goal, EndEffectorGoal) else None

    @property
    def start_state(self) -> FloatArray:
        """x(0): the start joints at rest, the start attitude (the system's packing)."""
        return self.system.pack(self.start_joints, np.zeros(self.chaser.model.nv),
                                self.start_att)

    @property
    def goal_state(self) -> FloatArray:
        """x(t_f): the goal joints at rest, the goal attitude."""
        return self.system.pack(self.goal_joints, np.zeros(self.chaser.model.nv),
                                self.goal_att)

    @property
    def workspace(self) -> ChaserWorkspace:
        """The potential field's view of the system (APF)."""
        return ChaserWorkspace(self.system)

    @property
    def target_position(self) -> FloatArray:
        """The end-effector target in the workspace's coordinates (APF)."""
        return self.goal_ee[: self.chaser.kind.workspace_dim]

    @property
    def goal_score(self) -> Callable[[FloatArray], FloatArray]:
        """The end-effector distance (m) of states (M, dim) to the goal (RRT's best vertex)."""
        system, goal = self.system, self.goal_ee

        def end_effector_distance(states: FloatArray) -> FloatArray:
            return np.asarray(np.linalg.norm(system.end_effector_positions(states) - goal,
                                             axis=1), dtype=float)
        return end_effector_distance

    @property
    def coordinates(self) -> Callable[[FloatArray], FloatArray]:
        """A path's coordinates of states: the joints θ."""
        return self.system.theta

    def aimed_at(self, attitude: FloatArray) -> Self:
        """The same task ending at another satellite attitude (state coordinates)."""
        goal = dataclasses.replace(self.base_goal, attitude=np.asarray(attitude, dtype=float))
        return dataclasses.replace(self, base_goal=goal)

    def point_to_point(self) -> Task:
        """The same task without its capture: to the grasp frame's pose at t_c, ending at rest."""
        return dataclasses.replace(self, capture=None)

    def toward(self, goal_joints: FloatArray) -> Task:
        """The same task ending at other goal joints (another inverse-kinematics branch)."""
        return dataclasses.replace(self, goal_joints=np.asarray(goal_joints, dtype=float))
