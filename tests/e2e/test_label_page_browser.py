"""The label page as a newcomer meets it, in a real headless Chromium: an empty state until an
episode is opened, then images, map and timeline on one screen, a legend, and messages that say
what an edit did."""

from __future__ import annotations

from pathlib import Path

from playwright.sync_api import Page

from tests.conftest import record_demos, serving, write_world
from tests.e2e.browser import chromium

SMALL = {"width": 1024, "height": 700}
IN_VIEW = "#img-rgb, #img-depth, #map, #timeline"

# Whether a page scrolls sideways.
SIDEWAYS = "document.documentElement.scrollWidth > document.documentElement.clientWidth"
# Every image the page shows, and whether it has decoded pixels (a broken one has none).
VISIBLE_IMAGES = """[...document.querySelectorAll('img')]
    .filter(i => i.getClientRects().length > 0)
    .map(i => [i.id, i.complete && i.naturalWidth > 0])"""

# The empty table's one cell: its text, its span, the header's columns, its share of the width.
EMPTY_ROW = """(() => {
  const td = document.querySelector('#episodes td.empty-row');
  return { text: td.textContent, span: td.colSpan,
    columns: document.querySelectorAll('#episodes-table thead th').length,
    width: td.getBoundingClientRect().width / td.closest('table').getBoundingClientRect().width };
})()"""


def _boxes(page: Page) -> dict[str, dict[str, float]]:
    """Each element of IN_VIEW's place in the viewport, in CSS pixels."""
    return page.eval_on_selector_all(
        IN_VIEW,
        "els => Object.fromEntries(els.map(e => { const r = e.getBoundingClientRect();"
        " return [e.id, {top: r.top, bottom: r.bottom, left: r.left, right: r.right}]; }))",
    )


def _open_first_episode(page: Page) -> None:
    page.click("#episodes tr:last-child td:nth-child(2)")  # episode 1, the oldest
    page.wait_for_function("document.querySelector('#ep-title').textContent.startsWith('1 ')")
    page.wait_for_function("document.querySelector('#img-depth').naturalWidth > 0")


def test_an_empty_state_until_an_episode_is_opened(tmp_path: Path, db_url: str) -> None:
    db, world = db_url, write_world(tmp_path)
    record_demos(db, world)
    with serving(db=db, world=world, home=tmp_path) as base:
        with chromium() as browser:
            page = browser.new_page(viewport=SMALL)
            page.goto(f"{base}/label")
            page.wait_for_selector("#episodes tr[data-id]")
            editor_shown = page.is_visible("#editor")
            canvases_shown = page.eval_on_selector_all(
                "canvas", "cs => cs.filter(c => c.getClientRects().length > 0).length"
            )
            hint = page.inner_text("#empty")
            images_before = page.evaluate(VISIBLE_IMAGES)
            sideways_before = page.evaluate(SIDEWAYS)
            page.fill("#f-tag", "no-such-tag")
            page.dispatch_event("#f-tag", "change")
            page.wait_for_selector("#episodes td.empty-row")
            nothing = page.evaluate(EMPTY_ROW)
            page.fill("#f-tag", "")
            page.dispatch_event("#f-tag", "change")
            page.wait_for_selector("#episodes tr[data-id]")
            _open_first_episode(page)
            empty_after = page.is_visible("#empty")
            images_after = page.evaluate(VISIBLE_IMAGES)
            sideways_after = page.evaluate(SIDEWAYS)
    assert nothing["text"] == "no episode matches these filters"
    assert nothing["span"] == nothing["columns"] == 14, "the empty row spans the whole table"
    assert nothing["width"] > 0.95, f"it fills {nothing['width']:.0%} of the table's width"
    assert not editor_shown and canvases_shown == 0, "no black canvases before an episode"
    assert "Pick an episode from the table" in hint
    assert images_before == [], "no image, so no broken image, before an episode is open"
    assert not sideways_before and not sideways_after, "no horizontal scroll at 1024 px"
    assert not empty_after
    assert images_after == [["img-depth", True]]


