"""Exact arrival: a small smooth correction of the joint path that closes the connection gap.

The paper connects its trees by shifting T_B's joints (Alg. 1 l. 23), which leaves final errors
that shrink only with d_AB (section 7, Table IV). With zero momentum the base attitude is the
path integral of the momentum map (eq. 19 and zero angular momentum) and does not depend on the
timing, so the path can be corrected as a curve:

1. the shift is blended out along T_B with a quintic ramp, so the path ends at the goal joints;
2. a perturbation Σ c_kj φ_k(u) e_j of bumps φ_k that vanish with zero slope and curvature at
   both ends is solved for by Gauss–Newton with minimum-norm steps, so that the replayed final
   attitude equals the goal (planar: the yaw; 3D: the log map of q_goal⁻¹ ⊗ q_final).

Joints at the goal and the attitude at the goal put the end effector at the goal (eq. 18). The
residual is evaluated on exactly the samples :func:`time_parametrize` writes (its clamped spline
is linear in the data), with the replay's integration scheme, so the replay of trajectory.csv
ends at the goal. The Jacobian is the first variation of the attitude ODE on a coarse copy of
the path (the map's derivative by finite differences, all joints in one batched call); the
residual of every sample then polishes the solution. Bumps whose support would take the path
into a collision or past a joint limit are dropped and the solve is repeated with finer bumps;
then other bump counts are tried. If all of that fails: the same with the path frozen up to its
last pass near an obstacle (the attitude at a sample depends only on the path before it, so
nothing changes there), then with steps weighted away from obstacles.
"""

from __future__ import annotations

import itertools
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy.interpolate import CubicSpline

from ffplan._types import BoolArray, FloatArray, IntArray
from ffplan.collision.scene import CollisionScene
from ffplan.robot.chaser import ChaserModel
from ffplan.robot.kinematics import BatchKinematics
from ffplan.simulation.replay import attitude_along, final_attitude, place_along
from ffplan.trajectory.attitude_residual import AttitudeResidual
from ffplan.trajectory.timing import sample_times


@dataclass(frozen=True)
class ArrivalOptions:
    """Settings of the exact-arrival correction.

    Attributes:
        bump_counts: bumps per joint of the first round of each attempt; the minimum-norm
            correction of another basis is another path, which may clear what one hit.
        max_rounds: rounds per attempt; each doubles the bumps and drops those that took the
            path into a collision or past a joint limit in an earlier round.
        max_iterations: Gauss–Newton iterations per round.
        tol_rad: attitude residual (rad) at which the correction has converged.
        max_step_rad: largest change of one bump coefficient per iteration (rad).
        max_correction_rad: largest joint deviation (rad) the correction may reach.
        coarse_samples: samples of the coarse path used for the Jacobian.
        fd_step_rad: finite-difference step of the momentum map's derivative (rad).
        clearance_weight_m: "near an obstacle" for the fallbacks of the plain minimum-norm
            corrections: (a) only bumps after the uncorrected path's last sample closer than
            this to an obstacle (the path up to it, and so the attitude along it, stays as
            planned); (b) steps weighted so that bumps whose support passes closer than this
            move less: weight 1 + max over the support of φ·(this / distance)². 0 turns both
            off.
        weighted_first: try the weighted steps first.
    """

    bump_counts: tuple[int, ...] = (4, 6, 3, 5)
    max_rounds: int = 4
    max_iterations: int = 30
    tol_rad: float = 1e-11
    max_step_rad: float = 0.2
    max_correction_rad: float = 2.0
    coarse_samples: int = 600
    fd_step_rad: float = 1e-6
    clearance_weight_m: float = 0.05
    weighted_first: bool = False


@dataclass(frozen=True)
class ArrivalTarget:
    """Where the path starts and must arrive.

    Attributes:
        start_att: initial base attitude: yaw (1,) or quaternion (x, y, z, w).
        goal_att: goal base attitude, same coordinates.
        goal_joints: goal joint positions (n,), rad.
        goal_ee: goal end-effector position in CS_ine (3,), m.
        r_cm: fixed system CoM in CS_ine (3,), m.
    """

    start_att: FloatArray
    goal_att: FloatArray
    goal_joints: FloatArray
    goal_ee: FloatArray
    r_cm: FloatArray


