"""A run directory read back for display: trajectory columns, trees, goal and the model."""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

import numpy as np

from ffplan._types import FloatArray, IntArray
from ffplan.bases import BaseKind
from ffplan.collision import CollisionScene
from ffplan.collision.obstacles import Obstacle
from ffplan.errors import FfplanError, OutputError
from ffplan.robot.chaser import ChaserModel, apply_base_overrides, load_chaser
from ffplan.run.reader import load_run_scenario, read_trees
from ffplan.run.rundir import read_run, trajectory_columns
from ffplan.run.summary import RunSummary
from ffplan.scenario import Scenario
from ffplan.task import CaptureGoal


@dataclass(frozen=True)
class TreeData:
    """One motion tree of trees.npz.

    Attributes:
        states: (N, dim) vertex states [θ (n), v (nv), attitude (1 yaw | 4 quaternion)].
        parents: (N,) parent index of each vertex (−1 for the root).
    """

    states: FloatArray
    parents: IntArray


@dataclass(frozen=True)
class RunData:
    """What the figures and the replay need from a run directory.

    Attributes:
        outdir: the run directory.
        summary: summary.json.
        scenario: the resolved scenario.toml.
        chaser: the model, with the scenario's mass overrides (and visuals if asked).
        t: (N,) sample times (s).
        theta, dtheta, tau: (N, n) joints (rad), rates (rad/s), torques (N·m).
        base_position: (N, 3) satellite frame origin in CS_ine (m).
        att: (N,) attitude elements: planar yaw (rad) or (N, 4) quaternions (x, y, z, w).
        ee_position: (N, 3) end effector in CS_ine (m).
        r_cm: (3,) fixed system centre of mass in CS_ine (m).
        goal_ee: (3,) target end-effector position (m).
        goal_att: goal attitude state coordinates: yaw (1,) or quaternion (4,).
        goal_joints: (n,) goal joints (rad).
        t_connect: time of the connection T_A → T_B (s), None for one-tree planners.
        trees: trees A and B (B absent for one-tree planners); empty without trees.npz.
        pair: (i_A, i_B) connecting vertices (i_A only for one-tree planners).
    """

    outdir: Path
    summary: RunSummary
    scenario: Scenario
    chaser: ChaserModel
    t: FloatArray
    theta: FloatArray
    dtheta: FloatArray
    tau: FloatArray
    base_position: FloatArray
    att: FloatArray
    ee_position: FloatArray
    r_cm: FloatArray
    goal_ee: FloatArray
    goal_att: FloatArray
    goal_joints: FloatArray
    t_connect: float | None
    trees: tuple[TreeData, ...]
    pair: tuple[int, ...]

    @property
    def kind(self) -> BaseKind:
        """The chaser's base kind."""
        return self.chaser.kind

    @property
    def dim(self) -> int:
        """Workspace dimension: 2 (planar) or 3."""
        return self.kind.workspace_dim

    @property
    def n_joints(self) -> int:
        """Arm joints n."""
        return self.chaser.n_joints

    @property
    def label(self) -> str:
        """Legend label of the run: its planner's name."""
        return {"birrt": "bi-directional RRT", "rrt": "RRT (one tree)", "apf": "APF"}.get(
            self.summary.planner, self.summary.planner)

    @cached_property
    def capture(self) -> CaptureGoal | None:
        """The capture of a run with a ``[target]``: the target's motion and grasp frame.

        Built from the run's scenario.toml as ``ffplan plan`` builds it (None: no target); t_c
        is summary.json's (the time the plan met the target at) when it reports a capture.
        """
        target, t_c = self.scenario.target, self.scenario.capture_time_s
        if target is None or t_c is None or self.scenario.capture_tolerances is None:
            return None
        if self.summary.capture is not None:
            t_c = self.summary.capture.t_c_s
        return target.capture(target.motion(), t_c, self.scenario.capture_tolerances)

    def obstacles_at(self, t: float) -> list[Obstacle]:
        """The scenario's obstacles, those on the target fixed in CS_ine where they are at t (s).

        As the planner's still scene at t (``CollisionScene.fixed_obstacles``); a run without
        a target gets its obstacles as they are.
        """
        obstacles = list(self.scenario.obstacles)
        capture = self.capture
        if capture is None or not any(ob.on_target for ob in obstacles):
            return obstacles
        scene = CollisionScene(self.chaser, obstacles, self.scenario.planner.collision,
                               target=capture.motion)
        return scene.fixed_obstacles(t)

    def rotation(self, att: FloatArray) -> FloatArray:
        """Rotation matrices of attitude elements: yaw (…,) or quaternions (…, 4)."""
        return self.kind.matrix(att)

    def configurations(self) -> FloatArray:
        """(N, nq) Pinocchio configurations of the trajectory samples."""
        N = self.t.size
        q = np.tile(self.chaser.neutral_q(), (N, 1))
        q[:, self.chaser.nq_base :] = self.theta
        q[:, : self.chaser.nq_base] = self.kind.layout.root_q(self.base_position, self.att)
        return q

    def goal_configuration(self) -> FloatArray:
        """Pinocchio configuration of the goal state, the base placed by eq. 18."""
        kind = self.kind
        return kind.layout.configuration(self.chaser.model, self.goal_joints,
                                  kind.element(self.goal_att), self.r_cm)


