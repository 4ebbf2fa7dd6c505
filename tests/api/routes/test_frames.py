"""An episode's frames over HTTP: images, depth grids with their reconstruction, the expert."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from fastapi.testclient import TestClient

from rdlnav.control import COMMANDS
from rdlnav.data import make_engine
from tests.api.routes.fakes import corrupt_weights, save_autoencoder


def test_frame_images(lab: tuple[TestClient, str]) -> None:
    client, _ = lab
    rgb = client.get("/api/episodes/1/frames/3/rgb.jpg")
    assert rgb.status_code == 200 and rgb.content[:2] == b"\xff\xd8"
    depth = client.get("/api/episodes/1/frames/3/depth.png")
    assert depth.content[:4] == b"\x89PNG"
    assert client.get("/api/episodes/1/frames/999/rgb.jpg").status_code == 404
    arr = np.frombuffer(client.get("/api/episodes/1/frames/3/depth.jpg").content, np.uint8)
    assert arr.size > 1000


def test_grid_and_reconstruction(lab: tuple[TestClient, str], tmp_path: Path) -> None:
    from rdlnav.learning import AutoencoderCfg, TrainCfg, train

    client, db = lab
    g = client.get("/api/episodes/1/grid/0").json()
    assert len(g["grid"]) == 96 and g["reconstruction"] is None
    assert len(g["guide_cells"]) == 6 and len(g["guide_cells"][0]) == 8
    assert client.get("/api/episodes/1/grid/999").status_code == 404
    for index in (2**31, 2**63):  # beyond the INTEGER and BIGINT columns: never a query
        r = client.get(f"/api/episodes/1/grid/{index}")
        assert r.status_code == 422 and r.json()["detail"][0]["loc"] == ["path", "index"], r.text
    train(
        TrainCfg(controller="sdl", autoencoder=AutoencoderCfg(epochs=2)),
        engine=make_engine(db),
        models_dir=tmp_path / "m",
    )
    g = client.get("/api/episodes/1/grid/0").json()
    assert len(g["reconstruction"]) == 96 and g["autoencoder"].startswith("autoencoder-")


def test_a_damaged_newest_autoencoder_is_passed_over(
    lab: tuple[TestClient, str], tmp_path: Path
) -> None:
    client, _ = lab
    damaged = save_autoencoder(tmp_path / "m", created_at="2999-01-01T00:00:00+00:00")
    corrupt_weights(damaged)
    g = client.get("/api/episodes/1/grid/0")
    assert g.status_code == 200 and g.json()["reconstruction"] is None, g.text
    good = save_autoencoder(tmp_path / "m")  # older than the damaged one
    g = client.get("/api/episodes/1/grid/0")
    assert g.status_code == 200 and g.json()["autoencoder"] == good.id, g.text
    assert len(g.json()["reconstruction"]) == 96


def test_the_expert_track_repeats_the_clean_experts_labels(
    lab: tuple[TestClient, str], tmp_path: Path
) -> None:
    from rdlnav.control import ExpertController, rollout
    from rdlnav.data import Recorder
    from rdlnav.sim import Simulation
    from rdlnav.world import load_world

    client, db = lab
    world = load_world("train")  # the expert needs the episode's world file
    sim, rec = Simulation(world), Recorder(make_engine(db))
    episode = rec.start(world="train", driver="expert", control_period_s=0.4)
    rollout(sim, ExpertController(world), steps=15, on_step=rec.add)
    rec.stop()
    sim.close()
    recorded = client.get(f"/api/episodes/{episode}/tracks").json()["recorded"]
    expert = client.get(f"/api/episodes/{episode}/expert").json()["command"]
    assert len(expert) == 15 and expert == recorded
    assert set(expert) <= set(COMMANDS.values)
    r = client.get("/api/episodes/1/expert")  # recorded on the served world, outside worlds/
    assert r.status_code == 200 and len(r.json()["command"]) == 40, r.text
    # Recorded on a world the server does not know (a file it never loaded).
    tiny = load_world(tmp_path / "tiny.toml")
    sim, rec = Simulation(tiny), Recorder(make_engine(db))
    unknown = rec.start(world="elsewhere", driver="expert", control_period_s=0.4)
    rollout(sim, ExpertController(tiny), steps=3, on_step=rec.add)
    rec.stop()
    sim.close()
    r = client.get(f"/api/episodes/{unknown}/expert")
    assert r.status_code == 404 and "no world named 'elsewhere'" in r.json()["detail"]
    assert client.get("/api/episodes/9/expert").status_code == 404


def test_the_expert_track_of_an_episode_on_a_generated_world(lab: tuple[TestClient, str]) -> None:
    from rdlnav.control import ExpertController, rollout
    from rdlnav.data import Recorder
    from rdlnav.sim import Simulation
    from rdlnav.world import load_world

    client, db = lab
    world = load_world("gen:102")
    sim, rec = Simulation(world), Recorder(make_engine(db))
    episode = rec.start(world=world.spec.name, driver="expert", control_period_s=0.4)
    rollout(sim, ExpertController(world), steps=5, on_step=rec.add)
    rec.stop()
    sim.close()
    recorded = client.get(f"/api/episodes/{episode}/tracks").json()["recorded"]
    assert client.get(f"/api/episodes/{episode}/expert").json()["command"] == recorded
