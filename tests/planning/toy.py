"""A 2-D double integrator with a box obstacle: a toy system in the planner's roles."""

from __future__ import annotations

import numpy as np

from ffplan.planning.planner import Solution, TreeRecord
from ffplan.planning.roles import EmbeddingSpec

#: start and goal states of the toy planning tests: positions (x, y), at rest
START = np.array([0.1, 0.5, 0.0, 0.0])
GOAL = np.array([0.9, 0.5, 0.0, 0.0])


class DoubleIntegrator:
    """State [x, y, vx, vy]; controls ±a per axis for half the step, then damping."""

    dim = 4
    control_dim = 2
    embedding = EmbeddingSpec()  # one group: the NumPy search with the Euclidean bound

    def __init__(self, obstacle=((0.4, 0.6), (0.2, 0.8)), dt=0.05, steps=4, accel=1.0):
        self.obstacle = np.asarray(obstacle, dtype=float)  # [[xmin, xmax], [ymin, ymax]]
        self.dt, self.steps, self.accel = dt, steps, accel
        idx = np.arange(4)[:, None]
        self.signs = 1.0 - 2.0 * ((idx >> np.array([1, 0])) & 1)

    @property
    def n_controls(self) -> int:
        return 4

    def draw_controls(self, rng, count):
        return np.broadcast_to(self.signs, (count, 4, 2))

    def sample(self, rng, count):
        out = np.zeros((count, 4))
        out[:, :2] = rng.uniform(0.0, 1.0, size=(count, 2))
        return out

    def distance(self, a, b):
        return np.linalg.norm(a[..., :2] - b[..., :2], axis=-1)

    def embed(self, s):
        return s[..., :2]

    def _steps(self, states, direction, controls):
        """Every step's states (steps, M, 4) from states (M, 4), one control (M, 2) each."""
        s = np.array(states, dtype=float)
        h = np.asarray(direction, dtype=float)[:, None] * self.dt
        out = []
        for i in range(self.steps):
            acc = controls * self.accel if i < self.steps // 2 else -5.0 * s[:, 2:] * np.sign(h)
            s[:, 2:] += h * acc
            s[:, :2] += h * s[:, 2:]
            out.append(s.copy())
        return np.stack(out)

    def propagate(self, states, direction, controls):
        B, k = controls.shape[:2]
        s = self._steps(np.repeat(states, k, axis=0), np.repeat(direction, k),
                        controls.reshape(-1, 2))[-1]
        return s.reshape(B, k, 4), np.asarray(controls)

    @property
    def record_step_s(self):
        return self.dt

    def record(self, states, direction, controls):
        return self._steps(states, direction, controls).transpose(1, 0, 2)

    def is_valid(self, s):
        s = np.atleast_2d(s)
        inside = np.all((s[:, :2] >= 0.0) & (s[:, :2] <= 1.0), axis=1)
        (x0, x1), (y0, y1) = self.obstacle
        hit = (s[:, 0] > x0) & (s[:, 0] < x1) & (s[:, 1] > y0) & (s[:, 1] < y1)
        return inside & ~hit


def trees(solution: Solution) -> TreeRecord:
    """The tree record of a tree planner's solution (it must have one)."""
    record = solution.record(TreeRecord)
    assert record is not None, "the solution holds no trees"
    return record
