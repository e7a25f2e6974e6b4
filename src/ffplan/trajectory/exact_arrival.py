"""Exact arrival: a small smooth correction of the joint path that closes the connection gap.

The paper connects its trees by shifting T_B's joints (Alg. 1 l. 23), which leaves final errors
that shrink only with d_AB (section 7, Table IV). With zero momentum the base attitude is the
path integral of the momentum map (eq. 19 and zero angular momentum) and does not depend on the
timing, so the path can be corrected as a curve:

1. the shift is blended out along T_B with a quintic ramp, so the path ends at the goal joints;
2. a perturbation Σ c_kj φ_k(u) e_j of bumps φ_k that vanish with zero slope and curvature at
   both ends is solved for by Gauss–Newton with minimum-norm steps, so that the replayed final
   attitude equals the goal (planar: the yaw; 3D: the log map of q_goal⁻¹ ⊗ q_final); the
   bumps and that solve are :mod:`bump_correction`'s.

Joints at the goal and the attitude at the goal put the end effector at the goal (eq. 18). The
residual is evaluated on exactly the samples :func:`time_parametrize` writes (its clamped spline
is linear in the data), with the replay's integration scheme, so the replay of trajectory.csv
ends at the goal. Bumps whose support would take the path into a collision or past a joint
limit are dropped and the solve is repeated with finer bumps; then other bump counts are tried.
If all of that fails: the same with the path frozen up to its last pass near an obstacle (the
attitude at a sample depends only on the path before it, so nothing changes there), then with
steps weighted away from obstacles.
"""

from __future__ import annotations

import itertools
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ffplan._types import BoolArray, FloatArray, IntArray
from ffplan.collision.scene import CollisionScene
from ffplan.robot.chaser import ChaserModel
from ffplan.robot.kinematics import BatchKinematics
from ffplan.simulation.replay import attitude_along, final_attitude, place_along
from ffplan.task import Task
from ffplan.trajectory.attitude_residual import AttitudeResidual
from ffplan.trajectory.bump_correction import (
    ArrivalOptions,
    BumpBasis,
    active_bumps,
    bumps,
    smoothstep5,
    solve_coefficients,
    spline_at,
)
from ffplan.trajectory.timing import sample_times

__all__ = ["ArrivalOptions", "ArrivalResult", "bumps", "exact_arrival",
           "smoothstep5"]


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


def exact_arrival(
    task: Task,
    t_path: FloatArray,
    theta_path: FloatArray,
    *,
    sample_dt: float,
    t_connect: float | None = None,
    options: ArrivalOptions | None = None,
) -> ArrivalResult:
    """Correct a joint path so that its replay ends exactly at the goal joints and attitude.

    Args:
        task: the chaser, its scene (the clearance check; None: no check), the start, the
            goal joints and attitude, the end-effector position they give.
        t_path: path sample times (s, tree timing), increasing.
        theta_path: (N, n) path at rest at both ends, ending near the goal joints.
        sample_dt: output sample spacing of :func:`time_parametrize` (s).
        t_connect: connection time t_AB (s): the shift is blended out after it.
        options: solver settings.
    """
    t0 = time.perf_counter()
    opts = options or ArrivalOptions()
    chaser, target = task.chaser, task
    scene: CollisionScene | None = task.scene
    t_path = np.asarray(t_path, dtype=float)
    theta_path = np.asarray(theta_path, dtype=float)
    kin = BatchKinematics(chaser.model, chaser.kind)
    res = AttitudeResidual(kin, target.start_att, target.goal_att)
    s = sample_times(t_path, sample_dt)
    fine_unc = spline_at(t_path, theta_path, s)
    ee_unc, att_unc = _final_errors(chaser, kin, res, fine_unc, target)
    checker = _Checker(chaser, kin, scene, target, res, fine_unc, chaser.lower_limits,
                       chaser.upper_limits)
    rounds = _Rounds(res, checker, opts, t_path, s)
    gap = theta_path[-1] - target.goal_joints
    bases = [(theta_path - r[:, None] * gap[None, :]) for r in _ramps(t_path, t_connect)]
    found = rounds.run(_passes(opts, checker, fine_unc, rounds.coarse, s.size), bases)
    if found is None:
        return ArrivalResult(theta_path, False, f"exact arrival did not converge: "
                             f"{rounds.reason}", rounds.iterations, rounds.rounds,
                             time.perf_counter() - t0, ee_unc, att_unc, ee_unc, att_unc, 0.0)
    corrected, fine, details = found
    ee_err, att_err = _final_errors(chaser, kin, res, fine, target, checker.last_att[-1:])
    return ArrivalResult(corrected, True, "", rounds.iterations, rounds.rounds,
                         time.perf_counter() - t0, ee_unc, att_unc, ee_err, att_err,
                         float(np.max(np.abs(corrected - theta_path))), details)


