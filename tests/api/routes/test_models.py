"""The model registry over HTTP: the list, one record, and what is not a model of models/."""

from __future__ import annotations

import tempfile
from pathlib import Path

from fastapi.testclient import TestClient

from tests.api.routes.fakes import corrupt_weights, save_autoencoder


def test_a_damaged_model_folder_leaves_the_list_working(client: TestClient, tmp_path: Path) -> None:
    models = tmp_path / "m"
    good = save_autoencoder(models)
    for name, text in {
        "deep": "[" * 100_000 + "]" * 100_000,  # deeper than Python's JSON parser goes
        "nested": '{"a": ' * 50 + "1" + "}" * 50,
        "cut": '{"id": "cut", "kind": "autoencoder"',
    }.items():
        (models / name).mkdir()
        (models / name / "model.json").write_text(text)
    r = client.get("/api/models")
    assert r.status_code == 200 and [m["id"] for m in r.json()] == [good.id], r.text
    assert client.get("/api/models", params={"kind": "autoencoder"}).json()[0]["id"] == good.id
    r = client.get("/api/models/deep")
    assert r.status_code == 404 and "deep/model.json" in r.json()["detail"], r.text
    assert client.get(f"/api/models/{good.id}").json()["id"] == good.id


def test_only_model_ids_of_models_dir_are_taken(client: TestClient) -> None:
    with tempfile.TemporaryDirectory() as elsewhere:  # a short path: ids are at most 100 long
        _refused_outside(client, save_autoencoder(Path(elsewhere)).path)
    for ref in ("a" * 5000, "\U0001d538" * 100):  # longer than a file name may be
        r = client.get(f"/api/models/{ref}")
        assert r.status_code == 404 and "not a model id" in r.json()["detail"], r.text
        r = client.post("/api/jobs", json={"autoencoder_id": ref[:100]})
        assert r.status_code == 422 and "autoencoder_id" in r.json()["detail"], r.text
    assert client.get("/api/jobs").json() == [], "no job was queued for a bad request"


def _refused_outside(client: TestClient, path: str) -> None:
    """A model folder outside models/ is refused wherever the web app takes a model."""
    r = client.post("/api/jobs", json={"autoencoder_id": path})
    assert r.status_code == 422 and "not a model id" in r.json()["detail"], r.text
    r = client.post("/api/jobs", json={"kind": "eval", "model": path, "world": "tiny"})
    assert r.status_code == 422 and "not a model id" in r.json()["detail"], r.text
    r = client.post("/api/drive", json={"driver": f"model:{path}"})
    assert r.status_code == 409 and "not a model id" in r.json()["detail"], r.text


def test_damaged_weights_are_refused_where_the_model_would_drive(
    lab: tuple[TestClient, str], tmp_path: Path
) -> None:
    from rdlnav.data import make_engine
    from rdlnav.learning import TrainCfg, train

    client, db = lab
    cfg = TrainCfg.from_params({"controller": "mlp", "epochs": 1})
    model = train(cfg, engine=make_engine(db), models_dir=tmp_path / "m")
    corrupt_weights(model)
    weights = f"{model.path}/model.safetensors"
    r = client.post("/api/jobs", json={"kind": "eval", "model": model.id, "world": "tiny"})
    assert r.status_code == 422 and weights in r.json()["detail"], r.text
    r = client.post("/api/drive", json={"driver": f"model:{model.id}"})
    assert r.status_code == 409 and weights in r.json()["detail"], r.text
    assert client.get(f"/api/models/{model.id}").json()["id"] == model.id, "its record reads"
