"""Evaluation jobs over HTTP on several worlds, a generated one among them, from chosen start
poses; and the world names every kind of job refuses."""

from __future__ import annotations

from fastapi.testclient import TestClient

from tests.conftest import wait_job


def test_an_evaluation_job_on_two_worlds_from_chosen_start_poses(client: TestClient) -> None:
    body = {"kind": "eval", "model": "expert", "worlds": ["tiny", "gen:101"], "starts": [0, 1]}
    r = client.post("/api/jobs", json=body | {"steps": 10})
    assert r.status_code == 201, r.text
    job = wait_job(client, r.json()["id"], {"succeeded", "failed"}, timeout=180)
    assert job["status"] == "succeeded", job["error"]
    assert job["result"]["world"] == "tiny+gen-101"
    eval_id = job["result"]["evaluation_id"]
    assert eval_id == "expert-tiny+gen-101-at0_1-x10"
    runs = client.get(f"/api/evaluations/{eval_id}").json()["runs"]
    assert [(run["world"], run["start"]) for run in runs] == [
        ("tiny", 0),
        ("tiny", 1),
        ("gen-101", 0),
        ("gen-101", 1),
    ]
    with client.stream("GET", f"/api/jobs/{job['id']}/events") as events:
        log = "".join(events.iter_text())
    assert "run 4/4 (gen-101, start 1)" in log and "on tiny, gen:101" in log


def test_bad_worlds_and_start_poses_are_refused(client: TestClient) -> None:
    def post(**body: object) -> tuple[int, str]:
        extra = {"model": "expert"} if body["kind"] == "eval" else {}
        r = client.post("/api/jobs", json=extra | body)
        return r.status_code, r.text

    code, text = post(kind="eval", worlds=["tiny", "tiny"])
    assert code == 422 and "a world is named twice: tiny, tiny" in text
    code, text = post(kind="eval", worlds=["gen:101", "gen-101"])
    assert code == 422 and "a world is named twice: gen:101, gen-101" in text
    code, text = post(kind="eval", worlds=["test", "gen:12x"])
    assert code == 422 and "'gen:12x'" in text
    code, text = post(kind="eval", worlds=["test", "atlantis"])
    assert code == 422 and "no world named 'atlantis'" in text
    code, text = post(kind="eval", worlds=[])
    assert code == 422 and "worlds" in text
    code, text = post(kind="eval", starts=[0, -1])
    assert code == 422 and "starts" in text
    code, text = post(kind="collect", world="../train")
    assert code == 422 and "string_pattern_mismatch" in text and "world" in text
    code, text = post(kind="collect", world="gen:99999999999")
    assert code == 422 and "'gen:99999999999'" in text
    assert client.get("/api/jobs").json() == [], "no job was queued for a bad request"