def test_images_map_and_timeline_share_the_screen(tmp_path: Path, db_url: str) -> None:
    db, world = db_url, write_world(tmp_path)
    record_demos(db, world)
    with serving(db=db, world=world, home=tmp_path) as base:
        with chromium() as browser:
            sizes = {}
            for size in (SMALL, {"width": 1440, "height": 900}, {"width": 1920, "height": 1080}):
                page = browser.new_page(viewport=size)
                page.goto(f"{base}/label")
                page.wait_for_selector("#episodes tr[data-id]")
                _open_first_episode(page)
                page.click("#timeline", position={"x": 300, "y": 30})  # scrub: frame ~10
                page.keyboard.press("ArrowRight")
                sizes[size["width"]] = (
                    _boxes(page),
                    page.evaluate("window.scrollY"),
                    page.evaluate(SIDEWAYS),
                )
                page.close()
    for width, (boxes, scrolled, sideways) in sizes.items():
        height = {1024: 700, 1440: 900, 1920: 1080}[width]
        assert scrolled == 0, f"{width} px: scrubbing scrolled the page"
        assert not sideways, f"{width} px: the page scrolls sideways"
        for name, box in boxes.items():
            assert box["top"] >= 0 and box["bottom"] <= height, f"{width} px: {name} {box}"
            assert box["left"] >= 0 and box["right"] <= width, f"{width} px: {name} {box}"
            assert box["bottom"] - box["top"] > 100, f"{width} px: {name} is too small: {box}"


def test_the_legend_and_the_messages_say_what_a_label_means(tmp_path: Path, db_url: str) -> None:
    db, world = db_url, write_world(tmp_path)
    record_demos(db, world)
    with serving(db=db, world=world, home=tmp_path) as base:
        with chromium() as browser:
            page = browser.new_page(viewport=SMALL)
            page.goto(f"{base}/label?episode=1")
            page.wait_for_selector("#editor", state="visible")
            legend = page.inner_text("#legend")
            page.click("#timeline", position={"x": 2, "y": 30})  # the first frame
            for _ in range(2):
                page.keyboard.press("Shift+ArrowRight")
            page.keyboard.press("3")  # −20 for frames 0..2; the cursor is on frame 2
            page.wait_for_function("document.querySelector('#message').textContent !== ''")
            relabelled = page.inner_text("#message")
            readout = page.inner_text("#cursor")
            page.keyboard.press("x")
            page.wait_for_function(
                "document.querySelector('#message').textContent.includes('excluded from')"
            )
            excluded = page.inner_text("#message")
            page.keyboard.press("Control+z")
            page.wait_for_function(
                "document.querySelector('#message').textContent.startsWith('undone')"
            )
            undone = page.inner_text("#message")
            page.keyboard.press("Escape")  # drop the selection, so that → moves the cursor
            page.keyboard.press("ArrowRight")  # moving on: the last edit's message is gone
            page.wait_for_function("document.querySelector('#message').textContent === ''")
            moved = page.inner_text("#cursor")
    for words in ("−20 turn right", "0 straight", "+30 turn left", "heading change", "0.4 s"):
        assert words in legend, f"the legend says {words!r}: {legend!r}"
    assert relabelled.startswith("frames 0–2 labelled −20 turn right")
    assert "frame 2 is now −20 turn right" in relabelled
    assert "label −20 turn right" in readout, "the readout shows the new label, not the old"
    assert excluded.startswith("frames 0–2 excluded from training")
    assert "frame 2 is now −20 turn right" in excluded and excluded.endswith("excluded")
    assert undone.startswith("undone: frames 0–2 excluded from training")
    assert not undone.endswith("excluded"), "after the undo frame 2 is included again"
    assert moved.startswith("frame 3 ")
