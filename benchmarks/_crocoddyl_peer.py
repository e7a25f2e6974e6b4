"""The Crocoddyl peer of vs_crocoddyl.py: the planar free-floating task as an optimal control
problem, solved by FDDP / BoxFDDP, its torques re-simulated and checked by ffplan's own tools.

Needs crocoddyl 3.2 with pin 4.0 (see vs_crocoddyl.py's docstring for the venv); imports
crocoddyl lazily so that vs_crocoddyl.py runs (ffplan side only) without it.

The problem:

* state: Crocoddyl's ``StateMultibody`` of ffplan's own Pinocchio model (the planar root
  ``JointModelPlanar``, zero gravity), a copy with one extra frame per barrier point;
* dynamics: ``DifferentialActionModelFreeFwdDynamics`` with ``ActuationModelFloatingBase``
  (only the arm joints actuated, zero base wrench), integrated by ``IntegratedActionModelRK``
  (RK4), zero-order hold on the torques, ``nodes`` steps of ``dt_s``;
* running costs: control regularisation ‖u‖², velocity regularisation ‖v‖² (base and joints),
  obstacle barriers, joint-limit barriers;
* terminal costs (weight ``terminal``): end-effector position (``ResidualModelFrameTranslation``
  to the goal in CS_ine), base attitude (``ResidualModelFrameRotation`` of the satellite frame
  to the goal yaw), velocities at rest, plus the barriers;
* obstacles as link-point barriers: points every ``point_spacing_m`` along each link's
  collision segment (``ResidualModelFrameTranslation`` of a frame at the point), each kept out of
  every circle of a cover of the obstacle by ``ActivationModel2NormBarrier`` with threshold
  circle radius + link radius + ``margin_m``. A box is covered by the circumscribed circles of
  a grid of cells at most ``cell_m`` across (the 0.1 m paper box: its own circumscribed
  circle; the 0.2 m box: four). ``ResidualModelPairCollision`` is not in the pip wheel, and a
  Python residual costs more than the whole C++ problem, so the barriers are built from
  C++ residuals only. The cover bulges beyond the box by at most (√2 − 1)·cell/2.

Re-simulation (ffplan's side of the check, not Crocoddyl's rollout): the torque sequence
(zero-order hold) is integrated on ffplan's model with ``pin.aba`` and RK4 at ``dt_s /
resim_substeps``, from the start state at rest (zero momentum); the resulting joint trajectory
is replayed by ``ffplan.simulation.replay.replay_joint_path`` (prescribed motion, momentum
conservation), and the replay's configurations are checked by ffplan's ``CollisionScene`` at
zero margin (``ffplan.run.metrics.check_trajectory``). Final errors are those of that replay, as
``ffplan verify`` measures a run directory.
"""

from __future__ import annotations

import time
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np
import pinocchio as pin

from ffplan.dynamics.state import configuration
from ffplan.run.metrics import attitude_error_deg, check_trajectory
from ffplan.scenario.problem import Problem
from ffplan.simulation.replay import replay_joint_path


@dataclass(frozen=True)
class CrocWeights:
    """Cost weights (the hand-tuned set that solves the paper task from rest)."""

    control: float = 1e4
    velocity: float = 10.0
    obstacle: float = 1e4
    joint_limits: float = 1e4
    terminal: float = 1e7


@dataclass(frozen=True)
class CrocSetup:
    """Transcription and solver settings.

    Attributes:
        nodes: shooting nodes (RK4 steps).
        dt_s: node interval (s); the motion lasts nodes·dt_s.
        point_spacing_m: largest distance between barrier points along a link.
        margin_m: clearance the barriers ask beyond the link radius.
        cell_m: largest cell of the circle cover of a box obstacle.
        max_iter: solver iterations.
        th_stop: the solver's stopping threshold (None: the solver's default, 1e-9 for
            FDDP, 5e-5 for BoxFDDP).
        resim_substeps: RK4 steps per node in the re-simulation.
        weights: the cost weights.
    """

    nodes: int = 60
    dt_s: float = 1.0
    point_spacing_m: float = 0.05
    margin_m: float = 0.02
    cell_m: float = 0.1
    max_iter: int = 500
    th_stop: float | None = None
    resim_substeps: int = 40
    weights: CrocWeights = field(default_factory=CrocWeights)


def not_applicable(problem: Problem) -> str | None:
    """Why the Crocoddyl peer does not apply to this problem (None: it does)."""
    if not problem.chaser.kind.layout.planar_root:
        return "3D (free-flyer) root: the Crocoddyl peer is set up for planar roots only"
    try:
        obstacle_circles(problem, CrocSetup().cell_m)
        link_segments(problem)
    except ValueError as err:
        return str(err)
    return None


