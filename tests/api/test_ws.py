"""The teleop WebSocket: bad frames get errors, the seat, the dead-man stop, keyboard turns."""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from pathlib import Path

from fastapi.testclient import TestClient
from websockets.exceptions import ConnectionClosed
from websockets.sync.client import connect

from rdlnav.api.ws import MAX_FRAME_BYTES
from tests.conftest import get_json, serving, start_server, write_world


def _next(ws, kind: str) -> dict:  # noqa: ANN001
    while True:
        msg = ws.receive_json()
        if msg["type"] == kind:
            return msg


def test_malformed_messages_get_errors_and_the_connection_stays(client: TestClient) -> None:
    with client.websocket_connect("/ws") as ws:
        assert _next(ws, "hello")["seat"] is True
        for bad, words in [
            ("{nope", "invalid message"),
            (json.dumps({"type": "warp"}), "invalid message"),
            (json.dumps({"type": "key", "key": "left"}), "down"),
            (json.dumps({"type": "key", "key": "left", "down": True, "x": 1}), "Extra inputs"),
            ("x" * 20_000, "too large"),
        ]:
            ws.send_text(bad)
            assert words in _next(ws, "error")["error"]
        ws.send_bytes(b"\x00\x01")
        assert "JSON text" in _next(ws, "error")["error"]
        ws.send_json({"type": "ping", "t": 5})
        assert _next(ws, "pong")["t"] == 5
    assert client.get("/api/health").json()["simulation"] is True


def _strict(text: str) -> dict:
    """A message parsed as JSON proper: NaN and Infinity are not JSON."""

    def refuse(constant: str) -> None:
        raise AssertionError(f"the server sent {constant}, which is not JSON: {text[:80]}")

    return json.loads(text, parse_constant=refuse)


def _reply(receive_text: Callable[[], str], kinds: tuple[str, ...] = ("pong", "error")) -> dict:
    while True:
        msg = _strict(receive_text())
        if msg["type"] in kinds:
            return msg


def test_numbers_that_are_not_finite_are_refused_by_name(client: TestClient) -> None:
    with client.websocket_connect("/ws") as ws:
        _next(ws, "hello")
        for t in ("NaN", "Infinity", "-Infinity", "1e999", "1" * 400, '"nan"'):
            ws.send_text('{"type": "ping", "t": ' + t + "}")
            error = _reply(ws.receive_text)
            assert error["type"] == "error", (t, error)
            assert "ping.t: Input should be a finite number" in error["error"]
        ws.send_text('{"type": "ping", "t": 2.5}')
        assert _reply(ws.receive_text) == {"type": "pong", "t": 2.5}


def test_tags_over_the_websocket_have_the_rest_api_limits(client: TestClient) -> None:
    with client.websocket_connect("/ws") as ws:
        _next(ws, "hello")
        for tags, words in [(["x" * 65], "tags.0"), (["t"] * 51, "tags: List should have at most")]:
            ws.send_json({"type": "action", "action": "record", "tags": tags})
            assert words in _next(ws, "error")["error"]
        ws.send_json({"type": "action", "action": "record", "tags": ["x" * 64] * 50})
        episode = _next(ws, "ok")["result"]
    listed = {e["id"]: e for e in client.get("/api/episodes").json()}
    assert listed[episode]["tags"] == ["x" * 64] * 50


def test_an_oversized_message_to_a_real_server_gets_an_error(tmp_path: Path) -> None:
    # uvicorn closes a connection on a message over its own limit; up to that limit, which is
    # far above the app's, a large message is answered like any other bad one.
    with serving(db=tmp_path / "ws.db", world=write_world(tmp_path), home=tmp_path) as base:
        with connect(base.replace("http", "ws") + "/ws", max_size=None) as ws:
            for size in ((1 << 20) + 1, MAX_FRAME_BYTES):
                ws.send("x" * size)
                error = _reply(ws.recv)
                assert error["error"] == (
                    f"message too large ({size} bytes; the limit is 16384)"
                ), error
            ws.send(json.dumps({"type": "ping", "t": 1}))
            assert _reply(ws.recv) == {"type": "pong", "t": 1.0}
            ws.send("x" * (MAX_FRAME_BYTES + 1))
            try:
                while True:
                    ws.recv(timeout=10)
            except ConnectionClosed as closed:
                assert closed.rcvd is not None and closed.rcvd.code == 1009


def test_one_seat_watchers_cannot_drive_and_seat_hands_over(client: TestClient) -> None:
    with client.websocket_connect("/ws") as a, client.websocket_connect("/ws") as b:
        assert _next(a, "hello")["seat"] is True and _next(b, "hello")["seat"] is False
        b.send_json({"type": "key", "key": "left", "down": True})
        assert "watching" in _next(b, "error")["error"]
        b.send_json({"type": "seat", "take": True})
        assert _next(b, "ok")["result"] is True
        assert _next(b, "state")["seat"] is True
        a.send_json({"type": "action", "action": "start"})
        assert "watching" in _next(a, "error")["error"]


