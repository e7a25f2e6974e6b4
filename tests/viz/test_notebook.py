"""notebooks/01_paper_planar.ipynb runs end to end (small trees) and its git copy has no outputs."""

from __future__ import annotations

import pytest
from tests._notebooks import NOTEBOOKS, assert_stripped, run_notebook

NOTEBOOK = NOTEBOOKS / "01_paper_planar.ipynb"


def test_outputs_are_stripped():
    assert_stripped(NOTEBOOK)


@pytest.mark.slow
def test_notebook_runs_to_figures_and_replay(tmp_path):
    outputs = run_notebook(NOTEBOOK, f"n_vertices = 600\noutdir = {str(tmp_path / 'run')!r}", 300)
    assert (tmp_path / "run" / "summary.json").is_file()
    images = [o for o in outputs if "image/png" in o.get("data", {})]
    assert len(images) == 11  # Figs. 3-13
    pages = [o for o in outputs if "<iframe srcdoc=" in o.get("data", {}).get("text/html", "")]
    assert len(pages) == 1 and "MeshCat.Viewer" in pages[0]["data"]["text/html"]