def obstacle_circles(problem: Problem, cell_m: float) -> list[tuple[np.ndarray, float]]:
    """(centre (3,), radius) of circles in the plane whose union covers every obstacle."""
    circles = []
    for ob in problem.scenario.obstacles:
        c = np.asarray(ob.center, dtype=float)
        R = ob.rotation
        if not np.allclose(R[:, 2], [0.0, 0.0, 1.0], atol=1e-9):
            raise ValueError(f"obstacle {ob.name}: tilted out of the plane")
        if ob.shape == "box":
            assert ob.size is not None
            a, b = float(ob.size[0]), float(ob.size[1])
            mx, my = int(np.ceil(a / cell_m - 1e-9)), int(np.ceil(b / cell_m - 1e-9))
            cx, cy = a / mx, b / my
            for i in range(mx):
                for k in range(my):
                    off = np.array([-a / 2 + (i + 0.5) * cx, -b / 2 + (k + 0.5) * cy, 0.0])
                    circles.append((c + R @ off, 0.5 * float(np.hypot(cx, cy))))
        elif ob.shape in ("sphere", "cylinder") and ob.radius is not None:
            circles.append((c, float(ob.radius)))
        else:
            raise ValueError(f"obstacle shape '{ob.shape}' has no barrier in the Crocoddyl peer")
    return circles


def link_segments(problem: Problem) -> list[tuple[int, np.ndarray, np.ndarray, float]]:
    """(joint, end a, end b, radius) of the arm's collision geometry, in the joint frame."""
    import coal

    segments = []
    for go in problem.chaser.collision_model.geometryObjects:
        if go.parentJoint < 2:  # the satellite body: far from the obstacles of these tasks
            continue
        g, M = go.geometry, go.placement
        if isinstance(g, (coal.Cylinder, coal.Capsule)):
            h = float(g.halfLength)
            a = M.act(np.array([0.0, 0.0, -h]))
            b = M.act(np.array([0.0, 0.0, h]))
            segments.append((int(go.parentJoint), a, b, float(g.radius)))
        elif isinstance(g, coal.Box):
            hx, hy = np.asarray(g.halfSide, dtype=float)[:2]
            corners = [M.act(np.array([sx * hx, sy * hy, 0.0]))
                       for sx, sy in ((-1, -1), (1, -1), (1, 1), (-1, 1))]
            for i in range(4):
                segments.append((int(go.parentJoint), corners[i], corners[(i + 1) % 4], 0.0))
        else:
            raise ValueError(f"link geometry {go.name} ({type(g).__name__}) has no barrier "
                             "points in the Crocoddyl peer")
    return segments


@dataclass
class CrocModel:
    """The shooting problem and what re-simulation needs."""

    shooting: Any
    x0: np.ndarray
    model: pin.Model
    n_barrier_points: int
    n_circles: int


