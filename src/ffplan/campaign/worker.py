"""One campaign run, as executed by a worker process (local pool or Dask worker).

The worker plans, writes the run directory with :func:`ffplan.output.write_run` into a private
temporary folder and sends the files back as bytes, so the client alone writes into the
campaign directory (a Dask worker need not share its filesystem). Every failure comes back as
a message, never as an exception that would stop the other runs.
"""

from __future__ import annotations

import os
import shutil
import signal
import tempfile
import threading
import time
import traceback
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ffplan.campaign.spec import RunSpec


@dataclass(frozen=True)
class RunTask:
    """What a worker needs for one run (picklable).

    Attributes:
        spec: the run.
        n_threads: threads for batched Pinocchio calls inside the run.
    """

    spec: RunSpec
    n_threads: int = 1


@dataclass
class RunPayload:
    """A finished run as it travels back to the client.

    Attributes:
        run_id: the run.
        files: relative path → content of the run directory (None when the run failed).
        summary: summary.json as a dict (None when the run failed).
        error: what went wrong, when it did.
        wall_s: wall time of the run in the worker, s.
        host: worker host name.
    """

    run_id: str
    files: dict[str, bytes] | None = None
    summary: dict[str, Any] | None = None
    error: str | None = None
    wall_s: float = 0.0
    host: str = field(default_factory=lambda: os.uname().nodename)


def execute_run(task: RunTask) -> RunPayload:
    """Plan one run and pack its run directory."""
    from ffplan.errors import FfplanError
    from ffplan.output import write_run
    from ffplan.pipeline import plan

    t0 = time.perf_counter()
    spec = task.spec
    tmp = Path(tempfile.mkdtemp(prefix=f"ffplan-{spec.run_id}-"))
    try:
        outcome = plan(spec.scenario(), n_threads=task.n_threads)
        outdir = write_run(outcome, tmp / spec.run_id)
        files = {str(f.relative_to(outdir)): f.read_bytes()
                 for f in sorted(outdir.rglob("*")) if f.is_file()}
        return RunPayload(spec.run_id, files, outcome.summary, wall_s=time.perf_counter() - t0)
    except FfplanError as err:
        return RunPayload(spec.run_id, error=f"{type(err).__name__}: {err}",
                          wall_s=time.perf_counter() - t0)
    except Exception as err:  # noqa: BLE001 - a crash of one run must not stop the campaign
        tb = traceback.format_exc(limit=6)
        return RunPayload(spec.run_id, error=f"{type(err).__name__}: {err}\n{tb}",
                          wall_s=time.perf_counter() - t0)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def init_local_worker(parent_pid: int) -> None:
    """Initializer of a local pool worker: leave Ctrl-C to the client; die with the client.

    The client terminates the pool on Ctrl-C. If the client is killed outright, a watchdog
    thread notices the orphaning within a second and exits, so no run keeps computing.
    """
    signal.signal(signal.SIGINT, signal.SIG_IGN)

    def watch() -> None:
        while True:
            time.sleep(1.0)
            if os.getppid() != parent_pid:
                os._exit(1)

    threading.Thread(target=watch, daemon=True, name="ffplan-orphan-watch").start()
