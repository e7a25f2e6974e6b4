"""The commands of ``ffplan``: ``cmd_<name>(args) -> exit code``, one per subcommand.

Each imports what it runs when it runs (a fast ``ffplan --help``), before it writes anything,
under :func:`~ffplan.cli.support.loading`: a Ctrl-C or SIGTERM while the libraries load
ends the process in one line.
"""

from __future__ import annotations

import argparse
import json
import signal
import sys
import time
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ffplan.cli.support import (
    EXIT_INTERRUPTED,
    EXIT_MISSED,
    EXIT_OK,
    fail,
    in_scenario,
    loading,
)
from ffplan.errors import OptionError
from ffplan.planning.registry import traits

if TYPE_CHECKING:
    from ffplan.run.plan import PlanOutcome
    from ffplan.scenario import Scenario


def cmd_plan(args: argparse.Namespace) -> int:
    """``ffplan plan``: the output location is checked and reserved before planning."""
    with loading():
        from ffplan.run.outdir import reserve_outdir
        from ffplan.run.rundir import write_run
        from ffplan.scenario import load_scenario
        from ffplan.scenario.fields import short
        from ffplan.scenario.preflight import preflight

    scenario = load_scenario(args.scenario)
    for flag, key, value in (("--seed", "seed", args.seed),
                             ("--n-vertices", "n_vertices", args.n_vertices),
                             ("--planner", "algorithm", args.planner)):
        try:  # the same checks as the scenario's [planner] key
            scenario = scenario.with_overrides(**{key: value})
        except OptionError as err:
            return fail(f"{flag} {err.message}")
    with in_scenario(scenario.path, scenario.model):
        est = preflight(scenario)
    outdir = args.outdir or Path("runs") / f"{args.scenario.stem}-{time.strftime('%Y%m%d-%H%M%S')}"
    try:
        location = reserve_outdir(outdir, args.overwrite)
    except OSError as err:  # a name longer than the file system allows, ...
        return fail(f"-o {short(str(outdir))}: {err.strerror or err}")
    try:
        with in_scenario(scenario.path, scenario.model):
            outcome = _plan_with_progress(scenario, est.text(), args.quiet, args.threads)
        write_run(outcome, outdir, location=location)
    except BaseException:
        location.abandon()
        raise
    s = outcome.summary
    if not args.quiet:
        if s.d_ab is None and s.steering is not None:  # a steered path, no trees
            seed = s.steering.seed
            how = (f"seed={seed or 'none'} "
                   f"gap={s.straight_path_gap_deg:.3g} deg")
        else:
            d_ab = "n/a" if s.d_ab is None else f"{s.d_ab:.5g}"
            how = f"d_AB={d_ab} n_AB={s.n_ab}"
        print(f"{outdir}: success={s.success} {how} "
              f"ee_error={s.final_end_effector_error_m:.4g} m "
              f"attitude_error={s.final_base_attitude_error_deg:.4g} deg "
              f"planning={s.planning_time_s:.1f} s total={s.total_time_s:.1f} s")
        if s.reason:
            print(f"reason: {s.reason}")
    return EXIT_OK if s.success else EXIT_MISSED


def _plan_with_progress(scenario: Scenario, estimate: str, quiet: bool,
                        n_threads: int | None) -> PlanOutcome:
    from ffplan.run.plan import plan

    bar = None
    progress = None
    if not quiet and sys.stderr.isatty() and traits(scenario.planner.algorithm).progress:
        from tqdm import tqdm

        bar = tqdm(total=2 * scenario.planner.n_vertices, unit="vtx",
                   desc=f"growing trees ({estimate})", file=sys.stderr, dynamic_ncols=True)

        def progress(done: int, total: int, d_ab: float) -> None:
            bar.n = min(done, total)
            bar.set_postfix_str(f"d_AB={d_ab:.4g}", refresh=False)
            bar.refresh()

    try:
        return plan(scenario, progress=progress, n_threads=n_threads)
    finally:
        if bar is not None:
            bar.close()


def cmd_verify(args: argparse.Namespace) -> int:
    """``ffplan verify``."""
    with loading():
        from ffplan.run.verify import verify_run

    if not (args.outdir / "summary.json").is_file():
        return fail(f"{args.outdir} is not a run directory (no summary.json)")
    result = verify_run(args.outdir, forward=not args.no_forward)
    for key, value in result.report.items():
        print(f"{key}: {value}")
    print("verified: within tolerance" if result.ok else "NOT within tolerance")
    return EXIT_OK if result.ok else EXIT_MISSED


def cmd_campaign(args: argparse.Namespace) -> int:
    """``ffplan campaign``: exit 0 all finished, 1 some raised, 130 Ctrl-C, 143 SIGTERM."""
    with loading():
        from ffplan.campaign import load_campaign, run_campaign

    if args.workers is not None and args.workers < 1:
        return fail(f"--workers must be ≥ 1, got {args.workers}")
    spec = load_campaign(args.campaign)
    res = run_campaign(spec, args.outdir, workers=args.workers, scheduler=args.scheduler,
                       progress=False if args.quiet else None, ompl_log=args.ompl_log)
    if res.interrupted:
        print(f"ffplan: interrupted; {res.finished} of {res.total} runs are in "
              f"{args.outdir / 'runs'} (run again to resume)", file=sys.stderr)
        return 128 + signal.SIGTERM if getattr(args, "sigterm", None) else EXIT_INTERRUPTED
    if not args.quiet:
        print(f"{args.outdir}: {res.finished} of {res.total} runs finished ({res.skipped} "
              f"earlier, {res.completed} now, {len(res.failed)} failed) in {res.wall_s:.0f} s; "
              f"report: {args.outdir / 'report.html'} ({args.outdir / 'report.md'})")
    return EXIT_OK if not res.failed else EXIT_MISSED


def cmd_info(args: argparse.Namespace) -> int:
    """``ffplan info``: mass properties of a model."""
    with loading():
        from ffplan.dynamics.state import com_in_base
        from ffplan.robot import load_chaser

    if args.gap is not None:
        return _info_gap(args.gap)
    if args.model is None:
        return fail("info: give a model (bundled name or URDF path) or --gap SCENARIO")
    if str(args.model).endswith(".toml"):
        return fail(f"info: {args.model} is a scenario file; give a model (bundled name or "
                    "URDF path), or --gap SCENARIO for a scenario")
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
    with loading():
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
    with loading():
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

    with loading():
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
    with loading():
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
