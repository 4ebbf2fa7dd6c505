"""Every page in a real headless Chromium: one header with the links between the pages, no
script errors or failed requests, and the training page's controller choices read from the
server's kinds."""

from __future__ import annotations

from pathlib import Path

from tests.conftest import get_json, serving, start_server, write_world
from tests.e2e.browser import chromium

PAGES = {
    "/": "Drive & record",
    "/label": "Label",
    "/train": "Train & models",
    "/eval": "Evaluate",
}


def test_each_page_has_the_one_header(tmp_path: Path, db_url: str) -> None:
    proc, base = start_server(db=db_url, world=write_world(tmp_path), home=tmp_path)
    seen: dict[str, tuple[str, list[str], list[str], list[str]]] = {}
    try:
        with chromium() as browser:
            for path in PAGES:
                page = browser.new_page(viewport={"width": 1400, "height": 900})
                errors: list[str] = []
                page.on("pageerror", lambda e, errors=errors: errors.append(str(e)))
                page.on(
                    "console",
                    lambda m, errors=errors: m.type == "error" and errors.append(m.text),
                )
                page.on(  # the favicon included: a page asks for nothing the server lacks
                    "response",
                    lambda r, errors=errors: r.status >= 400
                    and errors.append(f"HTTP {r.status} {r.url}"),
                )
                page.on(
                    "requestfailed",
                    lambda r, errors=errors: errors.append(f"{r.url}: {r.failure}"),
                )
                page.goto(base + path, wait_until="load")
                page.wait_for_selector("header nav a")
                page.wait_for_timeout(1000)  # the requests a page makes once it has loaded
                links = page.eval_on_selector_all(
                    "header nav a", "as => as.map(a => a.getAttribute('href'))"
                )
                bold = page.eval_on_selector_all("header nav b", "bs => bs.map(b => b.textContent)")
                seen[path] = (page.inner_text("header h1"), links, bold, errors)
                page.close()
    finally:
        proc.terminate()
        proc.wait(timeout=20)
    for path, label in PAGES.items():
        title, links, bold, errors = seen[path]
        assert title == "rdlnav"
        assert bold == [label], f"{path} shows itself in bold"
        assert links == [other for other in PAGES if other != path], f"{path} links the others"
        assert not errors, f"{path}: {errors}"


def test_the_training_page_offers_the_servers_kinds(tmp_path: Path, db_url: str) -> None:
    with serving(db=db_url, world=write_world(tmp_path), home=tmp_path) as base:
        kinds = get_json(f"{base}/api/kinds")
        default = get_json(f"{base}/api/training/defaults")["controller"]
        with chromium() as browser:
            page = browser.new_page(viewport={"width": 1400, "height": 900})
            page.goto(base + "/train")
            page.wait_for_function("document.querySelector('#controller').options.length > 0")
            options = page.eval_on_selector_all(
                "#controller option", "os => os.map(o => [o.value, o.textContent])"
            )
            chosen = page.input_value("#controller")
            shown_help = page.inner_text("#controller-help")
            last = kinds[-1]
            page.select_option("#controller", last["kind"])
            last_help = page.inner_text("#controller-help")
            page.wait_for_selector("#jobs td.empty-row")  # a new server has run no job
            no_jobs = page.eval_on_selector("#jobs td", "td => [td.textContent, td.colSpan]")
    assert no_jobs == ["no jobs yet: collect demonstrations, or start a training or DAgger job", 6]
    assert options == [[k["kind"], k["label"]] for k in kinds]
    assert chosen == default, "the training default is chosen"
    assert shown_help == next(k["help"] for k in kinds if k["kind"] == default)
    assert last_help == last["help"]
