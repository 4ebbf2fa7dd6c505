"""The routes' shared parameter types: ids beyond the database's integer columns are refused."""

from __future__ import annotations

from fastapi.testclient import TestClient


def test_ids_beyond_the_integer_columns_get_422_on_every_engine(client: TestClient) -> None:
    """PostgreSQL's INTEGER holds 32 bits: a larger id would overflow the driver (a 500)."""
    too_big = 2**31
    for method, path in [
        ("get", f"/api/jobs/{too_big}"),
        ("post", f"/api/jobs/{too_big}/cancel"),
        ("get", f"/api/episodes/{too_big}/edits"),
        ("get", "/api/jobs/1/events?after=" + str(too_big)),
    ]:
        r = getattr(client, method)(path)
        assert r.status_code == 422, (path, r.status_code, r.text)
    r = client.post("/api/episodes/bulk", json={"action": "delete", "ids": [too_big]})
    assert r.status_code == 422 and r.json()["detail"][0]["loc"][:2] == ["body", "ids"], r.text
    assert client.get(f"/api/jobs/{too_big - 1}").status_code == 404, "the largest id is valid"
