"""The training page in a real headless Chromium: collect with the expert, check the data,
train and follow a job live to its model, its charts and its warnings."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import pytest
from playwright.sync_api import Page

from tests.conftest import get_json, record_demos, serving, write_world
from tests.e2e.browser import chromium

# The text of each chart's axis titles and legend, read from uPlot's DOM.
_CHART_TEXT = """(id) => {
  const fig = document.getElementById(id);
  return {
    hidden: fig.hidden,
    axes: [...fig.querySelectorAll('.u-axis')].map(a => a.textContent),
    legend: [...fig.querySelectorAll('.u-legend .u-series th')].map(t => t.textContent),
    width: fig.querySelector('canvas').getBoundingClientRect().width,
  };
}"""
_SCROLLS_SIDEWAYS = "document.documentElement.scrollWidth > document.documentElement.clientWidth"
# Every width the progress bar shows while the followed job runs.
_WATCH_BAR = """() => {
  window.barWidths = [];
  new MutationObserver(() => window.barWidths.push(document.querySelector('#bar').style.width))
    .observe(document.querySelector('#bar'), {attributes: true});
}"""


def _status_is(page: Page, prefix: str, timeout: float = 180_000) -> None:
    page.wait_for_function(
        f"document.querySelector('#job-status').textContent.startsWith('{prefix}')",
        timeout=timeout,
    )


def _started(page: Page, button: str) -> int:
    """Click `button`; the id of the job it started, once the panel follows that job."""
    page.evaluate("document.querySelector('#message').textContent = ''")
    page.click(button)
    page.wait_for_function(
        "/^job \\d+ started/.test(document.querySelector('#message').textContent)"
    )
    job_id = int(page.inner_text("#message").split()[1])
    page.wait_for_function(
        f"document.querySelector('#job-title').textContent.startsWith('{job_id} ·')"
    )
    return job_id


def _job_rows(page: Page) -> list[list[str]]:
    return page.eval_on_selector_all(
        "#jobs tr", "trs => trs.map(tr => [...tr.cells].map(td => td.textContent))"
    )


def test_train_from_the_browser(tmp_path: Path, db_url: str) -> None:
    db, world = db_url, write_world(tmp_path)
    record_demos(db, world)
    with serving(db=db, world=world, home=tmp_path) as base:
        with chromium() as browser:
            page = browser.new_page(viewport={"width": 1500, "height": 1100})
            page.goto(f"{base}/train")
            page.wait_for_function("document.querySelector('#controller').options.length > 0")
            page.select_option("#controller", "mlp")
            page.fill("#epochs", "3")
            page.click("#start")
            page.wait_for_function(
                "document.querySelector('#message').textContent.startsWith('job 1 started')"
            )
            _status_is(page, "succeeded")
            page.wait_for_function(
                "[...document.querySelectorAll('#models tr td:nth-child(2)')]"
                ".some(td => td.textContent === 'mlp')"
            )
            title = page.inner_text("#job-title")
            bar = page.eval_on_selector("#bar", "b => b.style.width")
            cancel_hidden = page.eval_on_selector("#cancel", "b => b.hidden")
            result = page.inner_text("#result")
            log = page.inner_text("#log")
            ae_chart = page.evaluate(_CHART_TEXT, "ae-chart")
            ctl_chart = page.evaluate(_CHART_TEXT, "ctl-chart")
            jobs = _job_rows(page)
        [job] = get_json(f"{base}/api/jobs")
    model = job["result"]["model_id"]
    assert title == "1 · mlp" and bar == "100%" and cancel_hidden
    assert f"model {model} (mlp)" in result and "Drive with it" in result
    assert log.startswith("[") and log.strip()
    assert ae_chart["hidden"], "the MLP trains no autoencoder"
    assert not ctl_chart["hidden"] and ctl_chart["width"] > 300
    assert ctl_chart["axes"] == ["epoch", "loss: cross-entropy (nats)"], ctl_chart
    assert ctl_chart["legend"][1:] == ["training", "validation"], ctl_chart
    assert [row[:4] for row in jobs] == [["1", "mlp", "succeeded", "100%"]]
    assert jobs[0][4].startswith(model)


@pytest.fixture(scope="module")
def server(tmp_path_factory: pytest.TempPathFactory) -> Iterator[str]:
    """`rdlnav serve` on the tiny world with record_demos' episodes, on SQLite."""
    home = tmp_path_factory.mktemp("train-page")
    world = write_world(home)
    record_demos(home / "data.db", world)
    with serving(db=home / "data.db", world=world, home=home) as base:
        yield base


