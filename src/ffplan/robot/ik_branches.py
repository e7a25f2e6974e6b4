"""The goal's inverse-kinematics branches, searched systematically, nearest to the start first.

Random damped-least-squares seeds cover the branches of an arm unevenly (a 6R arm has up to 8
for a pose: shoulder left/right × elbow up/down × wrist flipped or not). The search here seeds
the DLS of :mod:`ffplan.robot.ik` from, in order:

1. the start joints, and the solution they reach (the start's own branch);
2. the *branch flips* of both: every combination of a shoulder flip (joint 1 turned by π, joint
   2 mirrored, in both zero conventions: θ₂ → −θ₂ and θ₂ → π − θ₂), an elbow flip (θ → −θ of
   the elbow: joint 3 of a 6R arm, joint 4 of a 7R one) and a wrist flip (the last three joints
   (θ + π, −θ, θ + π), exact for a spherical wrist), and each joint's sign flipped alone;
3. for a 7-DoF arm, the redundant joint (joint 3) moved by ±1 and ±2 rad: points spread over
   the self-motion;
4. a few uniform random seeds within the joint limits (``BranchSearchOptions.random_seeds``).

Where the goal leaves the arm redundant (7 joints, or a position-only goal), each solution is
then slid along its self-motion to the point nearest the start, 0.06 rad inside the joint
limits (:mod:`.self_motion`): "nearest" is then a property of the branch, not of the seed that
found it (only the ``self_motion_branches`` nearest solutions are kept there: the others are
further points of a continuous family, not branches). Solutions are turned by whole turns
nearest the start, and those closer than ``min_separation_rad`` (∞-norm) to a nearer one are
the same branch.

Choice (documented rule): among the branches that keep the planning clearance, the one of
least joint travel ‖θ − θ_start‖ (2-norm), then the largest clearance; a branch that only
misses the clearance comes after them (the problem check then names the pair), a colliding one
last.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from dataclasses import dataclass
from typing import Any

import numpy as np

from ffplan._types import FloatArray
from ffplan.robot.chaser import ChaserModel
from ffplan.robot.self_motion import SelfMotionOptions, Solve, TaskJacobian, self_motion_minima


@dataclass(frozen=True)
class BranchSearchOptions:
    """How widely the goal's IK branches are searched (every count is deterministic).

    Attributes:
        random_seeds: uniform random DLS seeds within the joint limits, after the structured
            ones.
        seed: seed of the generator for the random seeds.
        min_separation_rad: solutions closer than this (∞-norm, rad) are one branch.
        self_motion_branches: on a redundant goal, the solutions nearest the start that are
            slid along their self-motion; the others are dropped (points of a continuous
            family, not branches).
        self_motion_iterations: descent steps along the self-motion per solution.
        iterations: DLS iterations per seed.
        tol: residual (m, rad) accepted as a solution.
    """

    random_seeds: int = 16
    seed: int = 0
    min_separation_rad: float = 0.2
    self_motion_branches: int = 6
    self_motion_iterations: int = 40
    iterations: int = 200
    tol: float = 1e-10


@dataclass(frozen=True)
class GoalBranch:
    """One inverse-kinematics branch of the goal.

    Attributes:
        joints: the joints (rad), turned by whole turns nearest the start.
        travel_rad: ‖joints − start joints‖ (2-norm).
        clearance_m: smallest distance of any checked pair at the goal (m; None unchecked).
        collision_free: no pair collides at the goal.
        keeps_clearance: every pair keeps its planning clearance (what a plan may end at).
        seed: the DLS seed that found it (``start``, ``flip ...``, ``self-motion ...``,
            ``random k``).
    """

    joints: FloatArray
    travel_rad: float
    clearance_m: float | None
    collision_free: bool
    keeps_clearance: bool
    seed: str

    def to_json(self) -> dict[str, Any]:
        """The branch as summary.json's ``goal_branches.branches`` holds it."""
        return {"joints": [float(x) for x in self.joints], "travel_rad": self.travel_rad,
                "clearance_m": self.clearance_m, "collision_free": self.collision_free,
                "keeps_clearance": self.keeps_clearance, "seed": self.seed}


