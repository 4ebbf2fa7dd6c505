"""The training page's DAgger section in a real headless Chromium: a tiny job started from the
form, its rounds charted and listed, its result in the job panel."""

from __future__ import annotations

from pathlib import Path

from playwright.sync_api import TimeoutError as PageTimeout

from tests.conftest import get_json, record_demos, start_server, write_world
from tests.e2e.browser import chromium


def _job_state(base: str) -> str:
    """Where the job stands, as the server has it: what a timeout's message should say."""
    job = get_json(f"{base}/api/jobs/1")
    keys = ("status", "phase", "progress", "error", "created_at", "started_at", "finished_at")
    return "the job: " + ", ".join(f"{k}={job.get(k)!r}" for k in keys)


def test_dagger_from_the_browser(tmp_path: Path) -> None:
    db, world = tmp_path / "d.db", write_world(tmp_path)
    record_demos(db, world)
    proc, base = start_server(db=db, world=world, home=tmp_path)
    errors: list[str] = []
    try:
        with chromium() as browser:
            page = browser.new_page(viewport={"width": 1440, "height": 900})
            page.on("pageerror", lambda e: errors.append(str(e)))
            page.goto(f"{base}/train")
            page.wait_for_function("document.querySelector('#dg-world').options.length > 0")
            page.select_option("#dg-world", "tiny")
            page.select_option("#dg-controller", "mlp")
            page.fill("#dg-rounds-n", "1")
            page.fill("#dg-frames", "20")
            page.select_option("#dg-mode", "all")
            page.fill("#dg-epochs", "2")
            page.fill("#dg-val-steps", "15")
            page.click(".dg-more summary")
            page.fill("#dg-val-worlds", "tiny")
            page.fill("#dg-val-starts", "0, 1")
            page.click("#dagger-start")
            try:
                page.wait_for_function(
                    "document.querySelectorAll('#dg-rounds tr').length === 2", timeout=240_000
                )
            except PageTimeout:
                raise AssertionError(f"no round 1 after 240 s; {_job_state(base)}") from None
            page.wait_for_function(
                "document.querySelector('#dg-job').textContent.includes('succeeded')"
            )
            # Once the job is done, the round it chose (its best on validation) is marked.
            page.wait_for_function("document.querySelector('#dg-rounds tr.chosen') !== null")
            cells = page.eval_on_selector_all(
                "#dg-rounds tr", "trs => trs.map(tr => [...tr.cells].map(td => td.textContent))"
            )
            assert [c[0] for c in cells] == ["0", "1 (best)"] and cells[1][2] == "20"
            for fig in ("dg-val-chart", "dg-data-chart"):
                assert page.eval_on_selector(f"#{fig}", "f => !f.hidden")
            legend = page.eval_on_selector_all(
                "#dg-data-chart .u-legend .u-series th", "ths => ths.map(t => t.textContent)"
            )
            assert "frames added" in legend and "takeover share (%)" in legend
            assert page.inner_text("#job-title").startswith("1 · DAgger mlp (all)")
            page.wait_for_function(
                "document.querySelector('#result').textContent.includes('1 rounds, 20 frames')"
            )
            assert "best on validation: round 1" in page.inner_text("#result")
            params = get_json(f"{base}/api/jobs/1")["params"]
            assert (params["val_worlds"], params["val_starts"]) == (["tiny"], [0, 1])
            for width, height in ((1440, 900), (1024, 700)):
                page.set_viewport_size({"width": width, "height": height})
                page.wait_for_timeout(200)
                assert page.is_visible("#dg-results table"), "the rounds have a card of their own"
                fits = page.eval_on_selector(
                    "#dg-results .table-scroll", "d => d.scrollWidth <= d.clientWidth"
                )
                assert fits, f"every column of the rounds table shows at {width} px"
    finally:
        proc.terminate()
        proc.wait(timeout=10)
    assert errors == []
