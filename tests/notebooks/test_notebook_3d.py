"""notebooks/02_ur5_3d.ipynb runs end to end (small trees) and its git copy has no outputs."""

from __future__ import annotations

import json
from pathlib import Path

import nbformat
import pytest
from nbclient import NotebookClient

NOTEBOOK = Path(__file__).resolve().parents[2] / "notebooks" / "02_ur5_3d.ipynb"


def test_outputs_are_stripped() -> None:
    nb = nbformat.read(NOTEBOOK, as_version=4)
    for cell in nb.cells:
        if cell.cell_type == "code":
            assert not cell.outputs and cell.execution_count is None
    assert sum("parameters" in c.metadata.get("tags", []) for c in nb.cells) == 1


@pytest.mark.slow
def test_notebook_composes_plans_verifies_and_plots(tmp_path: Path) -> None:
    nb = nbformat.read(NOTEBOOK, as_version=4)
    at = next(i for i, c in enumerate(nb.cells) if "parameters" in c.metadata.get("tags", []))
    nb.cells.insert(at + 1, nbformat.v4.new_code_cell(
        f"n_vertices = 300\noutdir = {str(tmp_path)!r}"))
    NotebookClient(nb, timeout=600, kernel_name="python3",
                   resources={"metadata": {"path": str(NOTEBOOK.parent)}}).execute()
    outputs = [o for c in nb.cells if c.cell_type == "code" for o in c.outputs]
    assert not [o for o in outputs if o.output_type == "error"]
    summary = json.loads((tmp_path / "run" / "summary.json").read_text())
    assert Path(summary["model_urdf"]) == (tmp_path / "my_ur5_chaser.urdf").resolve()
    assert summary["collision_free"]
    assert len([o for o in outputs if "image/png" in o.get("data", {})]) == 1
