"""The static replay page rendered in headless Chromium (WebGL through SwiftShader).

Screenshots show that the scene is drawn (not an empty viewer) and that the picture changes as
the animation plays: by itself (autoplay over virtual time) and when set to a time (``#t=``).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from tests.viz.browser import SKIP_NO_BROWSER, Camera, changed, colours

from ffplan.cli import main
from ffplan.viz.static_page import SceneRecorder

pytestmark = [pytest.mark.slow, SKIP_NO_BROWSER]


def _red(img: np.ndarray) -> int:
    """Pixels of the (red) obstacles."""
    r, g, b = img[..., 0], img[..., 1], img[..., 2]
    return int(((r > 150) & (g < 90) & (b < 90)).sum())


@pytest.fixture(scope="module")
def page(planar_run: Path, tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("page") / "replay.html"
    assert main(["replay", str(planar_run), "--html", str(out)]) == 0
    return out


def test_scene_is_drawn_and_changes_as_the_animation_plays(page, planar_run, tmp_path):
    cam = Camera(tmp_path)
    empty_page = tmp_path / "empty.html"
    empty_page.write_text(SceneRecorder().get_scene())
    duration = json.loads((planar_run / "summary.json").read_text())["duration_s"]

    empty = cam.shoot(empty_page, "#t=0")
    start = cam.shoot(page, "#t=0")
    end = cam.shoot(page, f"#t={duration:.3f}")
    # drawn: far from an empty Meshcat viewer, many colours, the red obstacle visible
    assert colours(start) > 200
    assert changed(start, empty) > 0.03
    assert _red(start) > 200 and _red(empty) < 20
    # the arm and the satellite move between the first and the last frame
    assert changed(start, end) > 0.005
    # autoplay: the page plays by itself as (virtual) time passes
    early = cam.shoot(page, budget_ms=300)
    later = cam.shoot(page, budget_ms=min(6000, int(800 * duration)))
    assert changed(early, later) > 0.002


def test_free_flyer_page_is_drawn(ur5_run, tmp_path):
    page = tmp_path / "ur5.html"
    assert main(["replay", str(ur5_run), "--html", str(page)]) == 0
    cam = Camera(tmp_path)
    empty_page = tmp_path / "empty.html"
    empty_page.write_text(SceneRecorder().get_scene())
    shot = cam.shoot(page, "#t=0", budget_ms=5000)
    assert changed(shot, cam.shoot(empty_page, "#t=0")) > 0.03
    assert _red(shot) > 200  # the obstacles
