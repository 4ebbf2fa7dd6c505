"""End to end in a real headless Chromium: drive with the keyboard and record an episode."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import pytest
from playwright.sync_api import Page, sync_playwright

from tests.conftest import db_rows, get_json, start_server, write_world

CHROMIUM = "/usr/bin/chromium"
FLAGS = [
    "--no-sandbox",
    "--disable-gpu",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
]


@pytest.fixture
def server(tmp_path: Path, db_url: str) -> Iterator[tuple[str, str]]:
    proc, base = start_server(db=db_url, world=write_world(tmp_path), home=tmp_path)
    yield base, db_url
    proc.terminate()
    proc.wait(timeout=20)


def _yaw(base: str) -> float:
    return get_json(f"{base}/api/state")["pose"]["yaw"]


def _angle(a: float, b: float) -> float:
    """Absolute difference of two headings in degrees, in [0, 180]."""
    return abs((a - b + 180) % 360 - 180)


def _hud_yaw(page: Page) -> float:
    return float(page.inner_text("#hud-yaw").rstrip("°"))


def test_hold_left_turns_and_enter_records(server: tuple[str, str]) -> None:
    base, db = server
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, args=FLAGS)
        page = browser.new_page(viewport={"width": 1400, "height": 850})
        page.goto(base + "/", wait_until="load")  # the page and its 3D view have loaded
        page.wait_for_function("document.querySelector('#seat').textContent === 'you drive'")
        # A CPU-only browser stalls for a moment while the 3D view compiles its shaders; a
        # stall over a second trips the dead-man (rightly), so let it settle first.
        page.frame_locator("#viser").get_by_text("Connected").wait_for(timeout=30_000)
        page.wait_for_timeout(2000)
        page.keyboard.press("ArrowUp")  # no click first: keys work once the page has loaded
        page.wait_for_function("document.querySelector('#hud-driving').textContent === 'driving'")
        yaw0, hud0 = _yaw(base), _hud_yaw(page)
        page.keyboard.down("ArrowLeft")
        page.wait_for_selector('kbd[data-key="left"].lit')
        page.wait_for_timeout(1000)
        turned = (_yaw(base) - yaw0) % 360
        page.keyboard.up("ArrowLeft")
        assert 40 < turned < 300, (
            f"holding Left for a second turned the robot only {turned:.1f} deg"
        )
        page.wait_for_timeout(600)  # the turn in progress ends; the robot goes straight
        page.keyboard.press("Space")  # pause, so that the HUD and the API show one heading
        page.wait_for_function("document.querySelector('#hud-driving').textContent === 'paused'")
        page.wait_for_timeout(300)
        api_yaw, shown = _yaw(base), _hud_yaw(page)
        assert _angle(shown, hud0) > 40, "the HUD shows the new heading"
        assert _angle(shown, api_yaw) < 5, "the HUD and /api/state agree"

        page.keyboard.press("ArrowUp")
        page.fill("#operator", "e2e")
        page.focus("body")
        page.evaluate("document.activeElement.blur()")
        page.keyboard.press("Enter")
        page.wait_for_function("document.querySelector('#hud-recording').textContent !== 'off'")
        episode = get_json(f"{base}/api/state")["recording"]
        page.wait_for_timeout(2500)
        page.keyboard.press("Enter")
        page.wait_for_function("document.querySelector('#hud-recording').textContent === 'off'")
        page.wait_for_function(
            f"[...document.querySelectorAll('#episodes tr td:first-child')]"
            f".some(td => td.textContent === '{episode}')"
        )
        browser.close()
    [(frames,)] = db_rows(db, "select count(*) from frame where episode_id = :e", e=episode)
    [(operator, status)] = db_rows(
        db, "select operator, status from episode where id = :e", e=episode
    )
    assert 4 <= frames <= 9 and operator == "e2e" and status == "complete"
