"""Command line: ``ffplan plan | verify | info | compose`` (DESIGN.md's contract)."""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

from ffplan.errors import FfplanError

EXIT_OK, EXIT_MISSED, EXIT_BAD_INPUT, EXIT_INTERRUPTED = 0, 1, 2, 130


def _parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="ffplan", description=__doc__)
    sub = ap.add_subparsers(dest="command", required=True)
    p = sub.add_parser("plan", help="plan a scenario and write a run directory")
    p.add_argument("scenario", type=Path)
    p.add_argument("-o", "--outdir", type=Path, default=None)
    p.add_argument("--seed", type=int, default=None)
    p.add_argument("--n-vertices", type=int, default=None)
    p.add_argument("--planner", choices=["birrt", "rrt"], default=None)
    p.add_argument("--overwrite", action="store_true", help="replace an existing OUTDIR")
    p.add_argument("--quiet", action="store_true", help="no progress bar, no summary")
    v = sub.add_parser("verify", help="re-simulate a run directory and print its errors")
    v.add_argument("outdir", type=Path)
    v.add_argument("--no-forward", action="store_true", help="skip the torque simulation")
    i = sub.add_parser("info", help="load a model and print its mass properties")
    i.add_argument("model", help="bundled model name or URDF path")
    i.add_argument("--base", choices=["planar", "free-flyer"], default=None)
    i.add_argument("--end-effector", default=None)
    c = sub.add_parser("compose", help="mount an arm on a satellite body (writes a URDF)")
    c.add_argument("--arm", required=True, help="example-robot-data arm name or URDF path")
    c.add_argument("--satellite-mass", type=float, default=None, help="kg")
    c.add_argument("--satellite-size", type=float, nargs=3, default=None, help="box edges, m")
    c.add_argument("--mount", type=float, nargs=6, default=None, metavar=("X", "Y", "Z", "R", "P", "Yaw"))
    c.add_argument("-o", "--output", type=Path, required=True)
    c.add_argument("--overwrite", action="store_true")
    return ap


def _fail(message: str) -> int:
    print(f"ffplan: error: {message}", file=sys.stderr)
    return EXIT_BAD_INPUT


def cmd_plan(args: argparse.Namespace) -> int:
    """``ffplan plan``."""
    from ffplan.output import check_outdir, write_run
    from ffplan.pipeline import plan
    from ffplan.scenario import load_scenario

    scenario = load_scenario(args.scenario)
    for name, value in (("--seed", args.seed), ("--n-vertices", args.n_vertices)):
        if value is not None and value < (0 if name == "--seed" else 1):
            return _fail(f"{name} must be {'≥ 0' if name == '--seed' else '≥ 1'}, got {value}")
    scenario = scenario.with_overrides(seed=args.seed, n_vertices=args.n_vertices,
                                       algorithm=args.planner)
    outdir = args.outdir or Path("runs") / f"{args.scenario.stem}-{time.strftime('%Y%m%d-%H%M%S')}"
    check_outdir(outdir, args.overwrite)
    bar = None
    progress = None
    if not args.quiet and sys.stderr.isatty():
        from tqdm import tqdm

        bar = tqdm(total=2 * scenario.planner.n_vertices, unit="vtx", desc="growing trees",
                   file=sys.stderr, dynamic_ncols=True)

        def progress(done: int, total: int, d_ab: float) -> None:
            bar.n = min(done, total)
            bar.set_postfix_str(f"d_AB={d_ab:.4g}", refresh=False)
            bar.refresh()

    try:
        outcome = plan(scenario, progress=progress)
    finally:
        if bar is not None:
            bar.close()
    write_run(outcome, outdir, overwrite=args.overwrite)
    s = outcome.summary
    if not args.quiet:
        print(f"{outdir}: success={s['success']} d_AB={s['d_ab']:.5g} n_AB={s['n_ab']} "
              f"ee_error={s['final_end_effector_error_m']:.4g} m "
              f"attitude_error={s['final_base_attitude_error_deg']:.4g} deg "
              f"planning={s['planning_time_s']:.1f} s total={s['total_time_s']:.1f} s")
        if s["reason"]:
            print(f"reason: {s['reason']}")
    return EXIT_OK if s["success"] else EXIT_MISSED


def cmd_verify(args: argparse.Namespace) -> int:
    """``ffplan verify``."""
    from ffplan.simulation.verify import verify_run

    if not (args.outdir / "summary.json").is_file():
        return _fail(f"{args.outdir} is not a run directory (no summary.json)")
    result = verify_run(args.outdir, forward=not args.no_forward)
    for key, value in result.report.items():
        print(f"{key}: {value}")
    print("verified: within tolerance" if result.ok else "NOT within tolerance")
    return EXIT_OK if result.ok else EXIT_MISSED


def cmd_info(args: argparse.Namespace) -> int:
    """``ffplan info``: mass properties of a model."""
    from ffplan.dynamics.state import com_in_base
    from ffplan.robot import load_chaser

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


def cmd_compose(args: argparse.Namespace) -> int:
    """``ffplan compose``."""
    from ffplan.robot.compose import SatelliteBody, compose_chaser

    if args.output.exists() and not args.overwrite:
        return _fail(f"{args.output} exists; use --overwrite to replace it")
    sat = SatelliteBody()
    kwargs = {}
    if args.satellite_mass is not None or args.satellite_size is not None:
        from dataclasses import replace

        changes = {}
        if args.satellite_mass is not None:
            changes["mass"] = args.satellite_mass
        if args.satellite_size is not None:
            changes["size"] = tuple(args.satellite_size)
        sat = replace(sat, **changes)
    if args.mount is not None:
        kwargs["mount_xyz"] = tuple(args.mount[:3])
        kwargs["mount_rpy"] = tuple(args.mount[3:])
    path = compose_chaser(args.arm, args.output, satellite=sat, **kwargs)
    print(path)
    return EXIT_OK


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``ffplan`` console script."""
    args = _parser().parse_args(argv)
    commands = {"plan": cmd_plan, "verify": cmd_verify, "info": cmd_info,
                "compose": cmd_compose}
    try:
        return commands[args.command](args)
    except FfplanError as err:
        return _fail(str(err))
    except KeyboardInterrupt:
        print("ffplan: interrupted; nothing was written", file=sys.stderr)
        return EXIT_INTERRUPTED


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
