"""Every bad input: exit 2, one line on stderr naming the file, section and key; nothing written.

A table of bad scenarios, model files, mesh obstacles and command lines (issue 13), each run
through ``ffplan plan`` in-process with file-descriptor capture, so that the C++ parsers' own
output (urdfdom, assimp) would show up as extra lines.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path

import pytest

from ffplan.cli import main

ROOT = Path(__file__).resolve().parents[2]
PAPER = (ROOT / "models" / "scenarios" / "paper_planar.toml").read_text()
BASE = PAPER.replace("n_vertices = 50000", "n_vertices = 50\nbatch_size = 8")
URDF = (ROOT / "models" / "paper_planar_2dof.urdf").read_text()
TRIANGLE_OBJ = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"


def sub(old: str, new: str, text: str = BASE) -> str:
    assert old in text, old
    return text.replace(old, new, 1)


def robot_urdf(urdf: str = "arm.urdf") -> str:
    return sub('model = "paper_planar_2dof"', f'urdf = "{urdf}"')


def mesh_obstacle(file: str, extra: str = "") -> str:
    return BASE + f'\n[[obstacles]]\nshape = "mesh"\nfile = "{file}"\ncenter = [2.0, 2.0]\n{extra}'


def planner(line: str) -> str:
    return sub("seed = 1", f"seed = 1\n{line}")


@dataclass
class Case:
    """A bad input: the scenario text (None: no file), extra files, arguments, expected text."""

    scenario: str | bytes | None
    expect: tuple[str, ...]
    files: dict[str, str | bytes] = field(default_factory=dict)
    args: tuple[str, ...] = ()
    outdir: str = "out"
    scenario_name: str = "s.toml"
    dirs: tuple[str, ...] = ()
    cwd: str | None = None


LONG = "x" * 300
DIGITS_400 = "9" * 400
CASES: dict[str, Case] = {
    # the scenario file itself
    "missing file": Case(None, ("not found",)),
    "scenario is a directory": Case(None, ("is a directory",), dirs=("s.toml",)),
    "malformed TOML": Case("this is [not toml", ("malformed TOML",)),
    "Latin-1 text": Case(BASE.encode("ascii", "replace").replace(b"# Section", b"# Secci\xf3n"),
                         ("not UTF-8",)),
    "binary file": Case(b"\x00\x01\x02binary\xff", ("binary",)),
    "empty file": Case("", ("[robot]",)),
    "scenario name too long": Case(None, ("name too long",), scenario_name=f"{LONG}.toml"),
    # [robot]
    "unknown section": Case(BASE + "\n[extra]\na = 1\n", ("[extra]", "unknown section")),
    "unknown planner key": Case(planner("bogus = 1"), ("[planner] bogus", "valid:")),
    "unknown robot key": Case(sub("[robot]", "[robot]\nmass = 3"), ("[robot] mass",)),
    "model and urdf": Case(sub("[robot]", '[robot]\nurdf = "a.urdf"'), ("[robot]", "not both")),
    "unknown model": Case(sub('"paper_planar_2dof"', '"nope"'), ("[robot] model", "nope")),
    "urdf missing": Case(robot_urdf(), ("[robot] urdf", "not found")),
    "urdf is a directory": Case(robot_urdf(), ("[robot] urdf", "directory"), dirs=("arm.urdf",)),
    "urdf path too long": Case(robot_urdf(f"{LONG}.urdf"), ("[robot] urdf", "too long")),
    "urdf is text": Case(robot_urdf(), ("[robot] urdf", "cannot parse"),
                         files={"arm.urdf": "hello, not xml\n"}),
    "urdf truncated": Case(robot_urdf(), ("[robot] urdf", "cannot parse"),
                           files={"arm.urdf": URDF[:700]}),
    "urdf NaN limit": Case(robot_urdf(), ("[robot] urdf", "nan"),
                           files={"arm.urdf": URDF.replace('upper="2.6179938779914944"',
                                                           'upper="nan"', 1)}),
    "urdf NaN mass": Case(robot_urdf(), ("[robot] urdf", "link_1", "not finite"),
                          files={"arm.urdf": URDF.replace('<mass value="4.5"/>',
                                                          '<mass value="nan"/>', 1)}),
    "urdf random bytes": Case(robot_urdf(), ("[robot] urdf",),
                              files={"arm.urdf": os.urandom(200) + b"\x00"}),
    "urdf lower above upper": Case(
        robot_urdf() + "", ("[robot] urdf", "lower limit is not below"),
        files={"arm.urdf": URDF.replace('lower="-2.6179938779914944" upper="2.6179938779914944"',
                                        'lower="2.6" upper="-2.6"', 1)}),
    "urdf negative root mass": Case(robot_urdf(), ("[robot] urdf", "negative mass"),
                                    files={"arm.urdf": URDF.replace('<mass value="60', '<mass '
                                                                    'value="-60', 1)}),
    "unknown base kind": Case(sub("[robot]", '[robot]\nbase = "spherical"'), ("[robot] base",)),
    "unknown end-effector frame": Case(sub("[robot]", '[robot]\nend_effector = "tool0"'),
                                       ("[robot] end_effector", "tool0")),
    "end effector not a name": Case(sub("[robot]", "[robot]\nend_effector = 5"),
                                    ("[robot] end_effector",)),
    "negative base mass": Case(sub("[robot]", "[robot]\nbase_mass = -60.0"),
                               ("[robot] base_mass", "> 0")),
    "zero base mass": Case(sub("[robot]", "[robot]\nbase_mass = 0"), ("[robot] base_mass",)),
    "base mass a string": Case(sub("[robot]", '[robot]\nbase_mass = "heavy"'),
                               ("[robot] base_mass",)),
    "base mass nan": Case(sub("[robot]", "[robot]\nbase_mass = nan"), ("[robot] base_mass",)),
    "base inertia strings": Case(sub("[robot]", '[robot]\nbase_inertia = ["a", "b", "c"]'),
                                 ("[robot] base_inertia",)),
    "base inertia ragged": Case(sub("[robot]", "[robot]\nbase_inertia = [[1, 2], [3]]"),
                                ("[robot] base_inertia",)),
    "base inertia negative": Case(sub("[robot]", "[robot]\nbase_inertia = -1.0"),
                                  ("[robot] base_inertia", "positive definite")),
    "base inertia indefinite": Case(
        sub("[robot]", "[robot]\nbase_inertia = [[1, 0, 0], [0, 1, 0], [0, 0, -1]]"),
        ("[robot] base_inertia", "positive definite")),
    "base inertia asymmetric": Case(
        sub("[robot]", "[robot]\nbase_inertia = [[1, 0.5, 0], [0, 1, 0], [0, 0, 1]]"),
        ("[robot] base_inertia", "symmetric")),
    "base mass scale zero": Case(sub("[robot]", "[robot]\nbase_mass_scale = 0"),
                                 ("[robot] base_mass_scale",)),
    "base mass scale inf": Case(sub("[robot]", "[robot]\nbase_mass_scale = inf"),
                                ("[robot] base_mass_scale",)),
    # [start]
    "start joints missing": Case(sub("joints = [0.982, -2.608]", ""), ("[start] joints",)),
    "start joints wrong length": Case(sub("joints = [0.982, -2.608]", "joints = [0.982]"),
                                      ("[start] joints", "expected 2")),
    "start joints a string": Case(sub("joints = [0.982, -2.608]", 'joints = "up"'),
                                  ("[start] joints",)),
    "start joints nan": Case(sub("joints = [0.982, -2.608]", "joints = [nan, -2.608]"),
                             ("[start] joints", "finite")),
    "start outside limits": Case(sub("joints = [0.982, -2.608]", "joints = [2.9, -2.608]"),
                                 ("[start] joints", "outside its limits")),
    "start in collision": Case(sub("center = [0.895, 0.025]", "center = [0.72, 0.2]"),
                               ("[start]", "collides")),
    "start attitude of a 3D base": Case(sub("base_attitude = [0.0]", "base_attitude = [0, 0, 0]"),
                                        ("[start] base_attitude", "expected 1")),
    # [goal]
    "goal neither joints nor end effector": Case(sub("end_effector = [1.2, -0.1]", ""),
                                                 ("[goal]", "end_effector")),
    "goal joints and end effector": Case(
        sub("end_effector = [1.2, -0.1]", "end_effector = [1.2, -0.1]\njoints = [0.1, -1.5]"),
        ("[goal] joints", "not both")),
    "goal end effector wrong length": Case(
        sub("end_effector = [1.2, -0.1]", "end_effector = [1.2, -0.1, 0.0]"),
        ("[goal] end_effector", "expected 2")),
    "goal unreachable": Case(sub("end_effector = [1.2, -0.1]", "end_effector = [3.0, -0.1]"),
                             ("[goal] end_effector", "out of reach")),
    "goal inside the obstacle": Case(
        sub("end_effector = [1.2, -0.1]", "end_effector = [0.895, 0.025]"),
        ("[goal] end_effector", "collides")),
    "goal attitude missing": Case(sub("base_attitude = [0.349]", ""), ("[goal] base_attitude",)),
    "goal joints wrong length": Case(
        sub("end_effector = [1.2, -0.1]", "joints = [0.1, -1.5, 0.2]"), ("[goal] joints",)),
    "goal joints outside limits": Case(
        sub("end_effector = [1.2, -0.1]", "joints = [0.1, -3.1]"), ("[goal]", "limits")),
    "goal end-effector attitude with joints": Case(
        sub("end_effector = [1.2, -0.1]", "joints = [0.137, -1.521]\nend_effector_attitude = 0"),
        ("[goal] end_effector_attitude",)),
    "goal joints are the start": Case(
        sub("end_effector = [1.2, -0.1]", "joints = [0.982, -2.608]",
            sub("base_attitude = [0.349]", "base_attitude = [0.0]")),
        ("[goal] joints", "already meets the goal", "no motion")),
    "goal end effector at the start": Case(
        sub("end_effector = [1.2, -0.1]", "end_effector = [0.7001, -0.1001]",
            sub("base_attitude = [0.349]", "base_attitude = [0.0]")),
        ("[goal] end_effector", "already meets the goal")),
    # [tolerance]
    "zero tolerance": Case(sub("end_effector = 0.01", "end_effector = 0"),
                           ("[tolerance] end_effector", "> 0")),
    "negative attitude tolerance": Case(sub("base_attitude = 0.5", "base_attitude = -1"),
                                        ("[tolerance] base_attitude",)),
    "tolerance a string": Case(sub("end_effector = 0.01", 'end_effector = "tight"'),
                               ("[tolerance] end_effector",)),
    # [[obstacles]]
    "obstacles not a list": Case(BASE.split("[[obstacles]]")[0] + "obstacles = 5\n" +
                                 "[planner]" + BASE.split("[planner]")[1], ("obstacles",)),
    "unknown obstacle shape": Case(sub('shape = "box"', 'shape = "torus"'),
                                   ("[obstacles #1] shape", "torus")),
    "obstacle without center": Case(sub("center = [0.895, 0.025]", ""),
                                    ("[obstacles #1] center",)),
    "obstacle center 3D": Case(sub("center = [0.895, 0.025]", "center = [0.895, 0.025, 0]"),
                               ("[obstacles #1] center", "expected 2")),
    "box of size zero": Case(sub("size = [0.1, 0.1]", "size = [0.0, 0.1]"),
                             ("[obstacles #1] size", "> 0")),
    "sphere of radius zero": Case(BASE + '\n[[obstacles]]\nshape = "sphere"\ncenter = [2, 2]\n'
                                  "radius = 0\n", ("[obstacles #2] radius",)),
    "sphere with a size": Case(BASE + '\n[[obstacles]]\nshape = "sphere"\ncenter = [2, 2]\n'
                               "radius = 0.1\nsize = [1, 1]\n", ("[obstacles #2] size",)),
    "obstacle rotation 3D": Case(sub("size = [0.1, 0.1]", "size = [0.1, 0.1]\nrotation = [0, 0, 0]"
                                     ), ("[obstacles #1] rotation",)),
    "obstacle name a number": Case(sub("size = [0.1, 0.1]", "size = [0.1, 0.1]\nname = 5"),
                                   ("[obstacles #1] name",)),
    "mesh file missing": Case(mesh_obstacle("nowhere.stl"), ("[obstacles #2] file", "not found")),
    "mesh is /etc/passwd": Case(mesh_obstacle("/etc/passwd"), ("[obstacles #2] file", "STL")),
    "mesh is a text file": Case(mesh_obstacle("notes.obj"), ("[obstacles #2] file", "mesh"),
                                files={"notes.obj": "private notes\nnot a mesh\n"}),
    "mesh is random bytes": Case(mesh_obstacle("noise.stl"), ("[obstacles #2] file",),
                                 files={"noise.stl": os.urandom(300)}),
    "mesh is an empty obj": Case(mesh_obstacle("empty.obj"), ("[obstacles #2] file",),
                                 files={"empty.obj": ""}),
    "mesh is a directory": Case(mesh_obstacle("dir.obj"), ("[obstacles #2] file",),
                                dirs=("dir.obj",)),
    "mesh scale zero": Case(mesh_obstacle("tri.obj", "scale = [0, 0, 0]\n"),
                            ("[obstacles #2] scale", "> 0"), files={"tri.obj": TRIANGLE_OBJ}),
    "mesh scale negative": Case(mesh_obstacle("tri.obj", "scale = [1, -1, 1]\n"),
                                ("[obstacles #2] scale",), files={"tri.obj": TRIANGLE_OBJ}),
    # [planner]
    "zero vertices": Case(sub("n_vertices = 50", "n_vertices = 0"), ("[planner] n_vertices",)),
    "vertices a string": Case(sub("n_vertices = 50", 'n_vertices = "many"'),
                              ("[planner] n_vertices",)),
    "fractional vertices": Case(sub("n_vertices = 50", "n_vertices = 1.5"),
                                ("[planner] n_vertices", "integer")),
    "a trillion vertices": Case(sub("n_vertices = 50", "n_vertices = 1_000_000_000_000"),
                                ("[planner] n_vertices", "memory")),
    "a billion per batch": Case(sub("batch_size = 8", "batch_size = 1_000_000_000"),
                                ("[planner] batch_size", "memory")),
    "points test with 1e9 points": Case(planner('collision = "points"\nh_rrt = 1_000_000_000')
                                        .replace("h_rrt = 10\n", ""), ("[planner] h_rrt",)),
    "odd k_rk": Case(sub("k_rk = 10", "k_rk = 9"), ("[planner] k_rk", "even")),
    "k_rk 1e8": Case(sub("k_rk = 10", "k_rk = 100_000_000"), ("[planner] k_rk",)),
    "zero t_rk": Case(sub("t_rk = 0.01", "t_rk = 0"), ("[planner] t_rk",)),
    "positive damping": Case(sub("g_rrt = -5.0", "g_rrt = 5.0"), ("[planner] g_rrt", "< 0")),
    "unstable damping": Case(sub("g_rrt = -5.0", "g_rrt = -1e6"), ("[planner] g_rrt", "unstable")),
    "u_rrt 1e30": Case(sub("u_rrt = 0.5", "u_rrt = 1e30"), ("[planner] u_rrt",)),
    "zeta of 3": Case(sub("zeta = [0.0, 0.0, 1.0, 1.0]", "zeta = [0, 1, 1]"), ("[planner] zeta",)),
    "negative zeta": Case(sub("zeta = [0.0, 0.0, 1.0, 1.0]", "zeta = [0, 0, -1, 1]"),
                          ("[planner] zeta",)),
    "zeta without position terms": Case(sub("zeta = [0.0, 0.0, 1.0, 1.0]", "zeta = [1, 1, 0, 0]"),
                                        ("[planner] zeta",)),
    "negative seed": Case(sub("seed = 1", "seed = -1"), ("[planner] seed",)),
    "unknown planner": Case(sub('algorithm = "birrt"', 'algorithm = "magic"'),
                            ("[planner] algorithm", "magic")),
    "unknown collision method": Case(planner('collision = "lasers"'), ("[planner] collision",)),
    "negative clearance": Case(planner("clearance = -0.01"), ("[planner] clearance", "≥ 0")),
    "start within the clearance": Case(planner("clearance = 0.3"), ("[start]", "clearance")),
    "zero smoothing window": Case(planner("smoothing_window = 0"), ("[planner] smoothing_window",)),
    "zero attitude range": Case(planner("attitude_range_deg = 0"),
                                ("[planner] attitude_range_deg",)),
    "attitude range past 180": Case(planner("attitude_range_deg = 500"),
                                    ("[planner] attitude_range_deg", "180")),
    "negative joint rate range": Case(planner("joint_rate_range = -1"),
                                      ("[planner] joint_rate_range",)),
    "negative control subset": Case(planner("control_subset = -1"), ("[planner] control_subset",)),
    "control subset past 2^n": Case(planner("control_subset = 5"),
                                    ("[planner] control_subset", "2^2")),
    "exact arrival a string": Case(planner('exact_arrival = "yes"'), ("[planner] exact_arrival",)),
    "self collision a number": Case(planner("self_collision = 1"), ("[planner] self_collision",)),
    "zero rrt vertices": Case(planner("rrt_n_vertices = 0"), ("[planner] rrt_n_vertices",)),
    # [limits], [trajectory], top level
    "torque limits wrong length": Case(BASE + "\n[limits]\ntorque = [1.0]\n", ("[limits] torque",)),
    "negative torque limit": Case(BASE + "\n[limits]\ntorque = [1.0, -1.0]\n",
                                  ("[limits] torque", "> 0")),
    "zero duration": Case(BASE + "\n[trajectory]\nduration = 0\n", ("[trajectory] duration",)),
    "zero sample_dt": Case(BASE + "\n[trajectory]\nsample_dt = 0\n", ("[trajectory] sample_dt",)),
    "sample_dt 1e-9": Case(BASE + "\n[trajectory]\nsample_dt = 1e-9\n",
                           ("[trajectory] sample_dt", "memory")),
    "name a number": Case(sub('name = "paper_planar"', "name = 5"), ("name",)),
    # numbers too large for the float arithmetic behind them (issue 20, item 13)
    "400-digit n_vertices": Case(sub("n_vertices = 50", f"n_vertices = {DIGITS_400}"),
                                 ("[planner] n_vertices", "2**53", "400-digit")),
    "400-digit t_rk": Case(sub("t_rk = 0.01", f"t_rk = {DIGITS_400}"), ("[planner] t_rk", "≤ 1")),
    "400-digit base_inertia": Case(sub("[robot]", f"[robot]\nbase_inertia = {DIGITS_400}"),
                                   ("[robot] base_inertia", "finite")),
    "400-digit start joint": Case(sub("joints = [0.982, -2.608]",
                                      f"joints = [0.982, {DIGITS_400}]"), ("[start] joints",)),
    "t_rk 1e300": Case(sub("t_rk = 0.01", "t_rk = 1e300"), ("[planner] t_rk", "≤ 1 (s)")),
    "duration 1e300": Case(BASE + "\n[trajectory]\nduration = 1e300\n",
                           ("[trajectory] duration", "≤ 600 (s)")),
    "zeta 1e308": Case(sub("zeta = [0.0, 0.0, 1.0, 1.0]", "zeta = [0, 0, 1e308, 1e308]"),
                       ("[planner] zeta", "≤ 1e+06")),
    "joint rate range 1e300": Case(planner("joint_rate_range = 1e300"),
                                   ("[planner] joint_rate_range", "≤ 1000")),
    "sample_dt 1e300": Case(BASE + "\n[trajectory]\nsample_dt = 1e300\n",
                            ("[trajectory] sample_dt", "≤ 0.1 (s)")),
    "start attitude 1e300": Case(sub("base_attitude = [0.0]", "base_attitude = [1e300]"),
                                 ("[start] base_attitude", "±1000 rad")),
    "goal attitude 1e300": Case(sub("base_attitude = [0.349]", "base_attitude = [-1e300]"),
                                ("[goal] base_attitude", "±1000 rad")),
    "obstacle rotation 1e300": Case(sub("size = [0.1, 0.1]", "size = [0.1, 0.1]\nrotation = 1e300"),
                                    ("[obstacles #1] rotation",)),
    "TOML nested 500 deep": Case("x = " + "[" * 500 + "]" * 500 + "\n" + BASE,
                                 ("malformed TOML", "nested")),
    # the command line and the output location
    "negative --seed": Case(BASE, ("--seed",), args=("--seed", "-1")),
    "zero --n-vertices": Case(BASE, ("--n-vertices",), args=("--n-vertices", "0")),
    "one --n-vertices": Case(BASE, ("--n-vertices", "≥ 2"), args=("--n-vertices", "1")),
    "--seed of 31 digits": Case(BASE, ("--seed", "2**53"), args=("--seed", "1" + "0" * 30)),
    "--n-vertices of 31 digits": Case(BASE, ("--n-vertices", "2**53"),
                                      args=("--n-vertices", "1" + "0" * 30)),
    "one vertex per tree": Case(sub("n_vertices = 50", "n_vertices = 1"),
                                ("[planner] n_vertices", "≥ 2")),
    "--seed not a number": Case(BASE, ("--seed",), args=("--seed", "abc")),
    "--planner unknown": Case(BASE, ("--planner",), args=("--planner", "magic")),
    "output name of 300 characters": Case(BASE, ("-o", "too long"), outdir=LONG),
    "output under /dev/null": Case(BASE, ("/dev/null",), outdir="/dev/null/x"),
    "output under a file": Case(BASE, ("not a directory",), outdir="afile/x",
                                files={"afile": "mine"}),
    "output is a file": Case(BASE, ("not a directory",), outdir="afile", files={"afile": "mine"}),
    "output holds a thesis": Case(BASE, ("not an ffplan run directory",), outdir="thesis",
                                  files={"thesis/thesis.txt": "years of work"},
                                  args=("--overwrite",)),
    "output is the current directory": Case(BASE, ("current directory",), outdir=".",
                                            args=("--overwrite",), cwd="work",
                                            files={"work/notes.txt": "mine"}),
    "output holds the current directory": Case(BASE, ("current directory",), outdir="..",
                                               args=("--overwrite",), cwd="work",
                                               files={"work/notes.txt": "mine"}),
}


def _tree(root: Path) -> dict[str, bytes | None]:
    return {str(p.relative_to(root)): (p.read_bytes() if p.is_file() else None)
            for p in sorted(root.rglob("*"))}


def test_the_table_is_large_enough() -> None:
    assert len(CASES) >= 60


@pytest.mark.parametrize("name", list(CASES))
def test_bad_input(name: str, tmp_path: Path, capfd: pytest.CaptureFixture[str],
                   monkeypatch: pytest.MonkeyPatch) -> None:
    case = CASES[name]
    for d in case.dirs:
        (tmp_path / d).mkdir(parents=True)
    for rel, content in case.files.items():
        (tmp_path / rel).parent.mkdir(parents=True, exist_ok=True)
        if isinstance(content, bytes):
            (tmp_path / rel).write_bytes(content)
        else:
            (tmp_path / rel).write_text(content)
    scenario = tmp_path / case.scenario_name
    if isinstance(case.scenario, bytes):
        scenario.write_bytes(case.scenario)
    elif isinstance(case.scenario, str):
        scenario.write_text(case.scenario)
    if case.cwd:
        monkeypatch.chdir(tmp_path / case.cwd)
    before = _tree(tmp_path)
    outdir = case.outdir if case.outdir.startswith("/") or case.cwd else str(tmp_path / case.outdir)
    code = main(["plan", str(scenario), "-o", outdir, "--quiet", *case.args])
    out, err = capfd.readouterr()
    lines = err.strip().splitlines()
    assert code == 2, err
    assert len(lines) == 1, err
    assert lines[0].startswith("ffplan: error:") and "Traceback" not in err
    for text in case.expect:
        assert text in lines[0], lines[0]
    if case.scenario is not None and not case.args and case.outdir == "out":
        assert scenario.name[:50] in lines[0]  # the file is named
    assert out == ""
    assert _tree(tmp_path) == before, "something was written"
