"""The paper's figures for run directories, as matplotlib Figures.

Figs. 3–13 (section 5) draw one run (Figs. 7–9 overlay other planners' runs); Figs. 16–18
(section 7) overlay runs of the same scenario with other satellite masses and inertias. Figs.
14–15 summarise many runs and come from a campaign (``ffplan.viz.campaign_figures``). Figs.
19–20 are not the paper's: a capture run's end effector against the moving grasp frame
(``ffplan.viz.fig_capture``); other runs have none.
"""

from __future__ import annotations

from collections.abc import Callable, Collection, Sequence
from functools import partial

from matplotlib.figure import Figure

from ffplan.viz.fig_capture import (
    capture_position_figure,
    capture_relative_figure,
    relative_motion,
)
from ffplan.viz.fig_cases import CASE_FIGURES, mass_case_figures
from ffplan.viz.fig_motion import (
    end_effector_figure,
    joints_figure,
    path_attitude_figure,
    torque_zoom_figure,
    torques_figure,
    velocities_figure,
)
from ffplan.viz.fig_snapshots import snapshots_figure
from ffplan.viz.fig_trees import end_effector_space_figure, joint_space_figure
from ffplan.viz.run_data import RunData

#: figures of a capture run (``[target]``): the end effector against the grasp frame
CAPTURE_NUMBERS = (19, 20)
#: figures of one run (``ffplan figures`` without ``--paper-figs``; 19–20 for a capture run)
RUN_FIGURES = (*range(3, 14), *CAPTURE_NUMBERS)
#: figures of runs with other satellite masses and inertias
CASE_NUMBERS = (16, 17, 18)
_CAMPAIGN_NUMBERS = (14, 15)


def figure_numbers(text: str) -> list[int]:
    """Figure numbers of a ``--paper-figs`` value: ``16-18``, ``7,9``, ``3-13,16-18``, ``19-20``.

    Raises:
        ValueError: malformed, or a number that ``ffplan figures`` does not draw.
    """
    numbers: list[int] = []
    for part in text.replace(" ", "").split(","):
        lo, sep, hi = part.partition("-")
        try:
            first, last = int(lo), int(hi if sep else lo)
        except ValueError:
            raise ValueError(f"--paper-figs {text!r}: expected numbers and ranges such as "
                             "'16-18' or '7,9'") from None
        numbers += [n for n in range(first, last + 1) if n not in numbers]
    if not numbers:
        raise ValueError(f"--paper-figs {text!r}: an empty range")
    campaign = [n for n in numbers if n in _CAMPAIGN_NUMBERS]
    if campaign:
        raise ValueError(f"--paper-figs: Figs. 14-15 summarise many runs: 'ffplan campaign' "
                         f"draws them (DIR/figures/); asked for {campaign}")
    unknown = [n for n in numbers if n not in RUN_FIGURES + CASE_NUMBERS]
    if unknown:
        raise ValueError(f"--paper-figs: no Fig. {', '.join(map(str, unknown))}; valid: 3-13 "
                         "(one run), 16-18 (runs with other satellite masses), 19-20 (a "
                         "capture run)")
    return sorted(numbers)


def paper_figures(run: RunData, compare: Sequence[RunData] = (),
                  numbers: Collection[int] = RUN_FIGURES) -> dict[str, Figure]:
    """The paper's figures for a run, keyed by file stem (``fig03_tree_a_joints``, ...).

    Planar runs get all of Figs. 3–13. 3D runs get the end-effector-space trees (XY and XZ),
    joints, end effector, path and attitude (ZYX), snapshots, joint rates and torques; the
    joint-space tree plots (Figs. 3, 5) need a 2-joint arm. Runs without trees (APF, or no
    trees.npz) skip Figs. 3–6. Capture runs (``[target]``) also get Figs. 19–20, the end
    effector against the grasp frame; other runs skip them.

    Args:
        run: the run to draw.
        compare: other runs of the same scenario: overlaid on Figs. 7–9 (e.g. rrt, apf), and
            the other cases of Figs. 16–18 (other satellite masses and inertias).
        numbers: which figures (see ``figure_numbers``); default Figs. 3–13 and 19–20.
    """
    runs = [run, *compare]
    builders: dict[str, tuple[int, Callable[[], Figure]]] = {}
    trees = () if run.summary.d_ab is None else run.trees  # no trees (APF stores a path)
    for which, name in enumerate("ab"[: len(trees)]):
        if which >= len(run.pair) or run.pair[which] < 0:
            continue
        number = 3 + 2 * which
        if run.n_joints == 2:
            builders[f"fig{number:02d}_tree_{name}_joints"] = (
                number, partial(joint_space_figure, run, which))
        builders[f"fig{number + 1:02d}_tree_{name}_end_effector"] = (
            number + 1, partial(end_effector_space_figure, run, which))
    builders.update({
        "fig07_joints": (7, lambda: joints_figure(runs)),
        "fig08_end_effector": (8, lambda: end_effector_figure(runs)),
        "fig09_path_attitude": (9, lambda: path_attitude_figure(runs)),
        "fig10_snapshots": (10, lambda: snapshots_figure(run)),
        "fig11_joint_velocities": (11, lambda: velocities_figure(run)),
        "fig12_torques": (12, lambda: torques_figure(run)),
        "fig13_torques_zoom": (13, lambda: torque_zoom_figure(run)),
    })
    capture = run.capture
    if capture is not None and any(n in numbers for n in CAPTURE_NUMBERS):
        rel = relative_motion(run, capture)
        builders.update({
            "fig19_capture_end_effector": (19, lambda: capture_position_figure(run, rel)),
            "fig20_capture_relative": (20, lambda: capture_relative_figure(run, rel, capture)),
        })
    figs = {stem: make() for stem, (n, make) in builders.items() if n in numbers}
    if any(n in numbers for n in CASE_NUMBERS):
        cases = mass_case_figures(runs)
        figs.update({stem: cases[stem] for stem, n in zip(CASE_FIGURES, CASE_NUMBERS, strict=True)
                     if n in numbers})
    return dict(sorted(figs.items()))
