"""Steer a joint path to the goal attitude: seeds → constrained optimisation → exact polish.

For each seed path (in order) and each spline resolution:

1. fit the seed with a clamped B-spline (:class:`SplinePath`);
2. minimise the path energy subject to the final attitude, the end-effector goal, the
   clearance at the samples and the joint limits (:func:`solve_sqp`);
3. if that stalls, continuation: aim the attitude constraint at rotations between what the
   seed reaches and the goal (geodesic fractions), each solve starting from the last;
4. polish on the output samples: minimum-norm Newton steps on the final attitude (the replay's
   own integration scheme on exactly the samples trajectory.csv will hold), to ~1e-12
   (:mod:`.polish`);
5. prove the hard clearances along the continuous motion through the output samples
   (:class:`~ffplan.simulation.certify.MotionCertifier`); where the proof fails, the
   segments' samples join the constraint samples and the solve is repeated.

Every pair has its own hard clearance (the scene's ``pair_margins``); the optimiser aims a
little beyond it (:func:`aims`). The budget is counted (seeds, resolutions, QP iterations),
never timed. The first path that passes is returned; else the best attempt and why it failed.
"""

from __future__ import annotations

import time
from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ffplan._types import FloatArray
from ffplan.optimize.aims import SeedAims, aims
from ffplan.optimize.capture import TimedRows, capture_output, seed_attitude, timed_rows
from ffplan.optimize.clearance import ClearanceModel
from ffplan.optimize.failures import BudgetSpent, GoalNotReached, NoSeedPath
from ffplan.optimize.path import SplinePath, resample
from ffplan.optimize.polish import filled, output_parameters, polish, unproven_samples
from ffplan.optimize.problem import SteerProblem, clearance_model
from ffplan.optimize.sqp import SQPOptions, solve_sqp
from ffplan.optimize.stages import continuation, limiter, push_clear
from ffplan.planning.failures import Failure
from ffplan.robot.chaser import ChaserModel
from ffplan.simulation.certify import MotionCertifier
from ffplan.task import Task


@dataclass(frozen=True)
class SteerOptions:
    """Settings of :func:`steer`.

    Attributes:
        n_free: free control points per joint, tried in order for every seed.
        n_samples: constraint samples along the path.
        margin_factor: the optimiser aims at ``margin_factor ×`` each pair's hard clearance
            at its samples, and at least ``aim_buffer_m`` beyond it.
        aim_buffer_m: smallest distance (m) the aim keeps beyond an obstacle pair's hard
            clearance.
        self_aim_m, self_accept_m: for self pairs, the aim and the accepted distance beyond
            ``self_clearance`` (m): the arm's links are kept a few millimetres apart where they
            can be even when ``self_clearance`` is 0 (links that brush each other are a poor
            plan, and the optimiser's near-contact distances between hulls are poorly
            conditioned). The defaults are what the optimiser aimed self pairs at before they
            had a clearance of their own (1.25 and 1.125 × the default 5 mm).
        active_m: pairs closer than this become constraint rows (m; at least the largest aim
            plus 3 cm).
        continuation: fractions of the attitude gap aimed at when the direct solve stalls.
        max_refinements: rounds of adding output samples where the continuous proof fails.
        tol_rad: final attitude residual of the polish (rad).
        max_iterations: QP iterations of one call, over all seeds (a counted budget).
        soft_weight: weight of the soft clearance's shortfall (energy units per mm; the
            soft clearance is the task's ``margins.desired_m``).
        sample_dt_s: output sample spacing in the nominal timing (s).
        max_joint_step_rad: largest joint change between output samples (rad).
    """

    n_free: tuple[int, ...] = (12, 20)
    n_samples: int = 121
    margin_factor: float = 1.25
    aim_buffer_m: float = 1e-3
    self_aim_m: float = 6.25e-3
    self_accept_m: float = 5.625e-3
    active_m: float = 0.05
    continuation: tuple[float, ...] = (0.25, 0.5, 0.75, 1.0)
    max_refinements: int = 5
    tol_rad: float = 1e-12
    max_iterations: int = 6000
    soft_weight: float = 0.5
    sample_dt_s: float = 0.01
    max_joint_step_rad: float = 4e-3


