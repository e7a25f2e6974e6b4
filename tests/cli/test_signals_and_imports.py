"""The command as a process: signals while it imports, a reader that leaves, no numba cache.

Issue 20, item 16: SIGINT within the first second (the imports of Pinocchio, coal and numba)
printed a KeyboardInterrupt traceback and SIGTERM killed the process (−2 / −15);
``ffplan info X | head`` ended in "internal error: BrokenPipeError"; and numba's
``cache=True`` raised at import where no cache directory could be written.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from ffplan._jit import cached_njit

ROOT = Path(__file__).resolve().parents[2]
SCENARIO = ROOT / "models" / "scenarios" / "paper_planar.toml"
#: the console script's own code (pyproject: ffplan = "ffplan.cli:main")
ENTRY = "import sys; from ffplan.cli import main; sys.exit(main())"


def _default_signals() -> None:
    """In the child: Ctrl-C as a terminal delivers it, even where the tests run in the
    background of a shell without job control (which starts them with SIGINT ignored, and
    a process that inherits an ignored SIGINT rightly never sees one)."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def _start(args: list[str], cwd: Path, **kw: object) -> subprocess.Popen[bytes]:
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    return subprocess.Popen([sys.executable, "-c", ENTRY, *args], cwd=cwd, env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            preexec_fn=_default_signals, **kw)


def test_importing_ffplan_leaves_a_programs_signal_handlers_as_they_were():
    code = ("import signal; signal.signal(signal.SIGTERM, lambda *a: None); "
            "before = (signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM)); "
            "import ffplan; "
            "print(before == (signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM)))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout
    assert out.strip() == "True"


@pytest.mark.parametrize("signum,code,name", [(signal.SIGINT, 130, "Ctrl-C"),
                                              (signal.SIGTERM, 143, "SIGTERM")])
@pytest.mark.parametrize("delay_s", [0.3, 0.9])
def test_a_signal_during_the_imports_exits_with_one_line(signum: int, code: int, name: str,
                                                         delay_s: float, tmp_path: Path):
    """At 0.3 s ffplan itself loads; at 0.9 s the command's libraries, among them trimesh,
    whose optional imports catch every exception (a KeyboardInterrupt was lost there, and the
    plan ran to its end)."""
    proc = _start(["plan", str(SCENARIO), "-o", str(tmp_path / "out"), "--quiet"], tmp_path)
    time.sleep(delay_s)  # the interpreter is up; the planning libraries are still loading
    proc.send_signal(signum)
    out, err = proc.communicate(timeout=120)
    lines = err.decode().strip().splitlines()
    assert proc.returncode == code, err.decode()
    assert lines == [f"ffplan: interrupted ({name}); nothing half-written was left"]
    assert not (tmp_path / "out").exists()


def test_a_reader_that_leaves_ends_the_command_quietly(tmp_path: Path):
    proc = _start(["info", str(ROOT / "models" / "ur5_chaser.urdf")], tmp_path)
    assert proc.stdout is not None and proc.stderr is not None
    proc.stdout.close()  # as `| head` does once it has its lines
    err = proc.stderr.read()
    proc.wait(timeout=120)
    assert err == b""
    assert proc.returncode == 128 + signal.SIGPIPE


def test_kernels_compile_without_a_cache_where_none_can_be_written():
    """A function numba cannot find a cache directory for (here: no source file) still
    compiles; plain ``cache=True`` raises at decoration, as on a read-only install."""
    from numba import njit

    namespace: dict[str, object] = {}
    exec(compile("def add_one(x):\n    return x + 1\n", "<no file>", "exec"), namespace)
    with pytest.raises(RuntimeError, match="no locator available"):
        njit(cache=True)(namespace["add_one"])
    kernel = cached_njit(boundscheck=False)(namespace["add_one"])
    assert kernel(41) == 42


@pytest.mark.slow
def test_a_plan_runs_where_numba_finds_no_cache_directory(tmp_path: Path):
    """As on a read-only install with HOME=/nonexistent: numba has no cache locator (here all
    are removed), and ``cache=True`` raised at import; the kernels now compile in memory."""
    scenario = tmp_path / "s.toml"
    scenario.write_text(SCENARIO.read_text().replace("n_vertices = 50000",
                                                     "n_vertices = 50\nbatch_size = 8"))
    code = ("import numba.core.caching as caching; caching.CacheImpl._locator_classes = []\n"
            "import sys\nfrom ffplan.cli import main\n"
            f"sys.exit(main(['plan', {str(scenario)!r}, '-o', {str(tmp_path / 'out')!r}, "
            "'--quiet']))\n")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=600)
    assert proc.returncode in (0, 1), proc.stderr
    assert "Traceback" not in proc.stderr
    assert (tmp_path / "out" / "summary.json").is_file()
