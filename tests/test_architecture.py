"""The package's structure: the layer order the README states, module and function sizes.

Every ``ffplan`` import (at module level, inside functions, and under TYPE_CHECKING) must
point to the importing module's own layer or one below it, in the order of the README's
"What is where" table. That rules out import loops between packages.

Imports are lazy where a start needs it: importing ``ffplan`` or parsing the command line
loads no Pinocchio, coal or numba (``--help`` not even scipy), ``ffplan info MODEL`` no numba,
and the planner registry lists every planner without importing one (no module registers a
planner as a side effect of its import).
"""

from __future__ import annotations

import ast
import importlib
import re
import subprocess
import sys
import typing
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SRC = ROOT / "src" / "ffplan"

#: limits of STYLE.md ("~350" lines per module, 60 per function); numba kernels are exempt
MAX_MODULE_LINES = 360
MAX_FUNCTION_LINES = 60


def readme_layers() -> dict[str, int]:
    """Top-level module or package → layer number, from the README's table."""
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    section = text.split("## What is where", 1)[1].split("\n## ", 1)[0]
    layers: dict[str, int] = {}
    for row in re.finditer(r"^\|\s*(\d+)\s*\|\s*([^|]+)\|", section, re.M):
        for name in re.findall(r"`ffplan\.(\w+)`", row.group(2)):
            layers[name] = int(row.group(1))
    return layers


def modules() -> list[tuple[str, Path]]:
    """(dotted name, path) of every module of the package."""
    out = []
    for path in sorted(SRC.rglob("*.py")):
        parts = list(path.relative_to(SRC.parent).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out.append((".".join(parts), path))
    return out


def imported(name: str, path: Path) -> list[tuple[int, str]]:
    """(line, module) of every ffplan import of a module."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    package = name if path.name == "__init__.py" else name.rsplit(".", 1)[0]
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out += [(node.lineno, a.name) for a in node.names if a.name.startswith("ffplan")]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[: len(package.split(".")) - node.level + 1]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            if target.startswith("ffplan"):
                out.append((node.lineno, target))
    return out


def top(dotted: str) -> str:
    """``ffplan.run.plan`` → ``run``; ``ffplan`` → ``__init__``."""
    parts = dotted.split(".")
    return parts[1] if len(parts) > 1 else "__init__"


def test_the_readme_places_every_module_in_a_layer():
    layers = readme_layers()
    missing = sorted({top(name) for name, _ in modules()} - set(layers))
    assert not missing, f"modules the README's layer table does not place: {missing}"
    assert layers["planning"] < layers["bases"] < layers["robot"] < layers["dynamics"]
    assert layers["cli"] == max(layers.values())


def test_every_import_points_down_the_layer_order():
    layers = readme_layers()
    wrong = []
    for name, path in modules():
        own = layers[top(name)]
        for line, target in imported(name, path):
            if layers.get(top(target), own + 1) > own:
                wrong.append(f"{path.relative_to(ROOT)}:{line}: {name} (layer {own}) imports "
                             f"{target} (layer {layers.get(top(target))})")
    assert not wrong, "imports against the layer order:\n" + "\n".join(wrong)


def test_planning_imports_no_domain_library():
    for name, path in modules():
        if top(name) != "planning":
            continue
        text = path.read_text(encoding="utf-8")
        for lib in ("pinocchio", "coal", "meshcat", "matplotlib"):
            assert not re.search(rf"^\s*(import|from) {lib}\b", text, re.M), (path, lib)


def _is_numba_kernel(node: ast.FunctionDef) -> bool:
    return any("jit" in ast.unparse(d) for d in node.decorator_list)


@pytest.mark.parametrize("name,path", modules(), ids=lambda v: str(v))
def test_modules_and_functions_stay_small(name: str, path: Path):
    text = path.read_text(encoding="utf-8")
    assert text.count("\n") <= MAX_MODULE_LINES, f"{name}: {text.count(chr(10))} lines"
    long = [f"{node.name} ({node.end_lineno - node.lineno + 1} lines)"
            for node in ast.walk(ast.parse(text))
            if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef)
            and node.end_lineno is not None
            and node.end_lineno - node.lineno + 1 > MAX_FUNCTION_LINES
            and not _is_numba_kernel(node)]
    assert not long, f"{name}: functions over {MAX_FUNCTION_LINES} lines: {long}"


#: STYLE.md's options objects: a function takes at most this many parameters (self and cls
#: not counted; numba kernels are exempt, as they cannot take objects)
MAX_PARAMETERS = 8
#: functions allowed more, "module.function" → why (none: every long list is an options object)
LONG_PARAMETER_LISTS_ALLOWED: dict[str, str] = {}


def _parameters(node: ast.FunctionDef | ast.AsyncFunctionDef) -> list[str]:
    """A function's parameter names (``*args`` and ``**kwargs`` too), without self and cls."""
    a = node.args
    names = [p.arg for p in (*a.posonlyargs, *a.args, *a.kwonlyargs)]
    names += [p.arg for p in (a.vararg, a.kwarg) if p is not None]
    return [n for n in names if n not in ("self", "cls")]


def test_no_function_takes_a_long_parameter_list():
    """More than ``MAX_PARAMETERS`` parameters want an options or inputs dataclass."""
    found = []
    for name, path in modules():
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if (isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef)
                    and len(_parameters(node)) > MAX_PARAMETERS
                    and not _is_numba_kernel(node)
                    and f"{name}.{node.name}" not in LONG_PARAMETER_LISTS_ALLOWED):
                found.append(f"{path.relative_to(ROOT)}:{node.lineno}: {node.name} "
                             f"({len(_parameters(node))} parameters)")
    assert not found, (f"functions with more than {MAX_PARAMETERS} parameters (use an options "
                       "dataclass):\n" + "\n".join(found))
    defined = {f"{name}.{node.name}" for name, path in modules()
               for node in ast.walk(ast.parse(path.read_text(encoding="utf-8")))
               if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef)
               and len(_parameters(node)) > MAX_PARAMETERS}
    stale = sorted(set(LONG_PARAMETER_LISTS_ALLOWED) - defined)
    assert not stale, f"allowed long parameter lists that are gone (drop them): {stale}"