@dataclass(frozen=True)
class Seed:
    """A seed path: joint waypoints (m, n) from the start to the goal joints.

    ``min_free``: fewest free control points per joint that follow it (loops need ~7 each);
    fits that cut into the obstacles get more, up to twice that (or ``MAX_FREE``).
    """

    name: str
    waypoints: FloatArray
    goal_joints: FloatArray
    min_free: int = 0


@dataclass
class SteerResult:
    """Outcome of :func:`steer`.

    Attributes:
        failure: why no path met every constraint on every output sample (None: one did).
        u: (N,) output path parameters; theta: (N, n) the path there.
        goal_joints: the goal joints the path ends at (may differ from the IK solution for
            redundant arms: the goal slides along the IK manifold).
        report: the summary's ``steering`` block.
        timed: a capture's rows with their timing (times, rates, accelerations); None: the
            path is timed later (it ends at rest).
    """

    failure: Failure | None
    u: FloatArray
    theta: FloatArray
    goal_joints: FloatArray
    report: dict[str, Any] = field(default_factory=dict)
    timed: TimedRows | None = None

    @property
    def success(self) -> bool:
        """Whether a path met every constraint on every output sample."""
        return self.failure is None

    @property
    def reason(self) -> str:
        """Why not ("" on success)."""
        return "" if self.failure is None else str(self.failure)


@dataclass
class _Best:
    residual_deg: float = np.inf
    limiter: str = ""
    seed: str = ""
    u: FloatArray | None = None
    theta: FloatArray | None = None


@dataclass
class _Context:
    """What every attempt of one call shares."""

    task: Task
    o: SteerOptions
    clearance: ClearanceModel | None
    certifier: MotionCertifier | None
    aims: SeedAims
    iterations: int = 0
    # the aims of the seed being steered (:class:`~.aims.SeedAims`)
    aim: FloatArray = field(default_factory=lambda: np.zeros(0))
    accept: FloatArray = field(default_factory=lambda: np.zeros(0))
    floor: FloatArray = field(default_factory=lambda: np.zeros(0))


def steer(task: Task, seeds: Iterable[Seed], options: SteerOptions | None = None
          ) -> SteerResult:
    """Find a joint path that reaches the goal attitude and end effector, collision-free.

    Args:
        task: the chaser, its scene, start, goals and margins (the task's goal joints are
            the first IK solution; each seed names its own).
        seeds: seed paths in the order to try (a generator: later seeds are only built when
            the earlier ones fail).
        options: settings.
    """
    o = options or SteerOptions()
    t0 = time.perf_counter()
    best = _Best()
    chaser, scene = task.chaser, task.scene
    shared = clearance_model(chaser, scene)  # one geometry copy for every attempt
    margins = shared.margins if shared is not None else np.zeros(0)
    own = ~shared.obstacle_pair if shared is not None else np.zeros(0, dtype=bool)
    certifier = MotionCertifier(scene) if scene.n_pairs else None
    ctx = _Context(task, o, shared, certifier, SeedAims(chaser, certifier, aims(margins, own, o)))
    tried: list[str] = []
    seed_times: list[float] = []  # per seed: building it and steering it (s)
    t_seed = t0
    for seed in seeds:
        tried.append(seed.name)
        res, best = _steer_seed(ctx, seed, best)
        seed_times.append(time.perf_counter() - t_seed)
        if res is not None:
            res.report.update({"seed": seed.name, "seeds_tried": tried,
                               "seed_times_s": seed_times, "iterations": ctx.iterations,
                               "time_s": time.perf_counter() - t0})
            return res
        t_seed = time.perf_counter()
        if ctx.iterations >= o.max_iterations:
            break
    out = _failure(task, best, tried, seed_times, ctx.iterations, t0, o.max_joint_step_rad)
    if ctx.iterations >= o.max_iterations and out.failure is not None:
        # say so: the search stopped, nothing was proven
        out.failure = BudgetSpent(o.max_iterations, out.failure)
    return out


