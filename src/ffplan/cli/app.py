"""Command line: ``ffplan plan | verify | replay | figures | campaign | info | compose``."""

from __future__ import annotations

import argparse
import signal
import sys
import time
from pathlib import Path
from typing import TYPE_CHECKING

from ffplan.cli.support import (
    EXIT_INTERRUPTED,
    EXIT_MISSED,
    EXIT_OK,
    OneLineParser,
    broken_pipe,
    fail,
    finite,
    in_scenario,
    internal_error,
    positive,
    sigterm_as_interrupt,
    thread_count,
)
from ffplan.errors import FfplanError, OptionError

if TYPE_CHECKING:  # the commands import their modules lazily (a fast ``ffplan --help``)
    from ffplan.run.plan import PlanOutcome
    from ffplan.scenario import Scenario

_DESCRIPTION = """Motion planning for an arm on a free-floating satellite: plan a scenario
into a run directory, verify it, replay it in the browser, draw the paper's figures, run
campaigns of many plans."""
_EPILOG = """exit codes: 0 success (plan within the scenario's tolerances, verify within
them); 1 planned but the plan misses the tolerances (files written, success false and a
reason) or a campaign with failed runs; 2 bad input (one line on stderr naming the file,
section and key; nothing written); 3 internal error (a short report: please report it);
130 / 143 interrupted by Ctrl-C / SIGTERM (nothing half-written is left)."""


def _parser() -> argparse.ArgumentParser:
    ap = OneLineParser(prog="ffplan", description=_DESCRIPTION, epilog=_EPILOG)
    sub = ap.add_subparsers(dest="command", required=True)
    _planning_commands(sub)
    _run_commands(sub)
    return ap


def _planning_commands(sub: argparse._SubParsersAction[OneLineParser]) -> None:
    """``plan``, ``verify``, ``info``, ``compose``."""
    from ffplan.bases import BASE_KINDS
    from ffplan.planning.registry import names as planner_names

    p = sub.add_parser("plan", help="plan a scenario and write a run directory")
    p.add_argument("scenario", type=Path)
    p.add_argument("-o", "--outdir", type=Path, default=None)
    p.add_argument("--seed", type=int, default=None)
    p.add_argument("--n-vertices", type=int, default=None)
    p.add_argument("--planner", choices=planner_names(), default=None)
    p.add_argument("--overwrite", action="store_true", help="replace an existing OUTDIR")
    p.add_argument("--threads", type=thread_count, default=None, metavar="N",
                   help="threads of the batched dynamics, collision and nearest-neighbour "
                        "calls (default 1; the plan is the same for every N)")
    p.add_argument("--quiet", action="store_true", help="no progress bar, no summary")
    v = sub.add_parser("verify", help="re-simulate a run directory and print its errors")
    v.add_argument("outdir", type=Path)
    v.add_argument("--no-forward", action="store_true", help="skip the torque simulation")
    i = sub.add_parser("info", help="load a model and print its mass properties")
    i.add_argument("model", nargs="?", default=None, help="bundled model name or URDF path")
    i.add_argument("--gap", type=Path, default=None, metavar="SCENARIO",
                   help="instead: how far the scenario's goal attitude lies from the attitude "
                        "the straight joint path leaves (the steering it needs)")
    i.add_argument("--base", choices=list(BASE_KINDS), default=None)
    i.add_argument("--end-effector", default=None)
    c = sub.add_parser("compose", help="mount an arm on a satellite body (writes a URDF)")
    c.add_argument("--arm", required=True, help="example-robot-data arm name or URDF path")
    c.add_argument("--satellite-mass", type=positive, default=None, help="kg")
    c.add_argument("--satellite-size", type=positive, nargs=3, default=None,
                   help="box edges, m")
    c.add_argument("--mount", type=finite, nargs=6, default=None,
                   metavar=("X", "Y", "Z", "R", "P", "Yaw"),
                   help="arm base pose on the satellite: position (m), roll pitch yaw (rad)")
    c.add_argument("-o", "--output", type=Path, required=True)
    c.add_argument("--overwrite", action="store_true")


