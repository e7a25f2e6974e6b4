"""``ffplan figures``: the paper's figures of a run directory."""

from __future__ import annotations

import json

import numpy as np
import pytest
from PIL import Image

from ffplan.cli import main
from ffplan.run.plan import plan
from ffplan.run.rundir import write_run
from ffplan.scenario import load_scenario
from ffplan.viz.fig_motion import zoom_windows
from ffplan.viz.figures import figure_numbers, paper_figures
from ffplan.viz.run_data import load_run_data

PLANAR_FIGURES = [
    "fig03_tree_a_joints", "fig04_tree_a_end_effector", "fig05_tree_b_joints",
    "fig06_tree_b_end_effector", "fig07_joints", "fig08_end_effector", "fig09_path_attitude",
    "fig10_snapshots", "fig11_joint_velocities", "fig12_torques", "fig13_torques_zoom",
]


def _has_content(path) -> None:
    assert path.stat().st_size > 10_000
    img = np.asarray(Image.open(path).convert("L"), dtype=float)
    assert img.shape[0] > 300 and img.shape[1] > 300
    assert img.std() > 10.0  # not a blank canvas
    assert (img < 128).mean() > 0.005  # lines, labels and ticks


@pytest.mark.slow
def test_cli_writes_the_planar_figures(planar_run, capsys):
    assert main(["figures", str(planar_run)]) == 0
    printed = capsys.readouterr().out.split()
    names = sorted(p.stem for p in (planar_run / "figures").glob("*.png"))
    assert names == PLANAR_FIGURES
    assert len(printed) == len(PLANAR_FIGURES)
    for name in names:
        _has_content(planar_run / "figures" / f"{name}.png")
    assert not list((planar_run / "figures").glob(".*"))  # no temporary files left


@pytest.mark.slow
def test_figures_have_units_legends_and_the_connection(planar_run):
    run = load_run_data(planar_run)
    figs = paper_figures(run)
    joints = figs["fig07_joints"].axes
    assert [ax.get_ylabel() for ax in joints] == [r"$\theta_{1}$ (rad)", r"$\theta_{2}$ (rad)"]
    assert all(ax.get_xlabel() == "t (s)" for ax in joints)
    assert figs["fig12_torques"].axes[0].get_legend() is not None
    assert "N" in figs["fig12_torques"].axes[0].get_ylabel()
    # the connection time t_AB is marked where the paper marks it
    t_ab = json.loads((planar_run / "summary.json").read_text())["t_connect_s"]
    assert run.t_connect == pytest.approx(t_ab)
    zoom = figs["fig13_torques_zoom"].axes
    assert len(zoom) == 2
    lo, hi = zoom[1].get_xlim()
    assert lo <= t_ab <= hi and hi - lo == pytest.approx(1.0)
    assert any(ln.get_label() == "$t_{AB}$" for ln in zoom[1].lines)
    # joint limits as dashed red lines in the joint-space trees
    limits = [ln for ln in figs["fig03_tree_a_joints"].axes[0].lines if ln.get_color() == "red"]
    assert len(limits) == 4


@pytest.mark.slow
def test_compare_overlays_other_runs(planar_run, capsys):
    run = load_run_data(planar_run)
    figs = paper_figures(run, [run])
    labels = [ln.get_label() for ln in figs["fig07_joints"].axes[0].lines]
    assert sum(lab.startswith("bi-directional RRT") for lab in labels) == 2


def test_zoom_windows_stay_inside_the_motion(planar_run):
    run = load_run_data(planar_run)
    for _, lo, hi in zoom_windows(run):
        assert run.t[0] <= lo < hi <= run.t[-1]


@pytest.mark.slow
def test_one_tree_planner(planar_run, tmp_path, capsys):
    scenario = load_scenario(planar_run / "scenario.toml").with_overrides(
        algorithm="rrt", n_vertices=300, rrt_n_vertices=300)
    outdir = write_run(plan(scenario, n_threads=1), tmp_path / "rrt")
    run = load_run_data(outdir)
    assert len(run.trees) == 1 and run.t_connect is None
    figs = paper_figures(run)
    assert "fig03_tree_a_joints" in figs and "fig05_tree_b_joints" not in figs
    assert len(figs["fig13_torques_zoom"].axes) == 1  # no connection to zoom on
    # Figs. 7-9 overlay the bi-directional run on the one-tree run
    assert main(["figures", str(outdir), "--compare", str(planar_run)]) == 0
    labels = [ln.get_label() for ln in paper_figures(run, [load_run_data(planar_run)])[
        "fig09_path_attitude"].axes[1].lines]
    assert "RRT (one tree)" in labels and "bi-directional RRT" in labels


@pytest.mark.slow
def test_free_flyer_subset(ur5_run, tmp_path):
    run = load_run_data(ur5_run)
    figs = paper_figures(run)
    assert "fig03_tree_a_joints" not in figs and "fig05_tree_b_joints" not in figs
    for name in ("fig04_tree_a_end_effector", "fig07_joints", "fig08_end_effector",
                 "fig09_path_attitude", "fig10_snapshots", "fig12_torques",
                 "fig13_torques_zoom"):
        assert name in figs
    assert len(figs["fig07_joints"].axes) == 6
    assert len(figs["fig08_end_effector"].axes) == 3  # X, Y, Z
    assert len(figs["fig04_tree_a_end_effector"].axes) == 2  # XY and XZ projections
    for name in ("fig09_path_attitude", "fig10_snapshots"):
        path = tmp_path / f"{name}.png"
        figs[name].savefig(path)
        _has_content(path)