@dataclass(frozen=True)
class BranchSearch:
    """The branches found for a goal, in the order of the documented choice (chosen first).

    Attributes:
        branches: distinct solutions within the joint limits, the choice first.
        dls_runs: DLS seeds run.
        best_residual: smallest residual reached (m, rad), for the out-of-reach message.
    """

    branches: tuple[GoalBranch, ...]
    dls_runs: int
    best_residual: float

    def usable(self) -> list[GoalBranch]:
        """The branches a plan may end at (keeping the clearance), nearest first."""
        return [b for b in self.branches if b.keeps_clearance]

    def to_json(self, ended_at: FloatArray | None = None,
                min_separation_rad: float = 0.2) -> dict[str, Any]:
        """summary.json's ``goal_branches``: every branch, the chosen one, the one planned to.

        Args:
            ended_at: the goal joints the plan ends at (the optimiser may switch branches).
            min_separation_rad: how close (∞-norm) ``ended_at`` must be to count as a branch.
        """
        planned = None
        if ended_at is not None:
            gaps = [float(np.max(np.abs(b.joints - ended_at))) for b in self.branches]
            if gaps and min(gaps) < min_separation_rad:
                planned = int(np.argmin(gaps))
        return {"chosen": 0, "planned_to": planned, "dls_runs": self.dls_runs,
                "branches": [b.to_json() for b in self.branches]}


#: (joint → how it moves) of one branch flip; "pi": turned by π, "neg": θ → −θ,
#: "mirror": θ → π − θ
Flip = dict[int, str]


def branch_flips(n_joints: int) -> list[tuple[str, Flip]]:
    """The named joint moves that take a serial arm's seed towards its other branches."""
    flips: list[tuple[str, Flip]] = []
    if n_joints in (6, 7):
        elbow = 2 if n_joints == 6 else 3
        w = n_joints - 3
        shoulders: list[tuple[str, Flip]] = [("", {}), ("shoulder", {0: "pi", 1: "neg"}),
                                             ("shoulder'", {0: "pi", 1: "mirror"})]
        for s_name, s in shoulders:
            for e_name, e in (("", {}), ("elbow", {elbow: "neg"})):
                for w_name, wr in (("", {}), ("wrist", {w: "pi", w + 1: "neg", w + 2: "pi"})):
                    name = "+".join(x for x in (s_name, e_name, w_name) if x)
                    if name:
                        flips.append((name, {**s, **e, **wr}))
    flips += [(f"joint {i + 1} sign", {i: "neg"}) for i in range(n_joints)]
    return flips


def _apply(theta: FloatArray, flip: Flip, lo: FloatArray, hi: FloatArray) -> FloatArray:
    out = theta.copy()
    for i, how in flip.items():
        value = {"pi": out[i] + np.pi, "neg": -out[i], "mirror": np.pi - out[i]}[how]
        out[i] = _into_limits(value, lo[i], hi[i])
    return out


def _into_limits(value: float, lo: float, hi: float) -> float:
    """``value`` turned by whole turns into (lo, hi) where it fits, else clipped."""
    for k in (0, -1, 1, -2, 2):
        cand = value + k * 2.0 * np.pi
        if lo < cand < hi:
            return float(cand)
    return float(np.clip(value, lo, hi))


def structured_seeds(start: FloatArray, start_solution: FloatArray | None, lo: FloatArray,
                     hi: FloatArray) -> Iterator[tuple[str, FloatArray]]:
    """Named seeds 2–3 of the module docstring, from the start and the start's solution."""
    bases = [("start", start)]
    if start_solution is not None:
        bases.append(("start's solution", start_solution))
    n = start.size
    for base_name, base in bases:
        for name, flip in branch_flips(n):
            yield f"{name} of the {base_name}", _apply(base, flip, lo, hi)
        if n == 7:
            for dq in (-2.0, -1.0, 1.0, 2.0):
                seed = base.copy()
                seed[2] = _into_limits(seed[2] + dq, lo[2], hi[2])
                yield f"self-motion {dq:+g} rad of the {base_name}", seed


def nearest_turn(theta: FloatArray, ref: FloatArray, lo: FloatArray, hi: FloatArray
                 ) -> FloatArray:
    """Shift joints by whole turns (same pose) to the value nearest ``ref`` within limits."""
    out = theta.copy()
    turn = 2.0 * np.pi
    for i in range(out.size):
        k = np.round((ref[i] - out[i]) / turn)
        for cand in (out[i] + k * turn, out[i] + (k - 1) * turn, out[i] + (k + 1) * turn):
            if lo[i] < cand < hi[i] and abs(cand - ref[i]) < abs(out[i] - ref[i]):
                out[i] = cand
    return out


