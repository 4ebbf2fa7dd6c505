"""Access control: with a token nothing answers without it; without one, only loopback."""

from __future__ import annotations

import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import pytest
from fastapi.testclient import TestClient
from starlette.testclient import WebSocketDenialResponse

from rdlnav.api import auth, create_app
from rdlnav.api.auth import COOKIE, Sessions, Throttle, safe_next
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
    assert gated.get("/api/state").status_code == 401



@pytest.fixture
def clock(monkeypatch: pytest.MonkeyPatch) -> list[float]:
    """The gate's clock, in seconds; a test moves it on by adding to clock[0]."""
    now = [1000.0]
    monkeypatch.setattr(auth, "_now", lambda: now[0])
    return now


def _log_in(client: TestClient) -> str:
    """Log in with the form; the session id, which the client is then made to forget."""
    r = client.post("/login", data={"token": TOKEN, "next": "/"}, follow_redirects=False)
    assert r.status_code == 303, r.text
    sid = client.cookies[COOKIE]
    client.cookies.clear()
    return sid


def _with(sid: str) -> dict[str, str]:
    return {"Cookie": f"{COOKIE}={sid}"}


def test_a_session_is_a_random_id_that_logout_ends(gated: TestClient) -> None:
    r = gated.post("/login", data={"token": TOKEN, "next": "/"}, follow_redirects=False)
    cookie = r.headers["set-cookie"]
    assert "Max-Age=43200" in cookie and "HttpOnly" in cookie and "SameSite=Strict" in cookie
    assert "Secure" not in cookie  # plain http
    gated.cookies.clear()
    first, second = _log_in(gated), _log_in(gated)
    assert first != second and len(first) >= 40 and TOKEN not in first
    assert gated.get("/api/state", headers=_with(first)).status_code == 200
    out = gated.get("/logout", headers=_with(first), follow_redirects=False)
    assert out.status_code == 303 and "Max-Age=0" in out.headers["set-cookie"]
    # The old cookie, sent again (as a copy of it would be), no longer opens anything.
    assert gated.get("/api/state", headers=_with(first)).status_code == 401
    page = gated.get("/", headers=_with(first) | {"Accept": "text/html"}, follow_redirects=False)
    assert page.status_code == 303 and page.headers["location"].startswith("/login")
    with pytest.raises(WebSocketDenialResponse) as denied:
        with gated.websocket_connect("/ws", headers=_with(first)):
            pass
    assert denied.value.status_code == 401
    assert gated.get("/api/state", headers=_with(second)).status_code == 200  # others stay


def test_a_session_lasts_twelve_hours_from_login(gated: TestClient, clock: list[float]) -> None:
    sid = _log_in(gated)
    clock[0] += 12 * 3600 - 1
    assert gated.get("/api/state", headers=_with(sid)).status_code == 200
    clock[0] += 2
    assert gated.get("/api/state", headers=_with(sid)).status_code == 401
    assert gated.get("/api/state", headers=BEARER).status_code == 200  # the token still works


def test_the_cookie_is_secure_when_the_request_came_over_https(gated: TestClient) -> None:
    tls = TestClient(gated.app, base_url="https://testserver")
    r = tls.post("/login", data={"token": TOKEN, "next": "/"}, follow_redirects=False)
    assert r.status_code == 303 and "; Secure" in r.headers["set-cookie"]
    assert "; Secure" in tls.get("/logout", follow_redirects=False).headers["set-cookie"]
    # Over plain http a client's own X-Forwarded-Proto is not believed (uvicorn rewrites the
    # scheme from it for a trusted proxy only).
    forged = {"X-Forwarded-Proto": "https"}
    r = gated.post(
        "/login", data={"token": TOKEN, "next": "/"}, headers=forged, follow_redirects=False
    )
    assert "Secure" not in r.headers["set-cookie"]


def test_wrong_tokens_are_limited_per_address(gated: TestClient, clock: list[float]) -> None:
    sid = _log_in(gated)  # a browser logged in before the attack
    wrong = {"Authorization": "Bearer guess"}
    for _ in range(5):
        assert gated.get("/api/state", headers=wrong).status_code == 401
        clock[0] += 1
    r = gated.get("/api/state", headers=wrong)
    assert r.status_code == 429 and r.headers["retry-after"] == "55"
    assert "too many wrong tokens" in r.json()["detail"]
    # Now even the right token is refused from this address, by every way in.
    assert gated.get("/api/state", headers=BEARER).status_code == 429
    form = gated.post("/login", data={"token": TOKEN, "next": "/"}, follow_redirects=False)
    assert form.status_code == 429 and form.headers["retry-after"] == "55"
    assert "too many wrong tokens" in form.text and COOKIE not in gated.cookies
    with pytest.raises(WebSocketDenialResponse) as denied:
        with gated.websocket_connect("/ws", headers=BEARER):
            pass
    assert denied.value.status_code == 429
    assert gated.get("/api/state", headers=_with(sid)).status_code == 200  # the browser drives on
    clock[0] += 55  # the oldest wrong token is a minute old
    assert gated.get("/api/state", headers=BEARER).status_code == 200


def test_wrong_tokens_in_the_login_form_count_too(gated: TestClient, clock: list[float]) -> None:
    for _ in range(5):
        r = gated.post("/login", data={"token": "guess", "next": "/"}, follow_redirects=False)
        assert r.status_code == 401 and "wrong token" in r.text
    assert gated.get("/api/state", headers=BEARER).status_code == 429
    clock[0] += 60
    assert _log_in(gated)


def test_the_gate_remembers_a_bounded_number_of_addresses_and_sessions(
    clock: list[float],
) -> None:
    throttle = Throttle(limit=2, window_s=60, max_addresses=3)
    for i in range(1000):
        throttle.wrong(f"10.0.{i // 250}.{i % 250}")
    assert len(throttle) == 3
    throttle.wrong("10.0.3.249")  # the most recent address is remembered
    assert throttle.retry_after("10.0.3.249") == 60 and throttle.retry_after("10.0.0.0") is None
    clock[0] += 60
    assert throttle.retry_after("10.0.3.249") is None and len(throttle) == 2
    sessions = Sessions(lifetime_s=100, limit=3)
    ids = [sessions.open() for _ in range(5)]
    assert [sessions.valid(i) for i in ids] == [False, False, True, True, True]
    sessions.close(ids[2])
    assert not sessions.valid(ids[2]) and not sessions.valid("") and not sessions.valid(None)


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