@dataclass(frozen=True)
class ArrivalResult:
    """Outcome of :func:`exact_arrival`.

    Attributes:
        theta_path: the corrected path on the input times, or the input path if not converged.
        converged: whether the corrected path meets the goal, limits and clearance.
        reason: why it did not converge (empty when it did).
        iterations: Gauss–Newton iterations over all rounds.
        rounds: rounds used (bump sets tried).
        time_s: wall time of the correction (s).
        uncorrected_end_effector_error_m, uncorrected_base_attitude_error_deg: errors of the
            input path, replayed on the output samples.
        end_effector_error_m, base_attitude_error_deg: errors of the returned path, replayed.
        max_correction_rad: largest joint deviation from the input path (rad).
        details: bumps per joint and active bumps of the accepted round.
    """

    theta_path: FloatArray
    converged: bool
    reason: str
    iterations: int
    rounds: int
    time_s: float
    uncorrected_end_effector_error_m: float
    uncorrected_base_attitude_error_deg: float
    end_effector_error_m: float
    base_attitude_error_deg: float
    max_correction_rad: float
    details: dict[str, Any] = field(default_factory=dict)

    def summary(self) -> dict[str, Any]:
        """The ``exact_arrival`` entry of summary.json."""
        return {
            "enabled": True,
            "converged": self.converged,
            "reason": self.reason,
            "iterations": self.iterations,
            "rounds": self.rounds,
            "time_s": self.time_s,
            "uncorrected_end_effector_error_m": self.uncorrected_end_effector_error_m,
            "uncorrected_base_attitude_error_deg": self.uncorrected_base_attitude_error_deg,
            "max_correction_rad": self.max_correction_rad,
            **self.details,
        }


def smoothstep5(u: FloatArray) -> FloatArray:
    """Quintic ramp 0 → 1 on [0, 1] with zero slope and curvature at both ends."""
    u = np.clip(u, 0.0, 1.0)
    return u**3 * (10.0 + u * (-15.0 + 6.0 * u))


def bumps(u: FloatArray, count: int) -> tuple[FloatArray, FloatArray]:
    """``count`` overlapping cos⁴ bumps on [0, 1] and their slopes d/du, each (N, count).

    Bump k is centred at (k+1)/(count+1) with half-width 1/(count+1); every bump vanishes to
    third order at the ends of its support, so at both ends of the path.
    """
    u = np.asarray(u, dtype=float)
    h = 1.0 / (count + 1)
    x = (u[:, None] - h * np.arange(1, count + 1)[None, :]) / h
    inside = np.abs(x) < 1.0 - 1e-12  # exactly zero at the ends of the support
    c, sn = np.cos(0.5 * np.pi * x), np.sin(0.5 * np.pi * x)
    value = np.where(inside, c**4, 0.0)
    slope = np.where(inside, -2.0 * np.pi / h * c**3 * sn, 0.0)
    return value, slope


def _spline(t_path: FloatArray, values: FloatArray, s: FloatArray) -> FloatArray:
    """The clamped spline of :func:`time_parametrize`, sampled at ``s`` (linear in values)."""
    return np.asarray(CubicSpline(t_path, values, axis=0, bc_type="clamped")(s))


