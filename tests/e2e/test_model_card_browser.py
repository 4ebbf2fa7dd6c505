"""Shipped models as a newcomer meets them, in a real headless Chromium: a "shipped" badge in
the training page's model table, and the model card (data, seed, how it was made, its Test-world
evaluation) one click away there and beside the drive page's model list."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import pytest
from playwright.sync_api import Browser, Page

from rdlnav.learning import list_models
from tests.conftest import start_server, write_world
from tests.e2e.browser import chromium

SHIPPED = Path(__file__).resolve().parents[2] / "models" / "shipped"
# The open card: whether it is shown, its title, its text and its table's header row.
CARD = """() => {
  const d = document.getElementById('model-card');
  const th = d ? [...d.querySelectorAll('table tr:first-child th')].map(t => t.textContent) : [];
  return d && { open: d.open, title: d.querySelector('h2')?.textContent, text: d.innerText, th };
}"""


@pytest.fixture(scope="module")
def server(tmp_path_factory: pytest.TempPathFactory) -> Iterator[str]:
    """A server on the tiny world with the project's shipped models installed."""
    home = tmp_path_factory.mktemp("model-card")
    proc, base = start_server(
        db=home / "data.db", world=write_world(home), home=home, shipped=SHIPPED
    )
    yield base
    proc.terminate()
    proc.wait(timeout=20)


@pytest.fixture(scope="module")
def browser() -> Iterator[Browser]:
    with chromium() as b:
        yield b


def _rdl() -> str:
    """The shipped RDL model's id."""
    return next(r.id for r in list_models(SHIPPED) if r.kind == "rdl")


def _check_card(page: Page) -> None:
    page.wait_for_function("document.querySelector('#model-card h2') !== null")
    card = page.evaluate(CARD)
    title = next(r.card for r in list_models(SHIPPED) if r.kind == "rdl").splitlines()[0]
    assert card["open"] and card["title"] == title.removeprefix("# "), card
    assert card["title"].startswith("RDL (rdl) after DAgger"), "the shipped RDL is the DAgger one"
    assert "5640 noisy-expert frames" in card["text"], "the card names its data"
    assert "Test world" in card["text"] and "falls" in card["text"], "and its evaluation"
    rounds, runs = card["th"][:4], card["th"][4:]  # the header rows of the card's two tables
    validation = "Train-world validation: falls, too far"
    assert rounds == ["round", "frames added", "takeover share", validation], card
    assert runs[:3] == ["world", "start", "steps"] and "falls" in runs, card
    page.keyboard.press("Escape")
    page.wait_for_function("!document.getElementById('model-card').open")


def test_the_model_table_marks_shipped_models_and_opens_their_card(
    server: str, browser: Browser
) -> None:
    page = browser.new_page(viewport={"width": 1440, "height": 900})
    page.goto(f"{server}/train")
    page.wait_for_selector("#models tr")
    rows = page.eval_on_selector_all(
        "#models tr",
        "trs => trs.map(tr => [tr.cells[0].textContent, !!tr.querySelector('.badge')])",
    )
    assert len(rows) == 4 and all(badge for _, badge in rows), rows
    assert all(text.endswith(" shipped") for text, _ in rows), "the badge says shipped"
    page.click(f"#models tr:has-text('{_rdl()}') button:text('Card')")
    _check_card(page)
    page.close()


def test_the_drive_page_opens_the_selected_models_card(server: str, browser: Browser) -> None:
    page = browser.new_page(viewport={"width": 1440, "height": 900})
    page.goto(f"{server}/")
    page.wait_for_function(f"document.querySelector('#model-select').value === '{_rdl()}'")
    labels = page.eval_on_selector_all("#model-select option", "os => os.map(o => o.text)")
    assert sum(label.endswith("(shipped)") for label in labels) == 3, labels
    page.click("#intro-close")
    page.click("#model-card-open")
    _check_card(page)
    page.close()
