"""Sliding a redundant goal solution along its self-motion to the point nearest the start.

On a redundant goal (more joints than goal rows) the solutions form families; a DLS seed lands
anywhere on one. Moving by the joint-travel gradient projected onto the goal Jacobian's null
space, then back onto the goal, reaches the family's point nearest the start joints, so that
"nearest" belongs to the family and not to the seed (:mod:`ffplan.robot.ik_branches`).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ffplan._types import BoolArray, FloatArray

#: DLS iterations of one projection back onto the goal during the self-motion descent
_PROJECTION_ITERATIONS = 30
#: largest joint step (rad, ∞-norm) of one self-motion descent step
_SELF_MOTION_STEP = 0.3
#: how far inside the joint limits (rad) the self-motion slide stops: a goal at a limit leaves
#: the optimiser no room
SLIDE_LIMIT_MARGIN = 0.06
#: how far (rad) the DLS projection of a slide step may cross the band's edge
_BAND_TOL = 1e-3
#: a self-motion step that shortens the travel by less than this (rad) ends the descent
_SETTLED_RAD = 1e-5


#: ``solve(seed, iterations) -> (joints, residual)``: the DLS of :mod:`ffplan.robot.ik`
Solve = Callable[[FloatArray, int], tuple[FloatArray, float]]
#: ``task_jacobian(joints) -> J`` (rows of the goal, n columns)
TaskJacobian = Callable[[FloatArray], FloatArray]


@dataclass(frozen=True)
class SelfMotionOptions:
    """How the solutions of a redundant goal are slid along their self-motion.

    Attributes:
        branches: families kept.
        iterations: slide steps per solution.
        separation_rad: points closer than this (∞-norm, rad) are one family.
        tol: residual (m, rad) accepted as on the goal.
    """

    branches: int
    iterations: int
    separation_rad: float
    tol: float


def self_motion_minima(found: list[tuple[str, FloatArray]], start: FloatArray, solve: Solve,
                       task_jacobian: TaskJacobian, lo: FloatArray, hi: FloatArray,
                       options: SelfMotionOptions) -> list[tuple[str, FloatArray]]:
    """The nearest points of up to ``options.branches`` distinct self-motion families.

    Args:
        found: named solutions, nearest the start first.
        start: the start joints.
        solve: the DLS from a seed.
        task_jacobian: the goal's Jacobian rows at some joints.
        lo: the lower joint limits (rad).
        hi: the upper joint limits (rad).
        options: the families kept, the slide steps, the separation and the tolerance.

    Solutions are slid in order of travel; at most twice ``options.branches`` slides, as
    several solutions of one family end at the same point.
    """
    out: list[tuple[str, FloatArray]] = []
    for name, theta in found[: 2 * options.branches]:
        near = _nearest_on_self_motion(theta, start, solve, task_jacobian, lo, hi,
                                       options.iterations, options.tol)
        if all(np.max(np.abs(near - t)) > options.separation_rad for _, t in out):
            out.append((name, near))
            if len(out) == options.branches:
                break
    return out


def _nearest_on_self_motion(theta: FloatArray, start: FloatArray, solve: Solve,
                            task_jacobian: TaskJacobian, lo: FloatArray, hi: FloatArray,
                            iterations: int, tol: float) -> FloatArray:
    """Slide a redundant solution along its self-motion towards the start joints.

    The slide stays ``SLIDE_LIMIT_MARGIN`` inside the joint limits (where the solution starts
    inside that band, no closer to the limit than it starts).
    Each step moves by the travel gradient projected onto the Jacobian's null space (at most
    ``_SELF_MOTION_STEP`` per joint) and projects back onto the goal by DLS; a step that does
    not shorten the travel, or leaves the goal or the limits, is halved; the descent ends
    after four halvings, a step that shortens the travel by less than ``_SETTLED_RAD``, or
    ``iterations`` steps.
    """
    travel = float(np.linalg.norm(theta - start))
    # the slide stays SLIDE_LIMIT_MARGIN inside the limits (or no closer than it started)
    lo = np.minimum(lo + SLIDE_LIMIT_MARGIN, theta)
    hi = np.maximum(hi - SLIDE_LIMIT_MARGIN, theta)
    scale = 1.0
    for _ in range(iterations):
        J = task_jacobian(theta)
        g = start - theta
        held: BoolArray = np.zeros(theta.size, dtype=bool)
        for _ in range(2):  # joints at the band's edge that the step pushes out stay put
            d = _null_space_step(J, g, held)
            held |= ((theta <= lo + _BAND_TOL) & (d < 0)) | ((theta >= hi - _BAND_TOL) & (d > 0))
        big = float(np.max(np.abs(d)))
        if big < 1e-9:
            break
        step = d * min(scale, _SELF_MOTION_STEP / big)
        cand, res = solve(np.clip(theta + step, lo, hi), _PROJECTION_ITERATIONS)
        cand_travel = float(np.linalg.norm(cand - start))
        if (res < tol and np.all(cand >= lo - _BAND_TOL) and np.all(cand <= hi + _BAND_TOL)
                and cand_travel < travel - 1e-9):
            settled = travel - cand_travel < _SETTLED_RAD
            theta, travel = cand, cand_travel
            if settled:
                break
            continue
        scale *= 0.5
        if scale < 1.0 / 16.0:
            break
    return theta


def _null_space_step(J: FloatArray, g: FloatArray, held: BoolArray) -> FloatArray:
    """``g`` projected onto the null space of the Jacobian's columns of the joints not held."""
    free = ~held
    Jf = J[:, free]
    d = np.zeros_like(g)
    d[free] = g[free] - np.linalg.pinv(Jf) @ (Jf @ g[free])
    return d
