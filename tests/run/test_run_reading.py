"""Reading a run directory: only its own files, bounded, and errors that never quote a file.

Issue 20: ``verify``, ``replay`` and ``figures`` followed a symlinked summary.json,
trajectory.csv, scenario.toml or trees.npz out of the run directory and exited 0, and with
``trajectory.csv -> secret.txt`` stderr quoted the secret (item 7); a trees.npz with parents out
of range and a summary.json with goal joints of the wrong length ended in an internal error
(item 13); a trees.npz of 40 M vertices in 3 MB took ``replay --html --trees`` to 24 GB (item 14).
"""

from __future__ import annotations

import json
import os
import re
import shutil
import zipfile
from pathlib import Path

import numpy as np
import pytest
from tests.meshes import collada
from tests.scenarios import PLANAR_JOINT_GOAL

from ffplan.cli import main
from ffplan.run.plan import plan
from ffplan.run.reader import MAX_FILE_BYTES, MAX_TREE_VERTICES
from ffplan.run.rundir import write_run
from ffplan.scenario import load_scenario

SCENARIO = PLANAR_JOINT_GOAL.replace("ROBOT", 'model = "paper_planar_2dof"')
SECRET = "password=hunter2"
COMMANDS = {"verify": ["verify"], "replay": ["replay", "--html", "--trees"],
            "figures": ["figures", "--paper-figs", "3"]}


@pytest.fixture(scope="module")
def run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    base = tmp_path_factory.mktemp("reading")
    (base / "s.toml").write_text(SCENARIO)
    return write_run(plan(load_scenario(base / "s.toml"), n_threads=1), base / "run")


def _refused(command: str, crafted: Path, capsys: pytest.CaptureFixture[str]) -> str:
    capsys.readouterr()
    argv = [COMMANDS[command][0], str(crafted), *COMMANDS[command][1:]]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    assert SECRET not in err[0] and "hunter2" not in err[0]
    assert not (crafted / "replay.html").exists() and not (crafted / "figures").exists()
    return err[0]


@pytest.mark.parametrize("command, name", [  # verify reads no trees.npz
    (command, name) for command in ("verify", "replay", "figures")
    for name in ("summary.json", "trajectory.csv", "scenario.toml", "trees.npz")
    if (command, name) != ("verify", "trees.npz")])
def test_a_symlink_out_of_the_run_directory_is_refused(
        run: Path, tmp_path: Path, name: str, command: str,
        capsys: pytest.CaptureFixture[str]) -> None:
    outside = tmp_path / "outside"
    shutil.copytree(run, outside)  # a valid file of the right kind, but not the run's own
    (outside / "trajectory.csv").write_text(SECRET + "\n")
    crafted = tmp_path / "crafted"
    shutil.copytree(run, crafted)
    (crafted / name).unlink()
    (crafted / name).symlink_to(outside / name)
    err = _refused(command, crafted, capsys)
    assert f"{name}: a symlink that leads out of the run directory" in err


def test_a_symlink_inside_the_run_directory_is_read(run: Path, tmp_path: Path) -> None:
    crafted = tmp_path / "crafted"
    shutil.copytree(run, crafted)
    (crafted / "trajectory.csv").rename(crafted / "plan.csv")
    (crafted / "trajectory.csv").symlink_to("plan.csv")
    expected = 0 if json.loads((run / "summary.json").read_text())["success"] else 1
    assert main(["verify", str(crafted), "--no-forward"]) == expected


@pytest.mark.parametrize("content, expect", [
    ("t,theta_1\n" + SECRET + ",1\n", "trajectory.csv: line 2, column 1: not a number"),
    ("t,theta_1\n0,1\n1,hunter2\n", "trajectory.csv: line 3, column 2: not a number"),
    ("t,theta_1\n0,1\nhunter2\n", "trajectory.csv line 3 has 1 values, its header 2"),
    (b"t,theta_1\n0,\xff\n", "not UTF-8 text"),
    ("t,theta_1\n0,1\n0,2\n", "the times (column t) do not increase"),
])
@pytest.mark.parametrize("command", ["verify", "replay", "figures"])
def test_a_bad_trajectory_is_named_by_line_and_column_not_quoted(
        run: Path, tmp_path: Path, content: str | bytes, expect: str, command: str,
        capsys: pytest.CaptureFixture[str]) -> None:
    crafted = tmp_path / "crafted"
    shutil.copytree(run, crafted)
    (crafted / "secret.txt").write_bytes(content if isinstance(content, bytes)
                                         else content.encode())
    (crafted / "trajectory.csv").unlink()
    (crafted / "trajectory.csv").symlink_to("secret.txt")  # inside: read, but never quoted
    assert expect in _refused(command, crafted, capsys)


def test_a_fifo_is_not_read(run: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
                            ) -> None:
    crafted = tmp_path / "crafted"
    shutil.copytree(run, crafted)
    (crafted / "trajectory.csv").unlink()
    os.mkfifo(crafted / "trajectory.csv")  # reading it would block for ever
    assert "trajectory.csv: not a regular file" in _refused("verify", crafted, capsys)


