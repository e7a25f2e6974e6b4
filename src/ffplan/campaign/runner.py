"""Run a campaign: local worker processes by default, a Dask cluster with a scheduler address.

Runs already finished in DIR are skipped, the rest are handed to the workers, and each run is
installed into DIR/runs/<run-id>/ the moment it comes back, so an interrupted campaign loses
only the runs in flight. Ctrl-C terminates the local workers (or cancels the Dask futures) and
returns; the next start with the same DIR resumes. results.csv, the figures, report.md and
report.html are rewritten at the end of every start that is not interrupted (a start that
finds every run finished only rewrites them) from every finished run of the campaign.
"""

from __future__ import annotations

import multiprocessing
import os
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ffplan._threads import DEFAULT_THREADS, available_cores
from ffplan.campaign.spec import CampaignSpec, RunSpec, load_campaign
from ffplan.campaign.store import CampaignStore
from ffplan.campaign.worker import RunPayload, RunTask, execute_run, init_local_worker
from ffplan.errors import ScenarioError

PayloadFn = Callable[[RunPayload], None]


@dataclass
class CampaignResult:
    """What a campaign run did.

    Attributes:
        spec: the campaign.
        root: the campaign directory.
        total: runs in the campaign.
        skipped: runs already finished before this start.
        completed: runs finished by this start.
        failed: run id → error message of runs that raised (retried on the next start).
        interrupted: stopped by Ctrl-C before the end.
        wall_s: wall time, s.
        reports: report files written (results.csv, figures, report.md, report.html).
    """

    spec: CampaignSpec
    root: Path
    total: int
    skipped: int = 0
    completed: int = 0
    failed: dict[str, str] = field(default_factory=dict)
    interrupted: bool = False
    wall_s: float = 0.0
    reports: list[Path] = field(default_factory=list)

    @property
    def finished(self) -> int:
        """Runs of the campaign whose directory is in place."""
        return self.skipped + self.completed


def run_campaign(
    campaign: str | Path | CampaignSpec,
    outdir: str | Path,
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    progress: bool | None = None,
    ompl_log: Path | None = None,
    on_payload: PayloadFn | None = None,
    connect_timeout_s: float = 20.0,
) -> CampaignResult:
    """Run every unfinished run of a campaign and rewrite the reports.

    Args:
        campaign: a campaign file or an already loaded spec.
        outdir: the campaign directory DIR.
        workers: local worker processes (default: the available cores, at most the runs);
            ignored with ``scheduler``.
        scheduler: address of a Dask distributed scheduler (``tcp://host:8786``).
        progress: show a tqdm bar (default: when stderr is a terminal).
        ompl_log: also write the runs as an OMPL benchmark log to this file.
        on_payload: called with every payload as it arrives (tests, notebooks).
        connect_timeout_s: how long to try reaching the Dask scheduler, s.

    Raises:
        ScenarioError, OutputError: bad campaign file or directory (nothing is planned).
        KeyboardInterrupt is caught: the result has ``interrupted`` set.
    """
    spec = campaign if isinstance(campaign, CampaignSpec) else load_campaign(campaign)
    store = CampaignStore(Path(outdir))
    with store.lock():
        return _run_locked(spec, store, workers, scheduler, progress, ompl_log, on_payload,
                           connect_timeout_s)


