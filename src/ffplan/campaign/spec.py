"""Campaign files (TOML, docs/scenario.md): planners × seeds × grid values → a list of runs.

```toml
scenario = "../scenarios/paper_planar.toml"   # relative to this file
planners = ["birrt", "rrt", "apf"]
seeds = 3                                      # a count (seeds 1..3) or a list
[overrides]                                    # optional: applied to every run
rrt_n_vertices = 65000
[grid]                                         # every combination of these values
n_vertices = [10000, 25000]
base_mass_scale = [0.5, 1.0, 1.5]
```

Grid and override keys name scenario entries: a ``[planner]`` key (``n_vertices``, ``k_bi``,
``u_rrt``, ``clearance``, ...; not ``algorithm`` or ``seed``, which ``planners`` and ``seeds``
give), one of the ``[robot]`` mass keys (``base_mass_scale``, ``base_mass``,
``base_inertia``), or any ``section.key`` (``tolerance.end_effector``, ``trajectory.duration``).
Every run's scenario is validated when the campaign is loaded, so a bad value fails at once.
A campaign holds at most ``MAX_RUNS`` runs (planners × seeds × grid points); more is refused,
naming the key with the most values, before any run is built.
"""

from __future__ import annotations

import copy
import hashlib
import itertools
import json
import math
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ffplan.errors import FfplanError, ScenarioError
from ffplan.scenario import SCENARIO_KEYS, Scenario, parse_scenario, planner_names, read_toml

_TOP_KEYS = {"scenario", "planners", "seeds", "grid", "overrides", "name", "description"}
_ROBOT_KEYS = ("base_mass_scale", "base_mass", "base_inertia")
_RUN_PLANNER_KEYS = ("algorithm", "seed")
#: runs in one campaign at most (table4, the largest of the paper's, has 88)
MAX_RUNS = 10_000


@dataclass(frozen=True)
class RunSpec:
    """One run of a campaign.

    Attributes:
        run_id: directory name under ``DIR/runs/`` (planner, seed and grid values).
        planner: ``birrt``, ``rrt`` or ``apf``.
        seed: planner seed.
        grid: the grid values of this run, in the campaign's key order.
        scenario_raw: the scenario as a TOML dict with the run's values applied.
        scenario_path: the scenario file (relative paths inside it resolve from its folder).
    """

    run_id: str
    planner: str
    seed: int
    grid: dict[str, Any]
    scenario_raw: dict[str, Any]
    scenario_path: Path

    @property
    def fingerprint(self) -> str:
        """SHA-256 of the run's resolved scenario: a finished run is reused only if it matches."""
        text = json.dumps(self.scenario_raw, sort_keys=True, default=str)
        return hashlib.sha256(text.encode()).hexdigest()[:16]

    def scenario(self) -> Scenario:
        """The validated scenario of this run."""
        return parse_scenario(copy.deepcopy(self.scenario_raw), self.scenario_path)


@dataclass(frozen=True)
class CampaignSpec:
    """A parsed campaign file.

    Attributes:
        path: the campaign file.
        name: campaign name (default: the file stem).
        scenario_path: the base scenario file.
        planners: planners in the file's order.
        seeds: seeds in the file's order.
        grid: grid keys and their values, in the file's order.
        overrides: values applied to every run.
        runs: every combination, planners outermost, then seeds, then the grid.
    """

    path: Path
    name: str
    scenario_path: Path
    planners: list[str]
    seeds: list[int]
    grid: dict[str, list[Any]]
    overrides: dict[str, Any]
    runs: list[RunSpec] = field(default_factory=list)


def grid_keys() -> list[str]:
    """Plain grid keys (``section.key`` forms are accepted too)."""
    planner = sorted(k for k in SCENARIO_KEYS["planner"] if k not in _RUN_PLANNER_KEYS)
    return [*_ROBOT_KEYS, *planner]


