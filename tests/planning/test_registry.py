"""The planner registry: built-in names, lazy entries, registration from an upper layer."""

from __future__ import annotations

import numpy as np
import pytest

from ffplan.errors import ScenarioError
from ffplan.planning import registry
from ffplan.planning.apf import APFOptions, APFPlanner
from ffplan.planning.birrt import BiRRTOptions, BiRRTPlanner
from ffplan.planning.failures import Failure
from ffplan.planning.planner import PlannedPath, Solution, StateProblem, Timings, TreeRecord
from ffplan.planning.rrt import RRTPlanner


@pytest.fixture
def clean_registry():
    """The registry as it was before the test (tests register throw-away planners)."""
    saved = dict(registry._ENTRIES), dict(registry._RESOLVED), dict(registry._TRAITS)
    yield registry
    for table, old in zip((registry._ENTRIES, registry._RESOLVED, registry._TRAITS), saved,
                          strict=True):
        table.clear()
        table.update(old)


def test_builtin_planners_are_registered_by_name() -> None:
    assert {"apf", "birrt", "rrt"} <= set(registry.names())
    assert registry.names() == sorted(registry.names())
    assert registry.get("birrt") is BiRRTPlanner
    assert registry.get("rrt") is RRTPlanner
    assert registry.get("apf") is APFPlanner


def test_make_passes_the_options_or_uses_the_defaults() -> None:
    opts = BiRRTOptions(n_vertices=10, seed=4)
    made = registry.make("birrt", opts)
    assert isinstance(made, BiRRTPlanner) and made.options is opts
    assert registry.make("apf").options == APFOptions()


def test_unknown_name_lists_the_valid_ones() -> None:
    with pytest.raises(ScenarioError) as err:
        registry.get("rtt")
    message = str(err.value)
    assert "unknown planner 'rtt'" in message
    for name in registry.names():
        assert name in message


class _Refused(Failure):
    def __str__(self) -> str:
        return "constant"


class _Constant:
    """A planner that always fails the same way (a stand-in for an upper layer's planner)."""

    def __init__(self, options: object = None) -> None:
        self.options = options

    def solve(self, problem: StateProblem, progress=None) -> Solution:
        path = PlannedPath(np.zeros(1), problem.start_state[None, :])
        return Solution(path, (_Refused(),), 0, Timings())


def test_an_upper_layer_registers_a_factory_or_a_lazy_reference(clean_registry) -> None:
    clean_registry.register("constant", _Constant)
    assert "constant" in clean_registry.names()
    result = clean_registry.make("constant").solve(StateProblem(np.zeros(2)))
    assert not result.success and result.reason == "constant"
    assert result.record(TreeRecord) is None
    # a lazy reference is imported on the first get, and registering it again is harmless
    ref = f"{__name__}:_Constant"
    clean_registry.register("lazy", ref)
    clean_registry.register("lazy", ref)
    assert clean_registry.get("lazy") is _Constant
    clean_registry.register("lazy", ref)
    assert clean_registry.get("lazy") is _Constant


def test_a_taken_name_or_a_malformed_reference_is_refused(clean_registry) -> None:
    with pytest.raises(ValueError, match="already registered"):
        clean_registry.register("birrt", _Constant)
    with pytest.raises(ValueError, match="module:attribute"):
        clean_registry.register("bad", "no_colon_here")
    clean_registry.register("birrt", _Constant, replace=True)
    assert clean_registry.get("birrt") is _Constant


def test_the_traits_say_what_each_planner_grows(clean_registry) -> None:
    t = clean_registry.traits
    assert t("birrt").vertices(5000) == 10000 and t("birrt").connects
    assert t("rrt").vertices(5000) == 5000 and t("rrt").vertices(5000, 700) == 700
    assert t("apf").vertices(5000) == 0
    capped = clean_registry.OPTIMIZE_SEED_VERTICES
    assert t("optimize").vertices(10 * capped) == 2 * capped and not t("optimize").progress
    clean_registry.register("constant", _Constant, traits=clean_registry.PlannerTraits(trees=1))
    assert t("constant").vertices(40) == 40
    assert t("unregistered") == clean_registry.PlannerTraits()  # the defaults: no trees