def test_no_base_kind_string_is_compared_outside_the_bases():
    pattern = re.compile(r"""(==|!=|\bin)\s*\(?["'](planar|free-flyer)["']|"""
                         r"""["'](planar|free-flyer)["']\s*(==|!=)""")
    found = []
    for name, path in modules():
        if top(name) == "bases":
            continue
        for k, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
            if pattern.search(line):
                found.append(f"{path.relative_to(ROOT)}:{k}: {line.strip()}")
    assert not found, "base kinds compared as strings:\n" + "\n".join(found)


#: modules allowed to compare a kind's dimensions, and why (none: every kind question is a
#: method or a companion's attribute)
DIMENSION_SWITCHES_ALLOWED: set[str] = set()


def test_no_kind_dimension_is_compared_outside_the_bases():
    """``tangent_dim`` and ``workspace_dim`` size arrays; what differs between kinds is a method.

    A comparison such as ``kind.tangent_dim == 1`` asks "is it planar?"; the kind answers that
    with its group methods (``rk4_along``, ``turn_axis``), ``kind.io`` or ``kind.policy``.
    """
    found = []
    for name, path in modules():
        if top(name) == "bases" or name in DIMENSION_SWITCHES_ALLOWED:
            continue
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if not isinstance(node, ast.Compare) or not any(
                    isinstance(op, ast.Eq | ast.NotEq) for op in node.ops):
                continue
            if any(isinstance(side, ast.Attribute) and side.attr in ("tangent_dim",
                                                                     "workspace_dim")
                   for side in (node.left, *node.comparators)):
                found.append(f"{path.relative_to(ROOT)}:{node.lineno}: {ast.unparse(node)}")
    assert not found, "kind dimensions compared (ask the kind instead):\n" + "\n".join(found)


#: what a start must not load before a command needs it (every numba kernel imports numba)
PLANNING_LIBRARIES = ("pinocchio", "coal", "numba")


def _loaded_by(code: str) -> list[str]:
    """The top-level modules a fresh interpreter has loaded after running ``code``."""
    probe = f"{code}\nimport sys\nprint(' '.join(sorted({{m.split('.')[0] for m in sys.modules}})))"
    done = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True,
                          check=True, cwd=ROOT)
    return done.stdout.split()


@pytest.mark.parametrize("argv", [["--help"], ["plan", "--help"], ["info", "--help"],
                                  ["plan"]])
def test_parsing_the_command_line_loads_no_planning_library(argv: list[str]):
    code = ("import contextlib, io\nfrom ffplan.cli import main\n"
            "with contextlib.redirect_stdout(io.StringIO()), "
            f"contextlib.redirect_stderr(io.StringIO()):\n    main({argv!r})")
    loaded = _loaded_by(code)
    assert "ffplan" in loaded and "numpy" in loaded  # one BLAS thread, set at ffplan's import
    assert not {"scipy", *PLANNING_LIBRARIES} & set(loaded), (argv, loaded)


