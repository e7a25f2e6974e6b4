"""Figs. 16–18 (section 7): one trajectory per satellite mass and inertia, overlaid.

* Fig. 16 — joints 1 and 2 over time (one panel per joint);
* Fig. 17 — the end effector's X and Y over time;
* Fig. 18 — the end-effector path on the XY plane (left), the satellite's orientation (right).

The paper compares the bi-directional RRT plan for the nominal satellite (Table I: m_s = 60 kg,
I_s = 1.875 kg·m²) with 50 % reduced and 50 % increased mass and inertia; its captions name the
cases (m_s)_red, (I_s)_red / m_s, I_s / (m_s)_inc, (I_s)_inc with their values, and so do the
legends here. Reduced, nominal and increased are read against the model file's own satellite.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
from matplotlib.artist import Artist
from matplotlib.figure import Figure

from ffplan.errors import FfplanError
from ffplan.robot.bundled import BUNDLED_MODELS
from ffplan.robot.chaser import ChaserModel, load_chaser
from ffplan.viz.fig_motion import end_effector_figure, joints_figure, path_attitude_figure
from ffplan.viz.plotting import write_pngs
from ffplan.viz.run_data import RunData, load_run_data

#: file stems of the three figures
CASE_FIGURES = ("fig16_joints", "fig17_end_effector", "fig18_path_attitude")
_TITLES = (
    "Fig. 16: positions of the manipulator joints for three satellite masses and inertias",
    "Fig. 17: end-effector position for three satellite masses and inertias",
    "Fig. 18: end-effector path and satellite orientation for three satellite masses "
    "and inertias",
)


def _inertia_value(chaser: ChaserModel) -> float | tuple[float, ...]:
    """The satellite inertia as the paper gives it: I_zz (planar), principal moments (3D).

    That is, the moments about the axes the base turns about.
    """
    moments = np.diag(chaser.base_inertia)[chaser.kind.rotation_axes]
    if moments.size == 1:
        return float(moments[0])
    return tuple(float(x) for x in moments)


def _symbol(name: str, value: float, nominal: float) -> str:
    """``m_s``, ``(m_s)_red`` or ``(m_s)_inc`` (mathtext) as the value compares with nominal."""
    if np.isclose(value, nominal, rtol=1e-9, atol=0.0):
        return f"${name}$"
    return f"$({name})_{{{'red' if value < nominal else 'inc'}}}$"


def _number(value: float | tuple[float, ...]) -> str:
    if isinstance(value, tuple):
        return "[" + ", ".join(f"{v:.4g}" for v in value) + "]"
    return f"{value:.5g}"


def mass_case_label(chaser: ChaserModel, nominal: ChaserModel | None) -> str:
    """Legend label of a satellite, e.g. ``(m_s)_red = 30 kg, (I_s)_red = 0.9375 kg·m²``.

    Args:
        chaser: the run's model (mass and inertia overrides applied).
        nominal: the same model as its file gives it; None when unknown (plain m_s, I_s).
    """
    mass, inertia = chaser.base_mass, _inertia_value(chaser)
    mass0, trace0 = mass, float(np.sum(inertia))
    if nominal is not None:
        mass0, trace0 = nominal.base_mass, float(np.sum(_inertia_value(nominal)))
    return (f"{_symbol('m_s', mass, mass0)} = {mass:.5g} kg, "
            f"{_symbol('I_s', float(np.sum(inertia)), trace0)} = {_number(inertia)} kg·m²")


def _nominal_chaser(run: RunData) -> ChaserModel | None:
    """The run's model without its satellite overrides, None if it cannot be loaded.

    A run directory keeps the model it planned with (overrides applied) and names its source
    in summary.json (``model_source``); older run directories name the source in scenario.toml.
    Only a bundled model is loaded from that record: a URDF path there lies outside the run
    directory, which figures never read from.
    """
    source = run.summary.model_source
    name = source.model if source is not None else None
    if name is not None and name not in BUNDLED_MODELS:
        return None
    try:
        return load_chaser(name or run.scenario.model, base=run.chaser.kind,
                           end_effector=run.chaser.end_effector_frame, load_visuals=False)
    except FfplanError:
        return None


def mass_case_figures(runs: Sequence[RunData]) -> dict[str, Figure]:
    """Figs. 16–18 for runs of one scenario that differ in the satellite's mass and inertia.

    The runs are drawn in order of increasing satellite mass (then inertia), as the paper
    lists the cases: reduced, nominal, increased.

    Args:
        runs: one run per case (any number; the paper has three).
    """
    if not runs:
        raise ValueError("mass_case_figures needs at least one run")
    nominal = _nominal_chaser(runs[0])
    ordered = sorted(runs, key=lambda r: (r.chaser.base_mass,
                                          float(np.trace(r.chaser.base_inertia))))
    labels = [mass_case_label(r.chaser, nominal) for r in ordered]
    makers = (joints_figure, end_effector_figure, path_attitude_figure)
    figs = {}
    for stem, make, title in zip(CASE_FIGURES, makers, _TITLES, strict=True):
        fig = make(ordered, labels=labels, title=title, same_system=False)
        _case_legend(fig, labels)
        figs[stem] = fig
    return figs


def _case_legend(fig: Figure, labels: Sequence[str]) -> None:
    """One legend of the cases under the panels, as the paper has it; marks stay in the axes."""
    cases: dict[str, Artist] = {}
    for ax in fig.axes:
        handles, names = ax.get_legend_handles_labels()
        for handle, name in zip(handles, names, strict=True):
            if name in labels:
                cases.setdefault(name, handle)
        legend = ax.get_legend()
        if legend is None:
            continue
        legend.remove()
        marks = [(h, n) for h, n in zip(handles, names, strict=True) if n not in labels]
        if marks:
            ax.legend([h for h, _ in marks], [n for _, n in marks], fontsize="small")
    names = [name for name in labels if name in cases]
    fig.legend([cases[n] for n in names], names, loc="outside lower center",
               ncol=min(len(names), 3), fontsize="small")


def write_case_figures(run_dirs: Sequence[Path], outdir: Path) -> list[Path]:
    """Write Figs. 16–18 of run directories as ``outdir/fig16_joints.png`` etc.; their paths.

    Raises:
        OutputError: a run directory cannot be read, or a PNG not written (``write_pngs``).
    """
    return write_pngs(mass_case_figures([load_run_data(d) for d in run_dirs]), Path(outdir))