def load_chaser_of(scenario: Scenario, load_visuals: bool) -> ChaserModel:
    """The scenario's chaser with its base mass and inertia overrides (as in load_problem)."""
    chaser = load_chaser(scenario.model, base=scenario.base,
                         end_effector=scenario.end_effector, load_visuals=load_visuals)
    apply_base_overrides(chaser, scenario.base_mass, scenario.base_inertia,
                         scenario.base_mass_scale)
    return chaser


def load_run_data(outdir: Path | str, *, load_visuals: bool = False) -> RunData:
    """Read a run directory (summary.json, trajectory.csv, scenario.toml, trees.npz).

    Raises:
        OutputError: the directory is missing or is not a readable run directory.
    """
    outdir = Path(outdir)
    if not outdir.is_dir():
        raise OutputError(f"run directory not found: {outdir}")
    for name in ("summary.json", "trajectory.csv", "scenario.toml"):
        if not (outdir / name).is_file():
            raise OutputError(f"{outdir} is not a run directory (no {name})")
    summary, header, rows = read_run(outdir)
    scenario = load_run_scenario(outdir)
    try:
        chaser = load_chaser_of(scenario, load_visuals)
    except FfplanError as err:
        raise OutputError(f"{outdir}/scenario.toml: {err}") from err
    _check_summary(summary, chaser, outdir / "summary.json")
    kind = chaser.kind
    n = chaser.n_joints

    def cols(*names: str) -> FloatArray:
        return trajectory_columns(outdir / "trajectory.csv", header, rows, list(names))

    joints = [str(i + 1) for i in range(n)]
    xyz = ("x", "y", "z")[: kind.workspace_dim]
    base = np.zeros((rows.shape[0], 3))
    ee = np.zeros((rows.shape[0], 3))
    base[:, : len(xyz)] = cols(*[f"base_{a}" for a in xyz])
    ee[:, : len(xyz)] = cols(*[f"ee_{a}" for a in xyz])
    att = kind.element(cols(*kind.io.csv_columns()))
    r_cm = np.asarray(summary.system_com, dtype=float)
    goal_att_iface = np.asarray(summary.goal_base_attitude)
    goal_att = kind.coords(kind.io.from_interface(goal_att_iface))
    goal_ee = np.zeros(3)
    goal_ee_given = summary.goal_end_effector
    if goal_ee_given is not None:
        goal_ee[: len(goal_ee_given)] = goal_ee_given
    theta = cols(*[f"theta_{j}" for j in joints])
    goal_joints = np.asarray(summary.goal_joints, dtype=float)
    trees, pair = _trees(outdir, chaser)
    t_connect = summary.t_connect_s
    return RunData(
        outdir=outdir, summary=summary, scenario=scenario, chaser=chaser,
        t=cols("t")[:, 0], theta=theta,
        dtheta=cols(*[f"dtheta_{j}" for j in joints]), tau=cols(*[f"tau_{j}" for j in joints]),
        base_position=base, att=att, ee_position=ee, r_cm=r_cm, goal_ee=goal_ee,
        goal_att=goal_att, goal_joints=goal_joints,
        t_connect=None if t_connect is None else float(t_connect), trees=trees, pair=pair,
    )


def _trees(outdir: Path, chaser: ChaserModel) -> tuple[tuple[TreeData, ...], tuple[int, ...]]:
    state_dim = chaser.n_joints + chaser.model.nv + chaser.kind.n_coords
    trees, pair = read_trees(outdir, state_dim)
    return tuple(TreeData(states, parents) for states, parents in trees), pair


def _check_summary(summary: RunSummary, chaser: ChaserModel, path: Path) -> None:
    """The goal and centre of mass of summary.json fit the run's model.

    Raises:
        OutputError: names the key whose length is wrong.
    """
    kind = chaser.kind
    sizes = {"goal_joints": (summary.goal_joints, chaser.n_joints),
             "joint_names": (summary.joint_names, chaser.n_joints),
             "goal_base_attitude": (summary.goal_base_attitude, kind.io.n_interface),
             "system_com": (summary.system_com, 3)}
    if summary.goal_end_effector is not None:
        sizes["goal_end_effector"] = (summary.goal_end_effector, kind.workspace_dim)
    for key, (value, size) in sizes.items():
        if not isinstance(value, list | tuple) or len(value) != size:
            raise OutputError(f"{path}: {key}: expected {size} values for this run's model")
        if key != "joint_names" and not all(isinstance(x, int | float) and np.isfinite(x)
                                            for x in value):
            raise OutputError(f"{path}: {key}: expected finite numbers")
