"""Episodes over HTTP: the labeler's table, bulk actions and soft delete, replay in 3D."""

from __future__ import annotations

import time

from fastapi.testclient import TestClient

from rdlnav.sim import FAILURE_KEYS


def test_table_bulk_tag_split_and_soft_delete(lab: tuple[TestClient, str]) -> None:
    client, _ = lab
    rows = client.get("/api/episodes/table").json()
    assert [r["id"] for r in rows] == [3, 2, 1]
    assert sum(rows[0]["commands"].values()) == 40 and set(rows[0]["failures"]) == set(FAILURE_KEYS)
    assert rows[0]["duration_s"] == 40 * 0.4 and rows[0]["tags"] == ["random"]
    client.post("/api/episodes/bulk", json={"ids": [1, 2], "action": "split", "value": "val"})
    client.post("/api/episodes/bulk", json={"ids": [1], "action": "tag", "value": "clean"})
    client.post("/api/episodes/bulk", json={"ids": [3], "action": "delete"})
    assert [r["id"] for r in client.get("/api/episodes/table?split=val").json()] == [2, 1]
    assert [r["id"] for r in client.get("/api/episodes/table?tag=clean").json()] == [1]
    assert [r["id"] for r in client.get("/api/episodes/table?deleted=true").json()] == [3]
    assert [r["id"] for r in client.get("/api/episodes/table?sort=id").json()] == [1, 2]
    assert 3 not in [e["id"] for e in client.get("/api/episodes").json()]
    client.post("/api/episodes/bulk", json={"ids": [3], "action": "restore"})
    assert 3 in [e["id"] for e in client.get("/api/episodes").json()]
    r = client.post("/api/episodes/bulk", json={"ids": [1], "action": "split", "value": "x"})
    assert r.status_code == 422


def test_a_bulk_action_naming_a_missing_episode_changes_none(lab: tuple[TestClient, str]) -> None:
    client, _ = lab
    r = client.post("/api/episodes/bulk", json={"ids": [1, 99], "action": "tag", "value": "x"})
    assert r.status_code == 404 and r.json()["detail"] == "no episode 99"
    assert [r["id"] for r in client.get("/api/episodes/table?tag=x").json()] == []
    r = client.post("/api/episodes/bulk", json={"ids": [1], "action": "tag"})
    assert r.status_code == 422 and "value" in r.json()["detail"]
    ok = client.post("/api/episodes/bulk", json={"ids": [1, 2], "action": "tag", "value": "x"})
    assert ok.json() == {"changed": [1, 2]}


def test_replay_moves_the_robot_along_the_recorded_poses(lab: tuple[TestClient, str]) -> None:
    client, _ = lab
    tracks = client.get("/api/episodes/1/tracks").json()
    r = client.post("/api/episodes/1/replay")
    assert r.status_code == 200 and r.json()["frames"] == 40
    time.sleep(1.0)
    s = client.get("/api/state").json()
    assert not s["driving"] and s["replaying"] == 1
    replay = s["replay"]
    assert replay["episode_id"] == 1 and replay["frames"] == 40, "the state says what is replayed"
    assert 2 <= replay["frame"] <= 6 and 0.5 <= replay["t_s"] <= 1.5
    dist = [
        ((x - s["pose"]["x"]) ** 2 + (y - s["pose"]["y"]) ** 2) ** 0.5
        for x, y in zip(tracks["x"], tracks["y"], strict=True)
    ]
    nearest = dist.index(min(dist))
    assert min(dist) < 0.1 and 1 <= nearest <= 5, "about 2.5 recorded frames a second"


def test_text_with_a_nul_character_is_refused_naming_the_field(
    lab: tuple[TestClient, str],
) -> None:
    """PostgreSQL's text columns cannot store a NUL: it would be a 500 there, so every engine
    refuses it as input."""
    client, _ = lab
    nul = "a\x00b"
    r = client.get("/api/episodes/table", params={"world": nul})
    assert r.status_code == 422 and r.json()["detail"][0]["loc"] == ["query", "world"], r.text
    for path, body, field in [
        ("/api/episodes/bulk", {"ids": [1], "action": "tag", "value": nul}, "value"),
        ("/api/episodes/1/edits", {"kind": "tag", "start": 0, "end": 1, "tag": nul}, "tag"),
        ("/api/episodes/1/edits", {"kind": "trim", "start": 0, "end": 1, "author": nul}, "author"),
        ("/api/recording/start", {"notes": nul}, "notes"),
        ("/api/recording/start", {"tags": ["ok", nul]}, "tags"),
        ("/api/jobs", {"kind": "eval", "model": "expert", "world": "tiny", "group": nul}, "group"),
    ]:
        r = client.post(path, json=body)
        assert r.status_code == 422, (path, r.text)
        assert r.json()["detail"][0]["loc"][-1] == field and "NUL" in r.text, r.text
    assert client.get("/api/episodes/table").json()[0]["tags"] == ["random"], "nothing changed"
    assert client.get("/api/jobs").json() == []


def test_the_served_world_files_episodes_replay_after_a_switch(lab: tuple[TestClient, str]) -> None:
    """The served world file lies outside worlds/: after another world is loaded, its episodes
    still replay, and it loads again by name."""
    client, _ = lab
    r = client.post("/api/world", json={"world": "gen:101"})
    assert r.status_code == 200 and r.json()["world"] == "gen-101", r.text
    expert = client.get("/api/episodes/1/expert")  # the labeler's expert track
    assert expert.status_code == 200 and len(expert.json()["command"]) == 40, expert.text
    r = client.post("/api/episodes/1/replay")
    assert r.status_code == 200, r.text
    s = client.get("/api/state").json()
    assert s["world"] == "tiny" and s["replaying"] == 1
    client.post("/api/world", json={"world": "gen:101"})
    r = client.post("/api/world", json={"world": "tiny"})
    assert r.status_code == 200 and r.json()["world"] == "tiny", r.text
    r = client.post("/api/world", json={"world": "nowhere"})
    assert r.status_code == 422 and "no world named 'nowhere'" in r.json()["detail"]