def _run_commands(sub: argparse._SubParsersAction[OneLineParser]) -> None:
    """``replay``, ``figures``, ``campaign``."""
    r = sub.add_parser("replay", help="replay a run directory in Meshcat (browser)")
    r.add_argument("outdir", type=Path)
    r.add_argument("--html", type=Path, nargs="?", const=Path(), default=None, metavar="FILE",
                   help="write a self-contained HTML page instead of serving "
                        "(default FILE: OUTDIR/replay.html)")
    r.add_argument("--open", action="store_true", help="open the replay in the web browser")
    r.add_argument("--trees", action="store_true", help="also draw the tree edges")
    r.add_argument("--collision-geometry", action="store_true",
                   help="draw the collision geometry (a much smaller page for mesh robots)")
    f = sub.add_parser("figures", help="write the paper's figures (PNG) into OUTDIR/figures/")
    f.add_argument("outdir", type=Path)
    f.add_argument("--compare", type=Path, nargs="+", default=[], metavar="RUNDIR",
                   help="other runs of the scenario to overlay on Figs. 7-9 (e.g. rrt, apf) "
                        "or 16-18 (other satellite masses)")
    f.add_argument("--paper-figs", default="3-13", metavar="NUMBERS",
                   help="which figures, e.g. 16-18 or 7,9 (default 3-13)")
    k = sub.add_parser("campaign", help="run many plans (planners × seeds × grid) into DIR")
    k.add_argument("campaign", type=Path, help="campaign file (TOML)")
    k.add_argument("-o", "--outdir", type=Path, required=True, metavar="DIR",
                   help="campaign directory; run again with the same DIR to resume")
    k.add_argument("--workers", type=int, default=None,
                   help="local worker processes (default: the available cores)")
    k.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="Dask distributed scheduler, e.g. tcp://10.0.0.5:8786")
    k.add_argument("--ompl-log", type=Path, default=None, metavar="FILE",
                   help="also write the runs as an OMPL benchmark log (Planner Arena)")
    k.add_argument("--quiet", action="store_true", help="no progress bar, no summary")


def cmd_plan(args: argparse.Namespace) -> int:
    """``ffplan plan``: the output location is checked and reserved before planning."""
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
        if scenario.planner.algorithm == "optimize":
            how = (f"seed={s.steering.get('seed') or 'none'} "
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
    if not quiet and sys.stderr.isatty() and scenario.planner.algorithm != "optimize":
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


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``ffplan`` console script.

    The signal handlers come before the heavy imports (Pinocchio, coal, numba: about a
    second), so that Ctrl-C or SIGTERM while they load exits 130 / 143 with one line too.
    """
    with sigterm_as_interrupt() as received:
        try:
            code = _run(argv, received)
            sys.stdout.flush()  # here, so that a reader that left is seen (not at exit)
            return code
        except KeyboardInterrupt:
            return _interrupted(bool(received))
        except BrokenPipeError:  # ``ffplan info X | head``: the reader left; end quietly
            return broken_pipe()


def _run(argv: list[str] | None, received: list[int]) -> int:
    try:
        args = _parser().parse_args(argv)
    except SystemExit as exit_:  # --help (0) or a usage error, already reported in one line
        return int(exit_.code or 0)
    from ffplan.cli.commands import cmd_compose, cmd_figures, cmd_info, cmd_replay

    commands = {"plan": cmd_plan, "verify": cmd_verify, "info": cmd_info,
                "compose": cmd_compose, "replay": cmd_replay, "figures": cmd_figures,
                "campaign": cmd_campaign}
    args.sigterm = received  # a command that handles its own interrupt reads it
    try:
        return commands[args.command](args)
    except FfplanError as err:
        return fail(" ".join(str(err).split("\n")))
    except (KeyboardInterrupt, BrokenPipeError):
        raise
    except Exception as err:  # noqa: BLE001 - exit 3 with a short report, no traceback
        if received or _raised_by_interrupt(err):  # e.g. a SystemError from numba
            return _interrupted(bool(received))
        return internal_error(err)


def _interrupted(sigterm: bool) -> int:
    name = "SIGTERM" if sigterm else "Ctrl-C"
    print(f"ffplan: interrupted ({name}); nothing half-written was left", file=sys.stderr)
    return 128 + signal.SIGTERM if sigterm else EXIT_INTERRUPTED


def _raised_by_interrupt(err: BaseException) -> bool:
    """Whether an exception wraps a KeyboardInterrupt (a signal that came inside C code)."""
    seen: set[int] = set()
    cause: BaseException | None = err
    while cause is not None and id(cause) not in seen:
        if isinstance(cause, KeyboardInterrupt):
            return True
        seen.add(id(cause))
        cause = cause.__cause__ or cause.__context__
    return False


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
