"""The training page in a real headless Chromium: start a job, follow it live to its model."""

from __future__ import annotations

from pathlib import Path

from playwright.sync_api import sync_playwright

from tests.conftest import get_json, record_demos, start_server, write_world
from tests.e2e.test_teleop_browser import CHROMIUM, FLAGS

# Whether any pixel of the loss-curve canvas has been painted.
_CURVES_DRAWN = """() => {
  const c = document.querySelector('#curves');
  return c.getContext('2d').getImageData(0, 0, c.width, c.height).data.some(v => v > 0);
}"""


def test_train_from_the_browser(tmp_path: Path, db_url: str) -> None:
    db, world = db_url, write_world(tmp_path)
    record_demos(db, world)
    proc, base = start_server(db=db, world=world, home=tmp_path)
    try:
        with sync_playwright() as p:
            browser = p.chromium.launch(executable_path=CHROMIUM, args=FLAGS)
            page = browser.new_page(viewport={"width": 1500, "height": 1100})
            page.goto(f"{base}/train")
            page.wait_for_function("document.querySelector('#controller').options.length > 0")
            page.select_option("#controller", "mlp")
            page.fill("#epochs", "3")
            page.click("#start")
            page.wait_for_function(
                "document.querySelector('#message').textContent.startsWith('job 1 started')"
            )
            page.wait_for_function(
                "document.querySelector('#job-status').textContent.startsWith('succeeded')",
                timeout=120_000,
            )
            page.wait_for_function(
                "[...document.querySelectorAll('#models tr td:nth-child(2)')]"
                ".some(td => td.textContent === 'mlp')"
            )
            title = page.inner_text("#job-title")
            bar = page.eval_on_selector("#bar", "b => b.style.width")
            cancel_hidden = page.eval_on_selector("#cancel", "b => b.hidden")
            result = page.inner_text("#result")
            log = page.inner_text("#log")
            drawn = page.evaluate(_CURVES_DRAWN)
            jobs = page.eval_on_selector_all(
                "#jobs tr", "trs => trs.map(tr => [...tr.cells].map(td => td.textContent))"
            )
            browser.close()
        [job] = get_json(f"{base}/api/jobs")
    finally:
        proc.terminate()
        proc.wait(timeout=20)
    model = job["result"]["model_id"]
    assert title == "1 · mlp" and bar == "100%" and cancel_hidden
    assert result.startswith(f"model {model} (mlp)") and "Drive with it" in result
    assert log.startswith("[") and log.strip()
    assert drawn, "the loss curves were drawn from the job's progress events"
    assert [row[:5] for row in jobs] == [["1", "mlp", "succeeded", "100%", model]]
