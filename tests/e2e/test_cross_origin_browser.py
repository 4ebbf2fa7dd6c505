"""A page of another origin, open in the same Chromium, can neither drive, record, discard nor
read the state of a loopback server without a token; the server's own page still can."""

from __future__ import annotations

import threading
from collections.abc import Iterator
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path

import pytest

from rdlnav._net import free_port
from tests.conftest import db_rows, get_json, start_server, write_world
from tests.e2e.browser import chromium

# What a hostile page tries, each attempt reporting what it saw into window.results.
ATTACK = """<!doctype html><script>
const base = "%(base)s", ws = base.replace("http", "ws") + "/ws";
window.results = {};
const post = (path, init) => fetch(base + path, {method: "POST", ...init})
  .then(r => r.type === "opaque" ? "opaque" : r.status).catch(e => "blocked");
window.attack = async () => {
  results.noCors = await post("/api/recording/start", {mode: "no-cors"});
  results.textPlain = await post("/api/recording/start",
    {mode: "no-cors", headers: {"Content-Type": "text/plain"}, body: "{}"});
  results.drive = await post("/api/drive", {mode: "no-cors",
    headers: {"Content-Type": "text/plain"}, body: JSON.stringify({driver: "random"})});
  results.read = await fetch(base + "/api/state").then(r => r.json()).then(
    s => "read " + JSON.stringify(s).length, e => "blocked");
  results.socket = await new Promise(done => {
    const s = new WebSocket(ws), seen = [];
    s.onopen = () => {
      s.send(JSON.stringify({type: "seat", take: true}));
      s.send(JSON.stringify({type: "action", action: "record"}));
      s.send(JSON.stringify({type: "action", action: "discard", confirm: true}));
    };
    s.onmessage = m => seen.push(JSON.parse(m.data).type);
    s.onclose = () => done(seen.length ? "read " + seen.join(",") : "refused");
    setTimeout(() => { s.close(); done(seen.length ? "read " + seen.join(",") : "silent"); },
               4000);
  });
  return results;
};
</script>"""


def _serve_page(html: str) -> tuple[ThreadingHTTPServer, str]:
    class Page(BaseHTTPRequestHandler):
        def do_GET(self) -> None:  # noqa: N802 (http.server's name)
            body = html.encode()
            self.send_response(200)
            self.send_header("Content-Type", "text/html")
            self.send_header("Content-Length", str(len(body)))
            self.end_headers()
            self.wfile.write(body)

        def log_message(self, *args: object) -> None:
            pass

    port = free_port()
    httpd = ThreadingHTTPServer(("127.0.0.1", port), Page)
    threading.Thread(target=httpd.serve_forever, daemon=True).start()
    return httpd, port


@pytest.fixture
def server(tmp_path: Path) -> Iterator[tuple[str, Path]]:
    db = tmp_path / "cross.db"
    proc, base = start_server(db=db, world=write_world(tmp_path), home=tmp_path)
    yield base, db
    proc.terminate()
    proc.wait(timeout=20)


def test_a_foreign_page_cannot_drive_record_discard_or_read(server: tuple[str, Path]) -> None:
    base, db = server
    httpd, port = _serve_page(ATTACK % {"base": base})
    before = get_json(f"{base}/api/state")
    try:
        with chromium() as browser:
            # Another port of the same host is same-site; another name for it is cross-site.
            for origin in (f"http://127.0.0.1:{port}", f"http://localhost:{port}"):
                page = browser.new_page()
                page.goto(origin + "/")
                results = page.evaluate("attack()")
                assert results["read"] == "blocked", (origin, results)
                assert results["socket"] in ("refused", "silent"), (origin, results)
                page.close()
                state = get_json(f"{base}/api/state")
                assert state["recording"] is None, (origin, results, state)
                assert state["driver"] == before["driver"], (origin, results, state)
                assert db_rows(db, "SELECT id FROM episode") == [], (origin, results)
            # The server's own page, in the same browser, drives and records.
            page = browser.new_page()
            page.goto(base + "/")
            page.wait_for_function("document.querySelector('#seat').textContent === 'you drive'")
            page.evaluate(
                "fetch('/api/recording/start', {method: 'POST',"
                " headers: {'Content-Type': 'application/json'}, body: '{}'})"
                ".then(r => r.status)"
            )
            page.wait_for_timeout(500)
            assert get_json(f"{base}/api/state")["recording"] is not None
    finally:
        httpd.shutdown()