def build(problem: Problem, setup: CrocSetup) -> CrocModel:
    """The optimal control problem of the module docstring."""
    import crocoddyl

    chaser, w = problem.chaser, setup.weights
    model = chaser.model.copy()
    model.gravity.setZero()
    points = []
    for joint, a, b, radius in link_segments(problem):
        k = max(2, int(np.ceil(np.linalg.norm(b - a) / setup.point_spacing_m)) + 1)
        for s in np.linspace(0.0, 1.0, k):
            fid = model.addFrame(pin.Frame(f"barrier_{len(points)}", joint,
                                           pin.SE3(np.eye(3), a + s * (b - a)), pin.OP_FRAME))
            points.append((fid, radius))
    circles = obstacle_circles(problem, setup.cell_m)
    state = crocoddyl.StateMultibody(model)
    actuation = crocoddyl.ActuationModelFloatingBase(state)
    nu = actuation.nu
    q0 = configuration(chaser, problem.start_joints, float(problem.start_att[0]), problem.r_cm)
    x0 = np.concatenate([q0, np.zeros(model.nv)])
    nv, nvb = model.nv, chaser.nv_base
    ee = chaser.ee_frame_id
    base_frame = next(i for i, f in enumerate(model.frames)
                      if f.parentJoint == 1 and f.type == pin.BODY)
    R_goal = pin.utils.rotate("z", float(problem.goal_att[0]))
    # joint limits: a bounded residual on x ⊖ x_ref with x_ref's joints at zero
    x_ref = np.concatenate([pin.neutral(model), np.zeros(nv)])
    big = 1e10 * np.ones(2 * nv)
    lb, ub = -big.copy(), big.copy()
    lb[nvb:nv], ub[nvb:nv] = chaser.lower_limits, chaser.upper_limits
    limits = crocoddyl.CostModelResidual(
        state, crocoddyl.ActivationModelQuadraticBarrier(crocoddyl.ActivationBounds(lb, ub)),
        crocoddyl.ResidualModelState(state, x_ref, nu))
    rates = crocoddyl.CostModelResidual(
        state, crocoddyl.ActivationModelWeightedQuad(np.r_[np.zeros(nv), np.ones(nv)]),
        crocoddyl.ResidualModelState(state, x0, nu))

    def costs(terminal: bool) -> Any:
        cm = crocoddyl.CostModelSum(state, nu)
        for fid, radius in points:
            for ci, (c, rho) in enumerate(circles):
                barrier = crocoddyl.ActivationModel2NormBarrier(3, rho + radius + setup.margin_m)
                cm.addCost(f"obstacle_{fid}_{ci}", crocoddyl.CostModelResidual(
                    state, barrier, crocoddyl.ResidualModelFrameTranslation(state, fid, c, nu)),
                    w.obstacle)
        cm.addCost("joint_limits", limits, w.joint_limits)
        if terminal:
            cm.addCost("end_effector", crocoddyl.CostModelResidual(
                state, crocoddyl.ResidualModelFrameTranslation(state, ee, problem.goal_ee, nu)),
                w.terminal)
            cm.addCost("base_attitude", crocoddyl.CostModelResidual(
                state, crocoddyl.ResidualModelFrameRotation(state, base_frame, R_goal, nu)),
                w.terminal)
            cm.addCost("at_rest", rates, w.terminal)
        else:
            cm.addCost("control", crocoddyl.CostModelResidual(
                state, crocoddyl.ResidualModelControl(state, nu)), w.control)
            cm.addCost("velocity", rates, w.velocity)
        return cm

    def action(terminal: bool) -> Any:
        dam = crocoddyl.DifferentialActionModelFreeFwdDynamics(state, actuation, costs(terminal))
        if problem.scenario.torque_limits is not None:
            tl = np.asarray(problem.scenario.torque_limits, dtype=float)
            dam.u_lb, dam.u_ub = -tl, tl
        return crocoddyl.IntegratedActionModelRK(dam, crocoddyl.RKType.four,
                                                 0.0 if terminal else setup.dt_s)

    running = action(False)
    shooting = crocoddyl.ShootingProblem(x0, [running] * setup.nodes, action(True))
    return CrocModel(shooting, x0, model, len(points), len(circles))


def random_guess(problem: Problem, croc: CrocModel, setup: CrocSetup,
                 rng: np.random.Generator) -> tuple[list[np.ndarray], list[np.ndarray]]:
    """An initial guess through a random via point: joints start → via → goal (piecewise
    linear in time, the via point uniform within the joint limits), base placed by the
    zero-momentum replay of that path, velocities by finite differences, zero torques."""
    chaser = problem.chaser
    lo, hi = chaser.lower_limits, chaser.upper_limits
    via = rng.uniform(lo, hi)
    N = setup.nodes
    s = np.linspace(0.0, 2.0, N + 1)[:, None]
    theta = np.where(s <= 1.0, problem.start_joints + s * (via - problem.start_joints),
                     via + (s - 1.0) * (problem.goal_joints - via))
    rep = replay_joint_path(chaser, theta, float(problem.start_att[0]), problem.r_cm)
    model = croc.model
    xs = []
    for k in range(N + 1):
        v = (np.zeros(model.nv) if k == N
             else pin.difference(model, rep.q[k], rep.q[k + 1]) / setup.dt_s)
        xs.append(np.concatenate([rep.q[k], v]))
    xs[0] = croc.x0.copy()
    return xs, [np.zeros(chaser.n_joints)] * N


