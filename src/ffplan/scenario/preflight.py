"""Checks before planning: memory and time estimates, and settings the model cannot run.

:func:`preflight` loads the scenario's model (no geometry beyond collision, tens of ms) and,
before anything large is allocated:

- estimates the memory the plan needs from ``n_vertices`` (trees and their nearest-neighbour
  index), ``batch_size`` × candidate controls (the propagation and collision buffers, with
  ``h_rrt`` points per link for ``collision = "points"``) and ``sample_dt`` (the trajectory
  samples of a path of up to :data:`PATH_EXTENSIONS` extensions), and refuses a plan past
  :data:`MEMORY_BOUND_BYTES` or past the memory the machine has available, naming the key
  that takes the most;
- estimates the time of the tree growth (shown with the progress bar);
- refuses a ``u_rrt`` so large that one bang-bang phase moves the joints further than their
  whole range (no candidate could ever stay within the limits, so the trees could not grow),
  and a ``control_subset`` larger than the 2^n sign vectors.

The estimates are deliberately coarse (calibrated on the bundled models, see
``benchmarks/plan_paper.py``): they are there to refuse what cannot fit, not to predict.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ffplan.errors import ScenarioError
from ffplan.planning.registry import traits
from ffplan.robot.chaser import ChaserModel, apply_base_overrides, load_chaser
from ffplan.scenario import Scenario

#: planning memory ffplan refuses to go past, whatever the machine has (bytes)
MEMORY_BOUND_BYTES = 64 * 2**30
#: path length (extensions of k_rk RK4 steps) assumed for the trajectory's memory estimate
PATH_EXTENSIONS = 2000
#: bytes per tree vertex beyond its state and embedding (parents, controls, index, sets)
_VERTEX_OVERHEAD_B = 200
#: memory of the interpreter and libraries before planning (bytes)
_BASELINE_B = 250 * 2**20
#: time per forward-dynamics evaluation inside a batched RK4 stage (s), per velocity DoF, and
#: the factor for nearest neighbours, collision and the rest (README "Speed")
_ABA_S_PER_NV, _ABA_S, _OTHER_FACTOR = 0.1e-6, 0.2e-6, 1.5
#: time of one coal pair test at one state (s; the paper model against boxes), for the
#: obstacles beyond the calibration's one
_PAIR_S = 0.7e-6


@dataclass(frozen=True)
class Estimate:
    """What a plan is expected to take.

    Attributes:
        memory_bytes: total (bytes).
        parts: key → bytes of the part it drives (``[planner] n_vertices``, ...).
        growth_s: tree growth (s), at the calibration machine's speed.
    """

    memory_bytes: int
    parts: dict[str, int]
    growth_s: float

    def text(self) -> str:
        """``≈ 17 s, 120 MB``."""
        return f"≈ {format_seconds(self.growth_s)}, {format_bytes(self.memory_bytes)}"


def format_bytes(n: float) -> str:
    """``1.5 GB``-style size."""
    for unit in ("B", "kB", "MB", "GB", "TB"):
        if abs(n) < 1000 or unit == "TB":
            return f"{n:.0f} {unit}" if unit == "B" else f"{n:.3g} {unit}"
        n /= 1000
    return f"{n:.3g} TB"  # pragma: no cover - the loop returns


def format_seconds(s: float) -> str:
    """``45 s``, ``12 min``, ``3.2 h``, ``41 days``."""
    if s < 90:
        return f"{s:.2g} s" if s < 10 else f"{s:.0f} s"
    if s < 5400:
        return f"{s / 60:.0f} min"
    if s < 3 * 86400:
        return f"{s / 3600:.2g} h"
    return f"{s / 86400:.3g} days"


def available_memory_bytes() -> int | None:
    """MemAvailable of /proc/meminfo (bytes), None where it is not known."""
    return _proc_kib("/proc/meminfo", "MemAvailable:")


def memory_limits() -> dict[str, int]:
    """What this process may still allocate (bytes), by what limits it.

    The machine's ``MemAvailable``, the room left under the address-space limit
    (``ulimit -v``, RLIMIT_AS) and under the memory limit of the process's cgroup (v2
    ``memory.max``, v1 ``memory.limit_in_bytes``); the ones that are known.
    """
    out: dict[str, int] = {}
    available = available_memory_bytes()
    if available is not None:
        out["the available memory"] = available
    try:
        import resource

        soft = resource.getrlimit(resource.RLIMIT_AS)[0]
        used = _proc_kib("/proc/self/status", "VmSize:")
        if soft != resource.RLIM_INFINITY and used is not None:
            out["the process's address-space limit (ulimit -v)"] = max(0, soft - used)
    except (ImportError, OSError, ValueError):
        pass
    cgroup = cgroup_room()
    if cgroup is not None:
        out["the cgroup's memory limit"] = cgroup
    return out


def _proc_kib(path: str, field: str) -> int | None:
    """A ``field: N kB`` line of a /proc file, in bytes."""
    try:
        for line in Path(path).read_text().splitlines():
            if line.startswith(field):
                return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        return None
    return None


def cgroup_room(proc: Path = Path("/proc/self/cgroup"), root: Path = Path("/sys/fs/cgroup")
                ) -> int | None:
    """The memory the process's cgroup may still use (bytes), None without a limit.

    Args:
        proc: the process's cgroup list.
        root: where the cgroup file systems are mounted.
    """
    try:
        lines = proc.read_text().splitlines()
    except OSError:
        return None
    for line in lines:
        _, controllers, path = line.split(":", 2)
        if controllers == "":  # v2
            base = root / path.lstrip("/")
            files = ("memory.max", "memory.current")
        elif "memory" in controllers.split(","):  # v1
            base = root / "memory" / path.lstrip("/")
            files = ("memory.limit_in_bytes", "memory.usage_in_bytes")
        else:
            continue
        try:
            limit, used = (base / files[0]).read_text().strip(), (base / files[1]).read_text()
        except OSError:
            continue
        if limit.isdigit() and int(limit) < 2**60:  # "max", or v1's "no limit" 2^63
            return max(0, int(limit) - int(used.strip()))
    return None


def estimate(scenario: Scenario, chaser: ChaserModel) -> Estimate:
    """Memory and time of planning a scenario with this model (see the module docstring)."""
    p = scenario.planner
    n, nq, nv = chaser.n_joints, chaser.model.nq, chaser.model.nv
    kind = chaser.kind
    dim = n + nv + kind.n_coords  # state [θ, v, attitude]
    n_emb = n + nv + kind.embed_size + 3
    controls = p.system.control_subset if 0 < p.system.control_subset < 2**n else 2**n
    one_tree = traits(p.algorithm).trees < 2
    vertices = p.tree_vertices  # what the chosen planner grows (optimize: at most 2 × 3000)
    trees = vertices * (8 * (3 * dim + 3 * n_emb + 3 * n) + _VERTEX_OVERHEAD_B)
    candidates = p.tree.batch_size * controls * (1 if one_tree else 2)
    rk4 = candidates * 8 * (14 * (dim + nq + nv) + 4 * n)
    n_links = max(1, len(chaser.collision_model.geometryObjects))
    points = (candidates * n_links * p.collision.h_rrt * 3 * 8 * 4
              if p.collision.method == "points" else 0)
    path_s = min(PATH_EXTENSIONS, max(vertices, 2)) * p.system.k_rk * p.system.t_rk_s
    samples = path_s / scenario.sample_dt_s + 2
    trajectory = samples * 8 * (20 * n + 4 * nq + 40)
    parts = {"[planner] n_vertices" if not (one_tree and p.rrt_n_vertices)
             else "[planner] rrt_n_vertices": trees,
             "[planner] batch_size": rk4,
             "[planner] h_rrt": points,
             "[trajectory] sample_dt": trajectory}
    total = _BASELINE_B + sum(parts.values())
    evals = vertices * controls * p.system.k_rk * 4
    growth = evals * (_ABA_S_PER_NV * nv + _ABA_S) * _OTHER_FACTOR
    extra_pairs = n_links * max(0, len(scenario.obstacles) - 1)  # 20,000 ran past 600 s
    growth += vertices * controls * p.system.k_rk * extra_pairs * _PAIR_S
    return Estimate(int(total), {k: int(v) for k, v in parts.items()}, float(growth))


def scenario_chaser(scenario: Scenario) -> ChaserModel:
    """The scenario's chaser with its ``[robot]`` base overrides applied (no visuals)."""
    chaser = load_chaser(scenario.model, base=scenario.kind,
                         end_effector=scenario.end_effector, load_visuals=False)
    apply_base_overrides(chaser, scenario.base_mass, scenario.base_inertia,
                         scenario.base_mass_scale)
    return chaser


