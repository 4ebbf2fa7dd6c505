"""The evaluation page in a real headless Chromium: start an evaluation, see Table I fill in."""

from __future__ import annotations

from pathlib import Path

from playwright.sync_api import sync_playwright

from tests.conftest import get_json, start_server, write_world
from tests.e2e.test_teleop_browser import CHROMIUM, FLAGS


def test_evaluate_from_the_browser(tmp_path: Path, db_url: str) -> None:
    db, world = db_url, write_world(tmp_path)
    proc, base = start_server(db=db, world=world, home=tmp_path)
    try:
        with sync_playwright() as p:
            browser = p.chromium.launch(executable_path=CHROMIUM, args=FLAGS)
            page = browser.new_page(viewport={"width": 1500, "height": 1100})
            page.goto(f"{base}/eval")
            page.wait_for_function("document.querySelector('#world option[value=tiny]')")
            page.select_option("#world", "tiny")
            page.fill("#runs", "2")
            page.fill("#steps", "20")
            page.click("#start")
            page.wait_for_function(
                "document.querySelector('#message').textContent.startsWith('evaluation job')"
            )
            page.select_option("#table-world", "tiny")
            # The job ends, Table I shows the expert's column and the figure loads.
            page.wait_for_function(
                "document.querySelector('#job-status').textContent.startsWith('succeeded')",
                timeout=120_000,
            )
            page.wait_for_function(
                "[...document.querySelectorAll('#table-one th')]"
                ".some(th => th.textContent === 'Expert (2 runs)')",
                timeout=20_000,
            )
            page.wait_for_function(
                "[...document.querySelectorAll('#figures img')].some(i => i.naturalWidth > 500)",
                timeout=20_000,
            )
            first_row = page.inner_text("#table-one tbody tr")
            board = page.inner_text("#board")
            browser.close()
        jobs = get_json(f"{base}/api/jobs")
    finally:
        proc.terminate()
        proc.wait(timeout=20)
    assert first_row.startswith("Falling and losing balance")
    assert "expert-tiny-s0-2x20" not in board and "expert" in board and "2 × 20" in board
    assert [(j["kind"], j["status"]) for j in jobs] == [("eval", "succeeded")]