def _run_locked(spec: CampaignSpec, store: CampaignStore, workers: int | None,
                scheduler: str | None, progress: bool | None, ompl_log: Path | None,
                on_payload: PayloadFn | None, connect_timeout_s: float) -> CampaignResult:
    client = _dask_client(scheduler, connect_timeout_s) if scheduler else None
    try:
        notes = store.prepare(spec)
    except BaseException:
        if client is not None:
            client.close()
        raise
    for note in notes:
        print(f"ffplan: {note}", file=sys.stderr)
    t0 = time.perf_counter()
    result = CampaignResult(spec, store.root, len(spec.runs))
    pending = [r for r in spec.runs if not store.is_finished(r.run_id)]
    result.skipped = len(spec.runs) - len(pending)
    show = sys.stderr.isatty() if progress is None else progress
    from tqdm import tqdm

    bar = tqdm(total=len(spec.runs), initial=result.skipped, unit="run", desc=spec.name,
               file=sys.stderr, dynamic_ncols=True, disable=not show)

    def handle(payload: RunPayload) -> None:
        if payload.files is not None:
            store.install(payload.run_id, payload.files)
            result.completed += 1
            ok = payload.summary is not None and payload.summary.success
            status = "ok" if ok else "missed"
        else:
            message = payload.error or "unknown error"
            store.record_error(payload.run_id, message)
            result.failed[payload.run_id] = message
            status = "error"
            line = f"ffplan: run {payload.run_id} failed: {message.splitlines()[0]}"
            bar.write(line, file=sys.stderr)
        bar.set_postfix_str(f"{payload.run_id}: {status} ({payload.wall_s:.0f} s)",
                            refresh=False)
        bar.update(1)
        if on_payload is not None:
            on_payload(payload)

    try:
        if pending:
            if client is not None:
                _run_dask(pending, client, handle)
            else:
                _run_local(pending, workers, handle)
    except KeyboardInterrupt:
        result.interrupted = True
    finally:
        bar.close()
        if client is not None:
            client.close()
    result.wall_s = time.perf_counter() - t0
    if not result.interrupted:
        from ffplan.campaign.report import write_reports

        result.reports = write_reports(spec, store, ompl_log=ompl_log)
    return result


def _local_workers(workers: int | None, n_runs: int) -> int:
    """Worker processes: ``workers``, else one per core this process may use; ≤ the runs."""
    n = workers if workers is not None else available_cores()
    return max(1, min(n, n_runs))


def _run_local(pending: list[RunSpec], workers: int | None, handle: PayloadFn) -> None:
    # parallel across processes, one thread each (ffplan._threads): a run's result does not
    # depend on how many workers run beside it
    n = _local_workers(workers, len(pending))
    tasks = [RunTask(r, DEFAULT_THREADS) for r in pending]
    # spawn: a clean interpreter per worker (no forked Pinocchio thread pools)
    ctx = multiprocessing.get_context("spawn")
    pool = ctx.Pool(processes=n, initializer=init_local_worker, initargs=(os.getpid(),))
    try:
        for payload in pool.imap_unordered(execute_run, tasks):
            handle(payload)
        pool.close()
    except BaseException:
        pool.terminate()
        raise
    finally:
        pool.join()


def _dask_client(address: str, timeout_s: float) -> Any:
    """A Dask client connected to ``address``.

    Raises:
        ScenarioError: dask.distributed is not installed or the scheduler cannot be reached.
    """
    try:
        from distributed import Client
    except ImportError as err:  # pragma: no cover - depends on the installed extras
        raise ScenarioError("--scheduler needs dask.distributed: pip install 'ffplan[campaign]'"
                            ) from err
    try:
        return Client(address, timeout=f"{timeout_s}s")
    except (OSError, TimeoutError, ValueError) as err:
        raise ScenarioError(f"cannot reach the Dask scheduler at {address}: "
                            f"{str(err).splitlines()[0] if str(err) else type(err).__name__}"
                            ) from err


def _run_dask(pending: list[RunSpec], client: Any, handle: PayloadFn) -> None:
    from distributed import as_completed

    futures = []
    run_ids = {}
    try:
        for r in pending:
            fut = client.submit(execute_run, RunTask(r, DEFAULT_THREADS), pure=False,
                                key=f"ffplan-{r.run_id}-{r.fingerprint}-{time.time_ns()}")
            futures.append(fut)
            run_ids[fut.key] = r.run_id
        for fut in as_completed(futures):
            try:
                payload = fut.result()
            except Exception as err:  # noqa: BLE001 - e.g. a worker died: that run failed
                payload = RunPayload(run_ids[fut.key], error=f"{type(err).__name__}: {err}")
            handle(payload)
            fut.release()
    except BaseException:
        client.cancel(futures, force=True)
        raise