@pytest.mark.parametrize("make", ["missing", "empty", "file"])
def test_bad_outdir_is_one_line_exit_2(make, tmp_path, capsys):
    target = tmp_path / "x"
    if make == "empty":
        target.mkdir()
    elif make == "file":
        target.write_text("not a run")
    assert main(["figures", str(target)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("ffplan: error:") and str(target) in err[0]
    assert not (target / "figures").exists()


# Figs. 16–18 (section 7): the three satellite masses and inertias of Table V

PAPER_LEGEND = [  # the paper's captions of Figs. 16–18: (i), (ii), (iii)
    "$(m_s)_{red}$ = 30 kg, $(I_s)_{red}$ = 0.9375 kg·m²",
    "$m_s$ = 60 kg, $I_s$ = 1.875 kg·m²",
    "$(m_s)_{inc}$ = 90 kg, $(I_s)_{inc}$ = 2.8125 kg·m²",
]
CASE_STEMS = ["fig16_joints", "fig17_end_effector", "fig18_path_attitude"]


def _differ(a: np.ndarray, b: np.ndarray) -> bool:
    return a.shape != b.shape or not np.allclose(a, b)


def _case_lines(ax) -> list:
    return [ln for ln in ax.lines if ln.get_label() in PAPER_LEGEND]


@pytest.mark.slow
def test_mass_cases_one_curve_each_in_the_papers_order_and_legend(mass_runs):
    given = [load_run_data(mass_runs[s]) for s in (1.5, 0.5, 1.0)]  # not in the paper's order
    by_scale = {s: load_run_data(mass_runs[s]) for s in (0.5, 1.0, 1.5)}
    figs = paper_figures(given[0], given[1:], numbers=[16, 17, 18])
    assert list(figs) == CASE_STEMS
    for fig in figs.values():
        assert len(fig.legends) == 1  # one legend of the three cases, under the panels
        assert [t.get_text() for t in fig.legends[0].get_texts()] == PAPER_LEGEND
        for ax in fig.axes:  # the axes legends keep only the marks (target, goal, obstacle)
            if ax.get_legend() is not None:
                texts = [t.get_text() for t in ax.get_legend().get_texts()]
                assert texts and not set(texts) & set(PAPER_LEGEND)
            assert "$t_{AB}$" not in [ln.get_label() for ln in ax.lines]  # differs per case

    joints = figs["fig16_joints"].axes
    assert [ax.get_ylabel() for ax in joints] == [r"$\theta_{1}$ (rad)", r"$\theta_{2}$ (rad)"]
    for j, ax in enumerate(joints):
        lines = _case_lines(ax)
        assert len(lines) == 3 == len(ax.lines)  # no goal line: the goal joints differ too
        assert len({ln.get_color() for ln in lines}) == 3
        for ln, scale in zip(lines, (0.5, 1.0, 1.5), strict=True):
            assert np.array_equal(ln.get_ydata(), by_scale[scale].theta[:, j])
        ys = [np.asarray(ln.get_ydata()) for ln in lines]
        assert _differ(ys[0], ys[1]) and _differ(ys[1], ys[2]) and _differ(ys[0], ys[2])

    for a, ax in enumerate(figs["fig17_end_effector"].axes):
        lines = _case_lines(ax)
        assert len(lines) == 3
        for ln, scale in zip(lines, (0.5, 1.0, 1.5), strict=True):
            assert np.array_equal(ln.get_ydata(), by_scale[scale].ee_position[:, a])
        assert "target" in [ln.get_label() for ln in ax.lines]

    path, attitude = figs["fig18_path_attitude"].axes
    assert len(_case_lines(path)) == 3 and len(path.patches) == 1  # the paper's obstacle
    assert path.get_xlabel() == "X (m)" and path.get_ylabel() == "Y (m)"
    lines = _case_lines(attitude)
    assert len(lines) == 3 and "goal" in [ln.get_label() for ln in attitude.lines]
    for ln, scale in zip(lines, (0.5, 1.0, 1.5), strict=True):
        assert np.allclose(ln.get_ydata(), np.rad2deg(by_scale[scale].att))


@pytest.mark.slow
def test_cli_paper_figs_16_18_with_compare(mass_runs, capsys):
    args = ["figures", str(mass_runs[1.0]), "--compare", str(mass_runs[0.5]),
            str(mass_runs[1.5]), "--paper-figs", "16-18"]
    assert main(args) == 0
    printed = [p.rsplit("/", 1)[-1] for p in capsys.readouterr().out.split()]
    assert printed == [f"{stem}.png" for stem in CASE_STEMS]
    written = sorted(p.stem for p in (mass_runs[1.0] / "figures").glob("*.png"))
    assert written == CASE_STEMS  # only the figures asked for
    for stem in written:
        _has_content(mass_runs[1.0] / "figures" / f"{stem}.png")


@pytest.mark.parametrize(("text", "numbers"), [
    ("16-18", [16, 17, 18]), ("7,9", [7, 9]), (" 9, 7 ,8", [7, 8, 9]),
    ("3-13,16-18", [*range(3, 14), 16, 17, 18]), ("17", [17]),
])
def test_figure_numbers(text, numbers):
    assert figure_numbers(text) == numbers


@pytest.mark.parametrize(("text", "message"), [
    ("14-15", "ffplan campaign"), ("16-21", "no Fig. 21"), ("18-16", "empty"),
    ("x", "expected numbers"), ("2", "no Fig. 2"),
])
def test_bad_figure_numbers(text, message, tmp_path, capsys):
    with pytest.raises(ValueError, match=message):
        figure_numbers(text)
    assert main(["figures", str(tmp_path), "--paper-figs", text]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("ffplan: error: --paper-figs")


def test_one_figure_only(planar_run):
    figs = paper_figures(load_run_data(planar_run), numbers=[7])
    assert list(figs) == ["fig07_joints"]
