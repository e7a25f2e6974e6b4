"""A small Table V campaign end to end: Figs. 16–18 and report.html, read and in Chromium.

Two planners × the three satellite masses of Table V with tiny trees (the plans may miss the
tolerances; the figures and the page do not depend on it).
"""

from __future__ import annotations

import base64
import re
from pathlib import Path
from urllib.parse import unquote

import numpy as np
import pytest
from PIL import Image
from tests.viz.browser import SKIP_NO_BROWSER, Camera, colours, near

from ffplan.cli import main

ROOT = Path(__file__).resolve().parents[2]
PAPER = ROOT / "models" / "scenarios" / "paper_planar.toml"
CASES = ("fig16_joints", "fig17_end_effector", "fig18_path_attitude")
#: matplotlib's colours of the three cases (reduced, nominal, increased) and the th background
CASE_RGB = ((31, 119, 180), (214, 39, 40), (44, 160, 44))
HEADER_RGB = (238, 242, 247)

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def campaign_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    base = tmp_path_factory.mktemp("table5")
    spec = base / "small_table5.toml"
    spec.write_text(f'name = "small_table5"\nscenario = "{PAPER}"\nplanners = ["birrt", "rrt"]\n'
                    "seeds = [1]\n[overrides]\nn_vertices = 200\nbatch_size = 8\n"
                    "exact_arrival = false\n[grid]\nbase_mass_scale = [0.5, 1.0, 1.5]\n")
    out = base / "out"
    assert main(["campaign", str(spec), "-o", str(out), "--workers", "2", "--quiet"]) == 0
    # a replay of one run, then a resume: nothing is planned, the reports are rewritten
    replayed = out / "runs" / "birrt-seed001-base_mass_scale=1"
    assert main(["replay", str(replayed), "--html", "--collision-geometry"]) == 0
    before = (out / "report.html").stat().st_mtime_ns
    assert main(["campaign", str(spec), "-o", str(out), "--quiet"]) == 0
    assert (out / "report.html").stat().st_mtime_ns > before
    return out


def test_campaign_writes_figs_16_18_and_the_report_page(campaign_dir):
    for stem in CASES:
        img = np.asarray(Image.open(campaign_dir / "figures" / f"{stem}.png").convert("RGB"))
        assert all(near(img, rgb) > 200 for rgb in CASE_RGB)  # three curves, one per case
    report = (campaign_dir / "report.md").read_text()
    assert all(f"![{stem}](figures/{stem}.png)" in report for stem in CASES)

    page = (campaign_dir / "report.html").read_text()
    for title in ("Table III", "Table IV", "Table V", "Planners", "Figs 14–15", "Figs 16–18"):
        assert f">{title}" in page
    images = re.findall(r'<img src="data:image/png;base64,([^"]+)" alt="([^"]+)"', page)
    pngs = sorted(p.stem for p in (campaign_dir / "figures").glob("*.png"))
    assert sorted(alt for _, alt in images) == pngs  # every figure, embedded
    assert len(pngs) == 6  # planners, Figs 14-15, Figs 16-18
    for data, alt in images:
        assert base64.b64decode(data) == (campaign_dir / "figures" / f"{alt}.png").read_bytes()
    assert not re.search(r'(src|href)="(https?:)?//', page) and "<script" not in page
    hrefs = set(re.findall(r'<a href="([^"#][^"]*)"', page))
    runs = sorted(p.name for p in (campaign_dir / "runs").iterdir())
    assert len(runs) == 6
    assert {f"runs/{r}/" for r in runs} <= {unquote(h) for h in hrefs}
    assert {unquote(h) for h in hrefs if h.endswith("replay.html")} == {
        "runs/birrt-seed001-base_mass_scale=1/replay.html"}
    assert all((campaign_dir / unquote(h)).exists() for h in hrefs)  # every link resolves
    anchors = set(re.findall(r'<a href="#([^"]+)"', page))
    assert anchors and all(f'id="{a}"' in page for a in anchors)


@SKIP_NO_BROWSER
def test_report_page_in_chromium_shows_the_tables_and_figures(campaign_dir, tmp_path):
    # one tall window holds the whole page (a #fragment scroll is not painted in a headless
    # screenshot); the page is about 5,700 px high at this width
    shot = Camera(tmp_path).shoot(campaign_dir / "report.html", budget_ms=2000,
                                  window=(1280, 8000))
    rows = np.where((shot.sum(axis=2) < 740).any(axis=1))[0]
    assert 4000 < rows.max() < 7900  # the page fits, and it is long: the figures have a size
    top = shot[:1200]
    # the tables near the top: header cells in their background colour, dark text
    assert near(top, HEADER_RGB, tol=3) > 5000
    assert (top.sum(axis=2) < 200).mean() > 0.005
    # the figures: many colours, and Figs. 16-18's three cases (green is drawn nowhere else)
    below = shot[1200:]
    assert colours(below) > 50
    assert all(near(below, rgb) > 500 for rgb in CASE_RGB)