def exact_arrival(
    chaser: ChaserModel,
    scene: CollisionScene | None,
    t_path: FloatArray,
    theta_path: FloatArray,
    target: ArrivalTarget,
    *,
    sample_dt: float,
    t_connect: float | None = None,
    options: ArrivalOptions | None = None,
) -> ArrivalResult:
    """Correct a joint path so that its replay ends exactly at the goal joints and attitude.

    Args:
        chaser: the system.
        scene: collision scene for the clearance check (None: no check).
        t_path: path sample times (s, tree timing), increasing.
        theta_path: (N, n) path at rest at both ends, ending near the goal joints.
        target: start and goal.
        sample_dt: output sample spacing of :func:`time_parametrize` (s).
        t_connect: connection time t_AB (s): the shift is blended out after it.
        options: solver settings.
    """
    t0 = time.perf_counter()
    opts = options or ArrivalOptions()
    t_path = np.asarray(t_path, dtype=float)
    theta_path = np.asarray(theta_path, dtype=float)
    kin = BatchKinematics(chaser.model)
    res = AttitudeResidual(kin, target.start_att, target.goal_att)
    s = sample_times(t_path, sample_dt)
    T = float(t_path[-1])
    fine_unc = _spline(t_path, theta_path, s)
    ee_unc, att_unc = _final_errors(chaser, kin, res, fine_unc, target)
    lo, hi = chaser.lower_limits, chaser.upper_limits
    checker = _Checker(chaser, kin, scene, target, res, fine_unc, lo, hi)
    gap = theta_path[-1] - target.goal_joints
    ramps = []
    if t_connect is not None and T - t_connect > 0.05 * T:
        ramps.append(smoothstep5((t_path - t_connect) / (T - t_connect)))
    ramps.append(smoothstep5(t_path / T))
    iterations, rounds = 0, 0
    reason = "no ramp tried"
    u_path, u_fine = t_path / T, s / T
    coarse = np.unique(np.round(np.linspace(0, s.size - 1, min(opts.coarse_samples, s.size)))
                       ).astype(int)
    # first the plain minimum-norm steps; if those fail, plain steps on the part of the path
    # after its last pass near an obstacle, then steps weighted away from obstacles
    # (a pass: closeness weights, samples the bumps must not touch)
    plain = np.zeros(coarse.size)
    no_freeze = np.zeros(s.size, dtype=bool)
    passes = [(plain, no_freeze)]
    if opts.clearance_weight_m > 0.0 and scene is not None:
        d0 = opts.clearance_weight_m
        clear = checker.clearance(fine_unc[coarse])
        near_obstacle = np.flatnonzero(clear < d0)
        if near_obstacle.size and coarse[near_obstacle[-1]] < 0.9 * s.size:
            # the attitude at a sample depends on the whole path before it, so a correction
            # after the last near pass leaves every configuration up to it unchanged
            freeze = np.zeros(s.size, dtype=bool)
            freeze[: coarse[near_obstacle[-1]] + 1] = True
            passes.append((plain, freeze))
        weighted = (np.asarray((d0 / np.maximum(clear, 1e-3 * d0)) ** 2), no_freeze)
        if opts.weighted_first:
            passes.insert(0, weighted)
        else:
            passes.append(weighted)
    bases = [(theta_path - r[:, None] * gap[None, :]) for r in ramps]
    bases_fine = [_spline(t_path, b, s) for b in bases]
    basis: dict[int, tuple[FloatArray, FloatArray, FloatArray, tuple[FloatArray, FloatArray]]] = {}
    for (near, frozen), i_ramp, k0 in itertools.product(passes, range(len(ramps)),
                                                        opts.bump_counts):
        base_path, base_fine = bases[i_ramp], bases_fine[i_ramp]
        bad = np.repeat(frozen[:, None], chaser.n_joints, axis=1)
        for rnd in range(opts.max_rounds):
            rounds += 1
            K = k0 * 2**rnd
            if K not in basis:  # the same bases recur across ramps and passes
                phi_path = bumps(u_path, K)[0]
                basis[K] = (phi_path, _spline(t_path, phi_path, s), bumps(u_fine, K)[0],
                            bumps(u_fine[coarse], K))
            phi_path, phi_fine, phi_u_fine, phi_c = basis[K]
            active = _active_bumps(phi_u_fine, bad)
            if active.sum() < res.dim:
                reason = "too few bumps clear of collisions and joint limits"
                continue
            weight = 1.0 + np.max(phi_c[0] * near[:, None], axis=0)  # (K,)
            C, it, ok, why = _solve(res, base_fine, phi_fine, u_fine[coarse], phi_c[1], active,
                                    coarse, opts, weight)
            iterations += it
            if not ok:
                reason = why
                if "would move" in why:
                    break  # finer bumps need about as much motion
                continue
            fine = base_fine + phi_fine @ C
            new_bad = checker.violations(fine)
            if new_bad.any():
                bad |= new_bad
                reason = ("the corrected path collides" if checker.last_collision
                          else "the corrected path leaves the joint limits")
                continue
            ee_err, att_err = _final_errors(chaser, kin, res, fine, target,
                                            checker.last_att[-1:])
            corrected = base_path + phi_path @ C
            return ArrivalResult(corrected, True, "", iterations, rounds,
                                 time.perf_counter() - t0, ee_unc, att_unc, ee_err, att_err,
                                 float(np.max(np.abs(corrected - theta_path))),
                                 {"n_bumps": K, "active_bumps": int(active.sum()),
                                  "frozen_until_s": float(s[frozen].max() if frozen.any()
                                                          else 0.0)})
    return ArrivalResult(theta_path, False, f"exact arrival did not converge: {reason}",
                         iterations, rounds, time.perf_counter() - t0, ee_unc, att_unc,
                         ee_unc, att_unc, 0.0)


