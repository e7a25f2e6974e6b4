"""Command-line plumbing: one-line usage errors, number arguments, signals, error reports.

Every failure a user can cause ends as one line on stderr and exit 2; SIGTERM stops a command
as Ctrl-C does; anything unexpected is reported in one line with exit 3, never as a traceback.
"""

from __future__ import annotations

import argparse
import math
import os
import signal
import sys
import traceback
from collections.abc import Iterator
from contextlib import AbstractContextManager, contextmanager
from pathlib import Path
from typing import NoReturn

from ffplan.errors import ModelError, UnreachableGoalError

EXIT_OK, EXIT_MISSED, EXIT_BAD_INPUT, EXIT_INTERNAL = 0, 1, 2, 3
EXIT_INTERRUPTED = 130  # 128 + SIGINT; SIGTERM gives 128 + 15


class OneLineParser(argparse.ArgumentParser):
    """Usage errors as one line (exit 2), like every other bad input."""

    def error(self, message: str) -> NoReturn:
        """Print ``message`` in one line and exit 2."""
        print(f"ffplan: error: {self.prog}: {message} (see {self.prog} --help)",
              file=sys.stderr)
        raise SystemExit(EXIT_BAD_INPUT)


def finite(text: str) -> float:
    """An argparse type: a finite number."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"expected a finite number, got {text!r}")
    return value


def positive(text: str) -> float:
    """An argparse type: a finite number > 0."""
    value = finite(text)
    if value <= 0:
        raise argparse.ArgumentTypeError(f"must be > 0, got {text!r}")
    return value


def thread_count(text: str) -> int:
    """An argparse type: a plan's thread count, an integer from 1 to ``MAX_THREADS``."""
    from ffplan._threads import MAX_THREADS, plan_threads

    try:
        return plan_threads(int(text))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer from 1 to {MAX_THREADS}, "
                                         f"got {text!r}") from None


@contextmanager
def in_scenario(path: Path | None, model: str) -> Iterator[None]:
    """Errors of the model and the goal name the scenario file and the key they come from."""
    try:
        yield
    except (ModelError, UnreachableGoalError) as err:
        where = str(path) if path else "<scenario>"
        text = str(err)
        if text.startswith(where):
            raise
        if isinstance(err, UnreachableGoalError):
            key = "[goal] end_effector"
        elif "unknown frame" in text:
            key = "[robot] end_effector"
        else:
            key = "[robot] urdf" if Path(model).suffix.lower() == ".urdf" else "[robot] model"
        raise type(err)(f"{where}: {key}: {text}") from err


def internal_error(err: Exception) -> int:
    """One line about an unexpected exception (where it was raised); exit 3."""
    frames = traceback.extract_tb(err.__traceback__)
    ours = [f for f in frames if f"{os.sep}ffplan{os.sep}" in f.filename]
    at = ours[-1] if ours else (frames[-1] if frames else None)
    where = f" at {Path(at.filename).name}:{at.lineno} ({at.name})" if at else ""
    what = str(err).strip().splitlines()[0] if str(err).strip() else ""
    kind = "out of memory" if isinstance(err, MemoryError) else "internal error"
    print(f"ffplan: {kind}: {type(err).__name__}{': ' + what if what else ''}{where}; "
          "this is a bug in ffplan, please report it with the command line "
          "(FFPLAN_TRACEBACK=1 prints the traceback)", file=sys.stderr)
    if os.environ.get("FFPLAN_TRACEBACK"):
        traceback.print_exception(err, file=sys.stderr)
    return EXIT_INTERNAL


@contextmanager
def sigterm_as_interrupt() -> Iterator[list[int]]:
    """SIGTERM stops a command the way Ctrl-C does (the list records that it came)."""
    received: list[int] = []

    def interrupt(signum: int, frame: object) -> None:
        received.append(signum)
        raise KeyboardInterrupt

    try:
        previous = signal.signal(signal.SIGTERM, interrupt)
    except ValueError:  # not the main thread: leave signals alone
        yield received
        return
    try:
        yield received
    finally:
        signal.signal(signal.SIGTERM, previous)


@contextmanager
def exit_on_signal(*, replace: bool = False) -> Iterator[None]:
    """Ctrl-C and SIGTERM end the process at once, in one line, while the libraries load.

    Loading Pinocchio, coal and numba takes about a second; a signal then exits 130 / 143
    (nothing has been written yet). An interrupt raised as an exception could be lost
    there: trimesh's optional imports catch every exception, KeyboardInterrupt included.
    Only where the default handlers are in place (a program's own handlers are left
    alone) unless ``replace`` (a command of :mod:`ffplan.cli`, whose handlers they are);
    the handlers are back when the block ends.
    """
    def leave(signum: int, frame: object) -> None:
        name = "SIGTERM" if signum == signal.SIGTERM else "Ctrl-C"
        os.write(2, f"ffplan: interrupted ({name}); nothing half-written was left\n".encode())
        os._exit(128 + signum)

    defaults = {signal.SIGINT: signal.default_int_handler, signal.SIGTERM: signal.SIG_DFL}
    previous = {}
    try:
        for signum, default in defaults.items():
            if replace or signal.getsignal(signum) is default:
                previous[signum] = signal.signal(signum, leave)
    except ValueError:  # not the main thread: signals are not ours to handle
        pass
    try:
        yield
    finally:
        for signum, handler in previous.items():
            signal.signal(signum, handler)


def loading() -> AbstractContextManager[None]:
    """Where a command imports its libraries: :func:`exit_on_signal` over the CLI's handlers."""
    return exit_on_signal(replace=True)


def broken_pipe() -> int:
    """Stdout's reader has gone (``| head``): no report, and no second error at exit."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())  # Python flushes stdout again when it exits
    except (OSError, ValueError):
        pass
    return 128 + signal.SIGPIPE


def fail(message: str) -> int:
    """Report bad input in one line on stderr; the exit code of bad input."""
    print(f"ffplan: error: {message}", file=sys.stderr)
    return EXIT_BAD_INPUT