def search_branches(chaser: ChaserModel, start: FloatArray, solve: Solve,
                    task_jacobian: TaskJacobian, *,
                    is_free: Callable[[FloatArray], bool] | None = None,
                    keeps_clearance: Callable[[FloatArray], bool] | None = None,
                    clearance: Callable[[FloatArray], float] | None = None,
                    options: BranchSearchOptions | None = None) -> BranchSearch:
    """Every distinct goal solution the seeds reach, in the order of the documented choice.

    Args:
        chaser: the system (joint limits, joint count).
        start: the start joints.
        solve: the DLS from a seed.
        task_jacobian: the goal's Jacobian rows at some joints (for the self-motion).
        is_free: whether joints collide at the goal (None: not checked).
        keeps_clearance: whether joints keep the planning clearance (None: as ``is_free``).
        clearance: smallest pair distance at the goal (m), reported and the tie-break.
        options: the search's counts.
    """
    opts = options or BranchSearchOptions()
    lo, hi = chaser.lower_limits, chaser.upper_limits
    start = np.asarray(start, dtype=float)
    rng = np.random.default_rng(opts.seed)
    randoms = rng.uniform(lo, hi, size=(opts.random_seeds, chaser.n_joints))
    found: list[tuple[str, FloatArray]] = []
    best_residual = np.inf
    runs = 0

    def run(name: str, seed: FloatArray) -> FloatArray | None:
        nonlocal best_residual, runs
        runs += 1
        theta, res = solve(seed, opts.iterations)
        best_residual = min(best_residual, res)
        theta = nearest_turn(theta, start, lo, hi)
        if res < opts.tol and np.all(theta > lo) and np.all(theta < hi):
            found.append((name, theta))
            return theta
        return None

    own = run("start", start)
    for name, seed in structured_seeds(start, own, lo, hi):
        run(name, seed)
    for k, seed in enumerate(randoms):
        run(f"random {k + 1}", seed)
    distinct = _distinct(found, start, opts.min_separation_rad)
    if task_jacobian(start).shape[0] < chaser.n_joints:
        slide = SelfMotionOptions(branches=opts.self_motion_branches,
                                  iterations=opts.self_motion_iterations,
                                  separation_rad=opts.min_separation_rad, tol=opts.tol)
        distinct = self_motion_minima(distinct, start, solve, task_jacobian, lo, hi, slide)
    branches = [_branch(name, theta, start, is_free, keeps_clearance, clearance)
                for name, theta in _distinct(distinct, start, opts.min_separation_rad)]
    branches.sort(key=_choice_key)
    return BranchSearch(tuple(branches), runs, float(best_residual))


def _distinct(found: list[tuple[str, FloatArray]], start: FloatArray, separation: float
              ) -> list[tuple[str, FloatArray]]:
    """One solution per branch: the nearest to the start of those within ``separation``.

    Of equal ones, the first found.
    """
    order = np.argsort([round(float(np.linalg.norm(t - start)), 9) for _, t in found],
                       kind="stable")
    out: list[tuple[str, FloatArray]] = []
    for i in order:
        if all(np.max(np.abs(found[i][1] - t)) > separation for _, t in out):
            out.append(found[i])
    return out


def _branch(name: str, theta: FloatArray, start: FloatArray,
            is_free: Callable[[FloatArray], bool] | None,
            keeps_clearance: Callable[[FloatArray], bool] | None,
            clearance: Callable[[FloatArray], float] | None) -> GoalBranch:
    free = True if is_free is None else bool(is_free(theta))
    keeps = free if keeps_clearance is None or not free else bool(keeps_clearance(theta))
    return GoalBranch(theta, float(np.linalg.norm(theta - start)),
                      None if clearance is None else float(clearance(theta)), free, keeps,
                      name)


def _choice_key(b: GoalBranch) -> tuple[bool, bool, float, float]:
    """Clearance kept, then collision-free, then least travel, then most clearance."""
    clear = -b.clearance_m if b.clearance_m is not None else 0.0
    return (not b.keeps_clearance, not b.collision_free, round(b.travel_rad, 9), clear)
