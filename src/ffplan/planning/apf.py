"""The artificial-potential-field baseline of section 5 (the APF row of Table III).

The potential is built in the physical space (Khatib): the end effector is attracted to the
target position and the links are repelled by the obstacles. Forces become joint torques through
the transposed generalised Jacobian J*ᵀ (the satellite reacts freely: zero momentum), and the
free-floating dynamics are integrated with RK4 under those torques plus joint damping. Nothing in
the field cares about the satellite attitude: the final attitude is whatever the motion gives,
which is the point of the comparison.

Potentials (x: end-effector position, x_d: target, ρ: distance of a link–obstacle pair):

* attraction U_att = ½·k_att·‖x − x_d‖², so τ_att = −k_att·J*ᵀ(x − x_d);
* repulsion U_rep = ½·η·(1/ρ − 1/ρ₀)² for ρ < ρ₀ (0 beyond), so
  τ_rep = η·(1/ρ − 1/ρ₀)·(1/ρ²)·∂ρ/∂θ, with ∂ρ/∂θ = nᵀJ*_link (the workspace system provides it);
* joint limits get the same repulsive form in joint space (distance to each limit, gain η_q,
  influence ρ_q), which keeps the arm inside eq. 23;
* damping τ_d = −k_d·θ̇.

A pure descent stops at local minima: on the paper's scenario link 2 must pass over the
obstacle, and the end-effector attraction presses it against the obstacle's left face instead.
Local minima are escaped as in Barraquand and Latombe's randomized potential-field planner
(random walks, keeping the best minimum; see :func:`plan_apf`), seeded for reproducibility.

Default gains, tuned on the paper's planar chaser (links 0.6 m, 6 kg arm on a 60 kg satellite):
k_att = 20 N/m (10 N at the 0.5 m start offset); η = 1e-4 N·m³ with ρ₀ = 0.05 m (7.5 N at
2 cm, 80 N at 1 cm from an obstacle); η_q = 0.05 N·m·rad with ρ_q = 0.15 rad at the joint
limits; k_d = 4 N·m·s/rad (near critical damping of the attraction); step dt = 0.01 s (the
bi-RRT's t_RK); a descent is stalled when its error improves by less than 1 mm in 2 s; random
walks of 3 s towards a configuration uniform within ±1.5 rad per joint (PD gain 5 N·m/rad),
at most 20 of them, and at most 300 s of simulated motion. It stops with success once the end
effector rests within 1 mm of the target, or when a stalled descent ends within 5 mm.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from ffplan._types import FloatArray
from ffplan.planning.failures import DescentBlocked, Failure, FieldStopped
from ffplan.planning.planner import (
    FieldRecord,
    PlannedPath,
    PlanningProblem,
    ProgressFn,
    Solution,
    Timings,
    need,
)
from ffplan.planning.roles import WorkspaceSystem


@dataclass(frozen=True)
class APFOptions:
    """Gains and limits of the potential field (defaults: see the module docstring).

    Attributes:
        k_att: attraction gain k_att, N/m.
        eta: obstacle repulsion gain η, N·m³.
        rho0_m: influence distance ρ₀ of the obstacles, m.
        eta_joint: joint-limit repulsion gain, N·m·rad.
        rho0_joint_rad: influence distance of the joint limits, rad.
        damping_nms: joint damping k_d, N·m·s/rad.
        dt_s: integration step, s.
        max_time_s: longest motion before giving up, s.
        tolerance_m: stop when the end effector is this close to the target (and at rest), m.
        rest_rate: joint-rate norm counted as at rest, rad/s.
    """

    k_att: float = 20.0
    eta: float = 1e-4
    rho0_m: float = 0.05
    eta_joint: float = 0.05
    rho0_joint_rad: float = 0.15
    damping_nms: float = 4.0
    dt_s: float = 0.01
    max_time_s: float = 300.0
    tolerance_m: float = 1e-3
    accept_m: float = 5e-3
    rest_rate: float = 1e-3
    stall_time_s: float = 2.0
    max_escapes: int = 20
    walk_time_s: float = 3.0
    walk_range_rad: float = 1.5
    k_walk: float = 5.0
    seed: int = 1


@dataclass
class APFResult:
    """A potential-field descent.

    Attributes:
        success: the end effector came to rest within ``tolerance_m`` of the target.
        failure: why not (None on success).
        t: sample times (s), uniform.
        states: states along the motion (N, dim), starting at the start state.
        torques: joint torques applied over each step (N−1, n), N·m.
        final_error_m: end-effector distance to the target at the end, m.
        min_distance_m: smallest pair distance met along the way, m.
        time_s: wall time, s.
        time_distances_s: wall time in kinematics and distance queries, s.
        time_dynamics_s: wall time in the dynamics steps, s.
    """

    success: bool
    failure: Failure | None
    t: FloatArray
    states: FloatArray
    torques: FloatArray
    final_error_m: float
    min_distance_m: float
    time_s: float = 0.0
    time_distances_s: float = 0.0
    time_dynamics_s: float = 0.0
    escapes: int = 0
    simulated_steps: int = 0


def field_torques(system: WorkspaceSystem, state: FloatArray, target: FloatArray,
                  options: APFOptions) -> tuple[FloatArray, FloatArray, float, float]:
    """−∂U/∂θ at a state, split into attraction and repulsion (without damping).

    Returns:
        attraction torque (n,) and repulsion torque (obstacles and joint limits) (n,), N·m;
        the end-effector error ‖x − x_d‖, m; the smallest pair distance, m.
    """
    o = options
    ws = system.evaluate(state, o.rho0_m)
    err = np.asarray(ws.ee_position, dtype=float) - np.asarray(target, dtype=float)
    tau_att = -o.k_att * (np.asarray(ws.ee_jacobian).T @ err)
    tau_rep = np.zeros(system.n_joints)
    rho = np.asarray(ws.distances, dtype=float)
    near = (rho > 0.0) & (rho < o.rho0_m)
    if np.any(near):
        r = rho[near]
        mag = o.eta * (1.0 / r - 1.0 / o.rho0_m) / r**2
        tau_rep += mag @ np.asarray(ws.distance_gradients)[near]
    theta = system.theta(state)
    for gap, sign in ((theta - system.lower, 1.0), (system.upper - theta, -1.0)):
        close = (gap > 0.0) & (gap < o.rho0_joint_rad)
        if np.any(close):
            g = gap[close]
            tau_rep[close] += sign * o.eta_joint * (1.0 / g - 1.0 / o.rho0_joint_rad) / g**2
    min_rho = float(rho.min()) if rho.size else float("inf")
    return tau_att, tau_rep, float(np.linalg.norm(err)), min_rho


class _Descent:
    """The kept motion of a potential-field run and its bookkeeping (see :func:`plan_apf`)."""

    def __init__(self, system: WorkspaceSystem, x_start: FloatArray, target: FloatArray,
                 options: APFOptions) -> None:
        o = self.o = options
        self.system, self.target = system, target
        self.budget = int(np.ceil(o.max_time_s / o.dt_s))
        self.n_stall = max(1, int(round(o.stall_time_s / o.dt_s)))
        self.n_walk = max(1, int(round(o.walk_time_s / o.dt_s)))
        self.states = [np.asarray(x_start, dtype=float)]
        self.torques: list[FloatArray] = []
        self.errors: list[float] = []
        self.t_dist = self.t_dyn = 0.0
        self.min_rho = np.inf
        self.simulated = self.escapes = 0
        self.best = (np.inf, 0)  # (error at a local minimum, its index in ``states``)
        self.walk_left = 0
        self.walk_target = system.theta(self.states[0])
        self.phase_best, self.phase_best_step = np.inf, 0

    def cut_back(self) -> None:
        """Drop the motion after the best local minimum."""
        b = self.best[1]
        del self.states[b + 1 :], self.torques[b:], self.errors[b + 1 :]

    def look(self) -> tuple[FloatArray, FloatArray, float, FloatArray, bool]:
        """The field at the last state: (τ_att, τ_rep, error, θ, blocked by contact/limit)."""
        state, system = self.states[-1], self.system
        t1 = time.perf_counter()
        tau_att, tau_rep, err, rho = field_torques(system, state, self.target, self.o)
        self.t_dist += time.perf_counter() - t1
        if len(self.errors) < len(self.states):
            self.errors.append(err)
        theta = system.theta(state)
        blocked = rho <= 0.0 or bool(np.any(theta <= system.lower) or
                                     np.any(theta >= system.upper))
        if not blocked:
            self.min_rho = min(self.min_rho, rho)
        return tau_att, tau_rep, err, theta, blocked

    def start_walk(self, rng: np.random.Generator) -> None:
        """A random walk from the last state towards a random nearby configuration."""
        o, system = self.o, self.system
        self.escapes += 1
        self.walk_left = self.n_walk
        theta = system.theta(self.states[-1])
        lo = system.lower + o.rho0_joint_rad
        hi = system.upper - o.rho0_joint_rad
        self.walk_target = np.clip(theta + rng.uniform(-o.walk_range_rad, o.walk_range_rad,
                                                       theta.shape), lo, hi)

    def advance(self, tau_att: FloatArray, tau_rep: FloatArray, theta: FloatArray) -> None:
        """One dynamics step: the field's torques (descent) or the walk's PD torques."""
        o = self.o
        tau = tau_att + tau_rep
        if self.walk_left > 0:
            tau = tau_rep + o.k_walk * (self.walk_target - theta)
            self.walk_left -= 1
            if self.walk_left == 0:
                self.phase_best, self.phase_best_step = np.inf, len(self.states)
        t1 = time.perf_counter()
        self.states.append(self.system.step(self.states[-1], tau, o.damping_nms, o.dt_s))
        self.t_dyn += time.perf_counter() - t1
        self.torques.append(tau)
        self.simulated += 1


def _descend(run: _Descent, rng: np.random.Generator, progress: ProgressFn | None
             ) -> tuple[bool, Failure | None]:
    """Descents and random walks until success or a limit: (success, why it failed)."""
    o = run.o
    while True:
        tau_att, tau_rep, err, theta, blocked = run.look()
        rate = float(np.linalg.norm(run.system.joint_rates(run.states[-1])))
        if not blocked and run.walk_left == 0 and err < o.tolerance_m and rate < o.rest_rate:
            return True, None
        k = len(run.states) - 1
        if run.walk_left == 0 and err < run.phase_best - o.tolerance_m:
            run.phase_best, run.phase_best_step = err, k
        stalled = run.walk_left == 0 and k - run.phase_best_step >= run.n_stall
        if blocked and run.best[0] == np.inf:
            return False, DescentBlocked(k * o.dt_s)
        if blocked or stalled:
            if not blocked and err < run.best[0]:
                run.best = (err, k)
            if run.best[0] < np.inf:
                run.cut_back()
            if run.best[0] < o.accept_m or run.escapes >= o.max_escapes or \
                    run.simulated >= run.budget:
                return False, None
            run.start_walk(rng)  # from the best local minimum, then a new descent
            continue
        if run.simulated >= run.budget:
            if err < run.best[0]:
                run.best = (err, k)
            run.cut_back()
            return False, None
        run.advance(tau_att, tau_rep, theta)
        if progress is not None and run.simulated % 50 == 0:
            progress(run.simulated, run.budget, float(min(run.best[0], err)))


def plan_apf(system: WorkspaceSystem, x_start: FloatArray, target: FloatArray,
             options: APFOptions | None = None, progress: ProgressFn | None = None
             ) -> APFResult:
    """Descend the potential field from x_start; escape local minima by random walks.

    Descent phases follow the field (plus damping). A descent that stops improving (no gain of
    ``tolerance_m`` in ``stall_time_s``) ends at a local minimum. The best minimum so far is
    kept; a worse one, or a phase that touches an obstacle or a joint limit, is cut off and the
    motion resumes from the best minimum (the kept motion is always one continuous simulated
    trajectory). From the best minimum a random walk (joint-space PD towards a random nearby
    configuration, repulsion still on, attraction off, ``walk_time_s``) is followed by a new
    descent (Barraquand–Latombe's randomized planner), at most ``max_escapes`` times.

    Args:
        system: the workspace system (the chaser: ``dynamics.workspace.ChaserWorkspace``).
        x_start: start state (at rest: zero momentum).
        target: end-effector target position (d,) in CS_ine, m.
        options: gains and limits.
        progress: called every 50 simulated steps with (steps, step budget, best error in m).
    """
    o = options or APFOptions()
    rng = np.random.default_rng(o.seed)
    t0 = time.perf_counter()
    run = _Descent(system, x_start, target, o)
    success, failure = _descend(run, rng, progress)
    final_err = run.errors[len(run.states) - 1]
    if not success and failure is None and not final_err < o.accept_m:
        failure = FieldStopped(float(final_err), run.escapes)
    arr = np.asarray(run.states)
    return APFResult(
        success=success or final_err < o.accept_m,
        failure=None if success or final_err < o.accept_m else failure,
        t=np.arange(arr.shape[0], dtype=np.float64) * o.dt_s,
        states=arr,
        torques=np.asarray(run.torques).reshape(-1, system.n_joints),
        final_error_m=float(final_err),
        min_distance_m=float(run.min_rho),
        time_s=time.perf_counter() - t0,
        time_distances_s=run.t_dist,
        time_dynamics_s=run.t_dyn,
        escapes=run.escapes,
        simulated_steps=run.simulated,
    )


class APFPlanner:
    """The potential-field baseline as a planner: its descent is the path (no trees).

    Args:
        options: gains and limits (default: :class:`APFOptions`'s).
    """

    def __init__(self, options: APFOptions | None = None) -> None:
        self.options = options or APFOptions()

    def solve(self, problem: PlanningProblem, progress: ProgressFn | None = None
              ) -> Solution:
        """Descend from the start state (needs ``workspace`` and ``target_position``).

        Returns:
            The simulated motion's joints as the path (not to be smoothed), and its
            :class:`FieldRecord` (states, torques, escapes, simulated steps, the smallest
            clearance and the planner's own end-effector error).
        """
        workspace: WorkspaceSystem = need(problem, "workspace", "apf")
        apf = plan_apf(workspace, problem.start_state, need(problem, "target_position", "apf"),
                       self.options, progress)
        timings = Timings(dynamics=apf.time_dynamics_s, collision=apf.time_distances_s,
                          total=apf.time_s)
        record = FieldRecord(apf.states, apf.torques, apf.escapes, apf.simulated_steps,
                             apf.min_distance_m, apf.final_error_m)
        failures = () if apf.failure is None else (apf.failure,)
        path = PlannedPath(apf.t, workspace.theta(apf.states), smooth=False)
        return Solution(path, failures, apf.simulated_steps, timings, (record,))
