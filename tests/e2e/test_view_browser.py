"""The 3D view in a real headless Chromium: the guideline runs along the ground beside the wall,
and a sky, not a white void, lies behind the world."""

from __future__ import annotations

import time
from collections.abc import Iterator
from pathlib import Path

import cv2
import numpy as np
import pytest
from playwright.sync_api import Page

from tests.conftest import serving, write_world
from tests.e2e.browser import chromium

BANDS = 8  # horizontal bands of the lower half of the view


@pytest.fixture
def drive_page(tmp_path: Path) -> Iterator[Page]:
    with serving(db=tmp_path / "db.sqlite", world=write_world(tmp_path), home=tmp_path) as base:
        with chromium() as browser:
            page = browser.new_page(viewport={"width": 1280, "height": 800})
            page.goto(base + "/", wait_until="load")
            yield page


def _view(page: Page) -> np.ndarray:
    """The 3D view as the person sees it, RGB."""
    png = page.locator("#viser").screenshot()
    return cv2.imdecode(np.frombuffer(png, np.uint8), cv2.IMREAD_COLOR)[:, :, ::-1].astype(int)


def _paint(rgb: np.ndarray) -> np.ndarray:
    """Pixels of the guideline's yellow (1.0, 0.85, 0.0), lit or in haze."""
    r, g, b = rgb[..., 0], rgb[..., 1], rgb[..., 2]
    return (r > 150) & (b < 130) & (r - b > 90) & (g > 0.7 * r) & (g < r)


def _settled(page: Page, timeout: float = 90) -> np.ndarray:
    """The view once the scene has arrived and the follow camera has placed itself."""
    deadline, last = time.monotonic() + timeout, None
    while time.monotonic() < deadline:
        page.wait_for_timeout(2000)
        rgb = _view(page)
        if last is not None and rgb.shape == last.shape and np.abs(rgb - last).mean() < 1:
            return rgb
        last = rgb
    raise AssertionError("the 3D view never settled")


def test_the_guideline_runs_along_the_ground(drive_page: Page) -> None:
    """From the follow camera the ribbon starts near the bottom of the view and runs on."""
    drive_page.click("#intro-close")  # the first screen's box lies over the view's centre
    rgb = _settled(drive_page)
    h, w, _ = rgb.shape
    lower = _paint(rgb)[h // 2 :]
    per_band = [int(b.sum()) for b in np.array_split(lower, BANDS)]
    assert lower.sum() > 0.003 * h * w, f"guideline pixels in the lower half: {per_band}"
    assert sum(n >= 20 for n in per_band) >= BANDS // 2, f"per band, top to bottom: {per_band}"


def test_a_sky_and_ground_surround_the_world(drive_page: Page) -> None:
    """Above the horizon a blue sky; below the viser panels nothing of a white void."""
    rgb = _settled(drive_page)
    h = rgb.shape[0]
    r, g, b = np.median(rgb[:8].reshape(-1, 3), axis=0)  # above the panels
    assert b > r + 60 and b > g + 20, f"the top of the view is {(r, g, b)}, not sky"
    below_panels = rgb[h // 4 :]
    white = (below_panels.min(axis=-1) >= 240).mean()
    assert white < 0.005, f"{white:.1%} of the view below the panels is white"