@pytest.fixture
def page(server: str) -> Iterator[Page]:
    with chromium() as browser:
        page = browser.new_page(viewport={"width": 1024, "height": 700})
        page.goto(f"{server}/train")
        page.wait_for_function("document.querySelector('#controller').options.length > 0")
        yield page


def test_one_episode_warns_before_the_start_and_gives_an_amber_result(
    page: Page, server: str
) -> None:
    page.fill("#episodes", "ids=1")
    page.wait_for_function(
        "document.querySelector('#check').textContent.includes('in 1 episode,')"
    )
    check = page.inner_text("#check")
    check_amber = page.eval_on_selector("#check", "c => c.classList.contains('warn')")
    page.fill("#epochs", "20")
    page.fill("#ae-episodes", "tag=demo")
    _started(page, "#start")
    _status_is(page, "succeeded")
    page.wait_for_selector("#result:not([hidden])")
    result = page.inner_text("#result")
    amber = page.eval_on_selector("#result", "r => r.classList.contains('warn')")
    log = page.inner_text("#log")
    ae_chart = page.evaluate(_CHART_TEXT, "ae-chart")
    ctl_chart = page.evaluate(_CHART_TEXT, "ctl-chart")
    sideways = page.evaluate(_SCROLLS_SIDEWAYS)
    page.wait_for_selector("#models td.actions a")  # the new model, with its Drive and Evaluate
    fits = {}
    for width, height in ((1024, 700), (1440, 900)):
        page.set_viewport_size({"width": width, "height": height})
        page.wait_for_timeout(200)
        fits[width] = page.eval_on_selector(
            "#models", "t => (d => d.scrollWidth <= d.clientWidth)(t.closest('.table-scroll'))"
        )
    assert "40 training frames in 1 episode, 0 validation frames" in check, check
    assert check_amber and "too few for a controller with memory" in check
    assert "collect demonstrations with the expert" in check
    assert "no validation episodes" in check and "labeler" in check
    assert amber, "a model trained on one episode is not shown as a plain success"
    assert "warnings: this result needs care" in result and "40 frames: too few" in result
    assert "warning: 40 frames: too few" in log
    assert ae_chart["axes"] == ["epoch", "MSE (standardised depth²)"], ae_chart
    assert ctl_chart["axes"] == ["epoch", "loss: MSE (deg²)"], ctl_chart
    assert not sideways, "the page scrolls sideways at 1024 px"
    assert fits == {1024: True, 1440: True}, f"every column of the models table shows: {fits}"


def test_collect_with_the_expert_from_the_page(page: Page, server: str) -> None:
    before = {e["id"] for e in get_json(f"{server}/api/episodes")}
    page.fill("#c-frames", "300")
    page.fill("#c-episode", "120")
    page.fill("#c-tag", "page")
    page.select_option("#c-world", "tiny")  # the served world, listed beside worlds/
    page.evaluate(_WATCH_BAR)
    _started(page, "#collect")
    _status_is(page, "succeeded")
    widths = page.evaluate("window.barWidths")
    status = page.inner_text("#job-status")
    result = page.inner_text("#result")
    rows = _job_rows(page)
    sideways = page.evaluate(_SCROLLS_SIDEWAYS)
    page.click("#result button")  # train on them: the selector fills the episodes field
    selector = page.input_value("#episodes")
    new = [e for e in get_json(f"{server}/api/episodes") if e["id"] not in before]
    assert sorted(e["frames"] for e in new) == [60, 120, 120]
    assert all(e["tags"] == ["page"] and e["driver"] == "expert" for e in new)
    assert "300 of 300 frames" in status and "100%" in status and "left" not in status
    assert widths[-1] == "100%" and any(w not in ("0%", "100%") for w in widths), widths
    assert "recorded 300 frames in 3 episodes" in result
    assert rows[0][1:4] == ["collect with the expert", "succeeded", "100%"], rows
    assert rows[0][4] == "300 frames, 3 episodes"
    assert selector == "world=tiny,tag=page"
    assert not sideways


@pytest.mark.parametrize("size", [(1024, 700), (1280, 800), (1920, 1080)])
def test_no_sideways_scroll(page: Page, size: tuple[int, int]) -> None:
    page.set_viewport_size({"width": size[0], "height": size[1]})
    page.wait_for_timeout(300)
    assert not page.evaluate(_SCROLLS_SIDEWAYS)
