"""The parser of ``ffplan`` and its dispatch: exit codes, one-line errors, interrupts.

The subcommands are ``plan | verify | replay | figures | campaign | info | compose``.
Parsing loads no planning library; each command (:mod:`ffplan.cli.commands`) imports its
modules when it runs, under :func:`~ffplan.cli.support.loading`.
"""

from __future__ import annotations

import argparse
import signal
import sys
from pathlib import Path

from ffplan.cli.support import (
    EXIT_INTERRUPTED,
    OneLineParser,
    broken_pipe,
    fail,
    finite,
    internal_error,
    positive,
    sigterm_as_interrupt,
    thread_count,
)
from ffplan.errors import FfplanError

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
    f.add_argument("--paper-figs", default="3-13,19-20", metavar="NUMBERS",
                   help="which figures, e.g. 16-18 or 7,9 (default 3-13,19-20; 19-20 are a "
                        "capture run's)")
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
    from ffplan.cli import commands as c

    run = {"plan": c.cmd_plan, "verify": c.cmd_verify, "info": c.cmd_info,
           "compose": c.cmd_compose, "replay": c.cmd_replay, "figures": c.cmd_figures,
           "campaign": c.cmd_campaign}
    args.sigterm = received  # a command that handles its own interrupt reads it
    try:
        return run[args.command](args)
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