def preflight(scenario: Scenario) -> Estimate:
    """Check a scenario against its model before planning; returns the estimate.

    Raises:
        ScenarioError: the plan would need more memory than allowed or available, u_rrt
            is too large for any extension to stay within the joint limits, or
            control_subset exceeds 2^n.
        ModelError: the model does not load.
    """
    where = str(scenario.path) if scenario.path else "<scenario>"
    chaser = scenario_chaser(scenario)
    p = scenario.planner
    n = chaser.n_joints
    if scenario.start_joints.size == n:  # else load_problem names the wrong length
        _check_u_rrt(chaser, scenario, where)
    if p.system.control_subset > 2**n:
        raise ScenarioError(f"{where}: [planner] control_subset: {p.system.control_subset} exceeds "
                            f"the 2^{n} = {2**n} bang-bang sign vectors of this arm")
    est = estimate(scenario, chaser)
    limits = {"ffplan's bound": MEMORY_BOUND_BYTES, **memory_limits()}
    what = min(limits, key=lambda k: limits[k])
    bound = limits[what]
    if est.memory_bytes > bound:
        key = max(est.parts, key=lambda k: est.parts[k])
        raise ScenarioError(
            f"{where}: {key}: the plan would need about {format_bytes(est.memory_bytes)} "
            f"({format_bytes(est.parts[key])} of it from this setting), more than {what} "
            f"({format_bytes(bound)}); lower it")
    return est


def _check_u_rrt(chaser: ChaserModel, scenario: Scenario, where: str) -> None:
    """Refuse a u_rrt whose bang-bang phase alone leaves the joint box from any start."""
    from ffplan.dynamics.inverse import reduced_joint_inertia

    p = scenario.planner
    lo, hi = chaser.lower_limits, chaser.upper_limits
    theta = np.clip(scenario.start_joints, lo, hi)
    lam_max = float(np.linalg.eigvalsh(reduced_joint_inertia(chaser, theta)).max())
    t_bang = 0.5 * p.system.k_rk * p.system.t_rk_s
    # |H*⁻¹·u·s| ≥ u·√n / λmax(H*) for every sign vector s: the smallest displacement
    moved = 0.5 * p.system.u_rrt_nm * math.sqrt(chaser.n_joints) / lam_max * t_bang**2
    box = float(np.linalg.norm(hi - lo))
    if not moved < 10.0 * box:
        raise ScenarioError(
            f"{where}: [planner] u_rrt: {p.system.u_rrt_nm:g} N·m moves the joints by at least "
            f"{moved:.3g} rad in one bang-bang phase (k_rk/2 · t_rk = {t_bang:g} s), beyond "
            f"their whole range ({box:.3g} rad): no extension could stay within the limits")