def _steer_seed(ctx: _Context, seed: Seed, best: _Best) -> tuple[SteerResult | None, _Best]:
    """One seed at each resolution in turn: (result or None, best attempt so far)."""
    o = ctx.o
    task = ctx.task.toward(seed.goal_joints)
    if task.base_goal.free:  # any attitude will do: the one this seed's path leaves
        task = task.aimed_at(seed_attitude(task, seed.waypoints))
    ctx.aim, ctx.accept, ctx.floor = ctx.aims(task)
    used: set[int] = set()  # control-point counts tried (fits may add some)
    for n_free in sorted({max(k, seed.min_free) for k in o.n_free}):
        if ctx.iterations >= o.max_iterations:
            break
        res, why = _attempt(ctx, task, seed, n_free, used)
        if why[1] == _SKIPPED:
            continue
        if res is not None:
            return res, best
        if why[0] < best.residual_deg:
            best = _Best(why[0], why[1], seed.name, why[2], why[3])
    return None, best

def _failure(task: Task, best: _Best, tried: list[str], seed_times: list[float],
             iterations: int, t0: float, max_joint_step_rad: float) -> SteerResult:
    """The closest attempt, filled to the output joint step (no jumps in trajectory.csv)."""
    u = np.linspace(0.0, 1.0, 2) if best.u is None else best.u
    theta = np.vstack([task.start_joints, task.goal_joints]) if best.theta is None \
        else best.theta  # the closest attempt, so that the run shows what was reached
    u, theta = filled(u, theta, max_joint_step_rad)
    failure: Failure = NoSeedPath() if not tried else GoalNotReached(
        best.seed or tried[-1], best.residual_deg, best.limiter, tuple(tried))
    return SteerResult(failure, u, theta, task.goal_joints,
                       {"seed": None, "seeds_tried": tried, "seed_times_s": seed_times,
                        "iterations": iterations,
                        "time_s": time.perf_counter() - t0,
                        "best_attitude_residual_deg": best.residual_deg})


def _attempt(ctx: _Context, task: Task, seed: Seed, n_free: int, used: set[int]
             ) -> tuple[SteerResult | None, tuple[Any, ...]]:
    """One seed at one resolution: (result or None, (residual °, limiter, u, θ))."""
    o = ctx.o
    u = np.linspace(0.0, 1.0, o.n_samples)
    prob, X0 = _fitted_seed(ctx, task, seed, n_free, u)
    if prob.path.n_free in used:
        return None, (np.inf, _SKIPPED, None, None)
    used.add(prob.path.n_free)
    n_u = _sample_count(prob.smp.theta(X0), o)
    if n_u > u.size:
        prob.set_samples(np.linspace(0.0, 1.0, n_u))
    sqp_opts = SQPOptions(margin_m=ctx.aim, accept_margin_m=ctx.accept,
                          max_iterations=max(1, min(SQPOptions.max_iterations,
                                                    o.max_iterations - ctx.iterations)))
    res = solve_sqp(prob, X0, sqp_opts)
    ctx.iterations += res.iterations
    if not res.feasible:
        res, more = continuation(prob, X0, sqp_opts, o.continuation)
        ctx.iterations += more
    for _ in range(o.max_refinements + 1):
        res, more = push_clear(prob, res, sqp_opts, task.margins.desired_m, ctx.aim,
                               o.soft_weight)
        ctx.iterations += more
        if not res.feasible:
            ev = prob.evaluate(res.X, proximity=False)  # against the goal, not an aim
            return None, (float(np.rad2deg(np.linalg.norm(ev.r_att))),
                          limiter(prob, res, ctx.aim), prob.u, ev.theta)
        u_out = output_parameters(prob.smp.theta(res.X), o.sample_dt_s,
                                  o.max_joint_step_rad)[0] if prob.capture is None else \
            capture_output(prob.path, prob.capture, res.X, o.sample_dt_s, o.max_joint_step_rad)
        X, ok_polish = polish(prob, res.X, u_out, o.tol_rad)
        if not ok_polish:
            return None, (np.rad2deg(res.attitude_residual_rad),
                          "the polish on the output samples did not converge", None, None)
        fine = prob.path.sample(u_out)
        theta_f = fine.theta(X)
        extra = unproven_samples(ctx.certifier, prob, theta_f, u_out)
        if not extra.size:
            dev = float(np.max(np.abs(theta_f - fine.theta(X0))))  # from the seed's fit
            goal = task.goal_joints + X[-1]
            report = {"largest_joint_deviation_rad": dev, "n_free": prob.path.n_free,
                      "min_clearance_m": float(res.min_clearance_m),
                      "sqp_penalty": res.penalty,
                      "constraint_samples": int(prob.u.size),
                      "output_samples": int(u_out.size),
                      "goal_joints": [float(x) for x in goal]}
            timed = None if prob.capture is None else timed_rows(prob.path, prob.capture, X, u_out)
            return SteerResult(None, u_out, theta_f, goal, report, timed), (0.0, "", None, None)
        # where the proof fails between the optimiser's samples, the segments' samples join
        # the constraints, and the uniform grid is made finer where the path has grown
        grid = np.linspace(0.0, 1.0, _sample_count(prob.smp.theta(X), o))
        prob.set_samples(np.unique(np.concatenate([prob.u, grid, extra])))
        res = solve_sqp(prob, X, sqp_opts)
        ctx.iterations += res.iterations
    return None, (np.rad2deg(res.attitude_residual_rad),
                  "the clearances between the output samples could not be proven", None,
                  None)

