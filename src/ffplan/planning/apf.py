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
from collections.abc import Callable
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from ffplan._types import FloatArray

APFProgressFn = Callable[[int, int, float], None]


class WorkspaceQuantitiesLike(Protocol):
    """Workspace quantities at one state (see ffplan.dynamics.workspace)."""

    @property
    def ee_position(self) -> FloatArray:
        """End-effector position (d,), m."""
        ...

    @property
    def ee_jacobian(self) -> FloatArray:
        """Generalised Jacobian of the end-effector position (d, n)."""
        ...

    @property
    def distances(self) -> FloatArray:
        """Distances of the checked pairs (k,), m."""
        ...

    @property
    def distance_gradients(self) -> FloatArray:
        """∂ρ/∂θ of each pair (k, n)."""
        ...


class WorkspaceSystem(Protocol):
    """What the potential field needs from a system."""

    n_joints: int
    lower: FloatArray
    upper: FloatArray

    def theta(self, state: FloatArray) -> FloatArray:
        """Joint positions (n,) of a state."""
        ...

    def joint_rates(self, state: FloatArray) -> FloatArray:
        """Joint rates (n,) of a state."""
        ...

    def evaluate(self, state: FloatArray, influence_m: float = ...) -> WorkspaceQuantitiesLike:
        """End-effector position, its generalised Jacobian, distances and their gradients.

        Gradients are needed only for pairs closer than ``influence_m`` (others may be zero).
        """
        ...

    def step(self, state: FloatArray, tau_nm: FloatArray, damping_nms: float,
             dt_s: float) -> FloatArray:
        """One integration step of the dynamics under joint torques and damping."""
        ...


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
        reason: why not.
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
    reason: str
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


def plan_apf(system: WorkspaceSystem, x_start: FloatArray, target: FloatArray,
             options: APFOptions | None = None, progress: APFProgressFn | None = None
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
    budget = int(np.ceil(o.max_time_s / o.dt_s))
    n_stall = max(1, int(round(o.stall_time_s / o.dt_s)))
    n_walk = max(1, int(round(o.walk_time_s / o.dt_s)))
    states = [np.asarray(x_start, dtype=float)]
    torques: list[FloatArray] = []
    errors: list[float] = []
    t_dist = t_dyn = 0.0
    min_rho = np.inf
    simulated = 0
    escapes = 0
    best = (np.inf, 0)  # (error at a local minimum, its index in ``states``)
    success = False
    reason = ""
    walk_left = 0
    walk_target = system.theta(states[0])
    phase_best, phase_best_step = np.inf, 0
    phase_start = 0

    def cut_back() -> None:
        del states[best[1] + 1 :], torques[best[1] :], errors[best[1] + 1 :]

    while True:
        state = states[-1]
        t1 = time.perf_counter()
        tau_att, tau_rep, err, rho = field_torques(system, state, target, o)
        t_dist += time.perf_counter() - t1
        if len(errors) < len(states):
            errors.append(err)
        theta = system.theta(state)
        blocked = rho <= 0.0 or bool(np.any(theta <= system.lower) or
                                     np.any(theta >= system.upper))
        if not blocked:
            min_rho = min(min_rho, rho)
        rate = float(np.linalg.norm(system.joint_rates(state)))
        if not blocked and walk_left == 0 and err < o.tolerance_m and rate < o.rest_rate:
            success = True
            break
        k = len(states) - 1
        if walk_left == 0 and err < phase_best - o.tolerance_m:
            phase_best, phase_best_step = err, k
        stalled = walk_left == 0 and k - phase_best_step >= n_stall
        if blocked and best[0] == np.inf:
            reason = (f"the descent from the start hit an obstacle or a joint limit after"
                      f" {k * o.dt_s:.2f} s (raise the repulsion or the damping)")
            break
        if blocked or stalled:
            if not blocked and err < best[0]:
                best = (err, k)
            if best[0] < np.inf:
                cut_back()
            if best[0] < o.accept_m or escapes >= o.max_escapes or simulated >= budget:
                break
            # random walk from the best local minimum, then a new descent
            escapes += 1
            walk_left = n_walk
            theta = system.theta(states[-1])
            lo = system.lower + o.rho0_joint_rad
            hi = system.upper - o.rho0_joint_rad
            walk_target = np.clip(theta + rng.uniform(-o.walk_range_rad, o.walk_range_rad,
                                                      theta.shape), lo, hi)
            phase_start = len(states) - 1
            continue
        if simulated >= budget:
            if err < best[0]:
                best = (err, k)
            cut_back()
            break
        tau = tau_att + tau_rep
        if walk_left > 0:
            tau = tau_rep + o.k_walk * (walk_target - theta)
            walk_left -= 1
            if walk_left == 0:
                phase_best, phase_best_step = np.inf, len(states)
        t1 = time.perf_counter()
        states.append(system.step(state, tau, o.damping_nms, o.dt_s))
        t_dyn += time.perf_counter() - t1
        torques.append(tau)
        simulated += 1
        if progress is not None and simulated % 50 == 0:
            progress(simulated, budget, float(min(best[0], err)))
    del phase_start
    final_err = errors[len(states) - 1]
    if not success and not reason:
        reason = (f"the potential field left the end effector {final_err:.4g} m from the target"
                  f" (a local minimum; {escapes} random escapes)")
        if final_err < o.accept_m:
            reason = ""
    arr = np.asarray(states)
    return APFResult(
        success=success or final_err < o.accept_m,
        reason=reason,
        t=np.arange(arr.shape[0], dtype=np.float64) * o.dt_s,
        states=arr,
        torques=np.asarray(torques).reshape(-1, system.n_joints),
        final_error_m=float(final_err),
        min_distance_m=float(min_rho),
        time_s=time.perf_counter() - t0,
        time_distances_s=t_dist,
        time_dynamics_s=t_dyn,
        escapes=escapes,
        simulated_steps=simulated,
    )
