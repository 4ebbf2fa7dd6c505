"""The labeler in a real headless Chromium: relabel a range with the keyboard, undo, exclude."""

from __future__ import annotations

from pathlib import Path

from tests.conftest import get_json, record_demos, serving, write_world
from tests.e2e.browser import chromium


def test_relabel_a_range_with_the_keyboard(tmp_path: Path, db_url: str) -> None:
    db, world = db_url, write_world(tmp_path)
    record_demos(db, world)
    with serving(db=db, world=world, home=tmp_path) as base:
        recorded = get_json(f"{base}/api/episodes/1/tracks")["recorded"]
        with chromium() as browser:
            page = browser.new_page(viewport={"width": 1500, "height": 1000})
            page.goto(f"{base}/label?episode=1")
            page.wait_for_function(
                "document.querySelector('#ep-title').textContent.startsWith('1 ')"
            )
            page.fill("#author", "tester")
            page.click("#timeline", position={"x": 2, "y": 50})  # cursor to the first frame
            for _ in range(3):
                page.keyboard.press("ArrowRight")
            for _ in range(4):
                page.keyboard.press("Shift+ArrowRight")
            page.wait_for_function(
                "document.querySelector('#selection').textContent.startsWith('selected 3–7')"
            )
            page.keyboard.press("1")  # +30 for frames 3..7
            page.wait_for_function(
                "document.querySelector('#message').textContent"
                ".startsWith('frames 3–7 labelled +30 turn left')"
            )
            page.keyboard.press("x")  # exclude the same range
            page.wait_for_function(
                "document.querySelector('#message').textContent"
                ".startsWith('frames 3–7 excluded from training')"
            )
            page.keyboard.press("Control+z")  # undo the exclusion
            page.wait_for_function(
                "document.querySelector('#message').textContent"
                ".startsWith('undone: frames 3–7 excluded')"
            )
        tracks = get_json(f"{base}/api/episodes/1/tracks")
        edits = get_json(f"{base}/api/episodes/1/edits")
    assert tracks["command"][3:8] == [30.0] * 5
    assert tracks["command"][:3] == recorded[:3] and tracks["command"][8:] == recorded[8:]
    assert tracks["recorded"] == recorded, "the recording itself never changes"
    assert all(tracks["included"])
    assert [(e["kind"], e["undone"], e["author"]) for e in edits] == [
        ("command", False, "tester"),
        ("exclude", True, "tester"),
    ]
