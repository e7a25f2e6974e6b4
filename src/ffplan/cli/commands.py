"""The commands of ``ffplan`` that look at models and runs: info, compose, replay, figures."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from ffplan.cli.support import EXIT_OK, fail, in_scenario


def cmd_info(args: argparse.Namespace) -> int:
    """``ffplan info``: mass properties of a model."""
    from ffplan.dynamics.state import com_in_base
    from ffplan.robot import load_chaser

    if args.gap is not None:
        return _info_gap(args.gap)
    if args.model is None:
        return fail("info: give a model (bundled name or URDF path) or --gap SCENARIO")
    c = load_chaser(args.model, base=args.base, end_effector=args.end_effector,
                    load_visuals=False)
    th = np.zeros(c.n_joints)
    th = np.clip(th, c.lower_limits + 1e-9, c.upper_limits - 1e-9)
    info = {
        "urdf": str(c.urdf_path),
        "base": c.base,
        "joints": c.joint_names,
        "end_effector_frame": c.end_effector_frame,
        "total_mass_kg": c.total_mass,
        "base_mass_kg": c.base_mass,
        "arm_mass_kg": c.total_mass - c.base_mass,
        "base_inertia_kgm2": np.round(c.base_inertia, 6).tolist(),
        "joint_limits": [[float(a), float(b)] for a, b in zip(c.lower_limits, c.upper_limits,
                                                              strict=True)],
        "com_in_base_at_zero_joints_m": np.round(com_in_base(c, th), 6).tolist(),
    }
    print(json.dumps(info, indent=2))
    return EXIT_OK


def _info_gap(path: Path) -> int:
    """``ffplan info --gap SCENARIO``: the straight-path gap and what the straight path meets."""
    from ffplan.optimize.gap import straight_path_report
    from ffplan.scenario import load_scenario
    from ffplan.scenario.problem import load_problem

    scenario = load_scenario(path)
    with in_scenario(scenario.path, scenario.model):
        problem = load_problem(scenario)
    print(json.dumps(straight_path_report(problem), indent=2))
    return EXIT_OK


def cmd_compose(args: argparse.Namespace) -> int:
    """``ffplan compose``."""
    from ffplan.robot.compose import SatelliteBody, compose_chaser

    if args.output.exists() and not args.overwrite:
        return fail(f"{args.output} exists; use --overwrite to replace it")
    default = SatelliteBody()
    size = default.size if args.satellite_size is None else tuple(args.satellite_size)
    mass = default.mass if args.satellite_mass is None else args.satellite_mass
    sat = SatelliteBody(mass=mass, size=(size[0], size[1], size[2]))
    mount_xyz, mount_rpy = None, (0.0, 0.0, 0.0)
    if args.mount is not None:
        mount_xyz = (args.mount[0], args.mount[1], args.mount[2])
        mount_rpy = (args.mount[3], args.mount[4], args.mount[5])
    path = compose_chaser(args.arm, args.output, satellite=sat, mount_xyz=mount_xyz,
                          mount_rpy=mount_rpy)
    print(path)
    return EXIT_OK


def cmd_replay(args: argparse.Namespace) -> int:
    """``ffplan replay``: Meshcat live on 127.0.0.1, or a static HTML page with ``--html``."""
    import webbrowser

    from ffplan.run.owned import check_replaceable, write_atomic
    from ffplan.viz.replay import replay_html, serve_replay
    from ffplan.viz.scene import ReplayOptions

    options = ReplayOptions(trees=args.trees, collision_geometry=args.collision_geometry)
    if args.html is None:
        serve_replay(args.outdir, options, open_browser=args.open)
        return EXIT_OK
    html = args.outdir / "replay.html" if args.html == Path() else args.html
    check_replaceable(html)  # a link or a folder is refused before the page is built
    write_atomic(html, replay_html(args.outdir, options).encode("utf-8"))
    print(html)
    if args.open:
        webbrowser.open(html.resolve().as_uri(), new=2)
    return EXIT_OK


def cmd_figures(args: argparse.Namespace) -> int:
    """``ffplan figures``: the paper's figures of a run as PNG files in OUTDIR/figures/."""
    from ffplan.viz.figures import figure_numbers, paper_figures
    from ffplan.viz.plotting import write_pngs
    from ffplan.viz.run_data import load_run_data

    try:
        numbers = figure_numbers(args.paper_figs)
    except ValueError as err:
        return fail(str(err))
    run = load_run_data(args.outdir)
    compare = [load_run_data(d) for d in args.compare]
    for other in compare:
        if other.chaser.kind is not run.chaser.kind or other.n_joints != run.n_joints:
            return fail(f"--compare {other.outdir}: a {other.chaser.base} run with "
                         f"{other.n_joints} joints cannot be overlaid on {args.outdir} "
                         f"({run.chaser.base}, {run.n_joints} joints)")
    for path in write_pngs(paper_figures(run, compare, numbers), args.outdir / "figures"):
        print(path)
    return EXIT_OK