def test_holding_left_turns_left_and_silence_stops_the_robot(client: TestClient) -> None:
    with client.websocket_connect("/ws") as ws:
        _next(ws, "hello")
        ws.send_json({"type": "action", "action": "start"})
        _next(ws, "ok")
        yaw0 = client.get("/api/state").json()["pose"]["yaw"]
        ws.send_json({"type": "key", "key": "left", "down": True})
        for _ in range(6):  # 0.75 s of heartbeats while the key is held
            time.sleep(0.125)
            ws.send_json({"type": "ping"})
        s = client.get("/api/state").json()
        turned = (s["pose"]["yaw"] - yaw0 + 180) % 360 - 180
        assert turned > 25 and s["keys"] == ["left"] and s["command"] == 30
        ws.send_json({"type": "key", "key": "left", "down": False})
        assert client.get("/api/state").json()["driving"] is True
        time.sleep(1.6)  # no heartbeat for more than a second: the dead-man stops the robot
        s = client.get("/api/state").json()
        assert s["driving"] is False and s["keys"] == []


def test_serve_deadman_s_lets_a_slow_tab_drive_on(tmp_path: Path) -> None:
    # 1.6 s without a heartbeat stops driving with the default second (above); with
    # `rdlnav serve --deadman-s 3` it is a slow link, and past 3 s the robot stops.
    world = write_world(tmp_path)
    args = ["--deadman-s", "3"]
    with serving(db=tmp_path / "d.db", world=world, home=tmp_path, args=args) as base:
        with connect(base.replace("http", "ws") + "/ws") as ws:
            ws.send(json.dumps({"type": "action", "action": "start"}))
            assert _reply(ws.recv, ("ok", "error"))["type"] == "ok"
            time.sleep(1.6)
            assert get_json(f"{base}/api/state")["driving"] is True
            time.sleep(2.0)
            assert get_json(f"{base}/api/state")["driving"] is False


def test_discard_needs_confirmation_and_deletes_the_episode(client: TestClient) -> None:
    with client.websocket_connect("/ws") as ws:
        _next(ws, "hello")
        ws.send_json({"type": "action", "action": "record", "operator": "x"})
        episode = _next(ws, "ok")["result"]
        ws.send_json({"type": "action", "action": "discard"})
        assert "confirm" in _next(ws, "error")["error"]
        ws.send_json({"type": "action", "action": "discard", "confirm": True})
        assert _next(ws, "ok")["result"] == episode
    assert episode not in [e["id"] for e in client.get("/api/episodes").json()]
    assert client.get("/api/state").json()["recording"] is None


def test_world_switcher_loads_another_world(client: TestClient) -> None:
    assert "test" in client.get("/api/worlds").json()
    r = client.post("/api/world", json={"world": "test"})
    assert r.status_code == 200 and r.json()["world"] == "test"
    assert client.get("/api/health").json()["world"] == "test"


def _picture(ws, timeout: float) -> tuple[dict, dict]:  # noqa: ANN001
    """The first state and camera frame a tab gets; fails if either is not there in time."""
    got: dict[str, dict] = {}
    deadline = time.monotonic() + timeout
    while len(got) < 2 and (left := deadline - time.monotonic()) > 0:
        try:
            msg = json.loads(ws.recv(timeout=left))
        except TimeoutError:
            break
        if msg["type"] in ("state", "frame"):
            got.setdefault(msg["type"], msg)
    assert len(got) == 2, f"within {timeout} s the tab got only {sorted(got)}"
    return got["state"], got["frame"]


def test_a_tab_that_connects_while_paused_gets_the_state_and_the_picture(tmp_path: Path) -> None:
    proc, base = start_server(db=tmp_path / "ws.db", world=write_world(tmp_path), home=tmp_path)
    url = base.replace("http", "ws") + "/ws"
    try:
        with connect(url, max_size=None) as first:
            state, shown = _picture(first, timeout=5)
            assert not state["driving"]
            for _ in range(2):  # a reload, and a second tab beside the first
                with connect(url, max_size=None) as later:
                    assert json.loads(later.recv(timeout=5))["type"] == "hello"
                    now, frame = _picture(later, timeout=2)
                    assert frame["rgb"] == shown["rgb"] and len(frame["depth"]) > 1000
                    assert now["pose"] == state["pose"] and now["seat"] is False
    finally:
        proc.terminate()
        proc.wait(timeout=20)
