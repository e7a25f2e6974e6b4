"""notebooks/03_campaigns.ipynb runs a small campaign end to end; its git copy has no outputs."""

from __future__ import annotations

import pytest
from tests._notebooks import NOTEBOOKS, assert_stripped, run_notebook

NOTEBOOK = NOTEBOOKS / "03_campaigns.ipynb"


def test_outputs_are_stripped():
    assert_stripped(NOTEBOOK)


@pytest.mark.slow
def test_notebook_runs_a_small_campaign(tmp_path):
    outputs = run_notebook(
        NOTEBOOK, f"N_VERTICES = 300\nWORKERS = 2\noutdir = {str(tmp_path / 'campaign')!r}", 180)
    text = "".join(o.get("text", "") for o in outputs if o.output_type == "stream")
    assert "3 of 3 runs finished" in text and "second start: 3 skipped, 0 planned" in text
    markdown = "".join(o.get("data", {}).get("text/markdown", "") for o in outputs)
    assert "## Table III" in markdown and "APF" in markdown
    runs = sorted(p.name for p in (tmp_path / "campaign" / "runs").iterdir())
    assert runs == ["apf-seed001", "birrt-seed001", "rrt-seed001"]
    assert any("image/png" in o.get("data", {}) for o in outputs)
