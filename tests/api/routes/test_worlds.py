"""Worlds over HTTP: the list and the choices, geometry, and switching, which takes worlds of
worlds/ and generated worlds and refuses any other name."""

from __future__ import annotations

from fastapi.testclient import TestClient


def test_worlds_and_geometry(client: TestClient) -> None:
    names = client.get("/api/worlds").json()
    assert "train" in names and "test" in names
    g = client.get("/api/worlds/train/geometry").json()
    assert len(g["route"]) > 3 and len(g["route"][0]) == 2 and len(g["extent"]) == 4
    assert g["pits"] and {"x", "y", "radius"} <= set(g["pits"][0])
    assert client.get("/api/worlds/nowhere/geometry").status_code == 404


def test_the_choices_offer_the_generated_evaluation_worlds(client: TestClient) -> None:
    choices = {c["name"]: c for c in client.get("/api/worlds/choices").json()}
    assert {"train", "test", "gen:101", "gen:102", "gen:103"} <= set(choices)
    assert not choices["test"]["generated"] and choices["test"]["world"] == "test"
    assert choices["gen:102"] | {"description": ""} == {
        "name": "gen:102",
        "world": "gen-102",
        "generated": True,
        "starts": 7,
        "description": "",
    }


def test_a_generated_worlds_geometry_by_either_name(client: TestClient) -> None:
    g = client.get("/api/worlds/gen:101/geometry").json()
    assert len(g["route"]) > 3 and len(g["pits"]) == 13
    assert client.get("/api/worlds/gen-101/geometry").json() == g  # its episodes' name
    r = client.get("/api/worlds/gen:abc/geometry")
    assert r.status_code == 404 and "'gen:abc'" in r.json()["detail"]


def test_switching_to_a_path_or_a_bad_generated_name_is_refused(client: TestClient) -> None:
    r = client.post("/api/world", json={"world": "../../etc/passwd"})
    assert r.status_code == 422 and "no world named '../../etc/passwd'" in r.json()["detail"]
    r = client.post("/api/world", json={"world": "gen:-4"})
    assert r.status_code == 422 and "'gen:-4'" in r.json()["detail"]
    r = client.post("/api/drive", json={"driver": "expert", "world": "gen:x"})
    assert r.status_code == 422 and "'gen:x'" in r.json()["detail"]
    assert client.get("/api/state").json()["world"] == "tiny"


def test_the_live_robot_drives_in_a_generated_world(client: TestClient) -> None:
    r = client.post("/api/drive", json={"driver": "expert", "world": "gen:103"})
    assert r.status_code == 200, r.text
    state = client.get("/api/state").json()
    assert state["world"] == "gen-103" and state["driver"] == "expert" and state["driving"]
    assert client.post("/api/world", json={"world": "gen:101"}).json()["world"] == "gen-101"


def test_the_served_world_file_answers_to_its_name(client: TestClient) -> None:
    """The served world lies outside worlds/: its geometry, and switching back to it by name,
    work; the names of worlds/ still mean those worlds."""
    assert len(client.get("/api/worlds/tiny/geometry").json()["route"]) == 4
    client.post("/api/world", json={"world": "gen:101"})
    r = client.post("/api/world", json={"world": "tiny"})
    assert r.status_code == 200 and r.json()["world"] == "tiny", r.text


def test_a_served_file_named_like_a_world_of_worlds_does_not_hide_it(tmp_path, db_url) -> None:  # noqa: ANN001
    from rdlnav.api import create_app
    from tests.clients import app_cfg
    from tests.conftest import TINY_WORLD

    mine = tmp_path / "mine" / "train.toml"
    mine.parent.mkdir()
    mine.write_text(TINY_WORLD.format(extra_terrain="").replace('name = "tiny"', 'name = "train"'))
    app = create_app(app_cfg(world=str(mine), db=db_url, models_dir=tmp_path / "m"))
    with TestClient(app) as client:
        route = client.get("/api/worlds/train/geometry").json()["route"]
        assert len(route) > 5, "train is the world of worlds/, not the served file"
        client.post("/api/world", json={"world": "gen:101"})
        r = client.post("/api/world", json={"world": "train"})
        assert r.status_code == 200 and r.json()["world"] == "train"
        assert len(app.state.live.world.route.vertices) > 5
