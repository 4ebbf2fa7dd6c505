"""Health and live figures of a running app."""

from __future__ import annotations

from fastapi.testclient import TestClient


def test_health_names_the_world(client: TestClient) -> None:
    assert client.get("/api/health").json() == {"status": "ok", "simulation": True, "world": "tiny"}


def test_metrics_report_the_server(client: TestClient) -> None:
    m = client.get("/api/metrics").json()
    assert m["threads"] >= 2 and m["tasks"] >= 1 and m["tabs"] == 0
    assert m["max_rss_mb"] > 10 and m["tick_overruns"] >= 0
