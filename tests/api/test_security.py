"""The same-origin guard on a tiny app: foreign hosts, origins and non-JSON writes refused."""

from __future__ import annotations

import pytest
from fastapi import FastAPI, WebSocket
from fastapi.testclient import TestClient
from starlette.testclient import WebSocketDenialResponse

from rdlnav.api.security import SameOriginGuard, host_name

JSON = {"content-type": "application/json"}
WS = "ws://127.0.0.1:8812/ws"  # the test client's WebSockets ignore base_url


def _client(allowed: tuple[str, ...] = (), base: str = "http://127.0.0.1:8812") -> TestClient:
    app = FastAPI()

    @app.get("/api/state")
    def state() -> dict:
        return {"ok": True}

    @app.post("/api/recording/start")
    def start() -> dict:
        return {"recording": True}

    @app.post("/login")
    def login() -> dict:
        return {"form": True}

    @app.websocket("/ws")
    async def ws(socket: WebSocket) -> None:
        await socket.accept()
        await socket.send_json({"hello": 1})
        await socket.close()

    app.add_middleware(SameOriginGuard, allowed_hosts=allowed)
    return TestClient(app, base_url=base)


def test_the_servers_own_pages_pass() -> None:
    c = _client()
    own = {"origin": "http://127.0.0.1:8812", "sec-fetch-site": "same-origin"} | JSON
    assert c.post("/api/recording/start", headers=own).status_code == 200
    assert c.get("/api/state", headers={"sec-fetch-site": "same-origin"}).status_code == 200
    with c.websocket_connect(WS, headers={"origin": "http://127.0.0.1:8812"}) as ws:
        assert ws.receive_json() == {"hello": 1}


def test_scripts_without_origin_pass_with_json() -> None:
    c = _client()
    assert c.post("/api/recording/start", headers=JSON).status_code == 200
    with c.websocket_connect(WS) as ws:
        assert ws.receive_json() == {"hello": 1}


@pytest.mark.parametrize("kind", ["text/plain", "application/x-www-form-urlencoded", None])
def test_a_write_that_is_not_json_is_415(kind: str | None) -> None:
    headers = {"content-type": kind} if kind else {}
    for body in (b"x", b""):
        r = _client().post("/api/recording/start", headers=headers, content=body)
        if kind is None and not body:
            assert r.status_code == 200, "curl -X POST: no body, no type, no Origin"
        else:
            assert r.status_code == 415
            assert "application/json" in r.json()["detail"]


def test_a_foreign_origin_can_neither_write_nor_read() -> None:
    c = _client()
    evil = {"origin": "http://evil.example"}
    r = c.post("/api/recording/start", headers=evil | JSON)
    assert r.status_code == 403 and "evil.example" in r.json()["detail"]
    assert c.get("/api/state", headers=evil).status_code == 403
    other_port = {"origin": "http://127.0.0.1:3000"}
    assert c.post("/api/recording/start", headers=other_port | JSON).status_code == 403
    assert c.get("/api/state", headers={"origin": "null"}).status_code == 403


def test_a_foreign_origin_cannot_open_the_websocket() -> None:
    c = _client()
    with pytest.raises(WebSocketDenialResponse) as refused, c.websocket_connect(
        WS, headers={"origin": "http://evil.example"}
    ):
        pass
    assert refused.value.status_code == 403


@pytest.mark.parametrize("site", ["cross-site", "same-site"])
def test_cross_site_fetches_are_refused_but_links_work(site: str) -> None:
    c = _client()
    assert c.get("/api/state", headers={"sec-fetch-site": site}).status_code == 403
    link = {"sec-fetch-site": site, "sec-fetch-mode": "navigate"}
    assert c.get("/api/state", headers=link).status_code == 200
    assert c.post("/login", headers=link).status_code == 403  # a cross-site form post


def test_a_foreign_host_is_400_dns_rebinding() -> None:
    c = _client(base="http://evil.example:8812")
    r = c.get("/api/state")
    assert r.status_code == 400 and "evil.example" in r.json()["detail"]
    with pytest.raises(WebSocketDenialResponse) as refused, c.websocket_connect(
        "ws://evil.example:8812/ws"
    ):
        pass
    assert refused.value.status_code == 400


def test_configured_hosts_and_any_host() -> None:
    assert _client(("rdlnav.lab",), base="http://rdlnav.lab").get("/api/state").status_code == 200
    assert _client(("*",), base="http://10.1.2.3:8000").get("/api/state").status_code == 200
    for base in ("http://localhost:8000", "http://[::1]:8000", "http://127.0.0.2"):
        assert _client(base=base).get("/api/state").status_code == 200


def test_the_origin_port_is_compared_with_its_scheme_default() -> None:
    c = _client(("rdlnav.lab",), base="http://rdlnav.lab")
    assert c.get("/api/state", headers={"origin": "https://rdlnav.lab"}).status_code == 200
    assert c.get("/api/state", headers={"origin": "http://rdlnav.lab:80"}).status_code == 200
    assert c.get("/api/state", headers={"origin": "http://rdlnav.lab:81"}).status_code == 403


def test_host_name_parses_ports_and_brackets() -> None:
    assert host_name("127.0.0.1:8000") == "127.0.0.1"
    assert host_name("[::1]:8000") == "::1"
    assert host_name("LocalHost") == "localhost"
    assert host_name("a:b:c") is None
    assert host_name("") is None