#: most free control points a seed fit may use
MAX_FREE = 30
_SKIPPED = "the same fit was tried"
#: most uniform constraint samples
MAX_SAMPLES = 1201
#: largest joint change between uniform constraint samples (rad)
SAMPLE_STEP_RAD = 0.04


def _sample_count(theta: FloatArray, o: SteerOptions) -> int:
    """Uniform constraint samples for a path: joint steps ≤ SAMPLE_STEP_RAD between them."""
    rate = float(np.max(np.abs(np.diff(theta, axis=0)))) * (theta.shape[0] - 1)
    return int(np.clip(np.ceil(rate / SAMPLE_STEP_RAD) + 1, o.n_samples, MAX_SAMPLES))


def _fitted_seed(ctx: _Context, task: Task, seed: Seed, n_free: int, u: FloatArray
                 ) -> tuple[SteerProblem, FloatArray]:
    """The problem and the seed's spline fit, with control points added until the fit is clear.

    A collision-free waypoint path can lose its clearance where a few control points cut its
    corners; more control points follow it closer (the optimiser does not need to push out of
    penetrations it cannot measure well).
    """
    o = ctx.o
    active = max(o.active_m, float(np.max(ctx.aim, initial=0.0)) + 0.03,
                 (task.margins.desired_m or 0.0) + 0.03)
    while True:
        path = SplinePath(task.start_joints, task.goal_joints, n_free,
                          free_end=task.capture is not None)
        if seed.waypoints.shape[0] == 2:
            X0 = path.straight()
        else:
            u_s, th_s = resample(seed.waypoints, max(400, 8 * n_free))
            X0 = path.fit(u_s, th_s)
        X0 = _clip_to_limits(task.chaser, X0)
        prob = SteerProblem(task, path, u, active, ctx.clearance)
        cap = max(MAX_FREE, 2 * seed.min_free)
        if seed.waypoints.shape[0] == 2 or prob.clearance is None or n_free >= cap:
            return prob, X0
        prox = prob.evaluate(X0).prox
        if np.all(prox.distance >= ctx.floor[prox.pair]):
            return prob, X0
        n_free = min(cap, int(np.ceil(1.5 * n_free)))


def _clip_to_limits(chaser: ChaserModel, X: FloatArray) -> FloatArray:
    lo = chaser.lower_limits + 2e-3
    hi = chaser.upper_limits - 2e-3
    X = X.copy()
    X[:-1] = np.clip(X[:-1], lo, hi)
    return X
