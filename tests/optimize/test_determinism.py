"""Same input, same plan: the optimiser's budgets are counted, so load cannot change a result."""

from __future__ import annotations

import hashlib
import multiprocessing as mp
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
TASK = ROOT / "models" / "scenarios" / "suite" / "ur5_final_approach.toml"


def _spin(seconds: float) -> None:
    end = time.monotonic() + seconds
    x = 0
    while time.monotonic() < end:
        x += 1


def _plan(out: Path, task: Path = TASK, prefix: tuple[str, ...] = ()) -> str:
    done = subprocess.run([*prefix, sys.executable, "-m", "ffplan", "plan", str(task), "-o",
                           str(out), "--quiet"], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    return hashlib.sha256((out / "trajectory.csv").read_bytes()).hexdigest()


@pytest.mark.slow
def test_a_3d_plan_is_bit_identical_beside_two_busy_processes(tmp_path):
    quiet = _plan(tmp_path / "quiet")
    busy = [mp.get_context("spawn").Process(target=_spin, args=(600.0,)) for _ in range(2)]
    for p in busy:
        p.start()
    try:
        loaded = _plan(tmp_path / "loaded")
    finally:
        for p in busy:
            p.terminate()
            p.join()
    assert loaded == quiet


@pytest.mark.slow
@pytest.mark.skipif(shutil.which("taskset") is None or len(os.sched_getaffinity(0)) < 2,
                    reason="needs taskset and two cores")
def test_a_3d_plan_is_bit_identical_on_one_core_and_on_two(tmp_path):
    # on two cores a multi-threaded BLAS gave this task another trajectory than pinned to one
    task = ROOT / "models" / "scenarios" / "suite" / "ur5_handle_transfer.toml"
    pinned = _plan(tmp_path / "one", task, ("taskset", "-c", "0"))
    assert _plan(tmp_path / "two", task) == pinned
