"""Headless Chromium for the page tests: finding the browser, screenshots, pixel measures.

``.ci/install_browser.sh`` installs Debian's chromium in CI; where no browser exists, the
tests that need one skip with ``SKIP_NO_BROWSER``'s reason.
"""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

FLAGS = [
    "--headless", "--no-sandbox", "--disable-gpu", "--enable-unsafe-swiftshader",
    "--use-angle=swiftshader", "--disable-background-networking", "--disable-component-update",
    "--disable-sync", "--no-first-run",
]


def _browser() -> str | None:
    for name in ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable"):
        path = shutil.which(name)
        if path:
            return path
    return "/usr/bin/chromium" if Path("/usr/bin/chromium").is_file() else None


BROWSER = _browser()
SKIP_NO_BROWSER = pytest.mark.skipif(
    BROWSER is None,
    reason="no headless browser: chromium is not installed (.ci/install_browser.sh installs it)")


class Camera:
    """Screenshots of pages, each in a fresh browser profile."""

    def __init__(self, workdir: Path) -> None:
        self.workdir = workdir
        self.count = 0

    def shoot(self, page: Path, fragment: str = "", budget_ms: int = 3000,
              window: tuple[int, int] = (800, 600)) -> np.ndarray:
        """An (H, W, 3) RGB screenshot of ``page`` (with a ``#fragment``) after ``budget_ms``."""
        self.count += 1
        out = self.workdir / f"shot{self.count:02d}.png"
        profile = self.workdir / f"profile{self.count:02d}"
        url = page.resolve().as_uri() + fragment
        assert BROWSER is not None
        res = subprocess.run([BROWSER, *FLAGS, f"--window-size={window[0]},{window[1]}",
                              f"--user-data-dir={profile}", f"--virtual-time-budget={budget_ms}",
                              f"--screenshot={out}", url],
                             capture_output=True, text=True, timeout=180)
        assert out.is_file(), f"no screenshot of {url}: {res.stderr[-2000:]}"
        shutil.rmtree(profile, ignore_errors=True)
        return np.asarray(Image.open(out).convert("RGB"), dtype=int)


def changed(a: np.ndarray, b: np.ndarray) -> float:
    """Fraction of pixels that differ visibly."""
    return float((np.abs(a - b).sum(axis=2) > 40).mean())


def colours(img: np.ndarray) -> int:
    """Distinct colours of a screenshot."""
    packed = (img[..., 0].astype(np.int64) << 16) | (img[..., 1] << 8) | img[..., 2]
    return int(np.unique(packed).size)  # one integer per pixel: fast on tall pages


def near(img: np.ndarray, rgb: tuple[int, int, int], tol: int = 12) -> int:
    """Pixels within ``tol`` of a colour in every channel."""
    return int((np.abs(img - np.asarray(rgb)) <= tol).all(axis=2).sum())
