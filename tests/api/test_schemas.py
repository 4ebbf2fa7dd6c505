"""Request models: one limit on tags, for the REST API and the teleop WebSocket alike."""

from __future__ import annotations

from fastapi.testclient import TestClient

from rdlnav.api.schemas import MAX_TAG_CHARS, MAX_TAGS, EditRequest, RecordingStart
from rdlnav.api.ws import ActionMsg


def test_the_websocket_and_the_rest_api_take_the_same_tags() -> None:
    tags = RecordingStart.model_json_schema()["properties"]["tags"]
    assert ActionMsg.model_json_schema()["properties"]["tags"] == tags
    assert tags["maxItems"] == MAX_TAGS and tags["items"]["maxLength"] == MAX_TAG_CHARS
    tag = EditRequest.model_json_schema()["properties"]["tag"]
    assert {"type": "string", "maxLength": MAX_TAG_CHARS} in tag["anyOf"]


def test_a_long_tag_or_too_many_are_refused_over_rest(lab: tuple[TestClient, str]) -> None:
    client, _ = lab
    for tags, where in [
        (["x" * 100_000], ["body", "tags", 0]),
        (["x" * (MAX_TAG_CHARS + 1)], ["body", "tags", 0]),
        (["t"] * (MAX_TAGS + 1), ["body", "tags"]),
    ]:
        r = client.post("/api/recording/start", json={"tags": tags})
        assert r.status_code == 422 and r.json()["detail"][0]["loc"] == where, r.text[:300]
    assert client.get("/api/state").json()["recording"] is None
    edit = {"kind": "tag", "start": 0, "end": 3, "tag": "x" * (MAX_TAG_CHARS + 1)}
    r = client.post("/api/episodes/1/edits", json=edit)
    assert r.status_code == 422 and r.json()["detail"][0]["loc"] == ["body", "tag"]
    bulk = {"ids": [1], "action": "tag", "value": "x" * (MAX_TAG_CHARS + 1)}
    assert client.post("/api/episodes/bulk", json=bulk).status_code == 422
    longest = ["x" * MAX_TAG_CHARS] * MAX_TAGS
    r = client.post("/api/recording/start", json={"tags": longest})
    assert r.status_code == 200
    client.post("/api/recording/stop")
    listed = {e["id"]: e for e in client.get("/api/episodes").json()}
    assert listed[r.json()["episode_id"]]["tags"] == longest
