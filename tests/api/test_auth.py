"""Access control: with a token nothing answers without it; without one, only loopback."""

from __future__ import annotations

import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import pytest
from fastapi.testclient import TestClient
from starlette.testclient import WebSocketDenialResponse

from rdlnav.api import create_app
from rdlnav.api.auth import COOKIE, safe_next, session_value
from tests.clients import app_cfg
from tests.conftest import write_world

TOKEN = "correct-horse-battery-staple"
BEARER = {"Authorization": f"Bearer {TOKEN}"}


@pytest.fixture
def gated(tmp_path: Path, db_url: str) -> Iterator[TestClient]:
    world = write_world(tmp_path)
    cfg = app_cfg(world=str(world), db=db_url, models_dir=tmp_path / "m", token=TOKEN)
    with TestClient(create_app(cfg)) as c:
        yield c


@pytest.mark.parametrize(
    "path", ["/api/health", "/api/state", "/api/jobs", "/openapi.json", "/docs", "/static/app.js"]
)
def test_every_route_needs_the_token(gated: TestClient, path: str) -> None:
    r = gated.get(path)
    assert r.status_code == 401 and r.headers["www-authenticate"] == "Bearer"
    assert "Authorization: Bearer" in r.json()["detail"]
    assert gated.get(path, headers={"Authorization": "Bearer wrong"}).status_code == 401
    assert gated.get(path, headers=BEARER).status_code == 200


def test_websockets_and_the_3d_view_refuse_without_the_token(gated: TestClient) -> None:
    for path in ("/ws", "/viser"):
        with pytest.raises(WebSocketDenialResponse) as denied:
            with gated.websocket_connect(path):
                pass
        assert denied.value.status_code == 401
    with gated.websocket_connect("/ws", headers=BEARER) as ws:
        assert ws.receive_json()["type"] == "hello"


def test_browser_logs_in_once_with_a_cookie(gated: TestClient) -> None:
    page = gated.get("/eval?x=1", headers={"Accept": "text/html"}, follow_redirects=False)
    assert page.status_code == 303 and page.headers["location"] == "/login?next=/eval%3Fx%3D1"
    form = gated.get("/login?next=/eval")
    assert form.status_code == 200 and 'name="token"' in form.text and 'value="/eval"' in form.text
    wrong = gated.post("/login", data={"token": "nope", "next": "/eval"}, follow_redirects=False)
    assert wrong.status_code == 401 and "wrong token" in wrong.text
    assert COOKIE not in gated.cookies
    ok = gated.post("/login", data={"token": TOKEN, "next": "/eval"}, follow_redirects=False)
    assert ok.status_code == 303 and ok.headers["location"] == "/eval"
    cookie = ok.headers["set-cookie"]
    assert "HttpOnly" in cookie and "SameSite=Strict" in cookie and TOKEN not in cookie
    assert gated.cookies[COOKIE] == session_value(TOKEN)
    assert gated.get("/api/state").status_code == 200
    assert gated.get("/eval").status_code == 200
    with gated.websocket_connect("/ws") as ws:  # the cookie opens the WebSocket too
        assert ws.receive_json()["type"] == "hello"
    # An open redirect is not on offer.
    evil = gated.post(
        "/login", data={"token": TOKEN, "next": "//evil.example"}, follow_redirects=False
    )
    assert evil.headers["location"] == "/"
    gated.get("/logout", follow_redirects=False)
    gated.cookies.clear()
    assert gated.get("/api/state").status_code == 401


def test_serving_beyond_loopback_needs_a_token(tmp_path: Path) -> None:
    env = {k: v for k, v in __import__("os").environ.items() if k != "RDLNAV_TOKEN"}
    r = subprocess.run(
        [sys.executable, "-m", "rdlnav.cli", "serve", "--host", "0.0.0.0", "--port", "1"],
        capture_output=True,
        text=True,
        timeout=60,
        env=env,
    )
    assert r.returncode == 2 and "needs an access token: set RDLNAV_TOKEN" in r.stderr


@pytest.mark.parametrize(
    "path",
    [
        "/api/models/..%2F..%2Fetc%2Fpasswd",
        "/api/evaluations/..%2F..%2Fetc",
        "/api/evaluations/..%2F..%2Fetc/figure.png",
        "/api/worlds/..%2F..%2Fetc%2Fpasswd/geometry",
        "/static/..%2F..%2Fpyproject.toml",
    ],
)
def test_no_path_parameter_escapes_its_folder(gated: TestClient, path: str) -> None:
    r = gated.get(path, headers=BEARER)
    assert r.status_code == 404, (path, r.status_code, r.text[:200])


def test_request_bodies_are_size_limited(gated: TestClient) -> None:
    big = b'{"controller": "rdl", "episodes": "' + b"x" * (2 << 20) + b'"}'
    r = gated.post("/api/jobs", content=big, headers=BEARER | {"Content-Type": "application/json"})
    assert r.status_code == 413 and "request body over 1048576 bytes" in r.json()["detail"]

    def chunks():  # no Content-Length: the body streams in, and is cut off all the same
        for _ in range(40):
            yield b"x" * 65536

    json_type = {"Content-Type": "application/json"}
    r = gated.post("/api/jobs", content=chunks(), headers=BEARER | json_type)
    assert r.status_code == 413
    assert gated.get("/api/health", headers=BEARER).json()["simulation"] is True


def test_the_login_page_escapes_where_it_sends_the_browser(gated: TestClient) -> None:
    form = gated.get('/login?next=/eval"><script>alert(1)</script>')
    assert form.status_code == 200 and "<script>" not in form.text
    assert 'value="/eval%22%3E%3Cscript%3Ealert(1)%3C/script%3E"' in form.text
    form = gated.get("/login", params={"next": "/eval?a=1&b='x'"})
    assert 'value="/eval?a=1&amp;b=&#x27;x&#x27;"' in form.text
    assert gated.get("/login?next=//evil.example").text.count('value="/"') == 1


# Browsers read a backslash as a slash and drop tabs and newlines: all these leave the server.
FOREIGN_TARGETS = [
    "//evil.example",
    "///evil.example",
    "/\\evil.example/",
    "/\\/evil.example",
    "/\t/evil.example",
    "/\n/evil.example",
    "/\r\n/evil.example",
    "/\r\nSet-Cookie: x=1",
    "/\x00/evil.example",
    "/eval\x7f",
    "http://evil.example/",
    "evil.example",
    "javascript:alert(1)",
    "",
]


@pytest.mark.parametrize("target", FOREIGN_TARGETS)
def test_a_target_a_browser_resolves_elsewhere_becomes_the_home_page(target: str) -> None:
    assert safe_next(target) == "/"


def test_a_target_on_this_server_is_kept() -> None:
    assert safe_next("/eval?x=1&y=/a#top") == "/eval?x=1&y=/a#top"
    assert safe_next("/label/%2F%2Fx") == "/label/%2F%2Fx"
    assert safe_next('/a b"<\u00e9>') == "/a%20b%22%3C%C3%A9%3E"


def test_after_login_the_browser_never_leaves_this_server(gated: TestClient) -> None:
    for target in FOREIGN_TARGETS:
        ok = gated.post("/login", data={"token": TOKEN, "next": target}, follow_redirects=False)
        assert (ok.status_code, ok.headers["location"]) == (303, "/"), repr(target)
        form = gated.get("/login", params={"next": target})
        assert form.text.count('value="/"') == 1, repr(target)
