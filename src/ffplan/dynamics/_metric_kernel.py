"""Eq. 21 and its embedding for a planar chaser, compiled (the planner calls them per round).

What :meth:`ffplan.dynamics.system.FreeFloatingSystem.distance` and ``embed`` compute with
NumPy, for states [θ (n), v, ψ] under weights with ζ1 = ζ2 = 0 (the paper's): the same
operations in the same order, so the same bits (the squared joint gap summed over n ≤ 2
terms, where any order gives the same sum; ψ's gap wrapped with round-half-to-even, NumPy's
``round``). The planner's per-call NumPy overhead was most of their time.
"""

from __future__ import annotations

import math

import numpy as np

from ffplan._jit import cached_njit

_TWO_PI = 2.0 * np.pi


@cached_njit(boundscheck=False, error_model="numpy")
def distances_to_goals(cand, goals, n, z3, z4, out):
    """Eq. 21 between candidates (B, k, dim) and each row's goal (B, dim), into ``out`` (B, k).

    ψ is the last coordinate; the terms of ζ1 and ζ2 are zero.
    """
    psi = cand.shape[2] - 1
    for b in range(cand.shape[0]):
        for j in range(cand.shape[1]):
            sq = 0.0
            for i in range(n):
                d = cand[b, j, i] - goals[b, i]
                sq += d * d
            total = z4 * math.sqrt(sq)
            if z3 != 0.0:
                delta = cand[b, j, psi] - goals[b, psi]
                total = total + z3 * abs(delta - _TWO_PI * np.rint(delta / _TWO_PI))
            out[b, j] = total


@cached_njit(boundscheck=False, error_model="numpy")
def embed(s, n, z3, z4, out):
    """The embedding [ζ4·θ, ζ3·(cos ψ, sin ψ)] (without the ψ pair when ζ3 = 0) of states."""
    psi = s.shape[1] - 1
    for b in range(s.shape[0]):
        for i in range(n):
            out[b, i] = z4 * s[b, i]
        if z3 != 0.0:
            out[b, n] = z3 * math.cos(s[b, psi])
            out[b, n + 1] = z3 * math.sin(s[b, psi])