@pytest.mark.parametrize("change, expect", [
    ({"a_parents": "out of range"}, "tree A is not a tree"),
    ({"b_parents": "cycle"}, "tree B is not a tree"),
    ({"pair": np.array([0, 10**6])}, "pair[1] = 1000000 is not a vertex of tree B"),
    ({"a_states": np.zeros((40, 5))}, "a_states must be (N, 8)"),
    ({"a_parents": np.zeros(3, dtype=np.int64)}, "a_parents (N,)"),
    ({"pair": np.arange(10)}, "pair holds more than 2"),
])
@pytest.mark.parametrize("command", ["replay", "figures"])
def test_a_crafted_trees_archive_is_refused(
        run: Path, tmp_path: Path, change: dict[str, object], expect: str, command: str,
        capsys: pytest.CaptureFixture[str]) -> None:
    crafted = tmp_path / "crafted"
    shutil.copytree(run, crafted)
    arrays = dict(np.load(run / "trees.npz"))
    for key, value in change.items():
        if isinstance(value, str) and value == "out of range":
            value = arrays[key].copy()
            value[5] = 10**6
        elif isinstance(value, str):
            value = arrays[key].copy()
            value[1] = 3  # 1 -> 3 -> ... a later vertex: not a tree grown from its root
        arrays[key] = value
    np.savez_compressed(crafted / "trees.npz", **arrays)
    assert expect in _refused(command, crafted, capsys)


def test_a_trees_archive_past_the_limit_is_refused_before_it_is_loaded(
        run: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """Headers of 40 M vertices (2.5 GB as arrays) in a few hundred bytes: refused unread."""
    crafted = tmp_path / "crafted"
    shutil.copytree(run, crafted)
    n = 40_000_000
    with zipfile.ZipFile(crafted / "trees.npz", "w", zipfile.ZIP_DEFLATED) as archive:
        for key, shape, dtype in (("a_states", (n, 8), "<f8"), ("a_parents", (n,), "<i8"),
                                  ("pair", (2,), "<i8")):
            with archive.open(f"{key}.npy", "w") as fh:
                np.lib.format.write_array_header_1_0(
                    fh, {"descr": dtype, "fortran_order": False, "shape": shape})
    assert (crafted / "trees.npz").stat().st_size < 2000
    err = _refused("replay", crafted, capsys)
    assert f"tree A has {n} vertices" in err and f"at most {MAX_TREE_VERTICES}" in err


@pytest.mark.parametrize("key, value", [
    ("goal_joints", [1.0]), ("goal_joints", [1.0, 2.0, 3.0]), ("system_com", [1.0]),
    ("goal_base_attitude", [1.0, 2.0]), ("goal_end_effector", [1.0, 2.0, 3.0, 4.0]),
    ("goal_joints", [1.0, "x"]),
])
@pytest.mark.parametrize("command", ["replay", "figures"])
def test_a_summary_that_does_not_fit_the_model_is_refused(
        run: Path, tmp_path: Path, key: str, value: list[object], command: str,
        capsys: pytest.CaptureFixture[str]) -> None:
    crafted = tmp_path / "crafted"
    shutil.copytree(run, crafted)
    summary = json.loads((run / "summary.json").read_text())
    summary[key] = value
    (crafted / "summary.json").write_text(json.dumps(summary))
    assert f"summary.json: {key}: expected" in _refused(command, crafted, capsys)


@pytest.mark.parametrize("name", ["summary.json", "scenario.toml", "trajectory.csv"])
def test_a_file_past_its_size_limit_is_not_read(run: Path, tmp_path: Path, name: str,
                                                capsys: pytest.CaptureFixture[str]) -> None:
    crafted = tmp_path / "crafted"
    shutil.copytree(run, crafted)
    with open(crafted / name, "r+b") as fh:
        fh.truncate(MAX_FILE_BYTES[name] + 1)  # sparse: no disk used, a read would take it all
    assert f"{name}: larger than the" in _refused("verify", crafted, capsys)


def test_a_run_mesh_naming_images_is_refused(run: Path, tmp_path: Path,
                                             capsys: pytest.CaptureFixture[str]) -> None:
    """The replay page embedded a copied DAE's images: a key outside the run, base64."""
    (tmp_path / "secret.txt").write_text(SECRET)
    crafted = tmp_path / "crafted"
    shutil.copytree(run, crafted)
    (crafted / "meshes").mkdir()
    (crafted / "meshes" / "001_part.dae").write_text(collada(str(tmp_path / "secret.txt")))
    urdf = (crafted / "model.urdf").read_text()
    box = re.search(r'<box size="0.5 0.5 0.1" ?/>', urdf)
    assert box is not None
    (crafted / "model.urdf").write_text(urdf.replace(
        box.group(0), '<mesh filename="meshes/001_part.dae"/>', 1))
    err = _refused("replay", crafted, capsys)
    assert "mesh 'meshes/001_part.dae' names image files" in err
