"""With a token, a real browser logs in once and then drives: the page, the teleop WebSocket
and the 3D view's channel all open with the cookie."""

from __future__ import annotations

import urllib.error
import urllib.request
from pathlib import Path

import pytest
from playwright.sync_api import Page

from tests.conftest import serving, write_world
from tests.e2e.browser import chromium

TOKEN = "a-long-secret-for-the-browser-test"


def test_login_then_the_drive_page_and_3d_view_work(tmp_path: Path, db_url: str) -> None:
    with serving(db=db_url, world=write_world(tmp_path), home=tmp_path, token=TOKEN) as base:
        with pytest.raises(urllib.error.HTTPError) as denied:
            urllib.request.urlopen(f"{base}/api/state", timeout=10)
        assert denied.value.code == 401
        with chromium() as browser:
            page = browser.new_page(viewport={"width": 1400, "height": 900})
            page.goto(base + "/train")
            page.wait_for_url("**/login?next=/train")
            page.fill("#token", "wrong")
            page.click("#login")
            page.wait_for_function("document.querySelector('#error').textContent === 'wrong token'")
            page.fill("#token", TOKEN)
            page.click("#login")
            page.wait_for_url(base + "/train")
            # The training page's script ran (its helpers load from /static/lib/).
            page.wait_for_function("document.querySelector('#defaults').textContent.length > 10")
            page.goto(base + "/")
            page.wait_for_function("document.querySelector('#seat').textContent === 'you drive'")
            page.frame_locator("#viser").get_by_text("Connected").wait_for(timeout=30_000)
            assert "rdlnav_session" not in page.evaluate("document.cookie")  # HttpOnly
            _logout_ends_the_session(page, base)
            _after_login_the_browser_stays_here(page, base)


def _logout_ends_the_session(page: Page, base: str) -> None:
    saved = page.context.cookies()
    page.goto(base + "/logout")
    page.wait_for_url("**/login")
    page.context.add_cookies(saved)  # a copy of the old cookie opens nothing
    page.goto(base + "/eval")
    page.wait_for_url("**/login?next=/eval")


def _after_login_the_browser_stays_here(page: Page, base: str) -> None:
    # The browser reads /\evil.example/ as //evil.example/: the login must not send it there.
    page.goto(base + "/login?next=/%5Cevil.example/")
    page.fill("#token", TOKEN)
    page.click("#login")
    page.wait_for_url(base + "/")