def resimulate(problem: Problem, us: np.ndarray, setup: CrocSetup) -> dict[str, Any]:
    """Forward-simulate the torques on ffplan's model, replay and check the joint path."""
    chaser = problem.chaser
    model = chaser.model
    data = model.createData()
    nvb = chaser.nv_base
    q = configuration(chaser, problem.start_joints, float(problem.start_att[0]), problem.r_cm)
    v = np.zeros(model.nv)
    tau = np.zeros(model.nv)

    def accel(q: np.ndarray, v: np.ndarray) -> np.ndarray:
        return np.array(pin.aba(model, data, q, v, tau))

    h = setup.dt_s / setup.resim_substeps
    qs, vs = [q.copy()], [v.copy()]
    for u in us:
        tau[nvb:] = u
        for _ in range(setup.resim_substeps):
            a1 = accel(q, v)
            q2, v2 = pin.integrate(model, q, 0.5 * h * v), v + 0.5 * h * a1
            a2 = accel(q2, v2)
            q3, v3 = pin.integrate(model, q, 0.5 * h * v2), v + 0.5 * h * a2
            a3 = accel(q3, v3)
            q4, v4 = pin.integrate(model, q, h * v3), v + h * a3
            a4 = accel(q4, v4)
            q = pin.integrate(model, q, h / 6.0 * (v + 2.0 * v2 + 2.0 * v3 + v4))
            v = v + h / 6.0 * (a1 + 2.0 * a2 + 2.0 * a3 + a4)
            qs.append(q.copy())
            vs.append(v.copy())
    theta = np.array(qs)[:, chaser.nq_base:]
    rep = replay_joint_path(chaser, theta, float(problem.start_att[0]), problem.r_cm)
    ee_err = float(np.linalg.norm(rep.ee_position[-1, :2] - problem.goal_ee[:2]))
    att_err = float(attitude_error_deg(problem, chaser.kind.coords(rep.att[-1])))
    free, within = check_trajectory(problem, theta, rep.q)
    clearance = min(problem.scene.min_distance(qq) for qq in rep.q[::5]) if free else None
    pin.framesForwardKinematics(model, data, qs[-1])
    fwd_ee = float(np.linalg.norm(data.oMf[chaser.ee_frame_id].translation[:2]
                                  - problem.goal_ee[:2]))
    fwd_yaw = float(np.arctan2(qs[-1][3], qs[-1][2]))
    return {
        "final_end_effector_error_m": ee_err,
        "final_base_attitude_error_deg": att_err,
        "collision_free": bool(free),
        "within_joint_limits": bool(within),
        "min_clearance_m": clearance,
        "final_joint_rate_max": float(np.abs(vs[-1][nvb:]).max()),
        "forward_end_effector_error_m": fwd_ee,
        "forward_base_attitude_error_deg": float(np.rad2deg(abs(fwd_yaw - problem.goal_att[0]))),
        "max_abs_torque_nm": float(np.abs(us).max()) if len(us) else 0.0,
        "duration_s": setup.nodes * setup.dt_s,
    }


def solve(problem: Problem, solver_name: str, setup: CrocSetup, seed: int | None
          ) -> dict[str, Any]:
    """Build, solve from rest (seed None) or a random guess, re-simulate; one result row."""
    import crocoddyl

    croc = build(problem, setup)
    croc.shooting.nthreads = 1
    solver = {"FDDP": crocoddyl.SolverFDDP, "BoxFDDP": crocoddyl.SolverBoxFDDP}[solver_name](
        croc.shooting)
    if setup.th_stop is not None:
        solver.th_stop = setup.th_stop
    row_th_stop = float(solver.th_stop)
    if seed is None:
        xs = [croc.x0.copy()] * (setup.nodes + 1)
        us = [np.zeros(problem.chaser.n_joints)] * setup.nodes
    else:
        xs, us = random_guess(problem, croc, setup, np.random.default_rng(seed))
    c0, w0 = time.process_time(), time.perf_counter()
    converged = bool(solver.solve(xs, us, setup.max_iter, False))
    cpu, wall = time.process_time() - c0, time.perf_counter() - w0
    us_sol = np.array(solver.us)
    x_end = np.array(solver.xs[-1])
    d = croc.model.createData()
    pin.framesForwardKinematics(croc.model, d, x_end[: croc.model.nq])
    own_ee = float(np.linalg.norm(d.oMf[problem.chaser.ee_frame_id].translation[:2]
                                  - problem.goal_ee[:2]))
    own_att = float(np.rad2deg(abs(np.arctan2(x_end[3], x_end[2]) - problem.goal_att[0])))
    row: dict[str, Any] = {
        "solver": f"crocoddyl {solver_name}", "init": "rest" if seed is None else "random",
        "seed": seed, "nodes": setup.nodes, "dt_s": setup.dt_s, "th_stop": row_th_stop,
        "converged": converged, "iterations": int(solver.iter),
        "cpu_time_s": cpu, "wall_time_s": wall, "cost": float(solver.cost),
        "own_end_effector_error_m": own_ee, "own_base_attitude_error_deg": own_att,
        "barrier_points": croc.n_barrier_points, "obstacle_circles": croc.n_circles,
    }
    row.update(resimulate(problem, us_sol, setup))
    sc = problem.scenario
    row["success"] = bool(row["collision_free"] and row["within_joint_limits"]
                          and row["final_end_effector_error_m"] <= sc.tol_end_effector_m
                          and row["final_base_attitude_error_deg"] <= sc.tol_attitude_deg)
    return row


def setup_dict(setup: CrocSetup) -> dict[str, Any]:
    """The settings as JSON-able data."""
    return asdict(setup)