def test_importing_ffplan_or_its_planner_registry_loads_no_planning_library():
    loaded = _loaded_by("import sys, ffplan, ffplan.planning.registry as r\n"
                        "assert set(r.names()) >= {'birrt', 'rrt', 'apf', 'optimize'}\n"
                        "planners = [r._ENTRIES[n].split(':')[0] for n in r.names()]\n"
                        "assert not set(planners) & set(sys.modules), planners")
    assert not set(PLANNING_LIBRARIES) & set(loaded), loaded


def test_ffplan_info_loads_the_model_without_compiling_a_kernel():
    code = ("import contextlib, io\nfrom ffplan.cli import main\n"
            "with contextlib.redirect_stdout(io.StringIO()):\n"
            "    assert main(['info', 'paper_planar_2dof']) == 0")
    loaded = _loaded_by(code)
    assert "pinocchio" in loaded and "numba" not in loaded, loaded


@pytest.mark.parametrize("package", ["ffplan", "ffplan.planning"])
def test_a_lazy_package_exports_every_name_of_its_all(package: str):
    module = importlib.import_module(package)
    for name in module.__all__:
        value = getattr(module, name)
        if name in module._WHERE:  # loaded on first use: the object its module defines
            assert value is getattr(importlib.import_module(module._WHERE[name]), name)
    assert set(module._WHERE) <= set(module.__all__)
    with pytest.raises(AttributeError, match="no attribute 'not_a_name'"):
        module.not_a_name  # noqa: B018 - the look-up is the test


def test_planners_are_registered_by_the_registry_not_at_import():
    """Every planner is an entry of the registry's table; no module calls ``register``."""
    from ffplan.planning import registry

    calls = []
    for name, path in modules():
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if (isinstance(node, ast.Call) and name != "ffplan.planning.registry"
                    and ast.unparse(node.func).split(".")[-1] == "register"):
                calls.append(f"{path.relative_to(ROOT)}:{node.lineno}")
    assert not calls, f"planners registered outside the registry: {calls}"
    for name in registry.names():
        assert callable(getattr(registry.make(name), "solve", None)), name


def _untyped(hint: object) -> bool:
    """The annotation is, or holds, ``Any`` or a bare ``dict``/``object``."""
    if hint is typing.Any or hint in (dict, object):
        return True
    return any(_untyped(arg) for arg in typing.get_args(hint))


def test_every_field_of_the_run_summary_and_its_records_is_typed():
    """No ``dict[str, Any]`` or ``Any`` field in RunSummary or in the records of its blocks."""
    import dataclasses

    from ffplan.run import records
    from ffplan.run.summary import RunSummary

    classes = [RunSummary] + [c for c in vars(records).values() if isinstance(c, type)
                              and issubclass(c, records.Record)]
    assert len(classes) > 10
    loose = [f"{cls.__name__}.{f.name}: {typing.get_type_hints(cls)[f.name]}"
             for cls in classes for f in dataclasses.fields(cls)
             if _untyped(typing.get_type_hints(cls)[f.name])]
    assert not loose, f"untyped summary fields: {loose}"
    assert _untyped(dict[str, typing.Any])  # what the test rejects


def test_no_problem_or_task_carries_an_opaque_context():
    """Planners read typed fields of the task; no class has a ``context`` field to pass more."""
    found = []
    for _name, path in modules():
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.ClassDef):
                found += [f"{path.relative_to(ROOT)}:{item.lineno}: {node.name}.context"
                          for item in node.body if isinstance(item, ast.AnnAssign)
                          and isinstance(item.target, ast.Name) and item.target.id == "context"]
    assert not found, "context fields:\n" + "\n".join(found)


def test_no_planner_name_is_compared_outside_the_registry():
    """What differs between planners is their traits or their solution's records, not a name."""
    from ffplan.planning import registry

    planners = set(registry.names())
    found = []
    for name, path in modules():
        if name == "ffplan.planning.registry":
            continue
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if not isinstance(node, ast.Compare):
                continue
            sides = [node.left, *node.comparators]
            literals = {c.value for side in sides for c in ast.walk(side)
                        if isinstance(c, ast.Constant) and isinstance(c.value, str)}
            if literals & planners:
                found.append(f"{path.relative_to(ROOT)}:{node.lineno}: {ast.unparse(node)}")
    assert not found, "planner names compared (use registry.traits):\n" + "\n".join(found)


def test_test_modules_have_unique_basenames():
    """pytest imports test modules by basename (no packages): two of one name stop collection."""
    names: dict[str, list[str]] = {}
    for path in (ROOT / "tests").rglob("test_*.py"):
        names.setdefault(path.name, []).append(str(path.relative_to(ROOT)))
    twice = {name: paths for name, paths in names.items() if len(paths) > 1}
    assert not twice, f"test modules sharing a basename: {twice}"
