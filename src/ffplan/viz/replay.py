"""``ffplan replay``: a run directory as a Meshcat animation, live or as a static HTML page."""

from __future__ import annotations

import contextlib
import io
import signal
import time
import webbrowser
from collections.abc import Callable, Iterator
from pathlib import Path

import meshcat

from ffplan.viz.run_data import RunData, load_run_data
from ffplan.viz.scene import ReplayOptions, build_scene
from ffplan.viz.server import ServerProcess
from ffplan.viz.static_page import SceneRecorder


def caption(run: RunData) -> str:
    """One line about the run: scenario, planner, result and final errors."""
    s = run.summary
    ok = "success" if s.success else "missed the tolerances"
    ee_err = s.final_end_effector_error_m
    att_err = s.final_base_attitude_error_deg
    return (f"{run.scenario.name} · {run.label} · {ok} · end-effector error {ee_err:.3g} m · "
            f"attitude error {att_err:.3g}°")


def replay_html(outdir: Path | str, options: ReplayOptions | None = None) -> str:
    """The self-contained HTML page of a run's replay (opens offline; ``#t=SECONDS`` pauses).

    Raises:
        OutputError: OUTDIR is not a run directory.
    """
    run = load_run_data(outdir, load_visuals=True)
    window = SceneRecorder(title=f"ffplan replay: {run.outdir.name}", caption=caption(run))
    vis = meshcat.Visualizer(window=window)
    build_scene(vis, run, options)
    return str(vis.static_html())


def serve_replay(outdir: Path | str, options: ReplayOptions | None = None,
                 open_browser: bool = False,
                 on_ready: Callable[[str], None] | None = None) -> None:
    """Serve a run's replay on 127.0.0.1 until interrupted (Ctrl-C).

    Args:
        outdir: the run directory.
        options: what to show.
        open_browser: open the page in the default browser.
        on_ready: called with the page's URL once the scene is loaded (default: print it).

    Raises:
        OutputError: OUTDIR is not a run directory.
    """
    run = load_run_data(outdir, load_visuals=True)
    with ServerProcess() as server:
        with contextlib.redirect_stdout(io.StringIO()):  # meshcat prints the URL itself
            vis = meshcat.Visualizer(zmq_url=server.zmq_url)
        build_scene(vis, run, options)
        url = server.web_url
        (on_ready or (lambda u: print(f"replay of {run.outdir} at {u} (Ctrl-C to stop)",
                                      flush=True)))(url)
        if open_browser:
            webbrowser.open(url, new=2)
        with _sigterm_as_interrupt():
            try:
                while server.proc.poll() is None:
                    time.sleep(0.5)
            except KeyboardInterrupt:
                pass


@contextlib.contextmanager
def _sigterm_as_interrupt() -> Iterator[None]:
    """SIGTERM stops the replay like Ctrl-C does (so the server child is stopped too)."""
    def interrupt(signum: int, frame: object) -> None:
        raise KeyboardInterrupt

    try:
        previous = signal.signal(signal.SIGTERM, interrupt)
    except ValueError:  # not the main thread: leave signals alone
        yield
        return
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)
