"""Figs 14–15 of the paper from a campaign's bi-RRT runs (matplotlib, Agg, no pyplot state).

* fig14.png — left: n_AB against d_AB; right: attitude error against end-effector error.
* fig15.png — end-effector error (left) and attitude error (right) against d_AB.

One colour per n_vertices. When the runs carry uncorrected errors (before the exact-arrival
correction), those are drawn as hollow markers beside the corrected ones.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from ffplan.viz.plotting import write_pngs

_COLORS = ("#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2")
_EE, _ATT = "final_end_effector_error_m", "final_base_attitude_error_deg"
_UEE, _UATT = "uncorrected_end_effector_error_m", "uncorrected_base_attitude_error_deg"

Point = dict[str, float]


def _figure() -> Figure:
    fig = Figure(figsize=(10.0, 4.0), dpi=110, layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def _groups(points: Sequence[Point]) -> list[tuple[str, list[Point], str]]:
    sizes = sorted({int(p.get("n_vertices", 0)) for p in points})
    return [(f"n_ver = {n:,}", [p for p in points if int(p.get("n_vertices", 0)) == n],
             _COLORS[i % len(_COLORS)]) for i, n in enumerate(sizes)]


def _log_if_wide(values: list[float]) -> bool:
    """Log axis when positive values span more than two decades."""
    pos = [v for v in values if v > 0.0]
    return len(pos) == len(values) and len(pos) > 1 and max(pos) > 100.0 * min(pos)


def _scatter(ax: Axes, points: Sequence[Point], groups: list[tuple[str, list[Point], str]],
             x: str, y: str, ux: str | None = None, uy: str | None = None) -> None:
    uncorrected = ux is not None or uy is not None
    differs = uncorrected and any(
        abs(p.get(ux or x, p.get(x, 0.0)) - p.get(x, 0.0)) > 1e-12
        or abs(p.get(uy or y, p.get(y, 0.0)) - p.get(y, 0.0)) > 1e-12 for p in points)
    all_x: list[float] = []
    all_y: list[float] = []
    for label, pts, color in groups:
        xs = [p[x] for p in pts if x in p and y in p]
        ys = [p[y] for p in pts if x in p and y in p]
        ax.scatter(xs, ys, color=color, s=22, label=label)
        all_x += xs
        all_y += ys
        if differs:
            kx, ky = ux or x, uy or y
            uxs = [p[kx] for p in pts if kx in p and ky in p]
            uys = [p[ky] for p in pts if kx in p and ky in p]
            ax.scatter(uxs, uys, facecolors="none", edgecolors=color, s=22,
                       label=f"{label}, uncorrected")
            all_x += uxs
            all_y += uys
    if _log_if_wide(all_x):
        ax.set_xscale("log")
    if _log_if_wide(all_y):
        ax.set_yscale("log")
    ax.grid(True, color="0.9")


def write_campaign_figures(points: Sequence[Point], outdir: Path) -> list[Path]:
    """Write fig14.png and fig15.png into ``outdir``; returns their paths.

    Args:
        points: one dict per bi-RRT run with n_vertices, d_ab, n_ab and the final errors
            (``final_end_effector_error_m``, ``final_base_attitude_error_deg``; optionally the
            ``uncorrected_…`` ones).
        outdir: folder for the PNG files (created).

    Raises:
        OutputError: the folder or a file is a link or not what it should be, or unwritable.
    """
    groups = _groups(points)

    fig = _figure()
    left, right = fig.subplots(1, 2)
    _scatter(left, points, groups, "d_ab", "n_ab")
    left.set_xlabel("d_AB (eq. 21)")
    left.set_ylabel("n_AB (vertices)")
    _scatter(right, points, groups, _EE, _ATT, _UEE, _UATT)
    right.set_xlabel("end-effector position error (m)")
    right.set_ylabel("chaser satellite orientation error (°)")
    right.legend(fontsize="small")
    fig14 = fig

    fig = _figure()
    left, right = fig.subplots(1, 2)
    _scatter(left, points, groups, "d_ab", _EE, None, _UEE)
    left.set_xlabel("d_AB (eq. 21)")
    left.set_ylabel("end-effector position error (m)")
    _scatter(right, points, groups, "d_ab", _ATT, None, _UATT)
    right.set_xlabel("d_AB (eq. 21)")
    right.set_ylabel("chaser satellite orientation error (°)")
    right.legend(fontsize="small")
    return write_pngs({"fig14": fig14, "fig15": fig}, Path(outdir))