def _target(key: str, where: str) -> tuple[str, str]:
    """(section, key) of a grid or override key."""
    if "." in key:
        sect, name = key.split(".", 1)
        valid = SCENARIO_KEYS.get(sect)
        if not valid or name not in valid:
            raise ScenarioError(f"{where}: unknown scenario key {key!r}; use a [planner] key, "
                                f"{', '.join(_ROBOT_KEYS)}, or section.key with a valid key")
        if sect == "planner" and name in _RUN_PLANNER_KEYS:
            raise ScenarioError(f"{where}: {key!r} is set by 'planners' / 'seeds'")
        return sect, name
    if key in _ROBOT_KEYS:
        return "robot", key
    if key in _RUN_PLANNER_KEYS:
        raise ScenarioError(f"{where}: {key!r} is set by 'planners' / 'seeds', not the grid")
    if key in SCENARIO_KEYS["planner"]:
        return "planner", key
    raise ScenarioError(f"{where}: unknown grid key {key!r}; valid: {', '.join(grid_keys())} "
                        "(or section.key)")


def _value_text(value: Any) -> str:
    if isinstance(value, bool):
        return str(value).lower()
    if isinstance(value, float):
        return f"{value:g}"
    if isinstance(value, list):
        return "_".join(_value_text(v) for v in value)
    return str(value)


def run_id(planner: str, seed: int, grid: dict[str, Any]) -> str:
    """``<planner>-seed<NNN>[-<key>=<value>...]``, safe as a directory name."""
    parts = [planner, f"seed{seed:03d}"]
    parts += [f"{key}={_value_text(value)}" for key, value in grid.items()]
    return re.sub(r"[^A-Za-z0-9._=+-]", "_", "-".join(parts))


def _apply(raw: dict[str, Any], values: dict[str, Any]) -> None:
    for key, value in values.items():
        sect, name = _target(key, "<internal>")
        table = raw.setdefault(sect, {})
        if not isinstance(table, dict):
            raise ScenarioError(f"[{sect}] is not a table")
        table[name] = value


def load_campaign(path: str | Path) -> CampaignSpec:
    """Read and validate a campaign file and every run's scenario.

    Raises:
        ScenarioError: missing or malformed file, unknown keys or planners, bad values.
    """
    p = Path(path)
    data = read_toml(p, "campaign")
    for key in data:
        if key not in _TOP_KEYS:
            raise ScenarioError(f"{p}: {key}: unknown key; valid: {', '.join(sorted(_TOP_KEYS))}")
    scenario_path, base_raw = _base_scenario(p, data.get("scenario"))
    planners = _planners(p, data.get("planners", ["birrt"]))
    seeds = _seeds(data.get("seeds", 1), p)
    grid = _grid(p, data.get("grid", {}))
    overrides = data.get("overrides", {})
    if not isinstance(overrides, dict):
        raise ScenarioError(f"{p}: [overrides]: expected a table")
    for key in overrides:
        _target(key, f"{p}: [overrides] {key}")
        if key in grid:
            raise ScenarioError(f"{p}: [overrides] {key}: also in [grid]")
    name = data.get("name", p.stem)
    if not isinstance(name, str):
        raise ScenarioError(f"{p}: name: expected a string")
    _check_size(p, planners, seeds, grid)
    spec = CampaignSpec(p.resolve(), name, scenario_path, planners, seeds, grid,
                        dict(overrides))
    spec.runs.extend(_runs(p, spec, base_raw))
    return spec


def _base_scenario(p: Path, scen: Any) -> tuple[Path, dict[str, Any]]:
    """The campaign's scenario file and its TOML table."""
    if not isinstance(scen, str):
        raise ScenarioError(f"{p}: scenario: missing (the path of a scenario file)")
    scenario_path = (p.parent / scen).resolve()
    if not scenario_path.is_file():
        raise ScenarioError(f"{p}: scenario: file not found: {scenario_path}")
    return scenario_path, read_toml(scenario_path, "scenario")


