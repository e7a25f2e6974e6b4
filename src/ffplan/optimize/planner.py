"""The ``optimize`` planner: seeds → constrained path optimisation, for any chaser.

Seeds, in order (each built only if the earlier ones failed):

1. the straight joint path to the goal joints, when it is collision-free;
2. kinematic RRT-Connect paths in joint space (coal edge checks), several random seeds: other
   ways around the obstacles; and cyclic seeds (:mod:`.loops`): legs to a station where
   repeated joint loops turn the base by what the straight path leaves undone (large
   reorientations, which no loop-free path reaches), in the plane after each RRT-Connect
   seed, in 3D after all of them (:func:`_branch_seeds`);
3. the same for the other inverse-kinematics branches of the goal (end-effector goals only);
4. the connected, smoothed path of the paper's bi-RRT (at most ``BIRRT_SEED_VERTICES`` per
   tree): kinodynamic trees that also explore the attitude.

The bi-RRT of the paper reaches the same optimiser through its arrival stage
(:func:`steer_arrival`): its connected, smoothed path is the seed.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Iterator
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from ffplan._types import FloatArray
from ffplan.optimize.capture import capture_timing_of, seed_clock
from ffplan.optimize.edges import EdgeChecker
from ffplan.optimize.loop_shapes import LoopOptions
from ffplan.optimize.loops import LoopEnds, loop_seed, straight_path_need
from ffplan.optimize.steer import Seed, SteerOptions, SteerResult, steer
from ffplan.planning import BiRRTOptions, PlannedPath, ProgressFn, Solution, Timings
from ffplan.planning.registry import OPTIMIZE_SEED_VERTICES
from ffplan.planning.rrt_connect import RRTConnectOptions, rrt_connect

if TYPE_CHECKING:
    from ffplan.task import Task

#: RRT-Connect seeds per goal branch
RRT_SEEDS = 3
#: inverse-kinematics branches tried (the documented choice first)
MAX_BRANCHES = 3
#: in the plane, a straight-path gap above this (rad) puts each cyclic seed before its
#: RRT-Connect seed: loop-free paths of a two-link arm steer a few tens of degrees at most
#: (planar_turn_40's 14° from RRT-Connect seeds), larger turns need the loops
LOOPS_FIRST_RAD = float(np.deg2rad(30.0))


#: joint rate (rad/s) of an optimised path when the task sets no duration or torque limits
DEFAULT_PEAK_JOINT_RATE = 0.1


@dataclass(frozen=True)
class OptimizeOptions:
    """Settings of the ``optimize`` planner (a scenario's ``[planner]`` and ``[trajectory]``).

    Attributes:
        seed: the seed of every random draw (RRT-Connect, the cyclic seeds' stations).
        tree: the bi-RRT of the last seed (its ``n_vertices`` capped at
            ``OPTIMIZE_SEED_VERTICES`` per tree).
        smoothing_window: samples of the moving average of the bi-RRT seed's path.
        steer: the optimiser's settings (the output sample spacing among them).
    """

    seed: int = 1
    tree: BiRRTOptions = dataclasses.field(default_factory=BiRRTOptions)
    smoothing_window: int = 25
    steer: SteerOptions = dataclasses.field(default_factory=SteerOptions)


def _branches(problem: Task) -> list[FloatArray]:
    """Goal joints: the IK choice of the problem, then its other branches by joint travel.

    The branches are those the goal's IK search found (``Problem.goal_branches``) that keep
    the planning clearance.
    """
    found = problem.goal_branches
    out = [problem.goal_joints]
    if found is not None:
        out += [b.joints for b in found.usable()
                if np.max(np.abs(b.joints - problem.goal_joints)) > 0.2]
    return out[:MAX_BRANCHES]


def seeds(problem: Task, options: OptimizeOptions) -> Iterator[Seed]:
    """The seed paths of :mod:`ffplan.optimize.planner`, lazily."""
    branches: list[FloatArray] = [problem.goal_joints]
    k = 0
    while k < len(branches):
        yield from _branch_seeds(problem, branches[k], k, options.seed)
        if k == 0:
            branches = _branches(problem)
        k += 1
    birrt = _birrt_seed(problem, options)
    if birrt is not None:
        yield birrt


def _branch_seeds(problem: Task, goal: FloatArray, k: int, seed: int) -> Iterator[Seed]:
    """Straight, RRT-Connect and cyclic seeds to one goal branch (k: its index).

    In the plane each RRT-Connect seed is followed by a cyclic one (preceded, when the
    straight path leaves more than ``LOOPS_FIRST_RAD``, and then the first cyclic seed comes
    before the straight path as well): a two-joint path reaches only the
    yaws of the area it can sweep, and large turns need loops. Each cyclic seed's station
    is kept away from the earlier ones', so that a near miss is followed by another way. A 3D
    arm's loop-free deformations already turn the base about every axis (the optimiser
    steers 15° from the straight seed), so there the cyclic seeds come after the RRT-Connect
    ones (the kind's ``policy.cyclic_after_each_rrt``).
    """
    chaser, scene, start = problem.chaser, problem.scene, problem.start_joints
    rrt_opts = RRTConnectOptions()
    check = EdgeChecker(chaser, scene, problem.r_cm, rrt_opts.edge_step_rad,
                        seed_clock(problem, goal))
    tag = "" if k == 0 else f", IK branch {k + 1}"
    need = straight_path_need(chaser, start, problem.start_att, goal, problem.goal_att)
    stations: list[FloatArray] = []  # of the cyclic seeds so far: each next one goes elsewhere

    def cyclic(i: int) -> Iterator[Seed]:
        found = loop_seed(check, LoopEnds(start, problem.start_att, goal, problem.goal_att, need),
                          np.random.default_rng([seed, k, i, 1]), avoid=stations)
        if found is not None:
            stations.append(found.station)
            yield Seed(f"loops {i + 1} ({found.loops} circles){tag}", found.waypoints, goal,
                       LoopOptions().points_per_circle * found.loops + 8)

    interleaved = chaser.kind.policy.cyclic_after_each_rrt
    loops_first = interleaved and float(np.linalg.norm(need)) > LOOPS_FIRST_RAD
    if loops_first:  # before the straight path too: a full turn's straight path stands still
        yield from cyclic(0)
    free, _ = check.edge(start, goal, np.atleast_1d(problem.start_att))
    if free:
        yield Seed(f"straight{tag}", np.vstack([start, goal]), goal)
    for i in range(RRT_SEEDS):
        if loops_first and i > 0:
            yield from cyclic(i)
        rng = np.random.default_rng([seed, k, i])
        path = rrt_connect(check, start, problem.start_att, goal, problem.goal_att, rng,
                           rrt_opts)
        if path is not None and path.shape[0] > 2:
            yield Seed(f"rrt-connect {i + 1}{tag}", path, goal)
        if interleaved and not loops_first:
            yield from cyclic(i)
    if not interleaved:
        for i in range(RRT_SEEDS):
            yield from cyclic(i)


def _birrt_seed(problem: Task, options: OptimizeOptions) -> Seed | None:
    """The paper planner's connected and smoothed path, as a seed."""
    from ffplan.planning import BiRRTPlanner
    from ffplan.trajectory import moving_average

    opts = dataclasses.replace(options.tree, n_vertices=min(options.tree.n_vertices,
                                                            OPTIMIZE_SEED_VERTICES))
    try:
        path = BiRRTPlanner(opts).solve(problem).path
    except (ValueError, IndexError):
        return None
    theta = moving_average(path.theta, options.smoothing_window)
    if theta.shape[0] < 3:
        return None
    return Seed("bi-rrt path", theta, problem.goal_joints)


def plan_path(problem: Task, options: OptimizeOptions | None = None) -> SteerResult:
    """Steer from the seeds of :func:`seeds` (the ``optimize`` planner's path)."""
    o = options or OptimizeOptions()
    capture = problem.capture
    if capture is not None and capture.still:  # a point-to-point task
        problem = problem.point_to_point()
    steered = steer(problem, seeds(problem, o), o.steer)
    if steered.success or capture is None or capture.still or \
            capture_timing_of(problem).start == 0.0:
        return steered
    # the timing had the chaser rest first: while it rests the target's obstacles may sweep
    # into it, and a motion over the whole of [0, t_c] is another timing (tried once)
    moving = dataclasses.replace(problem, capture=dataclasses.replace(capture,
                                                                       motion_start_s=0.0))
    again = steer(moving, seeds(moving, o), o.steer)
    return again if again.success else steered


def steered_path(steered: SteerResult, sample_dt: float) -> PlannedPath:
    """A steered path for the trajectory stage: the output samples at ``sample_dt``.

    A capture's path is timed already (its rows' times, rates and accelerations).
    """
    if steered.timed is not None:
        timed = steered.timed
        return PlannedPath(timed.t, steered.theta, smooth=False, dtheta=timed.dtheta,
                           ddtheta=timed.ddtheta)
    t = steered.u * (sample_dt * (steered.u.size - 1))
    return PlannedPath(t, steered.theta, smooth=False, default_peak_rate=DEFAULT_PEAK_JOINT_RATE)


class OptimizePlanner:
    """The ``optimize`` planner: seeds (straight, RRT-Connect, cyclic, bi-RRT), then the SQP.

    It plans a :class:`~ffplan.task.Task` (its typed goals, scene and margins); the solution
    carries the optimiser's :class:`~ffplan.optimize.steer.SteerResult` as its record.
    """

    def __init__(self, options: OptimizeOptions | None = None) -> None:
        self.options = options or OptimizeOptions()

    def solve(self, problem: Task, progress: ProgressFn | None = None) -> Solution:
        """Steer the task; the solution's path is the steered one."""
        t0 = time.perf_counter()
        steered = plan_path(problem, self.options)
        failures = () if steered.failure is None else (steered.failure,)
        return Solution(steered_path(steered, self.options.steer.sample_dt_s), failures,
                        int(steered.report.get("iterations", 0)),
                        Timings(total=time.perf_counter() - t0), (steered,))


def steer_arrival(problem: Task, theta_path: FloatArray, options: SteerOptions) -> SteerResult:
    """The arrival stage of the tree planners: steer their smoothed path to the goal."""
    seed = Seed("bi-rrt path", np.asarray(theta_path, dtype=float), problem.goal_joints)
    return steer(problem, [seed], options)
