"""The typed run summary: summary.json to and from a RunSummary, nothing lost or invented."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import pytest

from ffplan.errors import OutputError
from ffplan.run.plan import plan
from ffplan.run.records import ModelSource, SteeringReport
from ffplan.run.rundir import write_run
from ffplan.run.summary import SUMMARY_VERSION, RunSummary
from ffplan.scenario import load_scenario

PAPER = Path(__file__).resolve().parents[2] / "models" / "scenarios" / "paper_planar.toml"


@pytest.fixture(scope="module")
def written(tmp_path_factory: pytest.TempPathFactory) -> tuple[RunSummary, Path]:
    outcome = plan(load_scenario(PAPER).with_overrides(n_vertices=300, batch_size=8),
                   n_threads=1)
    out = write_run(outcome, tmp_path_factory.mktemp("run") / "paper")
    return outcome.summary, out


def test_summary_json_reads_back_to_the_same_record(written: tuple[RunSummary, Path]):
    summary, out = written
    data = json.loads((out / "summary.json").read_text())
    back = RunSummary.from_json(data)
    assert back.to_json() == data
    assert data["summary_version"] == SUMMARY_VERSION
    # what the writer adds: the run directory's model and where it came from
    assert back.model_urdf == "model.urdf"
    assert back.model_source == ModelSource(model="paper_planar_2dof")
    assert dataclasses.replace(back, model_source=None) == summary
    assert "apf" not in data  # an optional block is left out when a run has none


def test_keys_of_other_versions_are_kept_and_newer_layouts_refused(
        written: tuple[RunSummary, Path]):
    data = json.loads((written[1] / "summary.json").read_text())
    data["note_from_a_user"] = {"x": 1}
    assert RunSummary.from_json(data).to_json()["note_from_a_user"] == {"x": 1}
    old = {k: v for k, v in data.items() if k != "summary_version"}  # written before it existed
    assert RunSummary.from_json(old).summary_version == 1
    with pytest.raises(OutputError, match="newer than this ffplan reads"):
        RunSummary.from_json({**data, "summary_version": SUMMARY_VERSION + 1})


def test_the_blocks_are_typed_records_written_back_byte_for_byte(
        written: tuple[RunSummary, Path]):
    text = (written[1] / "summary.json").read_text()
    back = RunSummary.from_json(json.loads(text))
    assert json.dumps(back.to_json(), indent=2) + "\n" == text  # same keys, order, values
    assert back.clearance is not None and back.clearance.proven == back.collision_free
    assert [o.name for o in back.clearance.obstacles] == ["obstacle_1"]
    assert back.timings_s.tree_growth == back.planning_time_s
    assert back.versions.ffplan == json.loads(text)["versions"]["ffplan"]
    # the generic tables read a block as summary.json holds it
    assert back.get("timings_s") == json.loads(text)["timings_s"]
    assert back.get("apf", "none") == "none"


def test_a_stage_that_did_not_run_is_enabled_false(written: tuple[RunSummary, Path]):
    data = json.loads((written[1] / "summary.json").read_text())
    stopped = RunSummary.from_json({**data, "steering": {"enabled": False}})
    assert stopped.steering is None and stopped.get("steering") == {"enabled": False}
    assert stopped.to_json()["steering"] == {"enabled": False}
    with pytest.raises(OutputError, match="steering: a stage that did not run"):
        RunSummary.from_json({**data, "steering": {"enabled": False, "seed": "straight"}})


def test_an_optimiser_report_reads_with_its_optional_keys():
    failed = {"success": False, "reason": "no seed reached the goal", "seed": None,
              "seeds_tried": ["straight"], "seed_times_s": [0.5], "iterations": 9,
              "time_s": 0.5, "best_attitude_residual_deg": 4.2}
    report = SteeringReport.from_json(failed, "steering")
    assert report.seed is None and report.n_free is None and report.seeds_tried == ("straight",)
    assert report.to_json() == failed  # null seed written, absent success keys left out
    with pytest.raises(OutputError, match=r"steering: missing key 'iterations'"):
        SteeringReport.from_json({k: v for k, v in failed.items() if k != "iterations"},
                                 "steering")


@pytest.mark.parametrize(("key", "value", "message"), [
    ("timings_s", {"dynamics": "fast"}, r"timings_s.dynamics: expected a number, got a string"),
    ("clearance", [], r"clearance: expected an object, got a list"),
    ("exact_arrival", {"converged": True}, r"exact_arrival: expected an object with a boolean"),
    ("timing", "uniform", r"timing: expected an object, got a string"),
])
def test_a_block_of_the_wrong_shape_is_refused_by_its_key(
        written: tuple[RunSummary, Path], key: str, value: object, message: str):
    data = json.loads((written[1] / "summary.json").read_text())
    if isinstance(value, dict) and key == "timings_s":
        value = {**data["timings_s"], **value}
    with pytest.raises(OutputError, match=f"^summary.json: {message}"):
        RunSummary.from_json({**data, key: value})


def test_a_summary_of_version_1_and_unknown_block_keys_read_back_unchanged(
        written: tuple[RunSummary, Path]):
    data = json.loads((written[1] / "summary.json").read_text())
    old = {k: v for k, v in data.items()  # before the clearance, quality, timing, branches
           if k not in ("summary_version", "clearance", "path_quality", "timing",
                        "goal_branches", "model_source")}
    back = RunSummary.from_json(old)
    assert back.summary_version == 1 and back.clearance is None and back.timing is None
    assert back.to_json() == {**old, "summary_version": 1}
    data["clearance"]["obstacles"][0]["note"] = [1, "a"]  # a key of a later writer
    again = RunSummary.from_json(data)
    assert again.clearance is not None and again.clearance.obstacles[0].more == {"note": [1, "a"]}
    assert again.to_json() == data


@pytest.mark.parametrize("data", [[], {}, {"success": True}, "summary"])
def test_what_is_not_a_summary_is_refused(data: object):
    with pytest.raises(OutputError, match="not an ffplan run summary"):
        RunSummary.from_json(data)
