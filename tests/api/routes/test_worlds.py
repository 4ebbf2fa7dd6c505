"""Worlds over HTTP: the list, geometry, and switching refuses names that are not world files."""

from __future__ import annotations

from fastapi.testclient import TestClient


def test_worlds_and_geometry(client: TestClient) -> None:
    names = client.get("/api/worlds").json()
    assert "train" in names and "test" in names
    g = client.get("/api/worlds/train/geometry").json()
    assert len(g["route"]) > 3 and len(g["route"][0]) == 2 and len(g["extent"]) == 4
    assert g["pits"] and {"x", "y", "radius"} <= set(g["pits"][0])
    assert client.get("/api/worlds/nowhere/geometry").status_code == 404


def test_switching_to_a_path_is_refused(client: TestClient) -> None:
    r = client.post("/api/world", json={"world": "../../etc/passwd"})
    assert r.status_code == 404 and "no world named" in r.json()["detail"]
    assert client.get("/api/state").json()["world"] == "tiny"
