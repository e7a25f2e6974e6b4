"""notebooks/02_ur5_3d.ipynb runs end to end (small trees) and its git copy has no outputs."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from tests._notebooks import NOTEBOOKS, assert_stripped, run_notebook

NOTEBOOK = NOTEBOOKS / "02_ur5_3d.ipynb"


def test_outputs_are_stripped() -> None:
    assert_stripped(NOTEBOOK)


@pytest.mark.slow
def test_notebook_composes_plans_verifies_and_plots(tmp_path: Path) -> None:
    outputs = run_notebook(NOTEBOOK, f"n_vertices = 300\noutdir = {str(tmp_path)!r}", 600)
    summary = json.loads((tmp_path / "run" / "summary.json").read_text())
    # the run directory holds the model it was planned with; its source is the composed URDF
    assert summary["model_urdf"] == "model.urdf"
    assert (tmp_path / "run" / "model.urdf").is_file()
    assert Path(summary["model_source"]["model"]) == (tmp_path / "my_ur5_chaser.urdf").resolve()
    assert summary["collision_free"]
    assert len([o for o in outputs if "image/png" in o.get("data", {})]) == 1