def _final_errors(chaser: ChaserModel, kin: BatchKinematics, res: AttitudeResidual,
                  fine: FloatArray, target: ArrivalTarget, att: FloatArray | None = None
                  ) -> tuple[float, float]:
    """(end-effector error m, attitude error deg) at the end of a sampled path."""
    if att is None:
        att = final_attitude(kin, fine[None], res.att0)
    r = res.of_attitude(att)[0]
    end = place_along(chaser, kin, fine[-1:], att, target.r_cm)
    dim = 2 if res.planar else 3
    ee = float(np.linalg.norm(end.ee_position[0, :dim] - target.goal_ee[:dim]))
    return ee, float(np.rad2deg(np.linalg.norm(r)))


def _active_bumps(phi_fine: FloatArray, bad: BoolArray) -> BoolArray:
    """(K, n) bumps whose support touches no bad sample of their joint.

    A collision marks every joint of its sample, a joint-limit violation only that joint.
    """
    support = (phi_fine > 1e-12).astype(float)  # (N, K)
    return np.asarray(np.einsum("nk,nj->kj", support, bad.astype(float)) == 0.0)


def _solve(res: AttitudeResidual, base_fine: FloatArray, phi_fine: FloatArray, u_coarse: FloatArray,
           dphi_coarse: FloatArray, active: BoolArray, coarse: IntArray, opts: ArrivalOptions,
           weight: FloatArray) -> tuple[FloatArray, int, bool, str]:
    """Gauss–Newton on the coarse path, then polishing with the residual of every sample.

    Steps are the minimum of Σ (weight_k·ΔC_kj)² that cancel the linearised residual.

    Returns:
        coefficients (K, n), iterations, success, reason.
    """
    K, n = active.shape
    idx = np.flatnonzero(active.reshape(-1))
    w = np.repeat(weight, n)[idx]  # C is (K, n), flattened row-major

    def min_norm(J: FloatArray, r: FloatArray) -> FloatArray:
        return np.asarray(np.linalg.lstsq(J / w, r, rcond=None)[0] / w)
    base_c, phi_c = base_fine[coarse], phi_fine[coarse]
    C = np.zeros((K, n))

    def coarse_path(Cc: FloatArray) -> FloatArray:
        return base_c + phi_c @ Cc

    def jac(Cc: FloatArray, r: FloatArray) -> FloatArray:
        G = res.jacobian(coarse_path(Cc), u_coarse, phi_c, dphi_coarse, r, opts.fd_step_rad)
        return G.reshape(res.dim, -1)[:, idx]

    r = res(coarse_path(C)[None])[0]
    J = jac(C, r)
    it = 0
    for it in range(1, opts.max_iterations + 1):  # noqa: B007
        if np.linalg.norm(r) < 0.1 * opts.tol_rad:
            break
        step = -min_norm(J, r)
        big = np.max(np.abs(step))
        if big > opts.max_step_rad:
            step *= opts.max_step_rad / big
        for _ in range(12):
            trial = C.copy()
            trial.reshape(-1)[idx] += step
            r_t = res(coarse_path(trial)[None])[0]
            if np.linalg.norm(r_t) < np.linalg.norm(r):
                C, r = trial, r_t
                J = jac(C, r)
                break
            step *= 0.5
        else:
            return C, it, False, f"no descent (attitude residual {np.linalg.norm(r):.3g} rad)"
        dev = float(np.max(np.abs(phi_c @ C)))
        if dev > opts.max_correction_rad:
            return C, it, False, (f"the correction would move a joint by more than "
                                  f"{opts.max_correction_rad:g} rad (attitude residual "
                                  f"{np.rad2deg(np.linalg.norm(r)):.3g}° left)")
    # polish against every output sample (the coarse J is accurate to the coarse spacing²)
    fine = base_fine + phi_fine @ C
    for _ in range(8):
        r_f = res(fine[None])[0]
        if np.linalg.norm(r_f) < opts.tol_rad:
            return C, it, True, ""
        C.reshape(-1)[idx] -= min_norm(J, r_f)
        fine = base_fine + phi_fine @ C
        it += 1
    r_f = res(fine[None])[0]
    ok = bool(np.linalg.norm(r_f) < 10 * opts.tol_rad)
    return C, it, ok, "" if ok else f"attitude residual {np.linalg.norm(r_f):.3g} rad remains"


