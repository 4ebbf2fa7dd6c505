"""A DAgger job through the API: rounds reported as events, the result holding every round;
bad requests refused with the field named."""

from __future__ import annotations

import json

from fastapi.testclient import TestClient

from tests.conftest import wait_job

TINY = {
    "kind": "dagger",
    "controller": "mlp",
    "rounds": 1,
    "frames_per_round": 20,
    "episode_steps": 10,
    "mode": "all",
    "world": "tiny",
    "epochs": 2,
    "val_steps": 15,
}


def test_a_dagger_job_reports_each_round(app_client: TestClient) -> None:
    # Validated on the served world and on a generated one, from start pose 0 of each.
    body = TINY | {"val_worlds": ["tiny", "gen:101"], "val_starts": [0]}
    r = app_client.post("/api/jobs", json=body)
    assert r.status_code == 201, r.text
    job = wait_job(app_client, r.json()["id"], {"succeeded", "failed"}, timeout=240)
    assert job["status"] == "succeeded", job["error"]
    rounds = job["result"]["rounds"]
    assert [row["round"] for row in rounds] == [0, 1] and job["progress"] == 1.0
    assert rounds[1]["frames_added"] == 20 and job["metrics"]["frames_added"] == 20
    assert job["result"]["config"]["run_tag"] == f"dagger:job-{job['id']}"
    # One round: it is the loop's model (the best of rounds 1..K on validation).
    assert job["result"]["chosen_round"] == 1 == job["metrics"]["chosen_round"]
    assert job["result"]["model_id"] == rounds[1]["model_id"]
    assert [(run["world"], run["start"]) for run in rounds[1]["val"]["runs"]] == [
        ("tiny", 0), ("gen-101", 0)
    ]
    with app_client.stream("GET", f"/api/jobs/{job['id']}/events") as events:
        body = "".join(events.iter_text())
    rows = [
        json.loads(line.removeprefix("data: "))["row"]
        for line in body.splitlines()
        if line.startswith("data: ") and '"row"' in line
    ]
    assert [row["round"] for row in rows] == [0, 1] and rows[1]["val"]["steps"] == 15
    tagged = app_client.get("/api/episodes").json()
    assert sum(f"dagger:job-{job['id']}" in (e["tags"] or []) for e in tagged) == 2


def test_bad_dagger_requests_are_refused(app_client: TestClient) -> None:
    for body, name in [
        ({"mode": "sometimes"}, "mode"),
        ({"rounds": 0}, "rounds"),
        ({"val_starts": []}, "val_starts"),
        ({"more_worlds": ["../etc"]}, 0),
    ]:
        r = app_client.post("/api/jobs", json=TINY | body)
        assert r.status_code == 422 and r.json()["detail"][0]["loc"][-1] == name, r.text
    for body, field in [({"demos": "colour=x"}, "demos"), ({"base_model": "nope"}, "base_model")]:
        r = app_client.post("/api/jobs", json=TINY | body)
        assert r.status_code == 422 and r.json()["detail"].startswith(f"{field}: "), r.text
    r = app_client.post("/api/jobs", json=TINY | {"val_worlds": ["nowhere"]})
    assert r.status_code == 422 and "no world named 'nowhere'" in r.json()["detail"], r.text
    assert app_client.get("/api/dagger/defaults").json()["rounds"] == 3
    assert app_client.get("/api/jobs").json() == []
