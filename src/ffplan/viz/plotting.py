"""Shared matplotlib pieces of the figures: Agg figures, PNG files, obstacle outlines, markers."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from functools import partial
from pathlib import Path
from typing import BinaryIO

import numpy as np
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.patches import Polygon
from scipy.spatial import ConvexHull, QhullError

from ffplan._types import FloatArray
from ffplan.collision.obstacles import Obstacle
from ffplan.run.owned import real_dir, write_atomic

TREE_COLORS = {"A": "#1f77b4", "B": "#ff7f0e"}
PATH_COLOR = "#2ca02c"
OBSTACLE_COLOR = "#d62728"
#: line colours of compared runs, in order (the first is the run itself)
RUN_COLORS = ("#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#8c564b")
#: distinct dash styles so that overlaid runs stay readable in grey-scale print
RUN_STYLES = ("-", "--", "-.", ":", (0, (3, 1, 1, 1)))
AXIS_NAMES = ("X", "Y", "Z")


def new_figure(width_in: float = 10.0, height_in: float = 4.0) -> Figure:
    """A figure on the Agg canvas (no pyplot state, no display needed)."""
    fig = Figure(figsize=(width_in, height_in), dpi=110, layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def write_pngs(figures: Mapping[str, Figure], folder: Path) -> list[Path]:
    """Write ``folder/<stem>.png`` for every figure (folder made if missing); their paths.

    Each file is written atomically and never through a link (``ffplan.run.owned``).

    Raises:
        OutputError: the folder or a file is a link or not what it should be, or unwritable.
    """
    real_dir(Path(folder), create=True)
    return [write_atomic(Path(folder) / f"{stem}.png", partial(_save_png, fig))
            for stem, fig in figures.items()]


def _save_png(fig: Figure, fh: BinaryIO) -> None:
    fig.savefig(fh, format="png")


def obstacle_outline(ob: Obstacle, axes: tuple[int, int] = (0, 1)) -> FloatArray | None:
    """Convex outline (K, 2) of an obstacle projected on two world axes, None if unknown."""
    pts = _surface_points(ob)
    if pts is None:
        return None
    world = np.asarray(ob.center)[None, :] + pts @ ob.rotation.T
    plane = world[:, list(axes)]
    try:
        hull = ConvexHull(plane)
    except QhullError:
        return None
    return np.asarray(plane[hull.vertices])


def _surface_points(ob: Obstacle) -> FloatArray | None:
    ring = np.linspace(0.0, 2.0 * np.pi, 48, endpoint=False)
    circle = np.stack([np.cos(ring), np.sin(ring), np.zeros_like(ring)], axis=1)
    if ob.shape == "box" and ob.size is not None:
        half = 0.5 * np.asarray(ob.size, dtype=float)
        signs = np.array(np.meshgrid([-1, 1], [-1, 1], [-1, 1])).reshape(3, -1).T
        return signs * half
    if ob.shape == "sphere" and ob.radius is not None:
        r = float(ob.radius)
        return np.concatenate([r * circle, r * circle[:, [0, 2, 1]], r * circle[:, [2, 0, 1]]])
    if ob.shape in ("cylinder", "capsule") and ob.radius is not None and ob.length is not None:
        r, h = float(ob.radius), 0.5 * float(ob.length)
        rings = [r * circle + [0.0, 0.0, z] for z in (-h, h)]
        if ob.shape == "capsule":
            for z in (-h, h):  # the hemispherical caps
                cap = np.array([0.0, 0.0, z])
                rings += [r * circle[:, [0, 2, 1]] + cap, r * circle[:, [2, 0, 1]] + cap]
        return np.concatenate(rings)
    if ob.shape == "mesh":
        try:
            verts = np.asarray(ob.geometry().vertices(), dtype=float)
        except Exception:  # coal raises various errors for unreadable meshes
            return None
        return verts
    return None


def draw_obstacles(ax: Axes, obstacles: Sequence[Obstacle], axes: tuple[int, int] = (0, 1),
                   label: bool = True) -> None:
    """Red filled outlines of the obstacles on a workspace plot (the paper's red square)."""
    for k, ob in enumerate(obstacles):
        outline = obstacle_outline(ob, axes)
        if outline is None:
            continue
        ax.add_patch(Polygon(outline, closed=True, facecolor=OBSTACLE_COLOR, alpha=0.6,
                             edgecolor=OBSTACLE_COLOR, zorder=3,
                             label="obstacle" if label and k == 0 else None))


def mark_time(ax: Axes, t: float | None, label: str = "$t_{AB}$") -> None:
    """A dashed grey vertical line at a time (the connection point of T_A and T_B)."""
    if t is not None:
        ax.axvline(t, color="0.5", linestyle="--", linewidth=1.0, label=label)


def workspace_labels(ax: Axes, axes: tuple[int, int] = (0, 1)) -> None:
    """Axis labels of a workspace plane, metres, equal aspect."""
    ax.set_xlabel(f"{AXIS_NAMES[axes[0]]} (m)")
    ax.set_ylabel(f"{AXIS_NAMES[axes[1]]} (m)")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(True, alpha=0.3)