class _Checker:
    """Joint limits and clearance of a corrected path, relative to the uncorrected one."""

    def __init__(self, chaser: ChaserModel, kin: BatchKinematics, scene: CollisionScene | None,
                 target: ArrivalTarget, res: AttitudeResidual, fine_unc: FloatArray, lo: FloatArray,
                 hi: FloatArray) -> None:
        self.chaser, self.kin, self.scene, self.target, self.res = chaser, kin, scene, target, res
        self.fine_unc, self.lo, self.hi = fine_unc, lo, hi
        self._unc: dict[bool, BoolArray] = {}
        self.last_att = np.empty(0)
        self.last_collision = False

    def _uncorrected(self, with_margin: bool) -> BoolArray:
        if with_margin not in self._unc:
            assert self.scene is not None
            q = self._placed(self.fine_unc)[1]
            self._unc[with_margin] = np.asarray(self.scene.collides(q, with_margin=with_margin),
                                                dtype=bool)
        return self._unc[with_margin]

    def _placed(self, fine: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Attitudes and configurations along a sampled path."""
        att = attitude_along(self.kin, fine, self.res.att0)
        return att, place_along(self.chaser, self.kin, fine, att, self.target.r_cm).q

    def clearance(self, fine: FloatArray) -> FloatArray:
        """Smallest link–obstacle distance (m) at each sample of a path."""
        assert self.scene is not None
        return np.array([self.scene.min_distance(qi) for qi in self._placed(fine)[1]])

    def violations(self, fine: FloatArray) -> BoolArray:
        """(N, n) samples × joints that leave the limits or collide (collisions: all joints)."""
        out = (fine < self.lo) | (fine > self.hi)
        # a joint already outside its limits in the uncorrected path is not the correction's doing
        out &= ~((self.fine_unc < self.lo) | (self.fine_unc > self.hi))
        self.last_collision = False
        self.last_att, q = self._placed(fine)
        if self.scene is None:
            return out
        # only what the correction introduces counts: a collision (or, with a margin, an entry
        # into the planner's clearance band) where the uncorrected path had none
        hit = np.asarray(self.scene.collides(q), dtype=bool)
        if hit.any():
            hit &= ~self._uncorrected(False)
        if self.scene.options.margin_m > 0.0:
            inside = np.asarray(self.scene.collides(q, with_margin=True), dtype=bool)
            if inside.any():
                hit |= inside & ~self._uncorrected(True)
        if hit.any():
            self.last_collision = True
            out |= hit[:, None]
        return out