def _ramps(t_path: FloatArray, t_connect: float | None) -> list[FloatArray]:
    """Blends 0 → 1 of the connection shift along the path: after t_AB (if any), then all."""
    T = float(t_path[-1])
    ramps = []
    if t_connect is not None and T - t_connect > 0.05 * T:
        ramps.append(smoothstep5((t_path - t_connect) / (T - t_connect)))
    ramps.append(smoothstep5(t_path / T))
    return ramps


def _passes(opts: ArrivalOptions, checker: _Checker, fine_unc: FloatArray, coarse: IntArray,
            n_samples: int) -> list[tuple[FloatArray, BoolArray]]:
    """The passes: (closeness weights at the coarse samples, samples the bumps must not touch).

    First the plain minimum-norm steps; if those fail, plain steps on the part of the path
    after its last pass near an obstacle, then steps weighted away from obstacles.
    """
    plain = np.zeros(coarse.size)
    no_freeze = np.zeros(n_samples, dtype=bool)
    passes = [(plain, no_freeze)]
    if opts.clearance_weight_m <= 0.0 or checker.scene is None:
        return passes
    d0 = opts.clearance_weight_m
    clear = checker.clearance(fine_unc[coarse])
    near_obstacle = np.flatnonzero(clear < d0)
    if near_obstacle.size and coarse[near_obstacle[-1]] < 0.9 * n_samples:
        # the attitude at a sample depends on the whole path before it, so a correction
        # after the last near pass leaves every configuration up to it unchanged
        freeze = np.zeros(n_samples, dtype=bool)
        freeze[: coarse[near_obstacle[-1]] + 1] = True
        passes.append((plain, freeze))
    weighted = (np.asarray((d0 / np.maximum(clear, 1e-3 * d0)) ** 2), no_freeze)
    if opts.weighted_first:
        passes.insert(0, weighted)
    else:
        passes.append(weighted)
    return passes


