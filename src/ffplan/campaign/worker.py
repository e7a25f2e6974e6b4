"""One campaign run, as executed by a worker process (local pool or Dask worker).

The worker plans, writes the run directory with :func:`ffplan.run.rundir.write_run` into a private
temporary folder and sends the files back as bytes, so the client alone writes into the
campaign directory (a Dask worker need not share its filesystem). Every failure comes back as
a message, never as an exception that would stop the other runs.

The private folder (``ffplan-<pid>-<run-id>-*`` in the temporary directory, holding ffplan's
marker file, ``ffplan.run.owned``) is removed when the run ends, when a local worker is
terminated (SIGTERM, as on Ctrl-C) and when the client it serves is gone; a worker killed
outright leaves it, and the next run on that machine removes the marked folders of processes
that no longer exist. A folder without the marker (``/tmp/ffplan-20250101-notes``) is never
touched, whatever its name.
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

from ffplan._threads import DEFAULT_THREADS
from ffplan.campaign.spec import RunSpec
from ffplan.run.owned import make_owned_dir, remove_stale
from ffplan.run.summary import RunSummary

_PREFIX = "ffplan-"
#: the private folder of the run in progress in this process (removed by the watchdog too)
_current_tmp: list[Path] = []


@dataclass(frozen=True)
class RunTask:
    """What a worker needs for one run (picklable).

    Attributes:
        spec: the run.
        n_threads: threads of the run's batched calls (one: the campaign parallelises across
            worker processes, :mod:`ffplan._threads`; the run's result does not depend on it).
    """

    spec: RunSpec
    n_threads: int = DEFAULT_THREADS


@dataclass
class RunPayload:
    """A finished run as it travels back to the client.

    Attributes:
        run_id: the run.
        files: relative path → content of the run directory (None when the run failed).
        summary: the run summary (None when the run failed).
        error: what went wrong, when it did.
        wall_s: wall time of the run in the worker, s.
        host: worker host name.
    """

    run_id: str
    files: dict[str, bytes] | None = None
    summary: RunSummary | None = None
    error: str | None = None
    wall_s: float = 0.0
    host: str = field(default_factory=lambda: os.uname().nodename)


def execute_run(task: RunTask) -> RunPayload:
    """Plan one run and pack its run directory."""
    from ffplan.errors import FfplanError
    from ffplan.run.plan import plan
    from ffplan.run.rundir import write_run
    from ffplan.scenario.preflight import preflight

    t0 = time.perf_counter()
    spec = task.spec
    remove_stale_folders()
    tmp = make_owned_dir(Path(tempfile.gettempdir()), _PREFIX, tag=f"{spec.run_id}-")
    _current_tmp.append(tmp)
    try:
        scenario = spec.scenario()
        preflight(scenario)
        outcome = plan(scenario, n_threads=task.n_threads)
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
        _current_tmp.remove(tmp)
        shutil.rmtree(tmp, ignore_errors=True)


def remove_stale_folders() -> None:
    """Remove the marked private folders of runs whose process no longer exists."""
    remove_stale(Path(tempfile.gettempdir()), _PREFIX)


def _remove_current() -> None:
    for folder in list(_current_tmp):
        shutil.rmtree(folder, ignore_errors=True)


def init_local_worker(parent_pid: int) -> None:
    """Initializer of a local pool worker: leave Ctrl-C to the client; die with the client.

    The client terminates the pool on Ctrl-C (SIGTERM: the run's folder is removed on the way
    out). If the client is killed outright, a watchdog thread notices the orphaning within a
    second, removes the folder and exits, so no run keeps computing.
    """
    signal.signal(signal.SIGINT, signal.SIG_IGN)

    def terminate(signum: int, frame: object) -> None:
        _remove_current()
        os._exit(128 + signum)

    signal.signal(signal.SIGTERM, terminate)

    def watch() -> None:
        while True:
            time.sleep(1.0)
            if os.getppid() != parent_pid:
                _remove_current()
                os._exit(1)

    threading.Thread(target=watch, daemon=True, name="ffplan-orphan-watch").start()