def _planners(p: Path, planners: Any) -> list[str]:
    """``planners``: names of the planner registry, each once."""
    valid = planner_names()
    if isinstance(planners, str):
        planners = [planners]
    if not isinstance(planners, list) or not planners:
        raise ScenarioError(f"{p}: planners: expected a non-empty list of {', '.join(valid)}")
    for name in planners:
        if name not in valid:
            raise ScenarioError(f"{p}: planners: unknown planner {name!r}; valid: "
                                f"{', '.join(valid)}")
    if len(set(planners)) != len(planners):
        raise ScenarioError(f"{p}: planners: repeated planner")
    return list(planners)


def _grid(p: Path, grid_raw: Any) -> dict[str, list[Any]]:
    """``[grid]``: scenario keys and their non-empty lists of values."""
    if not isinstance(grid_raw, dict):
        raise ScenarioError(f"{p}: [grid]: expected a table of lists")
    grid: dict[str, list[Any]] = {}
    for key, values in grid_raw.items():
        _target(key, f"{p}: [grid] {key}")
        if not isinstance(values, list) or not values:
            raise ScenarioError(f"{p}: [grid] {key}: expected a non-empty list of values")
        grid[key] = values
    return grid


def _runs(p: Path, spec: CampaignSpec, base_raw: dict[str, Any]) -> list[RunSpec]:
    """Every combination (planners outermost, then seeds, then the grid), each validated."""
    runs: list[RunSpec] = []
    seen: dict[str, str] = {}
    grid = spec.grid
    combos = list(itertools.product(*grid.values())) if grid else [()]
    for planner, seed, combo in itertools.product(spec.planners, spec.seeds, combos):
        values = dict(zip(grid, combo, strict=True))
        raw = copy.deepcopy(base_raw)
        _apply(raw, spec.overrides)
        _apply(raw, values)
        raw.setdefault("planner", {})
        raw["planner"]["algorithm"] = planner
        raw["planner"]["seed"] = seed
        rid = run_id(planner, seed, values)
        if rid in seen:
            raise ScenarioError(f"{p}: [grid]: values {values} and {seen[rid]} give the "
                                f"same run id {rid!r}")
        seen[rid] = str(values)
        run = RunSpec(rid, planner, seed, values, raw, spec.scenario_path)
        try:
            run.scenario()
        except FfplanError as err:
            detail = ", ".join(f"{k} = {v!r}" for k, v in values.items())
            raise ScenarioError(f"{p}: run {rid}{' (' + detail + ')' if detail else ''}:"
                                f" {err}") from err
        runs.append(run)
    return runs


def _check_size(p: Path, planners: list[str], seeds: list[int],
                grid: dict[str, list[Any]]) -> None:
    """Refuse more than ``MAX_RUNS`` runs, naming the key with the most values."""
    sizes = {"planners": len(planners), "seeds": len(seeds)} | {
        f"[grid] {k}": len(v) for k, v in grid.items()}
    total = math.prod(sizes.values())
    if total > MAX_RUNS:
        key = max(sizes, key=lambda k: sizes[k])
        shown = " × ".join(f"{n} ({k})" for k, n in sizes.items())
        raise ScenarioError(f"{p}: {key}: {shown} = {total} runs; a campaign holds at most "
                            f"{MAX_RUNS}")


def _seeds(value: Any, p: Path) -> list[int]:
    if isinstance(value, bool):
        raise ScenarioError(f"{p}: seeds: expected a count or a list of integers")
    if isinstance(value, int):
        if not 1 <= value <= MAX_RUNS:
            got = str(value) if abs(value) < 10**12 else "a count beyond ±10^12"
            raise ScenarioError(f"{p}: seeds: the count must be between 1 and {MAX_RUNS} (the "
                                f"runs of one campaign at most), got {got}")
        return list(range(1, value + 1))
    if (isinstance(value, list) and value
            and all(isinstance(s, int) and not isinstance(s, bool) and s >= 0 for s in value)):
        if len(set(value)) != len(value):
            raise ScenarioError(f"{p}: seeds: repeated seed")
        return list(value)
    raise ScenarioError(f"{p}: seeds: expected a count ≥ 1 or a non-empty list of integers ≥ 0,"
                        f" got {value!r}")
