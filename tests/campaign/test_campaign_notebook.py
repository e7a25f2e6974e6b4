"""notebooks/03_campaigns.ipynb runs a small campaign end to end; its git copy has no outputs."""

from __future__ import annotations

from pathlib import Path

import nbformat
import pytest

NOTEBOOK = Path(__file__).resolve().parents[2] / "notebooks" / "03_campaigns.ipynb"


def test_outputs_are_stripped():
    nb = nbformat.read(NOTEBOOK, as_version=4)
    for cell in nb.cells:
        if cell.cell_type == "code":
            assert not cell.outputs and cell.execution_count is None
    assert sum("parameters" in c.metadata.get("tags", []) for c in nb.cells) == 1


@pytest.mark.slow
def test_notebook_runs_a_small_campaign(tmp_path):
    from nbclient import NotebookClient

    nb = nbformat.read(NOTEBOOK, as_version=4)
    at = next(i for i, c in enumerate(nb.cells) if "parameters" in c.metadata.get("tags", []))
    # papermill-style: a cell after the parameters cell overrides them
    nb.cells.insert(at + 1, nbformat.v4.new_code_cell(
        f"N_VERTICES = 300\nWORKERS = 2\noutdir = {str(tmp_path / 'campaign')!r}"))
    NotebookClient(nb, timeout=180, kernel_name="python3",
                   resources={"metadata": {"path": str(NOTEBOOK.parent)}}).execute()
    outputs = [o for c in nb.cells if c.cell_type == "code" for o in c.outputs]
    assert not [o for o in outputs if o.output_type == "error"]
    text = "".join(o.get("text", "") for o in outputs if o.output_type == "stream")
    assert "3 of 3 runs finished" in text and "second start: 3 skipped, 0 planned" in text
    markdown = "".join(o.get("data", {}).get("text/markdown", "") for o in outputs)
    assert "## Table III" in markdown and "APF" in markdown
    runs = sorted(p.name for p in (tmp_path / "campaign" / "runs").iterdir())
    assert runs == ["apf-seed001", "birrt-seed001", "rrt-seed001"]
    assert any("image/png" in o.get("data", {}) for o in outputs)
