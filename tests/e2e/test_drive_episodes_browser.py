"""The drive page's episode table in a real headless Chromium: while an episode records, its row
counts the frames recorded so far, as the HUD does, and after the stop the frames stored."""

from __future__ import annotations

import time
from pathlib import Path

from tests.conftest import db_rows, get_json, serving, write_world
from tests.e2e.browser import chromium

# The frames cell of the episode's row in the table, or null before the row is there.
FRAMES_CELL = (
    "([...document.querySelectorAll('#episodes tr')]"
    ".find(tr => tr.cells[0].textContent === '{id}')?.cells[4] ?? null)"
)


def test_the_recording_rows_frames_follow_the_hud(tmp_path: Path, db_url: str) -> None:
    with serving(db=db_url, world=write_world(tmp_path), home=tmp_path) as base:
        with chromium() as browser:
            page = browser.new_page(viewport={"width": 1400, "height": 850})
            page.goto(base + "/", wait_until="load")
            page.wait_for_function("document.querySelector('#seat').textContent === 'you drive'")
            page.wait_for_selector("#episodes td.empty-row")
            empty = page.eval_on_selector(
                "#episodes td.empty-row", "td => [td.colSpan, td.textContent]"
            )
            page.click("#drivers button[data-driver=expert]")  # drives on its own: no dead-man
            page.click("#rec-button")
            page.wait_for_function("document.querySelector('#hud-recording').textContent !== 'off'")
            episode = get_json(f"{base}/api/state")["recording"]
            cell = FRAMES_CELL.format(id=episode)
            page.wait_for_function(f"{cell} !== null")
            deadline = time.monotonic() + 120
            while get_json(f"{base}/api/state")["episode_frames"] < 12:
                assert time.monotonic() < deadline, "the recording got no frames"
                time.sleep(0.1)
            # The row and the HUD show the same count, read from one state message.
            page.wait_for_function(
                f"{cell}.textContent === document.querySelector('#hud-episode').textContent"
                f".replace(' frames', '') && Number({cell}.textContent) >= 12"
            )
            page.click("#rec-button")
            page.wait_for_function("document.querySelector('#hud-recording').textContent === 'off'")
            page.wait_for_function(
                f"{cell} && [...{cell}.parentElement.cells]"
                ".some(td => td.textContent === 'complete')"
            )
            shown = int(page.evaluate(f"{cell}.textContent"))
    [(stored,)] = db_rows(db_url, "select frames from episode where id = :e", e=episode)
    assert shown == stored >= 12, "after the stop the row shows the frames stored"
    assert empty == [8, "no episodes yet: press Enter to record one while you drive"], empty
