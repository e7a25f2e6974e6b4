"""Start time of the command line: ``ffplan --help``, ``ffplan info``, ``ffplan info --gap``.

    python benchmarks/startup.py               # 10 runs of each command
    python benchmarks/startup.py --runs 20
    git archive COMMIT src models | tar -x -C /tmp/before
    python benchmarks/startup.py --compare /tmp/before   # against another tree, interleaved

Each command runs as its own process (``python -m ffplan ...``, what the console script runs),
``--runs`` times, after one unmeasured run (numba's cache and the OS file cache warm). With
``--compare`` the other tree (its ``src`` put first on ``PYTHONPATH``) runs each command
right after this one, so that both meet the same load. The table gives the median and the
fastest wall time and, from one more run in a probe, the libraries the command imported
(Pinocchio, coal, numba, scipy, ...) and how many of ffplan's modules. The floor, timed in
the same loop, is the interpreter with numpy (``python -c "import numpy"``). Prints the table
and the load, and writes benchmarks/results/startup.json.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SCENARIO = ROOT / "models" / "scenarios" / "paper_planar.toml"
COMMANDS: dict[str, list[str]] = {
    "ffplan --help": ["--help"],
    "ffplan info paper_planar_2dof": ["info", "paper_planar_2dof"],
    "ffplan info --gap paper_planar.toml": ["info", "--gap", str(SCENARIO)],
}
HEAVY = ("pinocchio", "coal", "numba", "scipy", "daqp", "toppra", "yourdfpy", "trimesh",
         "matplotlib", "meshcat")
#: runs the command in this process and prints what it imported (stdout of the command hidden)
PROBE = """
import contextlib, io, json, sys
from ffplan.cli import main
with contextlib.redirect_stdout(io.StringIO()):
    code = main(sys.argv[1:])
names = list(sys.modules)
print(json.dumps({"exit": code,
                  "heavy": sorted({n.split(".")[0] for n in names} & set(%r)),
                  "ffplan_modules": sum(n.startswith("ffplan") for n in names)}))
"""


def tree_env(src: Path | None) -> dict[str, str]:
    """The environment that imports ffplan from ``src`` (None: the installed tree)."""
    env = dict(os.environ)
    if src is not None:
        env["PYTHONPATH"] = os.pathsep.join([str(src / "src"), env.get("PYTHONPATH", "")])
    return env


def wall_time(argv: list[str], src: Path | None) -> float:
    """Wall seconds of one run of a process (``src``: the ffplan tree to import)."""
    env = tree_env(src)
    t0 = time.perf_counter()
    subprocess.run(argv, cwd=ROOT, env=env, stdout=subprocess.DEVNULL,
                   stderr=subprocess.DEVNULL, check=False)
    return time.perf_counter() - t0


def probe(args: list[str], src: Path | None) -> dict[str, object]:
    """The exit code, the heavy libraries and the count of ffplan modules a command imports."""
    env = tree_env(src)
    done = subprocess.run([sys.executable, "-c", PROBE % (HEAVY,), *args], cwd=ROOT, env=env,
                          capture_output=True, text=True, check=True)
    return json.loads(done.stdout.strip().splitlines()[-1])


def main() -> None:
    """Time the commands; print the table; write the JSON."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    ap.add_argument("--runs", type=int, default=10)
    ap.add_argument("--compare", type=Path, default=None, metavar="TREE",
                    help="another ffplan tree (with src/ and models/) to time beside this one")
    ap.add_argument("--out", type=Path, default=ROOT / "benchmarks" / "results" / "startup.json")
    args = ap.parse_args()
    trees: dict[str, Path | None] = {"this tree": None}
    if args.compare is not None:
        trees["compare"] = args.compare.resolve()
    load_before = os.getloadavg()
    floor = [sys.executable, "-c", "import numpy"]
    rows: list[dict[str, object]] = []
    for name, cmd in {"python -c 'import numpy'": None, **COMMANDS}.items():
        argv = floor if cmd is None else [sys.executable, "-m", "ffplan", *cmd]
        times: dict[str, list[float]] = {tree: [] for tree in trees}
        for k in range(args.runs + 1):
            for tree, src in trees.items():
                t = wall_time(argv, src)
                if k:
                    times[tree].append(t)
        for tree, src in trees.items():
            row: dict[str, object] = {"command": name, "tree": str(src or ROOT),
                                      "times_s": times[tree]}
            if cmd is not None:
                row.update(probe(cmd, src))
            rows.append(row)
            if cmd is None:
                break  # the floor does not depend on the tree
    load_after = os.getloadavg()
    print(f"{'command':38s} {'tree':10s} {'median s':>9s} {'min s':>7s}  imports")
    for row in rows:
        times = row["times_s"]
        assert isinstance(times, list)
        tree = "compare" if row["tree"] != str(ROOT) else "this"
        extra = ""
        if "exit" in row:
            heavy = ", ".join(row["heavy"]) or "no heavy library"  # type: ignore[arg-type]
            extra = f"{heavy}; {row['ffplan_modules']} ffplan modules; exit {row['exit']}"
        print(f"{row['command']:38s} {tree:10s} {statistics.median(times):9.3f} "
              f"{min(times):7.3f}  {extra}")
    print(f"{args.runs} runs each; load average (1, 5, 15 min) before "
          f"{', '.join(f'{v:.2f}' for v in load_before)}, after "
          f"{', '.join(f'{v:.2f}' for v in load_after)}; {os.cpu_count()} cores")
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps({"runs": args.runs, "load_before": load_before,
                                    "load_after": load_after, "rows": rows}, indent=1) + "\n")


if __name__ == "__main__":
    main()
