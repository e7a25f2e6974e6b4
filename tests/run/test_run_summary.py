"""The typed run summary: summary.json to and from a RunSummary, nothing lost or invented."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import pytest

from ffplan.errors import OutputError
from ffplan.run.plan import plan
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
    assert back.model_urdf == "model.urdf" and back.model_source == {"model": "paper_planar_2dof"}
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


@pytest.mark.parametrize("data", [[], {}, {"success": True}, "summary"])
def test_what_is_not_a_summary_is_refused(data: object):
    with pytest.raises(OutputError, match="not an ffplan run summary"):
        RunSummary.from_json(data)
