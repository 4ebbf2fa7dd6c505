"""Evaluations as jobs through the API, and the results, figures and Table I they feed."""

from __future__ import annotations

from pathlib import Path

from fastapi.testclient import TestClient

from rdlnav.sim.failures import FAILURE_KEYS
from tests.conftest import wait_job


def test_evaluation_job_feeds_table_one_and_the_leaderboard(
    app_client: TestClient,
) -> None:
    r = app_client.post(
        "/api/jobs",
        json={"kind": "eval", "model": "expert", "world": "tiny", "runs": 2, "steps": 20},
    )
    assert r.status_code == 201, r.text
    job = wait_job(app_client, r.json()["id"], {"succeeded", "failed"}, timeout=180)
    assert job["status"] == "succeeded", job["error"]
    assert job["kind"] == "eval" and job["progress"] == 1.0
    eval_id = job["result"]["evaluation_id"]
    assert eval_id == "expert-tiny-s0-2x20"
    with app_client.stream("GET", f"/api/jobs/{job['id']}/events") as events:
        body = "".join(events.iter_text())
    assert '"phase": "eval"' in body and "run 2/2" in body

    ev = app_client.get(f"/api/evaluations/{eval_id}").json()
    assert len(ev["runs"]) == 2 and set(ev["mean"]["failures"]) == set(FAILURE_KEYS)
    assert "path" not in ev["runs"][0]
    png = app_client.get(f"/api/evaluations/{eval_id}/figure.png")
    assert png.status_code == 200 and png.headers["content-type"] == "image/png"
    assert png.content[:4] == b"\x89PNG"

    t = app_client.get("/api/evaluations/table", params={"world": "tiny"}).json()
    assert [c["key"] for c in t["table"]["columns"]] == ["expert"]
    assert t["evaluations"] == [eval_id] and t["table"]["runs"] == {"expert": 2}
    assert t["claim"]["holds"] is None  # no learned controllers evaluated yet
    assert [row["id"] for row in t["leaderboard"]] == [eval_id]
    assert app_client.get("/api/evaluations", params={"world": "test"}).json() == []


def test_bad_evaluation_requests_are_refused(app_client: TestClient) -> None:
    def post(**body: object) -> tuple[int, str]:
        r = app_client.post("/api/jobs", json={"kind": "eval", **body})
        return r.status_code, r.text

    code, text = post(model="nope", world="tiny")
    assert code == 422 and "no model 'nope'" in text
    code, text = post(model="../../etc", world="tiny")
    assert code == 422 and "model" in text
    code, text = post(model="expert", world="atlantis")
    assert code == 422 and "no world named 'atlantis'" in text
    code, text = post(model="expert", world="tiny", runs=0)
    assert code == 422 and "runs" in text
    assert app_client.get("/api/evaluations/nope").status_code == 404
    assert app_client.get("/api/evaluations/..%2F..%2Fetc/figure.png").status_code == 404
    assert app_client.get("/api/jobs").json() == [], "no job was queued for a bad request"


def test_training_jobs_still_need_no_kind(app_client: TestClient, tmp_path: Path) -> None:
    r = app_client.post("/api/jobs", json={"controller": "sdl", "episodes": "tag=demo"})
    assert r.status_code == 201 and r.json()["kind"] == "train"
    job = wait_job(app_client, r.json()["id"], {"succeeded", "failed"})
    assert job["status"] == "succeeded", job["error"]