class _Rounds:
    """The rounds of bump sets tried on each pass, ramp and bump count, with their counts.

    Attributes:
        coarse: indices of the coarse samples (the Jacobian's) among the output samples.
        iterations: Gauss–Newton iterations so far.
        rounds: rounds so far.
        reason: why the last round failed.
    """

    def __init__(self, res: AttitudeResidual, checker: _Checker, opts: ArrivalOptions,
                 t_path: FloatArray, s: FloatArray) -> None:
        self.res, self.checker, self.opts, self.t_path, self.s = res, checker, opts, t_path, s
        T = float(t_path[-1])
        self.u_path, self.u_fine = t_path / T, s / T
        self.coarse = np.unique(np.round(np.linspace(0, s.size - 1,
                                                     min(opts.coarse_samples, s.size)))
                                ).astype(int)
        self.iterations, self.rounds = 0, 0
        self.reason = "no ramp tried"
        self._basis: dict[int, tuple[FloatArray, FloatArray, FloatArray,
                                     tuple[FloatArray, FloatArray]]] = {}

    def basis(self, K: int) -> tuple[FloatArray, FloatArray, FloatArray,
                                     tuple[FloatArray, FloatArray]]:
        """K bumps: on the path, through the spline, on the output and the coarse samples.

        The coarse ones come with their slopes; the same bases recur across ramps and passes.
        """
        if K not in self._basis:
            phi_path = bumps(self.u_path, K)[0]
            self._basis[K] = (phi_path, spline_at(self.t_path, phi_path, self.s),
                              bumps(self.u_fine, K)[0], bumps(self.u_fine[self.coarse], K))
        return self._basis[K]

    def run(self, passes: list[tuple[FloatArray, BoolArray]], bases: list[FloatArray]
            ) -> tuple[FloatArray, FloatArray, dict[str, Any]] | None:
        """The first accepted correction (on the input times, on the output samples, details)."""
        bases_fine = [spline_at(self.t_path, b, self.s) for b in bases]
        for (near, frozen), i_ramp, k0 in itertools.product(passes, range(len(bases)),
                                                            self.opts.bump_counts):
            found = self.attempt(bases[i_ramp], bases_fine[i_ramp], near, frozen, k0)
            if found is not None:
                return found
        return None

    def attempt(self, base_path: FloatArray, base_fine: FloatArray, near: FloatArray,
                frozen: BoolArray, k0: int
                ) -> tuple[FloatArray, FloatArray, dict[str, Any]] | None:
        """Rounds of k0, 2·k0, 4·k0… bumps per joint, dropping those that hit something."""
        opts, res, coarse = self.opts, self.res, self.coarse
        bad = np.repeat(frozen[:, None], base_path.shape[1], axis=1)
        for rnd in range(opts.max_rounds):
            self.rounds += 1
            K = k0 * 2**rnd
            phi_path, phi_fine, phi_u_fine, phi_c = self.basis(K)
            active = active_bumps(phi_u_fine, bad)
            if active.sum() < res.dim:
                self.reason = "too few bumps clear of collisions and joint limits"
                continue
            weight = 1.0 + np.max(phi_c[0] * near[:, None], axis=0)  # (K,)
            solved = solve_coefficients(res, base_fine,
                                        BumpBasis(phi_fine, self.u_fine[coarse], phi_c[1], coarse),
                                        active, opts, weight)
            C = solved.C
            self.iterations += solved.iterations
            if not solved.converged:
                self.reason = solved.reason
                if solved.too_far:
                    break  # finer bumps need about as much motion
                continue
            fine = base_fine + phi_fine @ C
            new_bad = self.checker.violations(fine)
            if new_bad.any():
                bad |= new_bad
                self.reason = ("the corrected path collides" if self.checker.last_collision
                               else "the corrected path leaves the joint limits")
                continue
            details = {"n_bumps": K, "active_bumps": int(active.sum()),
                       "frozen_until_s": float(self.s[frozen].max() if frozen.any() else 0.0)}
            return base_path + phi_path @ C, fine, details
        return None


def _final_errors(chaser: ChaserModel, kin: BatchKinematics, res: AttitudeResidual,
                  fine: FloatArray, target: Task, att: FloatArray | None = None
                  ) -> tuple[float, float]:
    """(end-effector error m, attitude error deg) at the end of a sampled path."""
    if att is None:
        att = final_attitude(kin, fine[None], res.att0)
    r = res.of_attitude(att)[0]
    end = place_along(chaser, kin, fine[-1:], att, target.r_cm)
    dim = chaser.kind.workspace_dim
    ee = float(np.linalg.norm(end.ee_position[0, :dim] - target.goal_ee[:dim]))
    return ee, float(np.rad2deg(np.linalg.norm(r)))


class _Checker:
    """Joint limits and clearance of a corrected path, relative to the uncorrected one."""

    def __init__(self, chaser: ChaserModel, kin: BatchKinematics, scene: CollisionScene | None,
                 target: Task, res: AttitudeResidual, fine_unc: FloatArray, lo: FloatArray,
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
        if self.scene.has_margins:
            inside = np.asarray(self.scene.collides(q, with_margin=True), dtype=bool)
            if inside.any():
                hit |= inside & ~self._uncorrected(True)
        if hit.any():
            self.last_collision = True
            out |= hit[:, None]
        return out
